"""Model evaluation functions J: how far a model's modal response is from the measured one.

Glossary: f in Hz; MAC in [0, 1]; a, b weights (scalars or one per mode, as a_i, b_i of
eq. 8).  Measured and model modes are paired by MAC (Hungarian assignment) when both have
shapes, by index otherwise.

- ``absolute`` (eqs. 8 and 49): ``J = sum_i a_i (f_i^m - f_i)^2 + b_i (1 - MAC_i)``
- ``relative`` (eq. 29, summed over modes): ``J = sum_i a_i (f_i^m - f_i)^2 / f_i^m^2
  + b_i (1 - MAC_i)``
- ``mac`` (the correlation alone): ``J = sum_i b_i (1 - MAC_i)``

Any callable ``J(frame) -> float`` plugs into the search instead.
"""

from __future__ import annotations

import numpy as np

from models.modal import ModalData, mac, pair_modes

__all__ = ["KINDS", "ModalObjective", "modal_objective", "pair"]

KINDS = ("absolute", "relative", "mac")


def _response(model, slot, measured):
    """The model's response where ``measured`` was taken: a model frame that understands
    ``respond_at`` is asked with the measurement's positions and mode count as message
    arguments (nothing is written into the space); others are read at ``slot``."""
    if isinstance(model, ModalData):
        return model
    if model.understands("respond_at"):
        return model.send("respond_at", measured.positions, measured.n_modes)
    return model.get(slot)


def _shapes_at(model, positions):
    """Model shapes at the measured positions (linear interpolation if they differ)."""
    if model.shapes is None:
        return None
    if model.positions is None or positions is None:
        return model.shapes
    if model.positions is positions or model.positions.shape == positions.shape and (
            np.array_equal(model.positions, positions)
            or np.allclose(model.positions, positions)):
        return model.shapes
    return np.column_stack([np.interp(positions, model.positions, model.shapes[:, j])
                            for j in range(model.n_modes)])


def pair(measured, model, *, pairing="auto", n_modes=None):
    """Pairs ``(i_measured, j_model, mac or None)`` of the first ``n_modes`` measured modes.

    ``pairing``: "mac" (one-to-one assignment on MAC and frequency together,
    :func:`models.modal.pair_modes`), "index" (mode i with mode i) or "auto" ("mac" when
    both have shapes).
    """
    n = measured.n_modes if n_modes is None else min(n_modes, measured.n_modes)
    shapes = _shapes_at(model, measured.positions)
    use_mac = pairing == "mac" or (pairing == "auto" and measured.shapes is not None
                                   and shapes is not None)
    if pairing == "mac" and (measured.shapes is None or shapes is None):
        raise ValueError("MAC pairing needs mode shapes in both the measurement and the model")
    if not use_mac:
        m = min(n, model.n_modes)
        macs = (np.diag(mac(measured.shapes[:, :m], shapes[:, :m]))
                if measured.shapes is not None and shapes is not None else [None] * m)
        return [(i, i, None if v is None else float(v)) for i, v in zip(range(m), macs,
                                                                      strict=True)]
    return pair_modes(measured.shapes[:, :n], shapes, measured_hz=measured.frequencies_hz[:n],
                      model_hz=model.frequencies_hz)


class ModalObjective:
    """J of a model frame (or ModalData) against one measurement; see the module text."""

    def __init__(self, measured, *, kind="relative", a=1.0, b=1.0, n_modes=None,
                 pairing="auto", response="response"):
        if kind not in KINDS:
            raise ValueError(f"unknown objective kind {kind!r}; expected one of {KINDS}")
        if kind == "mac" and measured.shapes is None:
            raise ValueError("the MAC objective needs measured mode shapes")
        self.measured, self.kind, self.pairing, self.response = measured, kind, pairing, response
        self.n_modes = measured.n_modes if n_modes is None else min(n_modes, measured.n_modes)
        self.a = np.broadcast_to(np.asarray(a, dtype=float), (self.n_modes,))
        self.b = np.broadcast_to(np.asarray(b, dtype=float), (self.n_modes,))

    def __repr__(self):
        return f"ModalObjective({self.kind}, {self.n_modes} modes, pairing={self.pairing})"

    def terms(self, model):
        """Per measured mode: (i, j_model, frequency term, correlation term)."""
        resp = _response(model, self.response, self.measured)
        fm = self.measured.frequencies_hz
        out = []
        for i, j, m in pair(self.measured, resp, pairing=self.pairing, n_modes=self.n_modes):
            df = fm[i] - resp.frequencies_hz[j]
            freq = 0.0 if self.kind == "mac" else (
                df * df if self.kind == "absolute" else df * df / (fm[i] * fm[i]))
            corr = 0.0 if m is None else 1.0 - m
            out.append((i, j, self.a[i] * freq, self.b[i] * corr))
        missing = self.n_modes - len(out)
        if missing:  # a model with fewer modes than asked: each missing mode costs fully
            out += [(None, None, float(self.a.max()), float(self.b.max()))] * missing
        return out

    def __call__(self, model):
        return float(sum(t[2] + t[3] for t in self.terms(model)))


def modal_objective(measured, **options):
    """A :class:`ModalObjective`; options: kind, a, b, n_modes, pairing, response.

    >>> from models.modal import ModalData
    >>> md = ModalData([2.0, 8.0])
    >>> J = modal_objective(md, kind="absolute")
    >>> J(ModalData([2.5, 8.0]))  # (2 - 2.5)^2, no shapes: no MAC term
    0.25
    """
    return ModalObjective(measured, **options)
