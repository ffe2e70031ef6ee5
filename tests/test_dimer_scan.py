"""The dimer chain (5.4) scans: batches, dt groups, minima refinement and the quick dimer-eps-scan."""
import json

import numpy as np
import pytest

from granlammps import Batch, run
from granlammps.analysis.minima import brent_minima, local_minima, parabola_vertex, refine_minima
from granlammps.errors import ScenarioError
from granlammps.observe import Every, PeakContactForce, Snapshot
from granlammps.scene.batch import by_step
from granlammps.scene.dimer import dimer_scene


def test_batch_rows_are_the_members_run_alone():
    # a batch is only a way to integrate several chains at once: every row equals its member's own run
    obs = (PeakContactForce(Every(1), contacts=(10, 30), neighbour=2), Snapshot(Every(50)))
    members = [dimer_scene(e, 0.6436, n=40, duration=150.0, dt=0.02, observers=obs) for e in (0.1, 0.5, 1.0)]
    both = run(Batch(members), "chain")
    for b, scene in enumerate(members):
        alone = run(scene, "chain")
        for key in ("peak_contact_force", "peak_contact_force_time", "u_history"):
            assert np.array_equal(both[key][b], alone[key][0]), key
    assert np.max(both["peak_contact_force"]) > 0  # the wave reached contact 30


def test_batch_refuses_members_that_differ_in_time_or_size():
    a = dimer_scene(0.5, n=20, duration=10.0, dt=0.01)
    with pytest.raises(ScenarioError, match="batch.scenes"):
        Batch([a, dimer_scene(0.5, n=20, duration=10.0, dt=0.02)])
    with pytest.raises(ScenarioError, match="batch.scenes"):
        Batch([a, dimer_scene(0.5, n=22, duration=10.0, dt=0.01)])
    with pytest.raises(ScenarioError, match="engine"):
        run(Batch([a]), "lammps")


def test_dt_ladder_never_runs_a_member_above_its_own_step():
    dts = np.geomspace(1e-3, 0.1, 57)
    groups = by_step(dts, levels_per_octave=4)
    seen = np.concatenate(list(groups.values()))
    assert sorted(seen) == list(range(dts.size))  # every member in exactly one group
    for dt, idx in groups.items():
        assert np.all(dt <= dts[idx]) and np.all(dt > dts[idx] * 2 ** -0.25 * (1 - 1e-12))
    assert max(groups) == dts.max()
    # anchored: a member's step is the same alone and in company
    alone = by_step(dts[5:6], 4, anchor=1.0)
    together = by_step(dts, 4, anchor=1.0)
    dt5 = next(dt for dt, idx in together.items() if 5 in idx)
    assert list(alone) == [dt5] and dt5 <= dts[5]


def test_dimer_scene_is_5_4():
    s = dimer_scene(0.2, 0.7, n=8, duration=1.0)
    assert np.array_equal(s.masses, [1, 0.2] * 4)
    assert np.all(s.stiffness == 0.7) and np.array_equal(s.stiffness2, [1, 0, 1, 0, 1, 0])
    for bad, field in ((dict(eps=0.0), "dimer.eps"), (dict(eps=1.5), "dimer.eps"), (dict(eps=0.5, alpha=0.0), "dimer.alpha")):
        with pytest.raises(ScenarioError, match=field):
            dimer_scene(**bad)


def test_local_minima_keep_prominent_ones_and_refinement_finds_them():
    x = np.linspace(0, 1, 101)
    centres = np.array([0.2137, 0.6012])
    f = lambda z: np.minimum((z - centres[0]) ** 2, 0.5 * (z - centres[1]) ** 2 + 0.001)  # noqa: E731
    noisy = f(x) + 1e-6 * np.sin(400 * x)  # ripples far below the prominence
    idx = local_minima(noisy, prominence=1e-4)
    assert np.allclose(x[idx], [0.21, 0.60])
    xm, fm, evals = refine_minima(f, [(x[i - 1], x[i + 1]) for i in idx], tol=1e-6, points=7)
    assert np.max(np.abs(xm - centres)) < 1e-8  # parabolas are exact on quadratics (measured 0)
    rounds = int(np.ceil(np.log(0.02 / 1e-6) / np.log(3)))  # a bracket of 0.02 shrinks 3x per round of 7 points
    assert evals == 7 * 2 * rounds
    assert parabola_vertex(np.array([0.0, 1.0, 2.0]), np.array([1.0, 0.0, 1.0])) == 1.0
    # Brent's method: the same minima to its tolerance, in far fewer evaluations (measured: exact, 12 in all)
    xb, fb, nb = brent_minima(f, [(x[i - 1], x[i + 1]) for i in idx], tol=1e-6)
    assert np.max(np.abs(xb - centres)) < 1e-6 and nb < evals / 4
    assert np.allclose(fb, f(xb))
    with pytest.raises(ScenarioError, match="brackets"):
        brent_minima(f, [(0.3, 0.2)], tol=1e-6)


