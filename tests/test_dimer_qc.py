"""Quasi-continuum theory of the nonlocal dimer chain (SPEC.md §5, (5.7)-(5.18))."""
import math

import numpy as np
import pytest

from granlammps.errors import ScenarioError
from granlammps.theory import dimer_qc as qc

EPS = np.array([0.02, 0.0711, 0.165, 0.4, 0.7, 0.95])
ALPHA = np.array([0.1, 0.6436, 1.0, 1.28])


def _acoustic_ratio(z, eps, alpha):
    """V/U of the acoustic Bloch mode of (5.4) linearised about a uniform strain, z = i k a (complex allowed).

    u_{2n} = U e^{2nz}, v_{2n+1} = V e^{2nz} (V phased at the heavy site).  The linear stiffnesses
    are the slopes of the Hertz forces at the overlaps of a uniform strain: heavy-light overlap d,
    heavy-heavy 2d; the common factor (3/2) d^{1/2} only rescales omega^2.
    """
    d, h = 1.0, 1e-6
    k_hl = alpha * ((d + h) ** 1.5 - (d - h) ** 1.5) / (2 * h) / (1.5 * d**0.5)
    k_hh = ((2 * d + h) ** 1.5 - (2 * d - h) ** 1.5) / (2 * h) / (1.5 * d**0.5)
    e2, em2 = np.exp(2 * z), np.exp(-2 * z)
    K11 = 2 * k_hl + k_hh * (2 - e2 - em2)
    K12, K21, K22 = -k_hl * (1 + em2), -k_hl * (1 + e2), 2 * k_hl
    # det(K - w2 diag(1, eps)) = eps w2^2 - (eps K11 + K22) w2 + (K11 K22 - K12 K21) = 0, small root
    bq, cq = eps * K11 + K22, K11 * K22 - K12 * K21
    w2 = 2 * cq / (bq + np.sqrt(bq**2 - 4 * eps * cq))
    return -K21 / (K22 - eps * w2)


def _taylor(f, n, rho=0.15, m=64):
    """First n Taylor coefficients of an analytic f at 0 (Cauchy integral on |z| = rho, FFT)."""
    z = rho * np.exp(2j * np.pi * np.arange(m) / m)
    c = np.fft.fft(f(z)) / m
    return c[:n] / rho ** np.arange(n)


def test_coefficients_are_the_acoustic_eigenvector_expansion():
    worst = 0.0
    for e in EPS:
        for al in ALPHA:
            t = _taylor(lambda z: _acoustic_ratio(z, e, al), 5)
            assert np.max(np.abs(t.imag)) < 1e-10
            b = np.array([1.0, *[float(x) for x in qc.coefficients(e, al)]])
            worst = max(worst, np.max(np.abs(t.real - b) / np.maximum(1, np.abs(b))))
    assert worst < 3e-9  # measured 2.1e-10 (finite-difference Hertz slopes, step 1e-6)


def test_coefficients_eps_to_zero_are_midpoint_light_bead():
    # massless light beads sit midway: v = (u(x) + u(x + 2a)) / 2 -> b_n = 2^n / (2 n!)
    b = qc.coefficients(1e-12, 0.6436)
    expected = [2**n / (2 * math.factorial(n)) for n in range(1, 5)]
    assert np.allclose([float(x) for x in b], expected, rtol=1e-10)


def test_coefficients_broadcast():
    b1, b2, b3, b4 = qc.coefficients(EPS[:, None], ALPHA[None, :])
    assert b4.shape == (EPS.size, ALPHA.size)
    assert b2[2, 1] == pytest.approx(float(qc.coefficients(EPS[2], ALPHA[1])[1]), rel=1e-15)


