"""Wavefront speed and amplitude extraction, and the speed-force scaling of the 1D chain."""
import numpy as np
import pytest

from granlammps.analysis.wavefront import Window, front, leading_peaks, speed_force_coefficient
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


def test_chain_speed_force_scaling():
    """1D Hertz chain (chain engine): V_hat = c F_hat^(1/6) with one c at two speeds a decade apart, c near B_hat."""
    from granlammps.reproduce.plane_waves import chain_run, normalised

    runs = [chain_run(30, v, 2.5e-8, 20) for v in (0.1, 1.0)]
    vf = np.array([normalised(r) for r in runs])
    c, p = speed_force_coefficient(vf[:, 0], vf[:, 1])
    assert p == pytest.approx(1 / 6, rel=2e-3)
    assert vf[0, 0] / vf[0, 1] ** (1 / 6) == pytest.approx(vf[1, 0] / vf[1, 1] ** (1 / 6), rel=1e-3)
    assert c == pytest.approx(planar.B_hat(), rel=0.03)
    # amplitude ~ v^(6/5) (Hertz)
    assert runs[1].front.amplitude / runs[0].front.amplitude == pytest.approx(10**1.2, rel=0.01)
    for r in runs:
        assert r.energy_rel_drift < 1e-7 and r.momentum_rel_drift < 1e-12
    s = STEEL
    assert planar.velocity_hat(runs[1].front.speed, s.E, s.nu, 5e-3, s.rho) == pytest.approx(vf[1, 0])
