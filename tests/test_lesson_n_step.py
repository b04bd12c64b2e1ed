"""Lesson 03 (n-step returns): the plot builders and the widget callbacks, called directly.

nbval runs the notebook but cannot see inside widget callbacks, so the app's
``update`` and its slider wiring are exercised here, on the same kind of data the
lesson uses (a random-walk episode and a half-trained critic).
"""

from __future__ import annotations

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import rlviz
from rlviz.apps.n_step import INFINITY, NStepTargetApp, TargetDistributionApp
from rlviz.plots.n_step import (
    INCLUDED,
    draw_best_rms_vs_n,
    draw_n_step_target,
    draw_rms_vs_alpha,
    draw_target_bias_variance,
    n_step_target_parts,
    update_n_step_target,
)


@pytest.fixture(scope="module")
def trajectory():
    mdp = rlviz.random_walk_mdp(19)
    walk = np.ones((mdp.n_states, 1))
    episodes = rlviz.sample_episodes(mdp, walk, n_episodes=30, rng=np.random.default_rng(0))
    critic = rlviz.td_prediction(episodes[:20], mdp.n_states, gamma=1.0, alpha=0.2)
    episode = next(e for e in episodes[20:] if 10 <= len(e.rewards) <= 80)
    states = np.append(episode.states, episode.final_state)
    true_values = np.concatenate([[0.0], rlviz.random_walk_true_values(19), [0.0]])
    return dict(states=states, rewards=episode.rewards, values=critic[episode.states],
                true_values=true_values[episode.states], state_labels=mdp.state_names)


@pytest.fixture
def app(trajectory):
    app = NStepTargetApp(trajectory["states"], trajectory["rewards"], trajectory["values"],
                         true_values=trajectory["true_values"], state_labels=trajectory["state_labels"])
    yield app
    app.close()


def _highlighted(artists) -> np.ndarray:
    """Indices of the reward markers drawn in the 'included' colour."""
    colors = artists.reward_markers.get_facecolors()
    return np.flatnonzero(np.all(np.isclose(colors, mcolors.to_rgba(INCLUDED)), axis=1))


# ----------------------------------------------------------------------------
# The app's callbacks
# ----------------------------------------------------------------------------


def test_update_highlights_the_window_and_marks_the_bootstrap(app, trajectory):
    rewards, values = trajectory["rewards"], trajectory["values"]
    parts = app.update(n=3, t=2)
    art = app.artists
    np.testing.assert_array_equal(_highlighted(art), [2, 3, 4])
    assert list(art.bootstrap_marker.get_xdata()) == [5]
    assert list(art.bootstrap_marker.get_ydata()) == [trajectory["states"][5]]
    assert art.bootstrap_bar.get_visible() and np.isclose(art.bootstrap_bar.get_height(), values[5])
    assert art.window_rewards.get_x() == 2 and art.window_rewards.get_width() == 3   # from s_2 to s_5
    expected = rlviz.n_step_returns(rewards, values, gamma=1.0, n=3)[2]
    assert np.isclose(parts["target"], expected)
    assert f"= {expected:.3f}" in art.target_text.get_text()
    assert f"v(s_{{2}})$ = {trajectory['true_values'][2]:.3f}" in art.target_text.get_text()


def test_n_one_is_the_bootstrapped_target(app, trajectory):
    rewards, values = trajectory["rewards"], trajectory["values"]
    for t in [0, 3, len(rewards) - 2]:
        parts = app.update(n=1, t=t)
        assert np.isclose(parts["target"], rewards[t] + values[t + 1])
        np.testing.assert_array_equal(_highlighted(app.artists), [t])


def test_infinity_is_monte_carlo_without_bootstrap(app, trajectory):
    rewards = trajectory["rewards"]
    parts = app.update(n=INFINITY, t=4)
    art = app.artists
    assert parts["bootstrap_step"] is None
    assert len(art.bootstrap_marker.get_xdata()) == 0 and not art.bootstrap_bar.get_visible()
    np.testing.assert_array_equal(_highlighted(art), np.arange(4, len(rewards)))
    assert np.isclose(parts["target"], rlviz.discounted_returns(rewards, gamma=1.0)[4])
    assert "no bootstrap" in art.target_text.get_text()
    assert app.n_slider.value == INFINITY


