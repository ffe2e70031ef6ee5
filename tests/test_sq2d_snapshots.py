"""sq2d-snapshots, sq2d-silent, sq2d-ke in --quick mode (40 x 40 packing, LAMMPS): physics of the
force maps, the diagonal profiles and the ensemble kinetic energy.

One module-scoped --out: sq2d-silent reuses the force-map runs of sq2d-snapshots (same observers,
ensemble store); sq2d-ke runs one realization per eps (--realizations 1) to keep the suite short.
"""
import json

import numpy as np
import pytest

pytest.importorskip("lammps")

from granlammps.analysis.ensemble_energy import VIRIAL_SHARE  # noqa: E402
from granlammps.reproduce import run_experiment  # noqa: E402

IDS = ("sq2d-snapshots", "sq2d-silent", "sq2d-ke")


@pytest.fixture(scope="module")
def out(sq2d_out):
    root = sq2d_out
    docs = {}
    for eid in IDS:
        folder = run_experiment(eid, "quick", root, realizations=1 if eid == "sq2d-ke" else None)
        docs[eid] = json.loads((folder / "result.json").read_text())
        assert (folder / f"{eid}.png").exists()
    return root, docs


def test_snapshots_eps0_fourfold_symmetric_and_random_not(out):
    v = out[1]["sq2d-snapshots"]["values"]
    assert v["quadrant_asymmetry"]["0"] < 1e-12  # measured 1.9e-16
    assert v["quadrant_asymmetry"]["0.6"] > 0.1  # measured 0.59: each quadrant its own masses
    assert v["eps"] == [0.0, 0.2, 0.6, 0.8]


def test_snapshots_dump_reads_back_and_front_position(out):
    root, docs = out
    v = docs["sq2d-snapshots"]["values"]
    for eps in ("0", "0.2", "0.6", "0.8"):
        assert (root / "sq2d-runs" / f"eps{eps}" / "member-0000" / "forces.dump").exists()
        assert v["dump_readback_max_rel_diff"][eps] < 1e-12  # measured 0: %.17g text round-trips
        assert v["energy_rel_drift"][eps] < 2e-4  # measured 2e-6 .. 1.6e-5
        # the front reaches the edge (first along the axes, ~620 m/s) after ~0.3 ms of the 0.6 ms run
        assert 2.0e-4 < v["boundary_time_s"][eps] < 4.0e-4  # measured 2.97e-4 .. 3.16e-4
        # leading pulse at t = 0.3 ms on big sphere ~10 of 20 along the diagonal (~500 m/s)
        assert 8 <= v["lead_big_sphere_diagonal"][eps] <= 12  # measured 10 .. 10.25


def test_silent_pulse_moves_out_and_randomness_fills_the_silent_region(out):
    v = out[1]["sq2d-silent"]["values"]
    taus = [f"{t:g}" for t in v["tau"]]
    assert v["tau_scale"] == pytest.approx(0.24)
    for eps in ("0", "0.6"):
        lead = [v["lead_big_sphere"][eps][t] for t in taus]
        assert np.all(np.diff(lead) > 0)  # measured 8, 12, 16, 19 (eps 0)
    f0 = [v["lead_force_N"]["0"][t] for t in taus[:3]]
    assert np.all(np.diff(f0) < 0)  # ordered: the leading pulse decays along 45 deg (42, 38, 35 N)
    ext = v["silent_extent_big_spheres"]
    # before the pulse reaches the corner (first three tau): ordered 4, 9, 8 big spheres; eps 0.6: 2.5, 2.25, 3
    # (scattered waves behind the pulse stay above 20 % of it)
    e0 = np.mean([ext["0"][t] for t in taus[:3]])
    e6 = np.mean([ext["0.6"][t] for t in taus[:3]])
    assert e0 > e6 + 1.5
    assert all(v["silent_extent_big_spheres_stderr"]["0"][t] < 1e-12 for t in taus)  # four identical quadrants


def test_ke_time_mean_is_the_virial_share(out):
    v = out[1]["sq2d-ke"]["values"]
    for eps, m in v["ke_mean"].items():
        assert 0.0 < m < 1.0
        # 5/9 plus the virial term (2/9) dG / (C dt) of the expanding packing: measured +0.015 .. +0.028
        assert VIRIAL_SHARE - 0.01 < m < VIRIAL_SHARE + 0.06
        lo, hi = v["ke_window_s"][eps]
        assert hi == pytest.approx(v["boundary_time_s"][eps])
        assert v["energy_rel_drift"][eps] < 2e-4
    assert v["ke_mean"]["0.8"] > v["ke_mean"]["0"]  # measured 0.583 vs 0.570 (1 realization; 0.584 with 2)
