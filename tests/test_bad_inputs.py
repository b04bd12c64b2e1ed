"""Bad input across the public API: a clear error naming the argument, or a finite result.

A table of public functions (from ``rlviz``, ``rlviz.learners``, ``rlviz.clutch``
and its Gymnasium vector env, ``rlviz.claims``, ``rlviz.studies``, the gamma sweep,
``rlviz.lean_notebooks`` and ``rlviz.site``), each with a small valid baseline call
and the arguments that may be corrupted.  One argument at a time is replaced by a bad value:
NaN, +-inf, huge finite values, zero and negatives where a positive is needed,
bools, complex numbers, strings, None, wrong shapes, empty and 0-d arrays, and
huge counts where a limit must be documented.  Each outcome must be

- a ``ValueError`` or ``TypeError`` whose message names the corrupted argument
  (the name the caller used), or
- a result whose arrays are all finite and real,

and never another exception, a warning (every warning is an error here), a
hang or a large allocation (each case runs under an address-space limit and an
alarm).  Integral 0-d arrays and numpy integers given for counts must be
accepted.  A claim check (``Spec.claim``) may also raise its ``AssertionError``
(the claim does not hold, in a sentence), but passing on a value that is no
evidence (NaN, inf, empty, a string, other axes) is a silent wrong answer; and no
error may quote the bytes of a file given as a path.

Four parts: the systematic sweep (``test_bad_input``: every table entry x
argument x bad value of its kind, one test per entry and argument), the cases listed in issues 14
and 22 (``test_listed_case``), a hypothesis sweep over random corruptions
(``test_random_corruption``), and every bad action of ``WetClutchEnv`` given to
``WetClutchVectorEnv`` too (``test_vector_env_agrees_with_single_env_on_bad_actions``).  ``test_case_count`` runs last and prints how
many cases were checked; with ``RLVIZ_BAD_INPUTS_REPORT=path`` it also writes
every case that did not hold to ``path``::

    RLVIZ_BAD_INPUTS_REPORT=/tmp/bad_inputs.tsv python -m pytest -q tests/test_bad_inputs.py

The issue's listed cases that fail on the code this test was written against are
strict xfails (``LISTED_FAILING_TODAY``): a fix turns one into an XPASS failure,
and its entry is then deleted.  The sweep has no xfails.
"""

from __future__ import annotations

import atexit
import base64
import copy
import dataclasses
import io
import math
import os
import re
import resource
import shutil
import signal
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rlviz
import rlviz.claims.clutch as clutch_claims
import rlviz.claims.lecture as lecture_claims
import rlviz.claims.cartpole_critic as cartpole_claims
import rlviz.cartpole.policy as cartpole_policy
import rlviz.nets as rlviz_nets
import rlviz.cartpole.env as cartpole_env
import rlviz.cartpole.ground_truth as cartpole_truth
import rlviz.cartpole.actor_critic as cartpole_ac
import rlviz.claims.cartpole_actor_critic as cartpole_ac_claims
import rlviz.claims.clutch_model as clutch_model_claims
import rlviz.reproduction.cmaes_seeds as cmaes_seeds
import rlviz.reproduction.figure7 as figure7
import rlviz.feature_critics as feature_critics
import rlviz.cartpole.critics as cartpole_critics
import rlviz.clutch.exploration as clutch_exploration
import rlviz.learners.stepwise_pg as stepwise_pg
import rlviz.q_value_gradient as q_value_gradient
import rlviz.walk_forward as walk_forward
from rlviz.studies.exploration_noise import matched_current_sigma, pgpe_gradients
from rlviz.studies.gradient_pool import batch_estimates, gradient_pool
from rlviz.reproduction.four_params import extra_parameter_gain, four_param_start
from rlviz.clutch.stepwise import simulate_engagement_reference, simulate_engagements_stepwise
import rlviz.learners.ablation as ablation
import rlviz.provenance as provenance
import rlviz.reproduction.summary as reproduction_summary
import rlviz.studies.cartpole_step_size as cartpole_step_size
import rlviz.studies.held_out as held_out
import rlviz.studies.step_size as step_size
from rlviz.reproduction.gamma_sweep import load_tradeoff
import rlviz.streams.cartpole as cartpole_streams
import rlviz.clutch
import rlviz.learners
import rlviz.studies
from rlviz import lean_notebooks
from rlviz import site as static_site
from rlviz.clutch.env import WetClutchVectorEnv
from rlviz.learners.ablation import AblationRow, IngredientPG, block_means, clutch_returns
from rlviz.learners.carla_memory import carla_betas
from rlviz.learners.stepwise_pg import step_mean_currents
from rlviz.reproduction.analysis import FinalMedians
from rlviz.reproduction.figure7 import CrossSection, signal_factors
from rlviz.studies.exploration_noise import ExplorationComparison
from rlviz.reproduction.gamma_sweep import converged_per_run, gamma_sweep, score_leads, solution_scores
from rlviz.studies.random_walk import random_walk_batch_study
from rlviz import (
    CARLA,
    PGPE,
    GaussianPG,
    MultimodalPGPE,
    WetClutchEnv,
)

COUNT = dict.fromkeys(["baseline", "sweep", "accept", "listed", "hypothesis"], 0)
FINDINGS: list = []  # one line per case that did not hold, written out by test_case_count

# Every case runs with at most this much more address space than the process has
# when the module is imported, and is interrupted after this many seconds: a size
# that is not refused up front fails fast with a MemoryError (or CaseTimeout)
# instead of eating the machine.
EXTRA_ADDRESS_SPACE = 1 << 30
CASE_SECONDS = 2

HUGE_COUNTS = (10**9, 10**30)
# Counts of arguments that document no limit are kept below this bound in the
# hypothesis sweep (a larger one could legitimately allocate a lot).
SMALL_COUNT_BOUND = 64


class CaseTimeout(Exception):
    """Raised by the alarm when a case runs longer than CASE_SECONDS."""


def _vm_bytes() -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize")


def _on_alarm(signum, frame):
    raise CaseTimeout(f"case ran longer than {CASE_SECONDS} s")


def guarded_call(fn, kwargs, seconds=None):
    """Call ``fn(**kwargs)`` under a memory limit and an alarm, every warning an error."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = _vm_bytes() + EXTRA_ADDRESS_SPACE
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    signal.alarm(seconds or CASE_SECONDS)
    try:
        # numpy's default error handling for every case: a case interrupted by the
        # alarm inside a library that changes np.seterr must not leak into the next.
        with warnings.catch_warnings(), np.errstate(divide="warn", over="warn", under="ignore",
                                                    invalid="warn"):
            warnings.simplefilter("error")
            return fn(**kwargs)
    finally:
        signal.alarm(0)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        signal.signal(signal.SIGALRM, previous)


# --------------------------------------------------------------------------------------
# the outcome check
# --------------------------------------------------------------------------------------

def _non_finite(value, path="result", inf_ok=(), seen=None):
    """Paths inside ``value`` holding NaN, inf or complex numbers.

    +inf is allowed where a name in ``inf_ok`` appears in the path (documented:
    the engagement time is inf where the clutch never engages).
    """
    seen = set() if seen is None else seen
    if id(value) in seen:
        return []
    seen.add(id(value))
    if value is None or isinstance(value, (str, bytes, bool, int, np.bool_, np.integer, type)):
        return []
    if callable(value) and not hasattr(value, "__dict__"):
        return []
    if isinstance(value, (float, complex, np.floating, np.complexfloating)):
        value = np.asarray(value)
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            return [p for i, v in enumerate(value.ravel()) for p in _non_finite(v, f"{path}[{i}]", inf_ok, seen)]
        if np.issubdtype(value.dtype, np.complexfloating):
            return [f"{path} is complex"]
        if np.issubdtype(value.dtype, np.floating):
            inf_allowed = any(name in path for name in inf_ok)
            bad = np.isnan(value) | (np.isneginf(value) if inf_allowed else ~np.isfinite(value))
            if bad.any():
                return [f"{path} has {int(bad.sum())} non-finite of {value.size}"]
        return []
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _non_finite(v, f"{path}[{k!r}]", inf_ok, seen)]
    if isinstance(value, (list, tuple)):
        return [p for i, v in enumerate(value) for p in _non_finite(v, f"{path}[{i}]", inf_ok, seen)]
    if dataclasses.is_dataclass(value):
        return [p for f in dataclasses.fields(value)
                for p in _non_finite(getattr(value, f.name), f"{path}.{f.name}", inf_ok, seen)]
    if hasattr(value, "__dict__") and type(value).__module__.startswith("rlviz"):
        return [p for k, v in vars(value).items() if not k.startswith("__")
                for p in _non_finite(v, f"{path}.{k}", inf_ok, seen)]
    return []


def names_argument(message: str, names) -> bool:
    return any(re.search(rf"(?<![A-Za-z0-9_]){re.escape(n)}(?![A-Za-z0-9_])", message) for n in names)


def outcome(spec, arg, value, mode="either", part="sweep"):
    COUNT[part] += 1
    problem = _outcome(spec, arg, value, mode)
    if problem is not None and part != "hypothesis":  # (hypothesis retries while shrinking)
        FINDINGS.append(f"{spec.name}\t{arg}\t{_label(value)}\t{problem}")
    return problem


def _outcome(spec, arg, value, mode):
    """Run one case; return None if it holds, else a one-line description of what happened.

    ``mode`` "either": a clear error or a finite result; "error": only a clear error;
    a number: only a finite result equal to it.
    """
    kwargs = spec.build()
    baseline_value = kwargs.get(arg)
    kwargs[arg] = value
    names = spec.aliases.get(arg, (arg,))
    try:
        result = guarded_call(spec.fn, kwargs)
    except (ValueError, TypeError) as exc:
        message = str(exc)
        if "SECRET-BYTES" in message:  # the content of a file given as a path (see _path_bad)
            return f"quoted the file's bytes: {message[:160]}"
        if names_argument(message, names):
            return None
        return f"unclear {type(exc).__name__}: {message[:160]}"
    except AssertionError as exc:
        if spec.claim and mode != "error":
            return None  # the claim's own verdict, a sentence: not silent
        return f"AssertionError: {str(exc)[:160]}"
    except Warning as exc:
        return f"warning {type(exc).__name__}: {str(exc)[:160]}"
    except BaseException as exc:  # noqa: BLE001 - any other outcome is the finding
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        return f"{type(exc).__name__}: {str(exc)[:160]}"
    bad = _non_finite(result, inf_ok=spec.inf_ok)
    if bad:
        return "silently non-finite: " + "; ".join(bad[:3])
    if spec.claim and not _is_evidence(value, baseline_value):
        return "the claim passed on no evidence"
    if mode == "error":
        return f"accepted, returned {_label(result) if isinstance(result, np.ndarray) else type(result).__name__}"
    if not isinstance(mode, str) and not np.allclose(np.asarray(result, dtype=float), mode):
        return f"returned {result!r}, not {mode}"
    return None


def _is_evidence(value, baseline_value) -> bool:
    """Whether ``value`` could be what a lesson computed: finite real numbers, as many axes as the baseline's.

    A dict is evidence if it is not empty; booleans only where the baseline holds booleans.
    """
    if isinstance(baseline_value, dict):
        return isinstance(value, dict) and len(value) > 0
    if _ablation_rows(baseline_value):
        return _ablation_rows(value)
    if value is None or isinstance(value, (str, bytes, dict)):
        return False
    if isinstance(value, int) and not isinstance(value, bool):
        # a Python int beyond int64 (hypothesis draws up to 10**30) is the number it is, as 1e308 is;
        # numpy would hold it as an object
        try:
            value = float(value)
        except OverflowError:
            return False
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        return False
    base = np.asarray(baseline_value)
    if arr.dtype.kind == "b" or base.dtype.kind == "b":
        return arr.dtype.kind == base.dtype.kind and arr.shape == base.shape
    # (as many axes, or one more of length 1: the same numbers, e.g. one run as a column)
    if arr.dtype.kind not in "iuf" or arr.size == 0 or not (
            arr.ndim == base.ndim or arr.shape[-1:] == (1,) and arr.ndim == base.ndim + 1):
        return False
    return bool(np.isfinite(arr.astype(float)).all())


def _ablation_rows(value) -> bool:
    """Whether ``value`` is one AblationRow or a non-empty tuple or list of them (what lesson 11 passes)."""
    return isinstance(value, AblationRow) or (isinstance(value, (tuple, list)) and len(value) > 0
                                              and all(isinstance(row, AblationRow) for row in value))


def accepted(spec, arg, value):
    """Run a case that must be accepted; return None if it gave a finite result."""
    COUNT["accept"] += 1
    kwargs = spec.build()
    kwargs[arg] = value
    try:
        result = guarded_call(spec.fn, kwargs)
    except BaseException as exc:  # noqa: BLE001
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        problem = f"refused with {type(exc).__name__}: {str(exc)[:160]}"
        FINDINGS.append(f"{spec.name}\t{arg}\t{_label(value)}\tmust be accepted: {problem}")
        return problem
    bad = _non_finite(result, inf_ok=spec.inf_ok)
    problem = ("non-finite: " + "; ".join(bad[:3])) if bad else None
    if problem is not None:
        FINDINGS.append(f"{spec.name}\t{arg}\t{_label(value)}\tmust be accepted: {problem}")
    return problem


# --------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------

def rng():
    return np.random.default_rng(0)


def _walk():
    return rlviz.walk_forward_mdp(2)


def _walk_episodes():
    return rlviz.sample_batch(_walk(), np.zeros((4, 2)), n_episodes=3, rng=rng())


def _tabular_episodes():
    return rlviz.two_trajectory_episodes()[0]


def _objective():
    return rlviz.learners.clutch_objective(gamma=0.5)


def _bump(params):
    r = np.exp(-4.0 * ((np.asarray(params) - 0.6) ** 2).sum(axis=1))
    return {"returns": r, "engagement_time": np.ones(len(r)), "velocity": np.full(len(r), 0.1)}


def _env_step(action, n_params=4):
    env = WetClutchEnv(n_params=n_params)
    env.reset(seed=0)
    return env.step(action)


def _learner_update(learner, returns):
    obj = {"pg": GaussianPG, "pgpe": PGPE, "mmpgpe": MultimodalPGPE, "carla": CARLA}[learner](2, n_runs=2)
    obj.sample()
    obj.update(returns)
    return obj


def _learner_sample(learner):
    return learner.sample()


def _vec_step(actions, num_envs=4, n_params=4):
    envs = WetClutchVectorEnv(num_envs=num_envs, n_params=n_params, autoreset_mode="SameStep")
    envs.reset(seed=0)
    return envs.step(actions)


class _Verdict:
    """What rlviz.studies.gradient_bias_variance returns, as far as check_no_bias_detected reads it."""

    unbiased = True


def _geometric_lifetimes():
    return np.random.default_rng(0).geometric(0.5, 4000).astype(float)   # gamma = 0.5: mean 2


def _shrunk_gradients():
    noise = np.random.default_rng(0).standard_normal((2, 40, 2))
    exact = np.array([1.0, 0.0])
    return dict(same_batch=0.5 * exact + 0.01 * noise[0], exact=exact, reference=exact + 0.1 * noise[1])


def _curves():
    rng_ = np.random.default_rng(0)
    return {"REINFORCE": 0.2 + 0.01 * rng_.standard_normal((4, 5)),
            "REINFORCE − average return": 0.6 + 0.01 * rng_.standard_normal((4, 5)),
            "actor-critic (TD)": 0.4 + 0.01 * rng_.standard_normal((4, 5))}


def _errors(bias_squared, variance):
    bias_squared, variance = np.asarray(bias_squared, float), np.asarray(variance, float)
    mse = bias_squared + variance
    return rlviz.studies.BiasVariance(bias_squared, variance, mse, np.sqrt(mse), variance / 100)


_VARIANCES = {"total return": 5.0, "reward-to-go": 4.0, "reward-to-go − average return": 3.0,
              "reward-to-go − V(s_t)": 2.0, "exact Q(s_t, a_t)": 1.5, "advantage: TD error": 1.0}


def _ordered_estimates():
    # lesson 05's seven estimators on the same 40 batches, each varying half as much as the one before
    noise = np.random.default_rng(0).standard_normal((40, 2))
    return {name: 0.5 ** k * noise for k, name in enumerate(lecture_claims.VARIANCE_ORDER)}


def _beach_mdp():
    # two states (the second terminal), two actions: Q and V of the uniform policy, undiscounted
    rewards = np.array([[1.0, 0.0], [0.0, 0.0]])
    transitions = np.zeros((2, 2, 2))
    transitions[:, :, 1] = 1.0
    return dict(policy=np.full((2, 2), 0.5), q=rewards.copy(), values=np.array([0.5, 0.0]), rewards=rewards,
                transitions=transitions, live=np.array([True, False]))


def _paired_estimates():
    # two dataset sizes, eight datasets, two states: the second estimator varies a quarter as much
    first = np.tile(np.array([[1.0, -1.0], [-1.0, 1.0]] * 4), (2, 1, 1))
    return dict(first=first, second=0.5 * first, where=np.ones(first.shape, bool))


def _history(n_epochs=6, n_runs=3):
    return dict(engagement_time=np.ones((n_epochs, n_runs)), velocity=np.full((n_epochs, n_runs), 1e-3),
                returns=np.linspace(0.1, 0.6, n_epochs * n_runs).reshape(n_epochs, n_runs))


def _cmaes_comparison():
    """A small CMA-ES against PGPE study (two seeds, four runs), built directly."""
    grid = np.linspace(0.3, 0.6, 8).reshape(2, 4)
    return cmaes_seeds.CMAESComparison((0, 1), 0.5, 10, 5, grid, grid[::-1], np.full((2, 4), 0.7),
                                       np.full((2, 4), 0.97), grid, grid, np.zeros((2, 4), int), np.full((2, 4), ""))


def _row(epochs_ci, final_ci):
    """One row of rlviz.learners.ablation.summarise_rows' dict."""
    return {"epochs": float(np.mean(epochs_ci)), "epochs_ci": epochs_ci, "final": float(np.mean(final_ci)),
            "final_ci": final_ci}


