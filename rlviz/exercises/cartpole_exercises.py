"""The exercises of lesson 08: the bootstrapped and the 2-step target with episode ends, on CartPole.

The data is a short CartPole rollout of one column: the first episode terminates (the pole
fell) after step 2; the rollout stops after step 5 with the second episode still running, and
marks that step truncated, the episode cut with the pole still up (``rlviz.cartpole.rollout``
does the same; the 500-step limit is the other cut).  ``v`` holds the
critic's :math:`\\hat V(s_t)`, ``v_next`` its :math:`\\hat V(s_{t+1})` (the state each step led to,
also where that state is terminal or where the episode was cut).  The references are
``rlviz.td_errors`` and ``rlviz.n_step_returns`` with ``terminated`` and ``truncated``; each
mistake is the same target computed the usual wrong way.
"""

from __future__ import annotations

import numpy as np

from rlviz.exercises.checker import Exercise, Mistake, register
from rlviz.returns import n_step_returns, td_errors

_ROLLOUT = dict(
    gamma=0.9,
    r=np.ones(6),
    terminated=np.array([False, False, True, False, False, False]),
    truncated=np.array([False, False, False, False, False, True]),
    v=np.array([20.0, 15.0, 4.0, 22.0, 25.0, 30.0]),
    v_next=np.array([15.0, 4.0, 3.0, 25.0, 30.0, 28.0]),
)


def _one_step():
    e = _ROLLOUT
    return e["v"] + td_errors(e["r"], e["v"], gamma=e["gamma"], terminated=e["terminated"],
                              truncated=e["truncated"], next_values=e["v_next"])


def _one_step_mistake(*, through_termination=False, cut_at_truncation=False, same_state=False):
    e = _ROLLOUT
    mask = np.ones(6)
    if not through_termination:
        mask[e["terminated"]] = 0.0
    if cut_at_truncation:
        mask[e["truncated"]] = 0.0
    bootstrap = e["v"] if same_state else e["v_next"]
    return lambda: e["r"] + e["gamma"] * mask * bootstrap


register(Exercise(
    id="08.1", title="The bootstrapped target with its masks",
    answer="the six bootstrapped targets y_0, ..., y_5 = r_t + gamma V̂(s_{t+1}) where the episode goes on",
    shape=(6,), entries=tuple(f"y_{t}" for t in range(6)),
    reference=_one_step,
    mistakes=(
        Mistake("bootstrapped_through_termination", "bootstrapped through the termination at t = 2",
                _one_step_mistake(through_termination=True),
                "s_3 after a termination is a terminal state: nothing comes after it, so y_2 = r_2 alone, "
                "whatever the network says about that state."),
        Mistake("no_bootstrap_at_truncation", "did not bootstrap at the truncation at t = 5",
                _one_step_mistake(cut_at_truncation=True),
                "The end of the rollout stopped the recording, not the cart: the pole was still up, so y_5 = r_5 + "
                "gamma V̂(s_6), with V̂(s_6) = v_next[5]."),
        Mistake("same_state_value", "bootstrapped from V̂(s_t) instead of V̂(s_{t+1})",
                _one_step_mistake(same_state=True),
                "The bootstrap is the value of the state the step led to: v_next[t] = V̂(s_{t+1}), not v[t]."),
        Mistake("both_ends_wrong", "bootstrapped through the termination and not at the truncation",
                _one_step_mistake(through_termination=True, cut_at_truncation=True),
                "The two ends are handled the other way round: no bootstrap after a termination, a bootstrap "
                "after a truncation."),
    ),
    hints=("y_t = r_t + gamma * v_next[t], the critic's V̂(s_{t+1}), inside an episode; after a termination "
           "there is no bootstrap.",
           "Which steps end an episode? terminated[2] and truncated[5]: treat them differently.",
           "y_2 = r_2 = 1; y_5 = 1 + 0.9 * 28."),
    given={k: v for k, v in _ROLLOUT.items()},
))

_N = 2


def _two_step():
    e = _ROLLOUT
    return n_step_returns(e["r"], e["v"], gamma=e["gamma"], n=_N, terminated=e["terminated"],
                          truncated=e["truncated"], next_values=e["v_next"])


def _two_step_by_hand(*, power=_N, through_termination=False, cut_at_truncation=False):
    # y_t = r_t + gamma r_{t+1} + gamma^2 V̂(s_{t+2}), the window stopped at the episode's end
    e = _ROLLOUT
    ends = e["terminated"] | e["truncated"]

    def targets():
        out = np.zeros(6)
        for t in range(6):
            total, k = 0.0, 0
            while True:
                total += e["gamma"] ** k * e["r"][t + k]
                step = t + k
                if ends[step] or k == _N - 1:
                    break
                k += 1
            last = t + k
            stop = ends[last]
            if e["terminated"][last]:
                bootstrap = e["v_next"][last] if through_termination else 0.0
            elif e["truncated"][last]:
                bootstrap = 0.0 if cut_at_truncation else e["v_next"][last]
            else:
                bootstrap = e["v_next"][last]
            discount = e["gamma"] ** (k + 1) if (stop or power == _N) else e["gamma"] ** power
            out[t] = total + discount * bootstrap
        return out
    return targets


register(Exercise(
    id="08.2", title="The 2-step target with its masks",
    answer="the six 2-step targets y_t = r_t + gamma r_{t+1} + gamma^2 V̂(s_{t+2}), stopped at a termination "
           "(no bootstrap) or a truncation (a bootstrap on v_next there)",
    shape=(6,), entries=tuple(f"y_{t}" for t in range(6)),
    reference=_two_step,
    mistakes=(
        Mistake("wrong_discount_power", "discounted the bootstrap by gamma instead of gamma^2",
                _two_step_by_hand(power=1),
                "V̂(s_{t+2}) comes two steps after s_t: it is discounted by gamma^2, one power more than the last "
                "reward r_{t+1}."),
        Mistake("bootstrapped_through_termination", "bootstrapped through the termination",
                _two_step_by_hand(through_termination=True),
                "y_1 and y_2 reach the termination after step 2: their windows stop there, with no bootstrap."),
        Mistake("no_bootstrap_at_truncation", "did not bootstrap at the truncation",
                _two_step_by_hand(cut_at_truncation=True),
                "y_4 and y_5 reach the cut after step 5: they end with gamma^k V̂(s_6) = gamma^k v_next[5], "
                "k the number of rewards they hold."),
    ),
    hints=("y_t = r_t + gamma r_{t+1} + gamma^2 v_next[t + 1] when step t is neither terminated nor truncated "
           "and step t + 1 is not terminated (a truncated step t + 1 gives the same form).",
           "y_0 uses V̂(s_2) = v_next[1]; y_1 stops at the termination: r_1 + gamma r_2.",
           "y_5 has one reward left before the cut: r_5 + gamma v_next[5]."),
    given={k: v for k, v in _ROLLOUT.items()},
))