def test_zero_curves_against_polynomial_roots():
    e = np.linspace(0.01, 0.95, 12)
    # P = 0 squared out: 2 (1 - eps) alpha^2 - sqrt2 eps (6 - eps) alpha - 4 eps^2 = 0, positive root
    p_roots = [max(np.roots([2 * (1 - x), -math.sqrt(2) * x * (6 - x), -4 * x * x]).real) for x in e]
    assert np.allclose(qc.p_zero_alpha(e), p_roots, rtol=1e-12)
    # Q = 0: alpha (1 - eps) - sqrt2 eps (3 - eps) = 0
    q_roots = [np.roots([1 - x, -math.sqrt(2) * x * (3 - x)])[0] for x in e]
    assert np.allclose(qc.q_zero_alpha(e), q_roots, rtol=1e-12)
    # SPEC: Q = 0 at eps = 0.7 needs alpha ~ 7.6 > alpha_max; at the SPSW eps = 0.165 alpha ~ 0.79
    assert qc.q_zero_alpha(0.7) == pytest.approx(7.59, abs=0.01)
    assert qc.q_zero_alpha(0.165) == pytest.approx(0.7923, abs=1e-4)
    # small eps: alpha_P ~ sqrt2 (6 + sqrt52)/4 eps, alpha_Q ~ 3 sqrt2 eps
    assert qc.p_zero_alpha(1e-8) / 1e-8 == pytest.approx(math.sqrt(2) * (6 + math.sqrt(52)) / 4, rel=1e-6)
    assert qc.q_zero_alpha(1e-8) / 1e-8 == pytest.approx(3 * math.sqrt(2), rel=1e-6)


def _light_residual_fit(e, al, a, n=128, amp=0.3):
    """(P, Q) fitted to the light equation's residual / a^{9/2} for u = -x - amp sin x (periodic strain).

    Discrete (5.4) forces with shifts x -/+ 2a, v from the ansatz with the b_n under test, u_tt from
    the discrete heavy equation and its x-derivatives spectrally; least squares on the two monomials.
    """
    x = 2 * np.pi * np.arange(n) / n
    b1, b2, b3, b4 = [float(b) for b in qc.coefficients(e, al)]
    u = lambda y: -y - amp * np.sin(y)
    v = lambda y: (u(y) + b1 * a * (-1 - amp * np.cos(y)) + b2 * a**2 * amp * np.sin(y)
                   + b3 * a**3 * amp * np.cos(y) - b4 * a**4 * amp * np.sin(y))
    H = (al * ((v(x - 2 * a) - u(x)) ** 1.5 - (u(x) - v(x)) ** 1.5)
         + (u(x - 2 * a) - u(x)) ** 1.5 - (u(x) - u(x + 2 * a)) ** 1.5)
    k, Hk = np.fft.fftfreq(n, 1 / n), np.fft.fft(H)
    der = lambda m: np.fft.ifft((1j * k) ** m * Hk).real
    vtt = H + b1 * a * der(1) + b2 * a**2 * der(2) + b3 * a**3 * der(3)
    R = e * vtt - al * ((u(x) - v(x)) ** 1.5 - (v(x) - u(x + 2 * a)) ** 1.5)
    s, sx, sxx = 1 + amp * np.cos(x), -amp * np.sin(x), -amp * np.cos(x)
    A = np.stack([s**-1.5 * sx**3, s**-0.5 * sx * sxx], 1)
    return np.linalg.lstsq(A, R / a**4.5, rcond=None)[0]


@pytest.mark.parametrize("e, al", [(0.3, 0.5), (0.165, 0.6436), (0.07, 1.2)])
def test_residuals_are_the_light_equation_remainder(e, al):
    c = (4 * _light_residual_fit(e, al, 0.01) - _light_residual_fit(e, al, 0.02)) / 3  # O(a^2) remainder
    p, q = qc.residuals(e, al)
    assert c == pytest.approx([float(p), float(q)], rel=2e-4)  # measured <= 1.8e-5


