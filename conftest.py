"""The test session: each pytest-xdist worker runs its linear algebra on one thread.

The workers already use every core; a BLAS that also spawned a thread per core in each
of them would oversubscribe the machine (the suite took 10.5 minutes that way on 2
cores, against 4 with one thread per worker).  Set before numpy is first imported: the
workers inherit this environment.  A value the user set is kept.
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
