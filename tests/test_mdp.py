"""Tests of rlviz.mdp: exact values by a linear solve, visitation, episode sampling."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rlviz
from rlviz.episodes import Episode
from rlviz.sampling import sample_episodes
from rlviz.mdp import (
    FiniteMDP,
    action_values,
    advantage_values,
    check_policy,
    discounted_visitation,
    state_values,
)


# ----------------------------------------------------------------------------
# Random small MDPs for the property tests
# ----------------------------------------------------------------------------

def random_mdp(seed: int, n_states: int, n_actions: int, n_terminal: int = 0, sparse: bool = False):
    """An MDP with random dynamics; the last ``n_terminal`` states are terminal."""
    rng = np.random.default_rng(seed)
    transitions = rng.random((n_states, n_actions, n_states)) ** 3
    if sparse:
        transitions *= rng.random(transitions.shape) < 0.5
        transitions[..., 0] += 1e-3  # every row keeps some mass
    transitions /= transitions.sum(axis=-1, keepdims=True)
    rewards = rng.normal(size=(n_states, n_actions))
    terminal = np.zeros(n_states, dtype=bool)
    if n_terminal:
        terminal[-n_terminal:] = True
        rewards[terminal] = 0.0
        transitions[terminal] = 0.0
        transitions[terminal, :, -1] = 1.0
    initial = rng.random(n_states) * ~terminal
    initial /= initial.sum()
    policy = rng.random((n_states, n_actions)) ** 2
    policy /= policy.sum(axis=1, keepdims=True)
    return FiniteMDP(transitions, rewards, initial, terminal=terminal), policy


mdp_cases = st.tuples(
    st.integers(0, 2**32 - 1), st.integers(2, 6), st.integers(1, 3), st.integers(0, 1),
    st.floats(0.0, 0.97),
)


def iterative_policy_evaluation(mdp, policy, gamma, sweeps=5000):
    """Plain reference: repeated Bellman backups (Sutton & Barto, section 4.1)."""
    values = np.zeros(mdp.n_states)
    for _ in range(sweeps):
        new = np.zeros(mdp.n_states)
        for s in range(mdp.n_states):
            if mdp.terminal[s]:
                continue
            for a in range(mdp.n_actions):
                new[s] += policy[s, a] * (mdp.rewards[s, a] + gamma * mdp.transitions[s, a] @ values)
        if np.max(np.abs(new - values)) < 1e-13:
            return new
        values = new
    return values


# ----------------------------------------------------------------------------
# Exact values: identities
# ----------------------------------------------------------------------------

@given(mdp_cases)
def test_v_is_expectation_of_q_under_policy(case):
    seed, n_states, n_actions, n_terminal, gamma = case
    mdp, policy = random_mdp(seed, n_states, n_actions, n_terminal)
    v = state_values(mdp, policy, gamma=gamma)
    q = action_values(mdp, policy, gamma=gamma)
    np.testing.assert_allclose((policy * q).sum(axis=1), v, atol=1e-10)


@given(mdp_cases)
def test_advantage_is_q_minus_v_and_averages_to_zero(case):
    seed, n_states, n_actions, n_terminal, gamma = case
    mdp, policy = random_mdp(seed, n_states, n_actions, n_terminal)
    v = state_values(mdp, policy, gamma=gamma)
    q = action_values(mdp, policy, gamma=gamma)
    adv = advantage_values(mdp, policy, gamma=gamma)
    np.testing.assert_allclose(adv, q - v[:, None], atol=1e-12)
    np.testing.assert_allclose((policy * adv).sum(axis=1), 0.0, atol=1e-10)


@given(mdp_cases)
def test_q_is_reward_plus_expected_next_value(case):
    seed, n_states, n_actions, n_terminal, gamma = case
    mdp, policy = random_mdp(seed, n_states, n_actions, n_terminal)
    v = state_values(mdp, policy, gamma=gamma)
    q = action_values(mdp, policy, gamma=gamma)
    live = ~mdp.terminal
    expected = mdp.rewards + gamma * np.einsum("sat,t->sa", mdp.transitions, v)
    np.testing.assert_allclose(q[live], expected[live], atol=1e-10)


@given(mdp_cases)
def test_linear_solve_matches_iterative_policy_evaluation(case):
    seed, n_states, n_actions, n_terminal, gamma = case
    mdp, policy = random_mdp(seed, n_states, n_actions, n_terminal)
    np.testing.assert_allclose(state_values(mdp, policy, gamma=gamma),
                               iterative_policy_evaluation(mdp, policy, gamma), atol=1e-9)


@given(mdp_cases)
def test_visitation_weights_rewards_into_start_value(case):
    seed, n_states, n_actions, n_terminal, gamma = case
    mdp, policy = random_mdp(seed, n_states, n_actions, n_terminal)
    d = discounted_visitation(mdp, policy, gamma=gamma)
    r_pi = (policy * mdp.rewards).sum(axis=1)
    v = state_values(mdp, policy, gamma=gamma)
    assert d @ r_pi == pytest.approx(mdp.initial_distribution @ v, abs=1e-9)
    assert (d >= -1e-12).all()
    assert (d[mdp.terminal] == 0).all()


def test_visitation_sums_to_effective_horizon_without_terminal_states():
    mdp, policy = random_mdp(3, 4, 2)
    assert discounted_visitation(mdp, policy, gamma=0.9).sum() == pytest.approx(10.0)


def test_visitation_matches_a_truncated_power_series():
    mdp, policy = random_mdp(5, 4, 2, n_terminal=1)
    p_pi = np.einsum("sa,sat->st", policy, mdp.transitions)
    p_pi[mdp.terminal] = 0.0  # the episode is over in a terminal state
    p_pi[:, mdp.terminal] = 0.0
    dist, total = mdp.initial_distribution.copy(), np.zeros(4)
    for t in range(2000):
        total += 0.95 ** t * dist
        dist = dist @ p_pi
    np.testing.assert_allclose(discounted_visitation(mdp, policy, gamma=0.95), total, atol=1e-10)


def test_undiscounted_values_with_terminal_states():
    # Chain 0 -> 1 -> terminal 2, reward 1 per step: V = (2, 1, 0).
    p = np.zeros((3, 1, 3))
    p[0, 0, 1] = p[1, 0, 2] = p[2, 0, 2] = 1.0
    mdp = FiniteMDP(p, [[1.0], [1.0], [0.0]], [1.0, 0.0, 0.0], terminal=[False, False, True])
    np.testing.assert_allclose(state_values(mdp, np.ones((3, 1)), gamma=1.0), [2.0, 1.0, 0.0])
    np.testing.assert_allclose(discounted_visitation(mdp, np.ones((3, 1)), gamma=1.0), [1.0, 1.0, 0.0])


def test_inputs_are_not_mutated_and_mdp_is_read_only():
    p = np.full((2, 1, 2), 0.5)
    r = np.ones((2, 1))
    mdp = FiniteMDP(p, r, [1.0, 0.0])
    p[0, 0, 0] = 0.9  # the caller's array may change later; the MDP keeps its copy
    assert mdp.transitions[0, 0, 0] == 0.5
    with pytest.raises(ValueError):
        mdp.transitions[0, 0, 0] = 1.0
    policy = np.ones((2, 1))
    state_values(mdp, policy, gamma=0.5)
    assert (policy == 1.0).all()


# ----------------------------------------------------------------------------
# Sampling
# ----------------------------------------------------------------------------

def test_sampled_returns_agree_with_exact_start_value():
    mdp, policy = random_mdp(11, 5, 2, n_terminal=1)
    gamma_free = state_values(mdp, policy, gamma=1.0)
    episodes = sample_episodes(mdp, policy, n_episodes=20000, rng=np.random.default_rng(1))
    returns = np.array([e.rewards.sum() for e in episodes])
    assert all(e.terminated and not e.truncated for e in episodes)
    stderr = returns.std() / np.sqrt(returns.size)
    assert abs(returns.mean() - mdp.initial_distribution @ gamma_free) < 4 * stderr


def test_sampled_actions_follow_the_policy():
    mdp, policy = random_mdp(2, 3, 3)
    episodes = sample_episodes(mdp, policy, n_episodes=50, rng=np.random.default_rng(0), max_steps=400)
    states = np.concatenate([e.states for e in episodes])
    actions = np.concatenate([e.actions for e in episodes])
    for s in range(3):
        freq = np.bincount(actions[states == s], minlength=3) / (states == s).sum()
        np.testing.assert_allclose(freq, policy[s], atol=0.05)


def test_sampled_transitions_follow_the_model():
    mdp, policy = random_mdp(4, 3, 2)
    episodes = sample_episodes(mdp, policy, n_episodes=40, rng=np.random.default_rng(0), max_steps=500)
    for e in episodes:
        nxt = np.append(e.states[1:], e.final_state)
        # every observed transition has positive probability, rewards are r(s, a)
        assert (mdp.transitions[e.states, e.actions, nxt] > 0).all()
        np.testing.assert_array_equal(e.rewards, mdp.rewards[e.states, e.actions])
    states = np.concatenate([e.states for e in episodes])
    actions = np.concatenate([e.actions for e in episodes])
    nexts = np.concatenate([np.append(e.states[1:], e.final_state) for e in episodes])
    picked = (states == 0) & (actions == 1)
    freq = np.bincount(nexts[picked], minlength=3) / picked.sum()
    np.testing.assert_allclose(freq, mdp.transitions[0, 1], atol=0.06)


def test_truncation_is_marked_and_keeps_the_final_state():
    mdp, policy = random_mdp(4, 3, 2)  # no terminal state: every episode is cut
    episodes = sample_episodes(mdp, policy, n_episodes=3, rng=np.random.default_rng(0), max_steps=7)
    for e in episodes:
        assert isinstance(e, Episode)
        assert e.truncated and not e.terminated and len(e.states) == 7
        assert 0 <= e.final_state < 3


def test_sampling_is_deterministic_given_the_seed():
    mdp, policy = random_mdp(4, 4, 2, n_terminal=1)
    a = sample_episodes(mdp, policy, n_episodes=20, rng=np.random.default_rng(7))
    b = sample_episodes(mdp, policy, n_episodes=20, rng=np.random.default_rng(7))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.states, y.states)
        np.testing.assert_array_equal(x.rewards, y.rewards)


def test_transition_rewards_are_sampled_per_next_state():
    mdp = rlviz.random_walk_mdp(5)
    episodes = sample_episodes(mdp, np.ones((7, 1)), n_episodes=200, rng=np.random.default_rng(0))
    for e in episodes:
        assert set(e.rewards[:-1].tolist()) <= {0.0}
        assert e.rewards[-1] == (1.0 if e.final_state == 6 else -1.0)


def test_top_level_exports():
    for name in ["FiniteMDP", "Episode", "state_values", "action_values", "advantage_values",
                 "discounted_visitation", "sample_episodes"]:
        assert hasattr(rlviz, name)


# ----------------------------------------------------------------------------
# Bad input: one test per case
# ----------------------------------------------------------------------------

def simple_mdp():
    return FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0], terminal=[False, True])


def test_gamma_above_one_is_rejected():
    with pytest.raises(ValueError, match="gamma must lie in"):
        state_values(simple_mdp(), np.ones((2, 1)), gamma=1.5)


def test_gamma_below_zero_is_rejected():
    with pytest.raises(ValueError, match="gamma must lie in"):
        discounted_visitation(simple_mdp(), np.ones((2, 1)), gamma=-0.1)


def test_transition_rows_not_summing_to_one_are_rejected():
    with pytest.raises(ValueError, match="transitions rows .* must sum to 1"):
        FiniteMDP([[[0.5, 0.4]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0])


def test_negative_transition_probability_is_rejected():
    with pytest.raises(ValueError, match="transitions must be non-negative"):
        FiniteMDP([[[1.5, -0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0])


def test_transition_shape_mismatch_is_rejected():
    with pytest.raises(ValueError, match=r"transitions must have shape \(S, A, S\)"):
        FiniteMDP(np.full((2, 1, 3), 1 / 3), [[1.0], [0.0]], [1.0, 0.0])


def test_reward_shape_mismatch_is_rejected():
    with pytest.raises(ValueError, match=r"rewards must have shape \(S, A\)"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0, 2.0], [0.0, 0.0]], [1.0, 0.0])


def test_nan_reward_is_rejected():
    with pytest.raises(ValueError, match="rewards must be finite"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[np.nan], [0.0]], [1.0, 0.0])


def test_infinite_reward_is_rejected():
    with pytest.raises(ValueError, match="rewards must be finite"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[np.inf], [0.0]], [1.0, 0.0])


def test_initial_distribution_not_summing_to_one_is_rejected():
    with pytest.raises(ValueError, match="initial_distribution entries must sum to 1"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [0.6, 0.0])


def test_initial_mass_on_a_terminal_state_is_rejected():
    with pytest.raises(ValueError, match="no mass on terminal states"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [0.5, 0.5], terminal=[False, True])


def test_reward_at_a_terminal_state_is_rejected():
    with pytest.raises(ValueError, match="rewards must be 0 at terminal states"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [2.0]], [1.0, 0.0], terminal=[False, True])


def test_terminal_flags_must_be_boolean():
    with pytest.raises(TypeError, match="terminal must be an array of bool"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0], terminal=[0, 1])


def test_transition_rewards_inconsistent_with_rewards_are_rejected():
    with pytest.raises(ValueError, match="expectation of transition_rewards"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0],
                  transition_rewards=np.zeros((2, 1, 2)))


def test_state_names_of_wrong_length_are_rejected():
    with pytest.raises(ValueError, match="state_names must have 2 entries"):
        FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0], state_names=["a"])


def test_policy_rows_not_summing_to_one_are_rejected():
    with pytest.raises(ValueError, match="policy rows policy\\[s\\] must sum to 1"):
        state_values(simple_mdp(), [[0.5], [1.0]], gamma=0.9)


def test_negative_policy_probability_is_rejected():
    mdp = FiniteMDP(np.full((1, 2, 1), 1.0), [[0.0, 0.0]], [1.0])
    with pytest.raises(ValueError, match="policy must be non-negative"):
        check_policy([[1.5, -0.5]], mdp)


def test_policy_of_wrong_shape_is_rejected():
    with pytest.raises(ValueError, match=r"policy must have shape \(S, A\)"):
        action_values(simple_mdp(), np.ones((3, 1)), gamma=0.9)


def test_undiscounted_values_of_a_never_ending_policy_are_rejected():
    mdp, policy = random_mdp(0, 3, 2)  # no terminal states
    with pytest.raises(ValueError, match="gamma = 1 needs every non-terminal state"):
        state_values(mdp, policy, gamma=1.0)


def test_undiscounted_visits_of_a_never_ending_policy_are_rejected():
    mdp, policy = random_mdp(0, 3, 2)  # no terminal states: every state is visited forever
    with pytest.raises(ValueError, match="gamma = 1 needs every state reachable from the start"):
        discounted_visitation(mdp, policy, gamma=1.0)


def test_undiscounted_visits_ignore_unreachable_recurrent_states():
    # State 0 starts and terminates into 1; state 2 loops forever but is never reached.
    mdp = FiniteMDP([[[0.0, 1.0, 0.0]], [[0.0, 1.0, 0.0]], [[0.0, 0.0, 1.0]]], [[1.0], [0.0], [0.0]],
                    [1.0, 0.0, 0.0], terminal=[False, True, False])
    np.testing.assert_allclose(discounted_visitation(mdp, np.ones((3, 1)), gamma=1.0), [1.0, 0.0, 0.0])


def test_sampling_needs_a_generator():
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        sample_episodes(simple_mdp(), np.ones((2, 1)), n_episodes=1, rng=0)


def test_sampling_needs_a_positive_number_of_episodes():
    with pytest.raises(ValueError, match="n_episodes must be an integer >= 1"):
        sample_episodes(simple_mdp(), np.ones((2, 1)), n_episodes=0, rng=np.random.default_rng(0))


def test_mdp_argument_must_be_a_finite_mdp():
    with pytest.raises(TypeError, match="mdp must be a FiniteMDP"):
        state_values("mdp", np.ones((2, 1)), gamma=0.9)


@given(st.integers(0, 2**32 - 1), st.integers(2, 6), st.integers(1, 3))
def test_undiscounted_identities_when_every_state_can_terminate(seed, n_states, n_actions):
    mdp, policy = random_mdp(seed, n_states, n_actions, n_terminal=1)
    v = state_values(mdp, policy, gamma=1.0)
    q = action_values(mdp, policy, gamma=1.0)
    np.testing.assert_allclose((policy * q).sum(axis=1), v, atol=1e-8)
    r_pi = (policy * mdp.rewards).sum(axis=1)
    p_pi = np.einsum("sa,sat->st", policy, mdp.transitions)
    live = ~mdp.terminal
    np.testing.assert_allclose(v[live], (r_pi + p_pi @ v)[live], atol=1e-8)