def test_residuals_vanish_on_their_curves_and_never_both():
    e = np.linspace(0.01, 0.95, 12)
    p_on_p, q_on_p = qc.residuals(e, qc.p_zero_alpha(e))
    p_on_q, q_on_q = qc.residuals(e, qc.q_zero_alpha(e))
    p0, q0 = qc.residuals(e, 0.6436)
    assert np.max(np.abs(p_on_p / p0)) < 1e-13 and np.max(np.abs(q_on_q / q0)) < 1e-13  # measured 4e-16, 0
    # measured min |Q|/|Q(0.6436)| on P = 0: 0.047, min |P|/|P(0.6436)| on Q = 0: 0.021
    assert np.all(np.abs(q_on_p) > 2e-3 * np.abs(q0)) and np.all(np.abs(p_on_q) > 2e-3 * np.abs(p0))
    assert np.all(qc.p_zero_alpha(e) != qc.q_zero_alpha(e))


def _nesterenko_residual(d, kappa, B, V2, n=4001):
    """max |V^2 s - [s^{3/2} + (d^2/16) s^{1/2} s'' + (d^2/24)(s^{3/2})'']| / B^{3/2}, s = B cos^4(kappa x).

    The travelling-wave equation of the homogeneous chain (unit stiffness, spacing d, x in units of
    d^{5/2}-scaled time): centring u_n - u_{n+1} at x_{n+1/2} gives the overlap d s + (d^3/24) s'',
    the force d^{3/2} (s^{3/2} + (d^2/16) s^{1/2} s''), and u_tt = -d (F_x + (d^2/24) F_xxx); one
    integration of the travelling wave gives this equation (velocity V^2 in units of d^{5/2}).
    """
    x = np.linspace(-0.45 * np.pi / kappa, 0.45 * np.pi / kappa, n)
    s = B * np.cos(kappa * x) ** 4
    hx = x[1] - x[0]
    d2 = lambda f: np.gradient(np.gradient(f, hx), hx)
    rhs = s**1.5 + d**2 / 16 * np.sqrt(s) * d2(s) + d**2 / 24 * d2(s**1.5)
    return np.max(np.abs(V2 * s - rhs)[5:-5]) / B**1.5


def test_width_at_eps_one_is_nesterenko():
    # w/a(1) = sqrt2 pi sqrt(5/4) = pi sqrt10 / 2 = 4.967: the cos^4 support of the homogeneous chain
    # with spacing a (at eps = 1 on Q = 0, alpha -> infinity and the heavy-light contacts dominate)
    w1 = float(qc.width_over_a(1.0))
    assert w1 == pytest.approx(math.pi * math.sqrt(10) / 2, rel=1e-14)
    # ... and that support does solve the homogeneous chain's long-wave equation (derived independently)
    d = 1.0
    kappa, B = math.pi / (w1 * d), 1e-3
    V2 = 0.8 * math.sqrt(B)  # c^4 balance: V^2 = 2 d^2 kappa^2 B^{1/2} with d^2 kappa^2 = 2/5
    assert _nesterenko_residual(d, kappa, B, V2) < 5e-6  # measured 4.3e-7 (finite differences)
    assert _nesterenko_residual(d, 1.1 * kappa, B, V2) > 1e-2  # a wrong width fails: measured 4.2e-2


def test_width_eps_to_zero_is_nesterenko_in_heavy_spacing():
    # massless light beads: a homogeneous chain of heavy beads 2a apart, width 5 heavy spacings
    assert qc.width_over_a(1e-12) == pytest.approx(2 * math.pi * math.sqrt(10) / 2, rel=1e-10)
    w = qc.width_over_a(np.array([0.01, 0.165, 0.7, 1.0]))
    assert np.all(np.diff(w) < 0)


def _nesterenko_B(Vt, d, k):
    """Strain amplitude of the homogeneous chain (stiffness k, spacing d): V_t^2 = (4/5) k d^{5/2} B^{1/2}."""
    return (5 * Vt**2 / (4 * k * d**2.5)) ** 2


