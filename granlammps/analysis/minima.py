"""Local minima of a sampled curve and their refinement (the dimer scan's solitary waves, SPEC.md §5).

:func:`local_minima` finds the interior minima of samples y(x); :func:`refine_minima`
narrows each one by evaluating a callable on a grid inside its bracket, all brackets
at once (one batch of runs per round), until the bracket is narrower than ``tol``;
the last round's three points around the minimum give a parabola's vertex.  Pure
functions: the callable does the running.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from granlammps.errors import require


def local_minima(y, prominence: float = 0.0, relative: float = 0.0) -> np.ndarray:
    """Indices of the interior local minima of ``y`` that lie at least ``prominence`` (units of y) below
    the lower of the two maxima that separate them from lower ground (scipy.signal.find_peaks on -y;
    a flat minimum counts once, at its middle), and, with ``relative`` in (0, 1], at least that fraction
    of the way down from that maximum to zero (prominence >= relative x the maximum's value: a minimum
    that is deep where the whole curve is small, such as the dimer loss at small eps)."""
    from scipy.signal import find_peaks

    y = np.asarray(y, float)
    require(prominence >= 0, "prominence", ">= 0", prominence)
    require(0 <= relative <= 1, "relative", "in [0, 1]", relative)
    idx, props = find_peaks(-y, prominence=prominence if prominence > 0 else 0.0)
    prom = props["prominences"]
    return idx[prom >= relative * (y[idx] + prom)] if relative > 0 else idx


def parabola_vertex(x: np.ndarray, y: np.ndarray) -> float:
    """Abscissa of the vertex of the parabola through three points (x sorted, the middle one lowest)."""
    (x0, x1, x2), (y0, y1, y2) = np.asarray(x, float), np.asarray(y, float)
    den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0)
    if den == 0:
        return float(x1)
    num = (x1 - x0) ** 2 * (y1 - y2) - (x1 - x2) ** 2 * (y1 - y0)
    return float(np.clip(x1 - 0.5 * num / den, min(x0, x2), max(x0, x2)))


def refine_minima(f: Callable[[np.ndarray], np.ndarray], brackets, tol: float, points: int = 9,
                  max_rounds: int = 12) -> tuple[np.ndarray, np.ndarray, int]:
    """Minima of ``f`` inside each bracket (lo, hi), to ``tol`` in x.

    Each round evaluates ``f`` once on ``points`` evenly spaced x in every unfinished bracket (one call
    with all of them: a batch), keeps the lowest point and its two neighbours as the next bracket, and
    stops a bracket when it is narrower than ``tol``; the answer is the vertex of the parabola through
    the last three points.  Returns (x_min, f at the lowest sample, number of evaluations)."""
    require(tol > 0, "tol", "> 0", tol)
    require(int(points) == points and points >= 3, "points", "an integer >= 3", points)
    br = np.array(brackets, float).reshape(-1, 2)
    require(np.all(br[:, 1] > br[:, 0]), "brackets", "(lo, hi) with hi > lo", br.tolist())
    x_min, f_min = br.mean(axis=1), np.full(len(br), np.inf)
    todo, evals = np.arange(len(br)), 0
    for _ in range(max_rounds):
        if todo.size == 0:
            break
        grid = np.linspace(br[todo, 0], br[todo, 1], points, axis=1)  # (len(todo), points)
        vals = np.asarray(f(grid.ravel()), float).reshape(grid.shape)
        evals += grid.size
        j = np.clip(np.argmin(vals, axis=1), 1, points - 2)
        for r, b in enumerate(todo):
            x3, y3 = grid[r, j[r] - 1:j[r] + 2], vals[r, j[r] - 1:j[r] + 2]
            x_min[b], f_min[b] = parabola_vertex(x3, y3), float(vals[r].min())
            br[b] = x3[0], x3[2]
        todo = todo[(br[todo, 1] - br[todo, 0]) > tol]
    return x_min, f_min, evals


def brent_minima(f: Callable[[np.ndarray], np.ndarray], brackets, tol: float,
                 max_evals: int = 60) -> tuple[np.ndarray, np.ndarray, int]:
    """Minima of ``f`` inside each bracket (lo, hi), to ``tol`` in x, by Brent's method (golden section
    with parabolic steps: scipy.optimize.minimize_scalar, "bounded", xatol = ``tol``), one x at a time
    (``f`` is called with one-element arrays).  Where the function is smooth the parabolic steps converge
    superlinearly: ~10 evaluations per bracket where :func:`refine_minima` takes 20-40.
    Returns (x_min, f at x_min, number of evaluations)."""
    from scipy.optimize import minimize_scalar

    require(tol > 0, "tol", "> 0", tol)
    br = np.array(brackets, float).reshape(-1, 2)
    require(np.all(br[:, 1] > br[:, 0]), "brackets", "(lo, hi) with hi > lo", br.tolist())
    x_min, f_min, evals = np.zeros(len(br)), np.zeros(len(br)), 0
    for b, (lo, hi) in enumerate(br):
        res = minimize_scalar(lambda x: float(np.asarray(f(np.array([x])), float)[0]), bounds=(lo, hi),
                              method="bounded", options={"xatol": tol, "maxiter": max_evals})
        x_min[b], f_min[b], evals = float(res.x), float(res.fun), evals + int(res.nfev)
    return x_min, f_min, evals
