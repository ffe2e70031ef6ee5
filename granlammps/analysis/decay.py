"""Decay of the peak force / peak KE along a random chain (SPEC.md §2, Fig. 2.2, 2.3).

Profiles: ensemble means over realizations of F_m(x) (peak total force per
bead, N) or K_m(x) (peak KE per bead, J), normalised by their mean in the
ordered part (F0, K0).  x [m] is the distance from the interface.

Fit-window rule (stated, not by eye): the fitted range is the random part
from ``SKIP_START`` beads after the interface (interface transient) to
``SKIP_END`` (fraction of the random part) before the free far end (end
reflection), or to the last bead before the first one the pulse has not
reached (F_m = 0).  Inside it a two-regime model is fitted by segmented least
squares on ln F: regime I exponential on [x_start, x_b], regime II power law
on [x_b, x_end], the breakpoint x_b chosen to minimise the total residual
(each segment keeps at least ``MIN_FRACTION`` of the points and
``MIN_POINTS`` points).  Regime II is
accepted only if the segmented model beats one exponential over the whole
window by the Bayesian information criterion (5 vs 2 parameters); otherwise
the whole window is regime I and beta is NaN.

Minimum window: a fit whose window, after the cut at the first unreached
bead, covers less than ``MIN_WINDOW_FRACTION`` of the rule's window (in
length) is flagged (``DecayFit.complete`` False): the run ended before the
pulse crossed the chain, and its alpha must not be reported as a decay rate.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from granlammps.errors import require
from granlammps.theory.random_chain import transition_distance

SKIP_START = 5
SKIP_END = 0.05
MIN_FRACTION = 0.05
MIN_POINTS = 10
#: shortest accepted fit window, as a fraction of the length of the rule's window
MIN_WINDOW_FRACTION = 0.9


@dataclass(frozen=True)
class DecayFit:
    """Fitted decay of one profile (SI: x in m).

    alpha [1/m], F01 (profile units) of regime I on [x_start, x_break];
    beta [-], F02 of regime II on [x_break, x_end] (NaN if not accepted);
    x0 [m] from (2.4) with these parameters (NaN without regime II);
    regime2: whether regime II was accepted (BIC);
    window_fraction: length of the fitted window / length of the rule's window
    (< 1 when the window was cut at the first bead the pulse never reached).
    """

    alpha: float
    F01: float
    beta: float
    F02: float
    x_start: float
    x_break: float
    x_end: float
    x0: float
    regime2: bool
    window_fraction: float = 1.0

    @property
    def complete(self) -> bool:
        """The window covers at least ``MIN_WINDOW_FRACTION`` of the rule's window (alpha reportable)."""
        return self.window_fraction >= MIN_WINDOW_FRACTION

    def as_dict(self) -> dict:
        d = asdict(self)
        d["complete"] = self.complete
        return d

    def curve_I(self, x):
        return self.F01 * np.exp(-self.alpha * np.asarray(x, float))

    def curve_II(self, x):
        return self.F02 * np.asarray(x, float) ** (-self.beta)


