"""The benchmark harness: ratios against a baseline, measured side by side.

A case pairs a *candidate* (rlviz code) with a *baseline* (a reference that the
issue names: scipy.signal.lfilter, a plain Python loop, the simulator alone, or
a fixed budget).  The two are timed alternately, round after round, in the same
process, so that a busy shared machine slows both alike; the ratio of their
medians is what is reported and compared with the case's target.

A baseline may also be a fixed time budget in seconds (``budget_s``), for the
targets an issue states in absolute terms (a slider redraw under 100 ms); those
are reported as the ratio of the measured time to the budget.

A case of ``metric="memory"`` compares sizes instead of times: its candidate and
baseline each *return* a number of bytes (a kernel's peak resident memory), measured
in turn, round after round, and the ratio of the medians is reported the same way.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from typing import Callable


@dataclasses.dataclass
class Case:
    """One benchmark case.

    Attributes
    ----------
    name : str
        What is measured, as printed.
    candidate : callable
        The rlviz code under test, called with no arguments.
    baseline : callable or None
        The reference, called with no arguments; None when ``budget_s`` is set.
    max_ratio : float
        The target: candidate time / baseline time (or / budget) must not exceed it.
    budget_s : float or None
        A fixed time budget in seconds used instead of a baseline.
    per : int
        Divides both times before printing (e.g. the number of engagements), so that
        the printed times read "per item"; the ratio is unaffected.
    setup : callable or None
        Called once before timing (e.g. to warm caches or build inputs).
    rounds : int
        Number of alternating rounds.
    metric : {"time", "memory"}
        ``"time"``: the calls are timed.  ``"memory"``: each call returns a size in bytes, which is
        compared instead (no warm-up call: a size does not depend on caches).
    """

    name: str
    candidate: Callable[[], object]
    baseline: Callable[[], object] | None = None
    max_ratio: float = 1.0
    budget_s: float | None = None
    per: int = 1
    setup: Callable[[], object] | None = None
    rounds: int = 7
    metric: str = "time"


def _time_once(fn: Callable[[], object]) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def run_case(case: Case) -> dict:
    """Time ``case`` and return a dict with medians, the ratio and the verdict."""
    if (case.baseline is None) == (case.budget_s is None):
        raise ValueError(f"case {case.name!r} needs exactly one of baseline and budget_s")
    if case.metric not in ("time", "memory"):
        raise ValueError(f"case {case.name!r}: metric must be 'time' or 'memory'; got {case.metric!r}")
    if case.metric == "memory":
        if case.baseline is None:
            raise ValueError(f"case {case.name!r}: a memory case needs a baseline")
        cand, base = [], []
        for _ in range(case.rounds):
            cand.append(float(case.candidate()))
            base.append(float(case.baseline()))
        m_cand, m_base = statistics.median(cand), statistics.median(base)
        return {"name": case.name, "candidate_s": m_cand, "baseline_s": m_base, "ratio": m_cand / m_base,
                "max_ratio": case.max_ratio, "ok": m_cand / m_base <= case.max_ratio, "kind": "memory"}
    if case.setup is not None:
        case.setup()
    # One untimed call of each warms caches and imports.
    case.candidate()
    if case.baseline is not None:
        case.baseline()
    cand, base = [], []
    for _ in range(case.rounds):
        cand.append(_time_once(case.candidate))
        if case.baseline is not None:
            base.append(_time_once(case.baseline))
    t_cand = statistics.median(cand)
    t_base = statistics.median(base) if base else case.budget_s
    ratio = t_cand / t_base
    return {
        "name": case.name,
        "candidate_s": t_cand / case.per,
        "baseline_s": t_base / case.per,
        "ratio": ratio,
        "max_ratio": case.max_ratio,
        "ok": ratio <= case.max_ratio,
        "kind": "budget" if case.budget_s is not None else "baseline",
    }


def format_row(result: dict) -> str:
    def fmt(seconds: float) -> str:
        if seconds >= 1:
            return f"{seconds:8.3f} s "
        if seconds >= 1e-3:
            return f"{seconds * 1e3:8.3f} ms"
        return f"{seconds * 1e6:8.3f} us"

    verdict = "ok  " if result["ok"] else ("OVER" if result["kind"] == "memory" else "SLOW")
    if result["kind"] == "memory":
        return (f"{verdict} {result['ratio']:9.3f}x (target <= {result['max_ratio']:g}x)  "
                f"rlviz {result['candidate_s'] / 2 ** 20:8.1f} MB  baseline {result['baseline_s'] / 2 ** 20:8.1f} MB  "
                f"{result['name']}")
    against = "budget  " if result["kind"] == "budget" else "baseline"
    return (
        f"{verdict} {result['ratio']:9.3f}x (target <= {result['max_ratio']:g}x)  "
        f"rlviz {fmt(result['candidate_s'])}  {against} {fmt(result['baseline_s'])}  {result['name']}"
    )
