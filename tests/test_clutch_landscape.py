"""The (a, d) return landscape: its cliff, its ridge, and how gamma moves the optimum."""

import numpy as np
import pytest

from rlviz import engagement_return, reward_landscape, simulate_engagements


@pytest.fixture(scope="module")
def land():
    return reward_landscape(gamma=0.5, n_grid=201)


def test_shapes_and_axes(land):
    assert land.a.shape == land.d.shape == (201,)
    for arr in (land.returns, land.engaged, land.engagement_time, land.velocity):
        assert arr.shape == (201, 201)
    assert land.engaged.dtype == bool


def test_cells_are_the_simulated_engagements(land):
    row, col = 37, 150  # returns[row, col] is at (a[col], d[row])
    t_e, v = simulate_engagements([land.a[col], land.d[row]])
    assert land.engagement_time[row, col] == pytest.approx(t_e[0], abs=1e-10)
    assert land.returns[row, col] == pytest.approx(engagement_return(t_e, v, gamma=0.5)[0], abs=1e-10)


def test_about_a_quarter_never_engages_short_pulse_low_hold(land):
    assert 0.18 < land.no_engagement_fraction < 0.32
    assert not land.engaged[0, 0]  # no pulse, lowest hold
    assert land.engaged[:, -1].all() and land.engaged[-1, :].all()  # long pulse or high hold
    np.testing.assert_array_equal(land.returns[~land.engaged], 0.0)


def test_a_long_pulse_slams_into_the_plates(land):
    assert (land.velocity[:, -1] > 3e-3).all()
    assert land.returns[:, -1].max() < 0.25


def test_ridge_top_is_at_the_cliff_edge_near_a_09_d_005(land):
    a, d, best = land.best
    assert 0.8 <= a <= 0.95 and d <= 0.15
    assert 0.55 <= best <= 0.65
    row, col = land.best_index
    assert not land.engaged[max(row - 3, 0):row, col].all() or not land.engaged[row, max(col - 3, 0):col].all()


def test_best_pulse_shortens_from_long_pulse_low_hold_to_shorter_pulse_higher_hold(land):
    # the best a for each hold level decreases as the hold level rises
    best_a = land.best_pulse_per_hold
    np.testing.assert_array_equal(best_a, land.a[np.argmax(land.returns, axis=1)])
    low, high = best_a[land.d < 0.2].mean(), best_a[(land.d > 0.5) & (land.d < 0.8)].mean()
    assert high < low - 0.1


def test_best_pulse_is_nan_for_a_hold_at_which_nothing_engages():
    clamp = reward_landscape(gamma=0.5, n_grid=41, engagement="clamp")
    best_a = clamp.best_pulse_per_hold
    never = ~clamp.engaged.any(axis=1)
    assert never.any() and np.isnan(best_a[never]).all() and np.isfinite(best_a[~never]).all()


def test_larger_gamma_moves_the_optimum_to_smoother_later_engagements():
    early = reward_landscape(gamma=0.3)
    late = reward_landscape(gamma=0.9)
    (r0, c0), (r1, c1) = early.best_index, late.best_index
    assert late.velocity[r1, c1] < early.velocity[r0, c0]
    assert late.engagement_time[r1, c1] > early.engagement_time[r0, c0]


def test_cached_arrays_are_read_only(land):
    with pytest.raises(ValueError):
        land.engagement_time[0, 0] = 1.0


def test_rejects_bad_gamma():
    with pytest.raises(ValueError, match=r"gamma must lie in \[0, 1\]"):
        reward_landscape(gamma=-0.1)


def test_rejects_bad_grid():
    with pytest.raises(ValueError, match="n_grid must be an integer >= 2"):
        reward_landscape(n_grid=1)


def test_refuses_a_grid_above_its_documented_limit_up_front(monkeypatch):
    import pytest
    import rlviz.clutch.landscape as landscape

    def no_work(n_grid):
        raise AssertionError("the limit must be checked before any simulation")

    monkeypatch.setattr(landscape, "_engagements_on_grid", no_work)
    with pytest.raises(ValueError, match="n_grid must be at most MAX_GRID = 401"):
        landscape.reward_landscape(n_grid=10**6)
    with pytest.raises(ValueError, match="n_grid must be at most"):
        landscape.reward_landscape(n_grid=landscape.MAX_GRID + 1)


