"""The one episode batch, and the lecture-side input checks (overflow, tol, complex, bools, huge n, 0-d counts)."""

import warnings

import numpy as np
import pytest

import rlviz
from rlviz.episodes import EpisodeBatch, as_episode_batch
from rlviz.episodes import Episode
from rlviz.walk_forward import walk_forward_mdp

TERMINATED = np.array([0, 1, 0, 1], bool)


@pytest.fixture(scope="module")
def walk():
    mdp = walk_forward_mdp(4)
    batch = rlviz.sample_batch(mdp, np.zeros((6, 2)), n_episodes=12, rng=np.random.default_rng(0))
    return mdp, batch


# --- one batch, built once, read by every estimator ------------------------------------------


def test_sample_batch_returns_one_batch_that_is_also_a_sequence_of_its_episodes(walk):
    mdp, batch = walk
    assert isinstance(batch, EpisodeBatch) and len(batch) == 12
    episodes = rlviz.sample_episodes(mdp, rlviz.softmax_probabilities(np.zeros((6, 2))), n_episodes=12,
                                     rng=np.random.default_rng(0))
    for mine, theirs in zip(batch, episodes):
        for a, b in zip(mine, theirs):
            np.testing.assert_array_equal(a, b)
    # Passed through unchanged: no second stacking.
    assert as_episode_batch(batch, mdp.n_states) is batch


def test_every_estimator_gives_the_same_numbers_from_the_batch_as_from_the_episodes(walk):
    mdp, batch = walk
    episodes = list(batch)
    values = np.linspace(0.0, 1.0, 6)
    theta = np.zeros((6, 2))
    pairs = [
        (lambda e: rlviz.batch_td_values(e, 6, gamma=0.9)),
        (lambda e: rlviz.batch_n_step_values(e, 6, gamma=0.9, n=2)),
        (lambda e: rlviz.batch_monte_carlo_values(e, 6, gamma=0.9)),
        (lambda e: rlviz.td_prediction(e, 6, gamma=0.9, alpha=0.3)),
        (lambda e: rlviz.td_advantage_gradient(e, theta, values, gamma=0.9)),
        (lambda e: rlviz.gae_advantage_gradient(e, theta, values, gamma=0.9, lambda_=0.5)),
        (lambda e: rlviz.critic_advantages(e, values, gamma=0.9)),
        (lambda e: rlviz.fit_critic(e, 6, critic="n_step", gamma=0.9, n=2)),
    ]
    for estimate in pairs:
        np.testing.assert_array_equal(estimate(batch), estimate(episodes))


def test_a_slice_of_a_batch_is_the_batch_of_those_episodes(walk):
    mdp, batch = walk
    part = batch[3:7]
    again = as_episode_batch(list(batch)[3:7], mdp.n_states, mdp.n_actions)
    for field in ("states", "actions", "rewards", "mask", "lengths", "terminated", "truncated", "final_states",
                  "flat_states", "flat_rewards"):
        np.testing.assert_array_equal(getattr(part, field), getattr(again, field))


def test_the_advantages_are_a_grid_of_the_batch_s_shape_and_the_actor_reads_it_as_it_is(walk):
    mdp, batch = walk
    values = rlviz.fit_critic(batch, 6, critic="bootstrapped", gamma=1.0)
    advantages = rlviz.critic_advantages(batch, values, gamma=1.0)
    assert advantages.shape == batch.rewards.shape
    np.testing.assert_array_equal(advantages[~batch.mask], 0.0)
    ragged = [advantages[:n, i] for i, n in enumerate(batch.lengths)]
    np.testing.assert_array_equal(rlviz.actor_gradient(batch, np.zeros((6, 2)), advantages, gamma=1.0),
                                  rlviz.actor_gradient(batch, np.zeros((6, 2)), ragged, gamma=1.0))