def test_sliders_drive_the_figure(app, trajectory):
    before = app.artists.target_text.get_text()
    app.t_slider.value = 6
    app.n_slider.value = 2
    assert (app.artists.t, app.artists.n) == (6, 2)
    np.testing.assert_array_equal(_highlighted(app.artists), [6, 7])
    assert app.artists.target_text.get_text() != before
    app.n_slider.value = INFINITY
    assert app.artists.n is None


def test_update_moves_the_sliders_and_keeps_the_figure(app):
    figures_before = plt.get_fignums()
    fig = app.fig
    app.update(n=4, t=1)
    assert (app.n_slider.value, app.t_slider.value) == (4, 1)
    app.update(t=3)                      # n is kept
    assert app.artists.n == 4 and app.artists.t == 3
    assert app.fig is fig and plt.get_fignums() == figures_before


def test_slider_stops_run_from_one_to_infinity(app, trajectory):
    values = [value for _, value in app.n_slider.options]
    assert values[0] == 1 and values[-1] == INFINITY
    assert values[:-1] == list(range(1, len(trajectory["rewards"])))
    assert app.t_slider.max == len(trajectory["rewards"]) - 1


@pytest.mark.slow
def test_n_beyond_the_episode_shows_the_last_stop(app, trajectory):
    app.update(n=len(trajectory["rewards"]) + 5, t=0)
    assert app.n_slider.value == INFINITY


# ----------------------------------------------------------------------------
# The pieces of a target
# ----------------------------------------------------------------------------


@given(hnp.arrays(float, st.integers(1, 30), elements=st.floats(-5, 5)), st.data(),
       st.floats(0.0, 1.0))
def test_target_parts_add_up_to_n_step_returns(rewards, data, gamma):
    values = np.linspace(-1.0, 1.0, len(rewards))
    t = data.draw(st.integers(0, len(rewards) - 1))
    n = data.draw(st.one_of(st.none(), st.integers(1, 40)))
    parts = n_step_target_parts(rewards, values, t=t, n=n, gamma=gamma)
    n_eff = len(rewards) if n is None else n
    expected = rlviz.n_step_returns(rewards, values, gamma=gamma, n=n_eff)[t]
    assert np.isclose(parts["reward_sum"] + parts["bootstrap"], parts["target"])
    assert np.isclose(parts["target"], expected)
    assert parts["last"] == min(t + n_eff, len(rewards)) - 1
    assert (parts["bootstrap_step"] is None) == (t + n_eff >= len(rewards))


def test_discounted_equation_shows_the_powers():
    art = draw_n_step_target([0, 1, 2, 3], [1.0, 1.0, 1.0], [0.0, 2.0, 4.0], t=0, n=2, gamma=0.5)
    text = art.target_text.get_text()
    assert r"\gamma^{t'-t}" in text and r"\gamma^{2}\hat V(s_{2})" in text
    assert text.endswith(f"= {1 + 0.5 + 0.25 * 4:.3f}")
    plt.close(art.fig)


def test_update_without_app(trajectory):
    art = draw_n_step_target(trajectory["states"], trajectory["rewards"], trajectory["values"], t=0, n=2)
    update_n_step_target(art, n=5)
    assert art.n == 5 and art.t == 0
    np.testing.assert_array_equal(_highlighted(art), np.arange(5))
    plt.close(art.fig)


def test_t_out_of_range(trajectory):
    with pytest.raises(ValueError, match="t must be < the episode length"):
        n_step_target_parts(trajectory["rewards"], trajectory["values"], t=len(trajectory["rewards"]), n=1)


def test_states_of_wrong_length(trajectory):
    with pytest.raises(ValueError, match="states must have length len\\(rewards\\) \\+ 1"):
        draw_n_step_target(trajectory["states"][:-1], trajectory["rewards"], trajectory["values"])


