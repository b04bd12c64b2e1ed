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


def test_summary_holds_each_members_return(recording):
    params, data = recording
    values, members = _scalars(data["/summary/R"])
    assert members == [0, 1, 2]
    from rlviz import engagement_return

    np.testing.assert_allclose(values, engagement_return(*simulate_engagements(params), gamma=0.5))
    text = [t for b in data["/parameters"] for t in b.column("TextLog:text").to_pylist()]
    assert len(text) == 3 and "never engages" in str(text[2])


def test_rejects_a_too_large_sweep(tmp_path):
    with pytest.raises(ValueError, match="at most 100 vectors"):
        save_engagement_sweep(tmp_path / "big.rrd", np.full((101, 2), 0.5))
    assert not list(tmp_path.glob("*.rrd"))
