"""Error measures of identified matrices."""

import numpy as np

__all__ = ["ef"]


def ef(true, identified):
    """The average parameter error EF of eq. (62), summed over matrix pairs.

    ``EF = sum_ij (p_ij - p*_ij)^2 / p_ij^2`` over the entries where the *true* matrix is
    nonzero (an entry that is zero in the truth has no relative error; an identified
    value there is not counted).  "Nonzero" means above 1e-12 of the matrix's largest
    entry, so round-off left by cancelling contributions is not divided by.  ``true`` and
    ``identified`` are matrices or equal-length
    sequences of matrices (for example ``[M, K]``).

    >>> import numpy as np
    >>> ef(np.diag([1.0, 2.0]), np.diag([1.1, 2.0]))
    0.01...
    """
    if isinstance(true, np.ndarray) and true.ndim == 2:
        true, identified = [true], [identified]
    total = 0.0
    for p, q in zip(true, identified, strict=True):
        p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
        if p.shape != q.shape:
            raise ValueError(f"EF needs matrices of one shape: {p.shape} vs {q.shape}")
        nz = np.abs(p) > 1e-12 * np.abs(p).max(initial=0.0)
        total += float(np.sum((p[nz] - q[nz]) ** 2 / p[nz] ** 2))
    return total
