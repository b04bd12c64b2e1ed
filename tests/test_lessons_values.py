"""The widget callbacks of lessons 01, 02 and 04, called directly (nbval cannot see inside them)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import rlviz  # noqa: E402
from rlviz.apps.discount import DiscountAsDeathApp  # noqa: E402
from rlviz.apps.estimation import BiasVarianceApp  # noqa: E402
from rlviz.apps.values import ValueQAdvantageApp  # noqa: E402


# ----------------------------------------------------------------------------
# 01: V, Q and A
# ----------------------------------------------------------------------------

@pytest.fixture
def values_app():
    app = ValueQAdvantageApp(practise=0.0)
    yield app
    app.close()


@pytest.mark.slow
def test_values_app_starts_at_the_lecture_policy(values_app):
    heights = [bar.get_height() for bar in values_app.bars.q_bars]
    assert heights == pytest.approx([0.0, 0.0, 0.1])
    assert values_app.bars.v_line.get_ydata()[0] == 0.0


def test_values_slider_moves_the_bars_to_the_exact_values(values_app):
    numbers = values_app.update(practise=0.5)
    mdp = rlviz.instrument_mdp()
    policy = rlviz.instrument_policy(practise=0.5)
    q = rlviz.action_values(mdp, policy, gamma=1.0)[0]
    v = rlviz.state_values(mdp, policy, gamma=1.0)[0]
    assert [bar.get_height() for bar in values_app.bars.q_bars] == pytest.approx(q.tolist())
    assert [bar.get_height() for bar in values_app.bars.a_bars] == pytest.approx((q - v).tolist())
    assert values_app.bars.v_line.get_ydata()[0] == pytest.approx(v)
    assert numbers["V"] == pytest.approx(v)
    assert values_app.bars.a_labels[2].get_text() == f"{q[2] - v:+.3f}"
    np.testing.assert_allclose(values_app.bars.v_curve.get_ydata(),
                               rlviz.state_values(mdp, policy, gamma=1.0)[:30])


def test_values_slider_is_wired_to_update(values_app):
    values_app.slider.value = 1.0
    assert values_app.bars.v_line.get_ydata()[0] == pytest.approx(1 - 0.9 ** 30)
    assert "A(practise)" in values_app.readout.value


# ----------------------------------------------------------------------------
# 02: batch MC vs batch TD
# ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def study():
    return rlviz.random_walk_batch_study(n_episodes=[1, 3, 10], n_seeds=40, rng=np.random.default_rng(0),
                                         td_refits=(1,))


@pytest.mark.slow
def test_estimation_slider_moves_markers_and_histograms(study):
    app = BiasVarianceApp(study)
    before = [bar.get_height() for bar in app.plot.td_hist]
    numbers = app.update(n_episodes=10)
    after = [bar.get_height() for bar in app.plot.td_hist]
    assert before != after
    assert sum(after) == pytest.approx(1.0)
    assert all(m.get_xdata()[0] == 10 for m in app.plot.markers)
    assert numbers["td_sd"] == pytest.approx(np.std(study.td[2, :, app.plot.state]))
    assert "10 episodes" in app.plot.title.get_text()
    app.slider.value = 3
    assert all(m.get_xdata()[0] == 3 for m in app.plot.markers)
    app.close()


def test_estimation_app_rejects_a_size_not_in_the_study(study):
    with pytest.raises(ValueError, match="n_episodes must be one of the study's sizes"):
        BiasVarianceApp(study, n_episodes=7)


# ----------------------------------------------------------------------------
# 04: discount as death
# ----------------------------------------------------------------------------

@pytest.fixture
def discount_app():
    app = DiscountAsDeathApp(gamma=0.9, n_episodes=400)
    yield app
    app.close()


def test_discount_slider_changes_the_mdp_shown(discount_app):
    before = discount_app.figure.image.get_array().copy()
    discount_app.update(gamma=0.6)
    after = discount_app.figure.image.get_array()
    assert after[0, -1] == pytest.approx(0.4) and before[0, -1] == pytest.approx(0.1)
    assert discount_app.figure.cell_texts[0][-1].get_text() == "0.40"
    assert discount_app.figure.gamma_markers[0].get_xdata()[0] == 0.6


def test_discount_slider_redraws_samples_and_lifetimes(discount_app):
    numbers = discount_app.update(gamma=0.8)
    x, y = discount_app.figure.sample_points["walk"].get_data()
    assert x[0] == 0.8 and y[0] == pytest.approx(numbers["mean_returns"]["walk"])
    assert discount_app.figure.horizon_line.get_xdata()[0] == pytest.approx(5.0)
    k, survival = discount_app.figure.survival_theory.get_data()
    np.testing.assert_allclose(survival, 0.8 ** np.asarray(k))
    assert "1/(1-γ) = 5.0" in discount_app.figure.life_text.get_text()


@pytest.mark.slow
def test_discount_readout_names_the_best_behaviour(discount_app):
    assert discount_app.update(gamma=0.4)["best"] == "take"
    assert "always take" in discount_app.readout.value
    discount_app.slider.value = 0.95
    assert "always walk" in discount_app.readout.value


@pytest.mark.slow
def test_discount_update_is_deterministic(discount_app):
    a = discount_app.update(gamma=0.7)
    b = discount_app.update(gamma=0.7)
    assert a == b