@pytest.mark.parametrize("e", [1e-7, 1 - 1e-7])
def test_speed_force_limits_are_nesterenko(e):
    a, V = 1.3, 0.02
    Vt = V * float(qc.time_scale(e, a))  # speed in the time of (5.4)
    al = float(qc.q_zero_alpha(e))
    if e < 0.5:  # heavy chain, spacing 2a, unit stiffness (alpha -> 0)
        B_ref = _nesterenko_B(Vt, 2 * a, 1.0)
    else:  # spacing a, stiffness alpha (alpha -> infinity); heavy-heavy adds 2 sqrt2 / alpha
        B_ref = _nesterenko_B(Vt, a, al + 2 * math.sqrt(2))
    assert float(qc.strain_amplitude(e, V)) == pytest.approx(B_ref, rel=2e-6)  # measured 1.1e-7, 1.3e-7


def test_time_scale_is_long_wave_sound_speed_on_q_zero():
    e = EPS[:-1]
    a = 1.0 + (math.sqrt(2) - 1)  # R2 = (sqrt2 - 1) R1, the touching intruder
    al = qc.q_zero_alpha(e)
    # linear long-wave: (1+eps) u_tt = 2a d/dx[F], F = ((2a s)^{3/2} + alpha (a s)^{3/2}); slope (3/2) s^{1/2}
    c2 = 2 * a * (2 * a) ** 1.5 * 1.5 / (1 + e) + 2 * a * al * a**1.5 * 1.5 / (1 + e)
    assert np.allclose(qc.time_scale(e, a) ** 2, c2, rtol=1e-13)


def test_speed_amplitude_round_trip_and_forces():
    e, V = np.array([0.05, 0.165, 0.7, 1.0]), np.array([0.1, 0.3, 1.0, 2.0])
    B = qc.strain_amplitude(e, V)
    assert np.allclose(qc.speed_of_amplitude(e, B), V, rtol=1e-14)
    assert np.allclose(B / V**4, 9 / 4 * ((15 - 2 * e - 8 * e**2) / (12 - e - 7 * e**2)) ** 2, rtol=1e-14)
    f_hh, f_hl = qc.contact_force_amplitudes(1e-3, 0.6436, 1.4142)
    assert f_hh == pytest.approx((2 * 1.4142e-3) ** 1.5) and f_hl == pytest.approx(0.6436 * 1.4142e-3**1.5)
    # independent of the length unit: a -> 2a with B -> B/2 gives the same forces
    assert qc.contact_force_amplitudes(0.5e-3, 0.6436, 2 * 1.4142)[0] == pytest.approx(f_hh, rel=1e-14)


def test_cos4_profile_support_peak_and_area():
    e, B, a = 0.165, 2e-3, 1.4
    w = a * float(qc.width_over_a(e))
    xi = np.linspace(-w, w, 200001)
    s = qc.cos4_profile(xi, e, B, a=a)
    assert s.max() == pytest.approx(B) and s[np.abs(xi) > w / 2].max() == 0.0
    assert np.trapezoid(s, xi) == pytest.approx(3 * B * w / 8, rel=1e-8)  # int cos^4 = 3/8 of the support


@pytest.mark.parametrize("call, field", [
    (lambda: qc.coefficients(0.0, 0.5), "eps"),
    (lambda: qc.coefficients(1.2, 0.5), "eps"),
    (lambda: qc.coefficients(0.3, 0.0), "alpha"),
    (lambda: qc.coefficients(0.3, np.array([0.5, -1.0])), "alpha"),
    (lambda: qc.residuals(0.3, -0.1), "alpha"),
    (lambda: qc.width_over_a(-0.1), "eps"),
    (lambda: qc.width_over_a(float("nan")), "eps"),
    (lambda: qc.q_zero_alpha(1.0), "eps"),
    (lambda: qc.p_zero_alpha(1.0), "eps"),
    (lambda: qc.time_scale(0.3, 0.0), "a"),
    (lambda: qc.strain_amplitude(0.3, -1.0), "V"),
    (lambda: qc.speed_of_amplitude(0.3, -1.0), "B"),
])
def test_refused_inputs_name_the_argument(call, field):
    with pytest.raises(ScenarioError, match=rf"^{field}: must be"):
        call()
