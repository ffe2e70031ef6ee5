"""Two MPI ranks give the same LAMMPS result as one, and only rank 0 writes."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granlammps.results import Result

_LOCAL = Path(sys.executable).parent / "mpirun"
MPIRUN = str(_LOCAL) if _LOCAL.exists() else shutil.which("mpirun")
pytestmark = [pytest.mark.mpi, pytest.mark.skipif(MPIRUN is None, reason="no mpirun")]

SCENE = ('name = "mpi"\n[chain]\nn_beads = 60\nradius_m = 5e-3\nmaterial = "steel"\nimpact_velocity_m_per_s = 1.0\n'
         '[time]\nduration_s = 4e-4\ndt_s = 5e-8\n'
         '[[observe]]\nkind = "velocity"\nparticles = [0, 20, 40]\nevery = 40\n'
         '[[observe]]\nkind = "contact_force"\ncontacts = [30]\nevery = 40\n'
         '[[observe]]\nkind = "peak_force"\nevery = 40\n'
         '[[observe]]\nkind = "energy"\nevery = 40\n')
ENSEMBLE = ('name = "ens"\nseed = 4\n[packing]\nlattice = "hexagonal_2d"\nn_layers = 6\nR = 5e-3\n'
            '[impact]\nspeed_m_per_s = 1.0\n[randomness]\neps = 0.5\n[time]\nduration_s = 3e-5\ndt_s = 2.5e-8\n'
            '[ensemble]\nrealizations = 2\n'
            '[[observe]]\nkind = "layer_velocity"\nlayers = [0, 3, 5]\nevery = 40\n'
            '[[observe]]\nkind = "energy"\nevery = 40\n')


def granlammps(*args, ranks: int = 1) -> subprocess.CompletedProcess:
    """``granlammps ARGS`` on ``ranks`` MPI ranks (plain process for one)."""
    cli = [sys.executable, "-m", "granlammps.cli", *map(str, args)]
    cmd = cli if ranks == 1 else [MPIRUN, "-np", str(ranks), *cli]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


def run_scene(text: str, out: Path, ranks: int = 1, *extra) -> subprocess.CompletedProcess:
    scene = out.parent / f"{out.name}.toml"
    scene.write_text(text)
    proc = granlammps("run", scene, "--engine", "lammps", "--out", out, *extra, ranks=ranks)
    assert proc.returncode == 0, proc.stderr
    return proc


def assert_same_arrays(a: Result, b: Result, rel: float = 1e-9) -> None:
    for name in a.arrays:
        scale = max(np.max(np.abs(a[name])), 1e-300)
        assert np.max(np.abs(a[name] - b[name])) / scale <= rel, name


def stamps(folder: Path) -> dict:
    return {m.name: m.stat().st_mtime_ns for m in sorted(folder.glob("*.h5"))}


def test_two_ranks_match_one(tmp_path):
    run_scene(SCENE, tmp_path / "one")
    two = run_scene(SCENE, tmp_path / "two", 2)
    assert two.stdout.count("result:") == 1  # rank 0 alone reports and writes
    a, b = Result.load(tmp_path / "one" / "mpi.lammps.h5"), Result.load(tmp_path / "two" / "mpi.lammps.h5")
    assert a.provenance["ranks"] == 1 and b.provenance["ranks"] == 2
    assert_same_arrays(a, b)


def test_reproduction_on_two_ranks_writes_the_same_values(tmp_path):
    for out, ranks in (("one", 1), ("two", 2)):
        proc = granlammps("reproduce", "dimer-equivalence", "--quick", "--out", tmp_path / out, ranks=ranks)
        assert proc.returncode == 0, proc.stderr
    a, b = (json.loads((tmp_path / d / "dimer-equivalence" / "result.json").read_text()) for d in ("one", "two"))
    assert b["provenance"]["lammps"]["ranks"] == 2
    for key, val in a["values"].items():
        assert b["values"][key] == pytest.approx(val, rel=1e-9, abs=1e-300), key


def test_lammps_ensemble_on_two_ranks_stores_members_once(tmp_path):
    # members run in turn on both ranks; rank 0 alone writes each member's file; a rerun on two ranks
    # finds them all (no LAMMPS run) and gives the same arrays as one rank
    run_scene(ENSEMBLE, tmp_path / "one")
    run_scene(ENSEMBLE, tmp_path / "two", 2)
    before = stamps(tmp_path / "two" / "ens-members")
    assert len(before) == 2
    run_scene(ENSEMBLE, tmp_path / "two", 2)
    assert stamps(tmp_path / "two" / "ens-members") == before
    a, b = Result.load(tmp_path / "one" / "ens.lammps.h5"), Result.load(tmp_path / "two" / "ens.lammps.h5")
    assert a["layer_velocity"].shape[0] == 2
    assert_same_arrays(a, b)


def test_groups_of_one_rank_run_two_members_at_once_and_restart_only_what_is_missing(tmp_path):
    # mpirun -np 2 --group-size 1: two LAMMPS runs at the same time (one per rank), the same ensemble as
    # one rank running both (bit for bit: each member runs on one rank either way); then an
    # interrupted ensemble (a member file lost) reruns that member only
    three = ENSEMBLE.replace("realizations = 2", "realizations = 3")
    run_scene(three, tmp_path / "one")
    run_scene(three, tmp_path / "two", 2, "--group-size", "1")
    a, b = Result.load(tmp_path / "one" / "ens.lammps.h5"), Result.load(tmp_path / "two" / "ens.lammps.h5")
    assert b["layer_velocity"].shape[0] == 3
    assert_same_arrays(a, b, rel=0.0)
    members = tmp_path / "two" / "ens-members"
    before = stamps(members)
    lost = sorted(before)[1]
    (members / lost).unlink()
    run_scene(three, tmp_path / "two", 2, "--group-size", "1")
    after = stamps(members)
    assert set(after) == set(before)
    assert [n for n in after if after[n] != before[n]] == [lost]  # only the lost member ran again
    assert np.array_equal(Result.load(tmp_path / "two" / "ens.lammps.h5")["layer_velocity"], a["layer_velocity"])
    (tmp_path / "bad.toml").write_text(three)
    bad = granlammps("run", tmp_path / "bad.toml", "--engine", "lammps", "--out", tmp_path / "bad", "--group-size", 3,
                     ranks=2)
    assert bad.returncode == 2 and "group_size" in bad.stderr


def test_dimer_map_split_over_two_ranks_gives_the_one_rank_map(tmp_path):
    # the ranks share the grid's batches, then the brackets (dimer_map's two phases); gathered, the map is
    # the one rank's, number for number (each chain's peaks depend on its own eps only), and only rank 0 writes
    for out, ranks in (("one", 1), ("two", 2)):
        proc = granlammps("reproduce", "dimer-sw-map", "--quick", "--out", tmp_path / out, ranks=ranks)
        assert proc.returncode == 0, proc.stderr
    a, b = (json.loads((tmp_path / d / "dimer-sw-map" / "result.json").read_text())["values"] for d in ("one", "two"))
    assert b["ranks"] == 2 and a["ranks"] == 1
    assert b["sw_eps_by_alpha"] == a["sw_eps_by_alpha"] and b["chains_integrated"] == a["chains_integrated"]