def test_a_batch_with_states_outside_the_space_is_refused_when_passed_on(walk):
    mdp, batch = walk
    with pytest.raises(ValueError, match=r"states must be indices in \[0, 3\)"):
        rlviz.batch_td_values(batch, 3, gamma=1.0)


# --- finite input never gives NaN or inf: it is computed, or refused naming the argument ------


@pytest.mark.parametrize("function", [
    lambda r, **k: rlviz.discounted_returns(r, **k),
    lambda r, **k: rlviz.gae_advantages(r, np.zeros(4), lambda_=1.0, **k),
    lambda r, **k: rlviz.lambda_returns(r, np.zeros(4), lambda_=1.0, **k),
    lambda r, **k: rlviz.n_step_returns(r, np.zeros(4), n=2, **k),
])
def test_returns_that_overflow_are_refused_naming_the_rewards(function):
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # no RuntimeWarning on the way either
        with pytest.raises(ValueError, match="rewards are too large"):
            function(np.full(4, 1e308), gamma=1.0, terminated=TERMINATED)
        # Rewards that sum within the float range are computed, and finite.
        assert np.isfinite(function(np.full(4, 1e300), gamma=1.0, terminated=TERMINATED)).all()


def test_values_that_overflow_are_named_too():
    with pytest.raises(ValueError, match="rewards and values are too large"):
        rlviz.td_errors(np.full(2, 1e308), np.full(2, 1e308), gamma=1.0)


@pytest.mark.parametrize("estimate", [
    lambda e: rlviz.batch_td_values(e, 5, gamma=1.0),
    lambda e: rlviz.batch_td_values(e, 5, gamma=1.0, method="refit"),
    lambda e: rlviz.batch_n_step_values(e, 5, gamma=1.0, n=2),
    lambda e: rlviz.batch_monte_carlo_values(e, 5, gamma=1.0),
    lambda e: rlviz.batch_td_weights(e, np.eye(5), gamma=1.0),
    lambda e: rlviz.td_prediction(e, 5, gamma=1.0, alpha=1.0),
    lambda e: rlviz.td_prediction(e, 5, gamma=1.0, alpha=0.5, n=3),
])
def test_value_estimates_that_overflow_are_refused_naming_the_rewards(estimate):
    # The caller's argument is ``episodes``: the message names the rewards they carry.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="^the episodes' rewards are too large"):
            estimate([(np.array([1, 2, 3]), np.full(3, 1e308))])
        assert np.isfinite(estimate([(np.array([1, 2, 3]), np.full(3, 1e300))])).all()


# --- tol of the refit loops ---------------------------------------------------------------------


@pytest.mark.parametrize("tol, error, message", [
    (float("nan"), ValueError, "tol must be finite"),
    (float("inf"), ValueError, "tol must be finite"),
    (-1e-3, ValueError, "tol must be > 0"),
    (0.0, ValueError, "tol must be > 0"),        # would never stop before max_iterations
    ("small", TypeError, "tol must be a real number"),
    (None, TypeError, "tol must be a real number"),
    (True, TypeError, "tol must be a real number"),
])
@pytest.mark.parametrize("fit", [
    lambda e, tol: rlviz.batch_td_values(e, 3, gamma=1.0, method="refit", tol=tol),
    lambda e, tol: rlviz.batch_n_step_values(e, 3, gamma=1.0, n=2, method="refit", tol=tol),
    lambda e, tol: rlviz.batch_n_step_weights(e, np.eye(3), gamma=1.0, n=1, method="refit", tol=tol),
])
def test_tol_is_checked_by_the_refit_methods(fit, tol, error, message):
    episodes, _ = rlviz.two_trajectory_episodes()
    with pytest.raises(error, match=message):
        fit(episodes, tol)
    assert np.isfinite(fit(episodes, 1e-10)).all()


# --- complex numbers and bools are refused, not cast ----------------------------------------------


