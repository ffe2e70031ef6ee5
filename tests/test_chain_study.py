"""Chapter-2 physics on simulated chains, and every chapter-2 reproduction in --quick mode."""
import json
import math
import pathlib

import pytest

from granlammps.analysis import decay, solitary
from granlammps.scene.random_chain import RandomChain
from granlammps.reproduce import Context, run_experiment
from granlammps.reproduce.chain_decay import cases_for, solitary_run


def _solitary(n, **kw):
    scene, res, w = solitary_run(n, **kw)
    return scene, res, w, solitary.summary(scene, res, w)


@pytest.fixture(scope="module")
def ordered():
    return _solitary(120)


def test_ordered_chain_virial_shares(ordered):
    """Time means of KE, PE of the solitary wave: 5/9, 4/9 (virial theorem, V ~ delta^{5/2}).

    Over a finite window [t0, t1] the means are (5 + 2 dG/(C (t1-t0)))/9 exactly; the bounded
    virial term is small over the ~80 bead passages of the window: 0.01 allows |dG| up to ~5 % of C tau.
    """
    *_, v = ordered
    assert v["ke_mean_fraction"] == pytest.approx(5 / 9, abs=0.01)
    assert v["pe_mean_fraction"] == pytest.approx(4 / 9, abs=0.01)
    assert v["ke_mean_fraction"] + v["pe_mean_fraction"] == pytest.approx(1.0, abs=1e-5)


def test_ordered_chain_total_vs_contact_force_and_A(ordered):
    *_, v = ordered
    # total force (2.3) of a bead = sum of its two contacts: ~1.4x the contact amplitude (SPEC.md)
    assert v["F0_N"] / v["contact_force_N"] == pytest.approx(1.4, abs=0.05)
    # Nesterenko's A = 0.68 (E/(R rho^1.5 (1-nu^2)))^(1/3) (2.11), recomputed here
    E, nu, R, rho = 200e9, 0.3, 5e-3, 7850.0
    assert v["A_theory"] == pytest.approx(0.68 * (E / (R * rho**1.5 * (1 - nu**2))) ** (1 / 3), rel=1e-12)
    # the discrete chain is faster than the long-wave approximation by 1.3 % (measured A ratio 1.0131;
    # other windows: 1.0128 in crosscheck-chain, 1.016 in the demo): 0.68 -> 0.72 would give 0.957
    assert v["A_simulated"] / v["A_theory"] == pytest.approx(1.013, abs=0.004)
    # A from the total force: lower by (F_contact / F_total)^(1/6) (measured 0.9559 of A_theory, the ratio of
    # the two amplitudes being a property of the steady pulse)
    assert v["A_simulated_total"] / v["A_theory"] == pytest.approx(0.956, abs=0.004)
    assert v["A_simulated_total"] / v["A_simulated"] == pytest.approx((v["contact_force_N"] / v["F0_N"]) ** (1 / 6),
                                                                      rel=1e-12)


def _nesterenko_width(level: float) -> float:
    """Width [diameters] over which Nesterenko's long-wave contact force exceeds ``level`` of its peak:
    strain ~ cos^4(sqrt(10) s / 5) (s in diameters), force ~ strain^{3/2} = cos^6: sqrt(10) arccos(level^{1/6})
    (3.441 at 1 %; the whole support 5 pi / sqrt(10) = 4.97, the thesis' ~5 diameters)."""
    return math.sqrt(10) * math.acos(level ** (1 / 6))


def test_width_of_nesterenkos_profile_in_closed_form():
    """width_beads on the sampled cos^6 force profile gives the 1 % width 3.441 (a 5 % level would give 2.905)."""
    import numpy as np

    D, c = 1e-2, 700.0  # [m], [m/s]
    t = np.linspace(-1e-4, 1e-4, 200001)  # 7e-5 diameters per sample
    phase = math.sqrt(10) * c * t / (5 * D)
    f = np.where(np.abs(phase) < math.pi / 2, np.cos(phase), 0.0) ** 6
    assert solitary.width_beads(f, t, c, D) == pytest.approx(_nesterenko_width(0.01), abs=2e-4)  # measured 1.3e-4


def test_simulated_width_is_nesterenkos_at_the_1_percent_level(ordered):
    """The simulated width (contact force above 1 % of its peak) is the closed form's to one sample:
    samples every 0.134 diameters give 3.347 or 3.481 (measured 3.481 against 3.441, 1.2 %)."""
    scene, res, _, v = ordered
    sample = (res["time"][1] - res["time"][0]) * v["speed_m_per_s"] / (2 * scene.radii[0])
    assert v["width_diameters"] == pytest.approx(_nesterenko_width(0.01), abs=sample)


