"""The learners' plots, the Play/Step app and the Rerun stream of training runs."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import rlviz  # noqa: E402
from rlviz.apps.learners import LearnerPlayer  # noqa: E402
from rlviz.plots import learner_distributions  # noqa: E402
from rlviz.plots.exploration import draw_exploration_signals  # noqa: E402
from rlviz.plots.landscape_picture import landscape_background  # noqa: E402
from rlviz.plots.learner_distributions import (  # noqa: E402
    draw_distribution_on_landscape,
    draw_distribution_slice,
    epoch_caption,
    update_distribution_on_landscape,
    update_distribution_slice,
)
from rlviz.plots.learning_curves import draw_return_curve, trailing_mean, update_return_curve  # noqa: E402


@pytest.fixture(scope="module")
def history():
    return rlviz.run_experiment("pgpe", n_runs=2, n_epochs=40, snapshot_epochs=range(41), seed=0)


@pytest.fixture(scope="module")
def landscape():
    return rlviz.reward_landscape(gamma=0.5, n_grid=41)


def test_slice_shows_the_densities_before_and_after(history):
    artists = draw_distribution_slice(history, 5, param=1)
    assert np.array_equal(artists.before.get_ydata(), history.densities[5, 0, 1])
    assert np.array_equal(artists.after.get_ydata(), history.densities[6, 0, 1])
    assert artists.action.get_xdata()[0] == history.params[5, 0, 1]
    update_distribution_slice(artists, history, 9, param=1)
    assert np.array_equal(artists.after.get_ydata(), history.densities[10, 0, 1])
    assert artists.title.get_text().startswith("epoch 9:")
    plt.close("all")


def test_joint_overlay_follows_the_epoch(history, landscape):
    from rlviz.plots.clutch import draw_reward_landscape

    ax = draw_reward_landscape(landscape, colorbar=False).ax
    artists = draw_distribution_on_landscape(history, 3, ax=ax)
    first = artists.density.get_array().copy()
    update_distribution_on_landscape(artists, history, 30)
    assert not np.array_equal(first, artists.density.get_array())
    assert tuple(artists.sample.get_xydata()[0]) == tuple(history.params[30, 0])
    assert len(artists.trail.get_xdata()) == 30
    plt.close("all")


def test_epoch_without_snapshots_raises():
    sparse = rlviz.run_experiment("pg", n_runs=1, n_epochs=10, snapshot_epochs=[0, 10])
    with pytest.raises(ValueError, match="needs snapshots at epochs 3 and 4"):
        draw_distribution_slice(sparse, 3)


def test_return_curve_marker_moves(history):
    artists = draw_return_curve(history.returns, epoch=3)
    update_return_curve(artists, 17)
    assert artists.marker.get_xdata()[0] == 17
    plt.close("all")


def test_player_update_and_step_move_the_artists(history, landscape):
    player = LearnerPlayer(history, landscape)
    assert player.n_shown == 40
    before = player.slice.after.get_ydata().copy()
    player.update(epoch=12)
    assert player.slider.value == 12
    assert not np.array_equal(before, player.slice.after.get_ydata())
    player.step()
    assert player.epoch == 13 and player.slider.value == 13
    player.slider.value = 20  # a reader dragging the slider
    assert player.epoch == 20
    assert player.caption.value == epoch_caption(history, 20)
    with pytest.raises(ValueError, match="epoch must be in"):
        player.update(epoch=40)
    plt.close("all")


@pytest.mark.slow
def test_play_ticks_advance_wrap_or_stop(history, landscape):
    player = LearnerPlayer(history, landscape)
    assert player.play.step == 0  # the browser's Play never moves the epoch itself
    player.update(epoch=38)
    assert player.play.value == 38
    assert player.play_step() and player.epoch == 39 and player.slider.value == 39
    player.play.playing = True  # no event loop here: nothing starts, the flag stays
    player.play.repeat = True
    assert player.play_step() and player.epoch == 0
    player.update(epoch=39)
    player.play.repeat = False
    assert not player.play_step()
    assert player.epoch == 39 and player.play.playing is False
    player.play.value = 0  # the Stop button sends the Play back to its minimum
    assert player.epoch == 0 and player.slider.value == 0
    plt.close("all")


@pytest.mark.slow
def test_play_runs_on_the_kernels_event_loop(history, landscape):
    import asyncio

    player = LearnerPlayer(history, landscape, interval_ms=1)

    async def play_for_a_moment():
        player.play.playing = True
        # the kernel's timer advances the epochs by itself; wait for a few (however busy the machine)
        for _ in range(3000):
            if player.epoch > 5:
                break
            await asyncio.sleep(0.01)
        player.play.playing = False
        await asyncio.sleep(0.05)

    asyncio.run(play_for_a_moment())
    assert player.epoch > 5
    assert player._play_task.done()
    plt.close("all")


def test_play_interval_must_be_positive(history):
    with pytest.raises(ValueError, match="interval_ms"):
        LearnerPlayer(history, interval_ms=0)
    plt.close("all")


def test_player_needs_consecutive_snapshots():
    sparse = rlviz.run_experiment("pg", n_runs=1, n_epochs=10, snapshot_epochs=[0, 10])
    with pytest.raises(ValueError, match="snapshots at epochs 0, 1, 2"):
        LearnerPlayer(sparse)


def test_training_recording_holds_every_learner(tmp_path):
    from rlviz.streams._recording import read_recording
    from rlviz.streams.training import save_training_recording

    results = {name: rlviz.run_experiment(name, n_runs=2, n_epochs=20, snapshot_epochs=[0, 10, 20])
               for name in ("pg", "pgpe", "carla")}
    path = save_training_recording(tmp_path / "training.rrd", results)
    entities = read_recording(path)
    for name in results:
        for suffix in ("return", "engagement_time_s", "velocity_mm_per_s", "params/a", "params/d",
                       "density/a", "density/d"):
            assert f"/{name}/{suffix}" in entities, (name, suffix)


def test_training_recording_rejects_bad_results(tmp_path):
    from rlviz.streams.training import save_training_recording

    with pytest.raises(TypeError, match="results must be a non-empty dict"):
        save_training_recording(tmp_path / "x.rrd", {})
    with pytest.raises(TypeError, match="must be an ExperimentResult"):
        save_training_recording(tmp_path / "x.rrd", {"pg": object()})


def test_spreading_rate_slider_switches_runs():
    from rlviz.apps.learners import SpreadingRateExplorer

    explorer = SpreadingRateExplorer((0.02, 0.2), n_epochs=30, n_runs=2, index=0)
    narrow = explorer.line_a.get_ydata().copy()
    explorer.slider.value = 1
    assert set(explorer.results) == {0, 1}
    assert not np.array_equal(narrow, explorer.line_a.get_ydata())
    assert "lambda = 0.2" in explorer.title.get_text()
    assert np.array_equal(explorer.line_a.get_ydata(), explorer.results[1].densities[-1, 0, 0])
    with pytest.raises(ValueError, match="lambdas must be > 0"):
        SpreadingRateExplorer((0.0,))
    with pytest.raises(ValueError, match=r"index must be in \[0, 1\]; got 2"):
        SpreadingRateExplorer((0.02, 0.2), index=2)
    plt.close("all")


def test_parameter_exploration_gives_smoother_signals_than_action_noise():
    from rlviz.learners import action_noise_signals, parameter_noise_signals, signal_roughness

    t = np.linspace(0, 1.5, 301)
    rng = np.random.default_rng(0)
    noisy = action_noise_signals([0.6, 0.4], t, sigma=0.05, rng=rng, n_draws=20)
    smooth = parameter_noise_signals([0.6, 0.4], t, sigma=0.05, rng=rng, n_draws=20)
    assert noisy.shape == smooth.shape == (301, 20)
    assert ((noisy >= 0.1) & (noisy <= 1)).all() and ((smooth >= 0.1) & (smooth <= 1)).all()
    # The parametric signal only jumps once (end of the pulse); the noisy one jumps every step.
    assert signal_roughness(smooth).max() < 0.2 * signal_roughness(noisy).min()


def test_exploration_signals_are_their_formulas():
    """u(t; theta) + sigma xi_t, clipped to [0.1, 1]; and u(t; clip(mu + sigma z)), one z per signal."""
    from rlviz import clutch_signal
    from rlviz.learners import action_noise_signals, parameter_noise_signals

    t = np.linspace(0, 1.5, 151)
    noisy = action_noise_signals([0.6, 0.4], t, sigma=0.05, rng=np.random.default_rng(3), n_draws=4)
    xi = np.random.default_rng(3).standard_normal((t.size, 4))
    assert np.array_equal(noisy, np.clip(clutch_signal([0.6, 0.4], t)[:, None] + 0.05 * xi, 0.1, 1.0))
    smooth = parameter_noise_signals([0.6, 0.98], t, sigma=0.05, rng=np.random.default_rng(4), n_draws=4)
    theta = np.clip([0.6, 0.98] + 0.05 * np.random.default_rng(4).standard_normal((4, 2)), 0, 1)
    assert np.array_equal(smooth, np.column_stack([clutch_signal(row, t) for row in theta]))


def test_exploration_bad_input():
    from rlviz.learners import action_noise_signals, signal_roughness

    with pytest.raises(ValueError, match="sigma must be > 0"):
        action_noise_signals([0.5, 0.5], [0.0, 0.1], sigma=0.0, rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        action_noise_signals([0.5, 0.5], [0.0, 0.1], sigma=0.1, rng=0)
    with pytest.raises(ValueError, match="at least 2 time steps"):
        signal_roughness(np.zeros((1, 3)))


def test_symmetric_pair_is_drawn_through_the_mean(history, landscape):
    ax = plt.subplots()[1]
    artists = draw_distribution_on_landscape(history, 6, ax=ax, pairs=True)
    plus, minus = history.params[6, 0], history.params[7, 0]
    assert np.allclose(artists.partner.get_xydata()[0], minus)
    mean = history.states[6]["mean"][0]
    assert ((plus > 0) & (plus < 1) & (minus > 0) & (minus < 1)).all(), "this pair was not clipped"
    assert np.allclose((plus + minus) / 2, mean)
    update_distribution_on_landscape(artists, history, 7)
    assert np.allclose(artists.partner.get_xydata()[0], plus)
    plt.close("all")


def test_exploration_signals_plot():
    from rlviz.learners import action_noise_signals, parameter_noise_signals

    t = np.linspace(0, 1, 101)
    rng = np.random.default_rng(1)
    axes = draw_exploration_signals(t, action_noise_signals([0.5, 0.5], t, sigma=0.05, rng=rng, n_draws=4),
                                    parameter_noise_signals([0.5, 0.5], t, sigma=0.05, rng=rng, n_draws=4))
    assert len(axes[0].lines) == 3 and len(axes[1].lines) == 3
    plt.close("all")


@pytest.mark.slow
def test_player_frames_are_blitted_and_change_the_pixels(history, landscape):
    player = LearnerPlayer(history, landscape, pairs=True)
    player.fig.canvas.draw()
    before = np.asarray(player.fig.canvas.buffer_rgba()).copy()
    player.update(epoch=8)  # the first update keeps the background
    assert player._blitter.background is not None
    after = np.asarray(player.fig.canvas.buffer_rgba()).copy()
    assert (before != after).any()
    # The blitted frame equals a full draw of the same epoch.
    player.fig.canvas.draw()
    assert np.array_equal(after, np.asarray(player.fig.canvas.buffer_rgba()))
    plt.close("all")


def test_blended_frame_is_the_overlay_blended_pixel_by_pixel(history, landscape):
    background = landscape_background(landscape, size_px=60)
    artists = draw_distribution_on_landscape(history, 11, ax=plt.subplots()[1], background=background,
                                             color="tab:green")
    frame = artists.density.get_array()
    assert frame.dtype == np.uint8 and frame.shape == (60, 60, 4)
    # The reference: the joint density's overlay (_overlay_rgba), read at each pixel's
    # nearest grid point, blended over the picture with its own alpha.
    marginals = history.densities[12, 0]
    overlay = learner_distributions._overlay_rgba(marginals[1][:, None] * marginals[0][None, :], "tab:green")
    centres = (np.arange(60) + 0.5) / 60
    nearest = np.clip(np.searchsorted(history.snapshot_grid, centres), 0, history.snapshot_grid.size - 1)
    pixel = overlay[nearest[:, None], nearest[None, :]]
    alpha = pixel[..., 3:]
    picture = background[::-1, :, :3].astype(float)
    expected = picture * (1 - alpha) + 255 * pixel[..., :3] * alpha
    assert np.abs(frame[..., :3] - expected).max() <= 1.0
    assert (frame[..., 3] == 255).all()
    plt.close("all")


def test_trailing_mean_is_the_mean_of_the_last_window_epochs():
    returns = np.random.default_rng(0).random((30, 3))
    trailing = trailing_mean(returns, 7)
    for t in range(30):
        assert np.allclose(trailing[t], returns[max(0, t - 6):t + 1].mean(axis=0))
    assert np.allclose(trailing_mean(returns, 1), returns)


@pytest.mark.parametrize("window", [0, -3])
def test_trailing_window_below_one_raises(window):
    with pytest.raises(ValueError, match="window must be an integer >= 1"):
        draw_return_curve(np.zeros((5, 2)), window=window)


def test_return_curve_rejects_non_finite_returns():
    with pytest.raises(ValueError, match="returns must be finite"):
        draw_return_curve(np.array([[0.1], [np.nan]]))


def test_player_slice_has_a_fixed_title_and_the_caption_moves(history, landscape):
    player = LearnerPlayer(history, landscape, dpi=72)
    assert player.fig.dpi == 72
    assert player.slice.title is None  # the caption is a widget: changing it redraws nothing
    title = player.slice.ax.get_title()
    player.update(epoch=5)
    assert player.slice.ax.get_title() == title
    assert player.caption.value.startswith("epoch 5: draw (")
    with pytest.raises(ValueError, match="dpi must be > 0"):
        LearnerPlayer(history, dpi=0)
    with pytest.raises(ValueError, match=r"param must be in \[0, 1\]; got 2"):
        LearnerPlayer(history, param=2)
    plt.close("all")


def test_training_blueprint_names_the_density_views_by_each_learners_title():
    from rlviz.learners import CARLA
    from rlviz.streams.training import training_blueprint

    def view_names(container):
        names = [container.name] if isinstance(getattr(container, "name", None), str) else []
        for child in getattr(container, "contents", None) or []:
            names += view_names(child)
        return names

    blueprint = training_blueprint(["pg", "automata"], titles={"automata": CARLA.title})
    names = view_names(blueprint.root_container)
    assert CARLA.title in names and "pg" in names  # the learners' tabs
    assert names.count("density of d over [0, 1]") == 2 and names.count("density of a over [0, 1]") == 2
