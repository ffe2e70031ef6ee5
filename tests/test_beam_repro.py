"""The beam reproductions (SPEC.md §6) in quick mode: physics they must show, and the sweep's point store.

Measured values (in the comments) from /work/venv/bin/python, quick sizes of inputs/beam.toml.
"""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granlammps.reproduce import run_experiment
from granlammps.reproduce.beam import beam_system, linearised_modes, sphere_mass
from granlammps.scene.files import sizes

_LOCAL = Path(sys.executable).parent / "mpirun"
MPIRUN = str(_LOCAL) if _LOCAL.exists() else shutil.which("mpirun")


def _values(tmp_path, eid):
    folder = run_experiment(eid, "quick", tmp_path)
    return json.loads((folder / "result.json").read_text())["values"]


def test_linear_verify_quick(tmp_path):
    v = _values(tmp_path, "beam-linear-verify")
    # Q4 locks in shear: 59.517 Hz, 4.56 % above Euler-Bernoulli 56.923 Hz on the thesis' 100 x 6 mesh
    assert v["fem_first_mode_hz"] > v["euler_bernoulli_hz"]
    assert 0.03 < v["modal_rel_err"] < 0.06
    # Timoshenko lies below Euler-Bernoulli (measured -0.29 %); the mesh dependence is monotonic
    assert -0.01 < v["timoshenko_hz"] / v["euler_bernoulli_hz"] - 1 < 0
    by_mesh = list(v["first_mode_hz_by_mesh"].values())
    assert by_mesh == sorted(by_mesh, reverse=True) and by_mesh[-1] > v["euler_bernoulli_hz"]
    if v["vs_skfem_max_rel_diff"] is not None:
        assert v["vs_skfem_max_rel_diff"] < 1e-8                       # measured 6.1e-10 (static), 2.9e-10 (modes)
    # cantilever, harmonic tip load: Newmark (dt 2e-4 s) vs exact modal superposition, measured 1.3e-2
    assert v["cantilever_rel_diff"] < 0.05
    assert 1.0 < v["cantilever_first_mode_hz"] / v["cantilever_euler_bernoulli_hz"] < 1.04   # measured 1.020


def test_chain_verify_quick(tmp_path):
    v = _values(tmp_path, "beam-chain-verify")
    assert v["max_rel_diff"] < 1e-3                                     # measured 2.09e-4 at dt 5e-8 s
    assert 0.6 < v["peak_velocity_m_per_s"] < 0.75                      # measured 0.6816 m/s


def test_linear_sweep_peaks_at_the_first_mode_and_a_rerun_skips_its_points(tmp_path):
    v = _values(tmp_path, "beam-linear-sweep")
    # a 0.3 s undamped run peaks at the mesh's first mode (67.414 Hz on 50 x 2), to the 0.5 Hz refinement
    assert abs(v["peak_hz"] - v["fem_first_mode_hz"]) <= 0.25 + 1e-9
    # driven at the first mode the amplitude grows linearly at phi_c^2 F / (2 omega1): measured 145.32 vs
    # 145.97 /s (0.44 %: the other modes and dt)
    assert v["envelope_slope_dbar_per_s"] == pytest.approx(v["modal_resonance_slope_dbar_per_s"], rel=0.03)
    assert v["computed_here"] == v["points"] + 1 > 6                 # the sweep and the run at the mode
    again = _values(tmp_path, "beam-linear-sweep")
    assert again["computed_here"] == 0 and again["peak_hz"] == v["peak_hz"]


def test_sphere_mass_added_and_precompression_raises_the_linearised_mode():
    sz = sizes("beam", "quick")
    bare = beam_system(sz, 50, 2)
    D, L = sz["sphere_diameter_m"], sz["length_m"]
    per_dir = (L - L / 50) / D                  # L/D spheres, less the halves of the two end bars on clamped nodes
    for reading in ("on_beam", "in_channel"):
        s = beam_system(sz, 50, 2, reading)
        assert s.mass.sum() - bare.mass.sum() == pytest.approx(2 * per_dir * sphere_mass(sz, reading), rel=1e-12)
    assert sphere_mass(sz, "in_channel") / sphere_mass(sz, "on_beam") == pytest.approx(1 - 1200 / 7850)
    f = {r: linearised_modes(beam_system(sz, 50, 2, r))[0] for r in ("on_beam", "in_channel")}
    # heavier beam, lower mode: measured 54.18 (on_beam) < 55.71 (in_channel) < 67.41 Hz (bare)
    assert f["on_beam"] < f["in_channel"] < linearised_modes(bare)[0]
    up = [linearised_modes(beam_system(sz, 50, 2, "on_beam", d))[0] for d in (0.0, 1e-4, 3e-4, 5e-4)]
    assert np.all(np.diff(up) > 0)              # measured 54.18, 56.98, 58.87, 60.03 Hz


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.skipif(MPIRUN is None, reason="no mpirun")
def test_sweep_on_two_ranks_matches_one(tmp_path):
    """Rank r runs the points r::2; the gathered curve is the one-rank curve (measured 4.7 s wall)."""
    one = _values(tmp_path / "one", "beam-linear-sweep")
    cmd = [MPIRUN, "-np", "2", sys.executable, "-m", "granlammps.cli", "reproduce", "beam-linear-sweep", "--quick",
           "--out", str(tmp_path / "two")]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    two = json.loads((tmp_path / "two" / "beam-linear-sweep" / "result.json").read_text())["values"]
    assert two["ranks"] == 2 and two["computed_here"] == one["computed_here"] and two["points"] == one["points"]
    assert two["peak_hz"] == one["peak_hz"] and two["peak_dbar"] == one["peak_dbar"]    # bit-identical runs
