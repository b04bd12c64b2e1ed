"""The benchmark runner's command line: help, and filters that must match a case."""

import pytest

from benchmarks.__main__ import main, select
from benchmarks._harness import Case

CASES = {"bench_clutch": [Case("clutch: one epoch", lambda: None, budget_s=1.0),
                          Case("clutch: vector env", lambda: None, lambda: None)],
         "bench_returns": [Case("discounted_returns, 10^6 steps", lambda: None, budget_s=1.0)]}


def test_help_prints_usage_and_runs_nothing(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m benchmarks") and "FILTER" in out and "--list" in out
    assert "within target" not in out


def test_filters_pick_cases_by_their_name_or_module():
    chosen, unmatched = select(CASES, ["vector"])
    assert [case.name for _, case in chosen] == ["clutch: vector env"] and unmatched == []
    chosen, _ = select(CASES, ["bench_returns"])
    assert [module for module, _ in chosen] == ["bench_returns"]
    assert len(select(CASES, [])[0]) == 3


def test_a_filter_that_matches_nothing_is_reported():
    chosen, unmatched = select(CASES, ["clutch", "--hepl", "nosuchcase"])
    assert len(chosen) == 2 and unmatched == ["--hepl", "nosuchcase"]


def test_an_unknown_filter_is_an_error_not_an_empty_run(capsys, monkeypatch):
    import benchmarks.__main__ as runner

    monkeypatch.setattr(runner.pkgutil, "iter_modules", lambda paths: [])
    with pytest.raises(SystemExit) as exit_:
        main(["nosuchcase"])
    assert exit_.value.code == 2
    captured = capsys.readouterr()
    assert "no benchmark case matches 'nosuchcase'" in captured.err
    assert "within target" not in captured.out
