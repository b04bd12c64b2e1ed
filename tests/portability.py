"""Run the lessons and the claim tests as if on other CPUs, and print what passed where.

    python tests/portability.py            # every setting this CPU supports (about 5 min each)
    python tests/portability.py --only Sandybridge SkylakeX "numpy without AVX-512"

`make test-portability` runs it.  It is a check to run before resolving an issue that
touches numbers; `make test` and CI keep the machine's own settings.

One machine can act like others in the two places where numpy's results depend on the
CPU:

- the BLAS (matrix products, eigendecompositions; CMA-ES computes through them):
  ``OPENBLAS_CORETYPE`` makes OpenBLAS use another CPU's kernels, which sum in other
  orders;
- numpy's own SIMD loops for exp, log and power: ``NPY_DISABLE_CPU_FEATURES`` switches
  off AVX-512 or AVX2, as on a CPU without them; these round differently in the last bit.

Each setting runs, in a fresh pytest process with that environment, every lesson under
nbval (the checked outputs and the claim cells) and ``tests/test_claims_*.py`` (the
claim checks and their counterfactuals, slow ones included); its whole output goes to
``build/portability/SETTING.log``.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (name, environment, CPU flags it needs).  The first keeps the machine's own settings.
SETTINGS = (
    ("this machine", {}, ()),
    ("OpenBLAS Haswell", {"OPENBLAS_CORETYPE": "Haswell"}, ("avx2",)),
    ("OpenBLAS Sandybridge", {"OPENBLAS_CORETYPE": "Sandybridge"}, ("avx",)),
    ("OpenBLAS Nehalem", {"OPENBLAS_CORETYPE": "Nehalem"}, ()),
    ("OpenBLAS Zen", {"OPENBLAS_CORETYPE": "Zen"}, ("avx2",)),
    ("OpenBLAS SkylakeX", {"OPENBLAS_CORETYPE": "SkylakeX"}, ("avx512f",)),
    ("numpy without AVX-512", {"NPY_DISABLE_CPU_FEATURES": "AVX512_SPR AVX512_ICL X86_V4"}, ()),
    ("numpy without AVX2", {"NPY_DISABLE_CPU_FEATURES": "AVX512_SPR AVX512_ICL X86_V4 X86_V3"}, ()),
)


def cpu_flags() -> set[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def run_setting(name: str, environment: dict, targets: list[str], jobs: str) -> tuple[dict, float, str]:
    env = dict(os.environ)        # with no setting: the machine's own, as make test has them
    if environment:
        for variable in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES"):
            env.pop(variable, None)
        env.update(environment)
    command = [sys.executable, "-m", "pytest", "-q", "-n", jobs, "--dist", "loadfile", "--nbval-lax",
               "--nbval-current-env", "-p", "no:cacheprovider", *targets]
    start = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    log = ROOT / "build" / "portability" / (re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_") + ".log")
    log.parent.mkdir(parents=True, exist_ok=True)
    log.write_text(done.stdout + done.stderr)      # the whole run, to read what failed and why
    tail = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else done.stderr.strip()[-200:]
    counts = {word: int(n) for n, word in re.findall(r"(\d+) (passed|failed|errors?|skipped)", tail)}
    failed = [line.split(" ", 1)[1].split(" - ")[0] for line in done.stdout.splitlines()
              if line.startswith(("FAILED", "ERROR"))]
    return counts, seconds, "; ".join(failed)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these settings (names as printed)")
    parser.add_argument("--jobs", default="auto", help="pytest-xdist workers per setting (default: auto)")
    parser.add_argument("targets", nargs="*", help="what to run (default: lessons/ and tests/test_claims_*.py)")
    args = parser.parse_args(argv)
    targets = args.targets or ["lessons"] + sorted(str(p.relative_to(ROOT)) for p in ROOT.glob("tests/test_claims_*.py"))
    flags = cpu_flags()
    chosen = [s for s in SETTINGS if not args.only or s[0] in args.only or s[0].split()[-1] in args.only]
    if not chosen:
        parser.error(f"--only names none of {[s[0] for s in SETTINGS]}")
    rows, ok = [], True
    for name, environment, needs in chosen:
        missing = [flag for flag in needs if flags and flag not in flags]
        if missing:
            rows.append((name, "skipped: this CPU lacks " + ", ".join(missing), "", ""))
            continue
        print(f"running {name} ...", flush=True)
        counts, seconds, failed = run_setting(name, environment, targets, args.jobs)
        bad = counts.get("failed", 0) + counts.get("error", 0) + counts.get("errors", 0)
        ok &= bad == 0 and counts.get("passed", 0) > 0
        rows.append((name, f"{counts.get('passed', 0)} passed, {bad} failed", f"{seconds:.0f} s", failed))
    print()
    print("| setting | result | time | failed |")
    print("|---|---|---:|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
