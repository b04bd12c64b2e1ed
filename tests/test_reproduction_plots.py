"""Figures and widgets of the reproduction: they draw what the statistics say."""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rlviz.clutch import reward_landscape
from rlviz.plots.reproduction import (draw_tradeoff, plot_box_statistics, plot_boxplots, plot_final_parameters,
                                      plot_four_params, plot_return_comparison, update_tradeoff)
from rlviz.reproduction.analysis import box_statistics, quartiles_over_runs, running_mean
from rlviz.reproduction.gamma_sweep import load_tradeoff
from rlviz.reproduction.summary import read_summary

DATA = Path(__file__).resolve().parents[1] / "lessons" / "data"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _history(seed=0, n_epochs=250, n_runs=5):
    rng = np.random.default_rng(seed)
    t_e = np.where(rng.random((n_epochs, n_runs)) < 0.1, np.inf, 0.6 + rng.random((n_epochs, n_runs)))
    velocity = np.where(np.isfinite(t_e), rng.random((n_epochs, n_runs)) * 1e-3, 0.0)
    return t_e, velocity, rng.random((n_epochs, n_runs))


def _box_low(box):  # a box drawn by Axes.bxp is a PathPatch from Q1 to Q3, in data coordinates
    return box.get_path().vertices[:, 1].min()


def _box_high(box):
    return box.get_path().vertices[:, 1].max()


def test_box_plots_draw_one_box_per_bin_at_the_statistics():
    t_e, v, r = _history()
    fig = plot_boxplots(t_e, v, r, bin_size=100)
    axes = fig.axes
    assert len(axes) == 3
    expected = [box_statistics(v * 1e3, bin_size=100, mask=np.isfinite(t_e)),
                box_statistics(t_e, bin_size=100, mask=np.isfinite(t_e)), box_statistics(r, bin_size=100)]
    for ax, stats in zip(axes, expected):
        boxes = ax.patches
        assert len(boxes) == 3  # 250 epochs: bins of 100, 100, 50
        np.testing.assert_allclose([_box_low(b) for b in boxes], stats.q1)
        np.testing.assert_allclose([_box_high(b) for b in boxes], stats.q3)
    assert "never engaged" in " ".join(t.get_text() for t in axes[1].texts)
    assert [t.get_text() for t in axes[2].get_xticklabels()][-1] == "250"


def test_box_statistics_draw_on_given_axes():
    _, _, r = _history()
    stats = box_statistics(r, bin_size=50)
    fig, axes = plt.subplots(3, 1)
    assert plot_box_statistics(stats, stats, stats, axes=axes) is fig
    assert len(axes[0].patches) == stats.n_bins


def test_final_parameters_are_drawn_where_the_runs_end():
    land = reward_landscape(gamma=0.5, n_grid=41)
    final = np.array([[0.86, 0.18], [0.87, 0.17], [0.9, 0.1]])
    fig = plot_final_parameters(final, land, title="PGPE", limits=((0.5, 1.0), (0.0, 0.5)))
    ax = fig.axes[0]
    points = [c for c in ax.collections if c.get_label().startswith("final (a, d)")]
    assert len(points) == 1
    np.testing.assert_allclose(points[0].get_offsets(), final)
    assert ax.get_xlim() == (0.5, 1.0) and ax.get_title() == "PGPE"
    assert "never engages" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_final_parameters_need_two_columns():
    with pytest.raises(ValueError, match="n_runs, 2"):
        plot_final_parameters(np.zeros((3, 4)), reward_landscape(n_grid=11))


def test_the_comparison_draws_each_learners_median():
    curves = {"pgpe": _history(1)[2], "carla": _history(2)[2]}
    fig = plot_return_comparison(curves, window=20, target=0.5)
    lines = {line.get_label(): line for line in fig.axes[0].get_lines()}
    _, median, _ = quartiles_over_runs(running_mean(curves["pgpe"], window=20))
    np.testing.assert_allclose(lines["pgpe"].get_ydata(), median)
    assert "target R = 0.500" in lines


def test_the_tradeoff_marker_follows_the_selected_gamma():
    artists = draw_tradeoff([0.2, 0.5, 0.8], [0.55, 0.65, 0.8], [4e-4, 1.5e-4, 7e-5], selected=0)
    assert artists.marker.get_data()[0][0] == pytest.approx(0.4)
    update_tradeoff(artists, 2)
    x, y = artists.marker.get_data()
    assert (x[0], y[0]) == (pytest.approx(0.07), 0.8)
    assert "γ = 0.8" in artists.label.get_text()
    assert "selected γ" in [t.get_text() for t in artists.ax.get_legend().get_texts()]


