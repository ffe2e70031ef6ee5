"""granlammps.analysis.sweeps on synthetic response curves with closed forms (SPEC.md §6 sweeps)."""
import numpy as np
import pytest

from granlammps.analysis import sweeps
from granlammps.errors import ScenarioError


def damped_curve(f, f0=60.0, zeta=0.01):
    """|H| of a damped oscillator (unit force over unit mass, frequencies in Hz): peak at f0 sqrt(1 - 2 zeta^2)."""
    return 1.0 / np.sqrt((f0**2 - f**2) ** 2 + (2 * zeta * f0 * f) ** 2)


class Counting:
    """evaluate() that records every frequency it is asked for."""

    def __init__(self, curve):
        self.curve, self.asked = curve, []

    def __call__(self, freqs):
        self.asked.extend(np.asarray(freqs).tolist())
        return self.curve(np.asarray(freqs))


def test_steady_amplitude_of_a_driven_damped_oscillator_after_its_transient():
    """x'' + 2 zeta w0 x' + w0^2 x = sin(w t) from rest: the transient decays as exp(-zeta w0 t); the steady
    amplitude is 1 / sqrt((w0^2 - w^2)^2 + (2 zeta w0 w)^2)."""
    w0, w, zeta = 2 * np.pi * 10.0, 2 * np.pi * 7.0, 0.05
    a_ss = 1.0 / np.sqrt((w0**2 - w**2) ** 2 + (2 * zeta * w0 * w) ** 2)
    phase = np.arctan2(2 * zeta * w0 * w, w0**2 - w**2)
    wd = w0 * np.sqrt(1 - zeta**2)
    t = np.linspace(0.0, 5.0, 500001)
    c1 = a_ss * np.sin(phase)                                  # x(0) = 0
    c2 = (zeta * w0 * c1 - a_ss * w * np.cos(phase)) / wd      # x'(0) = 0
    x = a_ss * np.sin(w * t - phase) + np.exp(-zeta * w0 * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
    assert abs(x[0]) < 1e-15 and abs(np.gradient(x, t)[0]) < 1e-3 * a_ss * w
    # the transient decays as exp(-zeta w0 t): rel. error measured 5.0e-4 from t = 2 s, 2.1e-5 from 3 s, 8.9e-7 from 4 s
    assert sweeps.steady_amplitude(t, x, start=4.0) == pytest.approx(a_ss, rel=1e-5)
    assert sweeps.steady_amplitude(t, x, start=2.0) == pytest.approx(a_ss, rel=5e-3)
    # the transient raises the all-time maximum (measured 1.36 a_ss); a static offset does not count
    assert sweeps.steady_amplitude(t, x) > 1.2 * a_ss
    assert sweeps.steady_amplitude(t, x + 3.0, start=4.0) == pytest.approx(a_ss, rel=1e-5)


def test_refined_peak_finds_the_damped_resonance_and_asks_each_frequency_once():
    f0, zeta = 60.0, 0.01
    exact = f0 * np.sqrt(1 - 2 * zeta**2)                      # 59.994
    ev = Counting(lambda f: damped_curve(f, f0, zeta))
    f, a = sweeps.refined_peak(ev, np.arange(50.0, 70.5, 1.0), [0.1, 0.01])
    fp, ap = sweeps.peak(f, a)
    assert abs(fp - exact) <= 0.005 + 1e-9                     # half the finest step
    assert ap == pytest.approx(damped_curve(exact, f0, zeta), rel=1e-3)
    assert len(ev.asked) == len(set(np.round(ev.asked, 9))) == f.size   # no point twice
    assert np.all(np.diff(f) > 0) and f[0] == 50.0 and f[-1] == 70.0
    # refinement grids: 21 coarse, 18 new at 0.1 Hz (59..61 less 59, 60, 61), 18 new at 0.01 Hz
    assert f.size == 21 + 18 + 18


def test_refined_peak_extends_a_grid_whose_peak_sits_on_its_edge():
    ev = Counting(lambda f: damped_curve(f, 72.3, 0.01))
    f, a = sweeps.refined_peak(ev, np.arange(50.0, 70.5, 1.0), [0.1])
    assert {71.0, 72.0, 73.0} <= set(f.tolist()) and 74.0 not in f       # extended until the peak is inside
    assert sweeps.peak(f, a)[0] == pytest.approx(72.3, abs=0.05 + 1e-9)
    # never beyond max_extend points, never below the floor
    f2, _ = sweeps.refined_peak(Counting(lambda f: 1.0 / f), np.array([2.0, 3.0, 4.0]), floor=0.5)
    assert f2[0] == 1.0


def test_undamped_response_from_rest_peaks_at_the_natural_frequency():
    """x'' + w0^2 x = sin(w t) from rest: x = (sin w t - (w/w0) sin w0 t) / (w0^2 - w^2); at resonance the
    amplitude grows as t / (2 w0), so a run of T seconds peaks within ~1/T of f0."""
    f0, duration = 60.037, 2.0
    t = np.linspace(0.0, duration, 40001)

    def amplitude(freqs):
        out = []
        for f in freqs:
            w, w0 = 2 * np.pi * f, 2 * np.pi * f0
            x = (np.sin(w * t) - (w / w0) * np.sin(w0 * t)) / (w0**2 - w**2)
            out.append(sweeps.steady_amplitude(t, x))
        return np.array(out)

    f, a = sweeps.refined_peak(amplitude, np.arange(50.0, 70.5, 1.0), [0.1, 0.01])
    fp, ap = sweeps.peak(f, a)
    assert abs(fp - f0) < 0.03                      # measured 0.003 Hz
    w0 = 2 * np.pi * f0
    # at resonance x = (sin w0 t - w0 t cos w0 t) / (2 w0^2): measured -0.28 %
    assert ap == pytest.approx(duration / (2 * w0), rel=0.05)


def duffing_upper_branch(f, gamma, f0=50.0, zeta=0.01, force=1.0):
    """Largest harmonic-balance amplitude A of x'' + 2 zeta w0 x' + w0^2 x + gamma x^3 = F cos(w t):
    ((w0^2 + 3/4 gamma A^2 - w^2)^2 + (2 zeta w0 w)^2) A^2 = F^2, a cubic in A^2."""
    w0 = 2 * np.pi * f0
    out = []
    for w in 2 * np.pi * np.atleast_1d(f):
        c, d = 0.75 * gamma, w0**2 - w**2
        roots = np.roots([c * c, 2 * c * d, d * d + (2 * zeta * w0 * w) ** 2, -force**2])
        real = roots[np.abs(roots.imag) < 1e-9 * np.abs(roots).max()].real
        out.append(np.sqrt(real[real > 0].max()))
    return np.array(out)


@pytest.mark.parametrize("gamma, side", [(4e10, "right"), (-4e10, "left")])
def test_jump_side_of_hardening_and_softening_duffing_curves(gamma, side):
    f = np.arange(40.0, 60.01, 0.25)
    a = duffing_upper_branch(f, gamma)
    left, right = sweeps.side_slopes(f, a)
    assert sweeps.jump_side(f, a) == side
    assert max(left, right) > 5 * min(left, right)   # a real jump: measured ratios 11.7 and 12.8
    fp, _ = sweeps.peak(f, a)
    assert (fp > 50.5) if side == "right" else (fp < 49.5)   # the backbone bends away from f0


def test_refinement_grid_about_the_peak():
    f = np.array([1.0, 2.0, 3.0, 4.0])
    new = sweeps.refinement(f, [0.0, 1.0, 3.0, 2.0], 0.25, 1.0)
    assert np.allclose(new, [2.25, 2.5, 2.75, 3.25, 3.5, 3.75])


@pytest.mark.parametrize("call, field", [
    (lambda: sweeps.refinement([1.0, 2.0], [1.0, 2.0], 0.0, 1.0), "step"),
    (lambda: sweeps.refinement([1.0, 2.0], [1.0, 2.0], 0.5, 0.1), "half_width"),
    (lambda: sweeps.steady_amplitude([0.0, 1.0], [1.0]), "x"),
    (lambda: sweeps.steady_amplitude([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], start=5.0), "start"),
    (lambda: sweeps.peak([1.0, 2.0], [1.0]), "amps"),
    (lambda: sweeps.refined_peak(lambda f: f, [2.0, 1.0]), "grid"),
    (lambda: sweeps.refined_peak(lambda f: -(f - 5) ** 2, np.arange(10.0), [2.0]), "steps"),
])
def test_refused_input(call, field):
    with pytest.raises(ScenarioError, match=rf"^{field}: must be"):
        call()
