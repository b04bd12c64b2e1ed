"""Continuous action reinforcement learning automata (CARLA), Howell et al. 1997.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
section III-C, eq. (10)) keeps a non-parametric density
:math:`f(a)` over each parameter, stored on an equally spaced grid and
initially uniform.  After each epoch the action taken is reinforced by mixing
the density with a Gaussian bell of fixed width :math:`\\lambda` (the
*spreading rate*) centred on the action, with an amplitude that grows with the
reward, and the result is renormalised:

.. math::

    f_{t+1}(a) = \\gamma_t \\left[f_t(a) + \\beta_t(a_t)\\,\\alpha\\,
        e^{-\\frac12\\left(\\frac{a - a_t}{\\lambda}\\right)^2}\\right]
    \\quad \\forall a \\in \\mathcal{A}                                   \\quad (10)

with :math:`\\gamma_t` the normalising constant.  The amplitude follows
Rodríguez, Grau and Nowé (2011, the clutch paper's reference [5]): the reward relative to the
rewards remembered,

.. math::

    \\beta_t = \\min\\left(1, \\max\\left(0,
        \\frac{r_t - r_\\mathrm{med}}{r_\\mathrm{max} - r_\\mathrm{med}}\\right)\\right).

One automaton per parameter; all of them share the reward.
"""

from __future__ import annotations

import numpy as np

from rlviz import portable_math as pm  # exp and log with the same bits on every CPU

from rlviz._validation import (MAX_PARAMETER, MAX_RETURN, MIN_SIGMA, as_bounded_array, as_count, as_real_array,
                               check_at_most, check_positive, check_sigma)
from rlviz.learners.base import Learner

__all__ = ["CARLA", "MAX_ALPHA", "MAX_GRID", "MAX_MEMORY", "carla_reinforcement", "carla_update", "carla_sample"]

#: The most grid points a CARLA density holds (its memory is n_runs x n_params x n_grid floats).
MAX_GRID = 100_001
#: The most rewards each run of a CARLA remembers (its memory is n_runs x memory floats).
MAX_MEMORY = 100_000
#: The largest bell height: a bell 10^6 times the uniform density already replaces the density in one
#: update; far larger ones overflow (a NaN density).
MAX_ALPHA = 1e6


def carla_reinforcement(returns, memory):
    """The amplitude :math:`\\beta_t` of CARLA's bell from a reward and the rewards remembered.

    Parameters
    ----------
    returns : (n_runs,) array_like
        This epoch's reward :math:`r_t` of each run.
    memory : (n_runs, n) array_like
        The rewards remembered for the comparison, this epoch's included
        (``n >= 1``).  Rewards and memory are at most ``MAX_RETURN`` (1e100,
        :mod:`rlviz._validation`) in magnitude.

    Returns
    -------
    (n_runs,) ndarray
        :math:`\\beta_t \\in [0, 1]`; 0 when :math:`r_\\mathrm{max} = r_\\mathrm{med}`
        (no reward stands out yet).

    Notes
    -----
    .. math::

        \\beta_t = \\min\\left(1, \\max\\left(0,
            \\frac{r_t - r_\\mathrm{med}}{r_\\mathrm{max} - r_\\mathrm{med}}\\right)\\right)

    (Rodríguez, Grau and Nowé 2011, the clutch paper's reference [5]).  A reward at or
    below the median does not reinforce; the best reward remembered gives the
    full bell.

    Examples
    --------
    >>> carla_reinforcement([0.4, 0.1], [[0.0, 0.2, 0.4], [0.0, 0.2, 0.1]]).tolist()
    [1.0, 0.0]
    """
    returns = as_bounded_array(returns, "returns", MAX_RETURN, ndim_min=1, ndim_max=1)
    memory = as_bounded_array(memory, "memory", MAX_RETURN, ndim_min=2, ndim_max=2)
    if memory.shape[1] == 0:
        raise ValueError(f"memory must hold at least one reward per run; got shape {memory.shape}")
    if returns.shape != memory.shape[:1]:
        raise ValueError(f"returns must have shape (n_runs,) = ({memory.shape[0]},), one value per row of "
                         f"memory; got shape {returns.shape}")
    # A spread of a few subnormals can make the ratio overflow to inf: it is then
    # clipped to 1, the value the ratio saturates at anyway.
    with np.errstate(over="ignore"):
        return _reinforcement(returns, memory)


