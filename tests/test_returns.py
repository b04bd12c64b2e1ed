"""Tests of rlviz.returns: relations between the targets, a plain-loop reference, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rlviz import discounted_returns, gae_advantages, lambda_returns, n_step_returns, td_errors

# ----------------------------------------------------------------------------
# A plain reference: one column, Python loops, written from the textbook formulas
# ----------------------------------------------------------------------------


def _episode_end(ends, t):
    e = t
    while not ends[e]:
        e += 1
    return e


def _reference_next_values(values, next_values):
    if next_values is not None:
        return np.asarray(next_values, float)
    return np.append(np.asarray(values, float)[1:], 0.0)


def ref_n_step(rewards, values, gamma, n, terminated, truncated, next_values=None):
    """S&B eq. 7.1, stopped at the episode's end (bootstrap there only if truncated)."""
    nv = _reference_next_values(values, next_values)
    ends = np.asarray(terminated) | np.asarray(truncated)
    out = np.zeros(len(rewards))
    for t in range(len(rewards)):
        e = _episode_end(ends, t)
        total = 0.0
        for k in range(n):
            if t + k > e:
                break
            total += gamma**k * rewards[t + k]
        if t + n - 1 < e:
            total += gamma**n * nv[t + n - 1]
        elif truncated[e]:
            total += gamma ** (e - t + 1) * nv[e]
        out[t] = total
    return out


def ref_monte_carlo(rewards, gamma, terminated, truncated, next_values=None):
    return ref_n_step(rewards, np.zeros(len(rewards)), gamma, len(rewards) + 1, terminated, truncated,
                      next_values)


def ref_td_errors(rewards, values, gamma, terminated, truncated, next_values=None):
    nv = _reference_next_values(values, next_values)
    return np.array([
        rewards[t] + (0.0 if terminated[t] else gamma * nv[t]) - values[t] for t in range(len(rewards))
    ])


def ref_lambda(rewards, values, gamma, lambda_, terminated, truncated, next_values=None):
    """S&B eq. 12.3 (eq. 12.9 when the episode is truncated): weights on n-step targets."""
    ends = np.asarray(terminated) | np.asarray(truncated)
    out = np.zeros(len(rewards))
    n_step = {n: ref_n_step(rewards, values, gamma, n, terminated, truncated, next_values)
              for n in range(1, len(rewards) + 1)}
    for t in range(len(rewards)):
        horizon = _episode_end(ends, t) + 1
        total = 0.0
        for n in range(1, horizon - t):
            total += (1 - lambda_) * lambda_ ** (n - 1) * n_step[n][t]
        total += lambda_ ** (horizon - t - 1) * n_step[horizon - t][t]
        out[t] = total
    return out


def ref_gae(rewards, values, gamma, lambda_, terminated, truncated, next_values=None):
    """Schulman et al. 2016 eq. 16 summed to the episode's end."""
    deltas = ref_td_errors(rewards, values, gamma, terminated, truncated, next_values)
    ends = np.asarray(terminated) | np.asarray(truncated)
    out = np.zeros(len(rewards))
    for t in range(len(rewards)):
        e = _episode_end(ends, t)
        out[t] = sum((gamma * lambda_) ** (j - t) * deltas[j] for j in range(t, e + 1))
    return out


# ----------------------------------------------------------------------------
# Strategies
# ----------------------------------------------------------------------------

unit = st.floats(0.0, 1.0)
finite = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)


@st.composite
def rollouts(draw, max_steps=25, batch_shape=()):
    """Random rewards, values, next_values and episode ends (last step always an end)."""
    n_steps = draw(st.integers(1, max_steps))
    shape = (n_steps,) + batch_shape
    rewards = draw(hnp.arrays(float, shape, elements=finite))
    values = draw(hnp.arrays(float, shape, elements=finite))
    next_values = draw(hnp.arrays(float, shape, elements=finite))
    # 0: episode goes on, 1: terminated, 2: truncated
    kind = draw(hnp.arrays(np.int8, shape, elements=st.sampled_from([0, 0, 0, 1, 2])))
    kind[-1] = np.where(kind[-1] == 0, draw(st.sampled_from([1, 2])), kind[-1])
    return rewards, values, next_values, kind == 1, kind == 2


