"""Run every benchmark: ``python -m benchmarks [substring ...]``.

Each module ``benchmarks/bench_*.py`` exposes ``cases()``, returning a list of
:class:`benchmarks._harness.Case`.  Every case prints one line: its ratio
against its baseline (or budget), the target, and both times.  The exit status
is 1 if any case misses its target, so a regression is visible, but nothing in
the test suite depends on timings: this machine is shared and noisy.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from pathlib import Path

from benchmarks._harness import format_row, run_case


def main(argv: list[str]) -> int:
    here = Path(__file__).parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    failures = 0
    for module_name in names:
        module = importlib.import_module(f"benchmarks.{module_name}")
        for case in module.cases():
            if argv and not any(s in case.name or s in module_name for s in argv):
                continue
            result = run_case(case)
            print(format_row(result), flush=True)
            failures += not result["ok"]
    print(f"{failures} case(s) missed their target" if failures else "all cases within target")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