@pytest.mark.parametrize("call", [
    lambda: rlviz.discounted_returns([1 + 5j, 2], gamma=1),
    lambda: rlviz.td_errors([1.0, 2.0], [0.5 + 1j, 0.0], gamma=1),
    lambda: rlviz.batch_td_values([(np.array([0, 1]), np.array([1 + 5j, 2]))], 2, gamma=1.0),
    lambda: rlviz.td_prediction([(np.array([0, 1]), np.array([1.0, 2.0]))], 2, gamma=1.0, alpha=0.5 + 0j),
    lambda: rlviz.value_baseline_gradient([Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)],
                                          np.zeros((2, 2)), [1j, 0.0], gamma=1.0),
])
def test_complex_input_is_refused_with_a_type_error_not_a_warning(call):
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # a ComplexWarning would fail here
        with pytest.raises(TypeError, match="must be real numbers, not complex"):
            call()


@pytest.mark.parametrize("call, name", [
    (lambda: rlviz.td_prediction([(np.array([0, 1]), np.array([1.0, 2.0]))], 2, gamma=1.0, alpha=True), "alpha"),
    (lambda: rlviz.td_prediction([(np.array([0, 1]), np.array([1.0, 2.0]))], 2, gamma=1.0,
                                 alpha=[True, False]), "alpha"),
    (lambda: rlviz.discounted_returns([True, False], gamma=1.0), "rewards"),
    (lambda: rlviz.batch_td_values([(np.array([0, 1]), np.array([True, False]))], 2, gamma=1.0), "rewards"),
    (lambda: rlviz.n_step_returns([1.0, 2.0], [0.0, 0.0], gamma=1.0, n=True), "n"),
])
def test_bools_are_refused_where_numbers_are_expected(call, name):
    with pytest.raises(TypeError, match=rf"{name}\b.*must be (a number|numbers|an integer), not bool"):
        call()
    # The same numbers as floats are accepted.
    assert np.isfinite(rlviz.td_prediction([(np.array([0, 1]), np.array([1.0, 0.0]))], 2, gamma=1.0,
                                           alpha=1.0)).all()


# --- n: any size, and 0-d integer arrays ------------------------------------------------------------


def test_a_huge_n_is_monte_carlo_as_in_n_step_returns():
    episodes, _ = rlviz.two_trajectory_episodes()
    np.testing.assert_array_equal(rlviz.batch_n_step_values(episodes, 3, gamma=0.9, n=10**30),
                                  rlviz.batch_n_step_values(episodes, 3, gamma=0.9, n=2))
    np.testing.assert_allclose(rlviz.batch_n_step_values(episodes, 3, gamma=0.9, n=10**30),
                               rlviz.batch_monte_carlo_values(episodes, 3, gamma=0.9))
    np.testing.assert_array_equal(rlviz.td_prediction(episodes, 3, gamma=0.9, alpha=0.5, n=10**30),
                                  rlviz.td_prediction(episodes, 3, gamma=0.9, alpha=0.5, n=2))
    np.testing.assert_array_equal(rlviz.n_step_returns([1.0, 2.0], [5.0, 6.0], gamma=0.9, n=10**30),
                                  rlviz.discounted_returns([1.0, 2.0], gamma=0.9))


