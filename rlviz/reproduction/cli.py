"""The command line: ``python -m rlviz reproduce --out DIR``.

Bad arguments get one line on stderr and exit status 2 (no traceback, no usage
dump), and so does an output folder that cannot be written or that another
run is writing into (checked before any work), or a disk that fills up during
the run (the finished files are whole; a rerun resumes); Ctrl-C stops cleanly with
status 130, leaving only finished files, and the same command resumes.
Progress goes to stderr (a tqdm bar on a terminal, one plain line per task
otherwise), the table and the list of files to stdout.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from tqdm.auto import tqdm

from rlviz.learners.experiment import MAX_ENGAGEMENTS
from rlviz.learners.multimodal_pgpe import MAX_MODES
from rlviz.reproduction import io as rio
from rlviz.reproduction.jobs import available_workers
from rlviz.reproduction.outputs import reproduce
from rlviz.reproduction.pipeline import LEARNER_CHOICES, MAX_SEED, ReproductionSettings

__all__ = ["build_parser", "main"]

PROG = "python -m rlviz reproduce"

_DESCRIPTION = """\
Reproduce the experiments of Gagliolo et al., "Policy search reinforcement
learning for automatic wet clutch engagement" (section V, Figures 7 to 9) on
rlviz's reconstruction of the clutch model, and the studies its conclusion
leaves for later.  With the defaults: every learner (Gaussian PG, PGPE,
multimodal PGPE with 2 and 3 modes, CARLA) and CMA-ES, 25 runs x 2000 epochs at
gamma = 0.5 with learning rate 0.4, as in the clutch paper.

Writes into DIR: figures/ (PNG and SVG), runs/ (per-epoch results, npz and
CSV), table.md, summary.npz and reproduction.rrd (open with `rerun`).  Every
file is written atomically; a rerun of the same command resumes from the
finished runs, and the same seed gives the same files (byte for byte; the
.rrd alone carries ids that Rerun draws itself)."""

_EPILOG = """\
examples:
  python -m rlviz reproduce --out results
  python -m rlviz reproduce --out quick --runs 5 --epochs 300 --learners pgpe mmpgpe
  python -m rlviz reproduce --out sweep --gamma 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9
  python -m rlviz reproduce --out four --params 4"""


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit with status 2."""

    def error(self, message):  # noqa: D401 - argparse's hook
        self.exit(2, f"{self.prog}: error: {message}\n")


def _whole_number(text: str, *, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be > {minimum - 1}, got {value}" if minimum == 1
                                         else f"must be >= {minimum}, got {value}")
    return value


def _positive_int(text: str) -> int:
    return _whole_number(text, minimum=1)


def _seed(text: str) -> int:
    value = _whole_number(text, minimum=0)
    if value > MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be at most 2**64 - 1, got {text}")
    return value


def _modes(text: str) -> int:
    value = _positive_int(text)
    if value > MAX_MODES:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_MODES} modes, got {value}")
    return value


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _negative_numbers_as_values(argv: list[str]) -> list[str]:
    """``-1e-300`` or ``-inf`` as a value: argparse takes them for options (it knows only ``-1`` and ``-.5``).

    A leading space keeps argparse from reading the token as an option; ``float`` and
    ``int`` ignore it, so the option's own check then names it (e.g. "--gamma: must lie in [0, 1]").
    """
    return [f" {token}" if token.startswith("-") and _is_number(token) else token for token in argv]


