r"""Comparison studies of batch actor-critic and REINFORCE on the walk-forward task.

* :func:`learning_curves` -- every method of :data:`METHODS` trained from the
  same seeds (:func:`rlviz.train_actor_critic`, :func:`rlviz.train_reinforce`),
  and :func:`episodes_to_reach` to read how fast each reached a target;
* :func:`fitted_critic_estimates` -- the actor-critic's gradient estimates
  (steps 1-4) over many batches, with the critic fitted on the batch it judges
  (the lecture's loop) or on an independent one, to measure the bias the
  first choice brings (:func:`rlviz.gradient_bias_variance`);
* :func:`good_step_credit` -- over the failed episodes of a batch, how many
  careful steps that landed each weighting of :func:`rlviz.credit_assignment`
  raises or lowers, with the exact :math:`V^\pi` or a critic fitted to the data.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import as_count, as_real_array, check_real, check_rng
from rlviz.actor_critic import (
    actor_gradient,
    check_critic,
    critic_advantages,
    fit_critic,
    train_actor_critic,
    train_reinforce,
)
from rlviz.sampling import sample_episode_batch
from rlviz.exact_gradient import check_mdp_theta
from rlviz.mdp import FiniteMDP
from rlviz.policies import softmax_probabilities
from rlviz.walk_forward import STEP, credit_assignment

__all__ = ["METHODS", "learning_curves", "episodes_to_reach", "fitted_critic_estimates", "GoodStepCredit",
           "good_step_credit"]


#: The methods :func:`learning_curves` compares, by display name.
METHODS = {
    "REINFORCE": ("reinforce", False),
    "REINFORCE − average return": ("reinforce", True),
    "actor-critic, MC critic": ("actor_critic", "monte_carlo"),
    "actor-critic, bootstrapped critic": ("actor_critic", "bootstrapped"),
    "actor-critic, n-step critic": ("actor_critic", "n_step"),
}


def learning_curves(mdp: FiniteMDP, *, seeds, gamma: float, alpha: float, n_episodes: int,
                    n_iterations: int, n: int = 3, methods=None) -> dict:
    """Train every method from every seed; the same seeds for every method.

    Parameters
    ----------
    mdp : FiniteMDP
    seeds : sequence of int
        One run per seed and method, each with ``np.random.default_rng(seed)``.
    gamma, alpha, n_episodes, n_iterations, n
        As in :func:`rlviz.train_actor_critic` (one learning rate for all methods).
    methods : sequence of str, optional
        Keys of :data:`METHODS`; default all of them.

    Returns
    -------
    dict[str, (n_seeds, n_iterations + 1) ndarray]
        The exact expected return after each update, by method; the episode
        counts are ``n_episodes * arange(n_iterations + 1)``.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> curves = learning_curves(walk_forward_mdp(2), seeds=[0, 1], gamma=1.0, alpha=1.0,
    ...                          n_episodes=4, n_iterations=3, methods=["REINFORCE"])
    >>> curves["REINFORCE"].shape
    (2, 4)
    """
    methods = list(METHODS) if methods is None else list(methods)
    for name in methods:
        if name not in METHODS:
            raise ValueError(f"methods must be among {list(METHODS)}; got {name!r}")
    if isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__iter__"):
        raise TypeError(f"seeds must be a sequence of seeds (int >= 0), not {type(seeds).__name__}")
    seeds = [as_count(s, "seeds", minimum=0) for s in seeds]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    curves = {}
    for name in methods:
        kind, option = METHODS[name]
        runs = []
        for seed in seeds:
            rng = np.random.default_rng(seed)
            if kind == "reinforce":
                curve = train_reinforce(mdp, baseline=option, gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                                        n_iterations=n_iterations, rng=rng)
            else:
                curve = train_actor_critic(mdp, critic=option, gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                                           n_iterations=n_iterations, rng=rng, n=n)
            runs.append(curve.objective)
        curves[name] = np.array(runs)
    return curves


def episodes_to_reach(objective, episodes, *, target: float) -> float:
    """Episodes sampled before the expected return first reaches ``target`` (inf if never).

    Parameters
    ----------
    objective : (K,) array_like
        Expected return at each point of a learning curve.
    episodes : (K,) array_like
        Episodes sampled at each point.
    target : float

    Examples
    --------
    >>> episodes_to_reach([0.1, 0.4, 0.7, 0.9], [0, 10, 20, 30], target=0.6)
    20.0
    >>> episodes_to_reach([0.1, 0.2], [0, 10], target=0.6)
    inf
    """
    objective = as_real_array(objective, "objective")
    episodes = as_real_array(episodes, "episodes")
    target = check_real(target, "target")
    if objective.shape != episodes.shape or objective.ndim != 1:
        raise ValueError(f"objective and episodes must be 1-d of one length; got {objective.shape} "
                         f"and {episodes.shape}")
    reached = np.flatnonzero(objective >= target)
    return float(episodes[reached[0]]) if reached.size else float("inf")


def fitted_critic_estimates(mdp: FiniteMDP, theta, *, critic: str, gamma: float, batch_size: int,
                            n_batches: int, rng: np.random.Generator, independent: bool = False,
                            n: int = 3) -> np.ndarray:
    r"""Gradient estimates of the actor-critic (steps 1-4) over many batches, to measure their bias.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like
    critic : {"monte_carlo", "bootstrapped", "n_step"}
    gamma : float in [0, 1]
    batch_size : int
        Episodes per batch.
    n_batches : int
        Independent batches.
    rng : numpy.random.Generator
    independent : bool
        False (the lecture's loop): the critic is fitted on the batch it judges.
        True: on a second, independent batch of the same size.
    n : int
        Steps of the n-step critic.

    Returns
    -------
    (n_batches, S, A) ndarray
        One estimate :math:`\frac1N \sum_i \sum_t \gamma^t \nabla\log\pi\,
        (r_t + \gamma \hat V(s_{t+1}) - \hat V(s_t))` per batch, to set against
        :func:`rlviz.exact_policy_gradient` with
        :func:`rlviz.gradient_bias_variance`.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> fitted_critic_estimates(walk_forward_mdp(2), np.zeros((4, 2)), critic="monte_carlo", gamma=1.0,
    ...                         batch_size=4, n_batches=3, rng=np.random.default_rng(0)).shape
    (3, 4, 2)
    """
    theta = check_mdp_theta(mdp, theta)
    critic = check_critic(critic)
    batch_size = as_count(batch_size, "batch_size")
    n_batches = as_count(n_batches, "n_batches")
    rng = check_rng(rng)
    if not isinstance(independent, (bool, np.bool_)):
        raise TypeError(f"independent must be True or False, not {type(independent).__name__}")
    pi = softmax_probabilities(theta)
    # One call samples every batch (and the critics' batches), then they are cut apart.
    n_sampled = batch_size * n_batches * (2 if independent else 1)
    # Stacked once; every batch is a slice of it.
    episodes = sample_episode_batch(mdp, pi, n_episodes=n_sampled, rng=rng)
    estimates = np.empty((n_batches, mdp.n_states, mdp.n_actions))
    for b in range(n_batches):
        batch = episodes[b * batch_size:(b + 1) * batch_size]
        fit_on = episodes[(n_batches + b) * batch_size:(n_batches + b + 1) * batch_size] if independent else batch
        values = fit_critic(fit_on, mdp.n_states, critic=critic, gamma=gamma, n=n)
        estimates[b] = actor_gradient(batch, theta, critic_advantages(batch, values, gamma=gamma), gamma=gamma)
    return estimates


class GoodStepCredit(NamedTuple):
    """Careful steps that landed, inside the failed episodes, and what one update does to them.

    Attributes
    ----------
    good_steps : int
        Careful steps that did not fall, over the failed episodes.
    pushed_down : int
        Of these, the ones whose probability the reward-to-go minus the baseline lowers.
    credited : int
        Of these, the ones whose probability the advantage (TD error) raises.
    debited : int
        Of these, the ones whose probability the advantage lowers (the rest it leaves alone).
    """

    good_steps: int
    pushed_down: int
    credited: int
    debited: int


def good_step_credit(mdp: FiniteMDP, episodes, theta, *, gamma: float, critic: str | None = None,
                     batch_size: int | None = None) -> GoodStepCredit:
    r"""Count what :func:`rlviz.credit_assignment` does to the good steps of the failed episodes.

    Parameters
    ----------
    mdp : FiniteMDP
        A walk-forward task (:func:`rlviz.walk_forward_mdp`: it has the state ``"fallen"``).
    episodes : sequence of Episode
        Sampled with the policy ``theta``.
    theta : (S, A) array_like
    gamma : float in [0, 1]
    critic : {None, "monte_carlo", "bootstrapped", "n_step"}
        None: the advantage uses the exact :math:`V^\pi`.  Otherwise a critic
        (:func:`rlviz.fit_critic`) fitted on each batch of ``batch_size``
        consecutive episodes judges that batch, as step 2 of the actor-critic does.
    batch_size : int
        Episodes per batch (required with a critic; the episodes must fill whole batches).

    Returns
    -------
    GoodStepCredit

    Notes
    -----
    With the exact :math:`V^\pi` on the walk-forward task the counts follow from
    algebra: in a failed episode every reward is 0, so the reward-to-go minus
    :math:`b = J(\theta) > 0` is negative at every step, and a step that landed has
    :math:`\delta_t = \gamma V^\pi(s_{t+1}) - V^\pi(s_t)`, positive where :math:`V^\pi`
    rises along the positions.  With a fitted critic the sign of :math:`\delta_t`
    depends on the critic's table.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> from rlviz.sampling import sample_episodes
    >>> walk = walk_forward_mdp(3)
    >>> theta = np.zeros((walk.n_states, walk.n_actions))
    >>> episodes = sample_episodes(walk, softmax_probabilities(theta), n_episodes=40, rng=np.random.default_rng(0))
    >>> exact = good_step_credit(walk, episodes, theta, gamma=1.0)
    >>> exact.credited == exact.pushed_down == exact.good_steps
    True
    """
    theta = check_mdp_theta(mdp, theta)
    if "fallen" not in mdp.state_names:
        raise ValueError("mdp must be a walk-forward task with the state 'fallen' (rlviz.walk_forward_mdp)")
    fallen = mdp.state_names.index("fallen")
    episodes = list(episodes)
    if not episodes:
        raise ValueError("episodes must hold at least one episode")
    if critic is None:
        if batch_size is not None:
            raise ValueError("batch_size is for a fitted critic; the exact V needs none (critic=None)")
        batches = [(episodes, None)]
    else:
        critic = check_critic(critic)
        if batch_size is None:
            raise ValueError("batch_size is required with a fitted critic")
        batch_size = as_count(batch_size, "batch_size")
        if len(episodes) % batch_size:
            raise ValueError(f"the {len(episodes)} episodes must fill whole batches of batch_size = {batch_size}")
        batches = []
        for start in range(0, len(episodes), batch_size):
            batch = episodes[start:start + batch_size]
            batches.append((batch, fit_critic(batch, mdp.n_states, critic=critic, gamma=gamma)))
    good_steps = pushed_down = credited = debited = 0
    for batch, values in batches:
        for episode in batch:
            if episode.final_state != fallen:
                continue
            change = credit_assignment(mdp, episode, theta, gamma=gamma, alpha=1.0, values=values).probability_change
            landed = np.append(episode.states[1:], episode.final_state) != fallen
            good = (np.asarray(episode.actions) == STEP) & landed
            good_steps += int(good.sum())
            pushed_down += int((change["REINFORCE − baseline"][good] < 0).sum())
            credited += int((change["advantage"][good] > 0).sum())
            debited += int((change["advantage"][good] < 0).sum())
    return GoodStepCredit(good_steps, pushed_down, credited, debited)
