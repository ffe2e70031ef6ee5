"""1D equivalents of planar packings under normal impact (SPEC.md §4, §5).

By lateral periodicity every sphere of a layer moves alike along the
propagation axis.  A contact between layers l and l+s at angle phi to the
axis compresses by cos(phi)(u_l - u_{l+s}) (small displacements) and pushes
along the axis with cos(phi) of its force, so layer l+s feels
k cos(phi)^{5/2} <u_l - u_{l+s}>^{3/2} from it (4.3–4.6).  Summing over the
generated contacts gives a chain of layers with mass M_l (the layer's total
mass) and stiffness K_{l,l+s} = sum_c k_c cos(phi_c)^{5/2}: local contacts
for s = 1, second-neighbour (nonlocal) contacts for s = 2 (the dimer chain
of the square packing with intruders).  Everything is taken from the
packing's own geometry, nothing is typed in.  The chain engine builds its
system from an :class:`Equivalent` (granlammps.engines.chain.system).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from granlammps.build.layers import LayerGeometry, layer_geometry
from granlammps.errors import require
from granlammps.physics import contact

if TYPE_CHECKING:
    from granlammps.scene.packing import PackingScene


@dataclass(frozen=True)
class Equivalent:
    """The layer chain of a planar packing (SI units; one realization, B = 1).

    masses (L,) kg; k_local (L-1,) N/m^1.5; k_nonlocal (L-2,) or None;
    v0 (L,) m/s along the propagation direction.
    """

    masses: np.ndarray
    k_local: np.ndarray
    k_nonlocal: np.ndarray | None
    v0: np.ndarray
    geometry: LayerGeometry


def equivalent_chain(scene: "PackingScene") -> Equivalent:
    """Build the layer chain of ``scene`` (a laterally periodic packing) from its contacts."""
    pk = scene.packing
    geom = layer_geometry(pk)
    i, j, shift = pk.contacts()
    swap = pk.layers[i] > pk.layers[j]
    up, low = np.where(swap, j, i), np.where(swap, i, j)
    d = pk.positions[low] - pk.positions[up] + np.where(swap[:, None], -shift, shift)
    step = pk.layers[low] - pk.layers[up]
    require(step.max() <= 2, "packing", "contacts spanning at most two layers (local + second neighbour)", int(step.max()))
    cos_phi = np.abs(d[:, pk.axis]) / np.linalg.norm(d, axis=1)
    mat = scene.materials
    E = np.array([m.E for m in mat])[pk.kinds]
    nu = np.array([m.nu for m in mat])[pk.kinds]
    r = pk.radii
    k = contact.stiffness(E[up], nu[up], r[up], E[low], nu[low], r[low]) * cos_phi**2.5
    n_layers = pk.n_layers
    k_s = {s: np.bincount(pk.layers[up][step == s], k[step == s], n_layers)[: n_layers - s] for s in (1, 2)}
    require(np.all(k_s[1] > 0), "packing", "every layer in contact with the next one")
    masses = np.bincount(pk.layers, scene.masses, n_layers)
    momentum = np.bincount(pk.layers, scene.masses * (scene.impact.velocities(pk) @ pk.propagation), n_layers)
    nonlocal_k = k_s[2] if np.any(k_s[2] > 0) else None
    return Equivalent(masses=masses, k_local=k_s[1], k_nonlocal=nonlocal_k, v0=momentum / masses, geometry=geom)


def dimer_parameters(eq: Equivalent) -> tuple[float, float]:
    """(epsilon, alpha) of the nonlocal dimer chain (5.3): eps = m2/m1, alpha = 2^{-1/4} K2/K1.

    From the layer chain: K_local = 2^{-1/4} K2 per big sphere (two 45-degree
    contacts, (5.1)) and K_nonlocal = K1 per big sphere, so alpha is the
    ratio of the chain's local to nonlocal stiffness at a heavy bead.
    """
    require(eq.k_nonlocal is not None, "packing", "a dimer packing (square with intruders, planar)")
    eps = eq.masses[1] / eq.masses[0]
    alpha = eq.k_local[0] / eq.k_nonlocal[0]
    return float(eps), float(alpha)


def dimer_pair(heavy, light, R_b: float = 5e-3) -> tuple[float, float]:
    """(eps, alpha) of the square packing with intruders (5.3) made of a ``heavy`` big-sphere material and a
    ``light`` intruder material (:class:`granlammps.physics.materials.Material`), R_s = (sqrt2 - 1) R_b:
    eps = m2/m1 = (R_s/R_b)^3 rho2/rho1, alpha = 2^(-1/4) K2/K1 with K1 big-big and K2 big-intruder Hertz
    constants (independent of R_b)."""
    R_s = (np.sqrt(2.0) - 1.0) * R_b
    k1 = contact.stiffness(heavy.E, heavy.nu, R_b, heavy.E, heavy.nu, R_b)
    k2 = contact.stiffness(heavy.E, heavy.nu, R_b, light.E, light.nu, R_s)
    return float((R_s / R_b) ** 3 * light.rho / heavy.rho), float(2.0 ** -0.25 * k2 / k1)
