"""The Rerun stream of a sweep of engagements: written to an .rrd and read back."""

import numpy as np
import pytest

from rlviz import simulate_engagements
from rlviz.streams._recording import read_recording
from rlviz.streams.clutch import TRACE_ENTITIES, save_engagement_sweep


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    params = np.array([[0.5, 0.5, 0.5, 0.5], [0.9, 0.0, 0.1, 0.1], [0.0, 0.0, 0.0, 0.0]])
    path = save_engagement_sweep(tmp_path_factory.mktemp("rrd") / "sweep.rrd", params, gamma=0.5)
    return params, read_recording(path)


def _scalars(batches):
    """Values and index (seconds on ``t``, member number on ``engagement``) of an entity's scalars."""
    import pyarrow as pa

    values, index = [], []
    for batch in batches:
        if "Scalars:scalars" in batch.schema.names:
            values.extend(np.concatenate(batch.column("Scalars:scalars").to_pylist()))
            if "t" in batch.schema.names:
                index.extend(batch.column("t").cast(pa.int64()).to_numpy() * 1e-9)  # durations in ns
            else:
                index.extend(batch.column("engagement").to_pylist())
    return np.array(values, dtype=float), index


def test_every_trace_of_every_member_is_recorded_whole(recording):
    params, data = recording
    t_e, v, traces = simulate_engagements(params, return_traces=True)
    for folder, (field, scale) in TRACE_ENTITIES.items():
        for i in range(len(params)):
            values, times = _scalars(data[f"/{folder}/e{i:02d}"])
            assert len(values) == traces.time.size
            np.testing.assert_allclose(values, getattr(traces, field)[:, i] * scale, rtol=1e-12, atol=1e-12)


def test_traces_lie_on_a_time_timeline_in_seconds(recording):
    _, data = recording
    _, seconds = _scalars(data["/traces/pressure_bar/e00"])
    assert seconds[0] == 0.0 and seconds[-1] == pytest.approx(3.0)
    assert np.diff(seconds) == pytest.approx(1e-3)


def test_engagement_points_only_for_members_that_engage(recording):
    params, data = recording
    t_e, _ = simulate_engagements(params)
    assert "/engagements/e00" in data and "/engagements/e01" in data
    assert "/engagements/e02" not in data  # the last member never engages
    values, seconds = _scalars(data["/engagements/e00"])
    assert values[0] == pytest.approx(2.0)  # at the plates, in mm
    assert seconds[0] == pytest.approx(t_e[0], abs=1e-9)


def _bars(batches):
    values = [np.asarray(b.column("BarChart:values").to_pylist()[0][0]["buffer"]) for b in batches
              if "BarChart:values" in b.schema.names]
    return values[-1]


def test_summary_holds_each_members_return(recording):
    params, data = recording
    from rlviz import engagement_return

    t_e, v = simulate_engagements(params)
    np.testing.assert_allclose(_bars(data["/summary/R"]), engagement_return(t_e, v, gamma=0.5))
    np.testing.assert_allclose(_bars(data["/summary/t_e_s"])[:2], t_e[:2])
    assert _bars(data["/summary/t_e_s"])[2] == 0.0  # never engages: no bar
    text = "".join(t for b in data["/members"] for row in b.column("TextDocument:text").to_pylist() for t in row)
    assert text.count("| e0") == 3 and "never engages" in text.splitlines()[-1]


def test_the_per_member_panels_show_at_every_time_of_the_timeline(recording):
    """A view shows what was logged at or before the time cursor: the summary sits at t = 0."""
    import pyarrow as pa

    _, data = recording
    for entity in ("/summary/t_e_s", "/summary/v_mm_s", "/summary/R", "/members"):
        times = [t for batch in data[entity] if "t" in batch.schema.names
                 for t in batch.column("t").cast(pa.int64()).to_pylist()]
        assert times == [0], (entity, times)


def test_every_panel_of_the_layout_shows_logged_data(recording):
    from rlviz.streams.clutch import SWEEP_COLUMNS, SWEEP_TABS, engagement_sweep_blueprint

    _, data = recording
    tabs = engagement_sweep_blueprint().root_container.contents
    assert [tab.name for tab in tabs] == list(SWEEP_TABS)
    for tab, panels in zip(tabs, SWEEP_TABS.values()):
        assert tab.grid_columns == SWEEP_COLUMNS
        assert [view.name for view in tab.contents] == [name for name, _ in panels]
        for view in tab.contents:
            queries = [view.contents] if isinstance(view.contents, str) else list(view.contents)
            prefixes = ["/" + str(q).replace("$origin", str(view.origin)).removesuffix("/**").strip("/")
                        for q in queries]
            assert any(entity.startswith(prefix) for entity in data for prefix in prefixes), view.name


def test_rejects_a_too_large_sweep(tmp_path):
    with pytest.raises(ValueError, match="at most 100 vectors"):
        save_engagement_sweep(tmp_path / "big.rrd", np.full((101, 2), 0.5))
    assert not list(tmp_path.glob("*.rrd"))
