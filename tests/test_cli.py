"""The command line, the catalog and the README's promises."""
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granlammps.reproduce import DESCRIPTIONS, listing, readme_block
from granlammps.results import load_results

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT.parent / "shared" / "SPEC.md"


def granlammps(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "granlammps.cli", *args], capture_output=True, text=True, cwd=cwd)


@pytest.mark.skipif(not SPEC.exists(), reason="shared/SPEC.md not beside the clone")
def test_catalog_lists_every_spec_experiment():
    ids = set(re.findall(r"^\| ([a-z0-9]+(?:-[a-z0-9]+)+) \|", SPEC.read_text(), flags=re.M))
    assert ids and ids <= set(DESCRIPTIONS)
    out = granlammps("reproduce", "--list").stdout
    for eid in DESCRIPTIONS:
        assert re.search(rf"^{re.escape(eid)}\s+(implemented|planned)\s", out, flags=re.M), eid


def test_readme_catalog_is_in_sync():
    assert readme_block() in (ROOT / "README.md").read_text(), (
        "README catalog is stale: run python -c 'from granlammps.reproduce import sync_readme; sync_readme(\"README.md\")'")
    assert "crosscheck-chain" in listing()


def test_readme_quick_start_is_what_ci_runs():
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"## Quick start.*?```bash\n(.*?)\n```.*?```bash\n(.*?)\n```", readme, flags=re.S)[0]
    demo, tests = blocks
    assert "granlammps demo" in demo and "python3.11 -m venv" in demo
    assert tests in (ROOT / ".ci" / "run").read_text()


def test_unknown_or_planned_experiment_exits_2(tmp_path):
    proc = granlammps("reproduce", "no-such-id", "--out", str(tmp_path))
    assert proc.returncode == 2 and "experiment id" in proc.stderr


