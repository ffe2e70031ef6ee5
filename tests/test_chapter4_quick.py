"""Every chapter-4 reproduction (plane waves, oblique impact, two-layer model) end to end in --quick mode:
its values against the theory the module states.  Measured values (seed-free: LAMMPS on one rank and the
chain engine are deterministic) are in the comments; bounds are ~10x the measured difference from the
closed form, or, where the discrete chain departs from a long-wave constant, ~10x the spread of that
departure around its measured value.  Wall times (2 shared cores, one --out for the module): plane-equivalence
19 s, plane-speed-force 13 s (plane-normalized then 1.5 s), angular-speed-force 19 s, angular-amplitude 9 s,
the others 2-5 s."""
import json
import math

import mpi4py  # noqa: F401  (LAMMPS' MPI before lammps is imported)
import numpy as np
import pytest

from granlammps.reproduce import run_experiment

pytest.importorskip("lammps")

#: n_c and h / 2R of the packings under normal impact, in closed form (hex 2D at 60 deg; FCC, HCP close-packed
#: layers; BCC (001), contacts at 54.7 deg); the 1D chain is (1, 1)
GEOMETRY = {"chain": (1, 1.0), "hex2d": (2, math.sqrt(3) / 2), "fcc": (3, math.sqrt(2 / 3)),
            "hcp": (3, math.sqrt(2 / 3)), "bcc": (4, 1 / math.sqrt(3))}
B_HAT = 4 / math.sqrt(5)  # B of (4.10) in the units (4.13)
#: the discrete solitary wave against the long-wave constant B: V_sim / V_B = 1.0123 for every packing (README)
DISCRETE = 1.0123
H_HEX = math.sqrt(3) * 5e-3  # [m] spacing of the hexagonal packing's layers, sqrt(3) R (R = 5 mm)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """values of a chapter-4 id in --quick mode; one --out for the module (ids share their LAMMPS runs)."""
    out, docs = tmp_path_factory.mktemp("chapter4"), {}

    def values(eid):
        if eid not in docs:
            folder = run_experiment(eid, "quick", out)
            doc = json.loads((folder / "result.json").read_text())
            assert doc["id"] == eid and doc["mode"] == "quick" and list(folder.glob("*.png"))
            docs[eid] = doc["values"]
        return docs[eid]

    return values


def test_plane_equivalence(quick):
    v = quick("plane-equivalence")
    for name in ("hex2d", "fcc", "hcp", "bcc"):
        n_c, h = GEOMETRY[name]
        assert v["n_c"][name] == n_c and v["h_over_2R"][name] == pytest.approx(h, rel=1e-12)
        assert v["f"][name] == pytest.approx(n_c * h**2.5, rel=1e-12)
        # the exact-geometry chain leaves only velocity Verlet's O(dt^2) error: 3.3e-6 .. 6.1e-6, order 2.0006 .. 2.0012
        assert v["max_rel_diff_exact"][name] < 6e-5
        assert v["exact_dt_order"][name] == pytest.approx(2.0, abs=0.012)
        # the small-displacement chain (4.3): speed and peak within 1e-3 (measured 1.4e-4 .. 6.6e-4)
        assert abs(v["speed_rel_diff"][name]) < 1e-3 and abs(v["peak_rel_diff"][name]) < 1e-3
        assert v["energy_rel_drift"][name] < 1e-6  # 4.8e-7 .. 7.6e-7
    # the neglected terms ~ tan^2(phi) du/R are largest for BCC (tan^2 = 2) and scale as v^0.8 (measured 0.7995)
    assert v["max_rel_diff"]["bcc"] == max(v["max_rel_diff"].values())
    assert v["bcc_diff_exponent"] == pytest.approx(0.8, abs=0.005)
    # HCP and FCC have the same layer chain under normal impact (measured 1.5e-8: LAMMPS' summation order)
    assert v["max_rel_diff"]["hcp"] == pytest.approx(v["max_rel_diff"]["fcc"], rel=2e-7)
    assert v["spheres"] == {"hex2d": 80, "fcc": 320, "hcp": 320, "bcc": 160}


