"""The reproduction's pieces: computed once, resumed piece by piece, recomputed when settings change."""

from types import SimpleNamespace

import numpy as np
import pytest

from rlviz.reproduction import outputs, pipeline
from rlviz.reproduction.outputs import reproduce
from rlviz.reproduction.pipeline import ReproductionSettings, load_histories

SMALL = dict(learners=("pgpe", "carla", "cmaes"), n_runs=2, n_epochs=20)


@pytest.fixture
def counted(monkeypatch):
    """Count the lockstep groups and CMA-ES runs computed; skip the (slow) figures and files."""
    calls = {"lockstep": [], "cmaes": 0}
    real_lockstep, real_cmaes = pipeline.run_lockstep, pipeline.run_cmaes

    def lockstep(specs, **kwargs):
        calls["lockstep"].append([spec.learner for spec in specs])
        return real_lockstep(specs, **kwargs)

    def cmaes(*args, **kwargs):
        calls["cmaes"] += 1
        return real_cmaes(*args, **kwargs)

    monkeypatch.setattr(pipeline, "run_lockstep", lockstep)
    monkeypatch.setattr(pipeline, "run_cmaes", cmaes)
    for name in ("write_comparison", "write_sweep", "write_four_params", "comparison_figures", "sweep_figures",
                 "four_params_figures", "recording"):
        monkeypatch.setattr(outputs, name, lambda *args, **kwargs: [])
    return calls


def test_a_rerun_computes_nothing(tmp_path, counted):
    settings = ReproductionSettings(**SMALL)
    reproduce(tmp_path, settings)
    assert counted["lockstep"] == [["pgpe", "carla"]] and counted["cmaes"] == 1
    before = {p.name: p.read_bytes() for p in (tmp_path / "runs").iterdir()}
    reproduce(tmp_path, settings)
    assert counted["lockstep"] == [["pgpe", "carla"]] and counted["cmaes"] == 1
    assert {p.name: p.read_bytes() for p in (tmp_path / "runs").iterdir()} == before


def test_only_the_missing_piece_is_recomputed_and_gives_the_same_bytes(tmp_path, counted):
    settings = ReproductionSettings(**SMALL)
    reproduce(tmp_path, settings)
    runs = tmp_path / "runs"
    fresh = {p.name: p.read_bytes() for p in runs.iterdir()}
    pgpe_stamp = (runs / "pgpe_gamma0.5.npz").stat().st_mtime_ns
    (runs / "carla_gamma0.5.npz").unlink()
    reproduce(tmp_path, settings)
    # carla alone this time, not beside pgpe: its arrays must not notice.
    assert counted["lockstep"] == [["pgpe", "carla"], ["carla"]] and counted["cmaes"] == 1
    assert (runs / "pgpe_gamma0.5.npz").stat().st_mtime_ns == pgpe_stamp
    assert {p.name: p.read_bytes() for p in runs.iterdir()} == fresh


def test_other_settings_recompute(tmp_path, counted):
    reproduce(tmp_path, ReproductionSettings(**SMALL))
    reproduce(tmp_path, ReproductionSettings(**dict(SMALL, n_epochs=25)))
    assert len(counted["lockstep"]) == 2 and counted["cmaes"] == 2
    with np.load(tmp_path / "runs" / "pgpe_gamma0.5.npz") as piece:
        assert piece["returns"].shape == (25, 2)


def test_load_histories_returns_the_comparison(tmp_path, counted):
    settings = ReproductionSettings(**SMALL)
    reproduce(tmp_path, settings)
    histories = load_histories(tmp_path, settings)
    assert list(histories) == ["pgpe", "carla", "cmaes"]
    assert histories["carla"]["returns"].shape == (20, 2)
    assert load_histories(tmp_path, ReproductionSettings(**dict(SMALL, seed=3))) == {}


def test_a_sweep_reuses_the_comparison_at_its_gamma(tmp_path, counted):
    reproduce(tmp_path, ReproductionSettings(learners=("pgpe",), n_runs=2, n_epochs=20, gammas=(0.3, 0.5)))
    # The comparison at 0.5 (pgpe alone), then the sweep's remaining gamma.
    assert counted["lockstep"] == [["pgpe"], ["pgpe"]]
    assert {p.name for p in (tmp_path / "runs").glob("*.npz")} == {"pgpe_gamma0.5.npz", "pgpe_gamma0.3.npz"}


def test_four_parameters_continue_from_the_comparison(tmp_path, counted):
    reproduce(tmp_path, ReproductionSettings(learners=("pgpe", "carla"), n_runs=2, n_epochs=20, n_params=4))
    with np.load(tmp_path / "runs" / "continued_4params_pgpe_gamma0.5.npz") as four, \
            np.load(tmp_path / "runs" / "pgpe_gamma0.5.npz") as start:
        assert four["params"].shape == (20, 2, 4)
        a, d = start["final_center"][:, 0], start["final_center"][:, 1]
        np.testing.assert_allclose(four["params"][0][:, [0, 2, 3]], np.column_stack([a, d, d]), atol=0.1)


