"""The exercises of lessons 01 to 07: values, targets, returns, gradient estimates, a step of actor-critic.

Each exercise's reference is the library's own computation (``rlviz.n_step_returns``,
``rlviz.gae_advantages``, ``rlviz.critic_advantages``, ...); each mistake is the
same computation done the usual wrong way, on the same data.
"""

from __future__ import annotations

import numpy as np

from rlviz.actor_critic import actor_gradient, critic_advantages
from rlviz.episodes import Episode
from rlviz.exercises.checker import Exercise, Mistake, register
from rlviz.mdp import action_values, advantage_values, state_values
from rlviz.problems import instrument_mdp, instrument_policy, near_far_mdp, two_trajectory_episodes
from rlviz.returns import discounted_returns, gae_advantages, n_step_returns
from rlviz.value_estimation import batch_monte_carlo_values, batch_td_values

# --- 01: value, Q-function and advantage ---------------------------------------------

_INSTRUMENT = dict(days=30, learn_probability=0.1, practise=0.5)


def _instrument():
    mdp = instrument_mdp(days=_INSTRUMENT["days"], learn_probability=_INSTRUMENT["learn_probability"])
    policy = instrument_policy(practise=_INSTRUMENT["practise"])
    return mdp, policy, state_values(mdp, policy, gamma=1.0), mdp.action_names.index("TV")


def _q_a_tv():
    mdp, policy, _, tv = _instrument()
    return [action_values(mdp, policy, gamma=1.0)[0, tv], advantage_values(mdp, policy, gamma=1.0)[0, tv]]


def _q_a_same_state():
    _, _, V, _ = _instrument()
    return [V[0], 0.0]


def _q_a_sign():
    q, a = _q_a_tv()
    return [q, -a]


def _q_a_no_next():
    mdp, _, V, tv = _instrument()
    return [mdp.rewards[0, tv], mdp.rewards[0, tv] - V[0]]


register(Exercise(
    id="01.1", title="Q and advantage of watching TV on day 0",
    answer="(Q(s_0, TV), A(s_0, TV)) under the policy that practises with probability 0.5", shape=(2,),
    entries=("Q(s_0, TV)", "A(s_0, TV)"),
    reference=_q_a_tv,
    mistakes=(
        Mistake("same_state", "used V(s_0) for the next state's value",
                _q_a_same_state,
                "TV moves you to day 1: Q(s_0, TV) = r(s_0, TV) + sum over s' of P(s'|s_0, TV) V(s'), with s' the next day."),
        Mistake("advantage_sign", "took V - Q for the advantage",
                _q_a_sign, "The advantage is A = Q - V: how much better the action is than the policy's average."),
        Mistake("forgot_next_value", "left out the value of the next state",
                _q_a_no_next, "Q counts everything that follows the action, not only its reward: add E[V(s')]."),
    ),
    hints=("Use the one-step decomposition Q(s, a) = r(s, a) + sum_s' P(s'|s, a) V(s'): mdp.rewards, "
           "mdp.transitions and V_half hold its pieces; then A = Q - V.",
           "Watching TV earns nothing today and leaves you unable to play tomorrow: which state is s'?",
           "A(s_0, TV) should be small and negative: a day without practice costs a little chance of playing."),
))

# --- 02: Monte Carlo against bootstrapping -------------------------------------------


def _trajectories():
    episodes, names = two_trajectory_episodes()
    return episodes, names


def _pink(episodes):
    _, names = _trajectories()
    pink = names.index("pink")
    n = len(names)
    return [batch_monte_carlo_values(episodes, n, gamma=1.0)[pink],
            batch_td_values(episodes, n, gamma=1.0)[pink]]


def _pink_three():
    episodes, _ = _trajectories()
    return _pink(episodes + [episodes[1]])


def _pink_two_blue():
    episodes, _ = _trajectories()
    return [_pink_three()[0], _pink(episodes)[1]]


def _pink_no_bootstrap():
    mc, _ = _pink_three()
    return [mc, mc]


def _pink_swapped():
    mc, td = _pink_three()
    return [td, mc]