def _check_speed_force(v):
    for name, (n_c, h) in GEOMETRY.items():
        assert v["coeff_derived"][name] == pytest.approx(math.sqrt(n_c) * h**2 * B_HAT, rel=1e-12)
        # V ~ F^(1/6): the log-log slope of the three speeds (measured 0.16649 .. 0.16667)
        slope = np.polyfit(np.log(v["F_hat"][name]), np.log(v["V_hat"][name]), 1)[0]
        assert slope == pytest.approx(1 / 6, rel=0.01) and v["exponent_sim"][name] == pytest.approx(slope, rel=1e-6)
        # measured 1.01204 (bcc) .. 1.01234 (chain)
        assert v["coeff_sim_over_derived"][name] == pytest.approx(DISCRETE, abs=0.001)
    assert v["hcp_over_fcc"] == pytest.approx(1.0, abs=1e-10)  # measured 5e-12
    # the thesis' BCC constant (factor 1) is not the simulated one (factor 2/3)
    assert v["coeff_sim"]["bcc"] / v["coeff_thesis"]["bcc"] == pytest.approx(2 / 3 * DISCRETE, rel=1e-3)
    assert v["energy_rel_drift_max"] < 1e-6 and v["momentum_rel_drift_max"] < 1e-12  # 7.7e-7, 2.2e-14


def test_plane_speed_force(quick):
    _check_speed_force(quick("plane-speed-force"))


def test_plane_normalized(quick):
    """Divided by n_c^(1/2) h^2 every packing collapses on B_hat F^(1/6), all 1.23 % above it (measured 0.012342)."""
    v = quick("plane-normalized")
    _check_speed_force(v)
    assert v["collapse_max_rel_spread"] == pytest.approx(DISCRETE - 1, abs=0.001)
    for name, (n_c, h) in GEOMETRY.items():
        collapsed = np.array(v["V_hat"][name]) / (math.sqrt(n_c) * h**2 * B_HAT * np.array(v["F_hat"][name]) ** (1 / 6))
        np.testing.assert_allclose(collapsed, DISCRETE, atol=0.001)


def test_angular_contacts(quick):
    """theta = 60: contact II carries the first collision (peaks 62 and 227 N); I and II agree within 5 % from
    layer 8 on (README) and converge to one amplitude."""
    v = quick("angular-contacts")
    assert v["peak_II"][0] > 3 * v["peak_I"][0]
    assert v["peak_I"][0] == pytest.approx(62.2, abs=0.1) and v["peak_II"][0] == pytest.approx(226.6, abs=0.1)
    assert v["equal_from_layer"] == 8
    pI, pII = np.array(v["peak_I_all"]), np.array(v["peak_II_all"])
    assert np.all(np.diff(pI[:20]) > 0) and np.all(np.diff(pII[:20]) < 0)  # I grows, II falls towards each other
    assert np.max(np.abs(pI[8:-3] - pII[8:-3]) / pII[8:-3]) < 0.05


def test_angular_shear_velocity(quick):
    """The impacted layer moves at v cos(60) = 0.5 m/s along x; the shear peak decays exponentially over
    layers 1-7 (r = 44.0 1/m, README), then in linear regimes R2-R4 with boundaries 8, 16, 26."""
    v = quick("angular-shear-velocity")
    assert v["peak_vx_m_per_s"][0] == pytest.approx(0.5, rel=1e-12)
    assert v["r1_layers"] == [1, 7] and v["regime_boundaries"] == [8, 16, 26]
    assert v["r1_decay_rate_per_m"] == pytest.approx(43.98, abs=0.02)
    assert v["r1_ratio_per_layer"] == pytest.approx(math.exp(-v["r1_decay_rate_per_m"] * H_HEX), rel=1e-12)
    assert all(s < 0 for s in v["linear_slopes_m_per_s_per_m"])
    peaks = np.array(v["peak_vx_m_per_s"])
    rate = -np.polyfit(np.arange(1, 8) * H_HEX, np.log(peaks[1:8]), 1)[0]
    assert rate == pytest.approx(v["r1_decay_rate_per_m"], rel=1e-9)


def test_angular_speed_force(quick):
    """At every angle the wavefront follows the normal impact's V = c F^(1/6), c 1.0123 x the derived one
    (measured 1.01232 .. 1.01243)."""
    v = quick("angular-speed-force")
    assert v["coeff_derived_normal"] == pytest.approx(math.sqrt(2) * 0.75 * B_HAT, rel=1e-12)
    ratios = list(v["coeff_sim_over_derived"].values())
    assert ratios == pytest.approx([DISCRETE] * len(ratios), abs=0.001)
    assert max(ratios) - min(ratios) < 1e-3  # measured 1.1e-4
    for k in v["V_hat"]:
        slope = np.polyfit(np.log(v["F_hat"][k]), np.log(v["V_hat"][k]), 1)[0]
        assert slope == pytest.approx(1 / 6, rel=0.01), k