def test_values_of_wrong_length(trajectory):
    with pytest.raises(ValueError, match="rewards and values must have the same shape"):
        draw_n_step_target(trajectory["states"], trajectory["rewards"], trajectory["values"][:-1])


# ----------------------------------------------------------------------------
# The sweep figures
# ----------------------------------------------------------------------------


def test_rms_curves_one_line_and_one_best_marker_per_n():
    alphas = np.linspace(0, 1, 5)
    errors = np.array([[0.5, 0.4, 0.3, 0.35, 0.45], [0.5, 0.3, 0.28, 0.4, 0.6]])
    ax = draw_rms_vs_alpha(alphas, [1, 2], errors)
    lines = ax.get_lines()
    assert len(lines) == 4
    np.testing.assert_allclose(lines[2].get_ydata(), errors[1])
    assert lines[3].get_xdata()[0] == alphas[2]          # best alpha of n = 2
    plt.close(ax.figure)


def test_rms_curves_reject_a_shape_mismatch():
    with pytest.raises(ValueError, match="errors must have shape"):
        draw_rms_vs_alpha([0.0, 1.0], [1, 2], np.zeros((2, 3)))


def test_best_rms_marks_the_best_n():
    ax = draw_best_rms_vs_n([1, 2, 4, 8], [[0.4, 0.35], [0.3, 0.5], [0.32, 0.3], [0.5, 0.45]])
    best_marker = ax.get_lines()[1]
    assert best_marker.get_xdata()[0] == 2 and best_marker.get_label() == "best: n = 2"
    plt.close(ax.figure)


def test_bias_variance_curves():
    ax = draw_target_bias_variance(["1", "inf"], [0.4, 0.0], [0.1, 0.8])
    bias2, variance, total = ax.get_lines()
    np.testing.assert_allclose(bias2.get_ydata(), [0.16, 0.0])
    np.testing.assert_allclose(variance.get_ydata(), [0.01, 0.64])
    np.testing.assert_allclose(total.get_ydata(), [0.17, 0.64])
    plt.close(ax.figure)


# ----------------------------------------------------------------------------
# The target-distribution app
# ----------------------------------------------------------------------------


@pytest.fixture
def histogram_app():
    targets = [np.full(10, 0.1), np.array([1.0, 1.0, 1.0, -1.0])]
    app = TargetDistributionApp(["1", "inf"], targets, true_value=0.5)
    yield app
    app.close()


def test_histogram_shows_bias_and_spread(histogram_app):
    shown = histogram_app.update("1")
    assert np.isclose(shown["bias"], -0.4) and np.isclose(shown["std"], 0.0)
    heights = np.array([bar.get_height() for bar in histogram_app.artists.bars])
    assert np.isclose(heights.sum(), 1.0) and np.isclose(heights.max(), 1.0)
    assert histogram_app.artists.mean_line.get_xdata()[0] == pytest.approx(0.1)
    shown = histogram_app.update("inf")
    assert np.isclose(shown["bias"], 0.0) and np.isclose(shown["std"], np.std([1, 1, 1, -1]))
    heights = np.array([bar.get_height() for bar in histogram_app.artists.bars])
    assert np.isclose(heights.max(), 0.75)
    assert "n = inf" in histogram_app.artists.summary.get_text()
    assert histogram_app.n_slider.value == "inf"


def test_histogram_slider_drives_the_figure(histogram_app):
    histogram_app.n_slider.value = "inf"
    assert histogram_app.artists.mean_line.get_xdata()[0] == pytest.approx(0.5)
    histogram_app.n_slider.value = "1"
    assert histogram_app.artists.mean_line.get_xdata()[0] == pytest.approx(0.1)


def test_histogram_rejects_an_unknown_n(histogram_app):
    with pytest.raises(ValueError, match="n_label must be one of"):
        histogram_app.update("3")


def test_histogram_app_needs_one_target_array_per_label():
    with pytest.raises(ValueError, match="n_labels and targets must have the same"):
        TargetDistributionApp(["1", "2"], [np.zeros(3)], true_value=0.0)