def test_peak_force_scales_as_V0_six_fifths_and_E_two_fifths(ordered):
    """Hertz chains without precompression are scale invariant: F_m ~ E^{2/5} V0^{6/5} exactly;
    the residual is the peak sampling of the discrete steps (dt scales with the contact time)."""
    *_, base = ordered
    *_, fast = _solitary(120, velocity=10.0)
    assert fast["F0_N"] / base["F0_N"] == pytest.approx(10**1.2, rel=1e-3)
    *_, stiff = _solitary(120, E=4 * 200e9)
    assert stiff["F0_N"] / base["F0_N"] == pytest.approx(4**0.4, rel=1e-3)


@pytest.fixture(scope="module")
def strong(tmp_path_factory):
    ctx = Context(id="test", mode="quick", seed=12345, out=tmp_path_factory.mktemp("chain") / "test")
    (case,) = cases_for(ctx, [(0.9, "uniform")])
    assert case.chain == RandomChain(n_ordered=40, n_random=300, eps=0.9, n_realizations=3, seed=12345)
    return case.fit


def test_ke_decay_rates_are_five_thirds_of_force_rates(strong):
    """K ~ F^{5/3} in a solitary-like pulse (2.5); randomness distorts the pulse, hence 10 %."""
    assert strong.fit_F.regime2 and strong.fit_K.regime2
    assert strong.fit_K.alpha / strong.fit_F.alpha == pytest.approx(5 / 3, rel=0.10)
    assert strong.fit_K.beta / strong.fit_F.beta == pytest.approx(5 / 3, rel=0.10)


def test_transition_from_lambert_w_is_the_crossing_of_the_fits(strong):
    f = strong.fit_F
    assert decay.crossing(f, 0.05, strong.x[-1]) == pytest.approx(f.x0, rel=1e-9)
    # at strong randomness the change of regime is sharp: (2.4) lands on the segmented breakpoint
    assert f.x0 == pytest.approx(f.x_break, rel=0.1)


def _transitions_ok(v, n_random=300):
    return all(b is None or 1 <= b <= n_random for b in v["transition_bead"].values())


def _transitions_reported(v):
    """Every crossing is in ``transitions`` with its coverage; ``transition_bead`` keeps the resolved ones only."""
    for key, bead in v["transition_bead"].items():
        t = v["transitions"][key]
        if t is None:
            assert bead is None, key
        else:
            assert t["transition_resolved"] == (t["regime2_coverage"] >= 0.5), key
            assert bead == (t["bead"] if t["transition_resolved"] else None), key
    return True


def _rising(seq):
    return all(a < b for a, b in zip(seq[:-1], seq[1:]))


def _falling(seq):
    return all(a > b for a, b in zip(seq[:-1], seq[1:]))


def _near_five_thirds(ratios, rel=0.1):
    return all(abs(r / (5 / 3) - 1) < rel for r in ratios)