def test_crosscheck_chain_quick(tmp_path):
    proc = granlammps("reproduce", "crosscheck-chain", "--quick", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    folder = tmp_path / "crosscheck-chain"
    doc = json.loads((folder / "result.json").read_text())
    assert doc["id"] == "crosscheck-chain" and doc["mode"] == "quick"
    v = doc["values"]
    assert v["n_beads"] >= 100
    assert v["max_rel_velocity_diff"] < 1e-3
    assert v["energy_rel_drift_lammps"] < 1e-6 and v["energy_rel_drift_chain"] < 1e-6
    # virial theorem for V ~ delta^{5/2}: time means 5/9 and 4/9 of the wave's energy (1 % allows the
    # few tenths of a percent left behind the wave in the struck beads)
    assert v["ke_mean_fraction"] == pytest.approx(5 / 9, rel=0.01)
    assert v["pe_mean_fraction"] == pytest.approx(4 / 9, rel=0.01)
    # Nesterenko's long-wave V_s = A F^{1/6} within a few percent for the discrete chain
    assert v["solitary_speed_m_per_s"] == pytest.approx(v["A_theory"] * v["solitary_force_N"] ** (1 / 6), rel=0.05)
    assert (folder / "data.h5").exists() and list(folder.glob("*.png"))
    assert doc["provenance"]["lammps"]["lammps_version"] and doc["provenance"]["chain"]["engine"] == "chain"


CHAIN = ('[chain]\nn_beads = 20\nradius_m = 5e-3\nmaterial = "steel"\nimpact_velocity_m_per_s = 1.0\n'
         '[time]\nduration_s = 2e-4\ndt_s = 5e-8\n')


def test_run_scene_file_both_engines(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text('name = "s"\n' + CHAIN + '[[observe]]\nkind = "velocity"\nparticles = [0, 10]\nevery = 20\n')
    for engine in ("chain", "lammps"):
        proc = granlammps("run", str(scene), "--engine", engine, "--out", str(tmp_path))
        assert proc.returncode == 0, proc.stderr
    res = {e: load_results(tmp_path / f"s.{e}.h5")["result"] for e in ("chain", "lammps")}
    v_c, v_l = res["chain"]["velocity"], res["lammps"]["velocity"]
    assert np.max(np.abs(v_c - v_l)) / np.max(np.abs(v_c)) < 1e-3
    assert (tmp_path / "s-lammps" / "in.s.lmp").exists()


@pytest.mark.parametrize("engine", ["chain", "lammps"])
def test_observe_tables_give_the_arrays_of_the_legacy_table(tmp_path, engine):
    legacy = ('[observables]\nevery = 20\npeak_every = 4\nvelocity_beads = [0, 10]\ncontact_forces = [5]\n'
              'energy = true\npeak_force = true\n')
    tables = ('[[observe]]\nkind = "velocity"\nparticles = [0, 10]\nevery = 20\n'
              '[[observe]]\nkind = "contact_force"\ncontacts = [5]\nevery = 20\n'
              '[[observe]]\nkind = "energy"\nevery = 20\n'
              '[[observe]]\nkind = "peak_force"\nevery = 4\n')
    for name, obs in (("legacy", legacy), ("tables", tables)):
        (tmp_path / f"{name}.toml").write_text(f'name = "{name}"\n' + CHAIN + obs)
        proc = granlammps("run", str(tmp_path / f"{name}.toml"), "--engine", engine, "--out", str(tmp_path))
        assert proc.returncode == 0, proc.stderr
    a, b = (load_results(tmp_path / f"{name}.{engine}.h5")["result"] for name in ("legacy", "tables"))
    assert set(a.arrays) == set(b.arrays) >= {"time", "velocity", "contact_force", "ke", "pe", "peak_force"}
    for name in a.arrays:
        assert np.array_equal(a[name], b[name]), name
    assert a.units == b.units


def test_bad_observe_table_exits_2_naming_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n' + CHAIN + '[[observe]]\nkind = "velocity"\nparticles = [0, 20]\nevery = 20\n')
    proc = granlammps("run", str(bad), "--out", str(tmp_path))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "observe.velocity.particles" in lines[0] and "[0, 19]" in lines[0], lines


def test_demo(tmp_path):
    proc = granlammps("demo", "--out", str(tmp_path / "d"))
    assert proc.returncode == 0, proc.stderr
    assert "figure:" in proc.stdout and (tmp_path / "d" / "demo.png").exists()
    res = load_results(tmp_path / "d" / "demo.h5")
    assert set(res) == {"chain", "lammps"}
    # the LAMMPS histories come from its dump through MDAnalysis
    v_c, v_l = res["chain"]["v_history"], res["lammps"]["v_history"]
    assert np.max(np.abs(v_c - v_l)) / np.max(np.abs(v_c)) < 1e-3


def test_run_ensemble_scene_file_stores_members_and_reuses_them(tmp_path):
    # a scene file with [randomness] and [ensemble]: every member runs (one batch), each is stored as it
    # finishes, and a second run of the same file finds them instead of integrating again
    scene = tmp_path / "e.toml"
    scene.write_text('name = "e"\nseed = 3\n' + CHAIN + '[randomness]\nprop = "mass"\neps = 0.5\nfirst = 5\n'
                     '[ensemble]\nrealizations = 3\n[[observe]]\nkind = "peak_force"\nevery = 1\n')
    first = granlammps("run", str(scene), "--out", str(tmp_path))
    assert first.returncode == 0, first.stderr
    assert "3 members" in first.stdout
    members = sorted((tmp_path / "e-members").glob("*.h5"))
    assert len(members) == 3
    stamp = [m.stat().st_mtime_ns for m in members]
    second = granlammps("run", str(scene), "--out", str(tmp_path))
    assert second.returncode == 0 and [m.stat().st_mtime_ns for m in members] == stamp
    pf = load_results(tmp_path / "e.chain.h5")["result"]["peak_force"]
    assert pf.shape == (3, 20)
    # the ordered beads 0..2 peak before anything reflected from the random part (beads 5..) comes back:
    # alike to round-off (measured 2.1e-14 at bead 2, from the precursor every Hertz contact transmits)
    assert np.allclose(pf[:, :3], pf[0, :3], rtol=2e-13, atol=0)
    assert not np.array_equal(pf[0, 10:], pf[1, 10:])  # random beads: members differ


@pytest.mark.parametrize("text, parsed", [("4", 4), ("4,0.6=15", {None: 4, 0.6: 15}), ("0.6=15", {0.6: 15}),
                                          ("1,0=1,0.2=3", {None: 1, 0.0: 1, 0.2: 3})])
def test_realizations_option_per_eps(text, parsed):
    from granlammps.reproduce import Context, parse_realizations

    assert parse_realizations(text) == parsed
    ctx = Context(id="x", mode="quick", seed=1, out=Path("."), realizations=parsed)
    default = parsed.get(None) if isinstance(parsed, dict) else parsed
    assert ctx.realizations_of(0.6) == (parsed[0.6] if isinstance(parsed, dict) and 0.6 in parsed else default)
    assert ctx.realizations_of(0.4) == default  # not listed: the default (None: the sizes file's)


@pytest.mark.parametrize("text", ["0", "four", "4,0.6=0", "4,1.2=3", "4,0.6=15,0.6=3", "4,5", "", "4,=3"])
def test_bad_realizations_exit_2_naming_the_option(tmp_path, text):
    proc = granlammps("reproduce", "sq2d-ke", "--realizations", text, "--out", str(tmp_path))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "--realizations" in proc.stderr and "4,0.6=15" in proc.stderr, proc.stderr