register(Exercise(
    id="02.1", title="Batch Monte Carlo and bootstrapped values of pink, with tau_2 seen twice",
    answer="(Monte Carlo estimate of pink, bootstrapped estimate of pink)", shape=(2,),
    entries=("Monte Carlo V(pink)", "bootstrapped V(pink)"),
    reference=_pink_three,
    mistakes=(
        Mistake("blue_from_old_batch", "bootstrapped from blue's estimate of the two-trajectory batch",
                _pink_two_blue,
                "The bootstrapped estimate is refitted on the new batch: blue now has three labels."),
        Mistake("no_bootstrap", "gave pink its Monte Carlo label in both estimates",
                _pink_no_bootstrap,
                "The bootstrapped label of pink is its reward plus V-hat(blue), not the return that followed pink."),
        Mistake("swapped", "swapped the two estimates",
                _pink_swapped, "The first entry is Monte Carlo (only the trajectories through pink), the second bootstrapped."),
    ),
    hints=("Monte Carlo: average the returns that followed pink. Bootstrapped: pink's reward plus V-hat(blue).",
           "Which trajectories pass through pink? And what does blue's estimate become with three trajectories?",
           "Blue is followed by -1 once and by +1 twice now."),
))

# --- 03: n-step returns and GAE ------------------------------------------------------

_EPISODE = dict(gamma=0.9, r=np.array([0.0, -0.5, 0.0, 2.0, 1.0]), v_hat=np.array([1.0, 0.8, 1.5, 2.2, 0.9]))
_N = 3


def _n_step(r, v, gamma, n, *, power=None, past_end=False, past_end_power=None, bootstrap_shift=0):
    # The n-step target written out, with switches for the usual mistakes.  past_end bootstraps from the
    # last state after the episode's end, discounted by gamma^steps (or gamma^past_end_power).
    T = len(r)
    out = np.zeros(T)
    for t in range(T):
        steps = min(n, T - t)
        out[t] = sum(gamma**k * r[t + k] for k in range(steps))
        b = t + n + bootstrap_shift
        p = n if power is None else power
        if b < T:
            out[t] += gamma**p * v[b]
        elif past_end:
            out[t] += gamma ** (steps if past_end_power is None else past_end_power) * v[T - 1]
    return out


def _targets():
    e = _EPISODE
    return n_step_returns(e["r"], e["v_hat"], gamma=e["gamma"], n=_N)


def _mistaken_targets(**kwargs):
    e = _EPISODE
    return lambda: _n_step(e["r"], e["v_hat"], e["gamma"], _N, **kwargs)


register(Exercise(
    id="03.1", title="3-step targets by hand",
    answer="the five 3-step targets y_0, ..., y_4", shape=(5,),
    entries=tuple(f"y_{t}" for t in range(5)),
    reference=_targets,
    mistakes=(
        Mistake("forgot_gamma_n", "forgot gamma^n on the bootstrap", _mistaken_targets(power=0),
                "The bootstrap V-hat(s_{t+n}) comes n steps later, so it is discounted by gamma^n, like a reward there."),
        Mistake("gamma_n_minus_1", "discounted the bootstrap by gamma^(n-1)", _mistaken_targets(power=_N - 1),
                "The last reward is discounted by gamma^(n-1); the bootstrap, one step later, by gamma^n."),
        Mistake("bootstrapped_past_end", "bootstrapped past the episode's end", _mistaken_targets(past_end=True),
                "When t + n >= T the episode has ended: after termination there is nothing to bootstrap from."),
        Mistake("bootstrap_index_clamped", "clamped the bootstrap's index to the last state (v_hat[min(t + 3, 4)])",
                _mistaken_targets(past_end=True, past_end_power=_N),
                "v_hat[4] is the value of the last state the episode visited, not of a state after its end: when "
                "t + n >= T the episode has ended, and the target is the rewards that exist, with no bootstrap."),
        Mistake("window_off_by_one", "bootstrapped from s_{t+n-1} (the reward window off by one)",
                _mistaken_targets(bootstrap_shift=-1),
                "n rewards r_t, ..., r_{t+n-1}, then the value of the state reached after them: s_{t+n}."),
        Mistake("undiscounted", "left gamma out",
                lambda: _n_step(_EPISODE["r"], _EPISODE["v_hat"], 1.0, _N),
                "gamma = 0.9 here: the k-th reward after t is weighted gamma^k."),
    ),
    hints=("y_t = r_t + gamma r_{t+1} + gamma^2 r_{t+2} + gamma^3 V-hat(s_{t+3}), while t + 3 < 5.",
           "Write y_1 first: which three rewards, which state's value, which power of gamma?",
           "For y_2, y_3, y_4 the episode ends within the window: only the rewards that exist, no bootstrap.",
           "Check y_4: it is just the last reward."),
    given=dict(_EPISODE),
))