def test_the_near_best_set_is_a_sliver_at_the_cliff_not_a_ridge():
    # The measured finding of rlviz/clutch/MODEL.md: the top of this reconstruction's
    # landscape is a spike at the edge of the no-engagement region, not Fig. 7's ridge.
    import numpy as np
    from rlviz import reward_landscape
    from rlviz.claims.clutch_model import near_best_points, principal_extents, ridge_holds

    land = reward_landscape(gamma=0.5, n_grid=201)
    near = near_best_points(land, tolerance=0.05)
    along, across = principal_extents(near)
    assert not ridge_holds(near, min_along=0.2)
    assert across < 2 * (land.a[1] - land.a[0])
    # every near-best point lies within three grid steps (0.015) above signals that never engage
    rows = np.searchsorted(land.d, near[:, 1])
    cols = np.searchsorted(land.a, near[:, 0])
    assert (~land.engaged[np.maximum(rows - 3, 0), cols]).all()


def test_grazing_contact_velocity_grows_like_a_square_root():
    import numpy as np
    from rlviz import simulate_engagements

    a, lo, hi = 0.9, 0.0, 1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if np.isfinite(simulate_engagements([a, mid])[0][0]) else (mid, hi)
    above = np.array([1e-8, 1e-6, 1e-4])
    _, v = simulate_engagements(np.stack([np.full(3, a), hi + above], axis=1))
    ratio = v / np.sqrt(above)
    assert ratio.max() < 1.1 * ratio.min()
    assert not np.isfinite(simulate_engagements([a, lo - 1e-6])[0][0])


# -- the engagement rule: the touch (default) or the clamp (rlviz/clutch/MODEL.md) ---------------

def _hold_limit():
    # the lowest hold parameter whose force A p_max (0.1 + 0.4 d) balances the spring at the plates
    from rlviz.clutch import CLUTCH
    return ((CLUTCH.preload + CLUTCH.stiffness * CLUTCH.stroke) / (CLUTCH.area * CLUTCH.p_max) - 0.1) / 0.4


def _obeys_clamp_rule(land, touch):
    """Whether ``land`` counts exactly the touches of ``touch`` whose hold keeps the plates closed."""
    held = land.d >= _hold_limit() - 1e-12
    return bool((~land.engaged[~held]).all() and (land.returns[~held] == 0).all()
                and (land.engaged[held] == touch.engaged[held]).all()
                and (land.returns[held] == touch.returns[held]).all())


def test_clamping_hold_is_the_balance_of_hold_force_and_spring_at_the_plates():
    from rlviz.clutch import clamping_hold
    limit = _hold_limit()
    assert limit == pytest.approx(0.175)
    np.testing.assert_array_equal(clamping_hold([limit - 1e-9, limit, limit + 1e-9, 0.0, 1.0]),
                                  [False, True, True, False, True])
    with pytest.raises(ValueError, match=r"d must lie in \[0, 1\]"):
        clamping_hold([1.2])


def test_the_clamp_rule_counts_only_touches_whose_hold_keeps_the_plates_closed(land):
    clamp = reward_landscape(gamma=0.5, n_grid=201, engagement="clamp")
    assert clamp.engagement == "clamp" and land.engagement == "touch"
    assert _obeys_clamp_rule(clamp, land)
    # counterfactual: the touch rule counts touches below the limit, so it fails the same test
    assert not _obeys_clamp_rule(land, land)
    assert land.engaged[land.d < _hold_limit() - 1e-12].any()
    assert clamp.no_engagement_fraction > land.no_engagement_fraction


def test_under_the_touch_rule_the_best_hold_cannot_keep_the_plates_closed_and_under_the_clamp_rule_it_can(land):
    from rlviz.clutch import CLUTCH, clamping_hold
    clamp = reward_landscape(gamma=0.5, n_grid=201, engagement="clamp")
    touch_a, touch_d, touch_R = land.best
    clamp_a, clamp_d, clamp_R = clamp.best
    assert CLUTCH.area * CLUTCH.p_max * (0.1 + 0.4 * touch_d) < CLUTCH.preload   # MODEL.md's caveat
    assert not clamping_hold(touch_d) and clamping_hold(clamp_d)
    assert clamp_R < touch_R
    # the clamp rule's best sits on the rule's own edge: the lowest hold that clamps, within one grid step
    assert clamp_d - _hold_limit() <= clamp.d[1] - clamp.d[0] + 1e-12


def test_rejects_an_unknown_engagement_rule():
    with pytest.raises(ValueError, match="engagement must be one of"):
        reward_landscape(engagement="slip")
    with pytest.raises(ValueError, match="engagement must be one of"):
        reward_landscape(engagement=None)
