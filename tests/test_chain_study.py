"""Chapter-2 physics on simulated chains, and every chapter-2 reproduction in --quick mode."""
import json
import math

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
    # Nesterenko's A (long-wave approximation) within 7 % of the discrete chain
    assert v["A_simulated"] == pytest.approx(v["A_theory"], rel=0.07)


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


QUICK_CHECKS = {
    "chain-solitary": lambda v: abs(v["ke_mean_fraction"] - 5 / 9) < 0.01,
    "chain-decay-force": lambda v: v["alpha_F_per_m"]["0.5U"] > v["alpha_F_per_m"]["0.1U"] > 0 and _transitions_ok(v),
    "chain-decay-ke": lambda v: all(abs(r / (5 / 3) - 1) < 0.1 for r in v["alpha_K_over_alpha_F"].values()),
    "chain-alpha-vs-eps": lambda v: v["alpha_F_uniform"][1] < v["alpha_F_uniform"][2] and 0 < v["eps_c"] < 1,
    "chain-velocity-scaling": lambda v: abs(v["ratio_mean"] / 10**1.2 - 1) < 1e-6,
    "chain-force-vs-eps": lambda v: all(a >= b for a, b in zip(v["bead150"], v["bead950"])),
    "chain-arrival": lambda v: max(v["arrival_rms_rel_err"].values()) < 0.3,
    "chain-virial-sums": lambda v: v["virial_identity_max_rel_err"] < 1e-3 and abs(v["T_sum_norm"][0] - 5 / 9) < 0.01,
    "chain-snapshots": lambda v: v["lead_force_N"][0] > v["lead_force_N"][-2],
    "chain-energy-profile": lambda v: abs(v["total_fraction"] - 1) < 1e-4,
    "chain-ensemble-energy": lambda v: abs(v["ke_time_mean"][0] - 5 / 9) < 0.03,
    "chain-random-modulus": lambda v: all(a is not None and math.isfinite(a) for a in v["alpha_F_per_m"].values()),
    "chain-random-radius": lambda v: all(a is not None and a > 0 for a in v["alpha_F_per_m"].values())
    and _transitions_ok(v),
    "chain-alpha-sources": lambda v: all(len(v[f"alpha_F_{p}"]) == len(v["eps"]) and None not in v[f"alpha_F_{p}"]
                                         for p in ("mass", "E", "radius")),
}


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """One --out folder for the experiments, as a user's: they share the stored ensembles in out/cache."""
    return tmp_path_factory.mktemp("reproduce")


@pytest.mark.parametrize("eid", sorted(QUICK_CHECKS))
def test_quick_reproduction_writes_files(eid, out):
    folder = run_experiment(eid, "quick", out, seed=12345)
    doc = json.loads((folder / "result.json").read_text())
    assert doc["id"] == eid and doc["mode"] == "quick"
    assert (folder / "data.h5").stat().st_size > 0 and list(folder.glob("*.png"))
    assert QUICK_CHECKS[eid](doc["values"]), doc["values"]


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
    both are second/fourth order at ~1200 steps per contact: peak forces agree to 1e-4 of F0."""
    pytest.importorskip("lammps")
    folder = run_experiment("chain-random-crosscheck", "quick", tmp_path, seed=12345)
    v = json.loads((folder / "result.json").read_text())["values"]
    assert v["max_rel_peak_force_diff"] < 1e-4