@pytest.fixture(scope="module")
def eps_scan(tmp_path_factory):
    from granlammps.reproduce import run_experiment

    out = tmp_path_factory.mktemp("dimer")
    folder = run_experiment("dimer-eps-scan", "quick", out)
    return json.loads((folder / "result.json").read_text())["values"]


def test_quick_eps_scan_finds_solitary_waves_that_keep_their_amplitude(eps_scan):
    v = eps_scan
    sw, loss = np.array(v["sw_eps"]), np.array(v["sw_loss"])
    assert len(sw) == 3 and np.all(np.diff(sw) > 0)  # SW6, SW7, SW8 in [0.12, 0.9]
    # at a solitary wave the leading pulse crosses 200 beads without losing amplitude: measured
    # |loss| <= 1.9e-5 (the peak sampled at step ends is itself accurate to ~1e-4)
    assert np.max(np.abs(loss)) < 4e-4
    # between two solitary waves the far amplitude drops (measured ~2.8e-5 and ~3.3e-5 against ~7e-5 at SW6)
    md = np.array(v["max_decay_amplitude_500"])
    assert len(v["max_decay_eps"]) == 2 and np.all((sw[:-1] < v["max_decay_eps"]) & (v["max_decay_eps"] < sw[1:]))
    assert np.all(md < 0.6 * 7.1e-5)
    # the single-peak solitary wave SW6 (thesis: eps ~ 0.165): measured 0.16483 at this grid and tolerance
    assert abs(sw[0] - 0.165) < 0.005
    assert set(v["sw_labels"]) == {"SW6", "SW7", "SW8"}


def test_sw_example_travels_without_losing_amplitude(tmp_path):
    # eps = 0.0525 is a solitary wave of the alpha = 0.6436 chain (SW5): the heavy beads 20 and 60 see the
    # same peak velocity (measured ratio 0.99885), while at an eps between two solitary waves the wave
    # loses 40x more over the same 40 beads (measured ratio 0.954 at eps = 0.085)
    from granlammps.observe import ParticleVelocity
    from granlammps.reproduce import run_experiment

    folder = run_experiment("dimer-sw-example", "quick", tmp_path)
    v = json.loads((folder / "result.json").read_text())["values"]
    assert v["energy_rel_drift"] < 5e-7  # measured 5.6e-8
    assert abs(v["peak_velocity"]["60"] / v["peak_velocity"]["20"] - 1) < 0.012
    off = run(dimer_scene(0.085, v["alpha"], n=100, duration=600.0,
                          observers=(ParticleVelocity(Every(10), particles=(20, 60)),)), "chain")
    peak = off["velocity"][0].max(axis=0)
    assert peak[1] / peak[0] < 1 - 0.023


def test_long_chain_decays_exponentially_at_one_rate(tmp_path):
    # (5.4) without precompression is scale-invariant (u -> l u, t -> l^{-1/4} t), so a formed leading wave
    # loses the same fraction per bead at any amplitude: -ln F is linear along the chain (measured: the
    # rates of the first and last thirds differ by 2.2e-4 (eps 0.095) and 2.4e-3 (eps 0.3) relative)
    from granlammps.reproduce import run_experiment

    folder = run_experiment("dimer-long-decay", "quick", tmp_path)
    v = json.loads((folder / "result.json").read_text())["values"]
    for eps in ("0.095", "0.3"):
        a, b = v["decay_rate_first_third"][eps], v["decay_rate_last_third"][eps]
        assert a > 0 and abs(b / a - 1) < 0.025
        assert v["energy_rel_drift"][eps] < 5e-6  # measured 4.9e-7, 3.7e-7
    # the 0.3 chain lies between two solitary waves (near the maximum decay 0.30), 0.095 nearer one
    assert v["amplitude_ratio_end_to_start"]["0.3"] < v["amplitude_ratio_end_to_start"]["0.095"] < 1


def test_single_peak_solitary_wave_shares_its_energy_as_the_virial_theorem_says(tmp_path):
    # a pulse travelling without change in a Hertz chain obeys 2<T> = (5/2)<V> (d<G>/dt = 0), so its KE share
    # averages 5/9 (measured 0.5555582, 2.6e-6 from 5/9; the pulse holds 98.9 % of the energy)
    from granlammps.reproduce import run_experiment

    folder = run_experiment("dimer-spsw-energy", "quick", tmp_path)
    v = json.loads((folder / "result.json").read_text())["values"]
    assert abs(v["ke_mean_fraction"] - 5 / 9) < 5e-5
    assert abs(v["loss"]) < 4e-4 and 0.16 < v["eps"] < 0.17  # SW6: the wave keeps its amplitude (measured 4.6e-5)
    assert v["pulse_energy_over_total"] > 0.95


