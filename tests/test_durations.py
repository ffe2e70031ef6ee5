"""The run-length rule of the planar-impact studies (granlammps.analysis.durations)."""
import numpy as np
import pytest

from granlammps import run
from granlammps.analysis import durations
from granlammps.analysis.durations import chain_guess, chain_pass, grow_until_passed, passing_time, pulse_passed
from granlammps.analysis.planar_runs import chain_scene, equivalent_duration, impact_scene
from granlammps.analysis.runlength import extend_until_reached
from granlammps.build.packings import hexagonal_2d

R, DT, EVERY = 5e-3, 2.5e-8, 20


def test_pulse_passed_needs_a_peak_before_the_last_samples():
    h = np.zeros(20)
    assert not pulse_passed(h)  # never reached
    h[-2] = 1.0
    assert not pulse_passed(h)  # still rising at the end
    h[10] = 2.0
    assert pulse_passed(h)


def test_grow_until_passed_extends_by_the_growth_factor_and_stops():
    """A fake run whose pulse peaks at contact 0 at t = 1 (samples every 0.1): 0.5, 0.8 and 1.28 are too
    short (1.28 ends two samples after the peak), 2.048 is long enough."""

    def run_for(duration):
        t = np.arange(0.0, duration, 0.1)
        return {"contact_force": np.exp(-((t - 1.0) / 0.1) ** 2)[None, :, None]}

    ext = extend_until_reached(run_for, 0.5, grow_until_passed(0), durations.MAX_EXTENSIONS)
    assert ext.tried == pytest.approx([0.5, 0.8, 1.28, 2.048])
    assert ext.reached
    never = extend_until_reached(lambda d: {"contact_force": np.zeros((1, 5, 1))}, 1.0, grow_until_passed(0),
                                 durations.MAX_EXTENSIONS)
    assert len(never.tried) == durations.MAX_EXTENSIONS + 1 and not never.reached


def test_chain_pass_runs_until_the_window_is_passed():
    """A first run cut to a third of the guess is too short: the rule runs again, 1.6x the guess."""
    n, v = 30, 1.0
    tried = []

    def run_for(d):
        tried.append(d)
        return run(chain_scene(n, v, d / 3 if len(tried) == 1 else d, DT, EVERY, R), "chain")

    res, fr = chain_pass(run_for, n, v, 2 * R)
    assert tried == [chain_guess(n, v), durations.GROWTH * chain_guess(n, v)]
    assert pulse_passed(res["contact_force"][0][:, fr.window.last])
    # the 1D steel chain's front at 1 m/s: 668.24 m/s measured (Nesterenko's long-wave speed ~ 690 m/s)
    assert fr.speed == pytest.approx(668.24, rel=1e-4)


def test_packing_duration_is_the_margin_times_the_equivalent_chains_passing_time():
    pk = hexagonal_2d(30, R=R)
    d = equivalent_duration(lambda s: run(s, "chain"), pk, 1.0, DT, EVERY, R)
    _, fr = chain_pass(lambda t: run(impact_scene(pk, 1.0, 90.0, t, DT, EVERY), "chain"), pk.n_layers, 1.0, 2 * R)
    assert d == passing_time(fr) == durations.DURATION_MARGIN * fr.peak_time[fr.window.last]


def test_oblique_runs_last_longer_by_the_oblique_factor():
    pk = hexagonal_2d(12, R=R)
    normal, oblique = (equivalent_duration(lambda s: run(s, "chain"), pk, 1.0, DT, EVERY, R, theta_deg=th)
                       for th in (90.0, 60.0))
    assert oblique == normal * durations.OBLIQUE_DURATION
