"""Files of the reproduction: atomic writes, deterministic bytes, resumable pieces."""

import zipfile

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rlviz.reproduction import io as rio
from rlviz.reproduction.outputs import save_figure


def test_atomic_path_renames_only_on_success(tmp_path):
    target = tmp_path / "table.md"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with rio.atomic_path(target) as tmp:
            tmp.write_text("half of the new")
            raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.md"]
    with rio.atomic_path(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.md"]


def test_written_files_are_readable_by_others(tmp_path):
    path = rio.write_text(tmp_path / "a.md", "x")
    assert path.stat().st_mode & 0o777 == 0o644


def test_remove_stale_parts_removes_only_temporaries(tmp_path):
    (tmp_path / "runs").mkdir()
    stale = tmp_path / "runs" / ".pg_gamma0.5.npz.abc123.part"
    stale.write_bytes(b"half")
    keep = tmp_path / "runs" / "pg_gamma0.5.npz"
    keep.write_bytes(b"whole")
    assert rio.remove_stale_parts(tmp_path) == [stale]
    assert keep.exists() and not stale.exists()


def test_pieces_round_trip_and_check_their_settings(tmp_path):
    path = tmp_path / "pgpe.npz"
    arrays = {"returns": np.arange(6.0).reshape(3, 2), "engagement_time": np.array([[1.0, np.inf]])}
    settings = {"learner": "pgpe", "seed": 0, "gamma": 0.5}
    rio.save_piece(path, arrays, settings)
    loaded = rio.load_piece(path, dict(reversed(list(settings.items()))))  # key order does not matter
    np.testing.assert_array_equal(loaded["returns"], arrays["returns"])
    np.testing.assert_array_equal(loaded["engagement_time"], arrays["engagement_time"])
    assert rio.load_piece(path, dict(settings, seed=1)) is None
    assert rio.load_piece(tmp_path / "missing.npz", settings) is None


def test_a_truncated_piece_counts_as_missing(tmp_path):
    path = tmp_path / "pgpe.npz"
    rio.save_piece(path, {"returns": np.zeros((50, 5))}, {"seed": 0})
    path.write_bytes(path.read_bytes()[:40])
    assert rio.load_piece(path, {"seed": 0}) is None


def test_npz_files_are_byte_identical_and_carry_no_clock(tmp_path):
    arrays = {"b": np.arange(5), "a": np.linspace(0, 1, 7)}
    first = rio.save_arrays(tmp_path / "first.npz", arrays).read_bytes()
    second = rio.save_arrays(tmp_path / "second.npz", dict(reversed(list(arrays.items())))).read_bytes()
    assert first == second
    with zipfile.ZipFile(tmp_path / "first.npz") as archive:
        assert {info.date_time for info in archive.infolist()} == {(1980, 1, 1, 0, 0, 0)}
    np.testing.assert_array_equal(np.load(tmp_path / "first.npz")["b"], arrays["b"])


def test_save_piece_rejects_the_reserved_name(tmp_path):
    with pytest.raises(ValueError, match="reserved"):
        rio.save_piece(tmp_path / "p.npz", {"settings_json": np.zeros(1)}, {})


def test_save_piece_rejects_another_suffix(tmp_path):
    with pytest.raises(ValueError, match=".npz"):
        rio.save_piece(tmp_path / "p.npy", {"x": np.zeros(1)}, {})


def test_csv_columns_read_back(tmp_path):
    path = rio.write_csv(tmp_path / "runs.csv", {"epoch": np.arange(1, 4), "return": [0.5, 1 / 3, np.inf]},
                         formats={"epoch": "%d"})
    lines = path.read_text().splitlines()
    assert lines[0] == "epoch,return" and lines[1] == "1,0.5" and lines[3] == "3,inf"
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert abs(data[1, 1] - 1 / 3) < 1e-9


def test_csv_rejects_columns_of_different_lengths(tmp_path):
    with pytest.raises(ValueError, match="equal length"):
        rio.write_csv(tmp_path / "x.csv", {"a": [1, 2], "b": [1]})


def _figure():
    fig, ax = plt.subplots()
    ax.plot([0, 1, 2], [1, 0, 1], label="a line")
    ax.imshow(np.arange(12.0).reshape(3, 4), extent=(0, 2, 0, 1))
    ax.legend()
    return fig


@pytest.mark.parametrize("suffix", ["png", "svg"])
def test_figures_are_byte_identical(tmp_path, suffix):
    first = save_figure(_figure(), tmp_path / f"first.{suffix}").read_bytes()
    second = save_figure(_figure(), tmp_path / f"second.{suffix}").read_bytes()
    plt.close("all")
    assert first == second
    if suffix == "svg":
        assert b"<dc:date>" not in first


def test_save_figure_rejects_another_format(tmp_path):
    fig = _figure()
    with pytest.raises(ValueError, match="png or .svg"):
        save_figure(fig, tmp_path / "x.pdf")
    plt.close(fig)


def test_every_temporary_has_one_name_pattern_that_the_clean_up_finds(tmp_path):
    from rlviz.reproduction.io import atomic_folder, atomic_path, remove_stale_parts

    # As a run killed (SIGKILL) while writing leaves them: entered, never left.
    writers = [atomic_path(tmp_path / "table.md"), atomic_folder(tmp_path / "reproduction.rrd")]
    file_tmp, folder_tmp = (writer.__enter__() for writer in writers)
    (folder_tmp / "reproduction.rrd").write_bytes(b"half a recording")
    file_tmp.write_text("half a table")
    names = sorted([file_tmp.name, folder_tmp.name])
    assert all(name.startswith(".") and name.endswith(".part") for name in names)
    assert sorted(p.name for p in tmp_path.iterdir()) == names
    assert len(remove_stale_parts(tmp_path)) == 2 and list(tmp_path.iterdir()) == []


def test_a_lock_is_exclusive_names_its_holder_and_is_released(tmp_path):
    import os
    from rlviz.reproduction.io import FolderLocked, folder_lock

    with folder_lock(tmp_path):
        assert (tmp_path / ".rlviz.lock").read_text().strip() == str(os.getpid())
        with pytest.raises(FolderLocked, match=f"process {os.getpid()}"):
            with folder_lock(tmp_path):
                pass
    with folder_lock(tmp_path):  # free again
        pass
    assert list(tmp_path.iterdir()) == []