def _step_runs(*reach_blocks, n_blocks=30):
    """Return tables (n_blocks, n_runs) of block means: run i is 0 until block reach_blocks[i], then 1."""
    return np.stack([(np.arange(n_blocks) >= b).astype(float) for b in reach_blocks], axis=1)


def _factorial():
    # two ingredients, rows in factorial_rows' order: PG, + normalised returns, + symmetric pairs, PGPE;
    # half of the normalised runs learn as PG's, half as PGPE's (not told apart from either, paired)
    table = {"PG": _step_runs(15, 15, 15, 15), "PG + normalised returns": _step_runs(15, 15, 3, 3),
             "PG + symmetric pairs": _step_runs(15, 15, 15, 15) * 0.8, "PGPE": _step_runs(3, 3, 3, 3)}
    members = np.array([[False, False], [True, False], [False, True], [True, True]])
    return dict(table=table, members=members, ingredients=("normalised returns", "symmetric pairs"),
                target=0.5, block=10, centre="median", n_boot=50, pairs="symmetric pairs")


def _deviations():
    return dict(table={"PGPE": _step_runs(3, 3, 4, 4), "same": _step_runs(3, 4, 3, 4),
                       "slower": _step_runs(8, 8, 9, 9)},
                reference="PGPE", same=("same",), slower=("slower",), target=0.5, block=10, n_boot=50)


def _held_out_entry():
    finals = np.array([[[0.60, 0.62], [0.61, 0.63], [0.59, 0.60]], [[0.50, 0.52], [0.49, 0.51], [0.50, 0.53]]])
    return {"values": np.array([0.1, 0.2]), "chosen": 0.1, "seeds": np.arange(3), "finals": finals}


def _landscape():
    # 11 x 11: the first three pulse lengths never engage (30 of 121 cells); the band's best pulse is
    # a = 0.9 for low holds, 0.6 in between and 0.3 for high holds; the best cell (0.9, 0, 0.6)
    a = d = np.linspace(0.0, 1.0, 11)
    returns = np.full((11, 11), 0.1)
    engaged = np.ones((11, 11), bool)
    engaged[1:, :3] = False
    returns[~engaged] = 0.0
    best = np.where(d < 0.2, 9, np.where(d > 0.5, 3, 6))
    returns[np.arange(11), best] = 0.5
    returns[0, 9] = 0.6
    return rlviz.RewardLandscape(a=a, d=d, returns=returns, engaged=engaged,
                                 engagement_time=np.where(engaged, 1.2, np.inf),
                                 velocity=np.where(engaged, 1e-3, 0.0), gamma=0.5)


def _comparison(positive=False):
    """Lesson 12's comparison, small; ``positive``: multi-stage PG's estimates all positive (so that no
    resample of them has a zero mean)."""
    params, sigma_u = np.array([0.5, 0.5]), 0.05
    nominal = step_mean_currents(params.reshape(1, 2))[0]
    step, pgpe = "multi-stage PG", "PGPE"
    roughness = {step: np.full(4, clutch_claims.white_noise_roughness(nominal, sigma_u)),
                 pgpe: np.full(4, float(np.abs(np.diff(nominal)).mean()))}
    gradients = {step: np.array([[2.0, 2.0], [0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]) + (0.5 if positive else 0.0),
                 pgpe: np.array([[1.1, 1.1], [0.9, 0.9], [1.1, 0.9], [0.9, 1.1]])}
    if positive:  # and eight estimates each, so that no resample repeats one estimate only
        gradients = {m: np.tile(g, (2, 1)) for m, g in gradients.items()}
    return ExplorationComparison(params=params, sigma=0.05, sigma_u=sigma_u, baseline=0.3, roughness=roughness,
                                 gradients=gradients, returns={step: np.zeros(4), pgpe: np.zeros(4)},
                                 current_rms={step: clutch_claims.white_noise_rms(nominal, sigma_u)})


def _mixture_run():
    # one parameter, two modes (0.3 and 0.7): the pairs drawn at 0.7 pay, and mode 1's weight grows
    params = np.array([0.7, 0.7, 0.3, 0.3, 0.7, 0.7, 0.3, 0.3]).reshape(8, 1)
    returns = np.where(params[:, 0] > 0.5, 1.0, 0.0)
    w1 = np.array([0.5, 0.55, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9])
    states = [{"weights": np.array([[1.0 - w, w]]), "means": np.array([[0.3, 0.7]]), "sigmas": np.full((1, 2), 0.1),
               "baseline": 0.5} for w in w1]
    return dict(params=params, returns=returns, states=states)


def _gradient_result(unbiased, total_variance):
    return rlviz.GradientBiasVariance(bias=np.zeros((2, 2)), standard_error=np.full((2, 2), 0.1), max_z=1.0,
                                      unbiased=unbiased, total_variance=total_variance, bias_norm=0.0, n_batches=100)


def _final(returns, engaged_fraction, mean_return):
    return FinalMedians(velocity=1e-3, engagement_time=1.2, returns=returns, engaged_fraction=engaged_fraction,
                        mean_return=mean_return)


# Files for the cases of rlviz.lean_notebooks and rlviz.site (removed when the tests end).
FILES = Path(tempfile.mkdtemp(prefix="rlviz-bad-inputs-"))
atexit.register(shutil.rmtree, FILES, True)


def _png(width=2, height=2) -> str:
    # One colour: a few hundred bytes whatever the size (5000 x 5000 is a decompression bomb).
    from PIL import Image

    with io.BytesIO() as buffer:
        Image.new("1", (width, height)).save(buffer, format="PNG")
        return base64.b64encode(buffer.getvalue()).decode("ascii")


def _figure_notebook(png=None):
    png = _png() if png is None else png
    output = nbformat.v4.new_output("display_data", data={"image/png": png, "text/plain": "<Figure>"})
    return nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# 01 · A figure\n\nText."),
                                           nbformat.v4.new_code_cell("fig", execution_count=1, outputs=[output])])


def _file(name, text=None, notebook=None, link_to=None, folder=False):
    path = FILES / name
    if not path.exists() and not path.is_symlink():
        if folder:
            path.mkdir()
        elif link_to is not None:
            path.symlink_to(link_to)
        elif notebook is not None:
            nbformat.write(notebook, path)
        else:
            path.write_text(text)
    return path


def _lessons_dir():
    folder = _file("lessons", folder=True)
    _file("lessons/01_figure.ipynb", notebook=_figure_notebook())
    return folder



def _ablation_table(block=2, n_blocks=1, n_runs=2, seed=0):
    """What lesson 11's stored factorial holds for its "PG" row, rebuilt small: block means of IngredientPG's returns."""
    return block_means(clutch_returns(IngredientPG(2, n_runs=n_runs, seed=seed), n_epochs=block * n_blocks), block)


def _stepped_pg_run():
    """A Gaussian PG run whose first step moved (lesson 11's plane run, one run, three snapshots)."""
    return rlviz.run_experiment("pg", n_runs=1, seed=1, n_epochs=2, snapshot_epochs=range(3))


def _cartpole_recording():
    """A CartPole recording of one three-step episode (hand-made traces; no training)."""
    path = FILES / "cartpole.rrd"
    if not path.exists():
        traces = {"episode": np.zeros(3, int), "step": np.arange(3), "x": np.zeros(3), "angle": np.array([0.0, 0.01, 0.02]),
                  "value": np.ones(3), "target": np.ones(3), "advantage": np.zeros(3)}
        cartpole_streams.save_cartpole_recording(path, {"before": traces})
    return path



def _rule_landscapes():
    """Lesson 10's Experiment 5: one grid and gamma under the touch and the clamp rule."""
    return dict(touch=rlviz.reward_landscape(n_grid=11, engagement="touch"),
                clamp=rlviz.reward_landscape(n_grid=11, engagement="clamp"))


def _detected_bias():
    """Two same-batch critics' results whose bias is detected at components (0, 0) and (1, 0)."""
    result = rlviz.GradientBiasVariance(bias=np.array([[1.0, 0.0], [0.5, 0.0]]), standard_error=np.full((2, 2), 0.1),
                                        max_z=10.0, unbiased=False, total_variance=1.0, bias_norm=1.1, n_batches=100,
                                        z_threshold=3.0)
    return dict(results={"TD": result, "n-step": result}, components=np.array([[0, 0], [1, 0]]))


_RIDGE = lambda: np.array([[0.0, 0.0], [0.3, 0.3], [0.6, 0.6], [0.3, 0.32]])  # noqa: E731



def _walk_step_grid(fill=1.0):
    """One weight per step of _walk_episodes()' batch, as its (T_max, N) grid."""
    batch = rlviz.stack_episodes(_walk_episodes(), 4, 2)
    return np.where(batch.mask, fill, 0.0)


def _random_walk_episodes(n_episodes=20):
    mdp = rlviz.random_walk_mdp(5)
    return rlviz.sample_episodes(mdp, [[1.0]] * mdp.n_states, n_episodes=n_episodes, rng=rng())



#: The lessons' stored results (read by the loaders' baselines, never written).
LESSON_DATA = Path(__file__).resolve().parents[1] / "lessons" / "data"



def _cartpole_rollout():
    """Two CartPole environments, five steps of lesson 08's fixed policy."""
    return cartpole_env.rollout(_cartpole_policy, n_envs=2, n_steps=5, rng=np.random.default_rng(0),
                                start_states=np.zeros((2, 4)))


@dataclass
class Spec:
    """A public function, a valid baseline call and the kinds of its corruptible arguments."""

    name: str
    fn: object
    baseline: object  # a callable returning fresh kwargs (arrays are mutable)
    kinds: dict
    huge: tuple = ()  # counts that must be refused quickly when huge (10**9, 10**30)
    inf_ok: tuple = ()  # result paths where +inf is documented (never engaged)
    aliases: dict = field(default_factory=dict)
    slow: bool = False
    # A claim check (rlviz.claims): an AssertionError is its verdict "the claim does not
    # hold", never silent; but a pass on a corrupted value that is no evidence (NaN, inf,
    # empty, a string, another shape) is a silent wrong answer.
    claim: bool = False
    module: str = ""  # the public module it belongs to (default: the function's own)

    def build(self):
        return self.baseline()

    def __repr__(self):  # hypothesis prints the drawn spec: its name is enough
        return f"SPEC[{self.name!r}]"


def S(name, fn, kinds, baseline, **kw):
    return Spec(name, fn, baseline, kinds, **kw)


R4 = lambda: np.array([1.0, 0.0, 2.0, -1.0])  # noqa: E731
V4 = lambda: np.array([0.5, 0.1, 0.3, 0.2])  # noqa: E731
G = lambda: np.linspace(0.0, 1.0, 11)  # noqa: E731
EP = ("episodes", "episode")
ET = ("engagement_time",)

def _jax_key(seed):
    import jax  # rlviz.nets has loaded it already
    return jax.random.key(seed)


def _cartpole_policy(states, rng):
    return cartpole_policy.sample_linear_softmax_actions(cartpole_policy.fixed_policy_theta(), states, rng=rng)