def _gae(r, v, gamma, lambda_, *, decay=None, next_last=0.0):
    next_v = np.append(v[1:], next_last)
    delta = r + gamma * next_v - v
    decay = gamma * lambda_ if decay is None else decay
    out = np.zeros_like(delta)
    acc = 0.0
    for t in reversed(range(len(r))):
        acc = delta[t] + decay * acc
        out[t] = acc
    return out


_LAMBDA = 0.8


def _advantages():
    e = _EPISODE
    return gae_advantages(e["r"], e["v_hat"], gamma=e["gamma"], lambda_=_LAMBDA)


def _gae_swapped():
    e = _EPISODE
    return gae_advantages(e["r"], e["v_hat"], gamma=_LAMBDA, lambda_=e["gamma"])


register(Exercise(
    id="03.2", title="GAE advantages of the same episode, lambda = 0.8",
    answer="the five GAE advantages A_0, ..., A_4 with gamma = 0.9, lambda = 0.8", shape=(5,),
    entries=tuple(f"A_{t}" for t in range(5)),
    reference=_advantages,
    mistakes=(
        Mistake("lambda_gamma_swapped", "swapped lambda and gamma", _gae_swapped,
                "gamma discounts inside each TD error, delta_t = r_t + gamma V(s_{t+1}) - V(s_t); "
                "the sum of the deltas decays by gamma * lambda."),
        Mistake("decay_lambda_only", "decayed the sum of TD errors by lambda alone",
                lambda: _gae(_EPISODE["r"], _EPISODE["v_hat"], _EPISODE["gamma"], _LAMBDA, decay=_LAMBDA),
                "A_t = sum_k (gamma lambda)^k delta_{t+k}: gamma as well as lambda, at every step."),
        Mistake("bootstrapped_past_end", "bootstrapped past the episode's end",
                lambda: _gae(_EPISODE["r"], _EPISODE["v_hat"], _EPISODE["gamma"], _LAMBDA, next_last=_EPISODE["v_hat"][-1]),
                "The episode terminates after r_4: V(s_5) = 0 in the last TD error."),
        Mistake("returns_not_advantages", "gave the lambda-returns, not the advantages",
                lambda: _advantages() + _EPISODE["v_hat"],
                "The advantage is the lambda-return minus V-hat(s_t)."),
    ),
    hints=("First the TD errors delta_t = r_t + gamma V-hat(s_{t+1}) - V-hat(s_t) (V-hat(s_5) = 0), then "
           "A_t = delta_t + gamma lambda A_{t+1}, from the end.",
           "Start at t = 4: A_4 = delta_4. Then go backwards.",
           "Check delta_4 = r_4 - V(s_4): the episode has ended."),
    given=dict(_EPISODE, lambda_=_LAMBDA),
))

# --- 04: the discount factor as a probability of death --------------------------------

_NEAR_FAR = dict(gamma=0.8, distance=4, near_reward=1.0, far_reward=10.0)


def _near_far_values():
    p = _NEAR_FAR
    mdp = near_far_mdp(distance=p["distance"], near_reward=p["near_reward"], far_reward=p["far_reward"])
    take, walk = np.zeros((mdp.n_states, 2)), np.zeros((mdp.n_states, 2))
    take[:, 0] = walk[:, 1] = 1.0
    return [state_values(mdp, take, gamma=p["gamma"])[0], state_values(mdp, walk, gamma=p["gamma"])[0]]


def _near_far_formula(*, take_once=False, walk_once=False, period=None):
    g, d = _NEAR_FAR["gamma"], _NEAR_FAR["distance"]
    period = d + 1 if period is None else period
    take = _NEAR_FAR["near_reward"] * (1.0 if take_once else 1.0 / (1.0 - g))
    walk = g**d * _NEAR_FAR["far_reward"] * (1.0 if walk_once else 1.0 / (1.0 - g**period))
    return [take, walk]


