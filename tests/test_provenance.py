"""rlviz.provenance: every stored study records what wrote it."""

from pathlib import Path

import numpy as np
import pytest

from rlviz import provenance

DATA = Path(__file__).resolve().parents[1] / "lessons" / "data"


def test_the_record_names_the_versions_the_blas_kernel_and_the_cpu(monkeypatch):
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Sandybridge")
    record = provenance.machine_record()
    assert record["numpy"] == np.__version__
    assert "kernel" in record["blas"] and record["cpu"]
    assert record["OPENBLAS_CORETYPE"] == "Sandybridge"       # the setting a portability run used
    assert "written by rlviz" in provenance.describe(record)


def test_a_file_written_with_provenance_reads_it_back_and_an_older_one_says_so(tmp_path):
    np.savez(tmp_path / "new.npz", **provenance.with_provenance({"x": np.arange(3)}))
    np.savez(tmp_path / "old.npz", x=np.arange(3))
    assert provenance.read_provenance(tmp_path / "new.npz") == provenance.machine_record()
    assert provenance.read_provenance(tmp_path / "old.npz") is None
    assert provenance.describe(None) == "written before files recorded their machine"


@pytest.mark.parametrize("name", ["reproduction_summary.npz", "gamma_sweep.npz", "ablation.npz", "held_out.npz",
                                  "cmaes_seeds.npz"])
def test_every_stored_clutch_study_records_its_machine(name):
    record = provenance.read_provenance(DATA / name)
    assert record is not None, f"{name} was written without its provenance: regenerate it"
    assert {"rlviz", "numpy", "blas", "cpu"} <= set(record)
