"""Exact-geometry 1D equivalents of planar packings under normal impact (SPEC.md §4, §5; issue 15).

Under a normal planar impact on a laterally periodic packing every sphere of
a layer moves alike along the propagation axis and no sphere moves sideways
(the lateral forces of its contacts cancel by symmetry).  A contact between
layers l and l + s (s = 1: local, s = 2: second neighbour) with lateral
offset ell, axial spacing h and contact distance D = R_i + R_j
(ell^2 + h^2 = D^2 for touching spheres) then has, for the relative axial
displacement du = u_l - u_{l+s} (the chain's sign convention, system.py:
du > 0 compresses),

    overlap   delta(du) = D - sqrt(ell^2 + (h - du)^2)      (exact),
    axial force on layer l+s:  k <delta>^{3/2} (h - du) / sqrt(ell^2 + (h - du)^2),

which is not an approximation: a chain of layers with this law follows the
packing to the integrators' own difference.  The thesis' small-displacement
model (4.3) is its first order in du: delta ~ (h/D) du, so the layer stiffness
of :func:`granlammps.build.equivalents.equivalent_chain` is
``k_local = count k (h/D)^{5/2} = N_upper n_c k (h/D)^{5/2}`` (checked by
:func:`small_displacement_stiffness` and the tests).

Everything is measured from the generated contacts (as equivalent_chain does);
the law itself lives in :mod:`granlammps.engines.chain.geometry`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from granlammps.build.layers import layer_geometry
from granlammps.errors import require
from granlammps.physics import contact

if TYPE_CHECKING:
    from granlammps.scene.packing import PackingScene

_TOL = 1e-9


@dataclass(frozen=True)
class ContactLinks:
    """The sphere contacts between layer c and layer c + s, one row per chain contact c (SI units).

    count (C,): sphere contacts between the two layers (0: none);
    n_c (C,): contacts per sphere of the upper layer c (count / spheres of layer c);
    ell (C,) m: lateral offset of one contact; h (C,) m: axial spacing of the two layers;
    D (C,) m: contact distance R_i + R_j (0 where count = 0, so the overlap is never positive);
    k (C,) N/m^1.5: Hertz constant of ONE sphere contact (0 where count = 0).
    """

    step: int
    count: np.ndarray
    n_c: np.ndarray
    ell: np.ndarray
    h: np.ndarray
    D: np.ndarray
    k: np.ndarray

    @property
    def n_k(self) -> np.ndarray:
        """count * k (C,) N/m^1.5: the layer pair's summed Hertz constant (layer totals, like the masses)."""
        return self.count * self.k

    @property
    def cos_phi(self) -> np.ndarray:
        """h / D (C,), the contact's cosine to the axis (1 where there is no contact)."""
        return np.divide(self.h, self.D, out=np.ones_like(self.h), where=self.D > 0)


@dataclass(frozen=True)
class ExactEquivalent:
    """The exact-geometry layer chain of a planar packing (SI units; one realization).

    masses (L,) kg (layer totals); v0 (L,) m/s along the propagation direction;
    local: :class:`ContactLinks` of the contacts (c, c+1), C = L-1;
    nonlocal_: those of (c, c+2), C = L-2, or None if the packing has none.
    """

    masses: np.ndarray
    v0: np.ndarray
    local: ContactLinks
    nonlocal_: ContactLinks | None


def _uniform(values: np.ndarray, field: str) -> float:
    """The common value of ``values`` (contacts of one layer pair); refuse a pair whose contacts differ."""
    scale = max(float(np.abs(values).max()), 1e-300)
    require(np.ptp(values) <= _TOL * scale, "packing", f"one {field} for all contacts of a layer pair")
    return float(np.mean(values))


