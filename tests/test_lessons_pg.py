"""The widget callbacks of lessons 05 and 07, called directly (nbval cannot see inside them)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rlviz.apps.actor_critic import ActorCriticStepper  # noqa: E402
from rlviz.apps.policy_gradient import BASELINE_CHOICES, GradientVarianceLab  # noqa: E402
from rlviz.mdp import state_values  # noqa: E402
from rlviz.sampling import sample_episodes  # noqa: E402
from rlviz.policies import softmax_probabilities  # noqa: E402
from rlviz.exact_gradient import exact_policy_gradient  # noqa: E402
from rlviz.studies import gradient_pool  # noqa: E402
from rlviz.walk_forward import walk_forward_mdp  # noqa: E402


@pytest.fixture(scope="module")
def lab():
    mdp = walk_forward_mdp(4, progress=0.25)
    theta = np.zeros((6, 2))
    pi = softmax_probabilities(theta)
    episodes = sample_episodes(mdp, pi, n_episodes=4000, rng=np.random.default_rng(0))
    pool = gradient_pool(episodes, theta, state_values(mdp, pi, gamma=0.9), gamma=0.9)
    return GradientVarianceLab(pool, exact_policy_gradient(mdp, theta, gamma=0.9), component=(0, 0),
                               batch_size=2, state_names=mdp.state_names, action_names=mdp.action_names)


def _state(lab):
    a = lab.artists
    return (a.selected.get_data().values.copy(), a.reference.get_data().values.copy(),
            [bar.get_height() for bar in a.bars], a.info.get_text())


def test_the_slider_regroups_the_batches_and_narrows_the_histograms(lab):
    lab.update(batch_size=1)
    spread_1, _, variances_1, _ = _state(lab)
    lab.slider.value = 32  # through the widget, as a learner moves it
    assert lab.batch_size == 32
    spread_32, _, variances_32, text = _state(lab)
    assert not np.allclose(spread_1, spread_32)
    # Variance falls as 1/N for every estimator.
    np.testing.assert_allclose(np.array(variances_32) * 32, variances_1, rtol=0.5)
    assert all(v32 < v1 for v1, v32 in zip(variances_1, variances_32))
    assert "bias" in text


def test_the_toggle_switches_the_selected_estimator(lab):
    lab.update(batch_size=4, baseline="none")
    none_hist = _state(lab)[0]
    lab.toggle.value = "advantage (TD)"
    assert lab.baseline == "advantage (TD)"
    td_hist = _state(lab)[0]
    assert not np.allclose(none_hist, td_hist)
    # The advantage's histogram is taller (narrower) than the plain reward-to-go's.
    assert td_hist.max() > none_hist.max()
    outlined = [bar.get_linewidth() for bar in lab.artists.bars]
    assert outlined[lab.artists.names.index(BASELINE_CHOICES["advantage (TD)"])] == 2.0
    assert sorted(outlined)[:-1] == [0.0] * (len(outlined) - 1)


def test_a_blitted_update_draws_what_a_full_redraw_draws(lab):
    canvas = lab.fig.canvas
    lab.update(batch_size=3, baseline="none")
    canvas.draw()                                   # a full draw keeps the background
    assert lab.artists.background is not None
    lab.update(batch_size=7, baseline="V(s_t)")     # restores it and draws the moving artists only
    blitted = np.asarray(canvas.buffer_rgba()).copy()
    canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(canvas.buffer_rgba()))


def test_a_saved_figure_shows_the_moving_artists(lab, tmp_path):
    import matplotlib.image as mpimg

    lab.update(batch_size=5, baseline="advantage (TD)")
    lab.fig.canvas.draw()
    shown = np.asarray(lab.fig.canvas.buffer_rgba()).copy()
    lab.fig.savefig(tmp_path / "lab.png", dpi=lab.fig.dpi)
    saved = (mpimg.imread(tmp_path / "lab.png") * 255).round().astype(np.uint8)
    lab.fig.canvas.restore_region(lab.artists.background)
    background = np.asarray(lab.fig.canvas.buffer_rgba()).copy()
    # A saved file draws every artist in z-order (the screen draws the moving ones last),
    # so a few pixels where they meet the axes' spines and ticks may differ; nothing else.
    assert np.mean(np.any(saved != shown, axis=-1)) < 0.005
    assert np.mean(np.any(saved != background, axis=-1)) > 0.05
    # The next update after saving still draws correctly.
    lab.update(batch_size=6)
    blitted = np.asarray(lab.fig.canvas.buffer_rgba()).copy()
    lab.fig.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(lab.fig.canvas.buffer_rgba()))


def test_the_precomputed_frames_match_the_estimates(lab):
    from rlviz.plots.policy_gradient import variance_lab_frame

    lab.update(batch_size=9)
    frame = variance_lab_frame(lab.estimates, lab.exact, component=lab.component, edges=lab.artists.edges)
    for name, density in frame.densities.items():
        np.testing.assert_array_equal(lab.frames[9].densities[name], density)
        assert lab.frames[9].variances[name] == frame.variances[name]


def test_the_lab_refuses_a_batch_size_beyond_the_slider(lab):
    with pytest.raises(ValueError, match="batch_size must be at most max_batch_size"):
        lab.update(batch_size=lab.slider.max + 1)


def test_the_lab_refuses_an_unknown_baseline(lab):
    with pytest.raises(ValueError, match="baseline must be one of"):
        lab.update(baseline="median")


def test_the_lab_refuses_a_zero_batch_size(lab):
    with pytest.raises(ValueError, match="batch_size must be an integer >= 1"):
        lab.update(batch_size=0)


@pytest.fixture
def stepper():
    return ActorCriticStepper(walk_forward_mdp(5), critic="bootstrapped", alpha=5.0, n_episodes=8, seed=0)


@pytest.mark.slow
def test_each_step_press_fills_its_panel(stepper):
    axes = stepper.artists.axes
    assert len(axes["batch"].collections) == 0
    record = stepper.step()                      # 1. sample
    assert record.step == 1 and len(axes["batch"].collections) > 0
    assert all(bar.get_height() == 0 for bar in stepper.artists.critic_bars)
    stepper.step()                               # 2. critic
    heights = [bar.get_height() for bar in stepper.artists.critic_bars]
    np.testing.assert_allclose(heights, stepper.learner.current["values"][:5])
    stepper.step()                               # 3. advantages colour the batch
    colored = [c for c in axes["batch"].collections if c.get_array() is not None]
    assert len(colored) == 8
    stepper.step()                               # 4. gradient
    grads = [bar.get_height() for bar in stepper.artists.gradient_bars[0]]
    np.testing.assert_allclose(grads, stepper.learner.current["gradient"][:5, 0])
    before = [bar.get_height() for bar in stepper.artists.policy_after]
    record = stepper.step()                      # 5. ascent
    after = [bar.get_height() for bar in stepper.artists.policy_after]
    assert record.step == 5 and not np.allclose(before, after)
    assert "J(θ) after the step" in stepper.text.value
    assert stepper.artists.title.get_text().startswith("iteration 0: 5.")


@pytest.mark.slow
def test_finish_iteration_and_reset_with_another_critic(stepper):
    stepper.step()
    done = stepper.finish_iteration()
    assert [r.step for r in done] == [2, 3, 4, 5]
    assert stepper.learner.iteration == 1
    stepper.critic_choice.value = "monte_carlo"
    stepper.reset_button.click()
    assert stepper.learner.critic == "monte_carlo" and stepper.learner.iteration == 0
    assert stepper.records == []
    np.testing.assert_array_equal(stepper.learner.theta, 0.0)


def test_the_static_figures_of_the_lessons_draw_what_they_are_given():
    from rlviz.studies import learning_curves
    from rlviz.episodes import Episode
    from rlviz.plots.actor_critic import draw_learning_curves
    from rlviz.plots.policy_gradient import draw_bias_variance, draw_credit_assignment, draw_estimator_histograms
    from rlviz.studies import batch_estimates, gradient_bias_variance
    from rlviz.walk_forward import LUNGE, STEP, credit_assignment

    mdp = walk_forward_mdp(3, progress=0.25)
    theta = np.zeros((5, 2))
    pi = softmax_probabilities(theta)
    pool = gradient_pool(sample_episodes(mdp, pi, n_episodes=800, rng=np.random.default_rng(0)), theta,
                         state_values(mdp, pi, gamma=0.9), gamma=0.9)
    exact = exact_policy_gradient(mdp, theta, gamma=0.9)
    estimates = batch_estimates(pool, batch_size=4)
    fig = draw_estimator_histograms(estimates, exact, component=(1, 0))
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == len(estimates)
    assert all(ax.lines[0].get_xdata()[0] == exact[1, 0] for ax in visible)
    results = {name: gradient_bias_variance(e, exact) for name, e in estimates.items()}
    fig = draw_bias_variance(results)
    heights = [bar.get_height() for bar in fig.axes[0].patches]
    np.testing.assert_allclose(heights, [r.total_variance for r in results.values()])
    fell = Episode(np.array([0, 1]), np.array([STEP, LUNGE]), np.array([0.0, 0.0]), True, False, 4)
    ax = draw_credit_assignment(credit_assignment(walk_forward_mdp(3), fell, theta, gamma=1.0, alpha=1.0))
    assert len(ax.patches) == 3 * 2
    curves = learning_curves(walk_forward_mdp(3), seeds=[0, 1], gamma=1.0, alpha=2.0, n_episodes=4, n_iterations=3)
    ax = draw_learning_curves(curves, 4 * np.arange(4), target=0.4)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), curves["REINFORCE"].mean(axis=0))
