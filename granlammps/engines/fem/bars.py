"""Hertz bar elements: a granular chain along x as compression-only nonlinear bars (SPEC.md §6, A.1, A.7-A.9).

A bar spans ``N`` spheres of radius ``R`` [m] (``N - 1`` contacts, element
length ``(N - 1) D``) between two x dofs: ``i`` the left node (displacement
``u1`` [m]) and ``j`` the right node (``u2`` [m]).  The bar's stretch measure is
the shortening ``s = u1 - u2 + (N - 1) delta0`` [m], positive in compression;
the ``N - 1`` contacts share it equally, each overlapping ``s / (N - 1)``.

* Internal (resisting) force, SPEC.md's ``F1 = -F2``:
  ``F = K (N - 1)^{-3/2} <s>^{3/2}`` [N], zero in tension (``s <= 0``); the
  internal-force vector has ``+F`` on dof ``i`` and ``-F`` on dof ``j`` (the bar
  pushes the left node towards -x and the right node towards +x).
* Tangent ``k_t = (3/2) K (N - 1)^{-3/2} <s>^{1/2}`` [N/m] on active
  (compressed) bars only; its 2 x 2 block is ``k_t [[1, -1], [-1, 1]]``.
* Potential ``V = (2/5) K (N - 1)^{-3/2} <s>^{5/2}`` [J], so ``F = dV/ds``.
* ``K = 2 E / (3 (1 - nu^2)) sqrt(R / 2)`` [N/m^{3/2}] (Appendix A.1); for
  two equal spheres it is the Hertz constant ``(4/3) E* sqrt(R*)`` with
  ``E* = E / (2 (1 - nu^2))``, ``R* = R / 2`` of :mod:`granlammps.physics.contact`.

Precompression: the source gives no formula; this is SPEC.md's reading,
``delta0`` [m] the static overlap of every contact (``Delta = delta0 / R``),
held by the fixed ends with the beam initially unstressed.

A dof number ``-1`` marks a fixed (zero-displacement) end: the bar still acts
on its other node (a bar attached to a clamped corner).  Dof numbers index
whatever vector the bars are evaluated on; :meth:`Bars.condensed` renumbers
global dofs to the free dofs of an :class:`~granlammps.engines.fem.assembly.Condensation`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from granlammps.errors import require


def hertz_constant(E: float, nu: float, radius: float) -> float:
    """Bar constant ``K = 2 E / (3 (1 - nu^2)) sqrt(R / 2)`` [N/m^{3/2}] of equal spheres (E [Pa], R [m])."""
    require(bool(np.isfinite(E)) and E > 0, "E", "a positive Young's modulus [Pa]", E)
    require(bool(np.isfinite(nu)) and -1.0 < nu < 0.5, "nu", "a Poisson ratio in (-1, 0.5)", nu)
    require(bool(np.isfinite(radius)) and radius > 0, "radius", "a positive sphere radius [m]", radius)
    return 2.0 * E / (3.0 * (1.0 - nu * nu)) * np.sqrt(radius / 2.0)


@dataclass(frozen=True, eq=False)
class Bars:
    """A set of Hertz bars: ``dofs`` (n_bars, 2) int (left, right; -1 = fixed end), ``K`` (n_bars,)
    [N/m^{3/2}], ``n_spheres`` N (n_bars,) spheres spanned (> 1, may be fractional, e.g. 2.25),
    ``delta0`` (n_bars,) [m] precompression per contact (0 = just touching)."""

    dofs: np.ndarray
    K: np.ndarray
    n_spheres: np.ndarray
    delta0: np.ndarray

    @property
    def n_bars(self) -> int:
        """Number of bars."""
        return self.dofs.shape[0]

    @property
    def contacts(self) -> np.ndarray:
        """Contacts per bar, ``N - 1`` (n_bars,)."""
        return self.n_spheres - 1.0

    @property
    def coefficient(self) -> np.ndarray:
        """``K / (N - 1)^{3/2}`` (n_bars,) [N/m^{3/2}], the bar's force per shortening^{3/2}."""
        return self.K / self.contacts**1.5

    def shortening(self, d: np.ndarray) -> np.ndarray:
        """``u1 - u2 + (N - 1) delta0`` (n_bars,) [m] for displacements ``d`` [m] (> 0 in compression)."""
        d = np.asarray(d, dtype=float)
        u = np.where(self.dofs >= 0, d[np.maximum(self.dofs, 0)], 0.0)
        return u[:, 0] - u[:, 1] + self.contacts * self.delta0

    def force(self, d: np.ndarray) -> np.ndarray:
        """Compressive bar force ``F = K (N-1)^{-3/2} <s>^{3/2}`` (n_bars,) [N], >= 0."""
        s = np.maximum(self.shortening(d), 0.0)
        return self.coefficient * s * np.sqrt(s)

    def stiffness(self, d: np.ndarray) -> np.ndarray:
        """Tangent ``k_t = (3/2) K (N-1)^{-3/2} <s>^{1/2}`` (n_bars,) [N/m]; 0 for bars in tension."""
        return 1.5 * self.coefficient * np.sqrt(np.maximum(self.shortening(d), 0.0))

    def energy(self, d: np.ndarray) -> float:
        """Stored energy ``sum (2/5) K (N-1)^{-3/2} <s>^{5/2}`` [J]."""
        s = np.maximum(self.shortening(d), 0.0)
        return float(np.sum(0.4 * self.coefficient * s * s * np.sqrt(s)))

    def internal_force(self, d: np.ndarray) -> np.ndarray:
        """Internal-force vector (len(d),) [N]: ``+F`` on each left dof, ``-F`` on each right dof."""
        f = self.force(d)
        return _scatter(self.dofs, np.column_stack([f, -f]), len(d))

    def tangent_entries(self, d: np.ndarray):
        """COO triplets ``(rows, cols, values)`` [N/m] of the tangent of every bar, fixed ends dropped
        (inactive bars give explicit zeros, so the pattern does not depend on ``d``)."""
        k = self.stiffness(d)
        rows, cols, sign = _block_pattern(self.dofs)
        return rows, cols, (sign * k[:, None, None]).ravel()[_block_keep(self.dofs)]

    def tangent(self, d: np.ndarray) -> sp.csr_matrix:
        """Tangent stiffness (len(d), len(d)) [N/m] of all bars, CSR."""
        rows, cols, vals = self.tangent_entries(d)
        n = len(d)
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()

    def condensed(self, condensation) -> "Bars":
        """The same bars on the free dofs of ``condensation``: global dofs renumbered, fixed dofs -> -1."""
        index = np.full(condensation.n_dofs, -1, dtype=np.int64)
        index[condensation.free] = np.arange(condensation.free.size)
        require(bool(np.all(self.dofs < condensation.n_dofs)), "bars.dofs",
                f"global dof numbers in [-1, {condensation.n_dofs})", int(self.dofs.max()))
        new = np.where(self.dofs >= 0, index[np.maximum(self.dofs, 0)], -1)
        return make_bars(new, self.K, self.n_spheres, self.delta0)


