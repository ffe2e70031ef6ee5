"""The run-length rule (granlammps.analysis.runlength): extension loop, front extrapolation, on a real chain."""
import numpy as np
import pytest

import granlammps
from granlammps.analysis import decay, runlength
from granlammps.analysis.decay_rates import fit_profiles
from granlammps.scene.random_chain import RandomChain
from granlammps.observe import Every, PeakForce, PeakKE
from granlammps.analysis.solitary import ordered_speed as measured_speed


def test_travel_time():
    assert runlength.travel_time(100, 5e-3, 500.0) == pytest.approx(100 * 0.01 / 500.0, rel=1e-15)


def test_extension_loop_stops_when_reached_and_after_max_extensions():
    calls = []

    def run_for(d):
        calls.append(d)
        return d

    # the front needs 3.5 s: 1 -> 2 -> 3.5 (reached)
    ext = runlength.extend_until_reached(run_for, 1.0, lambda res, d: None if d >= 3.5 else min(2 * d, 3.5))
    assert ext.tried == [1.0, 2.0, 3.5] and ext.reached and ext.result == 3.5 and calls == ext.tried
    # never reached: the first try plus MAX_EXTENSIONS extensions, flagged
    ext = runlength.extend_until_reached(run_for, 1.0, lambda res, d: 2 * d)
    assert len(ext.tried) == 1 + runlength.MAX_EXTENSIONS and not ext.reached
    # a rule that asks for no longer run (e.g. at its cap) stops the loop
    ext = runlength.extend_until_reached(run_for, 1.0, lambda res, d: 1.0)
    assert ext.tried == [1.0] and not ext.reached


def _synthetic_front(a=2.0, V0=400.0, n_ordered=20, N=400, last=250, spacing=0.01):
    """Peaks along a chain with F = e^{-a x} and V = V0 e^{-a x/6} (V ~ F^{1/6}) after the interface;
    beads beyond ``last`` not reached.  Exact arrival time at x: (6/(a V0)) (e^{a x/6} - 1)."""
    x = (np.arange(N) - n_ordered + 0.5) * spacing
    xp = np.maximum(x, 0.0)
    F = np.exp(-a * xp)
    t = (6 / (a * V0)) * np.expm1(a * xp / 6) + np.where(x < 0, x / V0, 0.0)
    F[last + 1:] = 0.0
    return x, F, t


def test_front_arrival_extrapolates_speed_and_decay_to_the_far_end():
    """On an exact V = A F^{1/6}, F = e^{-a x} front, the predicted arrival at the far end matches the
    closed form: rel. error 3.2e-4 measured (midpoint-slope approximation), 10x allowed."""
    a, V0 = 2.0, 400.0
    x, F, t = _synthetic_front(a, V0)
    exact = (6 / (a * V0)) * np.expm1(a * x[-1] / 6)
    need = runlength.front_arrival(F[None], t[None], x[None], 20, duration=float(t[250]), slowness=1 / 1e4,
                                   longest=1.0)
    assert need == pytest.approx(exact, rel=3e-3)
    # capped at ``longest``; None when the far end was reached
    assert runlength.front_arrival(F[None], t[None], x[None], 20, float(t[250]), 1 / 1e4, 0.5 * exact) == 0.5 * exact
    full = np.exp(-a * np.maximum(x, 0))
    assert runlength.front_arrival(full[None], t[None], x[None], 20, 1.0, 1 / 1e4, 1.0) is None


def test_run_length_extends_until_the_pulse_reaches_the_far_end():
    """Random radius (eps = 0.8: beads 0.2-1.8 R0) slows the pulse: a first guess that is too short is
    extended from the measured front (speed and decay) until the far-end bead is compressed in every
    realization; the extended run is not wasteful: it ends within 1.3x the latest far-end peak time."""
    c = RandomChain(n_ordered=20, n_random=150, prop="radius", eps=0.8, n_realizations=2, seed=12345)
    obs = (PeakForce(Every(1)), PeakKE(Every(1)))

    def run_for(d):
        res = granlammps.run(c.timed(d, 30, lambda dt: obs), "chain")
        res.arrays.update(c.layout())
        return res

    speed = measured_speed(granlammps.run, 80, c.impact_velocity, c.radius)
    res = runlength.run_to_far_end(run_for, c.n_ordered, c.n, c.radius, speed, first_guess=0.6)
    tried = res.provenance["run_lengths_s"]
    assert res.provenance["reached_far_end"] and np.all(res["peak_force"][:, -1] > 0)
    assert len(tried) >= 2 and tried[-1] > tried[0]
    travel = runlength.travel_time(c.n, c.radius, speed)
    assert res.provenance["ordered_travel_time_s"] == travel and tried[0] == 0.6 * travel
    assert runlength.far_end_rule(c.n_ordered, speed, travel)(res, tried[-1]) is None
    assert tried[-1] < 1.3 * res["peak_force_time"][:, -1].max()
    # the fit of the extended run uses the whole window
    fc = fit_profiles(c.key, c.name, c.mean_positions(), res["peak_force"], res["peak_ke"], c.n_ordered)
    assert fc.fit_F.complete and fc.fit_F.x_end == pytest.approx(fc.x[decay.window(fc.x, c.n_ordered)][-1])
