"""Lesson 08's claims (rlviz.claims.cartpole_critic): each holds on the lesson's kind of evidence and fails
on the alternative it rules out."""

import jax
import numpy as np
import pytest

from rlviz.cartpole import rollout
from rlviz.cartpole.critics import fit_constant_critic, fit_network_critic, init_network_critic, monte_carlo_dataset
from rlviz.claims import cartpole_critic as claims
from rlviz.claims import lecture
from rlviz.returns import n_step_returns
from rlviz.studies import cartpole_value as study


@pytest.fixture(scope="module")
def held_out():
    return study.held_out_states(n_states=60, n_rollouts=50, seed=3)


@pytest.mark.slow
def test_the_network_beats_its_labels_and_a_network_fitted_on_shuffled_labels_does_not(held_out):
    data = monte_carlo_dataset(rollout(study.fixed_policy, n_envs=100, n_steps=500, rng=np.random.default_rng(4)),
                               gamma=study.GAMMA)
    labels = study.squared_errors(held_out.labels, held_out)
    constant = study.squared_errors(fit_constant_critic(data.targets)(held_out.states), held_out)

    def network_errors(targets):
        critic = fit_network_critic(init_network_critic(jax.random.key(0), width=64), data.states, targets,
                                    key=jax.random.key(1), epochs=30, learning_rate=1e-3)
        return study.squared_errors(critic(held_out.states), held_out)

    claims.check_fit_beats_its_labels(network_errors(data.targets), labels, constant)
    shuffled = network_errors(np.random.default_rng(0).permutation(data.targets))
    assert shuffled.mean() < labels.mean()          # it beats the labels too: that alone proves nothing
    with pytest.raises(AssertionError, match="mean label"):
        claims.check_fit_beats_its_labels(shuffled, labels, constant)


def test_fit_beats_labels_fails_for_the_labels_themselves():
    rng = np.random.default_rng(0)
    labels = rng.exponential(600, size=100)
    with pytest.raises(AssertionError, match="below its labels"):
        claims.check_fit_beats_its_labels(labels, labels - rng.normal(0, 1, 100) ** 2, labels * 2)


def test_the_network_is_lowest_at_every_seed_and_not_when_another_method_is_lower_at_one_seed():
    methods = ("network", "linear", "table")
    errors = np.array([[[300, 350], [90, 95], [40, 50]],
                       [[900, 200], [120, 130], [70, 60]],
                       [[330, 300], [150, 160], [110, 120]]], float)
    claims.check_network_lowest_at_every_seed(errors, methods, [10, 30, 100], from_episodes=30)
    with pytest.raises(AssertionError, match="10 episodes"):
        claims.check_network_lowest_at_every_seed(errors, methods, [10, 30, 100], from_episodes=10)
    errors[1, 2, 1] = 45.0          # the linear critic below the network at one seed of 100 episodes
    with pytest.raises(AssertionError, match="100 episodes"):
        claims.check_network_lowest_at_every_seed(errors, methods, [10, 30, 100], from_episodes=30)


def _squared_errors(biases, rng, se=2.5):
    """What the lesson measures: (bias + the truth's noise)^2 - se^2 at each state (the same truth every round)."""
    noise = rng.normal(0, se, size=biases.shape[1])
    return (biases + noise) ** 2 - se ** 2


def test_the_error_shrinks_from_an_untrained_network_and_not_from_a_converged_one():
    rng = np.random.default_rng(0)
    spread = rng.normal(0, 5, size=(7, 80))
    shrinking = -49.0 * 0.8 ** np.arange(7)[:, None] + spread
    claims.check_bootstrap_error_shrinks(_squared_errors(shrinking, rng))
    with pytest.raises(AssertionError, match="no measurable error"):
        claims.check_bootstrap_error_shrinks(_squared_errors(np.zeros((7, 80)), rng))   # converged: nothing to shrink
    with pytest.raises(AssertionError):
        claims.check_bootstrap_error_shrinks(_squared_errors(-49.0 + spread, rng))      # biased, and it stays
    growing = -49.0 * 1.1 ** np.arange(7)[:, None] + spread
    with pytest.raises(AssertionError, match="every round"):
        claims.check_bootstrap_error_shrinks(_squared_errors(growing, rng))


def test_the_error_check_fails_when_the_mean_error_shrinks_but_errors_of_opposite_sign_grow():
    # the alternative a signed mean over states cannot see: the mean error moves to 0 at every round while
    # the states' errors, half positive and half negative, grow from round 2 on
    rng = np.random.default_rng(1)
    sign = np.where(np.arange(80) % 2 == 0, 1.0, -1.0)
    mean = -49.0 * 0.7 ** np.arange(7)
    width = np.array([0.0, 5.0, 30.0, 40.0, 45.0, 48.0, 5.0])
    biases = mean[:, None] + width[:, None] * sign + rng.normal(0, 1, size=(7, 80))
    signed = np.abs(biases.mean(axis=1))
    assert (np.diff(signed) < 0).all()                          # the mean error shrinks at every round
    assert (np.abs(biases[0]) - np.abs(biases[-1])).mean() > 0  # and the states' errors are smaller at the end
    with pytest.raises(AssertionError, match="every round"):
        claims.check_bootstrap_error_shrinks(_squared_errors(biases, rng))


