"""The learner explorer, driven through its methods and widgets without a browser."""

from __future__ import annotations

from pathlib import Path

import nbformat
import numpy as np
import pytest

from rlviz.apps.explorer import LEARNER_CHOICES, ExplorerApp
from rlviz.clutch import CLUTCH, simulate_engagements
from rlviz.learners import run_experiment
from rlviz.plots.explorer import density_rgba

ROOT = Path(__file__).resolve().parents[1]
SMALL = dict(n_runs=3, n_epochs=60, stride=10, n_grid=31)


def _new_app():
    return ExplorerApp(learners=("pgpe", "carla"), gamma=0.5, **SMALL)


@pytest.fixture(scope="module")
def _shared_app():
    return _new_app()


@pytest.fixture
def app(_shared_app):
    """The explorer at epoch 0, run 0, for the tests that move only the epoch and the run.

    One app serves them all (building one lays out and draws its whole figure, about a second);
    each test gets it back at epoch 0 and run 0, as a new app starts.  Its artists are moved back
    without rendering the figure (a quarter of a second each time): the app drew that state when
    it was built, and each test renders what its own moves show.
    """
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_shared_app.figure.canvas, "draw_idle", lambda *args, **kwargs: None)
        if _shared_app.run != 0:
            _shared_app.set_run(0)
        if _shared_app.epoch != 0:
            _shared_app.set_epoch(0)
    assert (_shared_app.learners, _shared_app.gamma) == (["pgpe", "carla"], 0.5)
    assert (_shared_app.epoch, _shared_app.run, _shared_app.epoch_slider.value, _shared_app.play.value) == (0, 0, 0, 0)
    return _shared_app


@pytest.fixture
def fresh_app():
    """A new explorer, for the tests that change its gamma or its learners."""
    return _new_app()


def _column(app, name):
    return next(column for column in app._columns if column[0] == name)


@pytest.mark.slow
def test_one_column_per_learner_and_a_shared_return_panel(app):
    assert [name for name, _, _ in app._columns] == ["pgpe", "carla"]
    assert len(app.figure.axes) >= 2 * 2 + 1
    labels = [line.get_label() for line in app._returns_panel.ax.get_lines() if not line.get_label().startswith("_")]
    assert labels == [LEARNER_CHOICES["pgpe"][0], LEARNER_CHOICES["carla"][0]]


@pytest.mark.slow
def test_histories_are_run_experiment_with_the_paper_settings(app):
    result = app.experiment("pgpe")
    reference = run_experiment("pgpe", n_runs=3, n_epochs=60, gamma=0.5, seed=0)
    np.testing.assert_array_equal(result.returns, reference.returns)
    np.testing.assert_array_equal(result.snapshot_epochs, np.arange(0, 61, 10))
    assert app.experiment("pgpe") is result  # cached: scrubbing does not recompute


def test_step_advances_the_epoch_and_moves_every_artist(app):
    _, distribution, engagement = _column(app, "pgpe")
    density_before = np.array(distribution.density.get_array())
    sample_before = distribution.sample.get_offsets().copy()
    position_before = engagement.position.get_ydata().copy()
    app.step()
    assert app.epoch == 10
    assert app.status.value == "epoch <b>10</b> of 60"
    assert not np.array_equal(np.array(distribution.density.get_array()), density_before)
    assert not np.array_equal(distribution.sample.get_offsets(), sample_before)
    assert not np.array_equal(engagement.position.get_ydata(), position_before)
    assert app._returns_panel.cursor.get_xdata()[0] == 10


def test_sample_and_centres_are_the_experiments_at_that_epoch(app):
    app.set_epoch(30)
    for name in ("pgpe", "carla"):
        _, distribution, _ = _column(app, name)
        result = app.experiment(name)
        np.testing.assert_allclose(distribution.sample.get_offsets()[0], result.params[30, 0])
        np.testing.assert_allclose(distribution.centers.get_offsets(), result.centers[3])


