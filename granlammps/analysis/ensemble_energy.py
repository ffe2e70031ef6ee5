"""Ensemble kinetic energy of the point impact as a share of the impact energy (SPEC.md §3,
Fig. 3.10, Table 3.1).

At t = 0 only the struck spheres move, so each member's impact energy is its first
kinetic-energy sample, C_b = ke[b, 0] [J] (the masses, hence C, differ between
members).  KE(t)/C per member, its ensemble mean with standard error over members
(KE is a whole-packing sum: the four quadrants are not separate samples here), and its
time mean over a window [t0, t1] [s] (trapezoidal, :func:`granlammps.analysis.energetics.time_means`).

Expected share: for Hertz contacts (V homogeneous of degree 5/2 in the overlaps) the
virial G = sum m v.u obeys dG/dt = 2 KE - (5/2) PE, so with KE + PE = C the time mean
of KE/C over [t0, t1] is VIRIAL_SHARE = 5/9 up to (2/9) (G(t1) - G(t0)) / (C (t1 - t0)).
"""
from __future__ import annotations

import numpy as np

from granlammps.analysis.energetics import time_means

#: time mean of KE / (KE + PE) when the virial term vanishes (Hertz: 5/9)
VIRIAL_SHARE = 5.0 / 9.0


def ke_share(ke: np.ndarray) -> np.ndarray:
    """KE(t) / C per member, (B, T), C = each member's first KE sample [J] (the impact energy)."""
    ke = np.atleast_2d(np.asarray(ke, float))
    return ke / ke[:, :1]


def share_means(time: np.ndarray, ke: np.ndarray, pe: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """Time mean of KE/C over [t0, t1] [s] per member (B,)."""
    ke, pe = np.atleast_2d(ke), np.atleast_2d(pe)
    return np.array([time_means(time, k, p, float(k[0]), t0, t1)[0] for k, p in zip(ke, pe)])


def window(time: np.ndarray, start: float, t_boundary: np.ndarray) -> tuple[float, float]:
    """The time-mean window [s]: from ``start`` to the earliest member's boundary time
    (the record's end if no member's wave reached the boundary)."""
    end = float(np.min(t_boundary))
    return float(start), float(min(end, np.asarray(time)[-1]))
