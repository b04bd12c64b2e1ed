"""Shared test configuration: one BLAS thread per test process, a headless matplotlib,
deterministic hypothesis and a quick exit."""

import gc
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

# jsonschema (which nbformat validates notebooks with) checks the "iri" formats with
# rfc3987_syntax when that is installed, and rfc3987_syntax builds its 38 grammars as it is
# imported: about 3 s for every process that imports nbformat.  nbformat's schemas (draft 4)
# have no such format and rlviz checks no IRI, so the test processes do without it.  (When the
# nbval plugin is loaded, as in `make test`, it has imported nbformat before this file runs, and
# this changes nothing.)
sys.modules.setdefault("rfc3987_syntax", None)

import matplotlib  # noqa: E402

matplotlib.use("Agg")

from hypothesis import settings  # noqa: E402

# Derandomised property tests: the same examples on every run and every machine,
# so that CI is reproducible; deadline off because the machine is shared and noisy.
settings.register_profile("rlviz", derandomize=True, deadline=None, max_examples=100)
# `make test-fast`, the quick loop, draws a quarter of the examples (the same derandomised way);
# `make test` and CI draw all 100.
settings.register_profile("quick", parent=settings.get_profile("rlviz"), max_examples=25)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "rlviz"))


def pytest_unconfigure(config):
    # A test process ends with hundreds of thousands of objects (figures, runs, modules); the
    # interpreter's last garbage collections over them take a second or two, and the run waits for
    # every worker to exit.  Frozen, they are left to the operating system.
    gc.freeze()
