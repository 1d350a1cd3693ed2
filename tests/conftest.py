"""One BLAS thread per test process.

The suite runs on every core (pytest-xdist); each worker's OpenBLAS would start a thread
per core as well, and on 2 cores the 2 x 2 threads contend: a 62-DOF eigen-solve, the
commonest call of the suite, took 3.6 ms instead of 1.4 ms.  The environment carries the
limit to the notebooks' kernels and Dask's workers, which are started from here.
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_name] = "1"

from threadpoolctl import threadpool_limits  # noqa: E402

threadpool_limits(1)  # numpy may already be loaded in this process