SPECS = [
    # --- returns ---
    S("discounted_returns", rlviz.discounted_returns, {"rewards": "array", "gamma": "prob"},
      lambda: dict(rewards=R4(), gamma=0.9)),
    S("td_errors", rlviz.td_errors, {"rewards": "array", "values": "array", "gamma": "prob"},
      lambda: dict(rewards=R4(), values=V4(), gamma=0.9)),
    S("n_step_returns", rlviz.n_step_returns,
      {"rewards": "array", "values": "array", "gamma": "prob", "n": "count"},
      lambda: dict(rewards=R4(), values=V4(), gamma=0.9, n=2), huge=("n",)),
    S("lambda_returns", rlviz.lambda_returns,
      {"rewards": "array", "values": "array", "gamma": "prob", "lambda_": "prob"},
      lambda: dict(rewards=R4(), values=V4(), gamma=0.9, lambda_=0.5)),
    S("gae_advantages", rlviz.gae_advantages,
      {"rewards": "array", "values": "array", "gamma": "prob", "lambda_": "prob"},
      lambda: dict(rewards=R4(), values=V4(), gamma=0.9, lambda_=0.5)),
    # --- value estimation ---
    S("batch_monte_carlo_values", rlviz.batch_monte_carlo_values,
      {"episodes": "episodes", "n_states": "count", "gamma": "prob"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0), aliases={"episodes": EP}),
    S("batch_td_values", rlviz.batch_td_values,
      {"episodes": "episodes", "n_states": "count", "gamma": "prob", "tol": "pos",
       "max_iterations": "count", "method": "choice"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0), aliases={"episodes": EP}),
    S("batch_td_values(refit)", rlviz.batch_td_values,
      {"tol": "pos", "max_iterations": "count", "initial_values": "array"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0, method="refit",
                   initial_values=np.zeros(3))),
    S("batch_n_step_values", rlviz.batch_n_step_values,
      {"episodes": "episodes", "n_states": "count", "gamma": "prob", "n": "count", "tol": "pos"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0, n=2), huge=("n",),
      aliases={"episodes": EP}),
    S("batch_n_step_values(refit)", rlviz.batch_n_step_values, {"tol": "pos", "n_refits": "count"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0, n=2, method="refit")),
    S("certainty_equivalence_values", rlviz.certainty_equivalence_values,
      {"episodes": "episodes", "n_states": "count", "gamma": "prob"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0), aliases={"episodes": EP}),
    S("batch_td_weights", rlviz.batch_td_weights,
      {"episodes": "episodes", "features": "array", "gamma": "prob", "tol": "pos"},
      lambda: dict(episodes=_tabular_episodes(), features=np.eye(3), gamma=1.0), aliases={"episodes": EP}),
    S("monte_carlo_dataset", rlviz.monte_carlo_dataset,
      {"episodes": "episodes", "n_states": "count", "gamma": "prob"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0), aliases={"episodes": EP}),
    S("bootstrapped_dataset", rlviz.bootstrapped_dataset,
      {"episodes": "episodes", "values": "array", "gamma": "prob", "n": "count"},
      lambda: dict(episodes=_tabular_episodes(), values=np.array([5.0, 0.0, 1.0]), gamma=1.0, n=1),
      huge=("n",), aliases={"episodes": EP}),
    S("fit_tabular_values", rlviz.fit_tabular_values,
      {"states": "index_array", "targets": "array", "n_states": "count"},
      lambda: dict(states=np.array([0, 1, 1]), targets=np.array([1.0, 2.0, 4.0]), n_states=3)),
    S("fit_linear_weights", rlviz.fit_linear_weights, {"inputs": "array", "targets": "array"},
      lambda: dict(inputs=np.array([[1.0, 0.0], [1.0, 1.0]]), targets=np.array([1.0, 3.0]))),
    S("td_prediction", rlviz.td_prediction,
      {"episodes": "episodes", "n_states": "count", "gamma": "prob", "alpha": "prob", "n": "count",
       "initial_values": "array"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, gamma=1.0, alpha=0.5, n=1,
                   initial_values=np.zeros(3)), huge=("n",), aliases={"episodes": EP}),
    S("bias_variance", rlviz.bias_variance, {"estimates": "array", "true_values": "array"},
      lambda: dict(estimates=np.array([[1.0, 0.0], [3.0, 0.0]]), true_values=np.array([1.0, 0.0]))),
    S("random_walk_rms_errors", rlviz.random_walk_rms_errors,
      {"alpha": "prob", "n": "count", "n_runs": "count", "n_episodes": "count", "n_states": "count"},
      lambda: dict(alpha=[0.1], n=[1], rng=rng(), n_runs=2, n_episodes=2, n_states=5),
      huge=("n_runs", "n_episodes")),
    # --- MDPs and problems ---
    S("state_values", rlviz.state_values, {"policy": "prob_array", "gamma": "prob"},
      lambda: dict(mdp=_walk(), policy=np.full((4, 2), 0.5), gamma=0.9)),
    S("discounted_visitation", rlviz.discounted_visitation, {"policy": "prob_array", "gamma": "prob"},
      lambda: dict(mdp=_walk(), policy=np.full((4, 2), 0.5), gamma=0.9)),
    S("sample_episodes", rlviz.sample_episodes,
      {"policy": "prob_array", "n_episodes": "count", "max_steps": "count", "rng": "rng"},
      lambda: dict(mdp=_walk(), policy=np.full((4, 2), 0.5), n_episodes=2, rng=rng(), max_steps=50)),
    S("random_walk_mdp", rlviz.random_walk_mdp, {"n_states": "count"}, lambda: dict(n_states=5)),
    S("random_walk_true_values", rlviz.random_walk_true_values, {"n_states": "count"},
      lambda: dict(n_states=5)),
    S("effective_horizon", rlviz.effective_horizon, {"gamma": "prob"}, lambda: dict(gamma=0.9)),
    S("instrument_mdp", rlviz.instrument_mdp, {"days": "count", "learn_probability": "prob"},
      lambda: dict(days=5, learn_probability=0.1)),
    S("near_far_mdp", rlviz.near_far_mdp, {"distance": "count", "near_reward": "real", "far_reward": "real"},
      lambda: dict(distance=3)),
    S("walk_forward_mdp", rlviz.walk_forward_mdp,
      {"n_positions": "count", "p_step": "prob", "p_lunge": "prob", "effort": "real", "progress": "real"},
      lambda: dict(n_positions=2)),
    # --- policies, policy gradients, actor-critic ---
    S("softmax_probabilities", rlviz.softmax_probabilities, {"theta": "array"},
      lambda: dict(theta=np.zeros((3, 2)))),
    S("softmax_log_prob", rlviz.softmax_log_prob,
      {"theta": "array", "states": "index_array", "actions": "index_array"},
      lambda: dict(theta=np.zeros((3, 2)), states=np.array([0, 2]), actions=np.array([1, 0]))),
    S("linear_gaussian_log_prob", rlviz.linear_gaussian_log_prob,
      {"weights": "array", "features": "array", "actions": "array", "sigma": "pos"},
      lambda: dict(weights=np.array([0.5, -0.2]), features=np.array([[1.0, 0.0], [0.0, 1.0]]),
                   actions=np.array([0.1, 0.2]), sigma=0.5)),
    S("sample_linear_gaussian_actions", rlviz.sample_linear_gaussian_actions,
      {"weights": "array", "features": "array", "sigma": "pos", "rng": "rng"},
      lambda: dict(weights=np.array([0.5, -0.2]), features=np.array([[1.0, 0.0], [0.0, 1.0]]),
                   sigma=0.5, rng=rng())),
    S("policy_objective", rlviz.policy_objective, {"theta": "array", "gamma": "prob"},
      lambda: dict(mdp=_walk(), theta=np.zeros((4, 2)), gamma=0.9)),
    S("exact_policy_gradient", rlviz.exact_policy_gradient, {"theta": "array", "gamma": "prob"},
      lambda: dict(mdp=_walk(), theta=np.zeros((4, 2)), gamma=0.9)),
    S("reward_to_go_gradient", rlviz.reward_to_go_gradient, {"theta": "array", "gamma": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), gamma=0.9)),
    S("td_advantage_gradient", rlviz.td_advantage_gradient,
      {"theta": "array", "values": "array", "gamma": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), values=np.zeros(4), gamma=0.9)),
    S("gae_advantage_gradient", rlviz.gae_advantage_gradient,
      {"theta": "array", "values": "array", "gamma": "prob", "lambda_": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), values=np.zeros(4), gamma=0.9,
                   lambda_=0.5)),
    S("ascent_step", rlviz.ascent_step, {"theta": "array", "gradient": "array", "alpha": "nonneg"},
      lambda: dict(theta=np.zeros(2), gradient=np.array([1.0, -2.0]), alpha=0.5)),
    S("sample_batch", rlviz.sample_batch,
      {"theta": "array", "n_episodes": "count", "max_steps": "count", "rng": "rng"},
      lambda: dict(mdp=_walk(), theta=np.zeros((4, 2)), n_episodes=2, rng=rng(), max_steps=50)),
    S("train_reinforce", rlviz.train_reinforce,
      {"baseline": "flag", "gamma": "prob", "alpha": "pos", "n_episodes": "count", "n_iterations": "count"},
      lambda: dict(mdp=_walk(), baseline=True, gamma=0.9, alpha=0.1, n_episodes=2, n_iterations=2, rng=rng())),
    S("train_actor_critic", rlviz.train_actor_critic,
      {"critic": "choice", "gamma": "prob", "alpha": "pos", "n_episodes": "count", "n_iterations": "count",
       "n": "count"},
      lambda: dict(mdp=_walk(), critic="monte_carlo", gamma=0.9, alpha=0.1, n_episodes=2, n_iterations=2,
                   rng=rng())),
    S("episodes_to_reach", rlviz.episodes_to_reach,
      {"objective": "array", "episodes": "array", "target": "real"},
      lambda: dict(objective=np.array([0.1, 0.5, 0.9]), episodes=np.array([2.0, 4.0, 6.0]), target=0.5),
      # +inf is the documented "never reached" (a target above the whole curve), not an overflow
      inf_ok=("result",)),
    # --- the clutch ---
    S("clutch_signal", rlviz.clutch_signal, {"params": "unit_array", "t": "array"},
      lambda: dict(params=np.array([0.5, 0.5]), t=np.linspace(0.0, 1.0, 5))),
    S("engagement_reward", rlviz.engagement_reward, {"v": "array", "c": "pos"},
      lambda: dict(v=np.array([0.1, 0.0]), c=1e-3)),
    S("engagement_return", rlviz.engagement_return,
      {"t_e": "array", "v": "array", "gamma": "prob", "c": "pos"},
      lambda: dict(t_e=np.array([1.0, 2.0]), v=np.array([0.1, 0.0]), gamma=0.5, c=1e-3)),
    S("simulate_engagements", rlviz.simulate_engagements,
      {"params": "unit_array", "return_traces": "flag", "trace_dt": "pos"},
      lambda: dict(params=np.array([[0.5, 0.5]])), inf_ok=("result[0]",), huge=("trace_dt",)),
    S("reward_landscape", rlviz.reward_landscape, {"gamma": "prob", "n_grid": "count", "c": "pos"},
      lambda: dict(n_grid=5), inf_ok=ET, huge=("n_grid",)),
    S("WetClutchEnv", WetClutchEnv, {"n_params": "count", "gamma": "prob", "c": "pos"},
      lambda: dict(n_params=4)),
    S("WetClutchEnv.step", _env_step, {"action": "unit_array"},
      lambda: dict(action=np.full(4, 0.5)), inf_ok=("'t_e'",), module="rlviz.clutch.env"),
    # --- the learners ---
    S("GaussianPG", GaussianPG,
      {"n_params": "count", "n_runs": "count", "alpha": "pos", "alpha_sigma": "pos", "init_mean": "unit_array",
       "init_sigma": "pos", "learn_sigma": "flag", "sigma_min": "pos", "sigma_max": "pos"},
      lambda: dict(n_params=2, n_runs=2), huge=("n_runs",)),
    S("PGPE", PGPE,
      {"n_params": "count", "n_runs": "count", "alpha": "pos", "init_sigma": "pos", "sigma_min": "pos",
       "sigma_max": "pos", "baseline_decay": "prob"},
      lambda: dict(n_params=2, n_runs=2), huge=("n_runs",)),
    S("MultimodalPGPE", MultimodalPGPE,
      {"n_params": "count", "n_modes": "count", "n_runs": "count", "alpha": "pos", "alpha_weights": "pos",
       "sigma_min": "pos", "sigma_max": "pos"},
      lambda: dict(n_params=2, n_runs=2), huge=("n_runs", "n_modes")),
    S("CARLA", CARLA,
      {"n_params": "count", "n_runs": "count", "alpha": "pos", "lambda_": "pos", "n_grid": "count",
       "memory": "count"},
      lambda: dict(n_params=2, n_runs=2, n_grid=21, memory=10), huge=("n_runs", "n_grid", "memory")),
    S("Learner.update", _learner_update, {"returns": "array"},
      lambda: dict(learner="pgpe", returns=np.array([0.5, 0.2])), module="rlviz.learners.base"),
    S("Learner.update(carla)", _learner_update, {"returns": "array"},
      lambda: dict(learner="carla", returns=np.array([0.5, 0.2])), module="rlviz.learners.base"),
    S("gaussian_pg_step", rlviz.learners.gaussian_pg_step,
      {"mean": "unit_array", "sigma": "pos_array", "action": "array", "returns": "array", "baseline": "array",
       "alpha": "pos", "alpha_sigma": "pos", "sigma_min": "pos", "sigma_max": "pos", "learn_sigma": "flag"},
      lambda: dict(mean=np.full((1, 2), 0.5), sigma=np.full((1, 2), 0.1), action=np.full((1, 2), 0.55),
                   returns=np.array([0.8]), baseline=np.array([0.3]))),
    S("pgpe_symmetric_step", rlviz.learners.pgpe_symmetric_step,
      {"mean": "unit_array", "sigma": "pos_array", "epsilon": "array", "r_t": "array", "r_s": "array",
       "alpha": "pos", "alpha_sigma": "pos", "sigma_min": "pos", "sigma_max": "pos"},
      lambda: dict(mean=np.full((1, 2), 0.5), sigma=np.full((1, 2), 0.1), epsilon=np.full((1, 2), 0.05),
                   r_t=np.array([0.5]), r_s=np.array([0.2]))),
    S("pgpe_normalised_returns", rlviz.learners.pgpe_normalised_returns,
      {"r_plus": "array", "r_minus": "array", "baseline": "array", "best": "array"},
      lambda: dict(r_plus=np.array([0.5]), r_minus=np.array([0.3]), baseline=np.array([0.2]),
                   best=np.array([0.5]))),
    S("mixture_pgpe_step", rlviz.learners.mixture_pgpe_step,
      {"logits": "array", "means": "unit_array", "sigmas": "pos_array", "theta_plus": "array",
       "theta_minus": "array", "r_t": "array", "r_s": "array", "alpha": "pos", "alpha_weights": "pos",
       "sigma_min": "pos", "sigma_max": "pos"},
      lambda: dict(logits=np.zeros((1, 2, 2)), means=np.full((1, 2, 2), 0.5), sigmas=np.full((1, 2, 2), 0.1),
                   theta_plus=np.full((1, 2), 0.6), theta_minus=np.full((1, 2), 0.4), r_t=np.array([0.3]),
                   r_s=np.array([0.1]))),
    S("mixture_responsibilities", rlviz.learners.mixture_responsibilities,
      {"theta": "array", "weights": "prob_array", "means": "array", "sigmas": "pos_array"},
      lambda: dict(theta=np.array([0.5]), weights=np.array([[0.5, 0.5]]), means=np.array([[0.4, 0.6]]),
                   sigmas=np.array([[0.1, 0.1]]))),
    S("gaussian_log_likelihood_gradient", rlviz.learners.gaussian_log_likelihood_gradient,
      {"action": "array", "mean": "array", "sigma": "pos_array"},
      lambda: dict(action=np.array([0.5]), mean=np.array([0.4]), sigma=np.array([0.1]))),
    S("carla_update", rlviz.learners.carla_update,
      {"density": "pos_array", "grid": "array", "action": "unit_array", "beta": "prob_array", "alpha": "pos",
       "lambda_": "pos"},
      lambda: dict(density=np.ones((1, 11)), grid=G(), action=np.array([0.5]), beta=np.array([0.5]))),
    S("carla_sample", rlviz.learners.carla_sample,
      {"density": "pos_array", "grid": "array", "u": "prob_array"},
      lambda: dict(density=np.ones((1, 11)), grid=G(), u=np.array([0.3]))),
    S("carla_reinforcement", rlviz.learners.carla_reinforcement, {"returns": "array", "memory": "array"},
      lambda: dict(returns=np.array([0.5]), memory=np.array([[0.1, 0.5, 0.9]]))),
    S("signal_roughness", rlviz.learners.signal_roughness, {"signals": "array"},
      lambda: dict(signals=np.linspace(0.0, 1.0, 20).reshape(2, 10))),
    S("make_learner", rlviz.make_learner,
      {"learner": "choice", "n_params": "count", "n_runs": "count"},
      lambda: dict(learner="pgpe", n_params=2, n_runs=2), huge=("n_runs",)),
    S("run_experiment", rlviz.run_experiment,
      {"learner": "choice", "n_params": "count", "n_runs": "count", "n_epochs": "count", "gamma": "prob",
       "seed": "seed", "snapshot_grid": "unit_array", "alpha": "pos"},
      lambda: dict(learner="pgpe", n_runs=2, n_epochs=3, snapshot_epochs=[0, 2],
                   snapshot_grid=np.linspace(0.0, 1.0, 5)), inf_ok=ET, huge=("n_runs", "n_epochs")),
    S("run_experiment(carla)", rlviz.run_experiment, {"alpha": "pos", "lambda_": "pos", "n_grid": "count"},
      lambda: dict(learner="carla", n_runs=2, n_epochs=3, n_grid=21), inf_ok=ET, huge=("n_grid",)),
    S("train", rlviz.train, {"n_epochs": "count", "objective": "callable"},
      lambda: dict(learners=PGPE(2, n_runs=2), objective=_objective(), n_epochs=3), inf_ok=ET, huge=("n_epochs",)),
    # --- the reproduction ---
    S("epochs_to_reach", rlviz.epochs_to_reach,
      {"returns": "array", "target": "real", "window": "count", "every": "count"},
      lambda: dict(returns=np.linspace(0.0, 1.0, 60).reshape(20, 3), target=0.5, window=5, every=2)),
    S("epochs_to_reach_curve", rlviz.reproduction.analysis.epochs_to_reach_curve,
      {"curve": "array", "target": "real", "every": "count"},
      lambda: dict(curve=np.linspace(0.0, 1.0, 20), target=0.5, every=2)),
    S("box_statistics", rlviz.box_statistics, {"values": "array", "bin_size": "count"},
      lambda: dict(values=np.linspace(0.0, 1.0, 60).reshape(20, 3), bin_size=5)),
    S("final_medians", rlviz.final_medians,
      {"engagement_time": "array", "velocity": "array", "returns": "array", "last": "count"},
      lambda: dict(engagement_time=np.ones((20, 3)), velocity=np.full((20, 3), 0.1),
                   returns=np.full((20, 3), 0.5), last=5)),
    S("continue_in_four_params", rlviz.continue_in_four_params,
      {"final_ad": "unit_array", "learner": "choice", "gamma": "prob", "n_epochs": "count", "seed": "seed"},
      lambda: dict(final_ad=np.full((2, 2), 0.5), n_epochs=3), inf_ok=ET, huge=("n_epochs",)),
    S("signal_factors", figure7.signal_factors,
      {"engagement_time": "array", "velocity": "array", "gamma": "prob", "c": "pos"},
      lambda: dict(engagement_time=np.array([0.6, 0.7]), velocity=np.array([1e-4, 2e-4]), gamma=0.5)),
    S("final_signals", figure7.final_signals, {"points": "unit_array", "gamma": "prob", "c": "pos"},
      lambda: dict(points=np.array([[0.87, 0.18], [0.86, 0.19]]), gamma=0.5)),
    S("cross_section", figure7.cross_section,
      {"points": "unit_array", "offsets": "array", "gamma": "prob", "c": "pos"},
      lambda: dict(points=np.array([[0.866, 0.18], [0.87, 0.17], [0.862, 0.19]]),
                   offsets=np.array([-0.01, 0.0, 0.01]), gamma=0.5)),
    S("lead_over_best", rlviz.reproduction.analysis.lead_over_best,
      {"finals": "mapping", "leader": "choice", "by": "choice"},
      lambda: dict(finals={"cmaes": _final(0.7, 0.8, 0.5), "pgpe": _final(0.6, 0.97, 0.58)}, leader="cmaes",
                   rivals=["pgpe"], by="mean")),
    S("run_cmaes", rlviz.run_cmaes,
      {"objective": "callable", "n_params": "count", "n_runs": "count", "n_epochs": "count", "x0": "prob",
       "sigma0": "pos", "popsize": "count"},
      lambda: dict(objective=_bump, n_runs=2, n_epochs=3), inf_ok=ET, huge=("n_runs", "n_epochs"), slow=True),
    # --- the lessons' claims (rlviz.claims): validation at each check's entry ---
    S("check_advantage_mean_zero", lecture_claims.check_advantage_mean_zero,
      {"policy": "prob_array", "advantages": "array", "atol": "nonneg"},
      lambda: dict(policy=np.full((2, 2), 0.5), advantages=np.array([[1.0, -1.0], [0.5, -0.5]])), claim=True),
    S("check_sample_mean_matches_value", lecture_claims.check_sample_mean_matches_value,
      {"returns": "array", "value": "real", "z": "pos"},
      lambda: dict(returns=np.array([0.0, 1.0, 0.0, 1.0]), value=0.5), claim=True),
    S("check_practice_pays_under_the_beach_policy", lecture_claims.check_practice_pays_under_the_beach_policy,
      {"values": "array", "advantages": "array", "tv": "count", "practise": "count"},
      lambda: dict(values=np.array([0.0, 1.0]), advantages=np.array([[0.0, 1.0, -1.0], [0.0, 0.0, 0.0]]),
                   tv=0, practise=1), claim=True),
    S("check_two_trajectory_estimates", lecture_claims.check_two_trajectory_estimates,
      {"mc": "array", "td": "array", "pink": "count", "blue": "count"},
      lambda: dict(mc=np.array([0.0, -1.0, 0.0]), td=np.zeros(3), pink=1, blue=2), claim=True),
    S("check_td_is_certainty_equivalence", lecture_claims.check_td_is_certainty_equivalence,
      {"td": "array", "certainty_equivalence": "array"},
      lambda: dict(td=np.array([1.0, 2.0]), certainty_equivalence=np.array([1.0, 2.0])), claim=True),
    S("check_n_step_ends", lecture_claims.check_n_step_ends,
      {"rewards": "array", "values": "array", "one_step": "array", "longest": "array", "gamma": "prob"},
      lambda: dict(rewards=np.array([1.0, 0.0, 2.0]), values=np.array([0.5, 0.1, 0.3]),
                   one_step=np.array([1.1, 0.3, 2.0]), longest=np.array([3.0, 2.0, 2.0]), gamma=1.0),
      claim=True),
    S("check_n_step_bias_variance", lecture_claims.check_n_step_bias_variance,
      {"bias": "array", "bias_se": "array", "spread": "array", "z": "pos"},
      lambda: dict(bias=np.array([1.0, 0.5, 0.01]), bias_se=np.full(3, 0.01), spread=np.array([0.1, 0.2, 0.3])),
      claim=True),
    S("check_intermediate_n_is_best", lecture_claims.check_intermediate_n_is_best, {"ns": "array", "rms": "array"},
      lambda: dict(ns=np.array([1.0, 2.0, 4.0]), rms=np.array([0.5, 0.3, 0.4])), claim=True),
    S("check_discount_is_death", lecture_claims.check_discount_is_death,
      {"discounted": "array", "undiscounted_with_death": "array", "atol": "nonneg"},
      lambda: dict(discounted=np.array([1.0, 2.0]), undiscounted_with_death=np.array([1.0, 2.0])), claim=True),
    S("check_lifetime_is_geometric", lecture_claims.check_lifetime_is_geometric,
      {"lifetimes": "array", "gamma": "prob", "z": "pos"},
      lambda: dict(lifetimes=_geometric_lifetimes(), gamma=0.5), claim=True),
    S("check_one_switch_from_take_to_walk", lecture_claims.check_one_switch_from_take_to_walk,
      {"walk_better": "array"}, lambda: dict(walk_better=np.array([False, False, True, True])), claim=True),
    S("check_no_bias_detected", lecture_claims.check_no_bias_detected, {"results": "mapping"},
      lambda: dict(results={"reward-to-go": _Verdict()}), claim=True),
    S("check_advantage_credits_good_steps", lecture_claims.check_advantage_credits_good_steps,
      {"good_steps": "count", "pushed_down": "count", "credited": "count"},
      lambda: dict(good_steps=200, pushed_down=200, credited=200), claim=True),
    S("check_critic_shrinks_gradient", lecture_claims.check_critic_shrinks_gradient,
      {"same_batch": "array", "exact": "array", "reference": "array", "max_ratio": "real", "z": "pos"},
      _shrunk_gradients, claim=True),
    S("check_actor_critic_wins_at_best_alpha", lecture_claims.check_actor_critic_wins_at_best_alpha,
      {"curves": "mapping", "z": "pos"}, lambda: dict(curves=_curves()), claim=True),
    S("check_update_follows_baseline", lecture_claims.check_update_follows_baseline,
      {"density_before": "array", "density_after": "array", "returns": "array", "baseline": "array"},
      lambda: dict(density_before=np.array([1.0, 1.0]), density_after=np.array([2.0, 0.5]),
                   returns=np.array([1.0, 0.0]), baseline=np.array([0.5, 0.5])), claim=True),
    S("check_q_consistent_with_v", lecture_claims.check_q_consistent_with_v,
      {"policy": "prob_array", "q": "array", "values": "array", "rewards": "array", "transitions": "prob_array",
       "live": "mask"}, _beach_mdp, claim=True),
    S("variance_gap", lecture_claims.variance_gap, {"first": "array", "second": "array", "where": "mask"},
      lambda: _paired_estimates()),
    S("check_variance_lower_beyond_noise", lecture_claims.check_variance_lower_beyond_noise,
      {"mc": "array", "td": "array", "where": "mask", "z": "pos"},
      lambda: (lambda e: dict(mc=e["first"], td=e["second"], where=e["where"]))(_paired_estimates()), claim=True),
    S("monte_carlo_bias_bound", lecture_claims.monte_carlo_bias_bound, {"mc_error": "errors"},
      lambda: dict(mc_error=_errors([0.0, 0.001], [1.0, 1.0]))),
    S("check_bootstrapping_lowers_variance", lecture_claims.check_bootstrapping_lowers_variance,
      {"mc_error": "errors", "td_error": "errors"},
      lambda: dict(mc_error=_errors([0.0, 0.001], [1.0, 1.0]), td_error=_errors([0.0, 0.001], [1.0, 0.5])),
      claim=True),
    S("check_aggregation_trades_bias_for_variance", lecture_claims.check_aggregation_trades_bias_for_variance,
      {"tabular_error": "errors", "aggregated_error": "errors"},
      lambda: dict(tabular_error=_errors([0.01, 0.01], [1.0, 0.01]),
                   aggregated_error=_errors([0.1, 0.1], [0.5, 0.005])), claim=True),
    S("check_variance_order", lecture_claims.check_variance_order, {"estimates": "mapping", "z": "pos"},
      lambda: dict(estimates=_ordered_estimates()), claim=True),
    S("variance_order_gaps", lecture_claims.variance_order_gaps, {"estimates": "mapping"},
      lambda: dict(estimates=_ordered_estimates())),
    S("check_exact_q_below_reward_to_go", lecture_claims.check_exact_q_below_reward_to_go,
      {"variance": "mapping"}, lambda: dict(variance=dict(_VARIANCES)), claim=True),
    S("check_critics_best_alpha_not_smaller", lecture_claims.check_critics_best_alpha_not_smaller,
      {"resampled": "mapping", "share": "prob"},
      lambda: dict(resampled={"REINFORCE − average return": np.array([0.1, 0.1, 0.2]),
                              "actor-critic (TD)": np.array([0.4, 0.4, 0.4])}), claim=True),
    S("check_average_return_baseline_wins_at_small_alpha",
      lecture_claims.check_average_return_baseline_wins_at_small_alpha,
      {"curves": "mapping", "z": "pos"}, lambda: dict(curves=_curves()), claim=True),
    S("check_figure6_engagement", clutch_claims.check_figure6_engagement,
      {"t_e": "real", "time": "array", "position": "array", "stroke": "pos"},
      lambda: dict(t_e=1.15, time=np.linspace(0.0, 2.0, 41), position=np.where(np.linspace(0.0, 2.0, 41) < 1.15,
                                                                                0.0, 2e-3)), claim=True),
    S("check_halving_gain_below_ln_four_thirds", clutch_claims.check_halving_gain_below_ln_four_thirds, {"velocity": "array", "c": "pos"},
      lambda: dict(velocity=np.array([1e-4, 2e-4])), claim=True),
    S("check_gamma_tradeoff", clutch_claims.check_gamma_tradeoff,
      {"gammas": "prob_array", "engagement_time": "array", "velocity": "array"},
      lambda: dict(gammas=np.array([0.1, 0.5, 0.9]), engagement_time=np.array([1.0, 2.0, 3.0]),
                   velocity=np.array([3e-3, 2e-3, 1e-3])), claim=True),
    S("check_carla_automata_share_beta", clutch_claims.check_carla_automata_share_beta,
      {"densities": "array", "grid": "array", "draws": "array", "betas": "array", "alpha": "pos", "lambda_": "pos"},
      lambda: dict(densities=np.stack([np.ones((2, 11)), rlviz.learners.carla_update(
                       np.ones((2, 11)), np.linspace(0.0, 1.0, 11), np.array([0.3, 0.6]), 0.5)]),
                   grid=np.linspace(0.0, 1.0, 11), draws=np.array([[0.3, 0.6]]), betas=np.array([0.5])), claim=True),
    S("check_each_end_solution_beats_the_other_at_its_gamma",
      clutch_claims.check_each_end_solution_beats_the_other_at_its_gamma,
      {"gammas": "prob_array", "scores": "array", "tolerance": "pos"},
      lambda: dict(gammas=np.array([0.1, 0.5, 0.9]),
                   scores=np.array([[0.6, 0.5, 0.4], [0.5, 0.6, 0.5], [0.4, 0.5, 0.6]])), claim=True),
    S("check_learning_improves", clutch_claims.check_learning_improves,
      {"returns": "array", "first": "count", "margin": "real"},
      lambda: dict(returns=np.linspace(0.0, 1.0, 20), first=5), claim=True),
    S("check_mean_moves_toward", clutch_claims.check_mean_moves_toward,
      {"start": "array", "end": "array", "best": "array"},
      lambda: dict(start=np.zeros(2), end=np.full(2, 0.4), best=np.full(2, 0.5)), claim=True),
    S("check_pair_step", clutch_claims.check_pair_step,
      {"plus": "array", "minus": "array", "mean_before": "array", "mean_after": "array", "epsilon": "array",
       "r_plus": "real", "r_minus": "real"},
      lambda: dict(plus=np.full(2, 0.6), minus=np.full(2, 0.4), mean_before=np.full(2, 0.5),
                   mean_after=np.full(2, 0.55), epsilon=np.full(2, 0.1), r_plus=0.8, r_minus=0.2), claim=True),
    S("check_median_climbs", clutch_claims.check_median_climbs,
      {"returns": "array", "bin_size": "count", "margin": "real"},
      lambda: dict(returns=np.linspace(0.0, 1.0, 60).reshape(20, 3), bin_size=5), claim=True),
    S("check_most_of_the_climb", clutch_claims.check_most_of_the_climb,
      {"returns": "array", "final_median": "real", "bin_size": "count"},
      lambda: dict(returns=np.linspace(0.0, 1.0, 60).reshape(20, 3), final_median=1.1, bin_size=5), claim=True),
    S("check_figure7_performance", clutch_claims.check_figure7_performance,
      {"signals": "record", "similar": "prob"},
      lambda: dict(signals=signal_factors(np.array([0.6, 0.62, 0.64]), np.array([1e-4, 1.2e-4, 1.5e-4]),
                                          gamma=0.5)), claim=True),
    S("check_figure7_ridge", clutch_claims.check_figure7_ridge, {"section": "record", "min_engaged": "prob"},
      lambda: dict(section=CrossSection(offsets=np.array([-0.01, 0.0, 0.01]), normal=np.array([0.9, 0.4]),
                                        returns=np.array([[0.40, 0.41], [0.55, 0.56], [0.45, 0.46]]))),
      claim=True),
    S("check_figure7_segment", clutch_claims.check_figure7_segment,
      {"points": "array", "returns": "array", "landscape": "record", "tolerance": "prob", "min_ratio": "pos"},
      lambda: dict(points=np.array([[0.5, 0.5], [0.52, 0.51], [0.54, 0.52], [0.56, 0.53]]),
                   returns=np.full(4, 0.3), landscape=_landscape(), tolerance=0.2), claim=True),
    S("check_cmaes_runs", clutch_claims.check_cmaes_runs,
      {"final_returns": "array", "pgpe_final": "array", "min_lost_share": "prob"},
      lambda: dict(final_returns=np.array([0.7, 0.8, 0.0, 0.0, 0.0]), pgpe_final=np.array([0.5, 0.6])), claim=True),
    S("check_cmaes_behind_by_the_mean", clutch_claims.check_cmaes_behind_by_the_mean,
      {"lead": "real", "low": "real", "high": "real"},
      lambda: dict(lead=-0.05, low=-0.08, high=-0.03), claim=True),
    S("check_cmaes_engages_less", clutch_claims.check_cmaes_engages_less,
      {"cmaes_engaged": "array", "pgpe_engaged": "array"},
      lambda: dict(cmaes_engaged=np.full((2, 3), 0.7), pgpe_engaged=np.full((2, 3), 0.97)), claim=True),
    S("check_one_seed_is_too_few", clutch_claims.check_one_seed_is_too_few,
      {"detectable_per_seed": "array", "lead": "real"},
      lambda: dict(detectable_per_seed=np.array([0.1, 0.12]), lead=-0.05), claim=True),
    S("check_carla_memory_is_causal", clutch_claims.check_carla_memory_is_causal,
      {"rewards": "array", "memory": "count"},
      lambda: dict(rewards=np.array([0.1, 0.5, 0.2]), betas=carla_betas(np.array([0.1, 0.5, 0.2]), memory=100)),
      claim=True),
    S("check_ablation", clutch_claims.check_ablation, {"summary": "mapping", "pg": "choice"},
      lambda: dict(summary={"PG": _row((500.0, 600.0), (0.5, 0.6)), "PGPE": _row((200.0, 300.0), (0.5, 0.6))},
                   pg="PG"), claim=True),
    S("check_factorial_attribution", clutch_claims.check_factorial_attribution,
      {"table": "mapping", "members": "mask", "pairs": "choice", "target": "real"}, _factorial, claim=True),
    S("check_larger_steps_show_no_clear_speedup", clutch_claims.check_larger_steps_show_no_clear_speedup,
      {"summary": "mapping", "pg": "choice"},
      lambda: dict(summary={"PG": _row((500.0, 600.0), (0.5, 0.6)), "PG, steps x 10": _row((480.0, 620.0), (0.5, 0.6))},
                   pg="PG", larger=("PG, steps x 10",)), claim=True),
    S("check_larger_steps_show_no_detected_speedup", clutch_claims.check_larger_steps_show_no_detected_speedup,
      {"table": "mapping", "pg": "choice", "target": "real"},
      lambda: dict(table={"PG": _step_runs(15, 15, 15, 15), "PG, steps x 10": _step_runs(15, 15, 15, 15)},
                   pg="PG", larger=("PG, steps x 10",), target=0.5, block=10, n_boot=50), claim=True),
    S("smallest_detected_speedup", clutch_claims.smallest_detected_speedup,
      {"summary": "mapping", "pg": "choice", "label": "choice"},
      lambda: dict(summary={"PG": _row((500.0, 600.0), (0.5, 0.6)), "PG, steps x 10": _row((480.0, 620.0), (0.5, 0.6))},
                   pg="PG", label="PG, steps x 10")),
    S("check_deviations", clutch_claims.check_deviations,
      {"table": "mapping", "reference": "choice", "target": "real"}, _deviations, claim=True),
    S("check_held_out", clutch_claims.check_held_out, {"entry": "mapping", "n_se": "pos"},
      lambda: dict(entry=_held_out_entry()), claim=True),
    S("check_landscape_shape", clutch_claims.check_landscape_shape,
      {"landscape": "record", "no_engagement": "prob_array", "long_pulse_max": "real"},
      lambda: dict(landscape=_landscape(), no_engagement=np.array([0.2, 0.3])), claim=True),
    S("check_speed_order", clutch_claims.check_speed_order,
      {"epochs": "mapping", "pg": "choice", "carla": "choice", "cmaes": "choice", "within": "count",
       "upper": "mapping"},
      lambda: dict(epochs={"pgpe": 300, "mmpgpe2": 350, "mmpgpe3": 400, "pg": 900, "carla": None, "cmaes": 100},
                   pg="pg", carla="carla", cmaes="cmaes", within=600,
                   upper={"pgpe": 330.0, "mmpgpe2": 410.0, "mmpgpe3": 480.0}), claim=True),
    S("check_cmaes_by_mean", clutch_claims.check_cmaes_by_mean, {"finals": "mapping", "cmaes": "choice"},
      lambda: dict(finals={"cmaes": _final(0.7, 0.8, 0.5), "pgpe": _final(0.6, 0.97, 0.58),
                           "mmpgpe2": _final(0.6, 0.96, 0.57), "mmpgpe3": _final(0.59, 0.96, 0.56)}, cmaes="cmaes"),
      claim=True),
    S("check_edge_search_beats_the_signals", clutch_claims.check_edge_search_beats_the_signals,
      {"gammas": "prob_array", "edge_best": "array", "grid_best_returns": "array", "tolerance": "pos"},
      lambda: dict(gammas=np.array([0.2, 0.5, 0.9]), edge_best=np.tile([0.9, 0.1, 0.62], (3, 1)),
                   grid_best_returns=np.array([0.6, 0.58, 0.55])), claim=True),
    S("check_per_step_noise", clutch_claims.check_per_step_noise,
      {"comparison": "record", "tolerance": "pos", "noise_ratio": "pos"}, lambda: dict(comparison=_comparison()),
      claim=True),
    S("weight_step_agreement", clutch_claims.weight_step_agreement,
      {"params": "array", "returns": "array", "states": "record"}, _mixture_run),
    S("check_weight_signs_match_raw_update_and_concentrate", clutch_claims.check_weight_signs_match_raw_update_and_concentrate,
      {"params": "array", "returns": "array", "states": "record", "margin": "real", "agreement": "prob"}, _mixture_run,
      claim=True),
    S("shuffled_returns_run", clutch_claims.shuffled_returns_run, {"returns": "array", "n_modes": "count"},
      lambda: dict(returns=np.linspace(0.0, 0.5, 8), n_modes=2)),
    S("shuffled_runs_concentrating", clutch_claims.shuffled_runs_concentrating,
      {"returns": "array", "n_modes": "count", "n_runs": "count", "margin": "real"},
      lambda: dict(returns=np.linspace(0.0, 0.5, 8), n_modes=2, n_runs=2)),
    S("shuffled_returns_run(block)", clutch_claims.shuffled_returns_run, {"block": "count"},
      lambda: dict(returns=np.linspace(0.0, 0.5, 8), n_modes=2, block=2)),
    S("runs_concentrating", clutch_claims.runs_concentrating, {"final_weights": "array", "margin": "real"},
      lambda: dict(final_weights=np.tile([0.9, 0.1], (3, 2, 1)))),
    S("check_concentration_needs_own_returns", clutch_claims.check_concentration_needs_own_returns,
      {"final_weights": "array", "returns": "array", "margin": "real", "n_control": "count", "level": "prob"},
      lambda: dict(final_weights=np.tile([0.9, 0.1], (20, 2, 1)), returns=np.linspace(0.0, 0.5, 8), n_control=2),
      claim=True),
    S("check_bad_critic_biases_bootstrapping", lecture_claims.check_bad_critic_biases_bootstrapping,
      {"early_error": "errors", "td_error": "errors"},
      lambda: dict(early_error=_errors([1.0, 1.0], [0.1, 0.1]), td_error=_errors([0.0, 0.0], [1.0, 1.0])),
      claim=True),
    S("check_small_batch_baseline_adds_variance", lecture_claims.check_small_batch_baseline_adds_variance,
      {"variance_by_n": "mapping", "pairs": "mapping", "z": "pos"},
      lambda: dict(variance_by_n={8: {"reward-to-go": 1.0, "reward-to-go − average return": 0.5}},
                   pairs={"reward-to-go": np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]),
                          "reward-to-go − average return": np.array([[2.0, 0.0], [-2.0, 0.0], [0.0, 2.0],
                                                                      [0.0, -2.0]])}),
      claim=True),
    S("check_same_batch_critic_trade", lecture_claims.check_same_batch_critic_trade,
      {"same": "record", "independent": "record", "exact_v": "record"},
      lambda: dict(same=_gradient_result(False, 1.0), independent=_gradient_result(True, 2.0),
                   exact_v=_gradient_result(True, 0.5)), claim=True),
    S("lead_interval", cmaes_seeds.lead_interval,
      {"comparison": "record", "n_boot": "count", "seed": "seed", "level": "prob"},
      lambda: dict(comparison=_cmaes_comparison(), n_boot=10), huge=("n_boot",)),
    # --- the studies (rlviz.studies) ---
    S("bias_variance(where)", rlviz.studies.bias_variance, {"estimates": "array", "where": "mask"},
      lambda: dict(estimates=np.arange(30.0).reshape(10, 3), true_values=np.zeros(3),
                   where=np.ones((10, 3), bool))),
    S("gradient_bias_variance", rlviz.studies.gradient_bias_variance,
      {"estimates": "array", "exact": "array", "confidence": "prob"},
      lambda: dict(estimates=1.0 + np.random.default_rng(0).standard_normal((50, 2)), exact=np.ones(2))),
    S("random_walk_batch_study", random_walk_batch_study,
      {"n_episodes": "index_array", "n_seeds": "count", "rng": "rng", "n_states": "count", "td_refits": "index_array"},
      lambda: dict(n_episodes=np.array([1, 3]), n_seeds=2, rng=rng(), td_refits=np.array([1])), huge=("n_seeds",)),
    S("quartiles_over_runs", rlviz.studies.quartiles_over_runs, {"values": "array"},
      lambda: dict(values=np.linspace(0.0, 1.0, 60).reshape(20, 3))),
    S("running_mean", rlviz.studies.running_mean, {"values": "array", "window": "count"},
      lambda: dict(values=np.linspace(0.0, 1.0, 60).reshape(20, 3), window=5)),
    S("smoothed_median_return", rlviz.studies.smoothed_median_return, {"returns": "array", "window": "count"},
      lambda: dict(returns=np.linspace(0.0, 1.0, 60).reshape(20, 3), window=5)),
    S("converged_per_run", converged_per_run,
      {"engagement_time": "array", "velocity": "array", "returns": "array", "last": "count"},
      lambda: dict(**_history(), last=3), inf_ok=("result[0]", "result[1]")),
    S("gamma_sweep", gamma_sweep, {"gammas": "prob_array", "n_runs": "count", "n_epochs": "count", "last": "count"},
      lambda: dict(gammas=[0.3, 0.7], n_runs=2, n_epochs=4, last=2), huge=("n_runs", "n_epochs")),
    S("solution_scores", solution_scores, {"solutions": "array", "gammas": "prob_array", "c": "pos"},
      lambda: dict(solutions=np.array([[0.9, 0.1], [0.86, 0.19]]), gammas=np.array([0.1, 0.9]))),
    S("score_leads", score_leads, {"scores": "array"},
      lambda: dict(scores=np.array([[0.5, 0.4, 0.2], [0.3, 0.6, 0.6]]))),
    # --- the Gymnasium vector env ---
    S("WetClutchVectorEnv", WetClutchVectorEnv, {"num_envs": "count", "n_params": "count", "gamma": "prob", "c": "pos"},
      lambda: dict(num_envs=2, n_params=4), huge=("num_envs",)),
    # --- the lean notebooks and the static site (their files: FILES) ---
    S("lean_notebook", lean_notebooks.lean_notebook, {"notebook": "notebook"},
      lambda: dict(notebook=_figure_notebook())),
    S("lean_problems", lean_notebooks.lean_problems,
      {"notebook": "notebook", "size_bytes": "count", "max_bytes": "count"},
      lambda: dict(notebook=_figure_notebook(), size_bytes=1000)),
    S("read_notebook", lean_notebooks.read_notebook, {"path": "path"},
      lambda: dict(path=_file("01_figure.ipynb", notebook=_figure_notebook())), aliases={"path": ("path", "notebook")}),
    S("lesson_title", static_site.lesson_title, {"notebook": "notebook"}, lambda: dict(notebook=_figure_notebook())),
    S("lesson_notebooks", static_site.lesson_notebooks, {"lessons_dir": "path"}, lambda: dict(lessons_dir=_lessons_dir())),
    S("render_lesson", static_site.render_lesson, {"notebook_path": "path", "nav_html": "text"},
      lambda: dict(notebook_path=_lessons_dir() / "01_figure.ipynb"),
      aliases={"notebook_path": ("notebook_path", "notebook")}),
    S("build_site", static_site.build_site, {"lessons_dir": "path", "site_title": "text"},
      lambda: dict(lessons_dir=_lessons_dir(), out_dir=FILES / "site"), slow=True,
      aliases={"lessons_dir": ("lessons_dir", "notebook")}),
    S("WetClutchVectorEnv.step", _vec_step, {"actions": "unit_array"},
      lambda: dict(actions=np.full((4, 4), 0.5)), inf_ok=("'t_e'",), module="rlviz.clutch.env"),
    # --- CartPole (rlviz.cartpole.policy) and lesson 08's claims (rlviz.claims.cartpole_critic) ---
    S("linear_softmax_probabilities", cartpole_policy.linear_softmax_probabilities,
      {"theta": "array", "states": "array"}, lambda: dict(theta=np.ones((5, 2)), states=np.zeros((3, 4)))),
    S("linear_softmax_log_prob", cartpole_policy.linear_softmax_log_prob,
      {"theta": "array", "states": "array", "actions": "index_array"},
      lambda: dict(theta=np.ones((5, 2)), states=np.zeros((3, 4)), actions=np.array([0, 1, 1]))),
    S("linear_softmax_score", cartpole_policy.linear_softmax_score,
      {"theta": "array", "states": "array", "actions": "index_array"},
      lambda: dict(theta=np.ones((5, 2)), states=np.zeros((3, 4)), actions=np.array([0, 1, 1]))),
    S("sample_linear_softmax_actions", cartpole_policy.sample_linear_softmax_actions,
      {"theta": "array", "states": "array", "rng": "rng"},
      lambda: dict(theta=np.ones((5, 2)), states=np.zeros((3, 4)), rng=np.random.default_rng(0))),
    S("nets.init_mlp", rlviz_nets.init_mlp, {"sizes": "array"},
      lambda: dict(key=_jax_key(0), sizes=(4, 3, 1))),
    S("nets.apply_mlp", rlviz_nets.apply_mlp, {"x": "array"},
      lambda: dict(params=rlviz_nets.init_mlp(_jax_key(0), sizes=(4, 3, 1)), x=np.zeros((2, 4)))),
    S("nets.predict_values", rlviz_nets.predict_values, {"states": "array"},
      lambda: dict(params=rlviz_nets.init_mlp(_jax_key(0), sizes=(4, 3, 1)), states=np.zeros((2, 4)))),
    S("nets.value_loss", rlviz_nets.value_loss, {"states": "array", "targets": "array"},
      lambda: dict(params=rlviz_nets.init_mlp(_jax_key(0), sizes=(4, 3, 1)), states=np.zeros((3, 4)),
                   targets=np.ones(3))),
    S("nets.value_loss_grad", rlviz_nets.value_loss_grad, {"states": "array", "targets": "array"},
      lambda: dict(params=rlviz_nets.init_mlp(_jax_key(0), sizes=(4, 3, 1)), states=np.zeros((3, 4)),
                   targets=np.ones(3))),
    S("nets.fit_value", rlviz_nets.fit_value,
      {"states": "array", "targets": "array", "epochs": "count", "batch_size": "count", "learning_rate": "pos"},
      lambda: dict(params=rlviz_nets.init_mlp(_jax_key(0), sizes=(4, 3, 1)), states=np.zeros((4, 4)),
                   targets=np.ones(4), key=_jax_key(1), epochs=2, batch_size=2, learning_rate=1e-2),
      huge=("epochs", "batch_size")),
    S("cartpole.rollout", cartpole_env.rollout,
      {"n_envs": "count", "n_steps": "count", "rng": "rng", "start_states": "array", "max_episode_steps": "count"},
      lambda: dict(policy=_cartpole_policy, n_envs=2, n_steps=5, rng=np.random.default_rng(0),
                   start_states=np.zeros((2, 4))), huge=("n_envs", "n_steps", "max_episode_steps")),
    S("cartpole.episode_returns", cartpole_env.episode_returns,
      {"start_states": "array", "gamma": "prob", "rng": "rng", "horizon": "count"},
      lambda: dict(policy=_cartpole_policy, start_states=np.zeros((2, 4)), gamma=0.9, rng=np.random.default_rng(0),
                   horizon=5), huge=("horizon",)),
    S("cartpole.ground_truth_values", cartpole_truth.ground_truth_values,
      {"states": "array", "gamma": "prob", "n_rollouts": "count", "rng": "rng", "horizon": "count"},
      lambda: dict(policy=_cartpole_policy, states=np.zeros((2, 4)), gamma=0.9, n_rollouts=2,
                   rng=np.random.default_rng(0), horizon=5), huge=("n_rollouts", "horizon")),
    S("cartpole.sample_start_states", cartpole_env.sample_start_states, {"n": "count", "rng": "rng"},
      lambda: dict(n=3, rng=np.random.default_rng(0)), huge=("n",)),
    S("check_fit_beats_its_labels", cartpole_claims.check_fit_beats_its_labels,
      {"network_errors": "array", "label_errors": "array", "constant_errors": "array", "z": "pos"},
      lambda: dict(network_errors=np.array([10.0, 12.0, 9.0]), label_errors=np.array([600.0, 500.0, 700.0]),
                   constant_errors=np.array([150.0, 160.0, 170.0])), claim=True),
    S("check_network_lowest_at_every_seed", cartpole_claims.check_network_lowest_at_every_seed,
      {"errors": "array", "n_episodes": "array"},
      lambda: dict(errors=np.array([[[1.0, 2.0]], [[3.0, 4.0]]]), methods=("network", "linear"),
                   n_episodes=np.array([100.0]), from_episodes=30), claim=True),
    S("check_bootstrap_error_shrinks", cartpole_claims.check_bootstrap_error_shrinks,
      {"squared_errors": "array", "z": "pos"},
      lambda: dict(squared_errors=np.array([[2500.0, 2300.0, 2400.0], [400.0, 440.0, 360.0]])), claim=True),
    S("check_lambda_return_is_a_mixture", cartpole_claims.check_lambda_return_is_a_mixture,
      {"direct": "array", "mixture": "array", "weights": "array", "rtol": "pos"},
      lambda: dict(direct=1.0, mixture=1.0, weights=np.array([0.5, 0.5])), claim=True),
    # --- lesson 09: rlviz.cartpole.actor_critic and its claims (rlviz.claims.cartpole_actor_critic) ---
    S("cartpole_ac.action_probabilities", cartpole_ac.action_probabilities, {"theta": "array", "states": "array"},
      lambda: dict(theta=np.ones((2, 5)), states=np.zeros((3, 4)))),
    S("cartpole_ac.sample_batch", cartpole_ac.sample_batch, {"theta": "array", "n_episodes": "count", "rng": "rng"},
      lambda: dict(theta=np.zeros((2, 5)), n_episodes=2, rng=np.random.default_rng(0)), huge=("n_episodes",)),
    S("cartpole_ac.policy_gradient", cartpole_ac.policy_gradient, {"theta": "array", "advantages": "array"},
      lambda: dict(theta=np.zeros((2, 5)),
                   batch=cartpole_ac.sample_batch(np.zeros((2, 5)), n_episodes=1, rng=np.random.default_rng(0)),
                   advantages=np.ones(len(cartpole_ac.sample_batch(np.zeros((2, 5)), n_episodes=1,
                                                                   rng=np.random.default_rng(0)).rewards)))),
    S("cartpole_ac.batch_advantages", cartpole_ac.batch_advantages, {"gamma": "prob"},
      lambda: dict(batch=cartpole_ac.sample_batch(np.zeros((2, 5)), n_episodes=2, rng=np.random.default_rng(0)),
                   method="reinforce_baseline", gamma=0.9)),
    S("cartpole_ac.evaluate_policy", cartpole_ac.evaluate_policy,
      {"theta": "array", "n_episodes": "count", "seed": "seed", "greedy": "flag"},
      lambda: dict(theta=np.zeros((2, 5)), n_episodes=1, seed=0), huge=("n_episodes",)),
    S("mean_interval", cartpole_ac_claims.mean_interval, {"curves": "array", "confidence": "prob"},
      lambda: dict(curves=np.array([[1.0, 2.0], [3.0, 4.0]]))),
    S("difference_interval", cartpole_ac_claims.difference_interval,
      {"first": "array", "second": "array", "confidence": "prob"},
      lambda: dict(first=np.array([[1.0, 2.0], [3.0, 4.0]]), second=np.array([[0.0, 1.0], [1.0, 0.0]]))),
    S("familywise_confidence", cartpole_ac_claims.familywise_confidence,
      {"n_comparisons": "count", "confidence": "prob"}, lambda: dict(n_comparisons=3)),
    S("check_first_learns_more", cartpole_ac_claims.check_first_learns_more, {"first": "array", "second": "array"},
      lambda: dict(first=np.array([[300.0, 310.0], [305.0, 290.0]]), second=np.array([[10.0, 12.0], [11.0, 9.0]])),
      claim=True),
    S("check_no_detected_difference", cartpole_ac_claims.check_no_detected_difference,
      {"first": "array", "second": "array"},
      lambda: dict(first=np.array([[10.0, 12.0], [11.0, 9.0]]), second=np.array([[11.0, 10.0], [9.0, 12.0]])),
      claim=True),
    S("check_solves_cartpole", cartpole_ac_claims.check_solves_cartpole,
      {"returns": "array", "threshold": "pos", "n_episodes": "count"},
      lambda: dict(returns=np.full(100, 500.0)), claim=True, huge=("n_episodes",)),
    # --- lesson 11's checks that rerun the learners (rlviz.claims.clutch) ---
    S("check_stored_rows_reproduce", clutch_claims.check_stored_rows_reproduce,
      {"stored": "mapping", "rows": "rows", "seed": "seed", "gamma": "prob", "block": "count", "n_blocks": "count"},
      lambda: dict(stored={"PG": _ablation_table()}, rows=(AblationRow("PG", {}),), seed=0, block=2, n_blocks=1),
      claim=True),
    S("check_row_is_learner", clutch_claims.check_row_is_learner,
      {"row": "rows", "learner": "choice", "n_runs": "count", "seed": "seed", "n_epochs": "count", "gamma": "prob"},
      lambda: dict(row=AblationRow("PG", {}), learner="pg", n_runs=2, seed=0, n_epochs=2), claim=True,
      huge=("n_runs",)),
    S("check_first_step_rates", clutch_claims.check_first_step_rates,
      {"history": "record", "alpha": "pos", "alpha_sigma": "pos", "min_runs": "count"},
      lambda: dict(history=_stepped_pg_run(), alpha=0.4, alpha_sigma=0.1), claim=True),
    S("check_every_step_rates", clutch_claims.check_every_step_rates,
      {"history": "record", "alpha": "pos", "alpha_sigma": "pos", "min_steps": "count"},
      lambda: dict(history=_stepped_pg_run(), alpha=0.4, alpha_sigma=0.1), claim=True),
    # --- the CartPole recording read back (rlviz.streams.cartpole) ---
    S("recorded_steps", cartpole_streams.recorded_steps, {"path": "path"}, lambda: dict(path=_cartpole_recording())),
    # --- the claims' other checks and the functions they use (rlviz.claims) ---
    S("check_reaches_target_first", cartpole_ac_claims.check_reaches_target_first,
      {"first": "interval", "second": "interval", "names": "text"},
      lambda: dict(first=(100.0, 80.0, 120.0), second=(300.0, 250.0, 350.0), names=("first", "second")),
      claim=True, aliases={"names": ("names", "first", "second")}),
    S("check_engagement_rules", clutch_claims.check_engagement_rules, {"touch": "record", "clamp": "record"},
      _rule_landscapes, claim=True, inf_ok=ET),
    S("white_noise_roughness", clutch_claims.white_noise_roughness,
      {"nominal": "unit_array", "sigma_u": "pos", "clip": "array"},
      lambda: dict(nominal=np.r_[np.ones(3), np.full(7, 0.3)], sigma_u=0.05, clip=(0.0, 1.0))),
    S("white_noise_rms", clutch_claims.white_noise_rms, {"nominal": "unit_array", "sigma_u": "pos", "clip": "array"},
      lambda: dict(nominal=np.r_[np.ones(3), np.full(7, 0.3)], sigma_u=0.05, clip=(0.0, 1.0))),
    S("relative_noise_ratio_interval", clutch_claims.relative_noise_ratio_interval,
      {"comparison": "record", "level": "prob", "n_boot": "count", "seed": "seed"},
      lambda: dict(comparison=_comparison(positive=True), n_boot=50)),
    S("cliff_edge", clutch_model_claims.cliff_edge, {"a": "unit_array", "n_bisect": "count", "above": "pos"},
      lambda: dict(a=np.array([0.9]), n_bisect=8)),
    S("principal_extents", clutch_model_claims.principal_extents, {"points": "array"}, lambda: dict(points=_RIDGE())),
    S("near_best_points", clutch_model_claims.near_best_points, {"landscape": "record", "tolerance": "prob"},
      lambda: dict(landscape=_landscape(), tolerance=0.2), inf_ok=ET),
    S("ridge_holds", clutch_model_claims.ridge_holds, {"points": "array", "min_along": "pos", "min_ratio": "pos"},
      lambda: dict(points=_RIDGE(), min_along=0.2)),
    S("check_ridge", clutch_model_claims.check_ridge,
      {"points": "array", "min_along": "pos", "min_ratio": "pos", "what": "text"},
      lambda: dict(points=_RIDGE(), min_along=0.2, what="the runs"), claim=True),
    S("check_similar_returns", clutch_model_claims.check_similar_returns,
      {"returns": "array", "rel_tol": "prob", "what": "text"},
      lambda: dict(returns=np.array([0.52, 0.53, 0.54]), what="the runs' returns"), claim=True),
    S("smallest_detected_error", lecture_claims.smallest_detected_error,
      {"returns": "array", "z": "pos", "margin": "pos"}, lambda: dict(returns=np.array([0.0, 1.0, 0.0, 1.0]))),
    S("survival_checked_to", lecture_claims.survival_checked_to, {"n_lives": "count", "gamma": "prob", "z": "pos"},
      lambda: dict(n_lives=20_000, gamma=0.5), huge=("n_lives",)),
    S("paired_variance_gap", lecture_claims.paired_variance_gap, {"first": "array", "second": "array"},
      lambda: {k: v for k, v in _paired_estimates().items() if k != "where"}),
    S("check_bias_detected_at", lecture_claims.check_bias_detected_at,
      {"results": "mapping", "components": "index_array"}, _detected_bias, claim=True),
    # --- more of rlviz's top-level API: policies, gradients, MDPs, critics, value estimation ---
    S("softmax_score", rlviz.softmax_score, {"theta": "array", "states": "index_array", "actions": "index_array"},
      lambda: dict(theta=np.zeros((3, 2)), states=np.array([0, 2]), actions=np.array([1, 0]))),
    S("sample_softmax_actions", rlviz.sample_softmax_actions,
      {"theta": "array", "states": "index_array", "rng": "rng"},
      lambda: dict(theta=np.zeros((3, 2)), states=np.array([0, 2]), rng=rng())),
    S("linear_gaussian_mean", rlviz.linear_gaussian_mean, {"weights": "array", "features": "array"},
      lambda: dict(weights=np.array([0.5, -0.2]), features=np.array([[1.0, 0.0], [0.0, 1.0]]))),
    S("linear_gaussian_score", rlviz.linear_gaussian_score,
      {"weights": "array", "features": "array", "actions": "array", "sigma": "pos"},
      lambda: dict(weights=np.array([0.5, -0.2]), features=np.array([[1.0, 0.0], [0.0, 1.0]]),
                   actions=np.array([0.1, 0.2]), sigma=0.5)),
    S("score_weighted_gradient", rlviz.score_weighted_gradient, {"theta": "array", "weights": "array"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), weights=_walk_step_grid())),
    S("total_return_gradient", rlviz.total_return_gradient, {"theta": "array", "gamma": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), gamma=0.9)),
    S("constant_baseline_gradient", rlviz.constant_baseline_gradient,
      {"theta": "array", "gamma": "prob", "baseline": "real"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), gamma=0.9, baseline=0.5)),
    S("value_baseline_gradient", rlviz.value_baseline_gradient, {"theta": "array", "values": "array", "gamma": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), values=np.zeros(4), gamma=0.9)),
    S("n_step_advantage_gradient", rlviz.n_step_advantage_gradient,
      {"theta": "array", "values": "array", "gamma": "prob", "n": "count"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), values=np.zeros(4), gamma=0.9, n=2),
      huge=("n",)),
    S("action_values", rlviz.action_values, {"policy": "prob_array", "gamma": "prob"},
      lambda: dict(mdp=_walk(), policy=np.full((4, 2), 0.5), gamma=0.9)),
    S("advantage_values", rlviz.advantage_values, {"policy": "prob_array", "gamma": "prob"},
      lambda: dict(mdp=_walk(), policy=np.full((4, 2), 0.5), gamma=0.9)),
    S("fit_critic", rlviz.fit_critic,
      {"episodes": "episodes", "n_states": "count", "critic": "choice", "gamma": "prob", "n": "count"},
      lambda: dict(episodes=_tabular_episodes(), n_states=3, critic="n_step", gamma=1.0, n=2), huge=("n",),
      aliases={"episodes": EP}),
    S("critic_advantages", rlviz.critic_advantages, {"values": "array", "gamma": "prob"},
      lambda: dict(episodes=_walk_episodes(), values=np.zeros(4), gamma=0.9)),
    S("actor_gradient", rlviz.actor_gradient, {"theta": "array", "advantages": "array", "gamma": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), advantages=_walk_step_grid(0.5), gamma=0.9)),
    S("instrument_policy", rlviz.instrument_policy, {"practise": "prob", "tv": "prob", "days": "count"},
      lambda: dict(practise=0.5, tv=0.1, days=5)),
    S("death_state_mdp", rlviz.death_state_mdp, {"gamma": "prob"}, lambda: dict(mdp=_walk(), gamma=0.9)),
    S("sample_death_state_returns", rlviz.sample_death_state_returns,
      {"policy": "prob_array", "gamma": "prob", "n_episodes": "count", "rng": "rng", "max_steps": "count"},
      lambda: dict(mdp=_walk(), policy=np.full((4, 2), 0.5), gamma=0.5, n_episodes=5, rng=rng(), max_steps=50)),
    S("batch_monte_carlo_weights", rlviz.batch_monte_carlo_weights,
      {"episodes": "episodes", "features": "array", "gamma": "prob"},
      lambda: dict(episodes=_tabular_episodes(), features=np.eye(3), gamma=1.0), aliases={"episodes": EP}),
    S("batch_n_step_weights", rlviz.batch_n_step_weights,
      {"episodes": "episodes", "features": "array", "gamma": "prob", "n": "count", "method": "choice", "tol": "pos",
       "max_iterations": "count"},
      lambda: dict(episodes=_tabular_episodes(), features=np.eye(3), gamma=1.0, n=2), huge=("n",),
      aliases={"episodes": EP}),
    S("td_prediction_runs", rlviz.td_prediction_runs,
      {"n_states": "count", "gamma": "prob", "alpha": "prob_array", "n": "count", "initial_values": "array",
       "return_history": "flag"},
      lambda: dict(runs=[[([0, 1], [0.0, 1.0])], [([1], [-1.0])]], n_states=2, gamma=1.0, alpha=np.array([0.5, 0.1]),
                   initial_values=np.zeros(2)), huge=("n",)),
    S("n_step_target_errors", rlviz.n_step_target_errors,
      {"values": "array", "state": "count", "true_value": "real", "ns": "index_array", "gamma": "prob"},
      lambda: dict(episodes=_random_walk_episodes(), values=np.linspace(0.0, 1.0, 7), state=3, true_value=0.5,
                   ns=np.array([1, 1000]), gamma=1.0)),
    S("carla_betas", carla_betas, {"rewards": "array", "memory": "count"},
      lambda: dict(rewards=np.array([0.1, 0.5, 0.2]), memory=2)),
    S("block_means", block_means, {"returns": "array", "block": "count"},
      lambda: dict(returns=np.linspace(0.0, 1.0, 12).reshape(6, 2), block=3)),
    S("step_mean_currents", step_mean_currents, {"params": "unit_array", "control_dt": "pos"},
      lambda: dict(params=np.array([[0.5, 0.5]]), control_dt=0.01), huge=("control_dt",)),
    S("smallest_detectable_lead", cmaes_seeds.smallest_detectable_lead,
      {"standard_error": "pos", "level": "prob", "power": "prob"}, lambda: dict(standard_error=0.01)),
    S("detection_power", cmaes_seeds.detection_power, {"lead": "real", "standard_error": "pos", "level": "prob"},
      lambda: dict(lead=0.05, standard_error=0.01)),
    S("detectable_lead_per_seed", cmaes_seeds.detectable_lead_per_seed,
      {"comparison": "record", "level": "prob", "power": "prob"}, lambda: dict(comparison=_cmaes_comparison())),
    S("clamping_hold", rlviz.clutch.landscape.clamping_hold, {"d": "unit_array"}, lambda: dict(d=np.linspace(0.0, 1.0, 5))),
    S("clutch_objective", rlviz.learners.clutch_objective, {"gamma": "prob"}, lambda: dict(gamma=0.5)),
    S("state_aggregation_features", feature_critics.state_aggregation_features,
      {"n_states": "count", "group_size": "count"}, lambda: dict(n_states=6, group_size=2)),
    # --- the loaders of stored results (.npz files; the lessons' own as baselines) ---
    S("load_ablation", ablation.load_ablation, {"path": "npz"}, lambda: dict(path=LESSON_DATA / "ablation.npz")),
    S("load_factorial", ablation.load_factorial, {"path": "npz"},
      lambda: dict(path=LESSON_DATA / "ablation_factorial.npz")),
    S("factorial_settings", ablation.factorial_settings, {"path": "npz"},
      lambda: dict(path=LESSON_DATA / "ablation_factorial.npz")),
    S("load_held_out", held_out.load_held_out, {"path": "npz"}, lambda: dict(path=LESSON_DATA / "held_out.npz")),
    S("cartpole_step_size.load_study", cartpole_step_size.load_study, {"path": "npz"},
      lambda: dict(path=LESSON_DATA / "cartpole_step_size.npz")),
    S("load_solver", cartpole_step_size.load_solver, {"path": "npz"},
      lambda: dict(path=LESSON_DATA / "cartpole_actor_critic.npz")),
    S("step_size.load_study", step_size.load_study, {"path": "npz"},
      lambda: dict(path=LESSON_DATA / "step_size_study.npz")),
    S("read_provenance", provenance.read_provenance, {"path": "npz"}, lambda: dict(path=LESSON_DATA / "cmaes_seeds.npz")),
    S("load_comparison", cmaes_seeds.load_comparison, {"path": "npz"}, lambda: dict(path=LESSON_DATA / "cmaes_seeds.npz")),
    S("load_tradeoff", load_tradeoff, {"path": "npz"}, lambda: dict(path=LESSON_DATA / "gamma_sweep.npz")),
    S("read_summary", reproduction_summary.read_summary, {"path": "npz"},
      lambda: dict(path=LESSON_DATA / "reproduction_summary.npz")),
    # --- more of the computation layer: walk forward, Q gradients, CartPole critics, the clutch's signals ---
    S("walk_forward_state_names", walk_forward.walk_forward_state_names, {"n_positions": "count"},
      lambda: dict(n_positions=3)),
    S("walk_forward_rows", walk_forward.walk_forward_rows, {"n_positions": "count"}, lambda: dict(n_positions=3)),
    S("q_value_gradient", q_value_gradient.q_value_gradient, {"theta": "array", "q": "array", "gamma": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), q=np.ones((4, 2)), gamma=0.9)),
    S("q_value_batch_estimates", q_value_gradient.q_value_batch_estimates,
      {"theta": "array", "q": "array", "gamma": "prob", "batch_size": "count"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), q=np.ones((4, 2)), gamma=0.9, batch_size=1)),
    S("scaled_states", cartpole_critics.scaled_states, {"states": "array"},
      lambda: dict(states=np.linspace(-0.1, 0.1, 12).reshape(3, 4))),
    S("fit_linear_critic", cartpole_critics.fit_linear_critic, {"states": "array", "targets": "array"},
      lambda: dict(states=np.linspace(-0.1, 0.1, 24).reshape(6, 4), targets=np.arange(6.0))),
    S("fit_binned_table", cartpole_critics.fit_binned_table, {"states": "array", "targets": "array", "bins": "count"},
      lambda: dict(states=np.linspace(-0.1, 0.1, 24).reshape(6, 4), targets=np.arange(6.0), bins=2)),
    S("fit_constant_critic", cartpole_critics.fit_constant_critic, {"targets": "array"},
      lambda: dict(targets=np.arange(6.0))),
    S("cartpole_features", cartpole_policy.cartpole_features, {"states": "array"},
      lambda: dict(states=np.zeros((3, 4)))),
    S("fixed_policy_theta", cartpole_policy.fixed_policy_theta, {"beta": "real"}, lambda: dict(beta=1.5)),
    S("action_noise_signals", clutch_exploration.action_noise_signals,
      {"params": "unit_array", "t": "array", "sigma": "pos", "rng": "rng", "n_draws": "count", "current_min": "prob"},
      lambda: dict(params=np.array([0.5, 0.5]), t=np.linspace(0.0, 1.0, 5), sigma=0.05, rng=rng(), n_draws=2)),
    S("parameter_noise_signals", clutch_exploration.parameter_noise_signals,
      {"params": "unit_array", "t": "array", "sigma": "pos", "rng": "rng", "n_draws": "count"},
      lambda: dict(params=np.array([0.5, 0.5]), t=np.linspace(0.0, 1.0, 5), sigma=0.05, rng=rng(), n_draws=2)),
    S("signal_shape", rlviz.clutch.signal.signal_shape, {"params": "unit_array"},
      lambda: dict(params=np.array([0.5, 0.5]))),
    S("step_mean_jacobian", stepwise_pg.step_mean_jacobian, {"params": "unit_array", "control_dt": "pos", "side": "choice"},
      lambda: dict(params=np.array([[0.56, 0.5]]), control_dt=0.01, side="right"), huge=("control_dt",)),
    S("simulate_currents", stepwise_pg.simulate_currents, {"currents": "unit_array", "control_dt": "pos"},
      lambda: dict(currents=np.full((1, 300), 0.3), control_dt=0.01, dt=1e-3), inf_ok=("result[0]",)),
    S("mean_curve_interval", step_size.mean_curve_interval, {"curves": "array", "confidence": "prob", "quantile": "choice"},
      lambda: dict(curves=np.array([[0.0, 0.5, 1.0], [0.0, 0.7, 1.0], [0.0, 0.6, 1.0]]))),
    S("episodes_to_target_interval", step_size.episodes_to_target_interval,
      {"curves": "array", "episodes": "array", "target": "real", "rng": "rng", "n_resamples": "count",
       "confidence": "prob"},
      lambda: dict(curves=np.array([[0.0, 0.5, 1.0], [0.0, 0.7, 1.0], [0.0, 0.6, 1.0]]), episodes=np.array([0.0, 10.0, 20.0]),
                   target=0.55, rng=rng(), n_resamples=20), inf_ok=("result",)),
    S("held_out_means", held_out.held_out_means, {"entry": "mapping"}, lambda: dict(entry=_held_out_entry())),
    S("with_death_row", rlviz.problems.with_death_row, {"policy": "prob_array"},
      lambda: dict(policy=np.full((4, 2), 0.5))),
    # --- more: the reference clutch integrators, sampling, the ablation's statistics, studies ---
    S("simulate_engagement_reference", simulate_engagement_reference,
      {"params": "unit_array", "dt": "pos", "return_traces": "flag"},
      lambda: dict(params=np.array([0.5, 0.5]), dt=1e-2), inf_ok=("result[0]",), huge=("dt",)),
    S("simulate_engagements_stepwise", simulate_engagements_stepwise,
      {"params": "unit_array", "dt": "pos", "chunk_elements": "count"},
      lambda: dict(params=np.array([[0.5, 0.5]]), dt=1e-3), inf_ok=("result[0]",), huge=("dt",)),
    S("sample_episode_batch", rlviz.sampling.sample_episode_batch,
      {"policy": "prob_array", "n_episodes": "count", "rng": "rng", "max_steps": "count"},
      lambda: dict(mdp=_walk(), policy=np.full((4, 2), 0.5), n_episodes=2, rng=rng(), max_steps=50)),
    S("factorial_effects", ablation.factorial_effects,
      {"values": "array", "members": "mask", "n_boot": "count", "level": "prob", "seed": "seed"},
      lambda: dict(values=np.array([[0.1, 0.2, 0.15], [0.3, 0.35, 0.3]]), members=np.array([[False], [True]]),
                   n_boot=20)),
    S("paired_difference", ablation.paired_difference,
      # (not target: one no row reaches gives the documented (-inf, inf), which the sweep reads as non-finite)
      {"table": "mapping", "first": "choice", "second": "choice"},
      lambda: dict(table={"PG": _step_runs(15, 15, 14, 16), "PGPE": _step_runs(3, 3, 4, 4)}, first="PG", second="PGPE",
                   target=0.5, last=5, window=2, n_boot=20)),
    S("undetected_speedup", ablation.undetected_speedup, {"difference": "mapping"},
      lambda: dict(difference=ablation.paired_difference({"PG": _step_runs(15, 15, 14, 16), "PGPE": _step_runs(3, 3, 4, 4)},
                                                         first="PG", second="PGPE", target=0.5, last=5, window=2,
                                                         n_boot=20))),
    S("four_param_start", four_param_start, {"final_ad": "unit_array"},
      lambda: dict(final_ad=np.full((2, 2), 0.5))),
    S("extra_parameter_gain", extra_parameter_gain, {"two": "mapping", "four": "mapping", "last": "count"},
      lambda: dict(two=_history(), four=dict(_history(), returns=np.full((6, 3), 0.5)), last=2)),
    S("rank_learners", rlviz.reproduction.analysis.rank_learners, {"finals": "mapping", "by": "choice"},
      lambda: dict(finals={"cmaes": _final(0.7, 0.8, 0.5), "pgpe": _final(0.6, 0.97, 0.58)}, by="mean")),
    S("matched_current_sigma", matched_current_sigma,
      {"params": "unit_array", "sigma": "pos", "n": "count", "rng": "rng", "control_dt": "pos"},
      lambda: dict(params=np.array([0.5, 0.5]), sigma=0.05, n=20, rng=rng())),
    S("pgpe_gradients", pgpe_gradients,
      {"params": "unit_array", "sigma": "pos", "n": "count", "rng": "rng", "baseline": "real", "gamma": "prob",
       "control_dt": "pos", "symmetric": "flag"},
      lambda: dict(params=np.array([0.5, 0.5]), sigma=0.05, n=4, rng=rng(), baseline=0.3)),
    S("gradient_pool", gradient_pool,
      {"theta": "array", "values": "array", "gamma": "prob", "n": "count", "lambda_": "prob"},
      lambda: dict(episodes=_walk_episodes(), theta=np.zeros((4, 2)), values=np.zeros(4), gamma=0.9), huge=("n",)),
    S("batch_estimates", batch_estimates, {"batch_size": "count", "max_batches": "count"},
      lambda: dict(pool=gradient_pool(_walk_episodes(), np.zeros((4, 2)), np.zeros(4), gamma=0.9),
                   batch_size=1, max_batches=2)),
    S("as_state_values", rlviz.policy_gradient.as_state_values, {"values": "array", "n_states": "count"},
      lambda: dict(values=np.zeros(4), n_states=4)),
    S("rollout_columns", rlviz.episodes.rollout_columns, {"values": "array", "gamma": "prob", "lambda_": "prob"},
      lambda: dict(episodes=_walk_episodes(), values=np.zeros(4), gamma=0.9)),
    # --- more: the multi-stage PG, the ablation's tables, the lecture's studies ---
    S("stepwise_pg_gradients", stepwise_pg.stepwise_pg_gradients,
      {"params": "unit_array", "sigma_u": "pos", "n": "count", "rng": "rng", "baseline": "real", "gamma": "prob",
       "control_dt": "pos", "held": "flag"},
      lambda: dict(params=np.array([0.5, 0.5]), sigma_u=0.05, n=2, rng=rng(), baseline=0.3)),
    S("summarise_rows", ablation.summarise_rows, {"table": "mapping", "target": "real", "block": "count"},
      lambda: dict(table={"PG": _step_runs(15, 15, 14, 16), "PGPE": _step_runs(3, 3, 4, 4)}, target=0.5, last=5,
                   window=2, n_boot=20), inf_ok=("epochs",)),
    S("paired_differences", ablation.paired_differences, {"table": "mapping", "reference": "choice"},
      lambda: dict(table={"PG": _step_runs(15, 15, 14, 16), "PGPE": _step_runs(3, 3, 4, 4)}, reference="PG",
                   target=0.5, last=5, window=2, n_boot=20)),
    S("best_alphas", step_size.best_alphas, {"study": "record"},
      lambda: dict(study=step_size.load_study(LESSON_DATA / "step_size_study.npz"))),
    S("resampled_best_alphas", step_size.resampled_best_alphas, {"study": "record", "rng": "rng", "n_resamples": "count"},
      lambda: dict(study=step_size.load_study(LESSON_DATA / "step_size_study.npz"), rng=rng(), n_resamples=5)),
    S("check_policy", rlviz.check_policy, {"policy": "prob_array"}, lambda: dict(policy=np.full((4, 2), 0.5), mdp=_walk())),
    S("credit_assignment", walk_forward.credit_assignment,
      {"theta": "array", "gamma": "prob", "alpha": "pos", "baseline": "real", "values": "array"},
      lambda: dict(mdp=_walk(), episode=_walk_episodes()[0], theta=np.zeros((4, 2)), gamma=0.9, alpha=0.1,
                   baseline=0.0, values=np.zeros(4))),
    S("learning_curves", rlviz.studies.actor_critic.learning_curves,
      {"seeds": "index_array", "gamma": "prob", "alpha": "pos", "n_episodes": "count", "n_iterations": "count",
       "n": "count"},
      lambda: dict(mdp=_walk(), seeds=np.array([0, 1]), gamma=0.9, alpha=0.1, n_episodes=2, n_iterations=2,
                   methods=("REINFORCE",))),
    S("good_step_credit", rlviz.studies.actor_critic.good_step_credit, {"theta": "array", "gamma": "prob"},
      lambda: dict(mdp=_walk(), episodes=_walk_episodes(), theta=np.zeros((4, 2)), gamma=0.9)),
    # --- more: small checks and CartPole rollouts' targets ---
    S("check_theta", rlviz.policies.check_theta, {"theta": "array"}, lambda: dict(theta=np.zeros((3, 2)))),
    S("as_step_sizes", rlviz.online_td.as_step_sizes, {"alpha": "prob_array"}, lambda: dict(alpha=np.array([0.1, 0.5]))),
    S("first_episode_steps", cartpole_critics.first_episode_steps, {"rollout": "record"},
      lambda: dict(rollout=_cartpole_rollout())),
    S("bootstrapped_targets", cartpole_critics.bootstrapped_targets, {"next_values": "array", "gamma": "prob"},
      lambda: dict(rollout=_cartpole_rollout(), next_values=np.ones((5, 2)), gamma=0.9)),
    S("cartpole_critics.critic_values", cartpole_critics.critic_values, {"states": "array"},
      lambda: dict(critic=cartpole_critics.fit_linear_critic(np.linspace(-0.1, 0.1, 24).reshape(6, 4), np.arange(6.0)),
                   states=np.zeros((3, 4)))),
]
SPEC = {s.name: s for s in SPECS}


