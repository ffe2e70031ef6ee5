"""Asymptotic solitary waves of the nonlocal dimer chain for 0 < eps << 1 (SPEC.md §5, (5.19)-(5.30)).

Non-dimensional, units of (5.4): displacement in R1, time tau (= t0 below, the slow time).

Slow dynamics (eps -> 0): the light bead i+1 sits midway between its heavy neighbours,
s_{i+1} = (u_i0 + u_(i+2)0)/2, so the heavy beads form a homogeneous chain of stiffness
K = 1 + alpha/2^{3/2}:  u_i0'' = K [(u_(i-2)0 - u_i0)^{3/2} - (u_i0 - u_(i+2)0)^{3/2}].  With
k = K^{1/2} its solitary wave is the unit chain's one in the time k t0: u_i0(t0) = S(k t0 + T/2),
u_(i+2)0(t0) = S(k t0 - T/2), S Sen's profile (:mod:`granlammps.theory.sen`, SPEC.md's reading
with p = half the polynomial), T the heavy-to-heavy delay of the unit chain (T = c A^{-1/4}),
t0 = 0 the centre of the wave at the light bead.

Fast dynamics: linearising eps s'' = alpha[(u_i - s)^{3/2} - (s - u_(i+2))^{3/2}] about the slow
light motion, s = s_(i+1) + eps u, gives the fast oscillator

    u'' + (Omega^2(t0)/eps) u = f(t0)/eps,   Omega^2 = 3 alpha ((u_i0 - u_(i+2)0)/2)^{1/2},
    f = - s_(i+1)''(t0),

integrated from rest well before the wave.  Omega^2 is even in t0 and f odd, so the response
from rest is odd (hence at rest, undisplaced, after the wave) exactly when u(t0 = 0) = 0.  Our
reading of (5.29, 5.30): solitary waves are the eps with u(0) = 0; the late-time velocity
u'(+inf) then vanishes too (:func:`fast_response` returns both; the converse need not hold).

We integrate in t0 = tau (the time of (5.4)); the scaling by k enters only through the heavy
profile S(k t0).  The roots do not depend on the amplitude A (Hertz scaling u -> l u,
t -> l^{-1/4} t leaves (5.4) and the oscillator's eps-dependence unchanged).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from granlammps.errors import require
from granlammps.theory.sen import C1, C3, C5, sen_delay, sen_displacement

#: |k t0| up to SPAN heavy delays (plus half a delay) is integrated: beyond it tanh(p) = ±1 to 1e-27.
SPAN = 5.0


def _check(eps, alpha, amplitude=1.0):
    require(np.isfinite(eps) and 0 < eps < 1, "dimer.eps", "in (0, 1) (light/heavy mass ratio; the "
            "asymptotics needs eps << 1)", eps)
    require(np.isfinite(alpha) and alpha > 0, "dimer.alpha", "> 0 (2^{-1/4} K2/K1)", alpha)
    require(np.isfinite(amplitude) and amplitude > 0, "dimer.amplitude", "> 0 (non-dimensional, units of R1)",
            amplitude)


def _p(x):
    """Sen's p at x = z/T, SPEC.md's reading (half the polynomial)."""
    return 0.5 * x * (C1 + x * x * (C3 + x * x * C5))


def _one_minus_tanh(p):
    """1 - tanh|p| = 2/(exp(2|p|) + 1), accurate where tanh|p| is near 1 (scalar)."""
    a = abs(p)
    return 0.0 if a > 350.0 else 2.0 / (math.exp(2.0 * a) + 1.0)


def _tanh_gap(pa, pb):
    """tanh(pa) - tanh(pb) for arrays pa >= pb, free of cancellation where both are near ±1."""
    pa, pb = np.broadcast_arrays(np.asarray(pa, float), np.asarray(pb, float))
    with np.errstate(over="ignore"):
        ga, gb = (2.0 / (np.exp(2.0 * np.abs(q)) + 1.0) for q in (pa, pb))
    return np.where(pb >= 0, gb - ga, np.where(pa <= 0, ga - gb, np.tanh(pa) - np.tanh(pb)))


def heavy_stiffness(alpha):
    """K = 1 + alpha/2^{3/2}: stiffness of the slow chain of heavy beads (non-dimensional)."""
    return 1.0 + np.asarray(alpha, float) / 2**1.5


def slow_fields(t0, alpha: float, amplitude: float = 1.0) -> dict:
    """Slow motion around light bead i+1 at times t0 (non-dimensional, t0 = 0 the wave centre there).

    Returns u_i0, u_i2 (= u_(i+2)0), s (light, their mean), s_dd (its acceleration), Omega2, f = -s_dd.
    """
    _check(0.5, alpha, amplitude)
    k = np.sqrt(heavy_stiffness(alpha))
    T = float(sen_delay(amplitude))
    z = k * np.asarray(t0, float)
    ua, _, aa = sen_displacement(z + 0.5 * T, amplitude, T)
    ub, _, ab = sen_displacement(z - 0.5 * T, amplitude, T)
    s_dd = 0.5 * k**2 * (aa + ab)
    x = z / T
    half_gap = 0.25 * amplitude * _tanh_gap(_p(x + 0.5), _p(x - 0.5))
    omega2 = 3.0 * alpha * np.sqrt(np.clip(half_gap, 0.0, None))
    return {"u_i0": ua, "u_i2": ub, "s": 0.5 * (ua + ub), "s_dd": s_dd, "Omega2": omega2, "f": -s_dd}


def slow_scalar(alpha: float, amplitude: float = 1.0):
    """(Omega2, f) at one t0 as a fast scalar function (math module; the oscillator's right-hand side).

    Same quantities as :func:`slow_fields` (SPEC.md's halved reading of Sen's p), non-dimensional.
    """
    _check(0.5, alpha, amplitude)
    k = math.sqrt(float(heavy_stiffness(alpha)))
    T = float(sen_delay(amplitude))
    a1, a3, a5 = 0.5 * C1, 0.5 * C3, 0.5 * C5
    c_acc = 0.25 * amplitude * k**2 / T**2  # (A/2) k^2 / T^2, times the mean of the two S''

    def at(x):
        """tanh(p) and x-derivative terms of S at x = z/T."""
        x2 = x * x
        th = math.tanh(x * (a1 + x2 * (a3 + x2 * a5)))
        p1 = a1 + x2 * (3 * a3 + 5 * a5 * x2)
        p2 = x * (6 * a3 + 20 * a5 * x2)
        return th, (1.0 - th * th) * (p2 - 2.0 * th * p1 * p1)

    def fields(t0):
        x = k * t0 / T
        th_a, acc_a = at(x + 0.5)
        th_b, acc_b = at(x - 0.5)
        pa, pb = _p(x + 0.5), _p(x - 0.5)
        if pb >= 0.0:  # tanh(pa) - tanh(pb) without the cancellation of two numbers near 1
            gap = _one_minus_tanh(pb) - _one_minus_tanh(pa)
        elif pa <= 0.0:
            gap = _one_minus_tanh(pa) - _one_minus_tanh(pb)
        else:
            gap = th_a - th_b
        half_gap = 0.25 * amplitude * gap
        omega2 = 3.0 * alpha * math.sqrt(half_gap) if half_gap > 0 else 0.0
        return omega2, -c_acc * (acc_a + acc_b)

    return fields


def half_span(alpha: float, amplitude: float = 1.0) -> float:
    """t0 beyond which the slow fields vanish to round-off: (SPAN + 1/2) T / k (non-dimensional)."""
    return (SPAN + 0.5) * float(sen_delay(amplitude)) / float(np.sqrt(heavy_stiffness(alpha)))


def integrate_oscillator(omega2, force, eps: float, t_span, t_eval=None, y0=(0.0, 0.0),
                         rtol: float = 1e-10, atol: float = 1e-14):
    """Solve u'' + (omega2(t)/eps) u = force(t)/eps on t_span (solve_ivp, DOP853).

    omega2, force: callables of t (non-dimensional).  Returns the solve_ivp result (y = (u, u')).
    """
    require(np.isfinite(eps) and eps > 0, "dimer.eps", "> 0", eps)
    require(t_span[1] > t_span[0], "oscillator.t_span", "(start, end) with end > start", tuple(t_span))

    def rhs(t, y):
        return [y[1], (force(t) - omega2(t) * y[0]) / eps]

    return _solve(rhs, t_span, t_eval, y0, rtol, atol)


def _solve(rhs, t_span, t_eval, y0, rtol, atol):
    """solve_ivp with DOP853; refuse a failed integration."""
    sol = solve_ivp(rhs, t_span, list(y0), method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)
    require(sol.success, "oscillator", "an integration that succeeds", sol.message)
    return sol


def fast_response(eps: float, alpha: float, amplitude: float = 1.0, rtol: float = 1e-10) -> dict:
    """Fast light displacement u from rest at t0 = -L: u(0), and u, u' at t0 = +L (non-dimensional).

    L = :func:`half_span`.  Keys: ``u0`` (the displacement at the wave centre, (5.29)),
    ``u_late`` and ``v_late`` (after the wave, (5.30)), ``L``.
    """
    _check(eps, alpha, amplitude)
    L = half_span(alpha, amplitude)
    scale = float(np.max(np.abs(slow_fields(np.linspace(-L, L, 401), alpha, amplitude)["f"])))

    fields = slow_scalar(alpha, amplitude)

    def rhs(t, y):
        omega2, f = fields(t)
        return [y[1], (f - omega2 * y[0]) / eps]

    atol = 1e-13 * scale / eps
    first = _solve(rhs, (-L, 0.0), None, (0.0, 0.0), rtol, atol)
    second = _solve(rhs, (0.0, L), None, first.y[:, -1], rtol, atol)
    return {"u0": float(first.y[0, -1]), "u_late": float(second.y[0, -1]), "v_late": float(second.y[1, -1]),
            "L": L}


def fast_residual(eps: float, alpha: float, amplitude: float = 1.0) -> float:
    """u(t0 = 0) of the fast light oscillator driven from rest (non-dimensional): zero at a solitary wave.

    (5.29) in SPEC.md's reading; see the module docstring.  Its sign changes locate the roots.
    """
    return fast_response(eps, alpha, amplitude)["u0"]


def _eps_range(eps_range):
    lo, hi = (float(v) for v in eps_range)
    require(0 < lo < hi < 1, "dimer.eps_range", "(low, high) with 0 < low < high < 1", tuple(eps_range))
    return lo, hi


def scan_eps(alpha: float, eps_range=(1e-3, 0.3), n: int = 200, amplitude: float = 1.0):
    """Log-spaced eps (n points over eps_range) and fast_residual at each (non-dimensional)."""
    lo, hi = _eps_range(eps_range)
    require(int(n) == n and n >= 2, "dimer.n_scan", "an integer >= 2", n)
    eps = np.geomspace(lo, hi, int(n))
    return eps, np.array([fast_residual(e, alpha, amplitude) for e in eps])


def solitary_eps(alpha: float, eps_range=(1e-3, 0.3), n: int = 200, xtol: float = 1e-7,
                 amplitude: float = 1.0) -> np.ndarray:
    """Asymptotic solitary-wave eps at ``alpha``: roots of :func:`fast_residual`, ascending.

    Every sign change of the log-spaced scan (n points) is refined by Brent's method to xtol in eps.
    Roots closer together than the scan step are missed (raise n).
    """
    require(xtol > 0, "dimer.xtol", "> 0", xtol)
    eps, r = scan_eps(alpha, eps_range, n, amplitude)
    roots = [brentq(fast_residual, eps[j], eps[j + 1], args=(alpha, amplitude), xtol=xtol)
             for j in np.flatnonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0)]
    return np.array(roots)