def test_density_cloud_is_the_shown_runs_joint_density(app):
    app.set_epoch(20)
    _, distribution, _ = _column(app, "carla")
    marginals = app.experiment("carla").densities[2, 0]
    expected = density_rgba(marginals[1][:, None] * marginals[0][None, :])
    np.testing.assert_allclose(np.array(distribution.density.get_array()), expected)


def test_engagement_panel_shows_the_samples_engagement(app):
    app.set_epoch(40)
    _, distribution, engagement = _column(app, "pgpe")
    result = app.experiment("pgpe")
    sample = result.params[40, 0]
    _, _, traces = simulate_engagements(sample, return_traces=True)
    np.testing.assert_allclose(engagement.position.get_ydata(), traces.position[:, 0] / CLUTCH.stroke)
    np.testing.assert_allclose(engagement.current.get_ydata(), traces.current[:, 0])
    t_e = result.engagement_time[40, 0]
    if np.isfinite(t_e):
        assert engagement.engagement.get_xdata()[0] == pytest.approx(t_e)
        assert f"t_e = {t_e:.2f} s" in engagement.text.get_text()
    assert f"R = {result.returns[40, 0]:.3f}" in engagement.text.get_text() or "R = 0" in engagement.text.get_text()


def test_return_panel_dots_sit_on_each_curve(app):
    app.set_epoch(50)
    for label, marker in app._returns_panel.markers.items():
        epochs, values = app._returns_panel.curves[label]
        assert marker.get_xdata()[0] == 50
        assert marker.get_ydata()[0] == pytest.approx(values[50])


def test_step_stops_at_the_last_epoch(app):
    app.step(100)
    assert app.epoch == 60
    app.step()
    assert app.epoch == 60
    # The final distribution draws no sample: the last epoch's sample is shown.
    _, distribution, _ = _column(app, "pgpe")
    np.testing.assert_allclose(distribution.sample.get_offsets()[0], app.experiment("pgpe").params[59, 0])


def test_set_epoch_rounds_down_to_a_recorded_epoch(app):
    app.set_epoch(37)
    assert app.epoch == 30 and app.epoch_slider.value == 30 and app.play.value == 30


@pytest.mark.slow
def test_set_gamma_redraws_the_landscape_and_the_runs(fresh_app):
    app = fresh_app
    top = _column(app, "pgpe")[1].ax
    landscape_before = np.array(top.images[0].get_array())
    app.set_gamma(0.9)
    assert app.gamma == 0.9 and app.gamma_slider.value == 0.9
    top = _column(app, "pgpe")[1].ax
    assert not np.array_equal(np.array(top.images[0].get_array()), landscape_before)
    assert app.experiment("pgpe").gamma == 0.9
    assert "gamma = 0.9" in app.figure.get_suptitle()


@pytest.mark.slow
def test_set_learners_lays_out_every_learner_on_one_timeline(fresh_app):
    app = fresh_app
    app.set_learners(["carla", "pg", "mmpgpe", "pgpe"])
    assert [name for name, _, _ in app._columns] == list(LEARNER_CHOICES)  # menu order
    assert len(app._returns_panel.markers) == 4
    assert all(button.value for button in app.learner_buttons.values())
    app.set_epoch(20)
    assert {marker.get_xdata()[0] for marker in app._returns_panel.markers.values()} == {20}


def test_set_run_shows_another_run(app):
    app.set_epoch(10)
    app.set_run(2)
    _, distribution, _ = _column(app, "pgpe")
    np.testing.assert_allclose(distribution.sample.get_offsets()[0], app.experiment("pgpe").params[10, 2])
    assert "run 2 of 3" in app.figure.get_suptitle()


@pytest.mark.slow
def test_widgets_call_the_methods(fresh_app):
    app = fresh_app
    app.epoch_slider.value = 20
    assert app.epoch == 20
    app.run_slider.value = 1
    assert app.run == 1
    app.gamma_slider.value = 0.3
    assert app.gamma == 0.3
    app.learner_buttons["pg"].value = True
    assert [name for name, _, _ in app._columns] == ["pg", "pgpe", "carla"]


