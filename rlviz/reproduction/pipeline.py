"""The reproduction's computation: pieces of work, computed or resumed.

:func:`compute` is the work of ``python -m rlviz reproduce``
(:func:`rlviz.reproduction.outputs.reproduce` then writes every file from it).  Its work is cut
into *pieces*, one per learner and setting (one learner's 25 runs at one gamma),
each saved as soon as it is finished (``runs/<piece>.npz``, with its settings).
A rerun loads the pieces whose settings match and computes only the rest, so an
interrupted run resumes where it stopped, and changing ``--epochs`` (or the
code of the model or a learner: a hash of it is part of the settings)
recomputes what it must.  A piece that cannot be read back whole (damaged,
truncated, NaN where a number belongs, the wrong shape) is recomputed too.

The experiments are those of Gagliolo et al.,
"Policy search reinforcement learning for automatic wet clutch engagement"
(the clutch paper, section V), and what its conclusion (section VI) leaves for later.

What is computed:

- *the comparison* at the clutch paper's gamma (0.5, or the one gamma given): every
  learner (Gaussian PG, PGPE, multimodal PGPE with 2 and 3 modes, CARLA) and
  CMA-ES, the same seed for all; Figures 7 to 9 for each, the return
  comparison, and the table (:mod:`rlviz.reproduction.analysis`);
- *the gamma sweep* when several gammas are given: the best of the clutch paper's
  learners in the comparison (highest final median return) at every gamma, and
  the trade-off curve (:mod:`rlviz.reproduction.gamma_sweep`);
- *four parameters* when ``n_params`` is 4: that learner continued from its
  converged two-parameter solutions in all four parameters, against the same
  continuation in two (:mod:`rlviz.reproduction.four_params`), and, when CMA-ES
  is among the learners, CMA-ES in all four from scratch for reference.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

import rlviz.clutch
import rlviz.learners
from rlviz._validation import as_count, check_probability
from rlviz.learners.experiment import MAX_ENGAGEMENTS, ExperimentSpec, clutch_objective, run_lockstep
from rlviz.learners.history import TrainingHistory
from rlviz.learners.multimodal_pgpe import MAX_MODES
from rlviz.reproduction import io as rio
from rlviz.reproduction.analysis import summarise_learning
from rlviz.reproduction.cmaes import run_cmaes
from rlviz.reproduction.four_params import four_param_start
from rlviz.reproduction.jobs import run_jobs

__all__ = [
    "LEARNER_CHOICES",
    "PAPER_CAPTIONS",
    "Computed",
    "ReproductionSettings",
    "TITLES",
    "code_fingerprint",
    "compute",
    "learner_labels",
    "load_histories",
]

#: Names accepted by ``--learners``: ``run_experiment``'s four and CMA-ES.
LEARNER_CHOICES = ("pg", "pgpe", "mmpgpe", "carla", "cmaes")
#: The clutch paper's learners (candidates for the gamma sweep and the four-parameter study).
PAPER_LEARNERS = ("pg", "pgpe", "mmpgpe", "carla")
#: Learners that can start from a given solution (CARLA's density always starts uniform).
CONTINUABLE = ("pg", "pgpe", "mmpgpe")
#: Largest root seed (``summary.npz`` keeps it as an unsigned 64-bit integer).
MAX_SEED = 2**64 - 1

TITLES = {
    "pg": "Gaussian policy gradient (PG)",
    "pgpe": "PGPE (unimodal)",
    "mmpgpe2": "multimodal PGPE, 2 modes",
    "mmpgpe3": "multimodal PGPE, 3 modes",
    "carla": "continuous action reinforcement learning automata (CARLA)",
    "cmaes": "CMA-ES",
}

#: The original figures' captions (Gagliolo et al., figures 7 to 9).
PAPER_CAPTIONS = {
    "figure7": "PGPE with 2 (left) and 3 modes (right): Final parameter values for 25 runs, "
               "identifying a region of high reward.",
    "figure8": "PGPE with 2 modes: Performance for 25 runs. Each box corresponds to 100 consecutive "
               "epochs. Top: piston velocity, to be minimized. Center: engagement time, to be minimized. "
               "Bottom: reward, to be maximized.",
    "figure9": "PGPE with 3 modes: Performance for 25 runs, divided in bins of 100 epochs each. Top: "
               "piston velocity, to be minimized. Center: engagement time, to be minimized. Bottom: "
               "reward, to be maximized.",
}

#: Bumped when the content of a piece changes meaning, so old pieces are recomputed.
_FORMAT = 2
#: Rows of one simulator call a lockstep group aims for (see :func:`rlviz.learners.run_lockstep`).
_ROWS_PER_CALL = 128
#: A continuation starts at the solution with the narrowest spread the learners keep (their sigma_min,
#: where converged runs sit) rather than a fresh learner's 0.2: it refines a solution rather than searching
#: the whole square.  The same for the two- and the four-parameter continuation.
_CONTINUATION_HYPERPARAMETERS = (("init_sigma", 0.02),)
#: Pieces computed on their own, not in lockstep groups (CMA-ES batches its own generations).
_STANDALONE = ("cmaes", "cmaes4")


@dataclasses.dataclass(frozen=True)
class ReproductionSettings:
    """What to reproduce (the command line's options).

    Attributes
    ----------
    learners : tuple of str
        From :data:`LEARNER_CHOICES`; ``"mmpgpe"`` runs once per entry of ``n_modes``.
    n_modes : tuple of int
        The multimodal PGPE's numbers of modes (the clutch paper's 2 and 3).
    n_runs, n_epochs : int
        Runs per learner and epochs per run (the clutch paper's 25 and 2000).
    gammas : tuple of float
        One value: the comparison at that gamma.  Several: the comparison at the
        paper's 0.5 and the sweep of the best learner over all of them.
    n_params : int
        2, or 4 to add the four-parameter continuation.
    seed : int
        Root seed of every learner's runs.

    Examples
    --------
    >>> ReproductionSettings(gammas=(0.1, 0.9)).comparison_gamma
    0.5
    >>> ReproductionSettings(learners=("sgd",))
    Traceback (most recent call last):
        ...
    ValueError: unknown learner 'sgd'; choose from pg, pgpe, mmpgpe, carla, cmaes
    """

    learners: tuple = LEARNER_CHOICES
    n_modes: tuple = (2, 3)
    n_runs: int = 25
    n_epochs: int = 2000
    gammas: tuple = (0.5,)
    n_params: int = 2
    seed: int = 0

    def __post_init__(self):
        learners = tuple(self.learners)
        if not learners:
            raise ValueError("learners must name at least one learner")
        for name in learners:
            if name not in LEARNER_CHOICES:
                raise ValueError(f"unknown learner {name!r}; choose from {', '.join(LEARNER_CHOICES)}")
        object.__setattr__(self, "learners", tuple(dict.fromkeys(learners)))
        modes = tuple(as_count(k, "n_modes") for k in self.n_modes)
        if not modes:
            raise ValueError("n_modes must hold at least one number of modes")
        if max(modes) > MAX_MODES:   # checked here, before any worker starts
            raise ValueError(f"n_modes must be at most {MAX_MODES} (rlviz.learners.multimodal_pgpe.MAX_MODES); "
                             f"got {max(modes)}")
        object.__setattr__(self, "n_modes", tuple(dict.fromkeys(modes)))
        n_runs = as_count(self.n_runs, "n_runs")
        n_epochs = as_count(self.n_epochs, "n_epochs")
        if n_runs * n_epochs > MAX_ENGAGEMENTS:
            raise ValueError(f"runs x epochs = {n_runs} x {n_epochs} exceeds the limit of {MAX_ENGAGEMENTS:.0e} "
                             "engagements per learner")
        # + 0.0 makes -0.0 the 0.0 it is (files are named by gamma).
        gammas = tuple(check_probability(g, "gamma") + 0.0 for g in self.gammas)
        if not gammas:
            raise ValueError("gammas must hold at least one gamma")
        object.__setattr__(self, "gammas", tuple(dict.fromkeys(gammas)))
        if self.n_params not in (2, 4):
            raise ValueError(f"n_params must be 2 or 4; got {self.n_params!r}")
        if as_count(self.seed, "seed", minimum=0) > MAX_SEED:
            raise ValueError(f"seed must be at most 2**64 - 1 (it is saved as an unsigned 64-bit integer); "
                             f"got {self.seed}")
        if len(self.gammas) > 1 and not set(self.learners) & set(PAPER_LEARNERS):
            raise ValueError("several gammas sweep the best of the clutch paper's learners: learners must "
                             f"include one of {', '.join(PAPER_LEARNERS)}")
        if self.n_params == 4 and not set(self.learners) & set(CONTINUABLE):
            raise ValueError("four parameters continue a learner from its two-parameter solution: "
                             f"learners must include one of {', '.join(CONTINUABLE)}")

    @property
    def comparison_gamma(self) -> float:
        """The gamma of the comparison: the one given, or the clutch paper's 0.5 for a sweep."""
        return self.gammas[0] if len(self.gammas) == 1 else 0.5


def learner_labels(settings: ReproductionSettings) -> list[str]:
    """The comparison's learners as labelled in files: ``mmpgpe`` becomes ``mmpgpe2``, ``mmpgpe3``, ...

    Examples
    --------
    >>> learner_labels(ReproductionSettings())
    ['pg', 'pgpe', 'mmpgpe2', 'mmpgpe3', 'carla', 'cmaes']
    >>> learner_labels(ReproductionSettings(learners=("mmpgpe", "cmaes"), n_modes=(4,)))
    ['mmpgpe4', 'cmaes']
    """
    labels = []
    for name in settings.learners:
        if name == "mmpgpe":
            labels += [f"mmpgpe{k}" for k in settings.n_modes]
        else:
            labels.append(name)
    return labels


def _spec(label: str, gamma: float, *, n_params: int = 2, init_mean=None, extra=()) -> ExperimentSpec:
    if label.startswith("mmpgpe"):
        hyperparameters = (("n_modes", int(label[len("mmpgpe"):])),) + tuple(extra)
        return ExperimentSpec("mmpgpe", gamma, n_params=n_params, hyperparameters=hyperparameters,
                              init_mean=init_mean)
    return ExperimentSpec(label, gamma, n_params=n_params, hyperparameters=tuple(extra), init_mean=init_mean)


@dataclasses.dataclass(frozen=True)
class _Piece:
    """One unit of saved work."""

    key: str
    label: str
    gamma: float
    kind: str  # "learner", "cmaes", "continue2", "continue4", "cmaes4"
    settings: dict

    @property
    def n_params(self) -> int:
        return 4 if self.kind in ("continue4", "cmaes4") else 2


def _pieces(settings: ReproductionSettings, entries: Sequence[tuple[str, float, str]], *,
            extra_settings: dict | None = None) -> list[_Piece]:
    """The pieces for ``(label, gamma, kind)`` entries.

    A piece's arrays do not depend on which pieces it is simulated beside (the
    learners' runs are independent and the simulator treats every row alone),
    so each piece is saved, resumed and recomputed on its own, and a resumed run
    writes exactly what a fresh run writes.
    """
    prefix = {"learner": "", "cmaes": "", "continue2": "continued_2params_", "continue4": "continued_4params_",
              "cmaes4": "four_params_"}
    pieces = []
    for label, gamma, kind in entries:
        piece_settings = {"format": _FORMAT, "code": code_fingerprint(), "kind": kind, "label": label, "gamma": gamma,
                          "n_runs": settings.n_runs, "n_epochs": settings.n_epochs, "seed": settings.seed,
                          **(extra_settings or {})}
        pieces.append(_Piece(f"{prefix[kind]}{label}_gamma{gamma:g}", label, gamma, kind, piece_settings))
    return pieces


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of the code that produces a piece (model, learners, CMA-ES).

    Recorded in every piece's settings, so that a rerun after the model or a
    learner has changed recomputes instead of resuming from stale results.
    """
    digest = hashlib.sha256()
    folders = [Path(rlviz.clutch.__file__).parent, Path(rlviz.learners.__file__).parent]
    files = [p for folder in folders for p in sorted(folder.glob("*.py"))]
    files += [Path(__file__).parent / "cmaes.py"]
    for path in files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _comparison_pieces(settings: ReproductionSettings) -> list[_Piece]:
    gamma = settings.comparison_gamma
    return _pieces(settings, [(label, gamma, "cmaes" if label == "cmaes" else "learner")
                              for label in learner_labels(settings)])


def _load(folder: Path, piece: _Piece) -> TrainingHistory | None:
    """The saved piece, or None when it is missing, from other settings, or not whole and sound."""
    arrays = rio.load_piece(folder / f"{piece.key}.npz", piece.settings)
    if arrays is None:
        return None
    n_epochs, n_runs, n_params = piece.settings["n_epochs"], piece.settings["n_runs"], piece.n_params
    expected = {"params": (n_epochs, n_runs, n_params), "returns": (n_epochs, n_runs),
                "engagement_time": (n_epochs, n_runs), "velocity": (n_epochs, n_runs),
                "final_center": (n_runs, n_params)}
    for name, shape in expected.items():
        value = arrays.get(name)
        if value is None or value.shape != shape or value.dtype.kind != "f":
            return None
        # inf is a missed engagement's t_e; NaN never belongs in a piece.
        if np.isnan(value).any() or (name != "engagement_time" and not np.isfinite(value).all()):
            return None
    return TrainingHistory.from_arrays(arrays, learner=piece.label, gamma=piece.gamma, seed=piece.settings["seed"])


def _save_piece(folder: Path, piece: _Piece, history: TrainingHistory) -> None:
    # The CSV first and the npz last: the npz marks the piece as finished.
    _write_piece_csv(folder / f"{piece.key}.csv", history)
    rio.save_piece(folder / f"{piece.key}.npz", history.arrays(), piece.settings)


def _write_piece_csv(path: Path, history: TrainingHistory) -> None:
    n_epochs, n_runs, n_params = history.params.shape
    names = ["a", "d"] if n_params == 2 else ["a", "b", "c", "d"]
    columns = {"epoch": np.repeat(np.arange(1, n_epochs + 1), n_runs), "run": np.tile(np.arange(n_runs), n_epochs)}
    for i, name in enumerate(names):
        columns[name] = history.params[:, :, i].ravel()
    columns["engagement_time_s"] = history.engagement_time.ravel()
    columns["velocity_m_per_s"] = history.velocity.ravel()
    columns["return"] = history.returns.ravel()
    rio.write_csv(path, columns, formats={"epoch": "%d", "run": "%d"})


def _compute_group(members: Sequence[_Piece], *, n_runs: int, n_epochs: int, seed: int, init_means: dict,
                   report) -> list[TrainingHistory]:
    """One job of :meth:`_Work.ensure`: a CMA-ES piece alone, or a group of learners' pieces in lockstep."""
    report(0)
    if members[0].kind in _STANDALONE:
        piece = members[0]
        return [run_cmaes(clutch_objective(gamma=piece.gamma), n_params=piece.n_params, n_runs=n_runs,
                          n_epochs=n_epochs, seed=seed, on_epoch=report)]
    specs = [_spec(p.label, p.gamma, n_params=p.n_params, init_mean=init_means.get(p.key),
                   extra=_CONTINUATION_HYPERPARAMETERS if p.kind.startswith("continue") else ())
             for p in members]
    return run_lockstep(specs, n_runs=n_runs, n_epochs=n_epochs, seed=seed, on_epoch=report)


class _Work:
    """Loads finished pieces, computes the missing ones in lockstep groups (for speed), reports progress.

    The groups are independent jobs (:func:`rlviz.reproduction.jobs.run_jobs`): with
    ``workers`` > 1 they run side by side, and each is saved as soon as it is finished.
    """

    def __init__(self, folder: Path, settings: ReproductionSettings, progress, workers: int = 1):
        self.folder = folder
        self.settings = settings
        self.progress = progress
        self.workers = workers

    def ensure(self, pieces: Sequence[_Piece], *, init_means: dict | None = None) -> dict[str, TrainingHistory]:
        """The history of every piece: loaded when saved with the same settings, computed otherwise."""
        done = {}
        missing = []
        for piece in pieces:
            history = _load(self.folder, piece)
            if history is None:
                missing.append(piece)
            else:
                done[piece.key] = history
                if not (self.folder / f"{piece.key}.csv").is_file():
                    _write_piece_csv(self.folder / f"{piece.key}.csv", history)
        # CMA-ES pieces run alone; the learners' pieces share simulator calls,
        # about _ROWS_PER_CALL rows each.
        group_size = max(1, _ROWS_PER_CALL // self.settings.n_runs)
        in_lockstep = [p for p in missing if p.kind not in _STANDALONE]
        todo = [in_lockstep[i:i + group_size] for i in range(0, len(in_lockstep), group_size)]
        todo += [[p] for p in missing if p.kind in _STANDALONE]
        n_runs, n_epochs = self.settings.n_runs, self.settings.n_epochs
        if self.progress is not None and todo:
            self.progress.total = (self.progress.total or 0) + n_runs * n_epochs * len(missing)
            self.progress.refresh()
        jobs = [functools.partial(_compute_group, members, n_runs=n_runs, n_epochs=n_epochs, seed=self.settings.seed,
                                  init_means=dict(init_means or {}))
                for members in todo]
        progress = _GroupProgress(self.progress, todo, n_runs=n_runs, n_epochs=n_epochs)

        def finished(index, results):
            progress.done(index)
            for piece, history in zip(todo[index], results):
                history = dataclasses.replace(history, learner=piece.label)
                _save_piece(self.folder, piece, history)
                done[piece.key] = history

        run_jobs(jobs, workers=self.workers, on_report=progress.report, on_done=finished)
        return {piece.key: done[piece.key] for piece in pieces}


class _GroupProgress:
    """Forwards the epochs each group has done to a tqdm-like bar, naming the groups at work."""

    def __init__(self, bar, groups: Sequence[Sequence[_Piece]], *, n_runs: int, n_epochs: int):
        self.bar, self.n_epochs = bar, n_epochs
        self.names = [", ".join(p.key for p in members) for members in groups]
        self.rows = [len(members) * n_runs for members in groups]
        self.epochs = [0] * len(groups)
        self.working: list[int] = []

    def report(self, index: int, epoch) -> None:
        if self.bar is None:
            return
        if index not in self.working:
            self.working.append(index)
            self._describe()
        self.bar.update((epoch - self.epochs[index]) * self.rows[index])
        self.epochs[index] = epoch

    def done(self, index: int) -> None:
        if self.bar is not None:
            self.report(index, self.n_epochs)
            self.working.remove(index)
            if self.working:  # name only the groups still at work
                self._describe()

    def _describe(self) -> None:
        self.bar.set_description(" | ".join(self.names[i] for i in self.working))


def load_histories(out, settings: ReproductionSettings | None = None) -> dict[str, TrainingHistory]:
    """The comparison's pieces of a finished reproduction in ``out``, by learner label.

    Only pieces made with ``settings`` (the clutch paper's by default) count; returns an
    empty dict if there are none.
    """
    settings = settings or ReproductionSettings()
    folder = Path(out) / "runs"
    histories = {}
    for piece in _comparison_pieces(settings):
        loaded = _load(folder, piece)
        if loaded is not None:
            histories[piece.label] = loaded
    return histories


@dataclasses.dataclass(frozen=True)
class Computed:
    """Everything :func:`compute` produced, for the output files.

    Attributes
    ----------
    histories : dict of label to TrainingHistory
        The comparison, one per learner label.
    sweep_label : str or None
        The learner swept over gamma (the best of the clutch paper's learners), if a sweep ran.
    sweep : dict of gamma to TrainingHistory, or None
    continued_label : str or None
        The learner continued in four parameters, if that study ran.
    continued : dict of piece key to TrainingHistory, or None
        The continuation in two, then four parameters (and CMA-ES in four, from scratch).
    pieces : list of Path
        The piece files (``.npz`` and ``.csv``) that make it up.
    """

    histories: dict
    sweep_label: str | None
    sweep: dict | None
    continued_label: str | None
    continued: dict | None
    pieces: list


def compute(out, settings: ReproductionSettings | None = None, *, progress=None, workers: int = 1) -> Computed:
    """Compute (or resume) every piece of the reproduction into ``out/runs``.

    Parameters
    ----------
    out : str or Path
        The output folder; ``out/runs`` must exist.
    settings : ReproductionSettings, optional
        The clutch paper's settings by default.
    progress : tqdm-like, optional
        A progress bar (``total``, ``update(n)``, ``set_description(text)``, ``refresh()``)
        counting engagements; none by default.
    workers : int, optional
        Processes computing side by side (see :func:`rlviz.reproduction.jobs.run_jobs`): the
        learners' lockstep group and CMA-ES are independent jobs.  The pieces are the same
        bytes for any number.

    Returns
    -------
    Computed
    """
    settings = settings or ReproductionSettings()
    runs_folder = Path(out) / "runs"
    work = _Work(runs_folder, settings, progress, workers=workers)
    files = []

    def piece_files(pieces):
        files.extend(runs_folder / f"{p.key}{suffix}" for p in pieces for suffix in (".npz", ".csv"))

    # The comparison.
    gamma = settings.comparison_gamma
    pieces = _comparison_pieces(settings)
    computed = work.ensure(pieces)
    histories = {piece.label: computed[piece.key] for piece in pieces}
    piece_files(pieces)

    # The sweep and the four-parameter study need the best of the clutch paper's learners.
    candidates = [piece.label for piece in pieces if piece.kind == "learner"]
    best = best_label(histories, candidates) if candidates else None
    sweep = None
    if len(settings.gammas) > 1 and best is not None:
        # The comparison already holds the best learner at its gamma.
        sweep_pieces = _pieces(settings, [(best, g, "learner") for g in settings.gammas if g != gamma])
        sweep = {p.gamma: history for p, history in zip(sweep_pieces, work.ensure(sweep_pieces).values())}
        if gamma in settings.gammas:
            sweep[gamma] = histories[best]
        piece_files(sweep_pieces)
    start_label, continued = None, None
    if settings.n_params == 4:
        continuable = [label for label in candidates if label.rstrip("0123456789") in CONTINUABLE]
        start_label = best_label(histories, continuable)
        start = histories[start_label].final_center
        start_piece = next(p for p in pieces if p.label == start_label)
        continue_pieces = _pieces(settings, [(start_label, gamma, "continue2"), (start_label, gamma, "continue4")],
                                  extra_settings={"start": start_piece.settings,
                                                  "hyperparameters": dict(_CONTINUATION_HYPERPARAMETERS)})
        init = {continue_pieces[0].key: start, continue_pieces[1].key: four_param_start(start)}
        continued = work.ensure(continue_pieces, init_means=init)
        if "cmaes" in settings.learners:
            # For reference: what a black-box optimiser makes of all four parameters from scratch.
            cmaes4 = _pieces(settings, [("cmaes", gamma, "cmaes4")])
            continued.update(work.ensure(cmaes4))
            continue_pieces += cmaes4
        piece_files(continue_pieces)
    return Computed(histories, best if sweep is not None else None, sweep, start_label, continued, files)


def best_label(histories: dict, labels: Iterable[str]) -> str:
    """The label with the highest final median return (ties: the first named)."""
    labels = list(labels)
    n_epochs = min(np.shape(histories[label]["returns"])[0] for label in labels)
    _, rows = summarise_learning({label: histories[label] for label in labels}, last=min(100, n_epochs))
    finals = [row.final.returns for row in rows]
    return labels[int(np.argmax(finals))]
