"""Two MPI ranks give the same LAMMPS result as one, and only rank 0 writes."""
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granlammps.results import Result

MPIRUN = Path(sys.executable).parent / "mpirun"
SCENE = ('name = "mpi"\n[chain]\nn_beads = 60\nradius_m = 5e-3\nmaterial = "steel"\nimpact_velocity_m_per_s = 1.0\n'
         '[time]\nduration_s = 4e-4\ndt_s = 5e-8\n'
         '[[observe]]\nkind = "velocity"\nparticles = [0, 20, 40]\nevery = 40\n'
         '[[observe]]\nkind = "contact_force"\ncontacts = [30]\nevery = 40\n'
         '[[observe]]\nkind = "peak_force"\nevery = 40\n'
         '[[observe]]\nkind = "energy"\nevery = 40\n')


@pytest.mark.mpi
@pytest.mark.skipif(not MPIRUN.exists() and shutil.which("mpirun") is None, reason="no mpirun")
def test_two_ranks_match_one(tmp_path):
    scene = tmp_path / "mpi.toml"
    scene.write_text(SCENE)
    mpirun = str(MPIRUN) if MPIRUN.exists() else shutil.which("mpirun")
    cli = [sys.executable, "-m", "granlammps.cli", "run", str(scene), "--engine", "lammps"]
    one = subprocess.run(cli + ["--out", str(tmp_path / "one")], capture_output=True, text=True)
    two = subprocess.run([mpirun, "-np", "2"] + cli + ["--out", str(tmp_path / "two")],
                         capture_output=True, text=True, timeout=600)
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    assert two.stdout.count("result:") == 1  # rank 0 alone reports and writes
    a, b = Result.load(tmp_path / "one" / "mpi.lammps.h5"), Result.load(tmp_path / "two" / "mpi.lammps.h5")
    assert a.provenance["ranks"] == 1 and b.provenance["ranks"] == 2
    for name in a.arrays:
        scale = max(np.max(np.abs(a[name])), 1e-300)
        assert np.max(np.abs(a[name] - b[name])) / scale < 1e-9, name


@pytest.mark.mpi
@pytest.mark.skipif(not MPIRUN.exists() and shutil.which("mpirun") is None, reason="no mpirun")
def test_reproduction_on_two_ranks_writes_the_same_values(tmp_path):
    import json

    mpirun = str(MPIRUN) if MPIRUN.exists() else shutil.which("mpirun")
    cli = [sys.executable, "-m", "granlammps.cli", "reproduce", "dimer-equivalence", "--quick"]
    one = subprocess.run(cli + ["--out", str(tmp_path / "one")], capture_output=True, text=True)
    two = subprocess.run([mpirun, "-np", "2"] + cli + ["--out", str(tmp_path / "two")],
                         capture_output=True, text=True, timeout=600)
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    a, b = (json.loads((tmp_path / d / "dimer-equivalence" / "result.json").read_text()) for d in ("one", "two"))
    assert b["provenance"]["lammps"]["ranks"] == 2
    for key, val in a["values"].items():
        assert b["values"][key] == pytest.approx(val, rel=1e-9, abs=1e-300), key


ENSEMBLE = ('name = "ens"\nseed = 4\n[packing]\nlattice = "hexagonal_2d"\nn_layers = 6\nR = 5e-3\n'
            '[impact]\nspeed_m_per_s = 1.0\n[randomness]\neps = 0.5\n[time]\nduration_s = 3e-5\ndt_s = 2.5e-8\n'
            '[ensemble]\nrealizations = 2\n'
            '[[observe]]\nkind = "layer_velocity"\nlayers = [0, 3, 5]\nevery = 40\n'
            '[[observe]]\nkind = "energy"\nevery = 40\n')


