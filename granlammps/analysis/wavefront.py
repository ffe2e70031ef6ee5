"""Wavefront speed and leading-pulse amplitude of a plane wave (SI units).

Input: contact force histories ``forces`` (T, L) [N] sampled at ``time``
(T,) [s] for L successive layer pairs at depths ``depth`` (L,) [m] (depth of
the upper layer of each pair along the propagation direction).

Rules (stated, fixed):
* leading pulse of one history: the first local maximum whose value is at
  least :data:`LEAD_FRACTION` of the history's maximum; its time and value
  are refined by a parabola through the three samples around it;
* window (the wave has formed, and is not yet disturbed by the free far
  end): layer pairs ``first = max(5, L // 4)`` to ``last = L - 1 - max(3, L // 10)``
  (:meth:`granlammps.analysis.windows.Window.wavefront`);
* speed: least-squares slope of depth against leading-peak time over the
  window; amplitude: mean leading-peak force over the window.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granlammps.analysis.windows import Window
from granlammps.errors import require
from granlammps.theory import planar

LEAD_FRACTION = 0.5


@dataclass(frozen=True)
class Front:
    """Result of :func:`front`: speed [m/s], amplitude [N], per-pair peak times [s] / forces [N]."""

    speed: float
    amplitude: float
    peak_time: np.ndarray
    peak_force: np.ndarray
    window: Window
    amplitude_spread: float  # (max - min)/mean of the peaks in the window


def leading_peaks(time: np.ndarray, forces: np.ndarray, fraction: float = LEAD_FRACTION):
    """(peak_time (L,), peak_value (L,)) of the leading pulse of each column of ``forces`` (T, L)."""
    time = np.asarray(time, float)
    f = np.asarray(forces, float)
    if f.ndim == 1:
        f = f[:, None]
    require(f.shape[0] == time.shape[0] and f.shape[0] >= 3, "forces", "(T, L) with T = len(time) >= 3", f.shape)
    interior = (f[1:-1] >= f[:-2]) & (f[1:-1] > f[2:]) & (f[1:-1] >= fraction * f.max(axis=0)) & (f[1:-1] > 0)
    has = interior.any(axis=0)
    k = np.argmax(interior, axis=0) + 1
    k = np.where(has, k, np.argmax(f, axis=0).clip(1, len(time) - 2))
    cols = np.arange(f.shape[1])
    y0, y1, y2 = f[k - 1, cols], f[k, cols], f[k + 1, cols]
    den = y0 - 2 * y1 + y2
    off = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, -1.0), 0.0).clip(-0.5, 0.5)
    dt = time[1] - time[0]
    t_peak = time[k] + off * dt
    f_peak = y1 - 0.25 * (y0 - y2) * off
    return t_peak, np.where(f.max(axis=0) > 0, f_peak, 0.0)


def front(time, forces, depth, window: Window | None = None) -> Front:
    """Speed and amplitude of the leading pulse over ``window`` (default :meth:`Window.wavefront`)."""
    depth = np.asarray(depth, float)
    t_peak, f_peak = leading_peaks(time, forces)
    require(depth.shape == t_peak.shape, "depth", f"one depth per layer pair ({t_peak.size})", depth.shape)
    w = window or Window.wavefront(depth.size)
    sel = w.slice
    require(np.all(f_peak[sel] > 0), "forces", "a pulse reaching every layer pair of the fit window")
    slope = np.polyfit(t_peak[sel], depth[sel], 1)[0]
    amp = float(np.mean(f_peak[sel]))
    spread = float(np.ptp(f_peak[sel]) / amp)
    return Front(float(slope), amp, t_peak, f_peak, w, spread)


def speed_force_coefficient(V_hat, F_hat) -> tuple[float, float]:
    """(c, p): c of V_hat = c F_hat^{1/6} (exponent fixed, log least squares) and the free-fit exponent p."""
    lv, lf = np.log(np.asarray(V_hat, float)), np.log(np.asarray(F_hat, float))
    c = float(np.exp(np.mean(lv - lf / 6.0)))
    p = float(np.polyfit(lf, lv, 1)[0]) if lf.size >= 2 and np.ptp(lf) > 0 else float("nan")
    return c, p


def per_contact_force(layer_contact_force: np.ndarray, n_c: int) -> np.ndarray:
    """(T, L) mean force [N] of one contact between layers l and l+1, from a ``layer_contact_force``
    history (T, L, 2) [N] (per sphere of layer l, classes I and II) and n_c contacts per sphere."""
    return np.asarray(layer_contact_force).sum(axis=2) / n_c


def normalised(fr: Front, E: float, nu: float, R: float, rho: float) -> tuple[float, float]:
    """(V_hat, F_hat) of a front (4.13) for spheres of radius ``R`` [m], modulus ``E`` [Pa], Poisson
    ratio ``nu`` and density ``rho`` [kg/m^3]."""
    return (float(planar.velocity_hat(fr.speed, E, nu, R, rho)), float(planar.force_hat(fr.amplitude, E, nu, R)))
