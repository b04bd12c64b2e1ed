"""Statistics of the reproduction: bins, box plots, learning speed, final medians, the table."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from matplotlib import cbook

from rlviz.reproduction.analysis import (BoxStatistics, FinalMedians, LearningSummary, box_statistics,
                                         epochs_to_reach, final_medians, lead_over_best, quartiles_over_runs,
                                         running_mean, smoothed_median_return, summarise_learning, summary_table)
from rlviz.reproduction.figure7 import cross_section, final_signals, signal_factors


def test_box_statistics_match_matplotlib_on_each_bin():
    rng = np.random.default_rng(0)
    values = rng.lognormal(size=(250, 7))
    stats = box_statistics(values, bin_size=100)
    assert stats.start.tolist() == [0, 100, 200] and stats.stop.tolist() == [100, 200, 250]
    for i, (start, stop) in enumerate(zip(stats.start, stats.stop)):
        (reference,) = cbook.boxplot_stats(values[start:stop].ravel())
        assert stats.median[i] == pytest.approx(reference["med"])
        assert stats.q1[i] == pytest.approx(reference["q1"])
        assert stats.q3[i] == pytest.approx(reference["q3"])
        assert stats.whisker_low[i] == pytest.approx(reference["whislo"])
        assert stats.whisker_high[i] == pytest.approx(reference["whishi"])
        assert stats.count[i] == (stop - start) * 7


def test_box_statistics_leave_out_masked_values():
    t_e = np.array([[1.0, np.inf], [2.0, 3.0], [np.inf, 4.0], [5.0, 6.0]])
    stats = box_statistics(t_e, bin_size=2, mask=np.isfinite(t_e))
    assert stats.count.tolist() == [3, 3] and stats.excluded.tolist() == [1, 1]
    assert stats.median.tolist() == [2.0, 5.0]


def test_box_statistics_of_a_bin_with_nothing_left_are_nan():
    t_e = np.array([[np.inf], [np.inf], [1.0], [2.0]])
    stats = box_statistics(t_e, bin_size=2, mask=np.isfinite(t_e))
    assert np.isnan(stats.median[0]) and stats.count[0] == 0
    assert stats.median[1] == 1.5


def test_box_statistics_round_trip_through_an_array():
    stats = box_statistics(np.random.default_rng(1).random((30, 3)), bin_size=7)
    again = BoxStatistics.from_array(stats.as_array())
    for name in BoxStatistics._FIELDS:
        np.testing.assert_array_equal(getattr(again, name), getattr(stats, name))


def test_box_statistics_do_not_modify_their_input():
    values = np.random.default_rng(2).random((20, 3))
    copy = values.copy()
    box_statistics(values, bin_size=5)
    np.testing.assert_array_equal(values, copy)


def test_box_statistics_reject_infinite_values_outside_the_mask():
    with pytest.raises(ValueError, match="finite where mask"):
        box_statistics(np.array([[1.0], [np.inf]]))


def test_box_statistics_reject_nan():
    with pytest.raises(ValueError, match="NaN"):
        box_statistics(np.array([[1.0], [np.nan]]))


def test_box_statistics_reject_a_mask_of_another_shape():
    with pytest.raises(ValueError, match="mask must have the shape"):
        box_statistics(np.zeros((4, 2)), mask=np.ones((4, 3), dtype=bool))


def test_box_statistics_reject_a_mask_that_is_not_boolean():
    with pytest.raises(TypeError, match="boolean"):
        box_statistics(np.zeros((4, 2)), mask=np.ones((4, 2)))


def test_box_statistics_reject_a_bin_size_of_zero():
    with pytest.raises(ValueError, match="bin_size"):
        box_statistics(np.zeros((4, 2)), bin_size=0)


def test_box_statistics_reject_one_dimensional_values():
    with pytest.raises(ValueError, match="n_epochs, n_runs"):
        box_statistics(np.zeros(4))


def _running_mean_reference(values, window):
    out = np.empty_like(values)
    for e in range(values.shape[0]):
        out[e] = values[max(0, e - window + 1):e + 1].mean(axis=0)
    return out


@given(arrays(float, st.tuples(st.integers(1, 40), st.integers(1, 4)), elements=st.floats(-1, 1)),
       st.integers(1, 50))
def test_running_mean_agrees_with_a_plain_loop(values, window):
    np.testing.assert_allclose(running_mean(values, window=window), _running_mean_reference(values, window),
                               atol=1e-12)


def test_running_mean_rejects_a_window_of_zero():
    with pytest.raises(ValueError, match="window"):
        running_mean(np.zeros((3, 1)), window=0)


def test_quartiles_over_runs_are_per_epoch():
    values = np.array([[1.0, 2.0, 3.0], [10.0, 20.0, 30.0]])
    q1, median, q3 = quartiles_over_runs(values)
    assert median.tolist() == [2.0, 20.0] and q1.tolist() == [1.5, 15.0] and q3.tolist() == [2.5, 25.0]


def test_smoothed_median_return_is_the_median_of_trailing_means():
    returns = np.array([[0.0, 1.0, 0.2], [1.0, 1.0, 0.2]])
    # trailing means (window 2): epoch 0: 0, 1, 0.2 ; epoch 1: 0.5, 1, 0.2
    np.testing.assert_allclose(smoothed_median_return(returns, window=2), [0.2, 0.5])


def test_epochs_to_reach_counts_epochs_spent():
    returns = np.array([[0.1], [0.2], [0.6], [0.9]])
    assert epochs_to_reach(returns, 0.6, window=1) == 3
    assert epochs_to_reach(returns, 0.45, window=2) == 4  # means: 0.1, 0.15, 0.4, 0.75
    assert epochs_to_reach(returns, 0.95, window=1) is None


def test_epochs_to_reach_rejects_a_non_finite_target():
    with pytest.raises(ValueError, match="target"):
        epochs_to_reach(np.zeros((3, 1)), float("nan"))


def test_final_medians_use_engaged_epochs_for_time_and_velocity():
    t_e = np.array([[9.0, 9.0], [1.0, np.inf], [2.0, 3.0]])
    v = np.array([[9.0, 9.0], [1e-3, 0.0], [2e-3, 3e-3]])
    r = np.array([[9.0, 9.0], [0.4, 0.0], [0.2, 0.1]])
    final = final_medians(t_e, v, r, last=2)
    assert final.engagement_time == 2.0 and final.velocity == 2e-3
    assert final.returns == pytest.approx(0.15) and final.engaged_fraction == 0.75


def test_final_medians_of_runs_that_never_engage_are_nan():
    final = final_medians(np.full((3, 2), np.inf), np.zeros((3, 2)), np.zeros((3, 2)), last=3)
    assert np.isnan(final.velocity) and np.isnan(final.engagement_time) and final.engaged_fraction == 0


def test_final_medians_reject_arrays_of_different_shapes():
    with pytest.raises(ValueError, match="same shape"):
        final_medians(np.ones((3, 2)), np.ones((3, 2)), np.ones((3, 3)))


def _history(returns):
    returns = np.asarray(returns, dtype=float)
    return {"engagement_time": np.ones_like(returns), "velocity": np.full_like(returns, 1e-3), "returns": returns}


def test_summarise_learning_measures_every_learner_against_the_reference_target():
    histories = {"slow": _history([[0.1], [0.1], [0.5], [0.5]]),
                 "fast": _history([[0.1], [0.5], [0.5], [0.5]]),
                 "outside": _history([[0.1], [0.1], [0.1], [1.0]])}
    target, rows = summarise_learning(histories, window=1, last=1, reference=["slow", "fast"])
    assert target == pytest.approx(0.45)
    assert [row.epochs_to_target for row in rows] == [3, 2, 4]
    target_all, _ = summarise_learning(histories, window=1, last=1)
    assert target_all == pytest.approx(0.9)


def test_summarise_learning_rejects_a_reference_it_does_not_hold():
    with pytest.raises(ValueError, match="reference"):
        summarise_learning({"a": _history([[0.1]])}, reference=["b"])


def test_summarise_learning_rejects_no_learners():
    with pytest.raises(ValueError, match="at least one"):
        summarise_learning({})


def test_summary_table_has_one_row_per_learner_and_says_never():
    rows = [LearningSummary("PGPE", 120, FinalMedians(1.5e-4, 0.66, 0.534, 0.98, 0.52)),
            LearningSummary("CARLA", None, FinalMedians(2.8e-4, 0.67, 0.44, 0.94))]
    table = summary_table(0.48, rows, n_epochs=2000)
    lines = table.splitlines()
    assert len(lines) == 4 and "median-run curve reaches 0.480" in lines[0] and "90 %" in lines[0]
    # The mean return, the median return and the engagement rate, then the engaged epochs' medians.
    assert lines[2] == "| PGPE | 120 | 0.520 | 0.534 | 98 % | 0.15 | 0.660 |"
    assert "not within 2000" in lines[3]


def test_lead_over_best_names_the_rival_each_statistic_picks():
    finals = {"steady": FinalMedians(1e-4, 0.7, 0.53, 1.0, 0.52), "peaky": FinalMedians(1e-4, 0.7, 0.55, 0.9, 0.50),
              "risky": FinalMedians(1e-5, 0.65, 0.63, 0.8, 0.51)}
    lead, rival = lead_over_best(finals, leader="risky", rivals=["steady", "peaky"], by="mean")
    assert rival == "steady" and lead == pytest.approx(-0.01)
    lead, rival = lead_over_best(finals, leader="risky", rivals=["steady", "peaky"], by="median")
    assert rival == "peaky" and lead == pytest.approx(0.08)
    with pytest.raises(ValueError, match="rivals"):
        lead_over_best(finals, leader="risky", rivals=["nobody"])


def test_signal_factors_multiply_to_the_return_and_spread_is_relative():
    s = signal_factors([0.5, 1.0], [0.0, 1e-3], gamma=0.5)
    assert s.returns == pytest.approx(s.time_factor * s.velocity_factor)
    assert s.velocity_factor.tolist() == [1.0, 0.5] and s.spread("velocity_factor") == pytest.approx(0.5)
    assert s.spread("velocity") == pytest.approx(1.0)   # raw: (1e-3 - 0) / 1e-3
    with pytest.raises(ValueError, match="never reaches"):
        final_signals([[0.1, 0.0], [0.9, 0.2]], gamma=0.5)   # a short pulse with no hold never engages


def test_cross_section_moves_across_the_principal_axis_towards_a_higher_hold():
    points = np.array([[0.864, 0.192], [0.868, 0.182], [0.872, 0.172], [0.876, 0.162]])   # all engage
    section = cross_section(points, offsets=[-0.005, 0.0, 0.005], gamma=0.5)
    axis = points[-1] - points[0]
    assert abs(section.normal @ axis) < 1e-12 and section.normal[1] > 0
    assert section.normal @ section.normal == pytest.approx(1.0)
    assert section.returns[1] == pytest.approx(final_signals(points, gamma=0.5).returns)
    assert section.median.shape == (3,)
    with pytest.raises(ValueError, match="offsets"):
        cross_section(points, offsets=[0.9], gamma=0.5)


def test_summary_table_header_names_the_curves_that_set_the_target_and_refuses_a_bad_name():
    rows = [LearningSummary("PGPE", 120, FinalMedians(1.5e-4, 0.66, 0.534, 0.98, 0.52))]
    header = summary_table(0.48, rows, peak_of="the paper's methods' highest curve, CMA-ES excluded").splitlines()[0]
    assert "(90 % of the peak of the paper's methods' highest curve, CMA-ES excluded)" in header
    assert "(90 % of the peak of the highest curve)" in summary_table(0.48, rows).splitlines()[0]
    for bad in (None, 3, "", "a | b", "two\nlines"):
        with pytest.raises(TypeError, match="peak_of"):
            summary_table(0.48, rows, peak_of=bad)