def test_four_parameters_with_cmaes_add_cmaes_in_four_parameters(tmp_path, counted):
    reproduce(tmp_path, ReproductionSettings(learners=("pgpe", "cmaes"), n_runs=2, n_epochs=12, n_params=4))
    assert counted["cmaes"] == 2  # the comparison's, then the four-parameter one
    with np.load(tmp_path / "runs" / "four_params_cmaes_gamma0.5.npz") as piece:
        assert piece["params"].shape == (12, 2, 4)


def test_an_output_path_that_is_a_file_is_refused(tmp_path):
    path = tmp_path / "file"
    path.write_text("x")
    with pytest.raises(NotADirectoryError, match="is a file"):
        reproduce(path, ReproductionSettings(**SMALL))


@pytest.mark.parametrize("bad, message", [
    (dict(learners=("sgd",)), "unknown learner"),
    (dict(learners=()), "at least one learner"),
    (dict(gammas=(1.2,)), "gamma"),
    (dict(gammas=()), "at least one gamma"),
    (dict(n_params=3), "n_params"),
    (dict(n_runs=0), "n_runs"),
    (dict(n_epochs=0), "n_epochs"),
    (dict(n_modes=(0,)), "n_modes"),
    (dict(learners=("carla",), n_params=4), "learners must include"),
])
def test_bad_settings_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        ReproductionSettings(**bad)


def test_labels_name_each_number_of_modes():
    settings = ReproductionSettings(learners=("pg", "mmpgpe"), n_modes=(2, 3, 2))
    assert pipeline.learner_labels(settings) == ["pg", "mmpgpe2", "mmpgpe3"]


def test_minus_zero_gamma_is_zero():
    settings = ReproductionSettings(gammas=(-0.0,))
    assert settings.gammas == (0.0,) and str(settings.comparison_gamma) == "0.0"
    assert [p.key for p in pipeline._comparison_pieces(settings)][0] == "pg_gamma0"


def _flip_a_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x40
    path.write_bytes(bytes(data))


def _nan_returns(path):
    from rlviz.reproduction import io as rio

    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files if name != "settings_json"}
        settings = __import__("json").loads(str(archive["settings_json"]))
    arrays["returns"] = np.full_like(arrays["returns"], np.nan)
    rio.save_piece(path, arrays, settings)


def _wrong_shape(path):
    from rlviz.reproduction import io as rio

    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files if name != "settings_json"}
        settings = __import__("json").loads(str(archive["settings_json"]))
    arrays["returns"] = arrays["returns"][:-1]
    rio.save_piece(path, arrays, settings)


@pytest.mark.slow
@pytest.mark.parametrize("damage", [_flip_a_byte, _nan_returns, _wrong_shape])
def test_a_damaged_piece_is_recomputed_not_a_traceback(tmp_path, counted, damage):
    settings = ReproductionSettings(**SMALL)
    reproduce(tmp_path, settings)
    runs = tmp_path / "runs"
    fresh = (runs / "carla_gamma0.5.npz").read_bytes()
    damage(runs / "carla_gamma0.5.npz")
    reproduce(tmp_path, settings)
    assert counted["lockstep"] == [["pgpe", "carla"], ["carla"]] and counted["cmaes"] == 1
    assert (runs / "carla_gamma0.5.npz").read_bytes() == fresh


class _Bar:
    def __init__(self):
        self.n, self.description = 0, ""

    def update(self, n):
        self.n += n

    def set_description(self, text):
        self.description = text


def test_the_progress_counts_every_engagement_and_names_only_the_groups_at_work():
    groups = [[SimpleNamespace(key="pgpe_gamma0.5"), SimpleNamespace(key="carla_gamma0.5")],
              [SimpleNamespace(key="cmaes_gamma0.5")]]
    bar = _Bar()
    progress = pipeline._GroupProgress(bar, groups, n_runs=3, n_epochs=10)
    progress.report(1, 4)
    assert bar.description == "cmaes_gamma0.5" and bar.n == 4 * 3
    progress.report(0, 5)
    assert bar.description == "cmaes_gamma0.5 | pgpe_gamma0.5, carla_gamma0.5" and bar.n == 12 + 5 * 6
    progress.done(1)  # CMA-ES ends: its last epochs are counted and its name goes
    assert bar.description == "pgpe_gamma0.5, carla_gamma0.5" and bar.n == 42 + 6 * 3
    progress.done(0)
    assert bar.n == 10 * 3 + 10 * 6
    pipeline._GroupProgress(None, groups, n_runs=3, n_epochs=10).done(0)  # no bar: nothing to do