# The relations README.md states for each chapter-2 id ("Findings against the thesis", the catalog), on the
# --quick values (seed 12345; measured values in the comments; quick chains are shorter than full ones).
QUICK_CHECKS = {
    # virial 5/9 (0.5584); A 1.3 % above Nesterenko's 0.68 form (0.0131); total/contact force 1.42 (1.4175);
    # width within one sample (0.134 diameters) of the cos^4 profile's 1 % width 3.441 (3.481)
    "chain-solitary": lambda v: abs(v["ke_mean_fraction"] - 5 / 9) < 0.01 and abs(v["A_rel_diff"] - 0.013) < 0.004
    and abs(v["F0_N"] / v["contact_force_N"] - 1.42) < 0.02 and abs(v["width_diameters"] - 3.441) < 0.14,
    # alpha_F rises with eps for both laws up to 0.7 (uniform 0.027 .. 1.46, normal 0.0097 .. 0.78); the normal
    # law (sd eps/3) decays more slowly than the uniform one at each eps; no transition at eps <= 0.3 (README)
    "chain-decay-force": lambda v: _rising([v["alpha_F_per_m"][f"{e}U"] for e in (0.1, 0.3, 0.5, 0.7)])
    and _rising([v["alpha_F_per_m"][f"{e}N"] for e in (0.1, 0.3, 0.5, 0.7)])
    and all(v["alpha_F_per_m"][f"{e}N"] < v["alpha_F_per_m"][f"{e}U"] for e in (0.1, 0.3, 0.5, 0.7))
    and v["transition_bead"]["0.1U"] is None and v["transition_bead"]["0.3U"] is None
    and v["transition_bead"]["0.7U"] is not None and _transitions_ok(v) and _transitions_reported(v)
    # 0.7N: a crossing (bead 224) where regime II covers 0.32 of the window, reported though not resolved
    and not v["transitions"]["0.7N"]["transition_resolved"]
    and abs(v["transitions"]["0.7N"]["regime2_coverage"] - 0.32) < 0.01,
    # K ~ F^{5/3}: alpha_K/alpha_F = 5/3 (measured 1.67 .. 1.75), alpha_K rising with eps
    "chain-decay-ke": lambda v: _near_five_thirds(v["alpha_K_over_alpha_F"].values())
    and _rising([v["alpha_K_per_m"][k] for k in ("0.1U", "0.3U", "0.5U", "0.7U")]),
    # uniform: alpha_F rises to eps_c ~ 0.6 (0.578) and levels off (0.8 within 10 % of 0.6: 5.4 %); normal:
    # no plateau (x1.75 from 0.6 to 0.8); alpha_K/alpha_F = 5/3 at every eps > 0 (1.66 .. 1.75)
    "chain-alpha-vs-eps": lambda v: v["eps"][0] == 0.0 and "not simulated" in v["eps0_point"]
    and _rising(v["alpha_F_uniform"][:4])
    and abs(v["alpha_F_uniform"][4] / v["alpha_F_uniform"][3] - 1) < 0.1 and abs(v["eps_c"] - 0.6) < 0.05
    and _rising(v["alpha_F_normal"]) and v["alpha_F_normal"][4] / v["alpha_F_normal"][3] > 1.5
    and _near_five_thirds([k / f for k, f in zip(v["alpha_K_uniform"][1:], v["alpha_F_uniform"][1:])]),
    # scale invariance: 10^{6/5} per bead to round-off (measured 3.9e-13)
    "chain-velocity-scaling": lambda v: abs(v["ratio_mean"] / 10**1.2 - 1) < 1e-11
    and v["ratio_max_rel_dev_per_bead"] < 1e-11,
    # F_m/F0 falls along the chain and with eps at beads 150 and 550; at 950 it levels off beyond 0.6
    "chain-force-vs-eps": lambda v: all(a > b > c for a, b, c in zip(v["bead150"], v["bead550"], v["bead950"]))
    and _falling(v["bead150"]) and _falling(v["bead550"]) and _falling(v["bead950"][:3]),
    # (2.12-2.15) vs simulation: arrival within 0.1 (0.060 .. 0.075), amplitude within 0.1 (0.0026 .. 0.068)
    "chain-arrival": lambda v: max(v["arrival_rms_rel_err"].values()) < 0.1
    and max(v["amplitude_rms_rel_err"].values()) < 0.1 and v["amplitude_rms_rel_err"]["0.1N"] < 0.01,
    # (2.18-2.19) hold to 2.6e-6; T_sum 5/9 at eps = 0 and rising with eps; T + V = 1 (3.4e-7)
    "chain-virial-sums": lambda v: v["virial_identity_max_rel_err"] < 3e-5 and abs(v["T_sum_norm"][0] - 5 / 9) < 0.01
    and _rising(v["T_sum_norm"]) and all(abs(a + b - 1) < 1e-5 for a, b in zip(v["T_sum_norm"], v["V_sum_norm"])),
    # the leading pulse weakens snapshot by snapshot and ends below the global maximum behind it
    "chain-snapshots": lambda v: _falling(v["lead_force_N"]) and v["lead_force_N"][0] == v["global_max_N"][0]
    and all(a <= b for a, b in zip(v["lead_force_N"], v["global_max_N"]))
    and v["lead_force_N"][-1] < v["global_max_N"][-1],
    # energy kept to 2.6e-6; the three parts add up to the total
    "chain-energy-profile": lambda v: abs(v["total_fraction"] - 1) < 3e-5
    and abs(v["leading_pulse_fraction"] + v["behind_pulse_fraction"] + v["ordered_part_fraction"] - v["total_fraction"])
    < 1e-9,
    # KE time mean 5/9 at eps = 0 (0.5595) rising with randomness (0.652 at 0.9); KE + PE = 1
    "chain-ensemble-energy": lambda v: abs(v["ke_time_mean"][0] - 5 / 9) < 0.01 and _rising(v["ke_time_mean"])
    and v["ke_time_mean"][-1] > 0.6
    and all(abs(a + b - 1) < 1e-5 for a, b in zip(v["ke_time_mean"], v["pe_time_mean"])),
    # random modulus decays more slowly than random mass at every eps (0.019 vs 0.13 .. 0.51 vs 1.39), rising
    "chain-random-modulus": lambda v: all(v["alpha_F_per_m"][k] < v["alpha_F_mass_per_m"][k]
                                          for k in v["alpha_F_per_m"])
    and _rising([v["alpha_F_per_m"][k] for k in ("0.2U", "0.5U", "0.8U")]) and _transitions_reported(v),
    # random radius: alpha_F rises, then falls (1.30, 1.42, 1.04), unlike random mass; above mass at weak eps
    "chain-random-radius": lambda v: v["alpha_F_per_m"]["0.5U"] > v["alpha_F_per_m"]["0.2U"] > 0
    and v["alpha_F_per_m"]["0.8U"] < v["alpha_F_per_m"]["0.5U"]
    and v["alpha_F_per_m"]["0.2U"] > v["alpha_F_mass_per_m"]["0.2U"]
    and _transitions_ok(v) and _transitions_reported(v),
    # alpha_F = 0 at eps = 0 (the ordered chain: an added point, labelled in values); E decays more slowly than
    # mass at every eps > 0; mass and E rise with eps; radius ends below its maximum
    "chain-alpha-sources": lambda v: v["eps"][0] == 0.0 and "not simulated" in v["eps0_point"]
    and all(v[f"alpha_F_{p}"][0] == 0.0 for p in ("mass", "E", "radius"))
    and all(e < m for e, m in zip(v["alpha_F_E"][1:], v["alpha_F_mass"][1:]))
    and _rising(v["alpha_F_mass"]) and _rising(v["alpha_F_E"]) and v["alpha_F_radius"][-1] < max(v["alpha_F_radius"]),
}


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """One --out folder for the experiments, as a user's: they share the stored ensembles in out/cache."""
    return tmp_path_factory.mktemp("reproduce")