register(Exercise(
    id="04.1", title="Values of 'always take' and 'always walk' from home, gamma = 0.8",
    answer="(V_take(home), V_walk(home)) for the near-far task with distance 4", shape=(2,),
    entries=("V_take(home)", "V_walk(home)"),
    reference=_near_far_values,
    mistakes=(
        Mistake("one_visit_only", "counted the far reward only once",
                lambda: _near_far_formula(walk_once=True),
                "The walker comes home and walks out again: the far reward recurs every d + 1 steps (a geometric series)."),
        Mistake("period_off_by_one", "made the cycle d steps long instead of d + 1",
                lambda: _near_far_formula(period=_NEAR_FAR["distance"]),
                "d walks out, then the walk from the last state that collects the reward and goes home: d + 1 steps."),
        Mistake("take_once", "counted the near reward only once",
                lambda: _near_far_formula(take_once=True),
                "Taking brings you home, where you take again: near_reward every step, r / (1 - gamma)."),
    ),
    hints=("V_take = sum over steps k of gamma^k * near_reward. V_walk: the far reward comes at step k = distance, "
           "then every distance + 1 steps.",
           "Both are geometric series: what is the first term and what is the ratio?",
           "Death view: each step you survive with probability gamma; how many steps until the far reward?"),
    given=dict(_NEAR_FAR),
))

# --- 05: policy-gradient weights and a gradient estimate ------------------------------

# An episode the lab's MDP can produce (walk_forward_mdp(4, progress=0.25)): three careful steps, each
# gaining a position (0.25), then a lunge from position 3 that falls (a fall pays 0).
_PG = dict(gamma=0.9, rewards=np.array([0.25, 0.25, 0.25, 0.0]), baseline=0.2,
           scores=np.array([[0.5, -0.5], [0.3, -0.3], [0.6, -0.6], [-0.4, 0.4]]))


def _discounted(rewards, gamma):
    return discounted_returns(rewards, gamma=gamma)


def _psi(*, discount_t=True, drop_now=False, total=False):
    g, r = _PG["gamma"], _PG["rewards"]
    G = _discounted(r, g)
    t = np.arange(len(r))
    if total:
        return np.full(len(r), G[0])
    if drop_now:
        G = G - r
    return g**t * G if discount_t else G


register(Exercise(
    id="05.1", title="What multiplies the scores: gamma^t Psi_t with the reward-to-go weight Psi_t = G_t",
    answer="the four factors gamma^t G_t, t = 0..3, that multiply the episode's scores", shape=(4,),
    entries=tuple(f"gamma^{t} G_{t}" for t in range(4)),
    reference=_psi,
    mistakes=(
        Mistake("forgot_gamma_t", "forgot the gamma^t in front of G_t", lambda: _psi(discount_t=False),
                "The discounted objective multiplies step t's weight G_t by gamma^t: gamma^t G_t."),
        Mistake("total_return", "used the total return G_0 at every step", lambda: _psi(total=True),
                "The reward-to-go drops the rewards before t: they cannot depend on a_t."),
        Mistake("window_off_by_one", "started the reward-to-go at r_{t+1} (window off by one)",
                lambda: _psi(drop_now=True),
                "G_t = r_t + gamma r_{t+1} + ...: the action's own reward r_t follows it and counts."),
    ),
    hints=("G_t = sum_{t' >= t} gamma^(t'-t) r_t' (compute it backwards: G_t = r_t + gamma G_{t+1}), then multiply "
           "the weight G_t by gamma^t.",
           "Start from the end: G_3 = r_3.",
           "The first factor is G_0 (gamma^0 = 1); check it first."),
    given={k: _PG[k] for k in ("gamma", "rewards")},
))


def _gradient(*, baseline_on_score=False, discount_t=True, baseline_discounted=True, baseline=True):
    g, r, scores = _PG["gamma"], _PG["rewards"], _PG["scores"]
    b = _PG["baseline"] if baseline else 0.0
    G = _discounted(r, g)
    d = g ** np.arange(len(r)) if discount_t else np.ones(len(r))
    if baseline_on_score:
        return (scores - b).T @ (d * G)
    weights = d * (G - b) if baseline_discounted else d * G - b
    return scores.T @ weights


