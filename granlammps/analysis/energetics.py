"""Ensemble energies and the virial of a chain (SPEC.md §2, eqs. 2.16-2.19).

KE(t) = sum 1/2 m v^2, PE(t) = sum 2/5 k delta^{5/2} [J] (Result arrays ``ke``,
``pe``), and the virial G(t) = sum m v u [J s] (``virial``, u from the
just-touching state).  For Hertz contacts dG/dt = 2T - (5/2)V, so over M
steps of size dt with T + V = C:
  T_sum = (1/9)(5 M C + 2 G_tau/dt),  V_sum = (1/9)(4 M C - 2 G_tau/dt),
with G_tau = G(tau) - G(0).  Here T_sum, V_sum "direct" are the time
integrals of KE and PE over [0, tau] divided by dt (trapezoidal on the
samples), the sums the thesis writes.
"""
from __future__ import annotations

import numpy as np


def normalised(ke: np.ndarray, pe: np.ndarray, c: float) -> tuple[np.ndarray, np.ndarray]:
    """Ensemble-mean KE/C and PE/C (T,) over realizations (axis 0), C the impact energy [J]."""
    return np.mean(np.atleast_2d(ke), axis=0) / c, np.mean(np.atleast_2d(pe), axis=0) / c


def time_means(time, ke, pe, c: float, t0: float | None = None, t1: float | None = None) -> tuple[float, float]:
    """Time means of KE/C and PE/C over [t0, t1] [s] (default: the whole record), trapezoidal."""
    time = np.asarray(time)
    t0 = time[0] if t0 is None else t0
    t1 = time[-1] if t1 is None else t1
    sel = (time >= t0) & (time <= t1)
    span = time[sel][-1] - time[sel][0]
    return (float(np.trapezoid(ke[sel], time[sel]) / span / c), float(np.trapezoid(pe[sel], time[sel]) / span / c))


def virial_sums(time, ke, pe, virial, c: float, dt: float) -> dict:
    """T_sum, V_sum [J] of one run, direct and from (2.18-2.19), and how well the identities hold.

    ``time`` (T,) [s] from 0 to tau, ``ke``, ``pe`` [J], ``virial`` G [J s] (T,), C [J], dt [s].
    Returns M (steps), MC [J], T_sum, V_sum (direct), T_sum_virial, V_sum_virial (2.18-2.19),
    err_energy = |T_sum + V_sum - MC|/MC and err_virial = |T_sum - T_sum_virial|/MC.
    """
    time = np.asarray(time)
    M = (time[-1] - time[0]) / dt
    mc = M * c
    t_sum = float(np.trapezoid(ke, time) / dt)
    v_sum = float(np.trapezoid(pe, time) / dt)
    g_tau = float(virial[-1] - virial[0])
    t_vir = (5.0 * mc + 2.0 * g_tau / dt) / 9.0
    v_vir = (4.0 * mc - 2.0 * g_tau / dt) / 9.0
    return {
        "M": float(M), "MC": float(mc), "T_sum": t_sum, "V_sum": v_sum, "T_sum_virial": float(t_vir),
        "V_sum_virial": float(v_vir), "err_energy": abs(t_sum + v_sum - mc) / mc,
        "err_virial": max(abs(t_sum - t_vir), abs(v_sum - v_vir)) / mc,
    }


def pulse_energies(u: np.ndarray, v: np.ndarray, masses: np.ndarray, k: np.ndarray, k2: np.ndarray | None = None,
                   threshold: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and potential energy of the primary pulse at each snapshot (units of m v^2).

    ``u``, ``v`` (T, N) displacement and velocity snapshots of one chain, ``masses`` (N,), ``k`` (N-1,)
    nearest-neighbour and ``k2`` (N-2,) second-neighbour Hertz constants (0 = never touching).  A contact
    is on when its overlap exceeds ``threshold`` x the largest overlap of the snapshot; the pulse is the
    run of beads around the most compressed contact in which every gap between neighbouring beads is
    bridged by an on contact (nearest, or second-neighbour over or from it).  Its energies: 1/2 m v^2 of
    its beads and 2/5 k delta^{5/2} of the contacts inside it.  Returns (KE (T,), PE (T,))."""
    u, v = np.atleast_2d(u), np.atleast_2d(v)
    T, N = u.shape
    k2 = np.zeros(N - 2) if k2 is None else np.asarray(k2, float)
    ke, pe = np.zeros(T), np.zeros(T)
    for t in range(T):
        d = np.maximum(u[t, :-1] - u[t, 1:], 0.0)
        d2 = np.where(k2 > 0, np.maximum(u[t, :-2] - u[t, 2:], 0.0), 0.0)
        top = max(d.max(), d2.max() if d2.size else 0.0)
        if top == 0.0:
            continue
        on, on2 = d > threshold * top, d2 > threshold * top
        bridged = on.copy()  # gap j | j+1
        bridged[:-1] |= on2
        bridged[1:] |= on2
        c = int(np.argmax(d)) if d.max() >= (d2.max() if d2.size else 0.0) else int(np.argmax(d2))
        lo, hi = _run_around(bridged, c)  # gaps lo .. hi: beads lo .. hi + 1
        ke[t] = 0.5 * np.sum(masses[lo:hi + 2] * v[t, lo:hi + 2] ** 2)
        pe[t] = 0.4 * (np.sum(k[lo:hi + 1] * d[lo:hi + 1] ** 2.5) + np.sum(k2[lo:hi] * d2[lo:hi] ** 2.5))
    return ke, pe


def _run_around(mask: np.ndarray, c: int) -> tuple[int, int]:
    """(first, last) index of the run of True in ``mask`` containing index ``c`` (``mask[c]`` True)."""
    left = mask[c::-1]
    right = mask[c:]
    lo = c - (int(np.argmin(left)) - 1 if not left.all() else c)
    hi = c + (int(np.argmin(right)) - 1 if not right.all() else mask.size - 1 - c)
    return lo, hi
