"""A LAMMPS error under ``mpirun -np 2`` ends both ranks with the LAMMPS message and exit status 2, never a
hang (issue 13, item 3).  Errors are provoked from the scene file (a physical blow-up) or injected by a
driver script that patches the deck or an observer before calling the CLI (no hook in the package)."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from granlammps.errors import ScenarioError

_LOCAL = Path(sys.executable).parent / "mpirun"
MPIRUN = str(_LOCAL) if _LOCAL.exists() else shutil.which("mpirun")
pytestmark = [pytest.mark.mpi, pytest.mark.skipif(MPIRUN is None, reason="no mpirun")]

SCENE = ('name = "blowup"\n[chain]\nn_beads = 10\nradius_m = 5e-3\nmaterial = "steel"\n'
         'impact_velocity_m_per_s = {v}\n[time]\nduration_s = 4e-4\n'
         '[[observe]]\nkind = "energy"\nevery = 40\n')
#: runs the CLI after appending $EXTRA (LAMMPS commands) to the deck, or, with $FAIL_RANK, after making the
#: energy observer raise on that rank only (the other rank then waits in the observer's allreduce)
DRIVER = '''
import dataclasses, os, sys
import granlammps.engines.lammps.runner as runner
extra = os.environ.get("EXTRA")
if extra:
    render = runner.render_deck
    def patched(*a, **k):
        deck = render(*a, **k)
        return dataclasses.replace(deck, setup=deck.setup + "\\n" + extra + "\\n")
    runner.render_deck = patched
if os.environ.get("FAIL_RANK"):
    energy = runner._Observer._energy
    def failing(self, *a):
        if self.comm.rank == int(os.environ["FAIL_RANK"]):
            raise RuntimeError("injected failure on one rank")
        return energy(self, *a)
    runner._Observer._energy = failing
from granlammps.cli import main
sys.exit(main(sys.argv[1:]))
'''


def mpirun(tmp_path: Path, velocity: float = 1.0, **env) -> subprocess.CompletedProcess:
    """``granlammps run`` of a 10-bead chain on LAMMPS under ``mpirun -np 2`` (through the driver)."""
    import os

    scene, driver = tmp_path / "s.toml", tmp_path / "driver.py"
    scene.write_text(SCENE.format(v=velocity))
    driver.write_text(DRIVER)
    cmd = [MPIRUN, "-np", "2", sys.executable, str(driver), "run", str(scene), "--engine", "lammps", "--out",
           str(tmp_path / "out"), "--quiet"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, env={**os.environ, **env})


def assert_lammps_error(proc, message: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith("granlammps: error")]
    assert lines and all("LAMMPS run 'blowup' failed: " in line and message in line for line in lines), proc.stderr


def test_a_blown_up_run_ends_both_ranks_with_the_lammps_message(tmp_path):
    # 1e20 m/s: after one chunk the chain spans more space than LAMMPS can bin (an error on every rank)
    from granlammps.scene.files import load_scene

    (tmp_path / "probe.toml").write_text(SCENE.format(v=1e20))
    try:
        load_scene(tmp_path / "probe.toml")
    except ScenarioError as exc:
        pytest.skip(f"the scene file refuses the blow-up now ({exc})")
    proc = mpirun(tmp_path, velocity=1e20)
    assert_lammps_error(proc, "ERROR: Domain too large for neighbor bins")
    assert proc.stderr.count("granlammps: error") == 1  # rank 0 reports an error every rank raised


def test_an_invalid_command_ends_both_ranks_with_status_2(tmp_path):
    proc = mpirun(tmp_path, EXTRA="not_a_command 1 2")
    assert_lammps_error(proc, "Unknown command: not_a_command 1 2")


def test_an_error_of_single_ranks_aborts_the_job_with_status_2(tmp_path):
    # "ERROR on proc N" (LAMMPS' error->one, MPIAbortException): the failing rank prints and calls MPI_Abort(2)
    proc = mpirun(tmp_path, EXTRA='variable x equal 1/0\nprint "${x}"')
    assert_lammps_error(proc, "Divide by 0 in variable formula")
    assert "ERROR on proc" in proc.stderr


def test_a_python_error_on_one_rank_does_not_hang_the_other(tmp_path):
    # before: rank 0 waited forever in the energy observer's allreduce; now rank 1 prints and aborts
    proc = mpirun(tmp_path, FAIL_RANK="1")
    assert proc.returncode == 1, proc.stderr
    assert "RuntimeError: injected failure on one rank" in proc.stderr
