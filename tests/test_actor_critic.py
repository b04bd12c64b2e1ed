"""Batch actor-critic in five steps, REINFORCE on the same seeds, and the lesson's claim."""

import numpy as np
import pytest

from rlviz.actor_critic import (
    CRITICS,
    actor_gradient,
    ascent_step,
    critic_advantages,
    fit_critic,
    sample_batch,
    train_actor_critic,
    train_reinforce,
)
from rlviz.apps.actor_critic import BatchActorCritic, StepRecord, describe_step
from rlviz.exact_gradient import exact_policy_gradient
from rlviz.episodes import Episode
from rlviz.policy_gradient import td_advantage_gradient
from rlviz.studies import METHODS, episodes_to_reach, fitted_critic_estimates, gradient_bias_variance, learning_curves
from rlviz.value_estimation import batch_monte_carlo_values, batch_n_step_values, batch_td_values
from rlviz.walk_forward import walk_forward_mdp

# The lesson's comparison: one learning rate for every method.
TASK = dict(n_positions=5)
TRAINING = dict(gamma=1.0, alpha=8.0, n_episodes=10, n_iterations=40)
SEEDS = range(20)
TARGET = 0.75 * 0.85**5   # 75 % of the best possible expected return


@pytest.fixture(scope="module")
def mdp():
    return walk_forward_mdp(**TASK)


def test_the_five_steps_come_in_order_with_their_quantities(mdp):
    learner = BatchActorCritic(mdp, np.zeros((7, 2)), critic="bootstrapped", gamma=1.0, alpha=5.0,
                               n_episodes=6, rng=np.random.default_rng(0))
    records = [learner.advance() for _ in range(5)]
    assert [r.step for r in records] == [1, 2, 3, 4, 5]
    assert len(records[0].quantities["episodes"]) == 6
    assert records[1].quantities["values"].shape == (7,)
    # Step 3's advantages: a (T_max, N) grid like the batch's rewards, one per real step of each episode.
    episodes, advantages = records[0].quantities["episodes"], records[2].quantities["advantages"]
    assert advantages.shape == (max(len(e.states) for e in episodes), len(episodes))
    assert [int(m.sum()) for m in records[2].quantities["mask"].T] == [len(e.states) for e in episodes]
    assert records[3].quantities["gradient"].shape == (7, 2)
    np.testing.assert_allclose(records[4].quantities["theta"], 5.0 * records[3].quantities["gradient"])
    assert learner.iteration == 1 and learner.next_step == 1


def test_the_printout_names_the_batch_gradient_an_estimate_and_prints_the_estimate(mdp):
    # One batch's ĝ, not the exact ∂J/∂θ: the line must say so and print the batch's numbers, not the exact ones.
    gradient = np.zeros((7, 2))
    gradient[:5, 0] = [0.1, -0.2, 0.3, 0.0, 0.0]
    text = describe_step(StepRecord(0, 4, "4. estimate the policy gradient", {"gradient": gradient}), mdp)
    assert "this batch's estimate of ∂J/∂θ" in text and text.count("ĝ") == 1
    assert text.endswith("0 steps +0.100, 1 step -0.200, 2 steps +0.300, 3 steps +0.000, 4 steps +0.000")
    exact = exact_policy_gradient(mdp, np.zeros((7, 2)), gamma=1.0)
    assert f"{exact[4, 0]:+.3f}" not in text


def test_stepping_equals_training_with_the_same_seed(mdp):
    learner = BatchActorCritic(mdp, np.zeros((7, 2)), critic="n_step", gamma=1.0, alpha=5.0, n_episodes=8,
                               rng=np.random.default_rng(3), n=2)
    for _ in range(4):
        learner.run_iteration()
    curve = train_actor_critic(mdp, critic="n_step", gamma=1.0, alpha=5.0, n_episodes=8, n_iterations=4,
                               rng=np.random.default_rng(3), n=2)
    np.testing.assert_allclose(learner.theta, curve.theta)


def test_each_critic_is_the_matching_batch_fit(mdp):
    episodes = sample_batch(mdp, np.zeros((7, 2)), n_episodes=30, rng=np.random.default_rng(1))
    np.testing.assert_allclose(fit_critic(episodes, 7, critic="monte_carlo", gamma=1.0),
                               batch_monte_carlo_values(episodes, 7, gamma=1.0))
    np.testing.assert_allclose(fit_critic(episodes, 7, critic="bootstrapped", gamma=1.0),
                               batch_td_values(episodes, 7, gamma=1.0))
    np.testing.assert_allclose(fit_critic(episodes, 7, critic="n_step", gamma=1.0, n=2),
                               batch_n_step_values(episodes, 7, gamma=1.0, n=2))
    # Lunges make paths merge, so the three critics really differ on this task.
    mc = fit_critic(episodes, 7, critic="monte_carlo", gamma=1.0)
    td = fit_critic(episodes, 7, critic="bootstrapped", gamma=1.0)
    assert np.abs(mc - td).max() > 1e-3


