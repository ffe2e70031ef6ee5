"""Result <-> HDF5 round trip: bit-for-bit arrays, provenance, atomic writes."""
import h5py
import numpy as np
import pytest

from granlammps.engines import run
from granlammps.observe import ContactForce, Energy, Every, ParticleVelocity, PeakForce, PeakKE, Snapshot
from granlammps.results import Result, load_results, save_results
from granlammps.scene.chain import ChainScene


@pytest.fixture(scope="module")
def result():
    obs = (ParticleVelocity(Every(5), particles=(0, 3)), ContactForce(Every(5), contacts=(1,)), PeakForce(Every(1)),
           PeakKE(Every(1)), Energy(Every(5)), Snapshot(Every(5)))
    return run(ChainScene.uniform(8, duration=2e-5, dt=1e-7, observers=obs, seed=7), "chain")


def test_round_trip_is_lossless(result, tmp_path):
    path = result.save(tmp_path / "r.h5")
    back = Result.load(path)
    assert back.engine == result.engine and back.scene == result.scene
    assert back.provenance == result.provenance
    assert set(back.arrays) == set(result.arrays)
    for name, arr in result.arrays.items():
        assert back[name].dtype == arr.dtype and np.array_equal(back[name], arr), name
    # every array carries its observer's units as the dataset's ``units`` attribute
    assert {n: back.units[n] for n in back.arrays} == {n: result.units[n] for n in result.arrays}
    assert result.units["velocity"] == "m/s" and result.units["time"] == "s"


def test_provenance_fields(result):
    prov = result.provenance
    for key in ("granlammps_version", "engine", "dt_s", "steps", "wall_s", "ranks", "seed"):
        assert key in prov
    assert prov["dt_s"] == 1e-7 and prov["steps"] == 200 and prov["seed"] == 7 and prov["ranks"] == 1


def test_several_results_in_one_file_and_no_temporary_left(result, tmp_path):
    save_results(tmp_path / "two.h5", {"a": result, "b": result}, attrs={"values": {"x": 1.5}})
    assert sorted(load_results(tmp_path / "two.h5")) == ["a", "b"]
    assert [p.name for p in tmp_path.iterdir()] == ["two.h5"]
    with pytest.raises(ValueError, match="name="):
        Result.load(tmp_path / "two.h5")


def test_failed_write_keeps_the_old_file(result, tmp_path):
    path = result.save(tmp_path / "r.h5")
    before = path.read_bytes()
    bad = Result(engine="chain", scene="x", arrays={"obj": np.array([object()])}, provenance={})
    with pytest.raises(Exception):
        bad.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.h5"]


def test_foreign_hdf5_is_refused(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as h5:
        h5["x"] = 1
    with pytest.raises(ValueError, match="not a granlammps result"):
        Result.load(tmp_path / "other.h5")
