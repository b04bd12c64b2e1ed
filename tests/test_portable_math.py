"""rlviz.portable_math: numpy's exp, log and power to within one unit in the last place, the
same bits under every SIMD level numpy can dispatch to, and the learners' runs with them."""

import os
import subprocess
import sys

import numpy as np
import pytest

from rlviz import portable_math as pm

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _ulps(got, want):
    return np.max(np.abs(got - want) / np.spacing(np.abs(want)))


@pytest.mark.parametrize("lo, hi", [(-700.0, 700.0), (-5.0, 5.0), (-1e-8, 1e-8), (-745.0, -708.0)])
def test_exp_is_within_one_ulp_of_numpys(lo, hi):
    x = np.random.default_rng(0).uniform(lo, hi, 200_000)
    assert _ulps(pm.exp(x), np.exp(x)) <= 1.0


@pytest.mark.parametrize("lo, hi", [(-690.0, 690.0), (np.log(0.5), np.log(2.0)), (-1e-3, 1e-3)])
def test_log_is_within_one_ulp_of_numpys(lo, hi):
    x = np.exp(np.random.default_rng(1).uniform(lo, hi, 200_000))
    assert _ulps(pm.log(x), np.log(x)) <= 1.0


def test_power_matches_numpy_for_the_discounts_it_serves():
    rng = np.random.default_rng(2)
    gamma, t = rng.uniform(0.01, 1.0, 100_000), rng.uniform(0.0, 3.0, 100_000)
    want = np.power(gamma, t)
    ulps = np.abs(pm.power(gamma, t) - want) / np.spacing(want)
    # the rounding of y ln b is amplified by |y ln b|: a few units for t_e of a second, up to twice |y ln b| in units of the result
    assert (ulps <= 2.0 * np.abs(t * np.log(gamma)) + 2.0).all()


def test_special_values():
    assert pm.exp([np.inf, -np.inf, 710.0, -746.0]).tolist() == [np.inf, 0.0, np.inf, 0.0]
    assert np.isnan(pm.exp(np.nan)) and np.isnan(pm.log(-1.0)) and np.isnan(pm.log(np.nan))
    assert pm.log([0.0, np.inf, 1.0]).tolist() == [-np.inf, np.inf, 0.0]
    assert float(pm.log(5e-324)) == float(np.log(5e-324))                      # subnormal input
    assert pm.power([0.0, 0.0, 1.0], [0.0, 2.0, 7.0]).tolist() == [1.0, 0.0, 1.0]


_PROBE = """
import hashlib, numpy as np, rlviz
from rlviz import portable_math as pm
x = np.random.default_rng(0).uniform(-20, 20, 50_000)
parts = [pm.exp(x), pm.log(np.abs(x) + 1e-3), pm.power(0.5, np.abs(x) / 10)]
for learner in ("pg", "pgpe", "mmpgpe", "carla"):
    parts.append(np.asarray(rlviz.run_experiment(learner, n_runs=3, n_epochs=200, seed=0, snapshot_epochs=[0]).returns))
parts.append(rlviz.reward_landscape(n_grid=41).returns)
print(hashlib.sha256(b"".join(np.ascontiguousarray(p).tobytes() for p in parts)).hexdigest())
"""


@pytest.mark.slow      # three fresh interpreters, about 2 s each
def test_the_same_bits_whichever_simd_numpy_dispatches_to():
    """With AVX-512 and AVX2 switched off numpy's exp and log give other bits; these do not.

    The counterfactual is numpy's own exp on the same inputs, whose bits change.
    """
    def run(disabled, code):
        env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=disabled, PYTHONPATH=ROOT)
        return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                              check=True).stdout.strip()

    import numpy._core._multiarray_umath as umath
    levels = [""] + [" ".join(umath.__cpu_dispatch__[i:]) for i in range(len(umath.__cpu_dispatch__))
                     if umath.__cpu_features__.get(umath.__cpu_dispatch__[i])][:2]
    if len(levels) < 2:
        pytest.skip("this CPU has no SIMD level above numpy's baseline to switch off")
    ours = {run(level, _PROBE) for level in levels}
    assert len(ours) == 1
    numpys = {run(level, "import hashlib, numpy as np; x = np.random.default_rng(0).uniform(-20, 20, 50_000);"
                         "print(hashlib.sha256(np.exp(x).tobytes()).hexdigest())") for level in levels}
    assert len(numpys) > 1, "numpy's exp gave the same bits at every level: this test shows nothing here"
