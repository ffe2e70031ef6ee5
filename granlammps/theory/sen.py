"""Sen et al.'s solitary-wave displacement of the homogeneous Hertz chain (SPEC.md §5, (5.24)).

Non-dimensional, units of (5.4): displacement u in R1, time tau; the unit chain is
u_i'' = (u_{i-1} - u_i)^{3/2} - (u_i - u_{i+1})^{3/2} (masses 1, stiffness 1).

The displacement of one bead as the wave passes,

    S(z) = (A/2) [1 + tanh(p)],   p = (C1 x + C3 x^3 + C5 x^5) / 2,   x = z / T,

z the time from the wave centre at that bead, A the bead's total displacement, T the delay
between neighbouring beads.  Our copy of (5.24) is garbled; SPEC.md reads p as *half* the
polynomial (``halved=True``, the default).  ``halved=False`` is the other reading (p = the
polynomial), kept to measure how much worse it fits.

T and A of the exact wave are tied by the chain's scaling, T = c A^{-1/4}; :func:`delay_constant`
finds the c with which S best satisfies the equation of motion (no simulation involved).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import least_squares, minimize_scalar

from granlammps.errors import require

C1, C3, C5 = 2.39536, 0.268529, 0.0061347


def _poly(x, halved: bool):
    """p(x) and its first two derivatives dp/dx, d2p/dx2."""
    h = 0.5 if halved else 1.0
    p = h * (C1 * x + C3 * x**3 + C5 * x**5)
    p1 = h * (C1 + 3 * C3 * x**2 + 5 * C5 * x**4)
    p2 = h * (6 * C3 * x + 20 * C5 * x**3)
    return p, p1, p2


def _check_shape(A, T):
    require(np.all(np.asarray(A) > 0), "sen.amplitude", "> 0 (non-dimensional, units of R1)", A)
    require(np.all(np.asarray(T) > 0), "sen.delay", "> 0 (non-dimensional time)", T)


def sen_displacement(z, A: float, T: float, halved: bool = True):
    """S(z), S'(z), S''(z): displacement, velocity and acceleration of a bead (non-dimensional).

    z: time from the wave centre at the bead (array); A: total displacement; T: neighbour delay.
    Derivatives are with respect to z (time).
    """
    _check_shape(A, T)
    x = np.asarray(z, float) / T
    p, p1, p2 = _poly(x, halved)
    th = np.tanh(p)
    sech2 = 1.0 - th**2
    S = 0.5 * A * (1.0 + th)
    dS = 0.5 * A * sech2 * p1 / T
    d2S = 0.5 * A * sech2 * (p2 - 2.0 * th * p1**2) / T**2
    return S, dS, d2S


def motion_residual(T: float, A: float = 1.0, halved: bool = True, span: float = 6.0, n: int = 2401):
    """RMS of S'' - [(S(z+T) - S(z))^{3/2} - (S(z) - S(z-T))^{3/2}] over |z| < span T, over max |S''|.

    Bead i-1 is one delay ahead of bead i, so u_{i-1}(t) = S(z + T).  Non-dimensional.
    """
    z = np.linspace(-span * T, span * T, n)
    S, _, d2S = sen_displacement(z, A, T, halved)
    ahead = sen_displacement(z + T, A, T, halved)[0]
    behind = sen_displacement(z - T, A, T, halved)[0]
    force = np.clip(ahead - S, 0, None) ** 1.5 - np.clip(S - behind, 0, None) ** 1.5
    return float(np.sqrt(np.mean((d2S - force) ** 2)) / np.max(np.abs(d2S)))


@lru_cache(maxsize=4)
def delay_constant(halved: bool = True) -> float:
    """c of T = c A^{-1/4}: the delay at A = 1 minimising :func:`motion_residual` (non-dimensional)."""
    best = minimize_scalar(lambda T: motion_residual(T, 1.0, halved), bounds=(0.2, 5.0), method="bounded",
                           options={"xatol": 1e-10})
    return float(best.x)


def sen_delay(A, halved: bool = True):
    """Neighbour delay T of the unit chain's wave of total displacement A: c A^{-1/4} (non-dimensional)."""
    _check_shape(A, 1.0)
    return delay_constant(halved) * np.asarray(A, float) ** -0.25


def fit_sen(t, u, halved: bool = True, window: float = 4.0, delay: float | None = None) -> dict:
    """Fit S(t - t_c; A, T) to one bead's displacement history u(t) (non-dimensional, least squares).

    Only |t - t_c| < window T is fitted (later, slower trailing waves are left out).  ``delay``
    given: T is held at it (e.g. the measured bead-to-bead delay) and only A, t_c are fitted.
    Returns A, T, t_c, and the misfit over the window: ``max_rel`` = max |u - S| / A,
    ``rms_rel`` = rms / A.
    """
    t = np.asarray(t, float)
    u = np.asarray(u, float)
    require(t.ndim == 1 and t.shape == u.shape and t.size >= 8, "sen.fit.history",
            "two 1D arrays t, u of equal length >= 8", (t.shape, u.shape))
    require(np.all(np.diff(t) > 0), "sen.fit.t", "strictly increasing times", None)
    require(window > 0, "sen.fit.window", "> 0 (delays)", window)
    require(delay is None or delay > 0, "sen.fit.delay", "> 0 (non-dimensional time) or None", delay)
    A0 = float(np.max(u))
    require(A0 > 0, "sen.fit.u", "a history with a positive displacement (the wave has to pass)", A0)
    i_c = int(np.argmax(u >= 0.5 * A0))
    tc0 = float(t[i_c])
    slope = float(np.max(np.gradient(u, t)))
    T0 = 0.25 * (1.0 if halved else 2.0) * A0 * C1 / slope if delay is None else float(delay)

    def residual(q, mask):
        T = q[1] if delay is None else delay
        return sen_displacement(t[mask] - q[-1], q[0], T, halved)[0] - u[mask]

    q = np.array([A0, T0, tc0] if delay is None else [A0, tc0])
    lo = [1e-300, 1e-300, -np.inf][: q.size]
    for _ in range(3):  # the window follows the fitted centre and delay
        mask = np.abs(t - q[-1]) < window * (q[1] if delay is None else delay)
        q = least_squares(residual, q, args=(mask,), x_scale=[A0, T0, T0][: q.size], xtol=1e-14,
                          ftol=1e-14, bounds=(lo, [np.inf] * q.size)).x
    T = float(q[1] if delay is None else delay)
    mask = np.abs(t - q[-1]) < window * T
    r = residual(q, mask)
    return {"A": float(q[0]), "T": T, "t_c": float(q[-1]),
            "max_rel": float(np.max(np.abs(r)) / q[0]), "rms_rel": float(np.sqrt(np.mean(r**2)) / q[0]),
            "points": int(mask.sum())}
