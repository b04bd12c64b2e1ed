"""The Gymnasium environment rlviz/WetClutch-v0."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlviz  # noqa: F401  (registers the environment)
from rlviz import engagement_return, simulate_engagements
from rlviz.clutch.env import WetClutchEnv


@pytest.mark.parametrize("n_params", [2, 4])
def test_passes_gymnasiums_checker(n_params):
    check_env(gym.make("rlviz/WetClutch-v0", n_params=n_params).unwrapped)


def test_registered_on_import():
    env = gym.make("rlviz/WetClutch-v0")
    assert isinstance(env.unwrapped, WetClutchEnv)
    assert env.unwrapped.n_params == 4


@pytest.mark.parametrize("n_params", [2, 4])
def test_one_step_is_one_engagement(n_params):
    env = gym.make("rlviz/WetClutch-v0", n_params=n_params, gamma=0.5)
    obs, info = env.reset(seed=3)
    assert obs == 0 and info == {}
    action = np.full(n_params, 0.5)
    obs, reward, terminated, truncated, info = env.step(action)
    t_e, v = simulate_engagements(action)
    assert terminated and not truncated
    assert info["t_e"] == t_e[0] and info["v"] == v[0] and info["engaged"]
    assert reward == pytest.approx(engagement_return(t_e, v, gamma=0.5)[0])
    assert info["r"] == pytest.approx(1e-3 / (v[0] + 1e-3))


def test_no_engagement_gives_zero_reward_and_infinite_time():
    env = gym.make("rlviz/WetClutch-v0", n_params=2)
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.array([0.0, 0.0]))
    assert reward == 0.0 and terminated and info["t_e"] == np.inf and not info["engaged"] and info["r"] == 0.0


def test_seeding_makes_action_samples_reproducible():
    env = gym.make("rlviz/WetClutch-v0", n_params=4)
    env.reset(seed=42)
    env.action_space.seed(42)
    first = [env.action_space.sample() for _ in range(3)]
    env.action_space.seed(42)
    second = [env.action_space.sample() for _ in range(3)]
    np.testing.assert_array_equal(first, second)
    env.reset(seed=7)
    a = env.unwrapped.np_random.uniform()
    env.reset(seed=7)
    assert env.unwrapped.np_random.uniform() == a


def test_gamma_changes_the_reward():
    rewards = []
    for gamma in (0.3, 0.9):
        env = gym.make("rlviz/WetClutch-v0", n_params=2, gamma=gamma)
        env.reset(seed=0)
        rewards.append(env.step(np.array([0.9, 0.1]))[1])
    assert rewards[1] > rewards[0]


def test_rejects_an_action_outside_the_box():
    env = gym.make("rlviz/WetClutch-v0", n_params=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must lie in \[0, 1\]"):
        env.step(np.array([0.5, 1.5]))


def test_rejects_an_action_of_the_wrong_shape():
    env = WetClutchEnv(n_params=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(2,\)"):
        env.step(np.array([0.5, 0.5, 0.5, 0.5]))


def test_rejects_a_non_numeric_action():
    env = WetClutchEnv(n_params=2)
    env.reset(seed=0)
    with pytest.raises(TypeError, match="action must be an array of numbers"):
        env.step(["fast", "slow"])


def test_rejects_nan_action():
    env = WetClutchEnv(n_params=4)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([0.5, np.nan, 0.5, 0.5]))


def test_rejects_other_parameter_counts():
    with pytest.raises(ValueError, match="n_params must be 2"):
        WetClutchEnv(n_params=3)


def test_rejects_bad_gamma():
    with pytest.raises(ValueError, match=r"gamma must lie in \[0, 1\]"):
        WetClutchEnv(gamma=2.0)
