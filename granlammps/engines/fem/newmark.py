"""Newmark time stepping with Newton-Raphson per step (SPEC.md §6, Algorithm 1, A.10-A.18), as a generator.

Equation of motion on the free dofs: ``M a + K_lin d + f_bar(d) = f(t)`` with
``M = diag(mass)`` [kg], ``K_lin`` [N/m] (the condensed beam; may be zero),
``f_bar`` the Hertz bars' internal force [N] and ``f(t)`` the external load [N].
Newmark (``beta``, ``gamma``; average acceleration 1/4, 1/2 by default, our
choice: the source gives none):

    d_{n+1} = d_n + dt v_n + dt^2 ((1/2 - beta) a_n + beta a_{n+1})
    v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1})

Per step, Newton on ``K_p Delta = F_p`` with ``K_p = K_lin + K_bar(d_j) + M / (beta dt^2)``
and the residual ``F_p = f(t_{n+1}) - K_lin d_j - f_bar(d_j) + M / (beta dt^2)
(d_n - d_j + dt v_n + (1/2 - beta) dt^2 a_n)``; ``d_{j+1} = d_j + Delta``
until ``||d_{j+1} - d_j|| / ||d_j|| < tol`` (SPEC.md: 1e-3).  SPEC.md writes
``F_p`` without the internal-force terms (the form in which ``K_p d_{j+1} = F_p``
for a linear system); the residual form here has the same fixed point.
Newton starts from the constant-acceleration predictor
``d_n + dt v_n + dt^2 a_n / 2``.

Note: the criterion is relative to the whole displacement, so on a problem
whose rigid motion dwarfs the deformation (a struck free chain) it is coarse.
Measured on the 40-sphere verification chain (tests/test_fem_bars.py): at dt = 5e-8 s
tol 1e-3 takes one iteration per step and 1e-10 two; at dt = 1e-7 s the 21st sphere's
velocity differs between the two by 3.5e-11 of its peak (the predictor is already that close).
"""
from __future__ import annotations

from numbers import Integral

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granlammps.errors import ScenarioError, require


class _Pattern:
    """The fixed sparsity of ``K_p``: the constant part's CSC data and where each bar entry adds in."""

    def __init__(self, constant: sp.spmatrix, rows: np.ndarray, cols: np.ndarray):
        n = constant.shape[0]
        c = sp.coo_matrix(constant)
        all_r = np.concatenate([c.row, rows]).astype(np.int64)
        all_c = np.concatenate([c.col, cols]).astype(np.int64)
        keys = np.unique(all_c * n + all_r)                 # column-major, rows sorted: CSC order
        self.indices = (keys % n).astype(np.int32)
        self.indptr = np.searchsorted(keys, np.arange(n + 1) * n).astype(np.int32)
        self.n, self.nnz = n, keys.size
        self.base = np.bincount(np.searchsorted(keys, c.col.astype(np.int64) * n + c.row),
                                weights=c.data, minlength=self.nnz)
        self.bar_pos = np.searchsorted(keys, cols.astype(np.int64) * n + rows)

    def matrix(self, bar_values: np.ndarray) -> sp.csc_matrix:
        """``K_p`` (CSC) with the bar tangent entries ``bar_values`` added to the constant part."""
        data = self.base + np.bincount(self.bar_pos, weights=bar_values, minlength=self.nnz)
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))


def _checked_inputs(stiffness, mass, bars, dt, beta, gamma, tol, max_iter):
    mass = np.asarray(mass, dtype=float)
    require(mass.ndim == 1 and mass.size >= 1, "mass", "a vector of lumped masses [kg]", mass.shape)
    n = mass.size
    require(bool(np.all(np.isfinite(mass) & (mass > 0))), "mass", "positive on every dof [kg]",
            float(np.min(mass)))
    k = sp.csr_matrix((n, n)) if stiffness is None else sp.csr_matrix(stiffness, dtype=float)
    require(k.shape == (n, n), "stiffness", f"a ({n}, {n}) matrix [N/m] matching mass", k.shape)
    require(bars is None or int(bars.dofs.max()) < n, "bars.dofs", f"dof numbers in [-1, {n})",
            None if bars is None else int(bars.dofs.max()))
    require(bool(np.isfinite(dt)) and dt > 0, "dt", "a positive time step [s]", dt)
    require(bool(np.isfinite(beta)) and 0 < beta <= 0.5, "beta", "in (0, 0.5]", beta)
    require(bool(np.isfinite(gamma)) and 0.5 <= gamma <= 1.0, "gamma", "in [0.5, 1]", gamma)
    require(bool(np.isfinite(tol)) and tol > 0, "tol", "a positive relative tolerance", tol)
    require(isinstance(max_iter, Integral) and not isinstance(max_iter, bool) and max_iter >= 1,
            "max_iter", "an integer >= 1", max_iter)
    return k, mass