def _median(memory):
    # np.median(memory, axis=1) without its generic machinery (most of its cost on
    # a (25, 100) window): the same partition and the same arithmetic, so the same bits.
    n = memory.shape[1]
    half = n // 2
    if n % 2:
        return np.partition(memory, half, axis=1)[:, half]
    middle = np.partition(memory, (half - 1, half), axis=1)
    return (middle[:, half - 1] + middle[:, half]) / 2


def _reinforcement(returns, memory):
    # carla_reinforcement without the checks, for the learner's inner loop.
    median = _median(memory)
    spread = memory.max(axis=1) - median
    beta = np.divide(returns - median, spread, out=np.zeros_like(spread), where=spread > 0)
    return np.clip(beta, 0.0, 1.0)


def _normalise(density, spacing):
    # The trapezoid rule, which is also the integral of the piecewise-linear
    # density that carla_sample draws from.
    mass = spacing * (density.sum(axis=-1) - 0.5 * (density[..., 0] + density[..., -1]))
    return density / mass[..., None]


def carla_update(density, grid, action, beta, *, alpha=0.4, lambda_=0.02):
    """One CARLA update of the densities (the clutch paper's eq. (10)).

    Parameters
    ----------
    density : (..., n_grid) array_like
        The current density :math:`f_t` on ``grid``.
    grid : (n_grid,) array_like
        Equally spaced points covering [0, 1].
    action : (...) array_like
        The action :math:`a_t` taken, one per density.
    beta : (...) array_like
        The amplitude :math:`\\beta_t` (:func:`carla_reinforcement`), broadcast
        against ``action``.
    alpha : float
        The bell's height per unit of :math:`\\beta` (the learning rate), at most :data:`MAX_ALPHA`.
    lambda_ : float
        The spreading rate: the bell's standard deviation (``MIN_SIGMA`` to ``MAX_PARAMETER``,
        1e-50 to 1e6, :mod:`rlviz._validation`); ``density`` at most ``MAX_RETURN`` (1e100),
        ``grid`` and ``action`` at most ``MAX_PARAMETER`` in magnitude.

    Returns
    -------
    (..., n_grid) ndarray
        :math:`f_{t+1}`, non-negative, integrating to 1 over [0, 1] (trapezoid rule).

    Notes
    -----
    .. math::

        f_{t+1}(a) = \\gamma_t \\left[f_t(a) + \\beta_t\\,\\alpha\\,
            e^{-\\frac12\\left(\\frac{a - a_t}{\\lambda}\\right)^2}\\right]

    The clutch paper's eq. (10); :math:`\\gamma_t` renormalises.  The bell is cut at the
    ends of [0, 1]: only the density inside the square is kept.

    Examples
    --------
    >>> grid = np.linspace(0, 1, 5)
    >>> f = carla_update(np.ones(5), grid, 0.5, 1.0, alpha=1.0, lambda_=0.25)
    >>> f.round(3).tolist()
    [0.715, 1.012, 1.26, 1.012, 0.715]
    """
    grid = _check_carla_grid(grid)
    density = _check_density(density, grid)
    action = as_bounded_array(action, "action", MAX_PARAMETER)
    beta = as_bounded_array(beta, "beta", MAX_RETURN)
    if (beta < 0).any():
        raise ValueError("beta must be >= 0 (the reinforcement of carla_reinforcement lies in [0, 1])")
    try:
        np.broadcast_shapes(action.shape, beta.shape, density.shape[:-1])
    except ValueError:
        raise ValueError(f"action and beta must broadcast against the densities' leading axes "
                         f"{density.shape[:-1]}; got {action.shape} and {beta.shape}") from None
    alpha = check_at_most(check_positive(alpha, "alpha"), "alpha", MAX_ALPHA)
    lambda_ = _check_lambda(lambda_)
    return _update(density, grid, action, beta, alpha, lambda_)