def test_integral_0d_arrays_are_accepted_as_counts_and_other_0d_arrays_are_not():
    episodes, _ = rlviz.two_trajectory_episodes()
    np.testing.assert_array_equal(rlviz.batch_n_step_values(episodes, 3, gamma=1.0, n=np.array(1)),
                                  rlviz.batch_n_step_values(episodes, 3, gamma=1.0, n=1))
    np.testing.assert_array_equal(rlviz.td_prediction(episodes, 3, gamma=1.0, alpha=0.5, n=np.int64(2)),
                                  rlviz.td_prediction(episodes, 3, gamma=1.0, alpha=0.5, n=2))
    np.testing.assert_array_equal(rlviz.n_step_returns([1.0, 2.0], [0.0, 0.0], gamma=1.0, n=np.array(1)),
                                  rlviz.n_step_returns([1.0, 2.0], [0.0, 0.0], gamma=1.0, n=1))
    mdp = rlviz.random_walk_mdp(5)
    sampled = rlviz.sample_episodes(mdp, np.ones((7, 1)), n_episodes=np.array(3), max_steps=np.array(4),
                                    rng=np.random.default_rng(0))
    assert len(sampled) == 3 and max(len(e.states) for e in sampled) <= 4
    batch = rlviz.sample_batch(walk_forward_mdp(2), np.zeros((4, 2)), n_episodes=np.array(2),
                               rng=np.random.default_rng(0))
    assert len(batch) == 2
    with pytest.raises(TypeError, match="n must be an integer"):
        rlviz.batch_n_step_values(episodes, 3, gamma=1.0, n=np.array(1.5))
    with pytest.raises(ValueError, match="n_episodes must be an integer >= 1"):
        rlviz.sample_episodes(mdp, np.ones((7, 1)), n_episodes=np.array(0), rng=np.random.default_rng(0))


def test_the_unchecked_per_step_quantities_of_a_batch_equal_the_checked_returns(walk):
    # The fast path (rlviz.discounted_sums kernels on the batch) against rlviz.returns on the same grids,
    # with a truncated episode so that the bootstrap from V(s_T) is exercised.
    from rlviz.episodes import gae_advantage_grid, n_step_advantage_grid, reward_to_go, td_error_grid

    mdp = walk_forward_mdp(4)
    episodes = rlviz.sample_episodes(mdp, np.full((6, 2), 0.5), n_episodes=20, rng=np.random.default_rng(5),
                                     max_steps=2)
    batch = as_episode_batch(episodes, 6, 2)
    assert batch.truncated.any() and batch.terminated.any()
    values = np.linspace(0.2, 0.9, 6)
    v_t, v_next, terminated, truncated = batch.bootstrap_arrays(values)
    flags = dict(terminated=terminated, truncated=truncated, next_values=v_next)
    np.testing.assert_array_equal(reward_to_go(batch, gamma=0.9), rlviz.discounted_returns(batch.rewards, gamma=0.9))
    np.testing.assert_array_equal(td_error_grid(batch, values, gamma=0.9),
                                  rlviz.td_errors(batch.rewards, v_t, gamma=0.9, **flags))
    np.testing.assert_allclose(n_step_advantage_grid(batch, values, gamma=0.9, n=2),
                               rlviz.n_step_returns(batch.rewards, v_t, gamma=0.9, n=2, **flags) - v_t, atol=1e-15)
    np.testing.assert_allclose(gae_advantage_grid(batch, values, gamma=0.9, lambda_=0.7),
                               rlviz.gae_advantages(batch.rewards, v_t, gamma=0.9, lambda_=0.7, **flags), atol=1e-15)


def test_sampling_straight_into_a_batch_gives_the_batch_of_the_sampled_episodes():
    from rlviz.sampling import sample_episode_batch

    mdp = walk_forward_mdp(4)
    policy = np.full((6, 2), 0.5)
    for max_steps in (2, 1000):                                # with truncated episodes, and without
        direct = sample_episode_batch(mdp, policy, n_episodes=30, rng=np.random.default_rng(3), max_steps=max_steps)
        stacked = as_episode_batch(rlviz.sample_episodes(mdp, policy, n_episodes=30, rng=np.random.default_rng(3),
                                                         max_steps=max_steps), 6, 2)
        for field in ("states", "actions", "rewards", "mask", "lengths", "terminated", "truncated",
                      "final_states", "flat_states", "flat_rewards"):
            np.testing.assert_array_equal(getattr(direct, field), getattr(stacked, field))
        assert direct.truncated.any() == (max_steps == 2)