@pytest.fixture(scope="module")
def quick(out):
    """result.json of a chapter-2 id in --quick mode, each reproduction run once per module."""
    docs = {}

    def doc(eid):
        if eid not in docs:
            folder = run_experiment(eid, "quick", out, seed=12345)
            docs[eid] = json.loads((folder / "result.json").read_text()) | {"_folder": str(folder)}
        return docs[eid]

    return doc


@pytest.mark.parametrize("eid", sorted(QUICK_CHECKS))
def test_quick_reproduction_writes_files(eid, quick):
    doc = quick(eid)
    folder = pathlib.Path(doc["_folder"])
    assert doc["id"] == eid and doc["mode"] == "quick"
    assert (folder / "data.h5").stat().st_size > 0 and list(folder.glob("*.png"))
    assert QUICK_CHECKS[eid](doc["values"]), doc["values"]


def test_ids_sharing_ensembles_report_the_same_numbers(quick):
    """chain-ensemble-energy and chain-virial-sums are one ensemble (T_sum/C is the KE time mean); chain-alpha-sources'
    mass row is chain-alpha-vs-eps' uniform row."""
    e, s = quick("chain-ensemble-energy")["values"], quick("chain-virial-sums")["values"]
    assert e["eps"] == s["eps"]
    assert e["ke_time_mean"] == pytest.approx(s["T_sum_norm"], rel=1e-12)
    a, b = quick("chain-alpha-sources")["values"], quick("chain-alpha-vs-eps")["values"]
    assert a["eps"] == b["eps"] and a["alpha_F_mass"] == pytest.approx(b["alpha_F_uniform"], rel=1e-12)


def test_rerun_reuses_the_stored_ensembles(tmp_path):
    """Finished ensembles are kept under <out>/cache: a rerun finds them and gives the same values."""
    first = json.loads((run_experiment("chain-decay-ke", "quick", tmp_path, seed=12345) / "result.json").read_text())
    stored = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "cache").iterdir()}
    assert stored
    again = json.loads((run_experiment("chain-decay-ke", "quick", tmp_path, seed=12345) / "result.json").read_text())
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "cache").iterdir()} == stored  # none rewritten
    assert again["values"] == first["values"]


def test_random_crosscheck_lammps_agrees(tmp_path):
    """Random-mass chain (eps = 0.5): LAMMPS (velocity Verlet, per-atom density) vs RK4 at dt = 2.5e-8 s;
    both are second/fourth order at ~1200 steps per contact: peak forces agree to ~1e-6 of F0
    (measured 1.30e-6; the ordered part 3.2e-7)."""
    pytest.importorskip("lammps")
    folder = run_experiment("chain-random-crosscheck", "quick", tmp_path, seed=12345)
    v = json.loads((folder / "result.json").read_text())["values"]
    assert v["max_rel_peak_force_diff"] < 1.5e-5
    assert v["max_rel_peak_force_diff_ordered"] < 4e-6