register(Exercise(
    id="05.2", title="One episode's gradient estimate with a constant baseline",
    answer="the gradient estimate sum_t score_t gamma^t (G_t - b), a vector of 2", shape=(2,),
    entries=("component 0", "component 1"),
    reference=_gradient,
    mistakes=(
        Mistake("baseline_on_score", "subtracted the baseline from the score instead of the return",
                lambda: _gradient(baseline_on_score=True),
                "The baseline is subtracted from the return: score_t times gamma^t (G_t - b)."),
        Mistake("forgot_gamma_t", "forgot the gamma^t", lambda: _gradient(discount_t=False),
                "Each step's score is multiplied by gamma^t (G_t - b)."),
        Mistake("baseline_not_discounted", "subtracted b after discounting (gamma^t G_t - b)",
                lambda: _gradient(baseline_discounted=False),
                "The baseline belongs with the return it is compared to: gamma^t (G_t - b)."),
        Mistake("no_baseline", "left out the baseline", lambda: _gradient(baseline=False),
                "This estimate subtracts the constant baseline b = 0.2 from every return: gamma^t (G_t - b)."),
    ),
    hints=("First G_t (as in 05.1), then the factors gamma^t (G_t - b) (the weight G_t - b times gamma^t), then "
           "sum_t factors[t] * scores[t].",
           "The result has one entry per policy parameter: scores.T @ factors.",
           "The two scores of each step sum to zero, so the two components should be opposite."),
    given=dict(_PG),
))

# --- 06: a critic's TD errors inside the gradient ------------------------------------------

# One episode of lesson 05's lab MDP (four positions, progress 0.25), judged by a critic's table V-hat
# (fitted to a small batch: not the exact V). The policy is the lab's: a table of logits theta[s, a] at
# theta = 0, so the score of step t is +-0.5 in row s_t only (+0.5 for the action taken).
_CRITIC_PG = dict(gamma=0.9, states=np.array([0, 1, 2, 3]), actions=np.array([0, 0, 0, 1]),
                  rewards=np.array([0.25, 0.25, 0.25, 0.0]), values=np.array([0.6, 0.7, 0.72, 0.85, 0.0, 0.0]))


def _critic_episode():
    p = _CRITIC_PG
    return Episode(p["states"], p["actions"], p["rewards"], True, False, 5)


def _critic_gradient():
    p = _CRITIC_PG
    episode = _critic_episode()
    advantages = critic_advantages([episode], p["values"], gamma=p["gamma"])
    return actor_gradient([episode], np.zeros((6, 2)), advantages, gamma=p["gamma"])[:4, 0]


def _critic_gradient_mistake(*, discount_t=True, gamma_next=None, monte_carlo=False, score=None):
    p = _CRITIC_PG
    g, v, r, s = p["gamma"], p["values"], p["rewards"], p["states"]
    next_v = np.append(v[s[1:]], 0.0)
    if monte_carlo:
        advantage = discounted_returns(r, gamma=g) - v[s]
    else:
        advantage = r + (g if gamma_next is None else gamma_next) * next_v - v[s]
    step_score = np.where(p["actions"] == 0, 0.5, -0.5) if score is None else score
    return step_score * (g ** np.arange(len(r)) if discount_t else 1.0) * advantage


register(Exercise(
    id="06.1", title="One episode's gradient with a critic's TD errors (the 'step' column)",
    answer="dJ/dtheta[s, step] for the positions s = 0..3, from this one episode", shape=(4,),
    entries=tuple(f"position {s}" for s in range(4)),
    reference=_critic_gradient,
    mistakes=(
        Mistake("forgot_gamma_t", "forgot the gamma^t in front of the advantage",
                lambda: _critic_gradient_mistake(discount_t=False),
                "The discounted objective weights step t by gamma^t: score times gamma^t delta_t."),
        Mistake("forgot_gamma", "forgot gamma on V-hat(s_{t+1})", lambda: _critic_gradient_mistake(gamma_next=1.0),
                "The next state's value comes one step later: delta_t = r_t + gamma V-hat(s_{t+1}) - V-hat(s_t)."),
        Mistake("monte_carlo_advantage", "used the reward-to-go minus V-hat(s_t), not the TD error",
                lambda: _critic_gradient_mistake(monte_carlo=True),
                "The actor-critic's advantage replaces the sampled future after one step by the critic: "
                "delta_t = r_t + gamma V-hat(s_{t+1}) - V-hat(s_t)."),
        Mistake("score_ignores_action", "gave every step the score +0.5 in the 'step' column, the lunge too",
                lambda: _critic_gradient_mistake(score=np.full(4, 0.5)),
                "The score is 1[a = step] - pi(step | s): +0.5 where the step was taken, -0.5 where the lunge was."),
        Mistake("score_without_pi", "used 1[a = step] as the score, without subtracting pi(step | s)",
                lambda: _critic_gradient_mistake(score=np.array([1.0, 1.0, 1.0, 0.0])),
                "For a softmax, d log pi(a | s) / d theta[s, a'] = 1[a' = a] - pi(a' | s); at theta = 0, pi = 0.5."),
    ),
    hints=("First delta_t = r_t + gamma V-hat(s_{t+1}) - V-hat(s_t) (0 after the fall), then the 'step' score "
           "+0.5 or -0.5 (the action taken), then score times gamma^t delta_t, one per position.",
           "Each position is visited once, so each entry comes from one step alone.",
           "The last move was a lunge: its score in the 'step' column is -0.5."),
    given={k: _CRITIC_PG[k] for k in ("gamma", "states", "actions", "rewards", "values")},
))