def test_advantages_are_td_errors_and_the_gradient_uses_them(mdp):
    episodes = sample_batch(mdp, np.zeros((7, 2)), n_episodes=12, rng=np.random.default_rng(2))
    values = fit_critic(episodes, 7, critic="monte_carlo", gamma=0.9)
    advantages = critic_advantages(episodes, values, gamma=0.9)
    for i, e in enumerate(episodes):
        a = advantages[:len(e.states), i]                   # episode i's column of the (T_max, N) grid
        next_values = np.append(values[e.states[1:]], 0.0)  # every episode terminates
        np.testing.assert_allclose(a, e.rewards + 0.9 * next_values - values[e.states])
    np.testing.assert_allclose(actor_gradient(episodes, np.zeros((7, 2)), advantages, gamma=0.9),
                               td_advantage_gradient(episodes, np.zeros((7, 2)), values, gamma=0.9))


def test_truncated_episodes_bootstrap_from_the_critic():
    cut = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 0.0]), False, True, 2)
    advantages = critic_advantages([cut], [0.1, 0.2, 0.7, 0.0], gamma=1.0)
    np.testing.assert_allclose(advantages[:, 0], [0.1, 0.5])


def test_same_seed_same_curves(mdp):
    a = learning_curves(mdp, seeds=[4, 5], gamma=1.0, alpha=5.0, n_episodes=5, n_iterations=5)
    b = learning_curves(mdp, seeds=[4, 5], gamma=1.0, alpha=5.0, n_episodes=5, n_iterations=5)
    assert list(a) == list(METHODS)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])


@pytest.fixture(scope="module")
def comparison(mdp):
    curves = learning_curves(mdp, seeds=SEEDS, **TRAINING)
    episodes = TRAINING["n_episodes"] * np.arange(TRAINING["n_iterations"] + 1)
    return {name: episodes_to_reach(runs.mean(axis=0), episodes, target=TARGET) for name, runs in curves.items()}


@pytest.mark.slow
def test_actor_critic_reaches_the_target_in_fewer_episodes_than_reinforce(comparison):
    for name in ("actor-critic, MC critic", "actor-critic, bootstrapped critic", "actor-critic, n-step critic"):
        assert comparison[name] < comparison["REINFORCE"], comparison
        assert comparison[name] < comparison["REINFORCE − average return"], comparison


@pytest.mark.slow
def test_a_critic_fitted_on_its_own_batch_is_biased_and_an_independent_one_is_not():
    mdp = walk_forward_mdp(4, progress=0.25)
    theta = np.zeros((6, 2))
    exact = exact_policy_gradient(mdp, theta, gamma=0.9)
    options = dict(critic="monte_carlo", gamma=0.9, batch_size=16, n_batches=500)
    same = fitted_critic_estimates(mdp, theta, rng=np.random.default_rng(1), **options)
    independent = fitted_critic_estimates(mdp, theta, rng=np.random.default_rng(1), independent=True, **options)
    assert not gradient_bias_variance(same, exact).unbiased
    assert gradient_bias_variance(independent, exact).unbiased
    # ... and the biased one has the lower variance.
    assert gradient_bias_variance(same, exact).total_variance < gradient_bias_variance(independent, exact).total_variance


def test_episodes_to_reach():
    assert episodes_to_reach([0.0, 0.5, 0.9], [0, 5, 10], target=0.5) == 5.0
    assert episodes_to_reach([0.0, 0.1], [0, 5], target=0.5) == float("inf")


# --- bad input -------------------------------------------------------------------------


def test_unknown_critic_is_refused(mdp):
    with pytest.raises(ValueError, match="critic must be one of 'monte_carlo', 'bootstrapped', 'n_step'; got 'td'"):
        train_actor_critic(mdp, critic="td", gamma=1.0, alpha=1.0, n_episodes=2, n_iterations=1,
                           rng=np.random.default_rng(0))


def test_learning_rate_must_be_positive(mdp):
    with pytest.raises(ValueError, match="alpha must be > 0"):
        train_reinforce(mdp, baseline=False, gamma=1.0, alpha=-0.1, n_episodes=2, n_iterations=1,
                        rng=np.random.default_rng(0))


def test_zero_learning_rate_is_refused_by_the_ascent_step():
    with pytest.raises(ValueError, match="alpha must be > 0; got 0.0"):
        ascent_step(np.zeros((2, 2)), np.ones((2, 2)), alpha=0)


