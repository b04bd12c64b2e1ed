"""The interface every clutch learner shares, and the per-run random streams.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
sections III and IV) poses the engagement as a
*stateless, single-stage* problem: a policy is a probability distribution over
the signal's parameters in :math:`[0, 1]^k`; one epoch draws one parameter
vector, runs one engagement and observes one return; the distribution is then
updated.  Every learner here follows that loop through the same three calls::

    params = learner.sample()      # (n_runs, k), inside [0, 1]
    returns = evaluate(params)     # (n_runs,), one engagement per run
    learner.update(returns)        # the distribution moves

so that experiments, widgets and Rerun streams treat all learners alike.

Independent runs
----------------
A learner holds ``n_runs`` independent runs in one vectorised object.  Each run
owns its own random streams, spawned from one seed with
:meth:`numpy.random.SeedSequence.spawn`: run ``i`` of a 25-run learner draws
exactly the numbers that run ``i`` of a 5-run learner draws, so a run's history
does not depend on how many runs are held beside it (a test checks this).
Each run has one stream per kind of draw (normal, uniform), and draws are
taken from it in blocks, which leaves the numbers unchanged: numpy's
generators give the same sequence whether numbers are drawn one by one or in
blocks.
"""

from __future__ import annotations

import abc
import numbers

import numpy as np

from rlviz._validation import as_real_array, as_count

__all__ = ["MAX_RUNS", "Learner", "RunStreams"]

#: The most runs one learner holds (each has its own random streams, built up front).
MAX_RUNS = 100_000


def check_per_run(values: np.ndarray, name: str, n_runs: int) -> None:
    """Raise unless ``values`` holds one number per run, shape ``(n_runs,)``."""
    if values.shape != (n_runs,):
        raise ValueError(f"{name} must have shape (n_runs,) = ({n_runs},), one value per run; "
                         f"got shape {values.shape}")

# How many epochs' worth of numbers each run draws at once.  Any value gives the
# same numbers (see the module docstring); this one only trades memory for the
# Python overhead of one generator call per run.
_BLOCK_EPOCHS = 256


def _check_n_runs(n_runs) -> int:
    n_runs = as_count(n_runs, "n_runs")
    if n_runs > MAX_RUNS:
        raise ValueError(f"n_runs must be at most {MAX_RUNS} (rlviz.learners.base.MAX_RUNS); got {n_runs}")
    return n_runs


def _check_seed(seed) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (numbers.Integral, np.integer)) or seed < 0:
        raise TypeError(
            f"seed must be a non-negative integer or a numpy.random.SeedSequence, not {seed!r}"
        )
    return np.random.SeedSequence(int(seed))


class RunStreams:
    """Independent random streams for ``n_runs`` runs, spawned from one seed.

    Parameters
    ----------
    seed : int or numpy.random.SeedSequence
        The root seed.  Run ``i`` uses ``SeedSequence(seed).spawn(n_runs)[i]``,
        which does not depend on ``n_runs``.
    n_runs : int
        Number of runs.
    kinds : tuple of str
        The kinds of draw each run needs, each from ``{"normal", "uniform",
        "init"}`` ("init" is uniform, kept for random initial distributions);
        each kind gets its own stream per run, so that adding a kind of draw to
        a learner does not shift the numbers of another kind.

    Examples
    --------
    >>> streams = RunStreams(0, 3, kinds=("normal",))
    >>> streams.draw("normal", 2).shape
    (3, 2)
    >>> bool((RunStreams(0, 5, kinds=("normal",)).draw("normal", 2)[:3]
    ...       == RunStreams(0, 3, kinds=("normal",)).draw("normal", 2)).all())
    True
    """

    _DRAW = {
        "normal": lambda gen, n: gen.standard_normal(n),
        "uniform": lambda gen, n: gen.random(n),
        "init": lambda gen, n: gen.random(n),
    }
    _KIND_INDEX = {"normal": 0, "uniform": 1, "init": 2}

    def __init__(self, seed, n_runs: int, *, kinds: tuple[str, ...]):
        root = _check_seed(seed)
        self.n_runs = _check_n_runs(n_runs)
        for kind in kinds:
            if kind not in self._DRAW:
                raise ValueError(f"kinds must be taken from {sorted(self._DRAW)}; got {kind!r}")
        # Run i's seed is what SeedSequence(seed).spawn(n_runs)[i] would give, built
        # explicitly so that a SeedSequence passed in is not mutated; kind j of run i
        # is that seed's j-th child, with j fixed per kind (not by position in `kinds`).
        self._generators = {}
        for kind in kinds:
            j = self._KIND_INDEX[kind]
            gens = []
            for i in range(self.n_runs):
                run_seed = np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (i,))
                kind_seed = np.random.SeedSequence(run_seed.entropy,
                                                   spawn_key=run_seed.spawn_key + (j,))
                gens.append(np.random.Generator(np.random.PCG64(kind_seed)))
            self._generators[kind] = gens
        self._buffers = {kind: np.empty((self.n_runs, 0)) for kind in kinds}

    def draw(self, kind: str, n: int) -> np.ndarray:
        """Return the next ``n`` numbers of each run's ``kind`` stream, shape ``(n_runs, n)``."""
        buffer = self._buffers[kind]
        if buffer.shape[1] < n:
            block = max(n, _BLOCK_EPOCHS * n)
            fresh = np.stack([self._DRAW[kind](gen, block) for gen in self._generators[kind]])
            buffer = np.concatenate([buffer, fresh], axis=1)
        out, self._buffers[kind] = buffer[:, :n], buffer[:, n:]
        return out


