"""Shared test configuration: one BLAS thread per test process, a headless matplotlib and
deterministic hypothesis."""

import os
import sys

# numpy's linear algebra runs on OpenBLAS, which by default starts one thread per core for a
# call and keeps them spinning between calls.  pytest-xdist already runs one worker per core
# (`make test` and `make test-fast` use -n auto), so each worker's BLAS threads compete with
# the other workers for the same cores: on a 2-core machine a small least-squares fit
# (numpy.linalg.lstsq of 2000 x 7) then takes about 20 times as long as on one thread.  Each
# test process loads OpenBLAS with one thread, unless OPENBLAS_NUM_THREADS is set already; the
# variable is put back once numpy is loaded, so that the processes the tests start (the
# command line, the lessons' kernels under nbval) keep the caller's setting.
_BLAS_THREADS = "OPENBLAS_NUM_THREADS"
if _BLAS_THREADS not in os.environ and "numpy" not in sys.modules:
    os.environ[_BLAS_THREADS] = "1"
    try:
        import numpy  # noqa: F401 - OpenBLAS reads the variable once, when numpy loads it
    finally:
        del os.environ[_BLAS_THREADS]

import matplotlib  # noqa: E402

matplotlib.use("Agg")

from hypothesis import settings  # noqa: E402

# Derandomised property tests: the same examples on every run and every machine,
# so that CI is reproducible; deadline off because the machine is shared and noisy.
settings.register_profile("rlviz", derandomize=True, deadline=None, max_examples=100)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "rlviz"))