def _initial(value, n: int, field: str) -> np.ndarray:
    out = np.zeros(n) if value is None else np.array(value, dtype=float)
    require(out.shape == (n,) and bool(np.all(np.isfinite(out))), field, f"a finite vector of {n} values",
            out.shape)
    return out


def newmark(stiffness, mass, bars=None, load=None, dt: float = 1e-4, steps: int | None = None, *,
            d0=None, v0=None, beta: float = 0.25, gamma: float = 0.5, tol: float = 1e-3,
            max_iter: int = 50):
    """Generator of ``(t, d, v, a)`` [s, m, m/s, m/s^2]: the initial state at ``t = 0``, then every step.

    ``stiffness``: linear stiffness (n, n) [N/m], sparse or None for bars only; ``mass``: lumped mass
    (n,) [kg], positive; ``bars``: :class:`~granlammps.engines.fem.bars.Bars` on these n dofs or None;
    ``load``: ``f(t)`` -> (n,) [N] or None (no load); ``dt`` [s]; ``steps``: how many steps (None:
    unbounded, the caller stops); ``d0``, ``v0``: initial displacement [m] and velocity [m/s] (zero by
    default), ``a0`` from equilibrium ``M a0 = f(0) - K_lin d0 - f_bar(d0)``.  Newmark ``beta`` in
    (0, 0.5], ``gamma`` in [0.5, 1]; Newton stops at ``||d_{j+1} - d_j|| / ||d_j|| < tol`` and raises
    :class:`~granlammps.errors.ScenarioError` naming the step after ``max_iter`` iterations.
    Inputs are checked when this is called (not at the first ``next``).  Each yielded array is new
    (the generator never changes one it has yielded).
    """
    k, mass = _checked_inputs(stiffness, mass, bars, dt, beta, gamma, tol, max_iter)
    require(steps is None or (isinstance(steps, Integral) and not isinstance(steps, bool) and steps >= 0),
            "steps", "an integer >= 0 or None", steps)
    n = mass.size
    d, v = _initial(d0, n, "d0"), _initial(v0, n, "v0")
    return _steps(k, mass, bars, load, dt, steps, d, v, beta, gamma, tol, max_iter)


def _steps(k, mass, bars, load, dt, steps, d, v, beta, gamma, tol, max_iter):
    """The generator behind :func:`newmark` (inputs already checked)."""
    n = mass.size
    zero = np.zeros(n)
    force = (lambda t: zero) if load is None else load

    def internal(x):
        return k @ x + (bars.internal_force(x) if bars is not None else 0.0)

    def external(t):
        f = np.asarray(force(t), dtype=float)
        require(f.shape == (n,), "load", f"a function of t returning ({n},) forces [N]", f.shape)
        return f

    a = (external(0.0) - internal(d)) / mass
    m_eff = mass / (beta * dt * dt)
    if bars is not None:
        rows, cols, _ = bars.tangent_entries(d)
    else:
        rows = cols = np.zeros(0, dtype=np.int64)
    pattern = _Pattern(k + sp.diags(m_eff), rows, cols)
    t, step = 0.0, 0
    yield t, d, v, a
    while steps is None or step < steps:
        step += 1
        t = step * dt
        f_ext = external(t)
        history = d + dt * v + (0.5 - beta) * dt * dt * a      # d_n + dt v_n + (1/2 - beta) dt^2 a_n
        x = d + dt * v + 0.5 * dt * dt * a
        for _ in range(max_iter):
            residual = f_ext - internal(x) + m_eff * (history - x)
            bar_k = bars.tangent_entries(x)[2] if bars is not None else np.zeros(0)
            delta = spla.splu(pattern.matrix(bar_k)).solve(residual)
            x_new = x + delta
            size, ref = np.linalg.norm(delta), np.linalg.norm(x)
            x = x_new
            if size == 0.0 or size < tol * ref:
                break
        else:
            raise ScenarioError(f"newmark: Newton did not converge in max_iter = {max_iter} iterations at "
                                f"step {step} (t = {t:.6g} s); last ||dd||/||d|| = {size / max(ref, 1e-300):.3g}"
                                f" (tol {tol:g}): reduce dt or raise max_iter")
        a_new = (x - history) / (beta * dt * dt)
        v = v + dt * ((1.0 - gamma) * a + gamma * a_new)
        d, a = x, a_new
        yield t, d, v, a