def test_fitting_a_critic_to_no_episodes_is_refused():
    with pytest.raises(ValueError, match="episodes must contain at least one episode"):
        fit_critic([], 3, critic="monte_carlo", gamma=1.0)


def test_stepper_refuses_an_unknown_critic(mdp):
    with pytest.raises(ValueError, match="critic must be one of"):
        BatchActorCritic(mdp, np.zeros((7, 2)), critic="q_learning", gamma=1.0, alpha=1.0, n_episodes=2,
                         rng=np.random.default_rng(0))


def test_unknown_method_is_refused(mdp):
    with pytest.raises(ValueError, match="methods must be among"):
        learning_curves(mdp, seeds=[0], gamma=1.0, alpha=1.0, n_episodes=2, n_iterations=1, methods=["PPO"])


@pytest.mark.parametrize("critic", CRITICS)
def test_every_listed_critic_fits_and_trains(mdp, critic):
    episodes = sample_batch(mdp, np.zeros((7, 2)), n_episodes=20, rng=np.random.default_rng(6))
    values = fit_critic(episodes, 7, critic=critic, gamma=1.0)
    assert values.shape == (7,) and np.all((values >= 0) & (values <= 1))  # rewards are 0 or 1
    np.testing.assert_array_equal(values[5:], 0.0)                           # terminal states
    curve = train_actor_critic(mdp, critic=critic, gamma=1.0, alpha=8.0, n_episodes=10, n_iterations=10,
                               rng=np.random.default_rng(6))
    assert curve.objective.shape == (11,) and curve.objective[-1] > curve.objective[0]


def test_the_batch_returns_are_the_mean_discounted_returns(mdp):
    curve = train_reinforce(mdp, baseline=False, gamma=0.9, alpha=1.0, n_episodes=6, n_iterations=2,
                            rng=np.random.default_rng(8))
    rng = np.random.default_rng(8)
    first = sample_batch(mdp, np.zeros((7, 2)), n_episodes=6, rng=rng)
    expected = np.mean([sum(0.9**t * r for t, r in enumerate(e.rewards)) for e in first])
    assert curve.batch_returns[0] == pytest.approx(expected, abs=1e-12)


def test_advantages_of_the_wrong_length_are_refused(mdp):
    won = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 1.0]), True, False, 2)
    with pytest.raises(ValueError, match=r"advantages\[0\] must have the episode's length 2"):
        actor_gradient([won], np.zeros((3, 2)), [np.array([0.5])], gamma=1.0)


def test_actions_outside_the_action_space_are_refused_by_the_actor():
    bad = Episode(np.array([0]), np.array([2]), np.array([1.0]), True, False, 1)
    with pytest.raises(ValueError, match="actions must be action indices in 0..1"):
        actor_gradient([bad], np.zeros((2, 2)), [np.array([0.5])], gamma=1.0)


def test_non_finite_rewards_are_refused_by_the_critic_and_the_advantages():
    bad = Episode(np.array([0]), np.array([0]), np.array([np.nan]), True, False, 1)
    with pytest.raises(ValueError, match="rewards must be finite"):
        fit_critic([bad], 2, critic="bootstrapped", gamma=1.0)
    with pytest.raises(ValueError, match="rewards must be finite"):
        critic_advantages([bad], [0.0, 0.0], gamma=1.0)


def test_a_batch_with_no_episodes_is_refused_by_the_advantages():
    with pytest.raises(ValueError, match="episodes must hold at least one episode"):
        critic_advantages([], [0.0, 0.0], gamma=1.0)


def test_stepper_refuses_a_zero_learning_rate(mdp):
    with pytest.raises(ValueError, match="alpha must be > 0"):
        BatchActorCritic(mdp, np.zeros((7, 2)), critic="monte_carlo", gamma=1.0, alpha=0.0, n_episodes=2,
                         rng=np.random.default_rng(0))


def test_sampling_refuses_logits_of_the_wrong_shape(mdp):
    with pytest.raises(ValueError, match=r"theta must have shape \(S, A\) = \(7, 2\)"):
        sample_batch(mdp, np.zeros((6, 2)), n_episodes=2, rng=np.random.default_rng(0))


def test_seeds_must_be_integers(mdp):
    with pytest.raises(TypeError, match="seeds must be an integer"):
        learning_curves(mdp, seeds=[0.5], gamma=1.0, alpha=1.0, n_episodes=2, n_iterations=1)


def test_episodes_to_reach_refuses_a_target_that_is_not_a_number():
    with pytest.raises(TypeError, match="target must be a real number"):
        episodes_to_reach([0.0, 1.0], [0, 5], target="half")