def test_asymptotic_solitary_wave_is_one_of_the_full_chain(tmp_path):
    # the small-eps asymptotics predicts SW5 at eps = 0.05155 (alpha = 0.6436); the full chain (5.4) at that
    # eps carries its wave 40 beads with a heavy peak-velocity change of 6.3e-4 (measured), 70x less than
    # at eps = 0.085 between two solitary waves (4.6e-2); SW6 comes out 7 % low (measured 0.930 of the chain's)
    from granlammps.observe import ParticleVelocity
    from granlammps.reproduce import run_experiment

    folder = run_experiment("dimer-asymptotic", "quick", tmp_path)
    v = json.loads((folder / "result.json").read_text())["values"]
    roots = np.array(v["sw_eps_asymptotic"])
    assert np.all(np.diff(roots) > 0) and 0.15 < roots[-1] < 0.16
    sw5 = roots[-2]
    res = run(dimer_scene(sw5, v["alpha"], n=100, duration=600.0,
                          observers=(ParticleVelocity(Every(10), particles=(20, 60)),)), "chain")
    peak = res["velocity"][0].max(axis=0)
    assert abs(peak[1] / peak[0] - 1) < 1e-2
    assert 0.85 < v["sw6_asymptotic_over_chain"] < 1.0


def test_material_pairs_place_steel_where_spec_says():
    from granlammps.build.equivalents import dimer_pair
    from granlammps.physics.materials import STEEL, fig_5_8_pair

    eps, alpha = dimer_pair(STEEL, STEEL)
    assert eps == pytest.approx((np.sqrt(2) - 1) ** 3, rel=1e-14) and alpha == pytest.approx(0.6436, abs=5e-5)
    heavy, light = fig_5_8_pair("21")  # Delrin big spheres, stainless-steel intruders: a light intruder is heavy
    assert (heavy.name, light.name) == ("delrin", "stainless_steel")
    assert dimer_pair(heavy, light)[0] == pytest.approx((np.sqrt(2) - 1) ** 3 * 8000 / 1420, rel=1e-14)
    with pytest.raises(ScenarioError, match="pair"):
        fig_5_8_pair("81")


def test_quick_map_and_profiles(tmp_path):
    # the solitary-wave branch near eps ~ 0.4-0.7 moves to larger eps as alpha grows (measured 0.393 at
    # alpha 0.5, 0.644 at 1.0), as the quasi-continuum Q = 0 curve alpha ~ eps does; SW6 is the single-peak
    # wave (one velocity maximum on both beads), SW7 has two on the heavy bead
    from granlammps.reproduce import run_experiment

    v = json.loads((run_experiment("dimer-sw-map", "quick", tmp_path) / "result.json").read_text())["values"]
    assert v["alpha"] == [0.5, 1.0] and len(v["sw_eps_by_alpha"][0]) == 2
    assert v["sw_eps_by_alpha"][1][0] > v["sw_eps_by_alpha"][0][0] + 0.1
    p = json.loads((run_experiment("dimer-sw-profiles", "quick", tmp_path) / "result.json").read_text())["values"]
    assert p["velocity_maxima"]["SW6"] == {"heavy": 1, "light": 1} and p["velocity_maxima"]["SW7"]["heavy"] == 2


def test_wave_width_and_speed_against_the_quasi_continuum(tmp_path):
    # on the Q = 0 curve at eps = 0.165 the simulated cos^4 support is (5.18)'s to 6e-4 (measured 9.2997 vs
    # 9.2938); the speed follows F^{1/6} exactly (scale invariance: measured exponent 1/6 - 1.4e-16, the ratio
    # to the theory the same at every amplitude to 4e-16) and sits 1.6 % above the long-wave value, as the
    # discrete solitary wave does in the homogeneous chain (1.2 %, plane-speed-force)
    from granlammps.reproduce import run_experiment

    w = json.loads((run_experiment("dimer-wave-width", "quick", tmp_path) / "result.json").read_text())["values"]
    assert w["width_over_a_sim"]["0.165"] == pytest.approx(w["width_over_a_theory"]["0.165"], rel=6e-3)
    s = json.loads((run_experiment("dimer-speed-force", "quick", tmp_path) / "result.json").read_text())["values"]
    assert s["exponent"] == pytest.approx(1 / 6, abs=1e-9)
    ratio = np.array(s["speed_sim_over_theory"])
    assert np.ptp(ratio) < 1e-9 and 1.0 < ratio[0] < 1.05