# --------------------------------------------------------------------------------------
# bad values by kind
# --------------------------------------------------------------------------------------

NAN, INF = float("nan"), float("inf")
SCALAR_BAD = [NAN, INF, -INF, True, False, 1 + 2j, "0.5", None, np.array([0.5, 0.5]), [0.5]]
BAD = {
    "real": SCALAR_BAD + [1e308, -1e308],
    "pos": SCALAR_BAD + [0.0, -1.0, -1e-300, 1e308],
    "nonneg": SCALAR_BAD + [-1.0, 1e308],
    "prob": SCALAR_BAD + [-0.1, 1.5, 1e308, -1e308],
    "count": [0, -1, 2.5, NAN, INF, True, "3", None, 1 + 0j, np.array([2, 3]), np.array(2.5)],
    "seed": [-1, 2.5, NAN, True, "0", 1 + 0j],
    "flag": ["yes", None, 2, 1.5, "False"],
    "choice": ["no such thing", None, 3, ""],
    "rng": ["rng", 1.5, None],
    "callable": [None, 3, "f"],
    "mapping": [{}, None, [], "results", 3],
    "text": [None, 3, b"bytes", ["a"]],
    # (estimate, low, high) intervals of episodes to a target (+inf: never reached)
    "interval": [None, 3, "interval", (), (1.0, 2.0), (NAN, 80.0, 120.0), (100.0, NAN, 120.0), (100.0, 80.0, NAN),
                 (100.0, 120.0, 80.0), (100.0, -INF, 120.0), (1 + 1j, 80.0, 120.0), ("100", "80", "120"),
                 (True, 80.0, 120.0), (100.0, 80.0, 120.0, 130.0)],
    # lesson 11's ablation rows (rlviz.learners.ablation.AblationRow): not rows, or rows naming no learner
    "rows": [None, 3, "rows", [], {}, ("PG",), (AblationRow("no such row", {}),),
             (AblationRow("PG", {"no_such_switch": True}),), (AblationRow("PG", {"alpha": float("nan")}),)],
    "errors": [None, "errors", 3, (np.zeros(2),), _errors([NAN, 0.0], [1.0, 1.0]), _errors([0.0], [1.0]),
               _errors([], [])],
}


