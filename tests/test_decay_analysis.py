"""Decay fits, transition (2.4), semi-analytics (2.12-2.15), pulse tracking: closed forms and synthetic data."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granlammps.analysis import decay, energetics, pulses
from granlammps.errors import ScenarioError
from granlammps.theory import random_chain as th


def _two_regime(x, alpha, beta, F01):
    """Profile following F01 e^{-alpha x} up to the W_{-1} crossing with a power law through a chosen F02."""
    F02 = F01 * np.exp(-alpha * 2.0) * 2.0**beta  # crossing at x = 2 m (and a smaller one)
    return np.maximum(F01 * np.exp(-alpha * x), F02 * x**-beta * (x > 1.0)), F02


def test_lambert_w_transition_is_the_larger_crossing():
    alpha, beta, F01 = 1.0, 0.6, 1.0
    _, F02 = _two_regime(np.ones(1), alpha, beta, F01)
    x0 = th.transition_distance(alpha, beta, F01, F02)
    assert x0 == pytest.approx(2.0, rel=1e-12)
    small = th.transition_distance(alpha, beta, F01, F02, branch=0)
    assert small < beta / alpha < x0  # the two roots bracket the maximum of the log difference
    for root in (x0, small):
        assert F01 * np.exp(-alpha * root) == pytest.approx(F02 * root**-beta, rel=1e-12)
    assert np.isnan(th.transition_distance(1.0, 0.5, 1.0, 1e3))  # power law above the exponential everywhere
    with pytest.raises(ScenarioError, match="alpha_F"):
        th.transition_distance(-1.0, 0.5, 1.0, 1.0)


def test_segmented_fit_recovers_synthetic_regimes():
    x = (np.arange(800) - 100 + 0.5) * 0.01
    y, F02 = _two_regime(np.maximum(x, 1e-3), 1.2, 0.7, 1.0)
    fit = decay.fit_decay(x, y, 100)
    assert fit.regime2
    assert fit.alpha == pytest.approx(1.2, rel=1e-3)
    assert fit.beta == pytest.approx(0.7, rel=1e-3)
    assert fit.x0 == pytest.approx(2.0, abs=0.02)  # within two bead spacings of the true break
    assert decay.crossing(fit, 0.5, 7.0) == pytest.approx(fit.x0, rel=1e-9)


def test_window_cut_short_by_an_unreached_pulse_is_flagged():
    """Beads with F_m = 0 (never reached) end the window; below MIN_WINDOW_FRACTION of the rule's
    window the fit is flagged incomplete (its alpha must not be reported), above it not."""
    x = (np.arange(600) - 100 + 0.5) * 0.01
    y = np.exp(-0.5 * np.maximum(x, 0))
    full = decay.fit_decay(x, y, 100)
    assert full.complete and full.window_fraction == pytest.approx(1.0)
    cut = y.copy()
    cut[400:] = 0.0  # pulse stopped at bead 400: window 105..399 of the rule's 105..574
    short = decay.fit_decay(x, cut, 100)
    assert short.window_fraction == pytest.approx((x[399] - x[105]) / (x[574] - x[105]))
    assert not short.complete and not short.as_dict()["complete"]
    assert short.alpha == pytest.approx(0.5, rel=1e-9)  # the number is there, but flagged
    nearly = y.copy()
    nearly[560:] = 0.0
    assert decay.fit_decay(x, nearly, 100).complete


def test_pure_exponential_has_no_regime_two():
    x = (np.arange(500) - 50 + 0.5) * 0.01
    rng = np.random.default_rng(0)
    y = 0.9 * np.exp(-0.4 * x) * np.exp(0.01 * rng.standard_normal(x.size))
    fit = decay.fit_decay(x, y, 50)
    assert not fit.regime2 and np.isnan(fit.beta)
    assert fit.alpha == pytest.approx(0.4, rel=0.02)


def test_semi_analytics_solve_dx_dt_equals_A_F_one_sixth():
    A, alpha, beta, F01 = 260.0, 1.0, 0.6, 300.0
    F02 = F01 * np.exp(-alpha * 2.0) * 2.0**beta
    x0 = th.transition_distance(alpha, beta, F01, F02)

    def rhs(t, x):
        F = F01 * np.exp(-alpha * x) if x[0] < x0 else F02 * x**-beta
        return A * F ** (1 / 6)

    t = np.linspace(0, 0.03, 300)
    sol = solve_ivp(rhs, (0, t[-1]), [0.0], t_eval=t, rtol=1e-11, atol=1e-13, max_step=1e-5)
    x, F = th.pulse(t, A, alpha, F01, beta, F02)
    np.testing.assert_allclose(x, sol.y[0], rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(F, np.where(x < x0, F01 * np.exp(-alpha * x), F02 * np.maximum(x, 1e-9) ** -beta),
                               rtol=1e-6)
    t0 = th.t_transition(A, alpha, F01, x0)
    assert th.regime1(t0, A, alpha, F01)[0] == pytest.approx(x0, rel=1e-12)


def test_pulse_tracking_finds_transition_and_silent_region():
    N, T = 400, 200
    time = np.arange(T) * 1e-5
    beads = np.arange(N)
    F = np.zeros((T, N))
    for j in range(T):
        centre = 20 + 1.5 * j
        lead = 100.0 * np.exp(-j / 60)
        F[j] += lead * np.exp(-0.5 * ((beads - centre) / 1.5) ** 2)
        F[j] += 20.0 * np.exp(-0.5 * ((beads - 0.3 * centre) / 3.0) ** 2) * (j > 10)  # slow scatter behind
    tr = pulses.track(time, F)
    j_true = int(np.ceil(60 * np.log(100 / 20)))  # lead amplitude drops below the scatter's 20 N
    assert abs(tr.transition_index - j_true) <= 1
    assert tr.lead_bead[50] == int(round(20 + 75))
    assert tr.silent_beads[50] > 50  # big gap between the pulse at 95 and the scatter near 28


def test_pulse_reaching_the_far_end_is_no_transition():
    """A strong pulse that runs into the far end while the scatter behind it stays weaker: the end
    beads keep a small residual force (the free end flies off), the global maximum is then behind the
    front, but that is no transition."""
    N, T = 200, 200
    time = np.arange(T) * 1e-5
    beads = np.arange(N)
    F = np.zeros((T, N))
    for j in range(T):
        centre = 20 + 1.5 * j
        if centre < N:
            F[j] += 100.0 * np.exp(-0.5 * ((beads - centre) / 1.5) ** 2)
        else:
            F[j, -3:] += 5.0  # residual compression of the last beads
        F[j] += 20.0 * np.exp(-0.5 * ((beads - 0.3 * (20 + 1.5 * j)) / 3.0) ** 2) * (j > 10)
    tr = pulses.track(time, F)
    assert tr.transition_index == -1 and tr.transition_bead == -1 and np.isnan(tr.transition_time)


def test_virial_sums_closed_form_on_exact_identity():
    dt, C = 1e-3, 2.0
    t = np.arange(0, 1.0 + dt / 2, dt)
    ke = C * (5 / 9 + 0.1 * np.sin(7 * t))
    pe = C - ke
    g = np.concatenate([[0], np.cumsum(0.5 * dt * ((2 * ke - 2.5 * pe)[1:] + (2 * ke - 2.5 * pe)[:-1]))])
    s = energetics.virial_sums(t, ke, pe, g, C, dt)
    assert s["err_energy"] < 1e-12 and s["err_virial"] < 1e-12


def test_the_shortest_window_a_fit_accepts():
    """A fit needs > 0 on at least 2 MIN_POINTS + 2 beads of the window: one bead fewer is refused."""
    x = (np.arange(300) - 100 + 0.5) * 0.01
    need = 2 * decay.MIN_POINTS + 2
    first = decay.window(x, 100).start
    for reached, ok in ((need, True), (need - 1, False)):
        y = np.exp(-0.5 * np.maximum(x, 0))
        y[first + reached:] = 0.0
        if ok:
            assert decay.fit_decay(x, y, 100).alpha == pytest.approx(0.5, rel=1e-9)
        else:
            with pytest.raises(ScenarioError, match=f"at least {need} beads"):
                decay.fit_decay(x, y, 100)


def test_one_exponential_fit_has_no_regime_two_in_its_window():
    # x_break = x_end: regime II covers none of the window (what the transition report's coverage reads)
    x = (np.arange(500) - 50 + 0.5) * 0.01
    fit = decay.fit_decay(x, 0.9 * np.exp(-0.4 * np.maximum(x, 0)), 50)
    assert not fit.regime2 and fit.x_break == fit.x_end > fit.x_start and np.isnan(fit.x0)


def test_no_transition_distance_when_the_tail_does_not_decay():
    # exponential decay, then a tail that grows again (beta < 0): segmented, but no crossing distance
    x = (np.arange(800) - 100 + 0.5) * 0.01
    xp = np.maximum(x, 1e-3)
    y = np.where(xp < 3.0, np.exp(-1.2 * xp), np.exp(-3.6) * (xp / 3.0) ** 0.8)
    fit = decay.fit_decay(x, y, 100)
    assert fit.regime2 and fit.alpha > 0 and fit.beta < 0
    assert np.isnan(fit.x0)


def test_a_point_decay_fit_covers_its_whole_window():
    # the sq2d rays' fits are made on their own window: complete (reported as such in the values)
    from granlammps.analysis.point_decay import fit_segments

    x = np.linspace(0.1, 2.0, 60)
    fit = fit_segments(x, np.exp(-0.7 * x))
    assert fit.window_fraction == 1.0 and fit.complete and fit.as_dict()["complete"]


def test_fitted_curves_bead_lookup_and_ordered_mean():
    x = (np.arange(800) - 100 + 0.5) * 0.01
    y, _ = _two_regime(np.maximum(x, 1e-3), 1.2, 0.7, 1.0)
    fit = decay.fit_decay(x, y, 100)
    # the figures draw these: regime I and II as fitted (measured 5.3e-5 and 1.2e-3 off the synthetic profile;
    # II is read at the nearest bead at or after x)
    x1, x2 = np.array([0.5, 1.5]), np.array([3.0, 5.0])
    np.testing.assert_allclose(fit.curve_I(x1), np.exp(-1.2 * x1), rtol=5e-4)
    np.testing.assert_allclose(fit.curve_II(x2), y[np.searchsorted(x, x2)], rtol=1.2e-2)
    assert decay.bead_at(x, x[123] + 1e-4) == 123 and decay.bead_at(x, float("nan")) == -1
    # the ordered beads skip .. n - skip/2: 20 .. 89 of 100 (a profile equal to its index averages 54.5)
    assert decay.ordered_mean(np.arange(150.0), 100) == pytest.approx(54.5)
