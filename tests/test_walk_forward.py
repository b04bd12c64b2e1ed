"""The walk-forward task: its structure, and the point that the CS224R (2025) Lecture 4 summary, Actor-Critic Methods
makes about failed episodes ("What is dissatisfying about policy gradients?")."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rlviz.mdp import advantage_values
from rlviz.episodes import Episode
from rlviz.sampling import sample_episodes
from rlviz.policies import softmax_probabilities
from rlviz.exact_gradient import policy_objective
from rlviz.walk_forward import CREDIT_ESTIMATORS, LUNGE, STEP, credit_assignment, walk_forward_mdp


def test_structure():
    mdp = walk_forward_mdp(5)
    assert mdp.n_states == 7 and mdp.n_actions == 2
    assert mdp.terminal.tolist() == [False] * 5 + [True, True]
    assert mdp.state_names[-2:] == ("goal", "fallen")
    np.testing.assert_allclose(mdp.transitions.sum(axis=2), 1.0)
    # A lunge covers two positions, or reaches the goal from the last one.
    assert mdp.transitions[1, LUNGE, 3] == pytest.approx(0.45)
    assert mdp.transitions[4, LUNGE, 5] == pytest.approx(0.45)


def test_the_reward_is_sparse_and_earned_only_at_the_goal():
    mdp = walk_forward_mdp(4)
    episodes = sample_episodes(mdp, np.full((6, 2), 0.5), n_episodes=3000, rng=np.random.default_rng(0))
    for e in episodes:
        assert e.terminated and not e.truncated
        reached = e.final_state == 4
        assert e.rewards.sum() == (1.0 if reached else 0.0)
        assert (e.rewards[:-1] == 0).all()
    success = np.mean([e.final_state == 4 for e in episodes])
    assert success < 0.5  # most early episodes fall before the goal
    assert success == pytest.approx(policy_objective(mdp, np.zeros((6, 2)), gamma=1.0), abs=0.025)


@pytest.mark.parametrize("n_positions", [1, 2, 5])
def test_uniform_success_probability_follows_the_recursion(n_positions):
    # P_k = 1/2 p_step P_{k+1} + 1/2 p_lunge P_{min(k+2, n)}, P_n = 1 (the module docstring).
    p_step, p_lunge = 0.85, 0.45
    success = np.ones(n_positions + 1)
    for k in range(n_positions - 1, -1, -1):
        success[k] = 0.5 * p_step * success[k + 1] + 0.5 * p_lunge * success[min(k + 2, n_positions)]
    mdp = walk_forward_mdp(n_positions)
    theta = np.zeros((mdp.n_states, mdp.n_actions))
    assert policy_objective(mdp, theta, gamma=1.0) == pytest.approx(success[0], abs=1e-12)
    if n_positions == 5:
        assert success[0] == pytest.approx(0.19, abs=0.005)


def test_effort_and_progress_spread_rewards_along_the_way():
    mdp = walk_forward_mdp(3, effort=0.1, progress=0.2)
    np.testing.assert_allclose(mdp.transition_rewards[0, STEP, 1], 0.2 - 0.1)
    np.testing.assert_allclose(mdp.transition_rewards[1, LUNGE, 3], 1.0 + 2 * 0.2 - 0.1)
    np.testing.assert_allclose(mdp.transition_rewards[0, STEP, 4], -0.1)


def test_always_stepping_is_the_optimal_policy():
    mdp = walk_forward_mdp(5)
    best = None
    for choice in np.ndindex(*(2,) * 5):
        pi = np.full((7, 2), 0.5)
        pi[np.arange(5)] = np.eye(2)[list(choice)]
        value = policy_objective(mdp, np.log(np.clip(pi, 1e-300, None)), gamma=1.0)
        if best is None or value > best[0] + 1e-12:
            best = (value, choice)
    assert best[1] == (STEP,) * 5
    assert best[0] == pytest.approx(0.85**5)


@given(st.lists(st.floats(-3, 3), min_size=7, max_size=7))
def test_step_has_the_positive_advantage_when_later_positions_are_walked_carefully(logits):
    # Under the uniform policy, and whenever the policy steps from the later positions,
    # "step" beats "lunge" everywhere; a reckless future can make a lunge look better.
    mdp = walk_forward_mdp(5)
    for theta in (np.zeros((7, 2)), np.column_stack([logits, np.zeros(7)])):
        advantage = advantage_values(mdp, softmax_probabilities(theta), gamma=1.0)
        if theta.any() and (softmax_probabilities(theta)[:5, STEP] < 0.5).any():
            continue
        assert (advantage[:5, STEP] > 0).all()
        assert (advantage[:5, LUNGE] < 0).all()


def failed_episodes_with_good_steps(mdp, theta, n=4000, seed=1):
    episodes = sample_episodes(mdp, softmax_probabilities(theta), n_episodes=n, rng=np.random.default_rng(seed))
    return [e for e in episodes if e.final_state == mdp.n_states - 1 and (e.actions == STEP).sum() >= 2]


@pytest.mark.slow
def test_in_a_failed_episode_reinforce_pushes_down_the_good_steps_and_the_advantage_credits_them():
    mdp = walk_forward_mdp(5)
    theta = np.zeros((7, 2))
    failed = failed_episodes_with_good_steps(mdp, theta)
    assert len(failed) > 50
    for e in failed:
        credit = credit_assignment(mdp, e, theta, gamma=1.0, alpha=1.0)
        good = e.actions == STEP
        landed = np.append(e.states[1:], e.final_state) != mdp.n_states - 1
        # No reward, no signal: REINFORCE without a baseline learns nothing from a fall.
        np.testing.assert_allclose(credit.probability_change["REINFORCE"], 0.0, atol=1e-15)
        # With the average-return baseline every action is pushed down, the good steps too.
        assert (credit.probability_change["REINFORCE − baseline"][good] < 0).all()
        # The advantage credits every good step that moved forward.
        assert (credit.probability_change["advantage"][good & landed] > 0).all()
        # ... and blames the move that fell.
        assert credit.probability_change["advantage"][-1] < 0


def test_credit_assignment_reports_all_three_estimators():
    mdp = walk_forward_mdp(3)
    e = Episode(np.array([0, 1]), np.array([STEP, LUNGE]), np.array([0.0, 0.0]), True, False, 4)
    credit = credit_assignment(mdp, e, np.zeros((5, 2)), gamma=1.0, alpha=0.5)
    assert tuple(credit.weights) == CREDIT_ESTIMATORS
    assert credit.states.tolist() == [0, 1] and credit.actions.tolist() == [STEP, LUNGE]


# --- bad input -------------------------------------------------------------------------


def test_lunge_must_be_worse_than_two_steps():
    with pytest.raises(ValueError, match=r"p_lunge must be below p_step \*\* 2"):
        walk_forward_mdp(5, p_step=0.8, p_lunge=0.7)


def test_n_positions_must_be_a_positive_integer():
    with pytest.raises(ValueError, match="n_positions must be an integer >= 1"):
        walk_forward_mdp(0)


def test_effort_must_not_be_negative():
    with pytest.raises(ValueError, match="effort must be >= 0"):
        walk_forward_mdp(3, effort=-0.1)


def test_credit_assignment_needs_a_positive_step_size():
    mdp = walk_forward_mdp(3)
    e = Episode(np.array([0]), np.array([STEP]), np.array([0.0]), True, False, 4)
    with pytest.raises(ValueError, match="alpha must be > 0"):
        credit_assignment(mdp, e, np.zeros((5, 2)), gamma=1.0, alpha=0.0)


def test_progress_must_not_be_negative():
    with pytest.raises(ValueError, match="progress must be >= 0"):
        walk_forward_mdp(3, progress=-0.25)


def test_credit_assignment_refuses_a_baseline_that_is_not_a_number():
    mdp = walk_forward_mdp(3)
    e = Episode(np.array([0]), np.array([STEP]), np.array([0.0]), True, False, 4)
    with pytest.raises(TypeError, match="baseline must be a real number"):
        credit_assignment(mdp, e, np.zeros((5, 2)), gamma=1.0, alpha=1.0, baseline="average")


def test_credit_assignment_refuses_logits_of_the_wrong_shape():
    mdp = walk_forward_mdp(3)
    e = Episode(np.array([0]), np.array([STEP]), np.array([0.0]), True, False, 4)
    with pytest.raises(ValueError, match=r"theta must have shape \(S, A\) = \(5, 2\)"):
        credit_assignment(mdp, e, np.zeros((4, 2)), gamma=1.0, alpha=1.0)


@pytest.mark.slow
def test_a_fitted_critic_in_the_advantage_credits_only_some_good_steps_and_the_exact_v_every_one():
    # With the exact V every good step of a failed episode is credited (algebra); a critic fitted on
    # batches of 10 (the lesson's alternative) credits fewer and debits some.
    from rlviz.studies.actor_critic import good_step_credit

    walk = walk_forward_mdp(5)
    theta = np.zeros((walk.n_states, walk.n_actions))
    episodes = sample_episodes(walk, softmax_probabilities(theta), n_episodes=200, rng=np.random.default_rng(2))
    exact = good_step_credit(walk, episodes, theta, gamma=1.0)
    assert exact.good_steps > 50 and exact.credited == exact.pushed_down == exact.good_steps and exact.debited == 0
    for critic in ("monte_carlo", "bootstrapped"):
        fitted = good_step_credit(walk, episodes, theta, gamma=1.0, critic=critic, batch_size=10)
        assert fitted.good_steps == exact.good_steps and fitted.pushed_down == exact.pushed_down
        assert fitted.credited < exact.good_steps and fitted.debited > 0
    # a critic fitted on all 200 episodes at once is close to V and credits every one again
    whole = good_step_credit(walk, episodes, theta, gamma=1.0, critic="monte_carlo", batch_size=200)
    assert whole.credited == whole.good_steps


def test_credit_assignment_with_a_critic_table_uses_it_in_the_td_error():
    mdp = walk_forward_mdp(3)
    fell = Episode(np.array([0, 1]), np.array([STEP, LUNGE]), np.array([0.0, 0.0]), True, False, 4)
    debit = credit_assignment(mdp, fell, np.zeros((5, 2)), gamma=1.0, alpha=1.0, values=[0.5, 0.2, 0.3, 0.0, 0.0])
    assert debit.weights["advantage"][0] == pytest.approx(0.2 - 0.5)
    assert debit.probability_change["advantage"][0] < 0


def test_good_step_credit_and_a_critic_table_refuse_bad_inputs_by_name():
    from rlviz.studies.actor_critic import good_step_credit

    mdp = walk_forward_mdp(3)
    theta = np.zeros((5, 2))
    fell = Episode(np.array([0, 1]), np.array([STEP, LUNGE]), np.array([0.0, 0.0]), True, False, 4)
    with pytest.raises(ValueError, match="values"):
        credit_assignment(mdp, fell, theta, gamma=1.0, alpha=1.0, values=[0.5, 0.2])
    with pytest.raises(ValueError, match="batch_size"):
        good_step_credit(mdp, [fell], theta, gamma=1.0, critic="monte_carlo")
    with pytest.raises(ValueError, match="batch_size"):
        good_step_credit(mdp, [fell, fell, fell], theta, gamma=1.0, critic="monte_carlo", batch_size=2)
    with pytest.raises(ValueError, match="batch_size"):
        good_step_credit(mdp, [fell], theta, gamma=1.0, batch_size=1)
    with pytest.raises(ValueError, match="episodes"):
        good_step_credit(mdp, [], theta, gamma=1.0)