@pytest.mark.slow
def test_the_lambda_return_is_the_mixture_and_unnormalised_weights_or_ignored_episode_ends_are_not(held_out):
    critic = init_network_critic(jax.random.key(0), width=8)
    targets = study.target_errors(critic, held_out, n_states=3, n_rollouts=4, n_steps=60, ns=(1, 60),
                                  lambdas=(0.5, 0.9, 0.99))
    direct, mixture, weights, ended = study.lambda_mixture(targets, n_columns=12)
    assert direct.shape == mixture.shape == (3, 12) and weights.shape == (3, 60)
    assert ended.sum() >= 3                           # episodes that end inside the 60-step window
    assert not ended.all()                            # and a window that closes on a running episode
    np.testing.assert_array_equal(direct, targets.lambda_return.reshape(3, -1)[:, :12])   # the lesson's targets
    claims.check_lambda_return_is_a_mixture(direct, mixture, weights)
    unnormalised = 0.9 ** np.arange(weights.shape[1])
    with pytest.raises(AssertionError, match="mixture"):
        claims.check_lambda_return_is_a_mixture(direct[1], mixture[1], unnormalised)
    with pytest.raises(AssertionError, match="differs"):
        claims.check_lambda_return_is_a_mixture(direct, mixture + 1e-3, weights)
    # n-step targets that run through a termination into the next episode: a wrong end, which the check sees
    r = targets.rollouts
    sl = slice(0, 12)
    wrong = np.stack([n_step_returns(r.rewards[:, sl], targets.values[:, sl], gamma=study.GAMMA, n=k,
                                     truncated=r.truncated[:, sl], next_values=targets.next_values[:, sl])[0]
                      for k in range(1, r.n_steps + 1)])
    with pytest.raises(AssertionError, match="differs"):
        claims.check_lambda_return_is_a_mixture(direct, weights @ wrong, weights)


@pytest.mark.parametrize("call, name", [
    (lambda: claims.check_fit_beats_its_labels([1.0], [2.0], [3.0]), "network_errors"),
    (lambda: claims.check_fit_beats_its_labels([1.0, np.nan], [2.0, 2.0], [3.0, 3.0]), "network_errors"),
    (lambda: claims.check_bootstrap_error_shrinks([[1.0, 2.0]]), "squared_errors"),
    (lambda: claims.check_network_lowest_at_every_seed(np.ones((2, 1, 2)), ("a", "b"), [1], from_episodes=1),
     "network"),
    (lambda: claims.check_lambda_return_is_a_mixture(1.0, 1.0, [np.inf]), "weights"),
])
def test_no_evidence_is_refused_by_name(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def _synthetic_targets(per_state_bias, rng, *, spread=20.0, truth_se=2.5, n_rollouts=30):
    """TargetErrors whose target k has bias per_state_bias[k, j] at state j (truth and targets with noise)."""
    n_targets, n_states = per_state_bias.shape
    value = rng.uniform(1.0, 60.0, size=n_states)
    truth = value + rng.normal(0.0, truth_se, size=n_states)
    targets = (value + per_state_bias)[:, :, None] + rng.normal(0.0, spread, size=(n_targets, n_states, n_rollouts))
    return study.TargetErrors(np.arange(1, n_targets + 1), np.zeros(1), targets, targets[:1], truth, None, None, None,
                              np.full(n_states, truth_se))


def test_the_target_bias_check_on_squared_biases_fails_where_errors_of_opposite_sign_stay():
    # lesson 08's Experiment 3 feeds lecture.check_n_step_bias_variance the mean squared bias over states:
    # targets whose mean bias falls to 0 with n while each state keeps a bias of 10 (half +, half -) pass
    # on the signed mean and fail on the squared one; targets whose per-state bias falls pass both
    rng = np.random.default_rng(2)
    sign = np.where(np.arange(200) % 2 == 0, 1.0, -1.0)
    mean = -30.0 * np.array([1.0, 0.8, 0.5, 0.2, 0.0])
    spread = np.array([1.0, 3.0, 8.0, 15.0, 20.0])
    falling = _synthetic_targets(mean[:, None] * (1 + 0.2 * sign), rng)
    staying = _synthetic_targets(mean[:, None] + 10.0 * sign, rng)
    for targets in (falling, staying):
        lecture.check_n_step_bias_variance(*targets.bias("n_step"), spread)
    lecture.check_n_step_bias_variance(*falling.squared_bias("n_step"), spread)
    with pytest.raises(AssertionError, match="unbiased"):
        lecture.check_n_step_bias_variance(*staying.squared_bias("n_step"), spread)
