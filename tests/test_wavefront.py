"""Wavefront speed and amplitude extraction, and the speed-force scaling of the 1D chain."""
import numpy as np
import pytest

from granlammps.analysis.wavefront import front, leading_peaks, normalised, per_contact_force, speed_force_coefficient
from granlammps.analysis.windows import Window
from granlammps.errors import ScenarioError
from granlammps.physics.materials import STEEL
from granlammps.theory import planar


def _pulses(t, centres, amps, width=3e-6):
    return amps[None, :] * np.exp(-(((t[:, None] - centres[None, :]) / width) ** 2))


def test_leading_peak_refined_between_samples():
    t = np.arange(0, 2e-4, 5e-7)
    centres = np.array([3.13e-5, 7.77e-5])
    f = _pulses(t, centres, np.array([10.0, 20.0]), width=6e-6)
    tp, fp = leading_peaks(t, f)
    assert np.allclose(tp, centres, atol=2e-8)  # 25x finer than the sampling
    assert np.allclose(fp, [10.0, 20.0], rtol=2e-3)


def test_leading_pulse_is_first_large_maximum():
    t = np.arange(0, 1e-4, 2.5e-7)
    lead = _pulses(t, np.array([2e-5]), np.array([100.0]))[:, 0]
    tail = _pulses(t, np.array([6e-5]), np.array([120.0]))[:, 0]
    noise = _pulses(t, np.array([5e-6]), np.array([10.0]))[:, 0]  # below half the maximum: ignored
    tp, fp = leading_peaks(t, (lead + tail + noise)[:, None])
    assert tp[0] == pytest.approx(2e-5, abs=1e-8) and fp[0] == pytest.approx(100.0, rel=1e-3)


def test_front_recovers_speed_and_amplitude():
    n, h, V = 40, 8.66e-3, 612.0
    depth = np.arange(n) * h
    t = np.arange(0, 1e-3, 5e-7)
    f = _pulses(t, 2e-5 + depth / V, np.full(n, 137.0))
    fr = front(t, f, depth)
    assert fr.speed == pytest.approx(V, rel=1e-5)
    assert fr.amplitude == pytest.approx(137.0, rel=1e-4)
    assert fr.window == Window(10, 35)


def test_refuses_too_few_layers_and_missing_pulse():
    t = np.linspace(0, 1, 50)
    with pytest.raises(ScenarioError, match="layers"):
        front(t, np.zeros((50, 5)), np.arange(5.0))
    with pytest.raises(ScenarioError, match="forces"):
        front(t, np.zeros((50, 12)), np.arange(12.0))


def test_coefficient_fit():
    F = np.array([1e-6, 1e-5, 1e-4])
    c, p = speed_force_coefficient(2.0 * F ** (1 / 6), F)
    assert c == pytest.approx(2.0, rel=1e-12) and p == pytest.approx(1 / 6, rel=1e-10)


def test_per_contact_force_shares_the_pair_force():
    lc = np.arange(12.0).reshape(2, 3, 2)  # (T, L, classes I and II)
    f = per_contact_force(lc, 2)
    assert f.shape == (2, 3)
    assert np.allclose(f, (lc[..., 0] + lc[..., 1]) / 2)


def test_normalised_units():
    """(4.13): V_hat = V beta / R, F_hat = F / (K R^1.5)."""
    s, R = STEEL, 5e-3
    fr = front(*_synthetic_front(612.0, 137.0))
    vh, fh = normalised(fr, s.E, s.nu, R, s.rho)
    assert vh == pytest.approx(fr.speed * planar.time_scale(s.E, s.nu, R, s.rho) / R, rel=1e-14)
    assert fh == pytest.approx(fr.amplitude / (planar.contact_stiffness(s.E, s.nu, R) * R**1.5), rel=1e-14)


def _synthetic_front(V, amp, n=40, h=8.66e-3):
    depth = np.arange(n) * h
    t = np.arange(0, 1e-3, 5e-7)
    return t, _pulses(t, 2e-5 + depth / V, np.full(n, amp)), depth


def test_chain_speed_force_scaling():
    """1D Hertz chain (chain engine): V_hat = c F_hat^(1/6) with one c at two speeds a decade apart, c near B_hat."""
    from granlammps import run
    from granlammps.analysis.planar_runs import chain_run

    s, R = STEEL, 5e-3
    runs = [chain_run(lambda sc: run(sc, "chain"), 30, v, 2.5e-8, 20, R) for v in (0.1, 1.0)]
    vf = np.array([normalised(r.front, s.E, s.nu, R, s.rho) for r in runs])
    c, p = speed_force_coefficient(vf[:, 0], vf[:, 1])
    # Hertz chains are scale invariant: measured p - 1/6 at 1.2e-7 relative, the two c's at 5.3e-8
    assert p == pytest.approx(1 / 6, rel=2e-6)
    assert vf[0, 0] / vf[0, 1] ** (1 / 6) == pytest.approx(vf[1, 0] / vf[1, 1] ** (1 / 6), rel=1e-6)
    # the discrete chain is 1.23 % faster than the long-wave B_hat (as A in chain-solitary, 1.3 %)
    assert c / planar.B_hat() == pytest.approx(1.0123, abs=0.002)
    # amplitude ~ v^(6/5) (Hertz): measured 1.7e-7 relative
    assert runs[1].front.amplitude / runs[0].front.amplitude == pytest.approx(10**1.2, rel=2e-6)
    for r in runs:
        assert r.energy_rel_drift < 1e-7 and r.momentum_rel_drift < 1e-12
    assert planar.velocity_hat(runs[1].front.speed, s.E, s.nu, R, s.rho) == pytest.approx(vf[1, 0])


def test_front_reports_the_spread_of_its_peaks_and_is_immutable():
    n, h, V = 40, 8.66e-3, 612.0
    depth = np.arange(n) * h
    t = np.arange(0, 1e-3, 5e-7)
    amps = np.where(np.arange(n) % 2 == 0, 100.0, 110.0)  # alternate pairs 10 % apart
    fr = front(t, _pulses(t, 2e-5 + depth / V, amps), depth)
    # (max - min) / mean over the window 10..34: 10 / 105; measured 0.095394, 1.6e-3 off (the peaks' own
    # 1e-4 read 10x larger in a difference of 10 %)
    assert fr.amplitude_spread == pytest.approx(10.0 / 105.0, rel=2e-2)
    with pytest.raises(AttributeError):
        fr.speed = 0.0


def test_three_samples_are_enough_for_a_peak():
    t = np.array([0.0, 1.0, 2.0])
    tp, fp = leading_peaks(t, np.array([[1.0], [2.0], [1.0]]))
    assert tp[0] == 1.0 and fp[0] == 2.0  # the parabola through a symmetric triple peaks at its middle
    with pytest.raises(ScenarioError, match="forces"):
        leading_peaks(t[:2], np.array([[1.0], [2.0]]))