def _notebook_bad():
    return [None, {}, "notebook", 3, {"cells": []}, _figure_notebook("not base64!"),
            _figure_notebook(base64.b64encode(b"GIF89a").decode()), _figure_notebook(_png(5000, 5000))]


def _path_bad():
    secret = _file("secret.txt", "SECRET-BYTES\n")
    return [None, 3, 2.5, b"bytes", FILES / "missing.ipynb", _file("02_link.ipynb", link_to=secret),
            _file("03_text.ipynb", "SECRET-BYTES\n"), _file("04_list.ipynb", "[1, 2]"),
            _file("05_folder.ipynb", folder=True), _binary_file("06_binary.ipynb"), secret]


def _npz_bad():
    """The bad paths, an .npz archive of other arrays and a lone .npy array."""
    other, lone = FILES / "07_other.npz", FILES / "08_array.npy"
    if not other.exists():
        np.savez(other, x=np.zeros(2))
        np.save(lone, np.zeros(2))
    return _path_bad() + [other, lone]


def _binary_file(name):
    path = FILES / name
    path.write_bytes(b"\xff\xfe SECRET-BYTES")
    return path


# The fields of each record a claim check reads (a copy with one of them corrupted is a bad value).
RECORD_FIELDS = {
    "RewardLandscape": ("a", "d", "returns", "engaged", "engagement_time", "velocity", "gamma"),
    "ExplorationComparison": ("params", "sigma_u", "roughness", "gradients"),
    "GradientBiasVariance": ("unbiased", "total_variance"),
    "FinalSignals": ("engagement_time", "velocity", "returns", "time_factor", "velocity_factor"),
    "CrossSection": ("offsets", "returns"),
    "CMAESComparison": ("cmaes_mean", "pgpe_mean"),
    "TrainingHistory": ("params", "returns", "snapshot_epochs", "states"),
    "StepSizeStudy": ("alphas", "selection_curves", "report_curves", "episodes"),
    "CartPoleRollout": ("states", "rewards"),
}


