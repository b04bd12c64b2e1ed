"""The whole reproduction: pieces of work, computed or resumed, then every file written.

:func:`reproduce` is what ``python -m rlviz reproduce`` runs.  Its work is cut
into *pieces*, one per learner and setting (one learner's 25 runs at one gamma),
each saved as soon as it is finished (``runs/<piece>.npz``, with its settings).
A rerun loads the pieces whose settings match and computes only the rest, so an
interrupted run resumes where it stopped, and changing ``--epochs`` (or the
code of the model or a learner: a hash of it is part of the settings)
recomputes what it must.  The derived files (figures, tables, the Rerun recording) are
then rewritten from the pieces; they are deterministic, so a resumed run and
a fresh one write the same bytes (the ``.rrd`` excepted, whose chunks carry ids
that Rerun draws itself; its data are the same).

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
from typing import Callable, Iterable, Sequence

import numpy as np

from rlviz._validation import check_positive_int, check_probability
from rlviz.reproduction import io as rio
from rlviz.reproduction.analysis import summarise_learning
from rlviz.reproduction.four_params import four_param_start
from rlviz.reproduction.lockstep import ExperimentSpec, run_lockstep

__all__ = [
    "LEARNER_CHOICES",
    "PAPER_CAPTIONS",
    "ReproductionSettings",
    "TITLES",
    "learner_labels",
    "load_histories",
    "reproduce",
]

#: Names accepted by ``--learners``: ``run_experiment``'s four and CMA-ES.
LEARNER_CHOICES = ("pg", "pgpe", "mmpgpe", "carla", "cmaes")
#: The clutch paper's learners (candidates for the gamma sweep and the four-parameter study).
PAPER_LEARNERS = ("pg", "pgpe", "mmpgpe", "carla")
#: Learners that can start from a given solution (CARLA's density always starts uniform).
CONTINUABLE = ("pg", "pgpe", "mmpgpe")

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
#: Rows of one simulator call a lockstep group aims for (see :mod:`rlviz.reproduction.lockstep`).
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
        modes = tuple(check_positive_int(k, "n_modes") for k in self.n_modes)
        if not modes:
            raise ValueError("n_modes must hold at least one number of modes")
        object.__setattr__(self, "n_modes", tuple(dict.fromkeys(modes)))
        check_positive_int(self.n_runs, "n_runs")
        check_positive_int(self.n_epochs, "n_epochs")
        gammas = tuple(check_probability(g, "gamma") for g in self.gammas)
        if not gammas:
            raise ValueError("gammas must hold at least one gamma")
        object.__setattr__(self, "gammas", tuple(dict.fromkeys(gammas)))
        if self.n_params not in (2, 4):
            raise ValueError(f"n_params must be 2 or 4; got {self.n_params!r}")
        check_positive_int(self.seed, "seed", minimum=0)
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
        piece_settings = {"format": _FORMAT, "code": _code_fingerprint(), "kind": kind, "label": label, "gamma": gamma,
                          "n_runs": settings.n_runs, "n_epochs": settings.n_epochs, "seed": settings.seed,
                          **(extra_settings or {})}
        pieces.append(_Piece(f"{prefix[kind]}{label}_gamma{gamma:g}", label, gamma, kind, piece_settings))
    return pieces


@functools.lru_cache(maxsize=1)
def _code_fingerprint() -> str:
    """A hash of the code that produces a piece (model, learners, runners).

    Recorded in every piece's settings, so that a rerun after the model or a
    learner has changed recomputes instead of resuming from stale results.
    """
    import rlviz.clutch
    import rlviz.learners

    digest = hashlib.sha256()
    folders = [Path(rlviz.clutch.__file__).parent, Path(rlviz.learners.__file__).parent]
    files = [p for folder in folders for p in sorted(folder.glob("*.py"))]
    files += [Path(__file__).parent / name for name in ("lockstep.py", "cmaes.py")]
    for path in files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _comparison_pieces(settings: ReproductionSettings) -> list[_Piece]:
    gamma = settings.comparison_gamma
    return _pieces(settings, [(label, gamma, "cmaes" if label == "cmaes" else "learner")
                              for label in learner_labels(settings)])


def _arrays_of(runs) -> dict:
    return {"params": runs.params, "engagement_time": runs.engagement_time, "velocity": runs.velocity,
            "returns": runs.returns, "final_center": runs.final_center}


def _save_piece(folder: Path, piece: _Piece, arrays: dict) -> None:
    # The CSV first and the npz last: the npz marks the piece as finished.
    _write_piece_csv(folder / f"{piece.key}.csv", arrays)
    rio.save_piece(folder / f"{piece.key}.npz", arrays, piece.settings)


def _write_piece_csv(path: Path, arrays: dict) -> None:
    params = arrays["params"]
    n_epochs, n_runs, n_params = params.shape
    names = ["a", "d"] if n_params == 2 else ["a", "b", "c", "d"]
    columns = {"epoch": np.repeat(np.arange(1, n_epochs + 1), n_runs), "run": np.tile(np.arange(n_runs), n_epochs)}
    for i, name in enumerate(names):
        columns[name] = params[:, :, i].ravel()
    columns["engagement_time_s"] = arrays["engagement_time"].ravel()
    columns["velocity_m_per_s"] = arrays["velocity"].ravel()
    columns["return"] = arrays["returns"].ravel()
    rio.write_csv(path, columns, formats={"epoch": "%d", "run": "%d"})


def _cmaes_runs(settings: ReproductionSettings, gamma: float, on_epoch, *, n_params: int = 2) -> dict:
    from rlviz.clutch import engagement_return, simulate_engagements
    from rlviz.reproduction.cmaes import run_cmaes

    def evaluate(params):
        t_e, v = simulate_engagements(params)
        return t_e, v, engagement_return(t_e, v, gamma=gamma)

    runs = run_cmaes(evaluate, n_params=n_params, n_runs=settings.n_runs, n_epochs=settings.n_epochs,
                     seed=settings.seed, on_epoch=on_epoch)
    return {"params": runs.params, "engagement_time": runs.engagement_time, "velocity": runs.velocity,
            "returns": runs.returns, "final_center": runs.mean[-1], "sigma": runs.sigma}


class _Work:
    """Loads finished pieces, computes the missing ones in lockstep groups (for speed), reports progress."""

    def __init__(self, folder: Path, settings: ReproductionSettings, progress):
        self.folder = folder
        self.settings = settings
        self.progress = progress

    def ensure(self, pieces: Sequence[_Piece], *, init_means: dict | None = None) -> dict[str, dict]:
        """The arrays of every piece: loaded when saved with the same settings, computed otherwise."""
        done = {}
        missing = []
        for piece in pieces:
            arrays = rio.load_piece(self.folder / f"{piece.key}.npz", piece.settings)
            if arrays is None:
                missing.append(piece)
            else:
                done[piece.key] = arrays
        # CMA-ES pieces run alone; the learners' pieces share simulator calls,
        # about _ROWS_PER_CALL rows each.
        group_size = max(1, _ROWS_PER_CALL // self.settings.n_runs)
        in_lockstep = [p for p in missing if p.kind not in _STANDALONE]
        todo = [in_lockstep[i:i + group_size] for i in range(0, len(in_lockstep), group_size)]
        todo += [[p] for p in missing if p.kind in _STANDALONE]
        for key, arrays in done.items():
            if not (self.folder / f"{key}.csv").is_file():
                _write_piece_csv(self.folder / f"{key}.csv", arrays)
        n_runs, n_epochs = self.settings.n_runs, self.settings.n_epochs
        self.progress.add_total(n_runs * n_epochs * sum(len(members) for members in todo))
        for members in todo:
            names = ", ".join(p.key for p in members)
            finished = [0]

            def on_epoch(epoch, n=len(members), names=names, finished=finished):
                self.progress.advance((epoch - finished[0]) * n * n_runs, label=names)
                finished[0] = epoch

            if members[0].kind in _STANDALONE:
                results = [_cmaes_runs(self.settings, members[0].gamma, on_epoch,
                                       n_params=4 if members[0].kind == "cmaes4" else 2)]
            else:
                specs = [_spec(p.label, p.gamma, n_params=4 if p.kind == "continue4" else 2,
                               init_mean=(init_means or {}).get(p.key),
                               extra=_CONTINUATION_HYPERPARAMETERS if p.kind.startswith("continue") else ())
                         for p in members]
                runs = run_lockstep(specs, n_runs=n_runs, n_epochs=n_epochs, seed=self.settings.seed,
                                    on_epoch=on_epoch)
                results = [_arrays_of(r) for r in runs]
            for piece, arrays in zip(members, results):
                _save_piece(self.folder, piece, arrays)
                done[piece.key] = arrays
        return {piece.key: done[piece.key] for piece in pieces}


class _NoProgress:
    def add_total(self, units): pass
    def advance(self, units, *, label=None): pass
    def close(self): pass


def load_histories(out, settings: ReproductionSettings | None = None) -> dict[str, dict]:
    """The comparison's pieces of a finished reproduction in ``out``, by learner label.

    Only pieces made with ``settings`` (the clutch paper's by default) count; returns an
    empty dict if there are none.
    """
    settings = settings or ReproductionSettings()
    folder = Path(out) / "runs"
    histories = {}
    for piece in _comparison_pieces(settings):
        loaded = rio.load_piece(folder / f"{piece.key}.npz", piece.settings)
        if loaded is not None:
            histories[piece.label] = loaded
    return histories


def _check_out(out) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {str(out)!r} is a file, not a folder")
    return out


def reproduce(out, settings: ReproductionSettings | None = None, *, progress=None,
              log: Callable[[str], None] | None = None) -> list[Path]:
    """Run (or resume) the reproduction and write every file into ``out``.

    Parameters
    ----------
    out : str or Path
        The output folder (created if missing; must not be a file).
    settings : ReproductionSettings, optional
        The clutch paper's settings by default.
    progress : object, optional
        A progress bar with ``add_total(units)``, ``advance(units, label=...)`` and
        ``close()`` (see :class:`rlviz.reproduction.progress.ProgressBar`); none by default.
    log : callable, optional
        Receives one line per file group written.

    Returns
    -------
    list of Path
        The files written, in order.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "results"
    >>> files = reproduce(out, ReproductionSettings(learners=("pgpe",), n_runs=2, n_epochs=10))
    >>> sorted(p.name for p in out.iterdir())
    ['figures', 'reproduction.rrd', 'runs', 'summary.npz', 'table.md']
    """
    settings = settings or ReproductionSettings()
    out = _check_out(out)
    progress = progress or _NoProgress()
    log = log or (lambda line: None)
    runs_folder = out / "runs"
    figures_folder = out / "figures"
    for folder in (out, runs_folder, figures_folder):
        folder.mkdir(parents=True, exist_ok=True)
    rio.remove_stale_parts(out)
    work = _Work(runs_folder, settings, progress)
    written: list[Path] = []

    # The comparison.
    gamma = settings.comparison_gamma
    pieces = _comparison_pieces(settings)
    computed = work.ensure(pieces)
    histories = {piece.label: computed[piece.key] for piece in pieces}
    written += [runs_folder / f"{p.key}{suffix}" for p in pieces for suffix in (".npz", ".csv")]

    # The sweep and the four-parameter study need the best of the clutch paper's learners.
    candidates = [piece.label for piece in pieces if piece.kind == "learner"]
    best = _best_label(histories, candidates) if candidates else None
    sweep = None
    if len(settings.gammas) > 1 and best is not None:
        # The comparison already holds the best learner at its gamma.
        sweep_pieces = _pieces(settings, [(best, g, "learner") for g in settings.gammas if g != gamma])
        sweep = {p.gamma: arrays for p, arrays in zip(sweep_pieces, work.ensure(sweep_pieces).values())}
        if gamma in settings.gammas:
            sweep[gamma] = histories[best]
        written += [runs_folder / f"{p.key}{suffix}" for p in sweep_pieces for suffix in (".npz", ".csv")]
    continued = None
    if settings.n_params == 4:
        continuable = [label for label in candidates if label.rstrip("0123456789") in CONTINUABLE]
        start_label = _best_label(histories, continuable)
        start = histories[start_label]["final_center"]
        start_piece = next(p for p in pieces if p.label == start_label)
        continue_pieces = _pieces(settings, [(start_label, gamma, "continue2"), (start_label, gamma, "continue4")],
                                  extra_settings={"start": start_piece.settings,
                                                  "hyperparameters": dict(_CONTINUATION_HYPERPARAMETERS)})
        init = {continue_pieces[0].key: start, continue_pieces[1].key: four_param_start(start)}
        continued = (start_label, work.ensure(continue_pieces, init_means=init))
        if "cmaes" in settings.learners:
            # For reference: what a black-box optimiser makes of all four parameters from scratch.
            cmaes4 = _pieces(settings, [("cmaes", gamma, "cmaes4")])
            continued[1].update(work.ensure(cmaes4))
            continue_pieces += cmaes4
        written += [runs_folder / f"{p.key}{suffix}" for p in continue_pieces for suffix in (".npz", ".csv")]
    progress.close()

    # Every derived file, from the pieces.
    from rlviz.reproduction import outputs

    written += outputs.write_comparison(out, settings, histories, log=log)
    if sweep is not None:
        written += outputs.write_sweep(out, settings, best, sweep, log=log)
    if continued is not None:
        written += outputs.write_four_params(out, settings, continued[0], histories[continued[0]],
                                             continued[1], log=log)
    written += outputs.write_recording(out, settings, histories, log=log)
    return written


def _best_label(histories: dict, labels: Iterable[str]) -> str:
    """The label with the highest final median return (ties: the first named)."""
    labels = list(labels)
    _, rows = summarise_learning({label: histories[label] for label in labels})
    finals = [row.final.returns for row in rows]
    return labels[int(np.argmax(finals))]