def test_the_tradeoff_legend_names_no_ring_when_none_is_drawn():
    artists = draw_tradeoff([0.2, 0.5, 0.8], [0.55, 0.65, 0.8], [4e-4, 1.5e-4, 7e-5])
    assert "selected γ" not in [t.get_text() for t in artists.ax.get_legend().get_texts()]


def test_the_tradeoff_marker_rejects_an_index_out_of_range():
    artists = draw_tradeoff([0.2, 0.5], [0.55, 0.65], [4e-4, 1.5e-4])
    with pytest.raises(ValueError, match="index"):
        update_tradeoff(artists, 2)


def test_the_tradeoff_rejects_arrays_of_different_lengths():
    with pytest.raises(ValueError, match="one length"):
        draw_tradeoff([0.2, 0.5], [0.55], [4e-4, 1.5e-4])


def test_four_params_draws_both_continuations_and_their_signals():
    t = np.linspace(0, 3, 31)
    fig = plot_four_params({"two": _history(3)[2], "four": _history(4)[2]},
                           {"two": (t, np.ones_like(t)), "four": (t, np.zeros_like(t))}, window=10)
    assert [line.get_label() for line in fig.axes[0].get_lines()] == ["two", "four"]
    assert len(fig.axes[1].get_lines()) == 2


@pytest.mark.slow
def test_the_box_plot_explorer_switches_learner():
    from rlviz.apps.reproduction import BoxPlotExplorer

    summary = read_summary(DATA / "reproduction_summary.npz")
    app = BoxPlotExplorer(summary, label="pgpe")
    first = [_box_high(b) - _box_low(b) for b in app.axes[2].patches]
    app.update(label="carla")
    assert app.label == "carla" and app.menu.options
    returns_boxes = summary.boxes["carla"][2]
    np.testing.assert_allclose([_box_low(b) for b in app.axes[2].patches], returns_boxes.q1)
    assert [_box_high(b) - _box_low(b) for b in app.axes[2].patches] != first
    with pytest.raises(ValueError, match="label"):
        app.update(label="sgd")


def test_the_factorial_explorer_draws_the_ticked_row():
    from rlviz.apps.reproduction import FactorialExplorer
    from rlviz.learners.ablation import factorial_rows

    _, members = factorial_rows()
    ingredients = ["a", "b", "c", "d"]
    rows = {f"row {j}": {"curve": np.full(20, j / 16), "epochs": 10.0 * j, "epochs_ci": (5.0 * j, 20.0 * j),
                         "final": j / 16} for j in range(16)}
    app = FactorialExplorer(rows, members, ingredients, target=0.5, block=10)
    np.testing.assert_allclose(app.line.get_ydata(), 0.0)                  # nothing ticked: PG's row
    app.boxes[0].value = True
    app.boxes[2].value = True                                               # a and c: row 1 + 4 = 5
    assert app.held == (True, False, True, False)
    np.testing.assert_allclose(app.line.get_ydata(), 5 / 16)
    assert app.ax.get_title().startswith("row 5:")
    with pytest.raises(ValueError, match="held"):
        app.update(held=(True,))
    with pytest.raises(ValueError, match="members"):
        FactorialExplorer(rows, members[:8], ingredients, target=0.5)


@pytest.mark.slow
def test_the_gamma_app_moves_the_point_and_the_engagement():
    from rlviz.apps.reproduction import GammaTradeoffApp

    curve, _ = load_tradeoff(DATA / "gamma_sweep.npz")
    app = GammaTradeoffApp(curve)
    assert curve.gammas[app.index] == 0.5
    before = app.traces.lines["velocity"].get_ydata().copy()
    caption_before = app.traces.caption.get_text()
    last = len(curve.gammas) - 1
    app.slider.value = last  # as the user moves it
    assert app.index == last
    x, y = app.tradeoff.marker.get_data()
    assert (x[0], y[0]) == (pytest.approx(curve.velocity[last] * 1e3), curve.engagement_time[last])
    assert not np.array_equal(app.traces.lines["velocity"].get_ydata(), before)
    caption = app.traces.caption.get_text()
    assert caption != caption_before and f"{curve.gammas[last]:g}" in caption
    with pytest.raises(ValueError, match="index"):
        app.update(index=len(curve.gammas))
    assert app.index == last  # a rejected move leaves the app as it was