def _links(pk, up, d, k, rsum, step, spacing) -> ContactLinks:
    """ContactLinks of the contacts (``up`` = upper sphere, branch ``d`` (m, 3) to the lower one) at ``step``."""
    n_rows = pk.n_layers - step
    layer = pk.layers[up]
    spheres = np.bincount(pk.layers, minlength=pk.n_layers)[:n_rows]
    count = np.bincount(layer, minlength=n_rows)[:n_rows]
    axial = d @ pk.propagation
    lateral = np.linalg.norm(d - axial[:, None] * pk.propagation, axis=1)
    cols = {name: np.zeros(n_rows) for name in ("ell", "D", "k")}
    cols["h"] = spacing[:n_rows].copy()  # no contact: any positive h keeps sqrt(ell^2 + (h - du)^2) > 0
    for c in np.flatnonzero(count):
        sel = layer == c
        cols["ell"][c] = _uniform(lateral[sel], "lateral offset")
        cols["h"][c] = _uniform(axial[sel], "axial spacing")
        cols["D"][c] = _uniform(rsum[sel], "contact distance")
        cols["k"][c] = _uniform(k[sel], "Hertz constant")
    require(np.all(cols["h"] > 0), "packing", "layers ordered along the propagation direction")
    return ContactLinks(step=step, count=count.astype(float), n_c=count / spheres, **cols)


def exact_equivalent(scene: "PackingScene") -> ExactEquivalent:
    """Build the exact-geometry layer chain of ``scene`` (laterally periodic, ordered, normal planar impact:
    the conditions under which every layer moves alike and no sphere moves sideways)."""
    pk = scene.packing
    layer_geometry(pk)  # refuses packings that are not planar or whose layers mix kinds or spacings
    require(scene.impact.kind == "planar" and scene.impact.theta_deg == 90.0, "impact",
            "a normal planar impact (theta_deg = 90): only then do the layers move along the axis alone",
            (scene.impact.kind, scene.impact.theta_deg))
    require(scene.randomness.eps == 0.0, "randomness.eps", "0 (random masses move a layer's spheres unalike)",
            scene.randomness.eps)
    i, j, shift = pk.contacts()
    swap = pk.layers[i] > pk.layers[j]
    up, low = np.where(swap, j, i), np.where(swap, i, j)
    d = pk.positions[low] - pk.positions[up] + np.where(swap[:, None], -shift, shift)
    step = pk.layers[low] - pk.layers[up]
    require(step.max() <= 2, "packing", "contacts spanning at most two layers (local + second neighbour)",
            int(step.max()))
    mat = scene.materials
    E = np.array([m.E for m in mat])[pk.kinds]
    nu = np.array([m.nu for m in mat])[pk.kinds]
    r = pk.radii
    k = contact.stiffness(E[up], nu[up], r[up], E[low], nu[low], r[low])
    centre = np.bincount(pk.layers, pk.positions @ pk.propagation) / np.bincount(pk.layers)
    links = {}
    for s in (1, 2):
        sel = step == s
        spacing = np.abs(centre[s:] - centre[:-s])
        links[s] = _links(pk, up[sel], d[sel], k[sel], r[up[sel]] + r[low[sel]], s, spacing)
    require(np.all(links[1].count > 0), "packing", "every layer in contact with the next one")
    masses = np.bincount(pk.layers, scene.masses, pk.n_layers)
    momentum = np.bincount(pk.layers, scene.masses * (scene.impact.velocities(pk) @ pk.propagation), pk.n_layers)
    second = links[2] if np.any(links[2].count > 0) else None
    return ExactEquivalent(masses=masses, v0=momentum / masses, local=links[1], nonlocal_=second)


def small_displacement_stiffness(links: ContactLinks) -> np.ndarray:
    """The layer stiffness of the small-displacement law (4.3)-(4.6): count k (h/D)^{5/2} (C,) N/m^1.5.

    (4.3): delta ~ cos(phi) du with cos(phi) = h/D, and the axial part of the force is cos(phi) of it,
    so a layer pair carries count k cos(phi)^{5/2} du^{3/2}; per sphere of the upper layer that is
    f = n_c (h/D)^{5/2} times one contact's k (SPEC.md §4, with D = 2R for equal spheres)."""
    return links.n_k * links.cos_phi**2.5