def _nan_first(value):
    """``value`` with its first number NaN (a dict: its first entry's), a bool a string."""
    if isinstance(value, dict):
        key = next(iter(value))
        return {**value, key: _nan_first(value[key])}
    if isinstance(value, (bool, np.bool_)):
        return "yes"
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], dict):  # a run's snapshot states
        return type(value)([_nan_first(value[0])] + list(value[1:]))
    a = np.array(value, dtype=float)
    a.flat[0] = NAN
    return a if a.ndim else NAN


def _record_bad(base):
    """Bad values for a record (a dataclass or named tuple of results, or a list of state dicts)."""
    out = [None, 3, "record", [], {}]
    if isinstance(base, list):
        out.append(base[:-1])
        out += [[{**base[0], key: _nan_first(v)}] + base[1:] for key, v in base[0].items()]
        return out
    for name in RECORD_FIELDS[type(base).__name__]:
        corrupted = _nan_first(getattr(base, name))
        out.append(dataclasses.replace(base, **{name: corrupted}) if dataclasses.is_dataclass(base)
                   else base._replace(**{name: corrupted}))
    return out


def _mask_bad(base):
    base = np.asarray(base)
    return [np.zeros_like(base), base.astype(float), base[..., :-1], "where", [[["x"]]], base.astype(int)]