def _check_lambda(lambda_):
    return check_sigma(lambda_, "lambda_")


def _check_density(density, grid):
    density = as_bounded_array(density, "density", MAX_RETURN, ndim_min=1)
    if density.shape[-1] != grid.size:
        raise ValueError(f"density must have len(grid) = {grid.size} values on its last axis; "
                         f"got shape {density.shape}")
    if (density < 0).any() or (density.sum(axis=-1) <= 0).any():
        raise ValueError("density must be >= 0 everywhere with some mass on the grid")
    return density


def _update(density, grid, action, beta, alpha, lambda_):
    # carla_update without the checks, for the learner's inner loop.
    bell = pm.exp(-0.5 * ((grid - action[..., None]) / lambda_) ** 2)
    return _normalise(density + alpha * beta[..., None] * bell, grid[1] - grid[0])


def carla_sample(density, grid, u):
    """Draw from piecewise-linear densities on a grid by the inverse CDF.

    Parameters
    ----------
    density : (..., n_grid) array_like
        Non-negative densities on ``grid`` (normalised or not).
    grid : (n_grid,) array_like
        Equally spaced points covering [0, 1].
    u : (...) array_like
        Uniform numbers in [0, 1), one per density (broadcast against the
        densities' leading axes).

    Returns
    -------
    (...) ndarray
        The draws, inside [grid[0], grid[-1]] = [0, 1] by construction.

    Notes
    -----
    Between grid points the density is the straight line through its values
    (the same reading under which the trapezoid rule integrates it exactly).
    The cell is found from the cumulative cell masses; inside a cell of width
    :math:`h` starting at density :math:`f_j` with slope :math:`s`, the CDF is
    :math:`f_j x + s x^2/2`, and the remaining mass :math:`q` is reached at
    :math:`x = 2q / (f_j + \\sqrt{f_j^2 + 2 s q})` (the root of that quadratic in
    a form that stays accurate when :math:`s \\to 0`).

    Examples
    --------
    >>> grid = np.linspace(0, 1, 3)
    >>> carla_sample(np.ones(3), grid, np.array([0.0, 0.25, 0.999])).round(3).tolist()
    [0.0, 0.25, 0.999]
    """
    grid = _check_carla_grid(grid)
    density = _check_density(density, grid)
    u = as_real_array(u, "u")
    if ((u < 0) | (u >= 1)).any():
        raise ValueError("u must lie in [0, 1)")
    batch = np.broadcast_shapes(density.shape[:-1], u.shape)
    density = np.broadcast_to(density, batch + (grid.size,))
    u = np.broadcast_to(u, batch)
    return _sample(density, grid, u)