def consistent(values, next_values, terminated, truncated):
    """next_values equal to values[t + 1] inside episodes (as the default assumes)."""
    ends = terminated | truncated
    nv = next_values.copy()
    nv[:-1] = np.where(ends[:-1], next_values[:-1], values[1:])
    return nv


def flags(terminated, truncated, next_values):
    return dict(terminated=terminated, truncated=truncated, next_values=next_values)


def close(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


# ----------------------------------------------------------------------------
# Agreement with the plain reference
# ----------------------------------------------------------------------------


@pytest.mark.slow
@given(rollouts(), unit)
def test_discounted_returns_match_reference(rollout, gamma):
    rewards, values, next_values, terminated, truncated = rollout
    got = discounted_returns(rewards, gamma=gamma, **flags(terminated, truncated, next_values))
    close(got, ref_monte_carlo(rewards, gamma, terminated, truncated, next_values))


@pytest.mark.slow
@given(rollouts(), unit)
def test_td_errors_match_reference(rollout, gamma):
    rewards, values, next_values, terminated, truncated = rollout
    got = td_errors(rewards, values, gamma=gamma, **flags(terminated, truncated, next_values))
    close(got, ref_td_errors(rewards, values, gamma, terminated, truncated, next_values))


@pytest.mark.slow
@given(rollouts(), unit, st.integers(1, 30))
def test_n_step_returns_match_reference(rollout, gamma, n):
    rewards, values, next_values, terminated, truncated = rollout
    got = n_step_returns(rewards, values, gamma=gamma, n=n, **flags(terminated, truncated, next_values))
    close(got, ref_n_step(rewards, values, gamma, n, terminated, truncated, next_values))


@pytest.mark.slow
@given(rollouts(max_steps=15), unit, unit)
def test_lambda_returns_match_reference(rollout, gamma, lambda_):
    rewards, values, next_values, terminated, truncated = rollout
    got = lambda_returns(rewards, values, gamma=gamma, lambda_=lambda_,
                         **flags(terminated, truncated, next_values))
    close(got, ref_lambda(rewards, values, gamma, lambda_, terminated, truncated, next_values))


@pytest.mark.slow
@given(rollouts(), unit, unit)
def test_gae_advantages_match_reference(rollout, gamma, lambda_):
    rewards, values, next_values, terminated, truncated = rollout
    got = gae_advantages(rewards, values, gamma=gamma, lambda_=lambda_,
                         **flags(terminated, truncated, next_values))
    close(got, ref_gae(rewards, values, gamma, lambda_, terminated, truncated, next_values))


@pytest.mark.slow
@given(hnp.arrays(float, st.integers(1, 25), elements=finite), unit, st.integers(1, 30))
def test_simple_convention_is_one_terminating_episode(rewards, gamma, n):
    values = rewards[::-1].copy()
    terminated = np.zeros(len(rewards), bool)
    terminated[-1] = True
    ends = dict(terminated=terminated)
    close(discounted_returns(rewards, gamma=gamma), discounted_returns(rewards, gamma=gamma, **ends))
    close(td_errors(rewards, values, gamma=gamma), td_errors(rewards, values, gamma=gamma, **ends))
    close(n_step_returns(rewards, values, gamma=gamma, n=n),
          n_step_returns(rewards, values, gamma=gamma, n=n, **ends))
    close(lambda_returns(rewards, values, gamma=gamma, lambda_=0.7),
          lambda_returns(rewards, values, gamma=gamma, lambda_=0.7, **ends))
    close(gae_advantages(rewards, values, gamma=gamma, lambda_=0.7),
          gae_advantages(rewards, values, gamma=gamma, lambda_=0.7, **ends))
    close(n_step_returns(rewards, values, gamma=gamma, n=n),
          ref_n_step(rewards, values, gamma, n, terminated, np.zeros_like(terminated)))


@given(hnp.arrays(float, st.integers(2, 25), elements=finite), unit, st.integers(1, 30))
def test_simple_convention_uses_given_next_values(rewards, gamma, n):
    values = np.zeros_like(rewards)
    next_values = np.linspace(1.0, 2.0, len(rewards))
    terminated = np.zeros(len(rewards), bool)
    terminated[-1] = True
    truncated = np.zeros_like(terminated)
    close(n_step_returns(rewards, values, gamma=gamma, n=n, next_values=next_values),
          ref_n_step(rewards, values, gamma, n, terminated, truncated, next_values))


# ----------------------------------------------------------------------------
# Relations between the estimators
# ----------------------------------------------------------------------------


@given(rollouts(), unit)
def test_one_step_return_is_td_target(rollout, gamma):
    rewards, values, next_values, terminated, truncated = rollout
    kw = flags(terminated, truncated, next_values)
    target = rewards + gamma * np.where(terminated, 0.0, next_values)
    close(n_step_returns(rewards, values, gamma=gamma, n=1, **kw), target)
    close(td_errors(rewards, values, gamma=gamma, **kw) + values, target)


@given(rollouts(), unit, st.integers(0, 5))
def test_n_at_least_episode_length_is_monte_carlo(rollout, gamma, extra):
    rewards, values, next_values, terminated, truncated = rollout
    kw = flags(terminated, truncated, next_values)
    n = len(rewards) + extra
    close(n_step_returns(rewards, values, gamma=gamma, n=n, **kw), discounted_returns(rewards, gamma=gamma, **kw))


@given(rollouts(), unit)
def test_lambda_zero_is_td_target_and_lambda_one_is_monte_carlo(rollout, gamma):
    rewards, values, next_values, terminated, truncated = rollout
    kw = flags(terminated, truncated, next_values)
    close(lambda_returns(rewards, values, gamma=gamma, lambda_=0.0, **kw),
          n_step_returns(rewards, values, gamma=gamma, n=1, **kw))
    close(lambda_returns(rewards, values, gamma=gamma, lambda_=1.0, **kw),
          discounted_returns(rewards, gamma=gamma, **kw))


@given(rollouts(), unit)
def test_gae_with_lambda_zero_is_td_error(rollout, gamma):
    rewards, values, next_values, terminated, truncated = rollout
    kw = flags(terminated, truncated, next_values)
    close(gae_advantages(rewards, values, gamma=gamma, lambda_=0.0, **kw),
          td_errors(rewards, values, gamma=gamma, **kw))


@given(rollouts(), unit, unit)
def test_gae_plus_values_is_lambda_return(rollout, gamma, lambda_):
    rewards, values, next_values, terminated, truncated = rollout
    kw = flags(terminated, truncated, consistent(values, next_values, terminated, truncated))
    close(gae_advantages(rewards, values, gamma=gamma, lambda_=lambda_, **kw) + values,
          lambda_returns(rewards, values, gamma=gamma, lambda_=lambda_, **kw))


@given(hnp.arrays(float, st.integers(1, 20), elements=finite), unit, st.integers(1, 25), unit)
def test_truncation_bootstraps_and_termination_does_not(rewards, gamma, n, lambda_):
    n_steps = len(rewards)
    values = np.linspace(-1.0, 1.0, n_steps)
    next_values = np.append(values[1:], 7.0)          # V(s_T) = 7 where the episode is cut
    at_end = np.zeros(n_steps, bool)
    at_end[-1] = True
    cut = dict(terminated=np.zeros_like(at_end), truncated=at_end, next_values=next_values)
    done = dict(terminated=at_end, truncated=np.zeros_like(at_end), next_values=next_values)
    t = np.arange(n_steps)
    bootstrap = gamma ** (n_steps - t) * 7.0          # gamma^(T - t) V(s_T)
    close(discounted_returns(rewards, gamma=gamma, **cut) - discounted_returns(rewards, gamma=gamma, **done),
          bootstrap)
    reaches_end = t + n >= n_steps
    close(n_step_returns(rewards, values, gamma=gamma, n=n, **cut)
          - n_step_returns(rewards, values, gamma=gamma, n=n, **done),
          np.where(reaches_end, bootstrap, 0.0))
    close(td_errors(rewards, values, gamma=gamma, **cut) - td_errors(rewards, values, gamma=gamma, **done),
          np.where(t == n_steps - 1, gamma * 7.0, 0.0))
    close(lambda_returns(rewards, values, gamma=gamma, lambda_=lambda_, **cut)
          - lambda_returns(rewards, values, gamma=gamma, lambda_=lambda_, **done),
          (gamma * lambda_) ** (n_steps - 1 - t) * gamma * 7.0)
    # Termination ignores next_values altogether.
    close(discounted_returns(rewards, gamma=gamma, **done), discounted_returns(rewards, gamma=gamma))


def test_truncation_in_the_middle_bootstraps_from_next_values():
    rewards = np.array([1.0, 1.0, 1.0, 1.0])
    values = np.array([0.0, 0.0, 5.0, 5.0])
    next_values = np.array([0.0, 3.0, 5.0, 0.0])      # V(s_2) = 3 for the cut episode
    truncated = np.array([False, True, False, False])
    terminated = np.array([False, False, False, True])
    got = n_step_returns(rewards, values, gamma=1.0, n=3, terminated=terminated, truncated=truncated,
                         next_values=next_values)
    # Episode 1 (steps 0-1) cut after step 1: 1 + 1 + 3 and 1 + 3; episode 2 terminates: 2 and 1.
    np.testing.assert_allclose(got, [5.0, 4.0, 2.0, 1.0])


# ----------------------------------------------------------------------------
# Batches
# ----------------------------------------------------------------------------


@given(rollouts(batch_shape=(3,)), unit, unit, st.integers(1, 30))
def test_batch_equals_per_column(rollout, gamma, lambda_, n):
    rewards, values, next_values, terminated, truncated = rollout
    functions = [
        lambda r, v, **kw: discounted_returns(r, gamma=gamma, **kw),
        lambda r, v, **kw: td_errors(r, v, gamma=gamma, **kw),
        lambda r, v, **kw: n_step_returns(r, v, gamma=gamma, n=n, **kw),
        lambda r, v, **kw: lambda_returns(r, v, gamma=gamma, lambda_=lambda_, **kw),
        lambda r, v, **kw: gae_advantages(r, v, gamma=gamma, lambda_=lambda_, **kw),
    ]
    for function in functions:
        batch = function(rewards, values, **flags(terminated, truncated, next_values))
        assert batch.shape == rewards.shape
        for b in range(rewards.shape[1]):
            column = function(rewards[:, b], values[:, b],
                              **flags(terminated[:, b], truncated[:, b], next_values[:, b]))
            close(batch[:, b], column)
        # Simple convention too: every column one terminating episode.
        simple = function(rewards, values)
        for b in range(rewards.shape[1]):
            close(simple[:, b], function(rewards[:, b], values[:, b]))


@given(rollouts(max_steps=10, batch_shape=(2, 3)), unit, st.integers(1, 12))
def test_two_batch_axes(rollout, gamma, n):
    rewards, values, next_values, terminated, truncated = rollout
    kw = flags(terminated, truncated, next_values)
    batch = n_step_returns(rewards, values, gamma=gamma, n=n, **kw)
    for i in range(2):
        for j in range(3):
            close(batch[:, i, j], ref_n_step(rewards[:, i, j], values[:, i, j], gamma, n, terminated[:, i, j],
                                             truncated[:, i, j], next_values[:, i, j]))


# ----------------------------------------------------------------------------
# Long rollouts, purity, dtypes
# ----------------------------------------------------------------------------


def _recursive_reference(rewards, gamma, ends):
    """G_t = r_t + gamma (1 - end_t) G_{t+1}, a plain backward loop."""
    out = np.zeros_like(rewards)
    running = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + (0.0 if ends[t] else gamma * running)
        out[t] = running
    return out


@pytest.mark.parametrize("gamma", [0.5, 0.999, 1.0])
def test_long_rollout_is_accurate_and_does_not_overflow(gamma):
    # 10^5 steps: a gamma**(-t) rescaling would overflow here (0.5**-1e5); the
    # leak correction must stay accurate for every discount, including 1.
    rng = np.random.default_rng(1)
    rewards = rng.normal(size=100_000)
    ends = rng.random(100_000) < 0.002
    ends[-1] = True
    with np.errstate(all="raise"):
        got = discounted_returns(rewards, gamma=gamma, terminated=ends)
    expected = _recursive_reference(rewards, gamma, ends)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


def test_inputs_are_not_modified():
    rng = np.random.default_rng(2)
    rewards, values, next_values = rng.normal(size=(3, 12))
    truncated = np.zeros(12, bool)
    truncated[[4, 11]] = True
    copies = [a.copy() for a in (rewards, values, next_values, truncated)]
    kw = dict(truncated=truncated, next_values=next_values)
    discounted_returns(rewards, gamma=0.9, **kw)
    td_errors(rewards, values, gamma=0.9, **kw)
    n_step_returns(rewards, values, gamma=0.9, n=3, **kw)
    n_step_returns(rewards, values, gamma=0.9, n=3)
    lambda_returns(rewards, values, gamma=0.9, lambda_=0.5, **kw)
    gae_advantages(rewards, values, gamma=0.9, lambda_=0.5, **kw)
    for original, now in zip(copies, (rewards, values, next_values, truncated)):
        np.testing.assert_array_equal(original, now)


def test_returned_array_does_not_alias_the_input():
    rewards = np.array([1.0, 2.0, 3.0])
    out = discounted_returns(rewards, gamma=0.0)
    out[0] = 99.0
    assert rewards[0] == 1.0


def test_lists_and_integer_flags_are_accepted():
    got = n_step_returns([1, 2, 3], [0, 0, 0], gamma=1, n=2, terminated=[0, 0, 1])
    assert got.dtype == float
    np.testing.assert_allclose(got, [3.0, 5.0, 3.0])


# ----------------------------------------------------------------------------
# Bad input: one test per case, the message names the argument
# ----------------------------------------------------------------------------

R = np.array([0.0, 1.0, 2.0])
V = np.array([0.5, 0.5, 0.5])

def without_values(kw):
    kw.pop("values", None)
    return kw


ALL = [
    lambda **kw: discounted_returns(kw.pop("rewards", R), **{"gamma": 0.9, **without_values(kw)}),
    lambda **kw: td_errors(kw.pop("rewards", R), kw.pop("values", V), **{"gamma": 0.9, **kw}),
    lambda **kw: n_step_returns(kw.pop("rewards", R), kw.pop("values", V), **{"gamma": 0.9, "n": 2, **kw}),
    lambda **kw: lambda_returns(kw.pop("rewards", R), kw.pop("values", V), **{"gamma": 0.9, "lambda_": 0.5, **kw}),
    lambda **kw: gae_advantages(kw.pop("rewards", R), kw.pop("values", V), **{"gamma": 0.9, "lambda_": 0.5, **kw}),
]
WITH_VALUES = ALL[1:]
WITH_LAMBDA = ALL[3:]
NAMES = ["discounted_returns", "td_errors", "n_step_returns", "lambda_returns", "gae_advantages"]


@pytest.mark.parametrize("function", ALL, ids=NAMES)
@pytest.mark.parametrize("gamma", [-0.1, 1.5])
def test_gamma_outside_unit_interval(function, gamma):
    with pytest.raises(ValueError, match=r"gamma must lie in \[0, 1\]"):
        function(gamma=gamma)


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_gamma_not_a_number(function):
    with pytest.raises(TypeError, match="gamma must be a real number"):
        function(gamma="0.9")


@pytest.mark.parametrize("function", WITH_LAMBDA, ids=NAMES[3:])
@pytest.mark.parametrize("lambda_", [-0.5, 1.01])
def test_lambda_outside_unit_interval(function, lambda_):
    with pytest.raises(ValueError, match=r"lambda_ must lie in \[0, 1\]"):
        function(lambda_=lambda_)


@pytest.mark.parametrize("n", [0, -3])
def test_n_less_than_one(n):
    with pytest.raises(ValueError, match="n must be an integer >= 1"):
        n_step_returns(R, V, gamma=0.9, n=n)


@pytest.mark.parametrize("n", [2.5, 2.0, "3"])
def test_n_not_an_integer(n):
    with pytest.raises(TypeError, match="n must be an integer"):
        n_step_returns(R, V, gamma=0.9, n=n)


def test_n_infinite_points_to_episode_length():
    with pytest.raises(TypeError, match="n must be an integer; use a value >= the episode length"):
        n_step_returns(R, V, gamma=0.9, n=float("inf"))


@pytest.mark.parametrize("function", WITH_VALUES, ids=NAMES[1:])
def test_values_shape_mismatch(function):
    with pytest.raises(ValueError, match=r"rewards and values must have the same shape; got \(3,\) and \(4,\)"):
        function(values=np.zeros(4))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_flag_shape_mismatch(function):
    with pytest.raises(ValueError, match="rewards and terminated must have the same shape"):
        function(terminated=np.array([False, True]))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_next_values_shape_mismatch(function):
    with pytest.raises(ValueError, match="rewards and next_values must have the same shape"):
        function(truncated=np.array([False, False, True]), next_values=np.zeros((3, 1)))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_rewards(function, bad):
    with pytest.raises(ValueError, match="rewards must be finite"):
        function(rewards=np.array([0.0, bad, 1.0]))


@pytest.mark.parametrize("function", WITH_VALUES, ids=NAMES[1:])
@pytest.mark.parametrize("bad", [np.nan, -np.inf])
def test_non_finite_values(function, bad):
    with pytest.raises(ValueError, match="values must be finite"):
        function(values=np.array([0.0, bad, 1.0]))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_non_finite_next_values(function):
    with pytest.raises(ValueError, match="next_values must be finite"):
        function(truncated=np.array([False, False, True]), next_values=np.array([0.0, 0.0, np.nan]))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_terminated_and_truncated_at_the_same_step(function):
    with pytest.raises(ValueError, match="terminated and truncated are both true at 1 step"):
        function(terminated=np.array([False, True, True]), truncated=np.array([False, True, False]),
                 next_values=np.zeros(3))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_empty_rewards(function):
    with pytest.raises(ValueError, match="rewards must contain at least one step"):
        function(rewards=np.array([]), values=np.array([]))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_scalar_rewards(function):
    with pytest.raises(ValueError, match="rewards must have at least 1 dimension"):
        function(rewards=1.0, values=1.0)


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_last_step_not_marked(function):
    with pytest.raises(ValueError, match="the last step of the rollout must end an episode"):
        function(terminated=np.array([False, True, False]))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_truncated_without_next_values(function):
    with pytest.raises(ValueError, match="next_values is required when truncated"):
        function(truncated=np.array([False, False, True]))


@pytest.mark.parametrize("function", ALL, ids=NAMES)
def test_flags_not_boolean(function):
    with pytest.raises(TypeError, match="terminated must be an array of booleans"):
        function(terminated=np.array([0, 0, 2]))
