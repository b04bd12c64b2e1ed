"""The Gymnasium environment rlviz/WetClutch-v0."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlviz  # noqa: F401  (registers the environment when gymnasium loads)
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


# --- import cost: Gymnasium loads only when the environment is used ---

def _run_python(code):
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout


def test_import_rlviz_does_not_import_gymnasium():
    out = _run_python("import sys, rlviz; print(sorted(m for m in sys.modules if m.split('.')[0] == 'gymnasium'))")
    assert out.strip() == "[]"


@pytest.mark.slow
@pytest.mark.parametrize("order", ["import rlviz, gymnasium", "import gymnasium, rlviz"])
def test_registered_whichever_package_is_imported_first(order):
    out = _run_python(f"{order}; import sys; env = gymnasium.make('rlviz/WetClutch-v0');"
                      "print(type(env.unwrapped).__name__, 'rlviz.clutch.env' in sys.modules)")
    assert out.split() == ["WetClutchEnv", "True"]


@pytest.mark.slow
def test_the_registration_alone_imports_no_environment_class():
    out = _run_python("import rlviz, gymnasium, sys; print('rlviz.clutch.env' in sys.modules,"
                      " 'rlviz/WetClutch-v0' in gymnasium.registry)")
    assert out.split() == ["False", "True"]


def test_classes_reachable_from_the_package():
    from rlviz.clutch.env import WetClutchVectorEnv

    assert rlviz.WetClutchEnv is WetClutchEnv and rlviz.WetClutchVectorEnv is WetClutchVectorEnv
    with pytest.raises(AttributeError, match="no attribute 'NoSuchEnv'"):
        rlviz.NoSuchEnv  # noqa: B018


# --- the native vector environment ---

from gymnasium.utils.env_checker import data_equivalence  # noqa: E402
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402
from gymnasium.vector.utils import batch_space  # noqa: E402

from rlviz.clutch.env import WetClutchVectorEnv  # noqa: E402


def check_vector_envs_match(env_a, env_b, *, num_steps, seed):
    """Gymnasium's ``check_environments_match``, for vector envs (whose flags are arrays).

    Same batched spaces; after the same seeded reset, the same observations,
    rewards, terminations, truncations and infos (with their ``_key`` masks,
    compared by ``data_equivalence``) for the same random actions, step by step.
    """
    assert env_a.num_envs == env_b.num_envs
    assert env_a.action_space == env_b.action_space == batch_space(env_a.single_action_space, env_a.num_envs)
    assert env_a.observation_space == env_b.observation_space
    env_a.action_space.seed(seed)
    results_a, results_b = env_a.reset(seed=seed), env_b.reset(seed=seed)
    assert data_equivalence(results_a, results_b, exact=True), f"reset differs: {results_a} vs {results_b}"
    for step in range(num_steps):
        action = env_a.action_space.sample()
        results_a, results_b = env_a.step(action), env_b.step(action)
        for name, a, b in zip(("observation", "reward", "terminated", "truncated", "info"), results_a, results_b):
            assert data_equivalence(a, b, exact=True), f"{name} differs at step {step}: {a} vs {b}"
            assert env_b.observation_space.contains(results_b[0]) and env_a.observation_space.contains(results_a[0])


def test_make_vec_uses_the_vector_entry_point():
    envs = gym.make_vec("rlviz/WetClutch-v0", num_envs=5, n_params=2)
    assert isinstance(envs, WetClutchVectorEnv)
    assert envs.num_envs == 5 and envs.n_params == 2
    assert envs.spec.id == "rlviz/WetClutch-v0" and envs.spec.kwargs["num_envs"] == 5
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    sync = gym.make_vec("rlviz/WetClutch-v0", num_envs=5, vectorization_mode="sync")
    assert isinstance(sync, SyncVectorEnv)


@pytest.mark.parametrize("autoreset_mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("n_params", [2, 4])
def test_matches_gymnasiums_sync_vector_env(autoreset_mode, n_params):
    # Gymnasium's check: same spaces, and step by step the same observations, rewards,
    # terminations, truncations and infos (with their masks) for the same seeded actions.
    native = gym.make_vec("rlviz/WetClutch-v0", num_envs=6, n_params=n_params, gamma=0.7,
                          autoreset_mode=autoreset_mode)
    sync = gym.make_vec("rlviz/WetClutch-v0", num_envs=6, n_params=n_params, gamma=0.7,
                        vectorization_mode="sync", vector_kwargs={"autoreset_mode": autoreset_mode})
    assert native.single_action_space == sync.single_action_space
    assert native.single_observation_space == sync.single_observation_space
    check_vector_envs_match(native, sync, num_steps=6, seed=3)


def test_the_check_catches_a_vector_env_that_differs():
    # the counterfactual: a different gamma changes the rewards and the check fails
    native = gym.make_vec("rlviz/WetClutch-v0", num_envs=4, gamma=0.9, autoreset_mode=AutoresetMode.SAME_STEP)
    sync = gym.make_vec("rlviz/WetClutch-v0", num_envs=4, gamma=0.5, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP})
    with pytest.raises(AssertionError, match="reward differs at step 0"):
        check_vector_envs_match(native, sync, num_steps=2, seed=0)


def test_one_vector_step_is_one_batched_simulator_call():
    actions = np.array([[0.5, 0.5, 0.5, 0.5], [0.9, 0.2, 0.3, 0.1], [0.0, 0.0, 0.0, 0.0]])
    envs = WetClutchVectorEnv(num_envs=3, gamma=0.5, autoreset_mode=AutoresetMode.SAME_STEP)
    obs, info = envs.reset(seed=0)
    np.testing.assert_array_equal(obs, [0, 0, 0])
    obs, reward, terminated, truncated, info = envs.step(actions)
    t_e, v = simulate_engagements(actions)
    np.testing.assert_array_equal(reward, engagement_return(t_e, v, gamma=0.5))
    np.testing.assert_array_equal(info["final_info"]["t_e"], t_e)
    assert terminated.all() and not truncated.any()
    np.testing.assert_array_equal(info["final_info"]["engaged"], [True, True, False])


def test_next_step_mode_resets_on_the_step_after_an_engagement():
    envs = WetClutchVectorEnv(num_envs=2, n_params=2)
    envs.reset(seed=0)
    actions = np.array([[0.5, 0.5], [0.9, 0.1]])
    _, first, terminated, _, info = envs.step(actions)
    _, second, terminated_2, _, info_2 = envs.step(actions)
    assert (first > 0).all() and terminated.all()
    assert (second == 0).all() and not terminated_2.any() and info_2 == {}
    _, third, _, _, _ = envs.step(actions)
    np.testing.assert_array_equal(third, first)


def test_vector_env_rejects_bad_actions_and_settings():
    envs = WetClutchVectorEnv(num_envs=2, n_params=2)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 2\)"):
        envs.step(np.full((3, 2), 0.5))
    with pytest.raises(ValueError, match=r"actions must lie in \[0, 1\]"):
        envs.step(np.array([[0.5, 0.5], [0.5, 1.5]]))
    with pytest.raises(TypeError, match="actions must be an array of numbers"):
        envs.step([["fast", "slow"], ["a", "b"]])
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        WetClutchVectorEnv(num_envs=0)
    with pytest.raises(TypeError, match="num_envs must be an integer, not bool"):
        WetClutchVectorEnv(num_envs=True)
    with pytest.raises(ValueError, match="num_envs must be at most 100000"):
        WetClutchVectorEnv(num_envs=10**9)          # refused before any allocation
    with pytest.raises(ValueError, match="autoreset_mode must be"):
        WetClutchVectorEnv(num_envs=2, autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(ValueError, match="n_params must be 2"):
        WetClutchVectorEnv(num_envs=2, n_params=3)
    with pytest.raises(ValueError, match=r"gamma must lie in \[0, 1\]"):
        WetClutchVectorEnv(num_envs=2, gamma=-1.0)
