"""Quadrant maps of a per-site field of the point-impact packing (SPEC.md §3, Figs. 3.6, 3.7).

The field, given at the folded big-sphere sites (x, y) [m], is interpolated linearly
(:func:`scipy.interpolate.griddata`, Delaunay triangulation of the sites) on an
``n`` x ``n`` grid spanning the sites' bounding box; grid points outside the sites'
convex hull are NaN (none for a full quadrant of the square lattice).
"""
from __future__ import annotations

import numpy as np

GRID = 100


def quadrant_map(xy: np.ndarray, values: np.ndarray, n: int = GRID) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(gx (n,), gy (n,), field (n, n) indexed [iy, ix]) from ``values`` (M,) at the sites ``xy`` (M, 2) [m]."""
    from scipy.interpolate import griddata

    xy = np.asarray(xy, float)
    gx = np.linspace(xy[:, 0].min(), xy[:, 0].max(), n)
    gy = np.linspace(xy[:, 1].min(), xy[:, 1].max(), n)
    X, Y = np.meshgrid(gx, gy)
    return gx, gy, griddata(xy, np.asarray(values, float), (X, Y), method="linear")
