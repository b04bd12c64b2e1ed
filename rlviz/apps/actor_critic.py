"""A Step button through batch actor-critic's five steps, one at a time.

:class:`BatchActorCritic` performs the steps of :mod:`rlviz.actor_critic`
one per call, keeping what each produced.  In the app each press calls its
:meth:`~BatchActorCritic.advance` and shows what that step produced
(:func:`rlviz.plots.actor_critic.update_actor_critic_steps`); a text panel
lists the numbers.  Reset starts again from the initial policy and seed; the
critic can be changed there.
"""

from __future__ import annotations

from typing import NamedTuple

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from rlviz._validation import as_count, check_positive, check_probability, check_rng
from rlviz.actor_critic import (
    CRITICS,
    actor_gradient,
    ascent_step,
    check_critic,
    critic_advantages,
    fit_critic,
    sample_batch,
)
from rlviz.apps._canvas import canvas_widget
from rlviz.exact_gradient import check_mdp_theta, policy_objective
from rlviz.mdp import FiniteMDP, check_mdp
from rlviz.plots.actor_critic import draw_actor_critic_steps, update_actor_critic_steps

__all__ = ["STEP_NAMES", "StepRecord", "BatchActorCritic", "ActorCriticStepper", "describe_step"]

#: The five steps, in order, as the lecture's summary names them.
STEP_NAMES = (
    "1. sample a batch",
    "2. fit the critic V",
    "3. advantages A = r + γV(s') − V(s)",
    "4. estimate the policy gradient",
    "5. ascent step",
)


class StepRecord(NamedTuple):
    """What one of the five steps produced.

    Attributes
    ----------
    iteration : int
        Which pass through the five steps (from 0).
    step : int
        1 to 5.
    name : str
        The step's name (:data:`STEP_NAMES`).
    quantities : dict
        The step's outputs: ``episodes`` (1, an :class:`rlviz.EpisodeBatch`),
        ``values`` (2), ``advantages`` and its ``mask`` (3, a ``(T_max, N)`` grid
        and the batch's real steps),
        ``gradient`` (4), ``theta`` and ``objective`` (5).
    """

    iteration: int
    step: int
    name: str
    quantities: dict


class BatchActorCritic:
    """Batch actor-critic that advances one of the lecture's five steps per call (:mod:`rlviz.actor_critic`).

    One batch passes through: step 1's :class:`rlviz.EpisodeBatch` is what
    steps 2 to 4 read.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like
        Initial logits (copied).
    critic : {"monte_carlo", "bootstrapped", "n_step"}
    gamma : float in [0, 1]
    alpha : float > 0
        Learning rate.
    n_episodes : int
        Batch size.
    rng : numpy.random.Generator
    n : int
        Steps of the n-step critic.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> learner = BatchActorCritic(walk_forward_mdp(3), np.zeros((5, 2)), critic="monte_carlo",
    ...                            gamma=1.0, alpha=1.0, n_episodes=8, rng=np.random.default_rng(0))
    >>> [learner.advance().step for _ in range(6)]
    [1, 2, 3, 4, 5, 1]
    """

    def __init__(self, mdp: FiniteMDP, theta, *, critic: str, gamma: float, alpha: float,
                 n_episodes: int, rng: np.random.Generator, n: int = 3):
        self.mdp = check_mdp(mdp)
        self.theta = check_mdp_theta(mdp, theta).copy()
        self.critic = check_critic(critic)
        self.gamma = check_probability(gamma, "gamma")
        self.alpha = check_positive(alpha, "alpha")
        self.n_episodes = as_count(n_episodes, "n_episodes")
        self.rng = check_rng(rng)
        self.n = as_count(n, "n")
        self.iteration = 0
        self.next_step = 1
        self.current: dict = {}

    def advance(self) -> StepRecord:
        """Perform the next of the five steps and return what it produced."""
        step, q = self.next_step, self.current
        if step == 1:
            q.clear()
            q["episodes"] = sample_batch(self.mdp, self.theta, n_episodes=self.n_episodes, rng=self.rng)
            out = {"episodes": q["episodes"]}
        elif step == 2:
            q["values"] = fit_critic(q["episodes"], self.mdp.n_states, critic=self.critic,
                                     gamma=self.gamma, n=self.n)
            out = {"values": q["values"]}
        elif step == 3:
            q["advantages"] = critic_advantages(q["episodes"], q["values"], gamma=self.gamma)
            out = {"advantages": q["advantages"], "mask": q["episodes"].mask}
        elif step == 4:
            q["gradient"] = actor_gradient(q["episodes"], self.theta, q["advantages"], gamma=self.gamma)
            out = {"gradient": q["gradient"]}
        else:
            self.theta = ascent_step(self.theta, q["gradient"], alpha=self.alpha)
            out = {"theta": self.theta.copy(),
                   "objective": policy_objective(self.mdp, self.theta, gamma=self.gamma)}
        record = StepRecord(self.iteration, step, STEP_NAMES[step - 1], out)
        if step == 5:
            self.iteration += 1
        self.next_step = step % 5 + 1
        return record

    def run_iteration(self) -> list:
        """Finish the current pass through the five steps; return their records."""
        records = [self.advance()]
        while self.next_step != 1:
            records.append(self.advance())
        return records


