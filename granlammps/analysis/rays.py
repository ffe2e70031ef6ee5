"""Sites along a direction of the folded point-impact quadrant (SPEC.md §3, Figs. 3.3, 3.8, 3.9).

A ray leaves the centre at angle theta [deg] from the x axis (0 .. 90 in the folded
quadrant, 45 = the diagonal).  Its sites are the big-sphere sites within half a lattice
spacing (R_b) of the ray, ahead of the centre, ordered by their distance from the centre
[m].  On the diagonal these are exactly the big spheres of the diagonal (the next ones
are sqrt2 R_b off it); along 0 deg the first row (y = R_b).
"""
from __future__ import annotations

import numpy as np


def ray_sites(xy: np.ndarray, theta_deg: float, half_width: float) -> np.ndarray:
    """Indices of the sites ``xy`` (M, 2) [m] within ``half_width`` [m] of the ray at ``theta_deg``,
    sorted by distance from the centre."""
    t = np.deg2rad(theta_deg)
    along = xy[:, 0] * np.cos(t) + xy[:, 1] * np.sin(t)
    across = np.abs(-xy[:, 0] * np.sin(t) + xy[:, 1] * np.cos(t))
    idx = np.flatnonzero((across <= half_width * (1 + 1e-9)) & (along > 0))
    return idx[np.argsort(np.hypot(xy[idx, 0], xy[idx, 1]), kind="stable")]


def diagonal_sites(xy: np.ndarray, spacing: float) -> np.ndarray:
    """Big-sphere sites of the 45 deg diagonal (``spacing`` = 2 R_b, the lattice spacing [m])."""
    return ray_sites(xy, 45.0, 0.5 * spacing)
