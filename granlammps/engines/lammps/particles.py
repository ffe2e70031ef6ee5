"""Spheres for LAMMPS, and the adapters that build them from scenes (:func:`particles_of`).

Per sphere: position [m], radius [m], density [kg/m^3] (mass = 4/3 pi R^3 rho,
also in 2D), velocity [m/s] and a type index; per type: E [Pa] and nu (LAMMPS
holds E and nu per type only).  Knows nothing of LAMMPS syntax.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from granlammps.errors import ScenarioError, require
from granlammps.scene.chain import ChainScene
from granlammps.scene.packing import PackingScene

#: LAMMPS stores a pair-coefficient table of size ntypes^2; beyond this many
#: distinct materials a per-sphere property belongs in the chain engine.
MAX_TYPES = 64


@dataclass
class Particles:
    """Spheres with per-type elastic constants; ``types`` are 0-based here."""

    positions: np.ndarray
    radii: np.ndarray
    densities: np.ndarray
    velocities: np.ndarray
    types: np.ndarray
    type_E: np.ndarray
    type_nu: np.ndarray
    box_lo: np.ndarray
    box_hi: np.ndarray
    periodic: tuple[bool, bool, bool]
    dimension: int
    axis: int
    layers: np.ndarray | None = None

    @classmethod
    def from_per_sphere(cls, positions, radii, densities, E, nu, velocities, periodic, dimension, axis, box=None,
                        layers=None):
        """Group per-sphere (E, nu) into types; box defaults to the bounding box + one diameter."""
        E = np.asarray(E, float)
        nu = np.asarray(nu, float)
        pairs, types = np.unique(np.stack([E, nu], axis=1), axis=0, return_inverse=True)
        require(
            len(pairs) <= MAX_TYPES, "E (per sphere)",
            f"at most {MAX_TYPES} distinct (E, nu) values for LAMMPS, which holds E per type; "
            "random Young's modulus per bead needs the chain engine (--engine chain)", len(pairs),
        )
        positions = np.asarray(positions, float)
        radii = np.asarray(radii, float)
        if box is None:
            pad = 2.0 * radii.max()
            lo, hi = positions.min(axis=0) - pad, positions.max(axis=0) + pad
            if dimension == 2:
                lo[2], hi[2] = -pad, pad
        else:
            lo, hi = (np.asarray(b, float) for b in box)
        return cls(
            positions=positions, radii=radii, densities=np.asarray(densities, float),
            velocities=np.asarray(velocities, float), types=types.ravel().astype(int),
            type_E=pairs[:, 0].copy(), type_nu=pairs[:, 1].copy(), box_lo=lo, box_hi=hi,
            periodic=tuple(bool(p) for p in periodic), dimension=int(dimension), axis=int(axis),
            layers=None if layers is None else np.asarray(layers, int),
        )

    @property
    def n(self) -> int:
        return len(self.radii)

    @property
    def n_types(self) -> int:
        return len(self.type_E)

    def minimum_image(self, d: np.ndarray) -> np.ndarray:
        """Branch vectors d (m, 3) [m] wrapped to the nearest periodic image."""
        d = np.array(d, float)
        length = self.box_hi - self.box_lo
        for k in range(3):
            if self.periodic[k]:
                d[:, k] -= length[k] * np.round(d[:, k] / length[k])
        return d

    @property
    def masses(self) -> np.ndarray:
        """Sphere masses [kg] (4/3 pi R^3 rho, in 2D too)."""
        return 4.0 / 3.0 * np.pi * self.radii**3 * self.densities


@functools.singledispatch
def particles_of(scene) -> Particles:
    """The spheres of ``scene`` for LAMMPS."""
    raise ScenarioError(f"scene: the LAMMPS engine cannot run a {type(scene).__name__}")


@particles_of.register
def _(scene: ChainScene) -> Particles:
    """A chain along x: this realization's beads, one type per distinct (E, nu) pair; layer = bead."""
    require(scene.precompression == 0, "chain.precompression_m", "0 for the LAMMPS engine (use --engine chain)",
            scene.precompression)
    require(scene.stiffness is None and scene.stiffness2 is None, "chain.stiffness",
            "derived from radii, E and nu for the LAMMPS engine (given stiffness tables: --engine chain)")
    b = {k: v[0] for k, v in scene.beads().items()}
    n = scene.n
    steps = b["radii"][:-1] + b["radii"][1:] + scene.gaps
    pos = np.zeros((n, 3))
    pos[:, 0] = b["radii"][0] + np.concatenate([[0.0], np.cumsum(steps)])
    vel = np.zeros((n, 3))
    vel[0, 0] = scene.impact_velocity
    densities = b["masses"] / (4.0 / 3.0 * np.pi * b["radii"] ** 3)
    return Particles.from_per_sphere(positions=pos, radii=b["radii"], densities=densities, E=b["E"], nu=b["nu"],
                                     velocities=vel, periodic=(False, False, False), dimension=3, axis=0,
                                     layers=np.arange(n))


@particles_of.register
def _(scene: PackingScene) -> Particles:
    """The packing's spheres, box padded by one diameter in free directions."""
    pk = scene.packing
    lo, hi = pk.box_lo.copy(), pk.box_hi.copy()
    pad = 2.0 * pk.radii.max()
    for k in range(3):
        if not pk.periodic[k]:
            lo[k] -= pad
            hi[k] += pad
    return Particles.from_per_sphere(
        positions=pk.positions, radii=pk.radii, densities=scene.densities, E=scene.kind_values("E"),
        nu=scene.kind_values("nu"), velocities=scene.impact.velocities(pk), periodic=pk.periodic,
        dimension=pk.dimension, axis=pk.axis, box=(lo, hi), layers=pk.layers,
    )
