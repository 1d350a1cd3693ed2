"""The test session: each pytest-xdist worker runs its linear algebra on one thread, and
a diagnosis's candidates in its own process.

The workers already use every core; a BLAS that also spawned a thread per core in each
of them would oversubscribe the machine (the suite took 10.5 minutes that way on 2
cores, against 4 with one thread per worker), and so would a diagnosis forking its
candidates over the cores inside each worker (``search.forked``; its own tests turn it
back on).  Set before numpy is first imported: the workers inherit this environment.  A
value the user set is kept.
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
              "TVSID_PROCESSES"):
    os.environ.setdefault(_name, "1")