def test_angular_amplitude(quick):
    """(4.17) [cos^2(60 - theta)]^(3/5) bounds F_m(theta)/F_m0 for theta <= 30; at the first layer pair the bound
    is reached (measured within 1.2e-3)."""
    v = quick("angular-amplitude")
    th = np.radians(v["theta_deg"])
    np.testing.assert_allclose(v["ratio_pred"], (np.cos(np.radians(60) - th) ** 2) ** 0.6, rtol=1e-12)
    low = np.array(v["theta_deg"]) <= 30
    assert v["bound_holds_theta_le_30"] and np.all(np.array(v["ratio_sim"])[low] <= np.array(v["ratio_pred"])[low])
    first = np.array(v["ratio_sim_first_contact"])[low] / np.array(v["ratio_pred"])[low]
    np.testing.assert_allclose(first, 1.0, atol=1.2e-2)
    assert np.all(np.diff(v["ratio_sim"]) > 0)  # the formed wave grows towards normal impact
    assert np.array(v["F_m_theta_N"]) / v["F_m0_N"] == pytest.approx(v["ratio_sim"], rel=1e-12)


def test_angular_direction(quick):
    """The layers turn towards the normal (alpha -> 90), more slowly than the iteration (4.20) predicts
    (layer 1: 74.6 vs 77.2 deg at theta = 60, 85.0 vs 86.0 at 80, README)."""
    v = quick("angular-direction")
    for th in ("60", "80"):
        sim, pred = np.array(v["alpha_sim_deg"][th]), np.array(v["alpha_pred_deg"][th])
        assert sim[0] == pytest.approx(float(th), abs=1e-9) and pred[0] == float(th)
        assert np.all(np.diff(sim) > 0) and np.all(sim < 90) and np.all(sim[1:] < pred[1:])
        assert v["max_abs_diff_deg"][th] == pytest.approx(np.max(np.abs(sim - pred)), rel=1e-12)
    assert v["alpha_sim_deg"]["60"][1] == pytest.approx(74.56, abs=0.05)
    assert v["alpha_sim_deg"]["80"][1] == pytest.approx(84.98, abs=0.05)
    assert v["max_abs_diff_deg"]["60"] < 3.0 and v["max_abs_diff_deg"]["80"] < 1.1  # measured 2.84, 1.00


def test_angular_two_layer(quick):
    """(4.24) follows the two-layer LAMMPS run (2.8e-4), (4.27) less well (2.7e-2); the iterated q agree with
    LAMMPS' (measured within 1.4e-4); r = -ln(q)/h; the rescaled reading gives one q (homogeneity of Hertz)."""
    v = quick("angular-two-layer")
    assert v["ode_vs_lammps_max_rel_diff"] < 3e-3
    assert v["ode427_vs_lammps_max_rel_diff"] > 10 * v["ode_vs_lammps_max_rel_diff"]
    np.testing.assert_allclose(v["q_two_layer_lammps"], v["q_ode424"], rtol=1.5e-3)
    for tag in ("ode424", "ode427", "two_layer_lammps"):
        q, r = np.array(v[f"q_{tag}"]), np.array(v[f"r_{tag}_per_m"])
        np.testing.assert_allclose(r, -np.log(q) / (H_HEX), rtol=1e-9)
        assert np.all(np.diff(q) > 0)  # the kept reading: q rises with the iteration (0.688, 0.707, 0.716)
    np.testing.assert_allclose(v["q_ode424_rescaled"], v["q_ode424_rescaled"][0], rtol=3e-9)  # measured 3.1e-10
    # the full packing's R1 rate (44.0 1/m) is the first iteration's to 2 % (measured 1.9 %)
    assert v["r_full_sim_per_m"] == pytest.approx(v["r_two_layer_lammps_per_m"][0], rel=0.025)
    assert v["energy_rel_drift"] < 1e-6 and v["momentum_rel_drift"] < 1e-12
