"""rlviz.studies.cartpole_value: the error measures of lesson 08."""

import numpy as np
import pytest

from rlviz.cartpole import rollout
from rlviz.cartpole.critics import first_episode_steps
from rlviz.studies import cartpole_value as study


@pytest.fixture(scope="module")
def held_out():
    return study.held_out_states(n_states=30, n_rollouts=20, seed=9)


def test_squared_errors_remove_the_truths_own_noise(held_out):
    # the truth's rollouts scored against their own mean: only the noise is left, and it is removed on average
    exact = study.squared_errors(held_out.truth.values, held_out)
    np.testing.assert_allclose(exact, -held_out.truth.standard_errors ** 2)
    labels = study.squared_errors(held_out.labels, held_out)
    assert labels.mean() > 100          # one return's spread is far larger than the truth's se


def test_mean_interval_is_mean_and_t_standard_errors():
    x = np.array([1.0, 2.0, 3.0, 4.0])
    mean, half = study.mean_interval(x)
    # t with 3 degrees of freedom (3.182), not the normal 1.96: 4 values cover 95 % only with t
    assert mean == 2.5 and half == pytest.approx(3.182 * x.std(ddof=1) / 2, rel=1e-3)
    assert half > 1.96 * x.std(ddof=1) / 2 * 1.5
    with pytest.raises(ValueError, match="at least 2"):
        study.mean_interval([1.0])


@pytest.mark.slow
def test_bias_squared_plus_variance_is_the_mean_error_over_seeds(held_out):
    sizes = study.dataset_size_study(held_out, n_episodes=(5,), seeds=(0, 1))
    for m, method in enumerate(sizes.methods):
        bias2, variance = study.smoothing_bias_variance(sizes, held_out, method=method, size=5)
        assert bias2 + variance == pytest.approx(sizes.errors[m, 0].mean(), rel=1e-9, abs=1e-9)
    with pytest.raises(ValueError, match="method"):
        study.smoothing_bias_variance(sizes, held_out, method="oracle", size=5)
    with pytest.raises(ValueError, match="size"):
        study.smoothing_bias_variance(sizes, held_out, method="network", size=7)


def test_bias_squared_removes_the_noise_the_seeds_mean_still_holds(held_out):
    # critics with no bias at all (the truth plus seed noise): the corrected bias^2 is 0 on average
    # (up to the truth's se^2, which it also removes); the mean's bias^2 without the variance / m term is not
    rng = np.random.default_rng(3)
    m, sigma, reps = 3, 10.0, 200
    corrected, uncorrected = [], []
    for _ in range(reps):
        noise = rng.normal(0.0, sigma, size=(m, len(held_out.states)))
        critics = {(0, j): {method: (lambda s, e=held_out.truth.values + noise[j]: e) for method in study.METHODS}
                   for j in range(m)}
        sizes = study.DatasetSizeStudy(np.array([5]), np.zeros((1, m), dtype=int), study.METHODS,
                                       np.zeros((len(study.METHODS), 1, m)), held_out.labels, critics, {})
        bias2, variance = study.smoothing_bias_variance(sizes, held_out, method="network", size=5)
        corrected.append(bias2)
        uncorrected.append(bias2 + variance / m)
    target = -(held_out.truth.standard_errors ** 2).mean()
    assert abs(np.mean(corrected) - target) < 0.05 * sigma ** 2
    assert np.mean(uncorrected) - target > 0.25 * sigma ** 2     # about sigma^2 / 3 of seed noise


def _constant_critic(c):
    return lambda states: np.full(np.shape(states)[:-1], c)


def test_advantage_bias_is_the_target_bias_minus_the_critics_error(held_out):
    targets = study.target_errors(_constant_critic(10.0), held_out, n_states=6, n_rollouts=5, n_steps=60,
                                  ns=(1, 2, 60), lambdas=(0.0, 0.9, 1.0))
    critic_error, critic_se = targets.critic_error()
    assert critic_error == pytest.approx(10.0 - held_out.truth.values[:6].mean())
    assert critic_se == pytest.approx(held_out.truth.values[:6].std(ddof=1) / np.sqrt(6))
    for which in ("n_step", "lambda_return"):
        bias, _ = targets.bias(which)
        advantage, _ = targets.advantage_bias(which)
        np.testing.assert_allclose(advantage, bias - critic_error, rtol=1e-12, atol=1e-9)
        # the sentence it replaces, "GAE's bias is the lambda-return's", fails for a critic with an error
        assert np.abs(advantage - bias).min() > 1.0
        # its RMS over states: at least the mean's size, and above it when the states' biases differ in sign
        rms = targets.advantage_rms(which)
        assert (rms >= np.abs(advantage) - 1e-9).all()