def _block_pattern(dofs: np.ndarray):
    """Rows, cols (kept entries only) and the sign pattern (n_bars, 2, 2) of the bars' 2 x 2 blocks."""
    keep = _block_keep(dofs)
    rows = np.broadcast_to(dofs[:, :, None], (dofs.shape[0], 2, 2)).ravel()[keep]
    cols = np.broadcast_to(dofs[:, None, :], (dofs.shape[0], 2, 2)).ravel()[keep]
    return rows, cols, np.array([[1.0, -1.0], [-1.0, 1.0]])


def _block_keep(dofs: np.ndarray) -> np.ndarray:
    """Mask of the flattened (n_bars, 2, 2) block entries whose row and column are both free."""
    free = dofs >= 0
    return (free[:, :, None] & free[:, None, :]).ravel()


def _scatter(dofs: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Sum ``values`` (n_bars, 2) into a vector of length ``n`` at ``dofs``, skipping fixed (-1) ends."""
    keep = dofs >= 0
    return np.bincount(dofs[keep], weights=values[keep], minlength=n)


def make_bars(dofs, K, n_spheres=2.0, delta0=0.0) -> Bars:
    """Validated :class:`Bars` from dof pairs (n_bars, 2) (left, right; -1 = fixed end) and per-bar or
    scalar ``K`` [N/m^{3/2}], ``n_spheres`` (> 1) and ``delta0`` [m] (>= 0)."""
    dofs = np.asarray(dofs, dtype=np.int64).reshape(-1, 2)
    n = dofs.shape[0]
    require(n >= 1, "bars.dofs", "at least one (left, right) dof pair", n)
    require(bool(np.all(dofs >= -1)), "bars.dofs", "dof numbers >= 0, or -1 for a fixed end", int(dofs.min()))
    require(bool(np.all(dofs[:, 0] != dofs[:, 1]) and np.all(dofs.max(axis=1) >= 0)), "bars.dofs",
            "two distinct dofs per bar, at most one of them fixed (-1)", dofs.tolist()[:3])

    def per_bar(value, field, ok, allowed):
        arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
        bad = ~(np.isfinite(arr) & ok(arr))
        require(not bad.any(), field, allowed, float(arr[bad][0]) if bad.any() else None)
        arr.flags.writeable = False
        return arr

    K = per_bar(K, "bars.K", lambda a: a > 0, "a positive Hertz constant [N/m^1.5]")
    n_spheres = per_bar(n_spheres, "bars.n_spheres", lambda a: a > 1, "> 1 spheres per bar")
    delta0 = per_bar(delta0, "bars.delta0", lambda a: a >= 0, "a precompression per contact >= 0 m")
    dofs.flags.writeable = False
    return Bars(dofs, K, n_spheres, delta0)


def bar_chain(dofs, E: float, nu: float, radius: float, n_spheres: float = 2.0, delta0: float = 0.0) -> Bars:
    """Bars between consecutive entries of ``dofs`` (x dofs, left to right) of a chain of equal spheres
    (E [Pa], nu, radius [m]), each spanning ``n_spheres`` spheres, precompression ``delta0`` [m] per contact."""
    dofs = np.asarray(dofs, dtype=np.int64).ravel()
    require(dofs.size >= 2, "dofs", "at least two dofs (one bar)", dofs.size)
    return make_bars(np.column_stack([dofs[:-1], dofs[1:]]), hertz_constant(E, nu, radius), n_spheres, delta0)


def nodal_mass(bars: Bars, n_dofs: int, sphere_mass: float) -> np.ndarray:
    """Mass the spheres add to each dof, (n_dofs,) [kg], to add to the beam's lumped mass.

    Our choice (SPEC.md §6; the source does not say): a bar carries ``N - 1``
    spheres of mass ``sphere_mass`` [kg] (so spheres shared by neighbouring bars
    are not counted twice), shared equally by its two nodes; a fixed end's half
    is dropped (it sits on a clamped node).  For ``N = 2`` an interior node gets
    one sphere and the chain's two end nodes half a sphere each.  For the
    "channel" reading of SPEC.md pass the sphere's mass less the displaced epoxy.
    """
    require(bool(np.isfinite(sphere_mass)) and sphere_mass >= 0, "sphere_mass", "a mass >= 0 kg", sphere_mass)
    half = 0.5 * bars.contacts * sphere_mass
    return _scatter(bars.dofs, np.column_stack([half, half]), int(n_dofs))
