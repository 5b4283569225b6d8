"""ilcrc: iterative learning and repetitive control in one internal-model setting."""

import os

# One BLAS thread unless the user chose otherwise, set before numpy loads: results must not depend on the
# thread count (it changes the last digit of a run), and at these sizes one thread is also the faster
# choice on a shared machine (measured: a 20-trial run took 15 s threaded, 0.8 s single, at load 10).
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

__version__ = "0.1.0"