def _sample(density, grid, u):
    # carla_sample without the checks, for the learner's inner loop.
    spacing = grid[1] - grid[0]
    batch = u.shape
    left, right = density[..., :-1], density[..., 1:]
    cell_mass = 0.5 * spacing * (left + right)
    total = cell_mass.sum(axis=-1)
    n_cells = cell_mass.shape[-1]
    rows = np.arange(u.size).reshape(batch)
    # One cumulative sum and one searchsorted for every density at once: each
    # row's masses, divided by the row's total, climb by exactly 1, so the rows
    # laid end to end form one increasing sequence in which row r spans [r, r + 1].
    normalised_mass = (cell_mass / total[..., None]).reshape(-1)
    cumulative = np.cumsum(normalised_mass)
    flat_cell = np.searchsorted(cumulative, (rows + u).reshape(-1), side="right")
    cell = np.clip(flat_cell.reshape(batch) - rows * n_cells, 0, n_cells - 1)
    flat = (rows * n_cells + cell).reshape(-1)
    before = (cumulative[flat] - normalised_mass[flat]).reshape(batch) - rows
    remaining = np.maximum(u - before, 0.0) * total
    # Cell j of row r sits at r * n_grid + j in the flattened density.
    flat_density = density.reshape(-1)
    left_index = (rows * (n_cells + 1) + cell).reshape(-1)
    f_left = flat_density[left_index].reshape(batch)
    f_right = flat_density[left_index + 1].reshape(batch)
    slope = (f_right - f_left) / spacing
    root = np.sqrt(np.maximum(f_left**2 + 2.0 * slope * remaining, 0.0))
    denominator = f_left + root
    offset = np.divide(2.0 * remaining, denominator, out=np.zeros_like(remaining),
                       where=denominator > 0)
    return np.clip(grid[0] + cell * spacing + np.minimum(offset, spacing), grid[0], grid[-1])


def _check_carla_grid(grid):
    grid = as_bounded_array(grid, "grid", MAX_PARAMETER, ndim_min=1, ndim_max=1)
    if grid.size < 2:
        raise ValueError(f"grid must have at least 2 points; got {grid.size}")
    spacing = np.diff(grid)
    if not np.allclose(spacing, spacing[0], rtol=1e-9, atol=1e-12) or spacing[0] <= 0:
        raise ValueError("grid must be equally spaced and increasing")
    if spacing[0] < MIN_SIGMA:
        raise ValueError(f"grid must be spaced at least {MIN_SIGMA:g} apart (rlviz._validation.MIN_SIGMA); "
                         f"got {spacing[0]:g}")
    return grid


