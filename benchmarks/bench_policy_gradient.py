"""The gradient-variance lab's live update: look up the batch size's statistics, move the artists, redraw.

Budget cases (the lab's slider and toggle must feel live: under 100 ms for a
recompute plus a redraw), measured on matplotlib's Agg canvas.  The lab
computes every batch size's statistics when it is built, so an update is a
lookup, the artists' new data, and a redraw of the moving artists over the
figure's kept background (the same work an ipympl canvas does before sending
the image); a stale background (none yet, a resize) costs one full draw, which
Agg's ``draw_idle`` performs at once.
"""

from __future__ import annotations

import itertools

from benchmarks._harness import Case


def _lab():
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    from rlviz.apps.policy_gradient import GradientVarianceLab
    from rlviz.mdp import state_values
    from rlviz.sampling import sample_episodes
    from rlviz.policies import softmax_probabilities
    from rlviz.exact_gradient import exact_policy_gradient
    from rlviz.studies import gradient_pool
    from rlviz.walk_forward import walk_forward_mdp

    # The lesson's set-up: the walk-forward task with progress rewards, 20 000 episodes.
    mdp = walk_forward_mdp(4, progress=0.25)
    theta = np.zeros((mdp.n_states, mdp.n_actions))
    pi = softmax_probabilities(theta)
    episodes = sample_episodes(mdp, pi, n_episodes=20000, rng=np.random.default_rng(0))
    pool = gradient_pool(episodes, theta, state_values(mdp, pi, gamma=0.9), gamma=0.9)
    return GradientVarianceLab(pool, exact_policy_gradient(mdp, theta, gamma=0.9), component=(0, 0),
                               state_names=mdp.state_names, action_names=mdp.action_names)


def cases() -> list[Case]:
    state = {}

    def setup():
        if "lab" not in state:
            state["lab"] = _lab()
            state["sizes"] = itertools.cycle([1, 2, 3, 5, 8, 13, 21, 34, 55, 4])
            state["baselines"] = itertools.cycle(["none", "average return", "V(s_t)", "advantage (TD)"])

    def slider():
        state["lab"].update(batch_size=next(state["sizes"]))

    def toggle():
        state["lab"].update(baseline=next(state["baselines"]))

    return [
        Case("variance lab: batch-size slider (20 000 episodes; new frame + redraw)", slider, budget_s=0.1,
             setup=setup, rounds=15),
        Case("variance lab: baseline toggle (redraw)", toggle, budget_s=0.1, setup=setup, rounds=15),
    ]