def _gamma(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}") from None
    if not 0.0 <= value <= 1.0:  # also rejects nan
        raise argparse.ArgumentTypeError(f"must lie in [0, 1], got {text.strip()}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m rlviz reproduce``."""
    parser = _OneLineParser(prog=PROG, description=_DESCRIPTION, epilog=_EPILOG,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output folder; created if missing; must not be a file, nor be written by "
                             "another run at the same time")
    parser.add_argument("--runs", type=_positive_int, default=25, metavar="N",
                        help="independent runs per learner, each from its own random stream (default: 25, "
                             f"the clutch paper's); runs x epochs is at most {MAX_ENGAGEMENTS:.0e}")
    parser.add_argument("--epochs", type=_positive_int, default=2000, metavar="N",
                        help="epochs per run; one epoch is one engagement (default: 2000, the clutch paper's)")
    parser.add_argument("--learners", nargs="+", default=list(LEARNER_CHOICES), metavar="NAME",
                        help="learners to run, names as in rlviz.run_experiment plus cmaes: pg (Gaussian "
                             "policy gradient), pgpe, mmpgpe (multimodal PGPE, once per --modes), carla "
                             "(continuous action reinforcement learning automata), cmaes (CMA-ES, for "
                             "comparison); separate by spaces or commas (default: all)")
    parser.add_argument("--modes", nargs="+", type=_modes, default=[2, 3], metavar="K",
                        help="numbers of modes of the multimodal PGPE, each at most "
                             f"{MAX_MODES} (default: 2 3, the clutch paper's)")
    parser.add_argument("--gamma", nargs="+", type=_gamma, default=[0.5], metavar="G",
                        help="discount of the return R = gamma^t_e * c/(v + c), in [0, 1]; one value runs "
                             "the comparison at that gamma; several run it at the clutch paper's 0.5 and "
                             "sweep the best of the clutch paper's learners over all of them, drawing the "
                             "trade-off curve; a sweep needs one of pg, pgpe, mmpgpe, carla among the "
                             "learners (default: 0.5)")
    parser.add_argument("--params", type=int, choices=(2, 4), default=2,
                        help="2: the clutch paper's two-parameter signal (a, d); 4: also continue the best "
                             "learner from its converged (a, d), b = 0, c = d, in all four parameters (a, b, c, d), "
                             "beside the same continuation in two (default: 2)")
    parser.add_argument("--seed", type=_seed, default=0,
                        help="root seed, 0 to 2**64 - 1; the same seed gives the same files (default: 0)")
    parser.add_argument("--jobs", type=_positive_int, default=available_workers(), metavar="N",
                        help="processes working side by side: the learners and CMA-ES compute at once, then "
                             "the figures are drawn at once; the files are the same for any N (default: the "
                             f"CPU cores this process may use, here {available_workers()})")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _learner_names(values) -> list[str]:
    names = []
    for value in values:
        names += [name.strip().lower() for name in value.split(",") if name.strip()]
    return names


class _PlainLines:
    """tqdm's interface as one plain line per task, for a stderr that is not a terminal (a log, a pipe)."""

    def __init__(self, stream):
        self.stream, self.total, self.n = stream, 0, 0
        self._start = time.perf_counter()

    def refresh(self):
        pass

    def set_description(self, text):
        share = self.n / self.total if self.total else 0.0
        self.stream.write(f"{text}: from {share:.0%} of {self.total} engagements\n")
        self.stream.flush()

    def update(self, n=1):
        self.n += n

    def close(self):
        self.stream.write(f"100% of {self.total} engagements in {time.perf_counter() - self._start:.1f} s\n")
        self.stream.flush()


def _progress(quiet: bool):
    if quiet:
        return None
    if sys.stderr.isatty():
        return tqdm(total=0, unit=" engagements", unit_scale=True, file=sys.stderr, dynamic_ncols=True)
    return _PlainLines(sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m rlviz reproduce`` with ``argv`` (the arguments after ``reproduce``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(_negative_numbers_as_values(sys.argv[1:] if argv is None else list(argv)))

    def fail(message: str) -> int:
        sys.stderr.write(f"{PROG}: error: {message}\n")
        return 2

    names = _learner_names(args.learners)
    unknown = [name for name in names if name not in LEARNER_CHOICES]
    if unknown or not names:
        return fail(f"unknown learner {', '.join(map(repr, unknown)) or 'list'}; "
                    f"choose from {', '.join(LEARNER_CHOICES)}")
    try:
        settings = ReproductionSettings(learners=tuple(names), n_modes=tuple(args.modes), n_runs=args.runs,
                                        n_epochs=args.epochs, gammas=tuple(args.gamma), n_params=args.params,
                                        seed=args.seed)
    except (ValueError, TypeError) as exc:
        return fail(str(exc))
    try:
        out = rio.prepare_folder(args.out)
    except (ValueError, NotADirectoryError) as exc:
        return fail(f"--out: {exc}")

    start = time.perf_counter()
    # After the runs, the figures take a few seconds more: say what is being written.
    log = None if args.quiet else (lambda line: sys.stderr.write(f"wrote {line}\n"))
    try:
        written = reproduce(out, settings, progress=_progress(args.quiet), log=log, workers=args.jobs)
    except rio.FolderLocked as exc:
        return fail(f"--out: {exc}")
    except OSError as exc:
        # A full disk (ENOSPC), a quota, a folder made read-only mid-run: every file is written to a
        # temporary and renamed when complete, so what is there is whole; say so in one line.
        what = exc.strerror or str(exc)
        where = f" ({exc.filename})" if exc.filename else ""
        return fail(f"--out: cannot write: {what}{where}; the finished files in {str(out)!r} are whole: "
                    "make room and run the same command again to resume")
    except KeyboardInterrupt:
        sys.stderr.write(f"\n{PROG}: interrupted; finished runs are saved in {str(out)!r}: "
                         "run the same command again to resume\n")
        return 130
    elapsed = time.perf_counter() - start
    table = out / "table.md"
    if table.is_file():
        print(table.read_text(encoding="utf-8"))
    print(f"wrote {len(set(written))} files to {out} in {elapsed:.1f} s")
    return 0
