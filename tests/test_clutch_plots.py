"""Plot builders and widgets of the clutch: artists that exist, and move when asked."""

import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rlviz import CLUTCH, reward_landscape, simulate_engagements  # noqa: E402
from rlviz.apps._canvas import canvas_widget  # noqa: E402
from rlviz.apps.clutch import EngagementExplorer, LandscapeExplorer  # noqa: E402
from rlviz.plots.clutch import (  # noqa: E402
    draw_engagement_traces,
    draw_reward_landscape,
    draw_reward_shape,
    engagement_caption,
    update_engagement_traces,
    update_reward_landscape,
)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_traces_show_four_quantities_and_mark_the_engagement():
    t_e, v, traces = simulate_engagements([0.5, 0.5, 0.5, 0.5], return_traces=True)
    art = draw_engagement_traces(traces, t_e, v, gamma=0.5)
    assert len(art.axes) == 4
    assert set(art.lines) == {"current", "pressure", "position", "velocity"}
    np.testing.assert_allclose(art.lines["pressure"].get_ydata(), traces.pressure[:, 0] * 1e-5)
    for marker in art.markers:
        assert marker.get_xdata()[0] == pytest.approx(t_e[0])
    assert art.touch.get_xdata()[0] == pytest.approx(t_e[0])
    assert art.touch.get_ydata()[0] == pytest.approx(CLUTCH.stroke * 1e3)
    assert "t_e = 1.189 s" in art.caption.get_text() and "R = 0.227" in art.caption.get_text()
    assert [ax.get_ylabel().split("\n")[1] for ax in art.axes] == ["(fraction of max)", "(bar)", "(mm)", "(mm/s)"]


def test_traces_update_to_an_engagement_that_never_happens():
    t_e, v, traces = simulate_engagements([0.5, 0.5, 0.5, 0.5], return_traces=True)
    art = draw_engagement_traces(traces, t_e, v)
    t_e, v, traces = simulate_engagements([0.0, 0.0], return_traces=True)
    update_engagement_traces(art, traces, t_e, v)
    assert np.isnan(art.markers[0].get_xdata()[0])
    assert len(art.touch.get_xdata()) == 0
    assert "never engages" in art.caption.get_text()
    np.testing.assert_array_equal(art.lines["position"].get_ydata(), 0.0)


def test_caption_states_reward_and_return():
    text = engagement_caption(1.0, 1e-3, gamma=0.5)
    assert "r = 0.500" in text and "R = 0.250" in text


def test_reward_shape_goes_from_one_through_half_at_c_towards_zero():
    ax, line = draw_reward_shape(c=1e-3)
    v_mm, r = line.get_xdata(), line.get_ydata()
    assert r[0] == 1.0
    assert np.interp(1.0, v_mm, r) == pytest.approx(0.5, abs=1e-3)
    assert r[-1] < 0.1 and np.all(np.diff(r) < 0)
    assert "mm/s" in ax.get_xlabel()


def test_landscape_heatmap_marks_the_no_engagement_region_and_the_optimum():
    land = reward_landscape(gamma=0.5, n_grid=41)
    fig, ax = plt.subplots()
    art = draw_reward_landscape(land, ax=ax)
    assert art.ax is ax
    shown = art.image.get_array()
    assert shown.mask.sum() == (~land.engaged).sum()  # R hidden where it never engages
    grey = art.no_engagement.get_array()
    assert (~grey.mask).sum() == (~land.engaged).sum()  # ... and covered grey there
    a, d, _ = land.best
    assert art.optimum.get_xdata()[0] == a and art.optimum.get_ydata()[0] == d
    assert ax.get_xlim() == (0.0, 1.0) and ax.get_ylim() == (0.0, 1.0)
    assert any(t.get_text() == "never engages" for t in ax.get_legend().get_texts())


def test_landscape_update_moves_colours_and_optimum_with_gamma():
    art = draw_reward_landscape(reward_landscape(gamma=0.3, n_grid=41))
    before = art.image.get_array().copy()
    late = reward_landscape(gamma=0.9, n_grid=41)
    update_reward_landscape(art, late)
    assert not np.allclose(before, art.image.get_array())
    assert art.optimum.get_xdata()[0] == late.best[0]
    assert "gamma = 0.9" in art.title.get_text()


def test_others_can_overlay_samples_on_the_landscape_axes():
    art = draw_reward_landscape(reward_landscape(n_grid=41), colorbar=False)
    (pts,) = art.ax.plot([0.9, 0.5], [0.05, 0.5], "w.")
    assert pts.axes is art.ax


def test_explorer_sliders_drive_the_engagement():
    app = EngagementExplorer()
    first = app.update(a=0.5)
    assert first["t_e"] == pytest.approx(1.189, abs=1e-3)
    ydata_before = app.artists.lines["position"].get_ydata().copy()
    hard = app.update(a=1.0)
    assert hard["t_e"] < first["t_e"] and hard["v"] > first["v"]
    assert not np.array_equal(ydata_before, app.artists.lines["position"].get_ydata())
    assert app.sliders["a"].value == 1.0
    assert "engaged" in app.readout.value


