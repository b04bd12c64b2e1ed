"""What wrote a stored result: the package versions, the BLAS kernel and the CPU.

A stored study (``lessons/data/*.npz``, the reproduction's ``summary.npz``) is a fact
about the code and the machine that computed it.  The learners' runs and the clutch
simulator give the same bits on every CPU (:mod:`rlviz.portable_math`); CMA-ES does not,
because ``cma`` computes through numpy's linear algebra, whose OpenBLAS kernel is
chosen for the CPU (and by ``OPENBLAS_CORETYPE``).  So every stored file records
:func:`machine_record` under the key ``provenance``, and a lesson reading it can say
what wrote it (:func:`describe`).
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import platform
from pathlib import Path

import numpy as np
import threadpoolctl
from numpy._core import _multiarray_umath as _umath  # numpy's record of its SIMD dispatch; no public name holds it

from rlviz._validation import open_npz

__all__ = ["PROVENANCE_KEY", "describe", "machine_record", "read_provenance", "with_provenance"]

#: The key under which a stored ``.npz`` holds its :func:`machine_record` (a JSON string).
PROVENANCE_KEY = "provenance"
_PACKAGES = ("rlviz", "numpy", "scipy", "cma", "gymnasium")
_ENVIRONMENT = ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")


def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _numpy_simd() -> str:
    # numpy dispatches exp, log and power to the widest of these the CPU has.
    found = [name for name in getattr(_umath, "__cpu_dispatch__", []) if _umath.__cpu_features__.get(name)]
    return " ".join(found) or "baseline only"


def machine_record() -> dict[str, str]:
    """The versions, the BLAS kernel, numpy's SIMD extensions and the CPU of this process.

    Returns
    -------
    dict of str to str
        ``python``, one entry per package of ``rlviz``, ``numpy``, ``scipy``, ``cma`` and
        ``gymnasium``, ``blas`` (numpy's BLAS: the library, its version and the kernel it chose,
        as ``threadpoolctl`` reports them), ``numpy_simd``, ``cpu``, ``platform``, and any
        of ``OPENBLAS_CORETYPE`` and ``NPY_DISABLE_CPU_FEATURES`` that is set.

    Examples
    --------
    >>> record = machine_record()
    >>> sorted(key for key in record if key in ("numpy", "blas", "cpu"))
    ['blas', 'cpu', 'numpy']
    """
    record = {"python": platform.python_version(), "platform": platform.platform()}
    record.update({package: _version(package) for package in _PACKAGES})
    # numpy's own BLAS only: which other libraries (scipy's) are loaded depends on what the process
    # happened to import, and the record must be the same for the same work on the same machine.
    numpy_root = Path(np.__file__).resolve().parent

    def numpys(info) -> bool:      # a wheel keeps it in numpy.libs/ beside numpy/, a build inside numpy/
        path = Path(info.get("filepath", "")).resolve()
        return path.parent == numpy_root.parent / "numpy.libs" or numpy_root in path.parents

    blas = [f"{info.get('internal_api')} {info.get('version')} ({info.get('architecture')} kernel)"
            for info in threadpoolctl.threadpool_info() if info.get("user_api") == "blas" and numpys(info)]
    record["blas"] = "; ".join(sorted(set(blas))) or "none found"
    record["numpy_simd"] = _numpy_simd()
    record["cpu"] = _cpu_model()
    record.update({name: os.environ[name] for name in _ENVIRONMENT if name in os.environ})
    return record


def with_provenance(arrays: dict) -> dict:
    """``arrays`` with this process's :func:`machine_record` added under ``PROVENANCE_KEY``."""
    return {**arrays, PROVENANCE_KEY: np.asarray(json.dumps(machine_record(), sort_keys=True))}


def read_provenance(path) -> dict[str, str] | None:
    """The :func:`machine_record` a stored ``.npz`` holds, or None for a file written without one."""
    with open_npz(path) as archive:
        if PROVENANCE_KEY not in archive.files:
            return None
        return json.loads(str(archive[PROVENANCE_KEY]))


def describe(record: dict[str, str] | None) -> str:
    """One line saying what wrote a stored result (for a lesson to print).

    Examples
    --------
    >>> describe({"rlviz": "0.1.0", "numpy": "2.4.6", "blas": "openblas 0.3 (Haswell kernel)",
    ...           "numpy_simd": "X86_V3", "cpu": "a CPU"})
    'written by rlviz 0.1.0 with numpy 2.4.6, openblas 0.3 (Haswell kernel), numpy SIMD X86_V3, on a CPU'
    >>> describe(None)
    'written before files recorded their machine'
    """
    if record is None:
        return "written before files recorded their machine"
    return (f"written by rlviz {record.get('rlviz', '?')} with numpy {record.get('numpy', '?')}, "
            f"{record.get('blas', '?')}, numpy SIMD {record.get('numpy_simd', '?')}, on {record.get('cpu', '?')}")