class CARLA(Learner):
    """Continuous action reinforcement learning automata (Howell et al. 1997; the clutch paper's eq. (10)).

    Each run holds one automaton per parameter: a density on ``n_grid``
    equally spaced points of [0, 1], initially uniform.  Each epoch draws every
    parameter from its density by the inverse CDF (:func:`carla_sample`), and
    after the shared reward every density gets the bell of :func:`carla_update`
    at its own action, with the amplitude :func:`carla_reinforcement`.

    Parameters
    ----------
    n_params : int
        Number of signal parameters (automata per run).
    n_runs : int
        Independent runs.
    seed : int or numpy.random.SeedSequence
        Root seed (each run gets its own stream).
    alpha : float
        The bell's height per unit of reinforcement, at most :data:`MAX_ALPHA`
        (0.4, the learning rate the clutch paper gives for its multimodal PGPE
        runs; it gives none for CARLA).
    lambda_ : float
        The spreading rate: the bell's standard deviation, in units of the
        parameter's [0, 1] range (``MIN_SIGMA`` to ``MAX_PARAMETER``, 1e-50 to 1e6).
    n_grid : int
        Points of the grid (2 to :data:`MAX_GRID`).
    memory : int
        How many (1 to :data:`MAX_MEMORY`) of the most recent rewards the median and maximum of
        :func:`carla_reinforcement` are taken over (this epoch's included).  A
        window, rather than every reward ever seen, lets the comparison follow a
        learner that improves; a reconstruction choice.

    Notes
    -----
    *Keeping parameters in [0, 1]*: the density lives on [0, 1] only, and the
    inverse CDF returns points of that interval, so no draw can leave it.

    *Hyperparameters*: ``alpha = 0.4`` (the rate the paper gives for its
    multimodal PGPE runs, borrowed as the bell's height: it gives none for CARLA); ``lambda_ = 0.02`` was tuned on the clutch landscape
    (2 parameters, gamma = 0.5, 25 runs x 2000 epochs, seed 0): with 0.05 the
    bells are wider than the ridge and the mean return of the last 200 epochs
    stays at 0.31; 0.02 reaches 0.40 (from 0.18 over the first 200), 0.01
    learns more slowly (0.40 only at the very end).  ``n_grid = 201`` resolves
    0.02 with four points per lambda; ``memory = 100`` (500 gave the same).

    Examples
    --------
    >>> learner = CARLA(2, n_runs=3, seed=0, n_grid=101)
    >>> a = learner.sample()
    >>> learner.update([0.1, 0.5, 0.3])
    >>> bool(np.allclose(np.trapezoid(learner.density(learner.grid), learner.grid), 1))
    True
    """

    name = "carla"
    title = "continuous action reinforcement learning automata (CARLA)"
    _stream_kinds = ("uniform",)

    def __init__(self, n_params: int = 2, *, n_runs: int = 1, seed=0, alpha: float = 0.4,
                 lambda_: float = 0.02, n_grid: int = 201, memory: int = 100):
        super().__init__(n_params, n_runs=n_runs, seed=seed)
        self.alpha = check_at_most(check_positive(alpha, "alpha"), "alpha", MAX_ALPHA)
        self.lambda_ = _check_lambda(lambda_)
        self.n_grid = as_count(n_grid, "n_grid", minimum=2)
        if self.n_grid > MAX_GRID:
            raise ValueError(f"n_grid must be at most {MAX_GRID} (rlviz.learners.carla.MAX_GRID); got {self.n_grid}")
        self.memory = as_count(memory, "memory")
        if self.memory > MAX_MEMORY:
            raise ValueError(f"memory must be at most {MAX_MEMORY} (rlviz.learners.carla.MAX_MEMORY); got {self.memory}")
        self.grid = np.linspace(0.0, 1.0, self.n_grid)
        self.densities = np.ones((self.n_runs, self.n_params, self.n_grid))
        self._memory = np.zeros((self.n_runs, self.memory))
        self.beta = np.zeros(self.n_runs)

    def _draw(self) -> np.ndarray:
        u = self._streams.draw("uniform", self.n_params).reshape(self.n_runs, self.n_params)
        return _sample(self.densities, self.grid, u)

    def _learn(self, params, returns) -> None:
        # A ring buffer of the last `memory` rewards; before it fills, only the
        # rewards seen so far count.
        self._memory[:, self.epoch % self.memory] = returns
        remembered = self._memory[:, : min(self.epoch + 1, self.memory)]
        self.beta = _reinforcement(returns, remembered)
        # Eq. (10) for every run, with the bell computed only where it is added: a run
        # whose reward is at or below the median (beta = 0, about half of them) adds
        # 0 * bell = 0 exactly, so skipping its bell changes no bit (a test checks
        # this against carla_update).
        reinforced = self.beta > 0
        densities = self.densities.copy()
        if reinforced.any():
            bell = pm.exp(-0.5 * ((self.grid - params[reinforced][..., None]) / self.lambda_) ** 2)
            densities[reinforced] += self.alpha * self.beta[reinforced, None, None] * bell
        self.densities = _normalise(densities, self.grid[1] - self.grid[0])

    def density(self, grid) -> np.ndarray:
        """The automata's densities read on ``grid`` (linear between the stored points; 0 outside [0, 1])."""
        grid = self._check_grid(grid)
        position = np.clip(grid, 0.0, 1.0) * (self.n_grid - 1)
        cell = np.minimum(np.floor(position).astype(int), self.n_grid - 2)
        weight = position - cell
        values = (1.0 - weight) * self.densities[..., cell] + weight * self.densities[..., cell + 1]
        return np.where((grid >= 0.0) & (grid <= 1.0), values, 0.0)

    @property
    def state(self) -> dict:
        return {"densities": self.densities.copy(), "grid": self.grid.copy(), "beta": self.beta.copy()}

    @property
    def center(self) -> np.ndarray:
        """The mode of each automaton's density, ``(n_runs, n_params)``."""
        return self.grid[self.densities.argmax(axis=-1)]