@pytest.mark.slow
def test_explorer_two_parameter_mode_and_gamma():
    app = EngagementExplorer()
    out = app.update(two_parameters=True, a=0.9, d=0.1)
    assert out["params"].shape == (2,) and app.sliders["b"].disabled
    out_late = app.update(gamma=0.9)
    assert out_late["t_e"] == out["t_e"] and out_late["R"] > out["R"]


def test_explorer_slider_callback_runs_update():
    app = EngagementExplorer()
    app.sliders["d"].value = 0.9  # as a learner would, through the widget
    assert app.params["d"] == 0.9
    assert app._last["t_e"] < 1.189


def test_explorer_figure_saves_with_its_traces(tmp_path):
    app = EngagementExplorer()
    app.update(a=0.7)
    app.fig.savefig(tmp_path / "f.png")
    assert not app.artists.lines["pressure"].get_animated()  # blitting leaves the artists drawable



class _Browser:
    """What ipympl's front end does with the frames a web canvas sends, dropping some.

    A full frame replaces the picture; a difference frame (unchanged pixels
    transparent) is painted over it.  The front end keeps one pending image
    per figure, so of frames that arrive faster than it decodes them only the
    last is painted: ``drop=True`` models such a burst.
    """

    def __init__(self, canvas):
        from PIL import Image

        self.frames = []
        self.picture = None
        canvas.send_binary = lambda data: self.frames.append(
            (canvas._current_image_mode, np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))))

    def paint(self, *, drop=False):
        frames = self.frames[-1:] if drop else self.frames
        for mode, image in frames:
            if mode == "full" or self.picture is None:
                self.picture = image.copy()
            else:
                opaque = image[..., 3] > 0
                self.picture[opaque] = image[opaque]
        self.frames.clear()


def _web_canvas(fig):
    backend = pytest.importorskip("ipympl.backend_nbagg")
    canvas = backend.Canvas(fig)
    backend.FigureManager(canvas, 0)
    return canvas


def _kernel_picture(canvas):
    return np.asarray(canvas.get_renderer().buffer_rgba())


def test_app_canvas_survives_dropped_frames():
    # Dropped difference frames left stale pixels for good (a full redraw sends
    # only what changed since the kernel's last frame); whole frames cannot.
    fig = plt.figure(figsize=(3, 2), dpi=50)
    canvas = _web_canvas(fig)
    assert canvas_widget(fig) is canvas
    (line,) = fig.add_subplot().plot([0, 1], [0, 1], lw=3)
    browser = _Browser(canvas)
    canvas.draw()
    browser.paint()
    for y_end in (0.5, 0.0):  # two quick updates; the browser paints only the second
        line.set_ydata([0, y_end])
        canvas.draw()
    browser.paint(drop=True)
    canvas.draw()  # a full redraw of the same state
    browser.paint()
    np.testing.assert_array_equal(browser.picture, _kernel_picture(canvas))


@pytest.mark.slow
def test_explorer_update_sends_one_finished_frame():
    # Capturing the blit background must not send the empty background as a frame
    # of its own: a browser that drops it must still end with the finished picture.
    app = EngagementExplorer()
    app.fig.set_dpi(40)
    canvas = _web_canvas(app.fig)
    canvas_widget(app.fig)
    browser = _Browser(canvas)
    canvas.draw()
    browser.paint()
    app.update(a=0.8)  # the first update captures the background
    assert len(browser.frames) == 1
    browser.paint(drop=True)
    np.testing.assert_array_equal(browser.picture, _kernel_picture(canvas))
    app.update(a=0.6)
    browser.paint(drop=True)
    canvas.draw()  # the blitted picture is what a full draw gives
    reference = _kernel_picture(canvas).copy()
    np.testing.assert_array_equal(browser.picture, reference)


def test_explorer_after_a_slider_move_at_the_lessons_resolution_is_a_full_draw():
    # The lesson shows the explorer at its own size and resolution (750 x 630 pixels):
    # the frame a drag leaves is, pixel for pixel, what a full draw of that state gives.
    app = EngagementExplorer()
    app.sliders["a"].value = 0.8  # through the slider's callback, as a drag
    app.sliders["d"].value = 0.3
    blitted = np.asarray(app.fig.canvas.get_renderer().buffer_rgba()).copy()
    assert blitted.shape[:2] == (630, 750)
    app.fig.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(app.fig.canvas.get_renderer().buffer_rgba()))
    app.close()

@pytest.mark.slow
def test_landscape_explorer_follows_the_optimum():
    app = LandscapeExplorer(gamma=0.5, n_grid=41)
    early, late = app.update(gamma=0.2), app.update(gamma=0.95)
    assert late["t_e"] >= early["t_e"] and late["v"] <= early["v"]
    assert app.gamma_line.get_xdata()[0] == 0.95 and app.slider.value == 0.95


def test_explorer_rejects_bad_parameters():
    with pytest.raises(ValueError, match=r"params must lie in \[0, 1\]"):
        EngagementExplorer((0.5, 0.5, 2.0, 0.5))