@pytest.mark.slow
def test_switching_off_the_last_learner_keeps_it(fresh_app):
    app = fresh_app
    app.learner_buttons["pgpe"].value = False
    assert [name for name, _, _ in app._columns] == ["carla"]
    app.learner_buttons["carla"].value = False
    assert app.learner_buttons["carla"].value is True
    assert [name for name, _, _ in app._columns] == ["carla"]


def test_play_moves_the_epoch_slider_in_the_browser(app):
    assert (app.play.min, app.play.max, app.play.step) == (0, 60, 10)
    link = app._play_link
    assert (link.source[0], link.source[1]) == (app.play, "value")
    assert (link.target[0], link.target[1]) == (app.epoch_slider, "value")
    assert "rlviz-explorer" in app.widget._dom_classes and "rlviz-play" in app.play._dom_classes


def test_explorer_notebook_builds_the_app():
    notebook = nbformat.read(ROOT / "apps" / "explorer.ipynb", as_version=4)
    nbformat.validate(notebook)
    code = "\n".join(cell.source for cell in notebook.cells if cell.cell_type == "code")
    assert "%matplotlib widget" in code and "ExplorerApp(" in code
    assert all(not cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code")


# --- bad input ------------------------------------------------------------------------

def test_unknown_learner_is_refused():
    with pytest.raises(ValueError, match="learners must be taken from"):
        ExplorerApp(learners=("sgd",), **SMALL)


def test_no_learner_is_refused():
    with pytest.raises(ValueError, match="at least one learner"):
        ExplorerApp(learners=(), **SMALL)


def test_gamma_off_the_slider_is_refused():
    with pytest.raises(ValueError, match="gamma must be one of"):
        ExplorerApp(gamma=0.55, **SMALL)


def test_gamma_outside_zero_one_is_refused():
    with pytest.raises(ValueError, match="gamma"):
        ExplorerApp(gamma=1.5, **SMALL)


def test_run_beyond_n_runs_is_refused():
    with pytest.raises(ValueError, match="run must be in"):
        ExplorerApp(run=3, **SMALL)


def test_n_epochs_not_a_multiple_of_stride_is_refused():
    with pytest.raises(ValueError, match="multiple of stride"):
        ExplorerApp(n_runs=2, n_epochs=55, stride=10)


def test_epoch_beyond_the_last_is_refused(app):
    with pytest.raises(ValueError, match="epoch must be in"):
        app.set_epoch(61)


def test_negative_epoch_is_refused(app):
    with pytest.raises(ValueError, match="epoch"):
        app.set_epoch(-10)


def test_density_rgba_refuses_negative_density():
    with pytest.raises(ValueError, match="joint_density must be >= 0"):
        density_rgba([[0.0, -1.0], [0.0, 0.0]])


# --- the explorer as an animation for lessons and the static site ----------------------

@pytest.mark.slow
def test_learner_animation_has_one_frame_per_recorded_epoch():
    import re

    from rlviz.apps.explorer import learner_animation
    from rlviz.plots.animation import count_animations

    animation = learner_animation(("pgpe",), n_runs=2, n_epochs=40, stride=10, n_grid=21)
    assert count_animations(animation.html) == [5]
    frames = re.findall(r'\] = "data:image/jpeg;base64,([^"]+)"', animation.html)
    assert len(frames) == 5 and len(set(frames)) == 5  # the distribution moves between frames
    assert "PGPE" in animation.html


def test_learner_animation_refuses_an_unknown_learner():
    from rlviz.apps.explorer import learner_animation

    with pytest.raises(ValueError, match="learners must be taken from"):
        learner_animation(("sgd",), n_runs=2, n_epochs=20, stride=10)


def test_make_explorer_listens_on_localhost_with_a_token_by_default():
    import re

    makefile = (ROOT / "Makefile").read_text()
    assert re.search(r"^EXPLORER_IP \?= 127\.0\.0\.1$", makefile, re.M)
    recipe = re.search(r"^explorer:.*\n\t(.*)$", makefile, re.M).group(1)
    assert "apps/explorer.ipynb" in recipe
    assert "--Voila.ip=$(EXPLORER_IP)" in recipe and "--token" in recipe