@pytest.mark.mpi
@pytest.mark.skipif(not MPIRUN.exists() and shutil.which("mpirun") is None, reason="no mpirun")
def test_lammps_ensemble_on_two_ranks_stores_members_once(tmp_path):
    # members run in turn on both ranks; rank 0 alone writes each member's file; a rerun on two ranks
    # finds them all (no LAMMPS run) and gives the same arrays as one rank
    scene = tmp_path / "ens.toml"
    scene.write_text(ENSEMBLE)
    mpirun = str(MPIRUN) if MPIRUN.exists() else shutil.which("mpirun")
    cli = [sys.executable, "-m", "granlammps.cli", "run", str(scene), "--engine", "lammps"]
    one = subprocess.run(cli + ["--out", str(tmp_path / "one")], capture_output=True, text=True)
    two = subprocess.run([mpirun, "-np", "2"] + cli + ["--out", str(tmp_path / "two")],
                         capture_output=True, text=True, timeout=600)
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    members = sorted((tmp_path / "two" / "ens-members").glob("*.h5"))
    assert len(members) == 2
    stamp = [m.stat().st_mtime_ns for m in members]
    again = subprocess.run([mpirun, "-np", "2"] + cli + ["--out", str(tmp_path / "two")],
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert [m.stat().st_mtime_ns for m in members] == stamp
    a, b = Result.load(tmp_path / "one" / "ens.lammps.h5"), Result.load(tmp_path / "two" / "ens.lammps.h5")
    assert a["layer_velocity"].shape[0] == 2
    for name in a.arrays:
        scale = max(np.max(np.abs(a[name])), 1e-300)
        assert np.max(np.abs(a[name] - b[name])) / scale < 1e-9, name


@pytest.mark.mpi
@pytest.mark.skipif(not MPIRUN.exists() and shutil.which("mpirun") is None, reason="no mpirun")
def test_groups_of_one_rank_run_two_members_at_once_and_restart_only_what_is_missing(tmp_path):
    # mpirun -np 2 --group-size 1: two LAMMPS runs at the same time (one per rank), the same ensemble as
    # one rank running both (bit for bit: each member runs on one rank either way); then an
    # interrupted ensemble (a member file lost) reruns that member only
    scene = tmp_path / "ens.toml"
    scene.write_text(ENSEMBLE.replace("realizations = 2", "realizations = 3"))
    mpirun = str(MPIRUN) if MPIRUN.exists() else shutil.which("mpirun")
    cli = [sys.executable, "-m", "granlammps.cli", "run", str(scene), "--engine", "lammps"]
    one = subprocess.run(cli + ["--out", str(tmp_path / "one")], capture_output=True, text=True)
    two = subprocess.run([mpirun, "-np", "2"] + cli + ["--out", str(tmp_path / "two"), "--group-size", "1"],
                         capture_output=True, text=True, timeout=600)
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    a, b = Result.load(tmp_path / "one" / "ens.lammps.h5"), Result.load(tmp_path / "two" / "ens.lammps.h5")
    assert b["layer_velocity"].shape[0] == 3
    for name in a.arrays:
        assert np.array_equal(a[name], b[name]), name
    members = sorted((tmp_path / "two" / "ens-members").glob("*.h5"))
    assert len(members) == 3
    stamp = {m.name: m.stat().st_mtime_ns for m in members}
    members[1].unlink()
    again = subprocess.run([mpirun, "-np", "2"] + cli + ["--out", str(tmp_path / "two"), "--group-size", "1"],
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    after = {m.name: m.stat().st_mtime_ns for m in sorted((tmp_path / "two" / "ens-members").glob("*.h5"))}
    assert set(after) == set(stamp)
    assert [n for n in after if after[n] != stamp[n]] == [members[1].name]  # only the lost member ran again
    c = Result.load(tmp_path / "two" / "ens.lammps.h5")
    assert np.array_equal(c["layer_velocity"], a["layer_velocity"])
    bad = subprocess.run([mpirun, "-np", "2"] + cli + ["--out", str(tmp_path / "bad"), "--group-size", "3"],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "group_size" in bad.stderr
