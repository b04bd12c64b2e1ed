"""Value estimation: the vectorised samplers and sweeps against plain Python loops doing the same work.

* ``td_prediction_runs`` steps all runs and step sizes together; the baseline is
  the textbook n-step TD loop (Sutton & Barto, section 7.1) run once per
  (step size, run), as a sweep would be written without vectorising.
* ``sample_episodes`` steps all episodes together; the baseline samples one
  episode at a time with one ``rng.random()`` draw per decision.
* ``random_walk_batch_study`` (lesson 02's experiment) against calling the public
  ``batch_monte_carlo_values`` / ``batch_td_values`` on every dataset, which
  re-checks the episodes on every call.
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import Case
from rlviz.sampling import sample_episodes
from rlviz.problems import random_walk_mdp
from rlviz.online_td import td_prediction_runs
from rlviz.studies import random_walk_batch_study
from rlviz.value_estimation import batch_monte_carlo_values, batch_td_values

N_RUNS = 30
N_EPISODES = 10
ALPHAS = np.linspace(0.0, 1.0, 11)
N = 4


def _textbook_n_step_td(episodes, n_states, alpha, n):
    values = np.zeros(n_states)
    for episode in episodes:
        states, rewards = list(episode.states), list(episode.rewards)
        big_t = len(rewards)
        for tau in range(big_t):
            g = sum(rewards[tau:min(tau + n, big_t)])
            if tau + n < big_t:
                g += values[states[tau + n]]
            values[states[tau]] += alpha * (g - values[states[tau]])
    return values


def _one_at_a_time(mdp, n_episodes, rng):
    cumulative = np.cumsum(mdp.transitions[:, 0, :], axis=1)
    start = int(np.argmax(mdp.initial_distribution))
    episodes = []
    for _ in range(n_episodes):
        s, states, rewards = start, [], []
        while not mdp.terminal[s]:
            s_next = int(np.searchsorted(cumulative[s], rng.random(), side="right"))
            states.append(s)
            rewards.append(mdp.transition_rewards[s, 0, s_next])
            s = s_next
        episodes.append((np.array(states), np.array(rewards)))
    return episodes


def cases() -> list[Case]:
    mdp = random_walk_mdp(19)
    policy = np.ones((mdp.n_states, 1))
    episodes = sample_episodes(mdp, policy, n_episodes=N_RUNS * N_EPISODES, rng=np.random.default_rng(0))
    runs = [episodes[r * N_EPISODES:(r + 1) * N_EPISODES] for r in range(N_RUNS)]

    def sweep():
        return td_prediction_runs(runs, mdp.n_states, gamma=1.0, alpha=ALPHAS, n=N)

    def sweep_baseline():
        return [[_textbook_n_step_td(run, mdp.n_states, alpha, N) for run in runs] for alpha in ALPHAS]

    small = random_walk_mdp(5)
    sizes = [1, 2, 5, 10, 20]

    def study():
        return random_walk_batch_study(n_episodes=sizes, n_seeds=20, rng=np.random.default_rng(0))

    def study_baseline():
        data = sample_episodes(small, np.ones((7, 1)), n_episodes=20 * 20, rng=np.random.default_rng(0))
        out = []
        for k in range(20):
            for size in sizes:
                chosen = data[k * 20:k * 20 + size]
                out.append((batch_monte_carlo_values(chosen, 7, gamma=1.0), batch_td_values(chosen, 7, gamma=1.0)))
        return out

    return [
        Case(f"td_prediction_runs: {ALPHAS.size} alphas x {N_RUNS} runs x {N_EPISODES} episodes, n={N}",
             sweep, sweep_baseline, max_ratio=0.15, rounds=3),
        Case("sample_episodes: 1000 random-walk (19 states) episodes",
             lambda: sample_episodes(mdp, policy, n_episodes=1000, rng=np.random.default_rng(1)),
             lambda: _one_at_a_time(mdp, 1000, np.random.default_rng(1)), max_ratio=0.25, rounds=3),
        Case("random_walk_batch_study: 20 datasets x 5 sizes (MC and TD)",
             study, study_baseline, max_ratio=0.5, rounds=5),
    ]