class Learner(abc.ABC):
    """A distribution over signal parameters in ``[0, 1]^k``, for many runs at once.

    Subclasses implement :meth:`_draw` (a new sample), :meth:`_learn` (the
    update from one epoch's returns), :meth:`density` and :attr:`state`.  The
    public loop is ``sample()`` then ``update(returns)``, once per epoch (one
    epoch = one engagement per run).

    Parameters
    ----------
    n_params : int
        Number of signal parameters ``k`` (2 for the paper's (a, d) signal).
    n_runs : int
        Number of independent runs held side by side, at most :data:`MAX_RUNS`.
    seed : int or numpy.random.SeedSequence
        Root seed of the runs' random streams (see :class:`RunStreams`).
    """

    #: The kinds of random draw a learner needs (see :class:`RunStreams`).
    _stream_kinds: tuple[str, ...] = ("normal",)
    #: Short name used by :func:`rlviz.run_experiment` and in titles.
    name: str = ""
    title: str = ""

    def __init__(self, n_params: int = 2, *, n_runs: int = 1, seed=0):
        self.n_params = as_count(n_params, "n_params")
        self.n_runs = _check_n_runs(n_runs)
        self._streams = RunStreams(seed, self.n_runs, kinds=self._stream_kinds + ("init",))
        self._pending: np.ndarray | None = None
        #: Number of updates received so far (= epochs completed).
        self.epoch = 0

    # -- the public loop -------------------------------------------------
    def _initial_means(self, init_mean, n_modes: int | None = None) -> np.ndarray:
        """Initial means ``(n_runs, n_params[, n_modes])`` from a value or ``"random"``.

        ``"random"`` draws each run's means uniformly on [0, 1] from that run's
        own "init" stream; otherwise ``init_mean`` is a scalar or an array
        broadcast to ``(n_runs, n_params[, n_modes])``: the same start for every
        run, or one start per run (e.g. the final parameters of an earlier
        experiment).
        """
        tail = (self.n_params,) if n_modes is None else (self.n_params, n_modes)
        shape = (self.n_runs,) + tail
        if isinstance(init_mean, str):
            if init_mean != "random":
                raise ValueError(f"init_mean must be a number, an array or 'random'; got {init_mean!r}")
            return self._streams.draw("init", int(np.prod(tail))).reshape(shape)
        init = as_real_array(init_mean, "init_mean", ndim_max=len(shape))
        try:
            values = np.broadcast_to(init, shape)
        except ValueError:
            raise ValueError(f"init_mean must broadcast to shape {tail} (every run alike) or "
                             f"{shape} (one start per run); got shape {init.shape}") from None
        if ((values < 0) | (values > 1)).any():
            raise ValueError("init_mean must lie inside [0, 1]")
        return values.astype(float)

    def sample(self) -> np.ndarray:
        """Draw this epoch's parameters, shape ``(n_runs, n_params)``, inside [0, 1].

        Calling ``sample`` again before :meth:`update` returns the same draw, so
        a widget may redraw without consuming random numbers.
        """
        if self._pending is None:
            self._pending = self._draw()
        return self._pending.copy()

    def update(self, returns) -> None:
        """Learn from the returns of the parameters last drawn by :meth:`sample`.

        Parameters
        ----------
        returns : (n_runs,) array_like
            One finite return per run.
        """
        returns = self._check_returns(returns)
        if self._pending is None:
            raise RuntimeError("update() needs a sample: call sample() first, evaluate it, then update()")
        self._learn(self._pending, returns)
        self._pending = None
        self.epoch += 1

    def _check_returns(self, returns) -> np.ndarray:
        returns = as_real_array(returns, "returns", ndim_min=1, ndim_max=1)
        if returns.shape != (self.n_runs,):
            raise ValueError(
                f"returns must have shape (n_runs,) = ({self.n_runs},), one return per run; "
                f"got shape {returns.shape}"
            )
        return returns

    @staticmethod
    def _check_grid(grid) -> np.ndarray:
        grid = as_real_array(grid, "grid", ndim_min=1, ndim_max=1)
        if grid.size < 2:
            raise ValueError(f"grid must have at least 2 points; got {grid.size}")
        return grid

    # -- what subclasses provide ----------------------------------------
    @abc.abstractmethod
    def _draw(self) -> np.ndarray:
        """A fresh sample (n_runs, n_params) inside [0, 1]."""

    @abc.abstractmethod
    def _learn(self, params: np.ndarray, returns: np.ndarray) -> None:
        """Update the distribution given the sample and its returns."""

    @abc.abstractmethod
    def density(self, grid) -> np.ndarray:
        """The marginal density of each parameter on ``grid``, shape ``(n_runs, n_params, len(grid))``."""

    @property
    @abc.abstractmethod
    def state(self) -> dict:
        """A snapshot of the distribution's parameters: a dict of array copies."""

    @property
    @abc.abstractmethod
    def center(self) -> np.ndarray:
        """The distribution's representative parameters (mean or mode), ``(n_runs, n_params)``."""

    def joint_density(self, grid) -> np.ndarray:
        """The density over the first two parameters, ``(n_runs, len(grid), len(grid))``.

        Every learner here factorises over parameters, so the joint density is
        the outer product of the marginals; axis 1 is the second parameter (the
        landscape's rows, d) and axis 2 the first (its columns, a).
        """
        if self.n_params < 2:
            raise ValueError("joint_density needs n_params >= 2")
        marginals = self.density(grid)
        return marginals[:, 1, :, None] * marginals[:, 0, None, :]

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_params={self.n_params}, n_runs={self.n_runs}, epoch={self.epoch})"
