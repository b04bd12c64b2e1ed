"""Run every benchmark: ``python -m benchmarks [FILTER ...]`` (``--help`` for the options).

Each module ``benchmarks/bench_*.py`` exposes ``cases()``, returning a list of
:class:`benchmarks._harness.Case`.  Every case prints one line: its ratio
against its baseline (or budget), the target, and both times.  The exit status
is 1 if any case misses its target, so a regression is visible, but nothing in
the test suite depends on timings: this machine is shared and noisy.

A filter is a substring of a case's name or of its module's name; a filter
that matches no case is an error (exit status 2), not an empty run.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from pathlib import Path

from benchmarks._harness import format_row, run_case


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description="Time rlviz against its baselines; print one line per case (ratio, target, both times).",
        epilog="Exit status: 0 if every case is within its target, 1 if one misses it, 2 for a filter "
               "that matches no case. Example: python -m benchmarks clutch 'vector env'")
    parser.add_argument("filters", nargs="*", metavar="FILTER",
                        help="run only the cases whose name or module name contains one of these substrings")
    parser.add_argument("--list", action="store_true", help="list the cases (module: name) and exit")
    return parser


def select(cases_by_module: dict, filters) -> tuple[list, list]:
    """The ``(module name, case)`` pairs the filters pick (all without filters), and the filters that pick none."""
    chosen = [(module_name, case) for module_name, cases in cases_by_module.items() for case in cases
              if not filters or any(s in case.name or s in module_name for s in filters)]
    unmatched = [s for s in filters if not any(s in case.name or s in module_name for module_name, case in chosen)]
    return chosen, unmatched


def main(argv: list[str]) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    here = Path(__file__).parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    cases_by_module = {name: importlib.import_module(f"benchmarks.{name}").cases() for name in names}
    selected, unmatched = select(cases_by_module, args.filters)
    if unmatched:
        parser.error(f"no benchmark case matches {', '.join(map(repr, unmatched))} "
                     "(see python -m benchmarks --list)")
    if args.list:
        for module_name, case in selected:
            print(f"{module_name}: {case.name}")
        return 0
    failures = 0
    for _, case in selected:
        result = run_case(case)
        print(format_row(result), flush=True)
        failures += not result["ok"]
    print(f"{failures} case(s) missed their target" if failures else "all cases within target")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
