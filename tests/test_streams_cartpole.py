"""The Rerun recording of CartPole before and after training: written, read back, with its numbers."""

import numpy as np
import pytest

from rlviz.cartpole import actor_critic as ac

rr = pytest.importorskip("rerun")

from rlviz.streams._recording import read_recording  # noqa: E402
from rlviz.streams.cartpole import cartpole_blueprint, recorded_steps, save_cartpole_recording  # noqa: E402


@pytest.fixture(scope="module")
def groups():
    critic = ac.initial_critic(0)
    return {"before": ac.episode_traces(np.zeros((2, 5)), critic, gamma=0.99, n_episodes=2, seed=1),
            "after": ac.episode_traces(np.zeros((2, 5)), critic, gamma=0.99, n_episodes=1, seed=2)}


@pytest.mark.slow
def test_the_traces_follow_the_definitions(groups):
    traces = groups["before"]
    first = traces["episode"] == 0
    n = traces["lengths"][0]
    assert first.sum() == n and traces["step"][first].tolist() == list(range(n))
    # a terminated episode of n steps: the target is the reward-to-go G_t = (1 - gamma^(n - t)) / (1 - gamma)
    expected = (1 - 0.99 ** (n - np.arange(n))) / (1 - 0.99)
    np.testing.assert_allclose(traces["target"][first], expected)
    values = traces["value"][first]
    np.testing.assert_allclose(traces["advantage"][first][:-1], 1 + 0.99 * values[1:] - values[:-1], rtol=1e-6)
    assert traces["advantage"][first][-1] == pytest.approx(1 - values[-1])     # terminated: no bootstrap


def test_after_a_truncation_the_target_is_the_reward_to_go_plus_the_bootstrap():
    """The stored trained actor lasts the 500 steps: its target y_t is G_t + gamma^(T - t) V(s_T), not G_t alone."""
    from rlviz.studies.cartpole_step_size import load_solver  # here: it loads JAX and the stored run

    solver = load_solver()
    traces = ac.episode_traces(solver["theta"], solver["critic"], gamma=0.99, n_episodes=1, seed=1)
    n = int(traces["lengths"][0])
    assert n == 500                                                    # truncated, not terminated
    values = traces["value"]
    # the last step's advantage r + gamma V(s_T) - V(s_{T-1}) gives the critic's value past the limit
    v_end = (traces["advantage"][-1] + values[-1] - 1) / 0.99
    assert v_end > 50                                                  # a trained critic: the bootstrap matters
    reward_to_go = (1 - 0.99 ** (n - np.arange(n))) / (1 - 0.99)
    np.testing.assert_allclose(traces["target"], reward_to_go + 0.99 ** (n - np.arange(n)) * v_end, rtol=1e-5)
    # counterfactual: the reward-to-go alone is not the target (at t = 499, G = 1 against about 100)
    assert abs(traces["target"][-1] - reward_to_go[-1]) > 50


def test_the_recording_holds_the_cart_the_pole_and_the_series(groups, tmp_path):
    path = save_cartpole_recording(tmp_path / "cartpole.rrd", groups)
    entities = set(read_recording(path))
    for name in groups:
        for part in ("cart", "pole", "track", "series/value", "series/target", "series/advantage"):
            assert f"/cartpole/{name}/{part}" in entities, (name, part)
    assert cartpole_blueprint(list(groups)) is not None
    with pytest.raises(ValueError, match="groups"):
        save_cartpole_recording(tmp_path / "x.rrd", {"before": {"x": 1}})


def test_recorded_steps_reads_every_step_of_each_group_back(groups, tmp_path):
    logged = recorded_steps(save_cartpole_recording(tmp_path / "cartpole.rrd", groups))
    assert set(logged) == set(groups)
    for name, traces in groups.items():
        expected = list(range(int(traces["lengths"][0])))
        assert set(logged[name]) == {"cart", "pole", "series/value", "series/target", "series/advantage"}
        assert all(steps == expected for steps in logged[name].values()), name


def test_recorded_steps_shows_a_recording_that_lost_a_group_or_steps(groups, tmp_path):
    """Counterfactual: a recording of the 'after' group only, and one of the 'before' episode cut short."""
    only_after = recorded_steps(save_cartpole_recording(tmp_path / "after.rrd", {"after": groups["after"]}))
    assert "before" not in only_after
    before = groups["before"]
    keep = ~((before["episode"] == 0) & (before["step"] == before["lengths"][0] - 1))
    cut = {key: (np.asarray(value)[keep] if np.ndim(value) and len(value) == len(keep) else value)
           for key, value in before.items()}
    logged = recorded_steps(save_cartpole_recording(tmp_path / "cut.rrd", {"before": cut}))
    assert logged["before"]["cart"] != list(range(int(before["lengths"][0])))