# --- 06: step 3 of the five-step algorithm -------------------------------------------

# The states are visited out of the table's order, and the table's entry of state 4 (never visited) is not 0:
# an answer that reads the table at the time step (values[1:5] - values[:4]) is wrong.
_STEP3 = dict(gamma=0.9, states=np.array([1, 3, 0, 2]), rewards=np.array([0.0, 0.1, 0.0, -1.0]),
              values=np.array([0.3, 0.35, 0.4, 0.2, 0.6, 0.5]), final_state=5)


def _step3_episode():
    p = _STEP3
    return Episode(p["states"], np.zeros(len(p["states"]), dtype=int), p["rewards"], True, False, p["final_state"])


def _step3():
    episode = _step3_episode()
    return critic_advantages([episode], _STEP3["values"], gamma=_STEP3["gamma"])[:, 0]


def _step3_mistake(*, past_end=False, gamma=None, sign=1.0, same_state=False, time_indexed=False):
    p = _STEP3
    g = p["gamma"] if gamma is None else gamma
    v = p["values"]
    next_v = np.append(v[p["states"][1:]], v[p["final_state"]] if past_end else 0.0)
    if same_state:
        next_v = v[p["states"]]
    if time_indexed:  # values[t + 1] - values[t]: the time step used as the table's index, the end not handled
        T = len(p["states"])
        return p["rewards"] + g * v[1:T + 1] - v[:T]
    return sign * (p["rewards"] + g * next_v - v[p["states"]])


register(Exercise(
    id="07.1", title="Step 3 by hand: the advantages of one terminated episode",
    answer="the four advantages A_0, ..., A_3 = r_t + gamma V(s_{t+1}) - V(s_t)", shape=(4,),
    entries=tuple(f"A_{t}" for t in range(4)),
    reference=_step3,
    mistakes=(
        Mistake("bootstrapped_past_end", "bootstrapped past the episode's end",
                lambda: _step3_mistake(past_end=True),
                "The episode terminated: V(s_T) = 0, whatever the critic's table holds for the final state."),
        Mistake("forgot_gamma", "forgot gamma on V(s_{t+1})", lambda: _step3_mistake(gamma=1.0),
                "The next state's value comes one step later: gamma V(s_{t+1})."),
        Mistake("sign_reversed", "computed V(s_t) - r_t - gamma V(s_{t+1})", lambda: _step3_mistake(sign=-1.0),
                "The advantage is what happened minus what was expected: r_t + gamma V(s_{t+1}) - V(s_t)."),
        Mistake("same_state", "used V(s_t) where V(s_{t+1}) belongs", lambda: _step3_mistake(same_state=True),
                "The bootstrap is the value of the state the step led to, s_{t+1}."),
        Mistake("time_indexed", "read the table at the time step (values[t + 1] - values[t])",
                lambda: _step3_mistake(time_indexed=True),
                "t counts the time steps; the table is indexed by the state visited at time t, s_t = states[t]: "
                "V(s_t) = values[states[t]]. And after the last step (t = 3) the episode terminated: the value "
                "after it is 0, whatever the table holds."),
    ),
    hints=("A_t = r_t + gamma * V(s_{t+1}) - V(s_t) for the time steps t = 0..3, where V(s_t) = values[states[t]] "
           "(t is the time step, states[t] the table's index) and the value after the last step is 0 (terminated).",
           "The last step fell: what is the value after a termination?",
           "A_0 involves values[states[0]] and values[states[1]] only; work it out first."),
    given=dict(_STEP3),
))
