"""The reinforcements a CARLA run gives a sequence of rewards, from the memory the run holds.

:class:`~rlviz.learners.CARLA` compares each epoch's reward with the rewards it
remembers, this epoch's included (at most the last ``memory``), through
:func:`~rlviz.learners.carla_reinforcement`.  At epoch :math:`t` the memory holds
:math:`r_0, \\dots, r_t` and nothing later: in particular a run's first bell has
:math:`\\beta_0 = 0`, since a memory of one reward has its median equal to its
maximum.  :func:`carla_betas` gives the amplitudes a run would give, so that a
figure of bells (the clutch paper's Fig. 4) can be built from a memory a real run
could have.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import MAX_RETURN, as_bounded_array, as_count
from rlviz.learners.carla import carla_reinforcement

__all__ = ["carla_betas"]


def carla_betas(rewards, *, memory: int = 100) -> np.ndarray:
    """:math:`\\beta_t` of every epoch of a run that received ``rewards``, in order.

    Parameters
    ----------
    rewards : (T,) array_like
        The rewards of epochs 0, 1, ..., T - 1.
    memory : int
        How many of the most recent rewards are remembered (CARLA's ``memory``, 100).

    Returns
    -------
    (T,) ndarray
        :math:`\\beta_t` = :func:`~rlviz.learners.carla_reinforcement` of :math:`r_t`
        against :math:`r_{\\max(0, t - memory + 1)}, \\dots, r_t`.

    Examples
    --------
    >>> carla_betas([0.2, 0.0, 0.05, 0.15, 0.4]).round(6).tolist()
    [0.0, 0.0, 0.0, 0.5, 1.0]
    """
    rewards = as_bounded_array(rewards, "rewards", MAX_RETURN, ndim_min=1, ndim_max=1)
    memory = as_count(memory, "memory")
    return np.array([carla_reinforcement(rewards[t:t + 1], rewards[max(0, t - memory + 1):t + 1][None])[0]
                     for t in range(rewards.size)])
