"""Semi-analytics of the random chain (SPEC.md §2, eqs. 2.4, 2.12-2.15), SI units.

Decay of the peak total force with distance x [m] from the interface:
regime I  F_m = F01 exp(-alpha x)      (alpha [1/m], F01 [N]);
regime II F_m = F02 x^(-beta)          (beta [-], F02 [N m^beta]).
With the pulse speed V = A F_m^{1/6} (A [m s^-1 N^-1/6]) the pulse position
x(t) and amplitude F_m(t) follow by integrating dx/dt = A F_m(x)^{1/6};
t = 0 is the time at which the pulse crosses the interface (x = 0).
"""
from __future__ import annotations

import numpy as np
from scipy.special import lambertw

from granlammps.errors import require


def transition_distance(alpha: float, beta: float, F01: float, F02: float, branch: int = -1) -> float:
    """x0 [m] of (2.4): where F01 e^{-alpha x} = F02 x^{-beta}.

    x0 = -(beta/alpha) W(-(alpha/beta) (F01/F02)^{-1/beta}); ``branch`` -1
    (default, SPEC.md: the larger root) or 0 (the smaller root).  Returns NaN
    when the two curves do not cross (argument of W below -1/e).
    """
    require(alpha > 0, "alpha_F_per_m", "> 0 1/m", alpha)
    require(beta > 0, "beta_F", "> 0", beta)
    require(F01 > 0 and F02 > 0, "F01, F02", "> 0 N", (F01, F02))
    require(branch in (0, -1), "branch", "0 or -1", branch)
    z = -(alpha / beta) * (F01 / F02) ** (-1.0 / beta)
    if z < -1.0 / np.e:
        return float("nan")
    return float(-(beta / alpha) * lambertw(z, branch).real)


def regime1(t, A: float, alpha: float, F01: float):
    """x1(t) [m] and F_m1(t) [N] of (2.12-2.13); B = alpha A / 6."""
    t = np.asarray(t, float)
    B = alpha * A / 6.0
    s = 1.0 + B * F01 ** (1.0 / 6.0) * t
    return (A / B) * np.log(s), F01 * s**-6.0


def t_transition(A: float, alpha: float, F01: float, x0: float) -> float:
    """t0 [s] with x1(t0) = x0."""
    B = alpha * A / 6.0
    return float((np.exp(B * x0 / A) - 1.0) / (B * F01 ** (1.0 / 6.0)))


def regime2(t, A: float, alpha: float, beta: float, F01: float, F02: float, x0: float):
    """x2(t) [m] and F_m2(t) [N] of (2.14-2.15) for t >= t0."""
    t = np.asarray(t, float)
    t0 = t_transition(A, alpha, F01, x0)
    p = 1.0 + beta / 6.0
    x = x0 * (1.0 + p * A * F02 ** (1.0 / 6.0) * x0 ** (-p) * (t - t0)) ** (1.0 / p)
    gamma = 1.0 / 6.0 + 1.0 / beta
    C = A * beta * F02 ** (-1.0 / beta)
    B = alpha * A / 6.0
    F = (gamma * C * (t - t0) + (B * t0 + F01 ** (-1.0 / 6.0)) ** (6.0 * gamma)) ** (-1.0 / gamma)
    return x, F


def pulse(t, A: float, alpha: float, F01: float, beta: float | None = None, F02: float | None = None):
    """Semi-analytical x(t) [m], F_m(t) [N]: regime I up to t0, regime II after (if beta, F02 given).

    Without a regime II (or if the curves do not cross) regime I holds throughout.
    """
    t = np.asarray(t, float)
    x, F = regime1(t, A, alpha, F01)
    if beta is None or F02 is None:
        return x, F
    x0 = transition_distance(alpha, beta, F01, F02)
    if not np.isfinite(x0):
        return x, F
    late = t >= t_transition(A, alpha, F01, x0)
    if late.any():
        x2, F2 = regime2(t[late], A, alpha, beta, F01, F02, x0)
        x, F = x.copy(), F.copy()
        x[late], F[late] = x2, F2
    return x, F