def _array_bad(base):
    base = np.asarray(base, dtype=float)
    out = []
    for v in (NAN, INF, -INF, 1e308, -1e308):
        a = base.copy()
        a.flat[0] = v
        out.append(a)
    out += [np.full(base.shape, 1e308), base.astype(complex) + 1j, base.astype(str), None,
            np.empty((0,) * max(base.ndim, 1)), np.array(0.5), base[..., np.newaxis],
            base.reshape(-1)[:-1] if base.size > 1 else np.zeros(3), [[["x"]]]]
    return out


def _index_bad(base):
    base = np.asarray(base)
    out = []
    for v in (-1, 10**9):
        a = base.copy()
        a.flat[0] = v
        out.append(a)
    out += [base + 0.5, np.array([NAN] * base.size), base.astype(bool), base.astype(str), None,
            np.empty(0, dtype=int), base.astype(complex)]
    return out


def _extra_bad(kind, base):
    base = np.asarray(base, dtype=float)
    a, b = base.copy(), base.copy()
    if kind in ("pos_array",):
        a.flat[0], b.flat[0] = -1.0, 0.0
        return [a, b]
    if kind in ("unit_array", "prob_array"):
        a.flat[0], b.flat[0] = -0.5, 1.5
        return [a, b]
    return []


def bad_values(spec, arg):
    kind = spec.kinds[arg]
    if kind in BAD:
        values = list(BAD[kind])
        if kind == "count" and arg in spec.huge:
            values += list(HUGE_COUNTS)
        if kind == "pos" and arg in spec.huge:  # a step size: tiny means a huge allocation
            values += [1e-9, 1e-300]
        return values
    base = spec.build().get(arg)
    if kind == "index_array":
        return _index_bad(base)
    if kind == "episodes":
        return _episodes_bad(base)
    if kind == "mask":
        return _mask_bad(base)
    if kind == "record":
        return _record_bad(base)
    if kind == "notebook":
        return _notebook_bad()
    if kind == "path":
        return _path_bad()
    if kind == "npz":
        return _npz_bad()
    return _array_bad(base) + _extra_bad(kind, base)


def _episodes_bad(base):
    states, rewards = base[0]
    out = []
    for v in (NAN, INF, 1e308):
        r = np.asarray(rewards, dtype=float).copy()
        r[0] = v
        out.append([(states, r)] + list(base[1:]))
    out += [[(states, np.full(len(rewards), 1e308))] + list(base[1:]),
            [(np.array([-1] + list(states[1:])), rewards)] + list(base[1:]),
            [(states, np.asarray(rewards)[:-1])] + list(base[1:]),
            [(states, np.asarray(rewards) + 1j)] + list(base[1:]),
            [(np.asarray(states) + 0.5, rewards)] + list(base[1:]),
            [], None, "episodes", [(states,)], [(states, rewards, rewards)]]
    return out


def _label(v):
    if isinstance(v, np.ndarray):
        flat = v.ravel()
        head = ",".join(map(str, flat[:2])) + ("..." if flat.size > 2 else "")
        return f"arr{v.dtype.kind}{list(v.shape)}[{head}]"
    if isinstance(v, list) and len(v) > 1:
        return f"list{len(v)}"
    return repr(v)[:30]


def _cases():
    """One test per (function, argument); it runs every bad value of the argument's kind as its own case."""
    return [pytest.param(spec.name, arg, id=f"{spec.name}-{arg}", marks=[pytest.mark.slow] if spec.slow else [])
            for spec in SPECS for arg in spec.kinds]


CASES = _cases()


@pytest.fixture(scope="module", autouse=True)
def _warm_up():
    """Run every baseline once, outside the per-case alarm: lazy imports (scipy.signal, cma)
    happen here, not inside a timed case."""
    for spec in SPECS:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                spec.fn(**spec.build())
        except Exception:  # noqa: BLE001 - test_baseline_call_is_valid_and_finite reports it
            pass


@pytest.mark.parametrize("name", [s.name for s in SPECS])
def test_baseline_call_is_valid_and_finite(name):
    spec = SPEC[name]
    COUNT["baseline"] += 1
    result = guarded_call(spec.fn, spec.build(), seconds=60)
    assert not _non_finite(result, inf_ok=spec.inf_ok)
    names = _signature_names(spec.fn)
    assert names is None or set(spec.kinds) <= names


def _signature_names(fn):
    """The parameter names of ``fn``, or None if it takes ``**kwargs``."""
    import inspect

    parameters = inspect.signature(fn).parameters.values()
    if any(p.kind is p.VAR_KEYWORD for p in parameters):
        return None
    return {p.name for p in parameters}


@pytest.mark.parametrize(("name", "arg"), CASES)
def test_bad_input(name, arg):
    # Each case gets its own copy of its value, as fresh as a new build: a case that changed
    # its input in place cannot change the next one's.  Every case that does not hold is listed.
    spec = SPEC[name]
    values = bad_values(spec, arg)
    problems = []
    for index, pristine in enumerate(values):
        value = copy.deepcopy(pristine)
        problem = outcome(spec, arg, value)
        if problem is not None:
            problems.append(f"{name}({arg}={_label(pristine)}) [case {index}]: {problem}")
    assert not problems, f"{len(problems)} of {len(values)} cases did not hold:\n" + "\n".join(problems)


# --------------------------------------------------------------------------------------
# counts given as numpy integers or integral 0-d arrays must be accepted
# --------------------------------------------------------------------------------------

ACCEPT = [(s.name, a) for s in SPECS for a, k in s.kinds.items()
          if k == "count" and isinstance(s.build().get(a), int) and not isinstance(s.build().get(a), bool)]


@pytest.mark.parametrize(("name", "arg"), ACCEPT, ids=[f"{n}-{a}" for n, a in ACCEPT])
@pytest.mark.parametrize("wrap", [np.array, np.int64], ids=["0d-array", "np.int64"])
def test_integral_counts_are_accepted(name, arg, wrap):
    spec = SPEC[name]
    value = wrap(spec.build()[arg])
    problem = accepted(spec, arg, value)
    assert problem is None, f"{name}({arg}={value!r}): {problem}"


# --------------------------------------------------------------------------------------
# the cases listed in issue 14 (one per line of its "Inputs" section)
# --------------------------------------------------------------------------------------

def _fresh(name, **overrides):
    spec = SPEC[name]
    return lambda: {**spec.build(), **overrides}