def describe_step(record: StepRecord, mdp: FiniteMDP) -> str:
    """A short plain-text account of the quantities one step produced.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> record = StepRecord(0, 2, "2. fit the critic V", {"values": np.array([0.5, 1.0, 0, 0])})
    >>> print(describe_step(record, walk_forward_mdp(2)))
    2. fit the critic V
    V̂(s): 0 steps 0.500, 1 step 1.000
    """
    q = record.quantities
    live = np.flatnonzero(~mdp.terminal)
    lines = [record.name]
    if "episodes" in q:
        episodes = q["episodes"]
        reached = sum(bool(mdp.terminal[e.final_state]) and e.rewards.sum() > 0 for e in episodes)
        lengths = [len(e.states) for e in episodes]
        lines.append(f"{len(episodes)} episodes, {sum(lengths)} time steps; {reached} earned a reward")
    if "values" in q:
        lines.append("V̂(s): " + ", ".join(f"{mdp.state_names[s]} {q['values'][s]:.3f}" for s in live))
    if "advantages" in q:
        flat = q["advantages"][q["mask"]]      # the real steps of the (T_max, N) grid
        lines.append(f"Â over {flat.size} time steps: {int((flat > 0).sum())} > 0, {int((flat < 0).sum())} < 0, "
                     f"range [{flat.min():+.3f}, {flat.max():+.3f}]")
    if "gradient" in q:
        g = q["gradient"]
        # ĝ, not ∂J/∂θ: one batch's estimate, which can be 0 where the exact component is not.
        # "of the action": in the walk-forward task the action and the states are named "step(s)"
        lines.append(f"ĝ[s, a], this batch's estimate of ∂J/∂θ[s, a], of the action a = {mdp.action_names[0]}, "
                     "by state s: " + ", ".join(f"{mdp.state_names[s]} {g[s, 0]:+.3f}" for s in live))
    if "objective" in q:
        lines.append(f"J(θ) after the step: {q['objective']:.4f}")
    return "\n".join(lines)


class ActorCriticStepper:
    """The Step-button app.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like, optional
        Initial logits (default all zeros: the uniform policy).
    critic : {"monte_carlo", "bootstrapped", "n_step"}
    gamma, alpha, n_episodes, n
        As in :class:`rlviz.actor_critic.BatchActorCritic`.
    seed : int
        Seed of the generator (Reset restarts it).
    state_rows : (S,) array_like, optional
        Heights of the states in the batch panel (see
        :func:`rlviz.plots.actor_critic.draw_actor_critic_steps`).

    Attributes
    ----------
    widget : ipywidgets.VBox
    learner : BatchActorCritic
    records : list of StepRecord
        Every step performed since the last reset.
    """

    def __init__(self, mdp: FiniteMDP, theta=None, *, critic: str = "bootstrapped", gamma: float = 1.0,
                 alpha: float = 5.0, n_episodes: int = 10, n: int = 3, seed: int = 0, state_rows=None):
        self.mdp = check_mdp(mdp)
        self.theta0 = check_mdp_theta(mdp, np.zeros((mdp.n_states, mdp.n_actions)) if theta is None else theta)
        self.options = dict(gamma=gamma, alpha=alpha, n_episodes=n_episodes, n=n)
        self.seed = as_count(seed, "seed", minimum=0)
        self.state_rows = state_rows
        self.learner = self._new_learner(critic)
        self.records: list = []
        with plt.ioff():
            fig = plt.figure(figsize=(10, 6.2), layout="constrained")
            self.artists = draw_actor_critic_steps(mdp, self.theta0, gamma=gamma, state_rows=state_rows, fig=fig)
        self.step_button = widgets.Button(description="Step", button_style="primary", icon="step-forward")
        self.iteration_button = widgets.Button(description="Finish iteration")
        self.reset_button = widgets.Button(description="Reset")
        self.critic_choice = widgets.Dropdown(options=list(CRITICS), value=critic, description="critic")
        self.text = widgets.HTML()
        self.step_button.on_click(lambda _: self.step())
        self.iteration_button.on_click(lambda _: self.finish_iteration())
        self.reset_button.on_click(lambda _: self.reset(critic=self.critic_choice.value))
        controls = widgets.HBox([self.step_button, self.iteration_button, self.reset_button, self.critic_choice])
        self.widget = widgets.VBox([controls, canvas_widget(fig), self.text])
        self._show_text("Press Step to perform 1. sample a batch.")

    def _new_learner(self, critic: str) -> BatchActorCritic:
        return BatchActorCritic(self.mdp, self.theta0, critic=critic, rng=np.random.default_rng(self.seed),
                                **self.options)

    @property
    def critic(self) -> str:
        """The current learner's critic."""
        return self.learner.critic

    @property
    def fig(self):
        return self.artists.fig

    def _show_text(self, text: str) -> None:
        self.text.value = "<pre style='font-size: 11px'>" + text + "</pre>"

    def step(self) -> StepRecord:
        """Perform the next of the five steps and show its quantities."""
        record = self.learner.advance()
        self.records.append(record)
        update_actor_critic_steps(self.artists, record, self.learner)
        self._show_text(describe_step(record, self.mdp))
        self.artists.fig.canvas.draw_idle()
        return record

    def finish_iteration(self) -> list:
        """Step until the current pass through the five steps is complete."""
        done = [self.step()]
        while self.learner.next_step != 1:
            done.append(self.step())
        return done

    def reset(self, *, critic: str | None = None) -> None:
        """Start again from the initial policy and seed (optionally with another critic)."""
        self.learner = self._new_learner(self.critic if critic is None else critic)
        self.records = []
        fig = self.artists.fig
        fig.clear()
        with plt.ioff():
            self.artists = draw_actor_critic_steps(self.mdp, self.theta0, gamma=self.options["gamma"],
                                                   state_rows=self.state_rows, fig=fig)
        self._show_text("Press Step to perform 1. sample a batch.")
        fig.canvas.draw_idle()
