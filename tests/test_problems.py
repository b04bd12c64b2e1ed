"""Tests of rlviz.problems: the random walk, the instrument example, Figure 5, the death state."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rlviz.mdp import action_values, advantage_values, state_values
from rlviz.sampling import sample_episodes
from rlviz.problems import (
    death_state_mdp,
    effective_horizon,
    instrument_mdp,
    near_far_mdp,
    random_walk_mdp,
    random_walk_true_values,
    sample_death_state_returns,
    two_trajectory_episodes,
)
from tests.test_mdp import random_mdp


# ----------------------------------------------------------------------------
# Random walk
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("n_states", [1, 5, 19])
def test_random_walk_closed_form_matches_the_linear_solve(n_states):
    mdp = random_walk_mdp(n_states)
    values = state_values(mdp, np.ones((n_states + 2, 1)), gamma=1.0)
    np.testing.assert_allclose(values[1:-1], random_walk_true_values(n_states), atol=1e-12)
    assert values[0] == values[-1] == 0.0


def test_random_walk_layout():
    mdp = random_walk_mdp(19)
    assert mdp.n_states == 21 and mdp.n_actions == 1
    assert mdp.terminal.tolist() == [True] + [False] * 19 + [True]
    assert mdp.initial_distribution[10] == 1.0
    np.testing.assert_allclose(mdp.transitions[5, 0, [4, 6]], [0.5, 0.5])
    assert mdp.rewards[1, 0] == -0.5 and mdp.rewards[19, 0] == 0.5  # expected rewards at the ends


def test_random_walk_episodes_start_in_the_middle_and_end_at_an_end():
    mdp = random_walk_mdp(5)
    for e in sample_episodes(mdp, np.ones((7, 1)), n_episodes=50, rng=np.random.default_rng(0)):
        assert e.states[0] == 3 and e.terminated and e.final_state in (0, 6)
        assert (np.abs(np.diff(np.append(e.states, e.final_state))) == 1).all()


def test_random_walk_needs_an_odd_size():
    with pytest.raises(ValueError, match="n_states must be odd"):
        random_walk_mdp(4)


def test_random_walk_true_values_need_an_odd_size():
    with pytest.raises(ValueError, match="n_states must be odd"):
        random_walk_true_values(6)


# ----------------------------------------------------------------------------
# Instrument example
# ----------------------------------------------------------------------------

def always(action, mdp):
    policy = np.zeros((mdp.n_states, mdp.n_actions))
    policy[:, action] = 1.0
    return policy


def test_instrument_always_beach_matches_the_lecture():
    mdp = instrument_mdp()
    policy = always(0, mdp)
    v = state_values(mdp, policy, gamma=1.0)
    q = action_values(mdp, policy, gamma=1.0)
    a = advantage_values(mdp, policy, gamma=1.0)
    assert v[0] == 0.0
    assert q[0, 1] == 0.0 and a[0, 1] == 0.0           # TV: no better than the beach
    assert q[0, 2] == pytest.approx(0.1) and a[0, 2] > 0  # one practice, then beach


@pytest.mark.parametrize("q_practise", [0.0, 0.3, 1.0])
def test_instrument_closed_form(q_practise):
    mdp = instrument_mdp(days=30, learn_probability=0.1)
    policy = np.zeros((32, 3))
    policy[:, 0] = 1.0 - q_practise
    policy[:, 2] = q_practise
    days_left = 30 - np.arange(30)
    np.testing.assert_allclose(state_values(mdp, policy, gamma=1.0)[:30],
                               1.0 - (1.0 - 0.1 * q_practise) ** days_left, atol=1e-12)


def test_instrument_sampled_success_rate():
    mdp = instrument_mdp()
    policy = always(2, mdp)
    episodes = sample_episodes(mdp, policy, n_episodes=4000, rng=np.random.default_rng(0))
    success = np.array([e.final_state == 30 for e in episodes])
    np.testing.assert_array_equal([e.rewards.sum() for e in episodes], success.astype(float))
    assert abs(success.mean() - (1 - 0.9 ** 30)) < 4 * np.sqrt(0.05 / 4000)


def test_instrument_rejects_a_bad_learning_probability():
    with pytest.raises(ValueError, match="learn_probability must lie in"):
        instrument_mdp(learn_probability=1.2)


# ----------------------------------------------------------------------------
# Figure 5
# ----------------------------------------------------------------------------

def test_two_trajectories():
    episodes, names = two_trajectory_episodes()
    assert names == ("pink", "blue", "green")
    (s1, r1), (s2, r2) = episodes
    assert s1.tolist() == [0, 1] and r1.sum() == -1.0
    assert s2.tolist() == [2, 1] and r2.sum() == 1.0


# ----------------------------------------------------------------------------
# Death state
# ----------------------------------------------------------------------------

@given(st.integers(0, 2**32 - 1), st.integers(2, 5), st.integers(1, 3), st.integers(0, 1),
       st.floats(0.0, 0.99))
def test_death_state_undiscounted_values_equal_discounted_values(seed, n_states, n_actions, n_terminal,
                                                                 gamma):
    mdp, policy = random_mdp(seed, n_states, n_actions, n_terminal)
    dead = death_state_mdp(mdp, gamma=gamma)
    dead_policy = np.vstack([policy, np.full((1, n_actions), 1.0 / n_actions)])
    np.testing.assert_allclose(state_values(dead, dead_policy, gamma=1.0)[:-1],
                               state_values(mdp, policy, gamma=gamma), atol=1e-9)
    np.testing.assert_allclose(action_values(dead, dead_policy, gamma=1.0)[:-1],
                               action_values(mdp, policy, gamma=gamma), atol=1e-9)


def test_death_state_transitions_depend_on_gamma():
    mdp, _ = random_mdp(0, 3, 2)
    a, b = death_state_mdp(mdp, gamma=0.9), death_state_mdp(mdp, gamma=0.5)
    np.testing.assert_allclose(a.transitions[:3, :, 3], 0.1)
    np.testing.assert_allclose(b.transitions[:3, :, 3], 0.5)
    np.testing.assert_allclose(a.transitions[:3, :, :3], 0.9 * mdp.transitions)
    assert a.terminal[-1] and a.state_names[-1] == "death"


def test_death_state_lifetime_is_geometric_with_mean_effective_horizon():
    mdp, policy = random_mdp(1, 3, 2)  # no terminal states of its own
    gamma = 0.8
    dead = death_state_mdp(mdp, gamma=gamma)
    policy = np.vstack([policy, [[0.5, 0.5]]])
    episodes = sample_episodes(dead, policy, n_episodes=20000, rng=np.random.default_rng(0))
    lifetimes = np.array([len(e.rewards) for e in episodes])
    mean, sd = effective_horizon(gamma=gamma), np.sqrt(gamma) / (1 - gamma)
    assert abs(lifetimes.mean() - mean) < 4 * sd / np.sqrt(lifetimes.size)
    assert np.mean(lifetimes == 1) == pytest.approx(1 - gamma, abs=0.015)


@pytest.mark.slow
def test_death_state_sampled_undiscounted_returns_match_discounted_values():
    mdp = random_walk_mdp(5)
    gamma = 0.7
    dead = death_state_mdp(mdp, gamma=gamma)
    episodes = sample_episodes(dead, np.ones((8, 1)), n_episodes=20000, rng=np.random.default_rng(3))
    returns = np.array([e.rewards.sum() for e in episodes])
    target = state_values(mdp, np.ones((7, 1)), gamma=gamma)[3]
    assert abs(returns.mean() - target) < 4 * returns.std() / np.sqrt(returns.size)


def test_gamma_one_never_dies():
    mdp = random_walk_mdp(3)
    assert (death_state_mdp(mdp, gamma=1.0).transitions[:, :, -1][:-1] == 0).all()
    assert effective_horizon(gamma=1.0) == np.inf


def test_death_state_rejects_gamma_outside_unit_interval():
    with pytest.raises(ValueError, match="gamma must lie in"):
        death_state_mdp(random_walk_mdp(3), gamma=1.01)


def test_death_state_needs_a_finite_mdp():
    with pytest.raises(TypeError, match="mdp must be a FiniteMDP"):
        death_state_mdp(np.eye(3), gamma=0.9)


def test_effective_horizon_rejects_gamma_outside_unit_interval():
    with pytest.raises(ValueError, match="gamma must lie in"):
        effective_horizon(gamma=-0.5)


# ----------------------------------------------------------------------------
# Near/far task and sampled death-state returns
# ----------------------------------------------------------------------------

def near_far_policies(mdp):
    take, walk = np.zeros((mdp.n_states, 2)), np.zeros((mdp.n_states, 2))
    take[:, 0] = walk[:, 1] = 1.0
    return take, walk


@pytest.mark.parametrize("gamma", [0.3, 0.8, 0.97])
def test_near_far_closed_forms(gamma):
    mdp = near_far_mdp(distance=4, near_reward=1.0, far_reward=10.0)
    take, walk = near_far_policies(mdp)
    assert state_values(mdp, take, gamma=gamma)[0] == pytest.approx(1.0 / (1.0 - gamma))
    assert state_values(mdp, walk, gamma=gamma)[0] == pytest.approx(10 * gamma ** 4 / (1 - gamma ** 5))


def test_near_far_best_behaviour_switches_with_gamma():
    mdp = near_far_mdp()
    take, walk = near_far_policies(mdp)
    gammas = np.linspace(0.05, 0.99, 60)
    walk_better = [state_values(mdp, walk, gamma=g)[0] > state_values(mdp, take, gamma=g)[0] for g in gammas]
    assert not walk_better[0] and walk_better[-1]
    assert np.sum(np.diff(walk_better)) == 1  # exactly one switch


def test_near_far_rejects_infinite_rewards():
    with pytest.raises(ValueError, match="far_reward must be finite"):
        near_far_mdp(far_reward=np.inf)


@pytest.mark.parametrize("gamma", [0.5, 0.9])
def test_sampled_death_returns_are_unbiased_for_the_discounted_value(gamma):
    mdp = near_far_mdp()
    _, walk = near_far_policies(mdp)
    sample = sample_death_state_returns(mdp, walk, gamma=gamma, n_episodes=5000, rng=np.random.default_rng(2))
    assert sample.truncated == 0
    se = sample.returns.std() / np.sqrt(5000)
    assert abs(sample.returns.mean() - sample.discounted_value) < 4 * se
    se_life = sample.lifetimes.std() / np.sqrt(5000)
    assert abs(sample.lifetimes.mean() - effective_horizon(gamma=gamma)) < 4 * se_life


def test_sampled_death_returns_reject_gamma_one():
    mdp = near_far_mdp()
    with pytest.raises(ValueError, match=r"gamma must lie in \[0, 1\)"):
        sample_death_state_returns(mdp, near_far_policies(mdp)[0], gamma=1.0, n_episodes=1,
                                   rng=np.random.default_rng(0))