# (function, argument, value, other overrides, mode): mode "error" needs a ValueError or
# TypeError naming the argument; "either" also allows a finite result (the issue's
# "compute these without overflow, or refuse"); a number is the finite result required.
LISTED = [
    # silent NaN or inf from finite input
    ("discounted_returns", "rewards", np.full(4, 1e308),
     dict(gamma=1.0, terminated=np.array([0, 1, 0, 1], bool)), "either"),
    ("gae_advantages", "rewards", np.full(4, 1e308), dict(gamma=1.0, values=np.zeros(4)), "either"),
    ("lambda_returns", "rewards", np.full(4, 1e308), dict(gamma=1.0, values=np.zeros(4), lambda_=1.0),
     "either"),
    ("batch_td_values", "episodes", [(np.array([1, 2, 3]), np.full(3, 1e308))], dict(n_states=5), "either"),
    ("td_prediction", "episodes", [(np.array([1, 2, 3]), np.full(3, 1e308))],
     dict(n_states=5, initial_values=None), "either"),
    ("engagement_reward", "c", 1e308, dict(v=[1e308]), 0.5),
    ("batch_monte_carlo_values", "episodes", [(np.array([1, 2, 3]), np.full(3, 1e308))], dict(n_states=5),
     "either"),
    ("run_experiment(carla)", "alpha", 1e308, dict(n_runs=3, n_epochs=200, n_grid=201), "either"),
    # tol is not checked
    ("batch_td_values(refit)", "tol", NAN, {}, "error"),
    ("batch_td_values(refit)", "tol", -1.0, {}, "error"),
    ("batch_td_values(refit)", "tol", "1e-9", {}, "error"),
    ("batch_td_values(refit)", "tol", None, {}, "error"),
    ("batch_td_values(refit)", "tol", INF, {}, "error"),
    # unbounded allocations
    ("simulate_engagements", "trace_dt", 1e-9, dict(return_traces=True), "error"),
    ("reward_landscape", "n_grid", 10**6, {}, "error"),
    ("CARLA", "n_grid", 10**9, {}, "error"),
    ("run_experiment", "n_runs", 10**9, {}, "error"),
    # complex input
    ("discounted_returns", "rewards", [1 + 5j, 2], dict(gamma=1.0), "error"),
    ("discounted_returns", "rewards", np.array([1 + 5j, 2]), dict(gamma=1.0), "error"),
    ("simulate_engagements", "params", np.array([[0.5 + 1j, 0.5]]), {}, "error"),
    ("WetClutchEnv.step", "action", np.full(4, 0.5 + 1j), {}, "error"),
    # bools and loose types
    ("td_prediction", "alpha", True, {}, "error"),
    ("clutch_signal", "t", True, {}, "error"),
    ("simulate_engagements", "return_traces", "yes", {}, "error"),
    ("simulate_engagements", "return_traces", None, {}, "error"),
    ("simulate_engagements", "return_traces", 2, {}, "error"),
    ("WetClutchEnv", "n_params", 2.0, {}, "error"),
    # errors that name the wrong argument
    ("run_experiment", "snapshot_grid", [NAN, 1.0], {}, "error"),
    ("continue_in_four_params", "final_ad", np.full((2, 2), 1.5), {}, "error"),
    ("epochs_to_reach", "returns", np.full((100, 3), NAN), dict(target=0.5), "error"),
    ("batch_monte_carlo_values", "episodes", [(np.array([0, 1]), np.array([1e308, 1e308]))],
     dict(n_states=3), "either"),
    ("run_cmaes", "n_params", 3, dict(objective=_objective()), "error"),
    ("run_cmaes", "objective", None, {}, "error"),
    # huge n: n_step_returns accepts it, so must these (or all refuse it, clearly)
    ("batch_n_step_values", "n", 10**30, {}, "either"),
    ("td_prediction", "n", 10**30, {}, "either"),
    ("n_step_returns", "n", 10**30, {}, "either"),
    # the learners' public steps
    ("gaussian_pg_step", "sigma", np.zeros((1, 2)), {}, "error"),
    ("gaussian_pg_step", "sigma", np.full((1, 2), -0.1), {}, "error"),
    ("gaussian_pg_step", "sigma_min", NAN, {}, "error"),
    ("gaussian_pg_step", "sigma_min", 1.0, dict(sigma_max=0.5), "error"),
    ("pgpe_symmetric_step", "sigma_max", NAN, {}, "error"),
    ("carla_update", "density", np.zeros(11), dict(action=0.5, beta=0.0), "error"),
    ("carla_update", "density", np.full((1, 11), -1.0), {}, "error"),
    ("carla_update", "beta", np.array([-0.5]), {}, "error"),
    # issue 22: claim checks that passed on no evidence, or ended in a bare numpy error
    ("check_advantage_mean_zero", "advantages", np.full((2, 2), NAN), dict(policy=np.full((2, 2), 0.5)), "error"),
    ("check_sample_mean_matches_value", "returns", [NAN, NAN, 1.0], dict(value=0.3), "error"),
    ("check_sample_mean_matches_value", "returns", [100.0], dict(value=0.3), "error"),
    ("check_gamma_tradeoff", "gammas", [], dict(engagement_time=[], velocity=[]), "error"),
    ("check_gamma_tradeoff", "gammas", [0.5], dict(engagement_time=[1.0], velocity=[1e-3]), "error"),
    ("check_gamma_tradeoff", "engagement_time", [1, 2], dict(gammas=[0.1, 0.5, 0.9], velocity=[3e-3, 1e-3]),
     "error"),
    ("check_halving_gain_below_ln_four_thirds", "velocity", [], {}, "error"),
    ("check_no_bias_detected", "results", {}, {}, "error"),
    ("check_td_is_certainty_equivalence", "certainty_equivalence", np.zeros(4), dict(td=np.zeros(3)), "error"),
    # issue 22: studies that answered from no data or ignored their window
    ("bias_variance(where)", "where", np.zeros((10, 3), bool), dict(estimates=np.full((10, 3), 5.0)), "error"),
    ("final_medians", "last", 21, {}, "error"),
    ("converged_per_run", "last", 7, {}, "error"),
    ("gamma_sweep", "last", 5, {}, "error"),
    # issue 22: sizes with a documented limit (MAX_EPISODES, MAX_NUM_ENVS)
    ("random_walk_batch_study", "n_seeds", 10**9, {}, "error"),
    ("random_walk_rms_errors", "n_runs", 10**9, {}, "error"),
    ("WetClutchVectorEnv", "num_envs", 10**9, {}, "error"),
    # issue 22: the vector env refuses what the single env refuses
    ("WetClutchVectorEnv.step", "actions", np.full((4, 4), True), {}, "error"),
    ("WetClutchVectorEnv.step", "actions", np.full((4, 4), 0.5 + 1j), {}, "error"),
    ("WetClutchVectorEnv.step", "actions", [["0.5"] * 4] * 4, {}, "error"),
    ("WetClutchVectorEnv.step", "actions", [[10**400, 0, 0, 0]] * 4, {}, "error"),
    ("WetClutchEnv.step", "action", ["0.5"] * 4, {}, "error"),
    ("WetClutchEnv.step", "action", [10**400, 0, 0, 0], {}, "error"),
    # claim checks first swept here: values of the right form that are still no evidence
    ("check_reaches_target_first", "first", (100.0, 120.0, 80.0), {}, "error"),
    ("check_bias_detected_at", "components", np.array([[0.5, 0.0], [1.0, 0.0]]), {}, "error"),
]
# Fail on the code this test was written against (issue 14 lists them); strict, so
# that each fix turns its entry into an XPASS failure: then delete the entry here.
LISTED_FAILING_TODAY = {
}

# The issue's "too strict the other way": integral 0-d arrays for n, n_episodes, max_steps.
LISTED_ACCEPT = [
    ("n_step_returns", "n", np.array(2)),
    ("td_prediction", "n", np.array(1)),
    ("sample_episodes", "n_episodes", np.array(2)),
    ("sample_episodes", "max_steps", np.array(50)),
    ("sample_batch", "n_episodes", np.array(2)),
]


def _listed_params():
    params = []
    for i, (name, arg, value, extra, mode) in enumerate(LISTED):
        cid = f"{i}-{name}-{arg}={_label(value)}"
        marks = []
        if i in LISTED_FAILING_TODAY:
            marks.append(pytest.mark.xfail(strict=True, reason=LISTED_FAILING_TODAY[i]))
        if SPEC[name].slow:
            marks.append(pytest.mark.slow)
        params.append(pytest.param(i, id=cid, marks=marks))
    return params


@pytest.mark.parametrize("index", _listed_params())
def test_listed_case(index):
    name, arg, value, extra, mode = LISTED[index]
    spec = dataclasses.replace(SPEC[name], baseline=_fresh(name, **extra))
    problem = outcome(spec, arg, value, mode=mode, part="listed")
    assert problem is None, f"{name}({arg}={_label(value)}, {extra}): {problem}"


@pytest.mark.parametrize(("name", "arg", "value"), LISTED_ACCEPT,
                         ids=[f"{n}-{a}" for n, a, _ in LISTED_ACCEPT])
def test_listed_integral_0d_counts_are_accepted(name, arg, value):
    problem = accepted(SPEC[name], arg, value)
    assert problem is None, f"{name}({arg}={value!r}): {problem}"


# --------------------------------------------------------------------------------------
# the hypothesis sweep: random corruptions of random arguments
# --------------------------------------------------------------------------------------

FAST_SPECS = [s for s in SPECS if not s.slow]
SPECIALS = [NAN, INF, -INF, 1e308, -1e308, 1e300, -0.0, 5e-324]


@st.composite
def corruption(draw):
    spec = draw(st.sampled_from(FAST_SPECS))
    arg = draw(st.sampled_from(sorted(spec.kinds)))
    kind = spec.kinds[arg]
    base = spec.build().get(arg)
    if kind in ("count", "seed"):
        # A count with a documented limit is drawn small or far beyond any limit: sizes in
        # between (e.g. 2000 epochs, the paper's) are valid work that may take longer than
        # CASE_SECONDS, which says nothing about bad input; HUGE_COUNTS and the limits'
        # own tests cover the refusal.
        integers = (st.one_of(st.integers(-10**40, SMALL_COUNT_BOUND), st.integers(10**9, 10**40))
                    if arg in spec.huge else st.integers(-SMALL_COUNT_BOUND, SMALL_COUNT_BOUND))
        value = draw(st.one_of(integers, st.floats(), st.booleans(), st.none(),
                               st.text(max_size=3), st.complex_numbers(max_magnitude=10)))
    elif kind in ("real", "pos", "nonneg", "prob"):
        value = draw(st.one_of(st.floats(), st.sampled_from(SPECIALS), st.integers(-10**30, 10**30),
                               st.booleans(), st.none(), st.text(max_size=3), st.complex_numbers()))
    elif kind in ("mapping", "mask", "errors", "notebook", "path", "text", "record", "rows", "interval", "npz"):
        value = draw(st.sampled_from(bad_values(spec, arg)))
    elif kind in ("flag", "choice", "rng", "callable"):
        value = draw(st.one_of(st.none(), st.integers(-3, 3), st.floats(), st.text(max_size=4)))
    elif kind == "episodes":
        states, rewards = base[0]
        r = np.asarray(rewards, dtype=float).copy()
        r[draw(st.integers(0, len(r) - 1))] = draw(st.one_of(st.sampled_from(SPECIALS), st.floats()))
        value = [(states, r)] + list(base[1:])
    elif kind == "index_array":
        a = np.asarray(base).copy()
        # negative, small, or far out of range: a count in between (thousands of episodes) is valid
        # input that may run for seconds, which says nothing about bad input
        a[draw(st.integers(0, a.size - 1))] = draw(st.one_of(st.integers(-10**6, -1), st.integers(0, SMALL_COUNT_BOUND),
                                                             st.integers(10**6, 10**7)))
        value = a
    else:
        a = np.asarray(base, dtype=float)
        how = draw(st.sampled_from(["element", "scale", "reshape"]))
        if how == "element":
            a = a.copy()
            a.flat[draw(st.integers(0, a.size - 1))] = draw(st.one_of(st.sampled_from(SPECIALS), st.floats()))
        elif how == "scale":
            with np.errstate(all="ignore"):  # building the case is not under test
                    a = a * draw(st.sampled_from([1e308, -1e308, 1e200, 0.0, -1.0, 1e-308]))
        else:
            shape = draw(st.lists(st.integers(0, 4), min_size=0, max_size=3))
            a = np.resize(a, shape) if a.size else np.zeros(shape)
        value = a
    return spec, arg, value


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(case=corruption())
def test_random_corruption(case):
    spec, arg, value = case
    problem = outcome(spec, arg, value, part="hypothesis")
    assert problem is None, f"{spec.name}({arg}={_label(value)}): {problem}"


# --------------------------------------------------------------------------------------
# the vector env agrees with the single env on every bad action
# --------------------------------------------------------------------------------------

def _single_env_bad_actions():
    spec = SPEC["WetClutchEnv.step"]
    return bad_values(spec, "action") + [
        [True, False, True, False], [0.5 + 1j] * 4, ["0.5"] * 4, [10**400, 0, 0, 0], np.full(4, 0.5, dtype=object),
        [0.5, 0.5, 0.5, None], np.zeros(4), np.ones(4)]


def _env_outcome(fn, value):
    """("refused", exception type) or ("accepted", reward); every warning is an error."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            result = fn(value)
    except (ValueError, TypeError) as exc:
        return "refused", type(exc).__name__
    return "accepted", np.round(np.asarray(result[1], dtype=float), 12).tolist()


def test_vector_env_agrees_with_single_env_on_bad_actions():
    # Each bad action of the single env, given to every clutch of a vector env of 3: the same
    # refusal (ValueError or TypeError, naming "actions") or the same reward in every clutch.
    single = WetClutchEnv(n_params=4)
    single.reset(seed=0)
    vector = WetClutchVectorEnv(num_envs=3, n_params=4, autoreset_mode="SameStep")
    vector.reset(seed=0)
    disagree = []
    for value in _single_env_bad_actions():
        COUNT["listed"] += 1
        one = _env_outcome(single.step, copy.deepcopy(value))
        batch = value if isinstance(value, (str, type(None))) else [copy.deepcopy(value)] * 3
        many = _env_outcome(vector.step, batch)
        if one[0] == "accepted" and many[0] == "accepted":
            agree = many[1] == [one[1]] * 3
        else:
            agree = one == many
        if not agree:
            disagree.append(f"{_label(value)}: single {one}, vector {many}")
    assert not disagree, "\n".join(disagree)


# --------------------------------------------------------------------------------------
# every public claim check is swept
# --------------------------------------------------------------------------------------

# Public ``check_*`` functions of rlviz.claims that have no entry in SPECS, as
# ("module.check_name", "the reason, in one line").  Empty: every check is swept.
CLAIM_CHECKS_EXEMPT: tuple = ()


def public_claim_checks() -> dict:
    """Every public ``check_*`` function of the public modules of rlviz.claims, by "module.name"."""
    import importlib
    import inspect
    import pkgutil

    import rlviz.claims

    checks = {}
    for info in pkgutil.iter_modules(rlviz.claims.__path__, "rlviz.claims."):
        if info.name.rsplit(".", 1)[-1].startswith("_"):
            continue
        module = importlib.import_module(info.name)
        names = set(getattr(module, "__all__", ())) | {n for n in vars(module) if not n.startswith("_")}
        for name in sorted(names):
            fn = getattr(module, name, None)
            if name.startswith("check_") and inspect.isfunction(fn) and fn.__module__ == module.__name__:
                checks[f"{module.__name__}.{name}"] = fn
    return checks


def test_every_public_claim_check_is_swept_or_exempt():
    checks = public_claim_checks()
    swept = {id(spec.fn) for spec in SPECS}
    exempt = dict(CLAIM_CHECKS_EXEMPT)
    assert len(exempt) == len(CLAIM_CHECKS_EXEMPT), "a check is exempted twice"
    missing = sorted(name for name, fn in checks.items() if id(fn) not in swept and name not in exempt)
    assert not missing, ("public claim checks with neither a Spec in SPECS nor an entry in CLAIM_CHECKS_EXEMPT: "
                         + ", ".join(missing))
    for name, reason in exempt.items():
        assert name in checks, f"CLAIM_CHECKS_EXEMPT names {name}, which is no public claim check"
        assert id(checks[name]) not in swept, f"{name} is swept: delete its exemption"
        assert isinstance(reason, str) and reason.strip() and "\n" not in reason, f"{name}: give a one-line reason"


def _module(spec) -> str:
    return spec.module or getattr(spec.fn, "__module__", "?")


def cases_per_module() -> dict:
    """How many sweep, accept and listed cases the tables hold, per public module (without hypothesis)."""
    counts: dict = {}
    for spec in SPECS:
        n = sum(len(bad_values(spec, arg)) for arg in spec.kinds) + 1  # + the baseline
        counts[_module(spec)] = counts.get(_module(spec), 0) + n
    for name, arg in ACCEPT:
        counts[_module(SPEC[name])] = counts.get(_module(SPEC[name]), 0) + 2
    for name, *_ in LISTED + LISTED_ACCEPT:
        counts[_module(SPEC[name])] = counts.get(_module(SPEC[name]), 0) + 1
    return dict(sorted(counts.items()))


def test_case_count(capsys):
    """Runs last: print how many cases this module checked and how many did not hold.

    With ``RLVIZ_BAD_INPUTS_REPORT=path`` the cases that did not hold are also
    written there, one per line (function, argument, value, outcome; tab-separated).
    """
    total = sum(COUNT.values())
    parts = ", ".join(f"{n} {k}" for k, n in COUNT.items())
    with capsys.disabled():
        print(f"\n[test_bad_inputs] {total} cases checked ({parts}); "
              f"{len(FINDINGS)} outside hypothesis did not hold")
        print("[test_bad_inputs] cases in the tables per module: "
              + ", ".join(f"{m} {n}" for m, n in cases_per_module().items()))
    path = os.environ.get("RLVIZ_BAD_INPUTS_REPORT")
    if path:
        with open(path, "w") as report:
            report.write("".join(line + "\n" for line in FINDINGS))
    assert total > 0


# Functions whose sizes have no documented limit: their counts are swept only up to
# SMALL_COUNT_BOUND in the hypothesis sweep, never with HUGE_COUNTS.
NO_DOCUMENTED_LIMIT = sorted({f"{s.name}.{a}" for s in SPECS for a, k in s.kinds.items()
                              if k == "count" and a not in s.huge})
assert math.isfinite(CASE_SECONDS)
