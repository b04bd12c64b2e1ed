"""The Rerun stream of rollouts and training curves: written to a file and read back."""

import numpy as np
import pytest

from rlviz.actor_critic import fit_critic, sample_batch
from rlviz.studies import learning_curves
from rlviz.episodes import Episode
from rlviz.returns import discounted_returns
from rlviz.episodes import ROLLOUT_FIELDS, rollout_columns
from rlviz.walk_forward import walk_forward_mdp

rr = pytest.importorskip("rerun")

from rlviz.streams._recording import read_recording  # noqa: E402
from rlviz.streams.rollouts import rollout_blueprint, save_rollout_recording  # noqa: E402


@pytest.fixture(scope="module")
def rollouts():
    mdp = walk_forward_mdp(5)
    episodes = sample_batch(mdp, np.zeros((7, 2)), n_episodes=6, rng=np.random.default_rng(0))
    values = fit_critic(episodes, 7, critic="bootstrapped", gamma=1.0)
    return mdp, episodes, values


def test_columns_follow_the_definitions(rollouts):
    _, episodes, values = rollouts
    columns = rollout_columns(episodes, values, gamma=0.9)
    offset = 0
    for i, e in enumerate(episodes):
        steps = slice(offset, offset + len(e.states))
        np.testing.assert_array_equal(columns["episode"][steps], i)
        np.testing.assert_array_equal(columns["t"][steps], np.arange(len(e.states)))
        np.testing.assert_array_equal(columns["state"][steps], e.states)
        np.testing.assert_allclose(columns["return"][steps], discounted_returns(e.rewards, gamma=0.9))
        next_values = np.append(values[e.states[1:]], 0.0)
        np.testing.assert_allclose(columns["td_error"][steps], e.rewards + 0.9 * next_values - values[e.states])
        # lambda_ = 1: the advantage is the reward-to-go minus the critic.
        np.testing.assert_allclose(columns["advantage"][steps], columns["return"][steps] - values[e.states],
                                   atol=1e-12)
        offset += len(e.states)
    np.testing.assert_array_equal(columns["step"], np.arange(offset))


def test_lambda_zero_gives_the_td_error_as_advantage(rollouts):
    _, episodes, values = rollouts
    columns = rollout_columns(episodes, values, gamma=1.0, lambda_=0.0)
    np.testing.assert_allclose(columns["advantage"], columns["td_error"])


def test_a_recording_is_written_and_read_back(tmp_path, rollouts):
    mdp, episodes, values = rollouts
    curves = learning_curves(mdp, seeds=[0, 1, 2], gamma=1.0, alpha=5.0, n_episodes=4, n_iterations=3,
                             methods=["REINFORCE", "actor-critic, MC critic"])
    counts = 4 * np.arange(4)
    path = save_rollout_recording(tmp_path / "walk.rrd", {"before": (episodes, values), "after": (episodes, values)},
                                  gamma=1.0, curves=curves, episodes=counts)
    assert path.stat().st_size > 0
    batches = read_recording(path)
    expected = rollout_columns(episodes, values, gamma=1.0)
    for group in ("before", "after"):
        for field in ROLLOUT_FIELDS:
            entity = f"/rollouts/{group}/{field}"
            assert entity in batches, entity
            logged = [b for b in batches[entity] if "step" in b.schema.names]
            steps = np.concatenate([b.column("step").to_numpy() for b in logged])
            scalars = np.concatenate([np.ravel(b.column("Scalars:scalars").to_pylist()) for b in logged])
            order = np.argsort(steps)
            np.testing.assert_array_equal(steps[order], expected["step"])
            np.testing.assert_allclose(scalars[order], expected[field])
    mean = [b for b in batches["/training/REINFORCE/mean"] if "episodes" in b.schema.names]
    logged_mean = np.concatenate([np.ravel(b.column("Scalars:scalars").to_pylist()) for b in mean])
    np.testing.assert_allclose(logged_mean, curves["REINFORCE"].mean(axis=0))
    assert "/training/actor_critic__MC_critic/high" in batches


def test_the_blueprint_has_one_column_per_group():
    groups = ["before", "after", "later"]
    blueprint = rollout_blueprint(groups)
    assert isinstance(blueprint, rr.blueprint.Blueprint)
    rollouts, curves = blueprint.root_container.contents  # the two tabs
    assert isinstance(rollouts, rr.blueprint.Horizontal)
    assert len(rollouts.contents) == len(groups)
    for group, column in zip(groups, rollouts.contents):
        # one column per group, in order: three time series, all of that group's entities
        assert isinstance(column, rr.blueprint.Vertical) and len(column.contents) == 3
        for view in column.contents:
            assert isinstance(view, rr.blueprint.TimeSeriesView)
            assert view.origin == f"/rollouts/{group}" and view.name.startswith(f"{group}: ")
            assert all(str(path).startswith(f"/rollouts/{group}/") for path in view.contents)
    assert curves.origin == "/training"
    assert len(rollout_blueprint(["only"]).root_container.contents[0].contents) == 1


# --- bad input -------------------------------------------------------------------------


def test_a_rollout_with_no_episodes_is_refused():
    with pytest.raises(ValueError, match="episodes must hold at least one episode"):
        rollout_columns([], np.zeros(3), gamma=1.0)


def test_non_finite_rewards_are_refused():
    bad = Episode(np.array([0]), np.array([0]), np.array([np.nan]), True, False, 1)
    with pytest.raises(ValueError, match="rewards must be finite"):
        rollout_columns([bad], np.zeros(2), gamma=1.0)


def test_a_bad_group_name_is_refused(tmp_path, rollouts):
    _, episodes, values = rollouts
    with pytest.raises(ValueError, match="group names"):
        save_rollout_recording(tmp_path / "x.rrd", {"before training": (episodes, values)}, gamma=1.0)


def test_curves_need_their_episode_counts(tmp_path, rollouts):
    _, episodes, values = rollouts
    with pytest.raises(ValueError, match="curves and episodes must be given together"):
        save_rollout_recording(tmp_path / "x.rrd", {"before": (episodes, values)}, gamma=1.0,
                               curves={"REINFORCE": np.zeros((2, 3))})