def test_strain_width_of_a_sampled_cos4_ignores_a_trailing_wave():
    from granlammps.analysis.pulses import strain_width

    x = np.linspace(0, 60, 3001)
    pulse = np.where(np.abs(x - 20) < 4.65, np.cos(np.pi * (x - 20) / 9.3) ** 4, 0.0)
    tail = 0.2 * np.where(np.abs(x - 32) < 3, np.cos(np.pi * (x - 32) / 6) ** 2, 0.0)
    # measured 1.8e-5 below 9.3: the samples under 1e-4 of the peak are left out
    assert strain_width(x, pulse) == pytest.approx(9.3, rel=2e-4)
    assert strain_width(x, pulse + tail) == strain_width(x, pulse)


def test_sw6_lies_near_the_q_zero_curve(tmp_path):
    # SW6 of the chain at alpha 0.4 and 1.0 lies at 1.21 and 1.18 x the eps of Q = 0 (measured), keeps its
    # amplitude (|loss| 5.5e-6, 1.4e-5) and moves up with alpha as the curve does
    from granlammps.reproduce import run_experiment

    v = json.loads((run_experiment("dimer-qc-curves", "quick", tmp_path) / "result.json").read_text())["values"]
    assert np.all(np.abs(v["sw6_loss"]) < 4e-4)
    assert np.all((np.array(v["sw6_over_q_zero"]) > 1.05) & (np.array(v["sw6_over_q_zero"]) < 1.4))
    assert v["sw6_eps"][1] > v["sw6_eps"][0]


def test_lammps_crystal_shows_the_solitary_wave_and_the_maximum_decay(tmp_path):
    # the square packing with intruders in LAMMPS, intruder density set to the chain's SW6 and maximum-decay
    # eps: the peak layer velocity is kept at SW6 and lost at the maximum decay, as in the 1D equivalent
    # chain (measured: losses 5.9e-4 / 0.147 in LAMMPS, 7.4e-4 / 0.147 in the chain, velocity histories
    # within 0.44 %)
    from granlammps.reproduce import run_experiment

    v = json.loads((run_experiment("dimer-lammps-confirm", "quick", tmp_path) / "result.json").read_text())["values"]
    lam, ch = v["lammps_loss"], v["chain_loss"]
    assert lam["max_decay"] > 10 * abs(lam["solitary_wave"]) and lam["max_decay"] > 0.1
    for case in ("solitary_wave", "max_decay"):
        assert abs(lam[case] - ch[case]) < 0.01
        assert v["max_rel_diff_velocity"][case] < 0.03


def test_work_is_shared_heaviest_first_to_the_least_loaded_rank():
    from granlammps.reproduce.dimer_scan import share

    costs = [5.0, 1.0, 4.0, 3.0, 3.0, 2.0]
    parts = [share(costs, r, 2) for r in range(2)]
    assert sorted(parts[0] + parts[1]) == list(range(6))  # every unit once
    loads = [sum(costs[j] for j in p) for p in parts]
    assert loads == [9.0, 9.0]  # 5 | 4, 3 | 3, 2 | 1 ... : LPT balances this set exactly
    assert share(costs, 0, 1) == list(range(6))
    assert share([], 1, 3) == []


def test_scanner_integrates_each_eps_once(tmp_path):
    # a refinement bracket's ends are grid points: read again, not integrated again, with the same numbers
    from granlammps.reproduce import Context
    from granlammps.reproduce.dimer_scan import FAMILY, Scanner
    from granlammps.scene.files import sizes

    sz = dict(sizes(FAMILY, "quick", "dimer-eps-scan"), n=120, monitor=[20, 80], duration_guess=500.0)
    scan = Scanner(Context(id="dimer-eps-scan", mode="quick", seed=1, out=tmp_path / "x"), sz, 0.6436)
    F1, T1 = scan.amplitudes([0.3, 0.5])
    assert scan.chains == 2
    F2, T2 = scan.amplitudes([0.5, 0.3, 0.3])
    assert scan.chains == 2 and np.array_equal(F2, F1[[1, 0, 0]]) and np.array_equal(T2, T1[[1, 0, 0]])
    fresh = Scanner(Context(id="dimer-eps-scan", mode="quick", seed=1, out=tmp_path / "y"), sz, 0.6436)
    assert np.array_equal(fresh.amplitudes([0.5])[0], F1[[1]])  # alone in its batch: the same peaks
