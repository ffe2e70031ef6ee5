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