def test_ended_marks_the_rollouts_whose_lambda_return_does_not_bootstrap_at_the_window_end(held_out):
    # two constant critics: the lambda = 1 target depends on the critic only where it bootstraps at the
    # window's end, which is where lambda_mixture says no episode ended (a termination at the last step included)
    pair = [study.target_errors(_constant_critic(c), held_out, n_states=30, n_rollouts=10, n_steps=60, ns=(1, 60),
                                lambdas=(1.0,)) for c in (10.0, 20.0)]
    ended = study.lambda_mixture(pair[0], n_columns=300)[3]
    np.testing.assert_array_equal(ended, study.lambda_mixture(pair[1], n_columns=300)[3])
    depends = np.abs(pair[1].lambda_return[0] - pair[0].lambda_return[0]).reshape(-1) > 1e-6   # by 10 gamma^60 or 0
    assert 0 < ended.sum() < ended.size               # both kinds of window occur
    assert pair[0].rollouts.terminated[-1].any()      # and a termination at the last step, which does not bootstrap
    np.testing.assert_array_equal(depends, ~ended)


def test_the_advantage_rms_sees_biases_of_opposite_sign_that_the_mean_cancels():
    rng = np.random.default_rng(0)
    per_state = np.array([[5.0, -5.0] * 20])
    targets = (per_state[:, :, None] + rng.normal(0.0, 3.0, size=(1, 40, 30)))
    values = np.zeros((2, 40 * 30))
    t = study.TargetErrors(np.ones(1), np.zeros(1), targets, targets, np.zeros(40), None, values, values, np.zeros(40))
    mean, se = t.advantage_bias("n_step")
    assert abs(mean[0]) < 3 * se[0]                  # the signed mean cancels
    assert abs(t.advantage_rms("n_step")[0] - 5.0) < 0.5


def _synthetic_targets(per_state_bias, rng, *, spread=20.0, truth_se=2.5, n_rollouts=30):
    """TargetErrors whose target k has bias per_state_bias[k, j] at state j (truth and targets with noise)."""
    n_targets, n_states = per_state_bias.shape
    value = rng.uniform(1.0, 60.0, size=n_states)
    truth = value + rng.normal(0.0, truth_se, size=n_states)            # the truth's estimate, with its own noise
    targets = (value + per_state_bias)[:, :, None] + rng.normal(0.0, spread, size=(n_targets, n_states, n_rollouts))
    return study.TargetErrors(np.arange(1, n_targets + 1), np.zeros(1), targets, targets[:1], truth, None, None, None,
                              np.full(n_states, truth_se))


def test_squared_bias_removes_the_noise_and_sees_errors_of_opposite_sign():
    rng = np.random.default_rng(5)
    unbiased = [_synthetic_targets(np.zeros((1, 100)), rng) for _ in range(100)]
    msb = np.array([t.squared_bias("n_step")[0][0] for t in unbiased])
    se = np.array([t.squared_bias("n_step")[1][0] for t in unbiased])
    assert abs(msb.mean()) < 3 * se.mean() / np.sqrt(msb.size)         # no bias: 0 on average
    raw = np.array([((t.n_step.mean(axis=2) - t.truth) ** 2).mean() for t in unbiased])
    assert raw.mean() > 15.0                                           # 20^2 / 30 + 2.5^2 of noise, not removed
    sign = np.where(np.arange(100) % 2 == 0, 1.0, -1.0)
    opposite = _synthetic_targets(10.0 * sign[None, :], rng)
    assert abs(opposite.bias("n_step")[0][0]) < 3 * opposite.bias("n_step")[1][0]   # the mean bias hides it
    assert opposite.squared_bias("n_step")[0][0] == pytest.approx(100.0, abs=25.0)  # the squared bias does not
    assert opposite.rms_bias("n_step")[0] == pytest.approx(10.0, abs=1.5)
    with pytest.raises(ValueError, match="2 rollouts"):
        _synthetic_targets(np.zeros((1, 5)), rng, n_rollouts=1).squared_bias("n_step")


@pytest.mark.slow
def test_bootstrap_rounds_count_how_the_datasets_episodes_end(held_out):
    rounds = study.bootstrap_rounds(held_out, n_episodes=6, rounds=1, ns=(1,), seed=3,
                                    network=dict(width=4, epochs=1, learning_rate=1e-3))
    assert rounds.falls + rounds.time_limits == 6
    r = rollout(study.fixed_policy, n_envs=6, n_steps=500, rng=np.random.default_rng([3, 6, 7]))
    last = first_episode_steps(r) & (r.terminated | r.time_limit)
    assert (rounds.falls, rounds.time_limits) == (int(r.terminated[last].sum()), int(r.time_limit[last].sum()))