def ordered_mean(profile: np.ndarray, n_ordered: int, skip: int = 20) -> float:
    """Mean of a per-bead profile over the ordered beads ``skip`` .. n_ordered-skip/2 (formed wave,
    away from the struck end and from the interface)."""
    first = min(skip, n_ordered // 3)
    last = max(first + 1, n_ordered - max(1, skip // 2))
    return float(np.mean(profile[..., first:last]))


def normalised_profile(peaks: np.ndarray, n_ordered: int) -> tuple[np.ndarray, float]:
    """Ensemble mean over realizations (axis 0) of ``peaks`` (B, N), divided by its ordered-part mean.

    Returns (profile (N,), reference value in the units of ``peaks``).
    """
    mean = np.mean(np.atleast_2d(peaks), axis=0)
    ref = ordered_mean(mean, n_ordered)
    return mean / ref, ref


def fit_exponential(x, y) -> tuple[float, float]:
    """Least squares of ln y = ln F01 - alpha x; returns (alpha [1/x], F01)."""
    slope, icpt = np.polyfit(np.asarray(x, float), np.log(y), 1)
    return float(-slope), float(np.exp(icpt))


def fit_power(x, y) -> tuple[float, float]:
    """Least squares of ln y = ln F02 - beta ln x; returns (beta, F02)."""
    slope, icpt = np.polyfit(np.log(np.asarray(x, float)), np.log(y), 1)
    return float(-slope), float(np.exp(icpt))


def _rss_lin(a, b):
    p = np.polyfit(a, b, 1)
    r = b - np.polyval(p, a)
    return float(r @ r)


def window(x: np.ndarray, n_ordered: int) -> slice:
    """Bead slice of the fit window (see the module docstring)."""
    n_random = len(x) - n_ordered
    require(n_random >= 20, "n_random", ">= 20 beads for a decay fit", n_random)
    first = n_ordered + SKIP_START
    last = len(x) - max(1, int(round(SKIP_END * n_random)))
    return slice(first, last)


def fit_decay(x: np.ndarray, profile: np.ndarray, n_ordered: int) -> DecayFit:
    """Two-regime fit of ``profile`` (N,) against x [m] (N,), by the module's window rule."""
    sl = window(x, n_ordered)
    xs, ys = np.asarray(x[sl], float), np.asarray(profile[sl], float)
    nominal = float(xs[-1] - xs[0])
    # beads the pulse never reached within the run (F_m = 0) end the window
    unreached = np.flatnonzero(ys <= 0)
    if len(unreached):
        xs, ys = xs[: unreached[0]], ys[: unreached[0]]
    require(len(xs) >= 2 * MIN_POINTS + 2, "profile", f"> 0 on at least {2 * MIN_POINTS + 2} beads of the fit window",
            len(xs))
    frac = float(xs[-1] - xs[0]) / nominal
    ly, lx = np.log(ys), np.log(xs)
    n = len(xs)
    m = max(MIN_POINTS, int(MIN_FRACTION * n))
    rss_one = _rss_lin(xs, ly)
    best = (np.inf, None)
    for b in range(m, n - m):
        rss = _rss_lin(xs[: b + 1], ly[: b + 1]) + _rss_lin(lx[b:], ly[b:])
        if rss < best[0]:
            best = (rss, b)
    rss_seg, b = best
    tiny = 1e-300
    bic_one = n * np.log(max(rss_one, tiny) / n) + 2 * np.log(n)
    bic_seg = n * np.log(max(rss_seg, tiny) / n) + 5 * np.log(n)
    if b is None or bic_seg >= bic_one:
        alpha, F01 = fit_exponential(xs, ys)
        return DecayFit(alpha, F01, float("nan"), float("nan"), float(xs[0]), float(xs[-1]), float(xs[-1]),
                        float("nan"), False, frac)
    alpha, F01 = fit_exponential(xs[: b + 1], ys[: b + 1])
    beta, F02 = fit_power(xs[b:], ys[b:])
    finite = alpha > 0 and beta > 0 and 0 < F01 < np.inf and 0 < F02 < np.inf
    x0 = transition_distance(alpha, beta, F01, F02) if finite else float("nan")
    return DecayFit(alpha, F01, beta, F02, float(xs[0]), float(xs[b]), float(xs[-1]), x0, True, frac)


def crossing(fit: DecayFit, x_lo: float, x_hi: float) -> float:
    """Numerical crossing [m] of the two fitted curves in [x_lo, x_hi] (brentq on the log difference),
    the largest root found on a grid; NaN if none."""
    from scipy.optimize import brentq

    g = lambda x: np.log(fit.F01) - fit.alpha * x - np.log(fit.F02) + fit.beta * np.log(x)
    grid = np.linspace(x_lo, x_hi, 2001)
    vals = g(grid)
    idx = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    if len(idx) == 0:
        return float("nan")
    i = idx[-1]
    return float(brentq(g, grid[i], grid[i + 1], xtol=1e-12))


def bead_at(x: np.ndarray, x_value: float) -> int:
    """Index of the bead nearest to x_value [m] (NaN-safe: -1 for NaN)."""
    if not np.isfinite(x_value):
        return -1
    return int(np.argmin(np.abs(np.asarray(x) - x_value)))
