"""Scenes on 2D/3D packings: packing + materials + random masses + impact + time.

``PackingScene.to_particles()`` gives the spheres for LAMMPS: one material
per kind of sphere (0 = big / only kind, 1 = intruder), per-sphere random
masses through per-atom density (SPEC.md §2 distributions, one SeedSequence
child per realization), and the impact's initial velocities.  SI units.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granlammps.build import impacts
from granlammps.errors import ScenarioError, require
from granlammps.physics.materials import STEEL, Material
from granlammps.observe.observables import Observables
from granlammps.build.packings import Packing
from granlammps.engines.lammps.particles import Particles
from granlammps.build.randomness import check_eps, densities_from_mass_factors, random_factors, realization_rngs

IMPACT_KINDS = ("planar", "point", "single")


@dataclass(frozen=True)
class Impact:
    """``planar`` (layer 0 at ``speed`` [m/s], angle ``theta_deg`` to the layer; 90 = normal),
    ``point`` (four big spheres around the centre, |V0| = ``speed``, outward diagonals),
    or ``single`` (sphere ``index`` along the propagation direction)."""

    kind: str = "planar"
    speed: float = 1.0
    theta_deg: float = 90.0
    index: int = 0

    def __post_init__(self):
        require(self.kind in IMPACT_KINDS, "impact.kind", f"one of {IMPACT_KINDS}", self.kind)
        require(np.isfinite(self.speed) and self.speed >= 0, "impact.speed_m_per_s", ">= 0 m/s", self.speed)
        require(0.0 <= self.theta_deg <= 90.0, "impact.theta_deg", "in [0, 90] degrees", self.theta_deg)

    def velocities(self, packing: Packing) -> np.ndarray:
        """(n, 3) initial velocities [m/s]."""
        if self.kind == "planar":
            return impacts.planar(packing, self.speed, self.theta_deg)
        if self.kind == "point":
            return impacts.point(packing, self.speed)
        return impacts.single_bead(packing, self.index, self.speed)


@dataclass(frozen=True)
class MassRandomness:
    """m_i = m0 (1 + r eps) (uniform) or truncated normal N(m0, (m0 eps/3)^2) (SPEC.md §2)."""

    eps: float = 0.0
    dist: str = "uniform"

    def __post_init__(self):
        check_eps(self.eps)
        require(self.dist in ("uniform", "normal"), "randomness.dist", "'uniform' or 'normal'", self.dist)


@dataclass
class PackingScene:
    """A packing struck by an impact, run for ``steps`` steps of ``dt`` [s]."""

    packing: Packing
    impact: Impact
    dt: float
    steps: int
    observables: Observables = field(default_factory=Observables)
    materials: tuple[Material, ...] = (STEEL, STEEL)
    randomness: MassRandomness = field(default_factory=MassRandomness)
    seed: int = 12345
    realization: int = 0
    name: str = "packing"

    def __post_init__(self):
        require(self.dt > 0, "time.dt_s", "> 0 s", self.dt)
        require(int(self.steps) == self.steps and self.steps >= 1, "time.duration_s", "> 0 s (at least one step)", self.steps)
        self.steps = int(self.steps)
        n_kinds = int(self.packing.kinds.max()) + 1
        require(len(self.materials) >= n_kinds, "materials", f"one Material per sphere kind ({n_kinds})", len(self.materials))
        require(self.realization >= 0, "realization", ">= 0", self.realization)
        obs = self.observables
        obs.check_layers(self.packing.n_layers)
        require(not obs.contact_forces, "observables.contact_forces", "empty for a packing (chain contacts; "
                "use observables.layer_contacts)", obs.contact_forces)
        for i in obs.velocity_beads:
            require(0 <= i < self.packing.n, "observables.velocity_beads", f"sphere indices in [0, {self.packing.n - 1}]", i)

    @classmethod
    def timed(cls, packing: Packing, impact: Impact, duration: float, dt: float | None = None, **kw) -> "PackingScene":
        """A scene running for ``duration`` [s] with step ``dt`` [s].

        dt defaults to :func:`granlammps.physics.timestep.suggest_dt`; a given dt above the
        stability limit is refused, one above the accuracy fraction warns.
        """
        from granlammps.physics.timestep import timed

        return timed(cls(packing=packing, impact=impact, dt=1.0, steps=1, **kw), duration, dt)

    def _kind_values(self, attr: str) -> np.ndarray:
        return np.array([getattr(m, attr) for m in self.materials])[self.packing.kinds]

    @property
    def densities(self) -> np.ndarray:
        """Per-sphere density [kg/m^3]: the kind's density times the realization's mass factor."""
        rho = self._kind_values("rho")
        r = self.randomness
        if r.eps == 0.0:
            return rho
        rng = realization_rngs(self.seed, self.realization + 1)[self.realization]
        return densities_from_mass_factors(rho, random_factors(rng, self.packing.n, r.eps, r.dist))

    @property
    def masses(self) -> np.ndarray:
        """Per-sphere mass [kg] (4/3 pi R^3 rho)."""
        return 4.0 / 3.0 * np.pi * self.packing.radii**3 * self.densities

    def fingerprint(self) -> str:
        """A hash of everything that determines the run (geometry, masses, impact, time, observables)."""
        import hashlib

        h = hashlib.sha1()
        for arr in (self.packing.positions, self.packing.radii, self.packing.kinds, self.densities):
            h.update(np.ascontiguousarray(arr).tobytes())
        h.update(repr((self.impact, self.dt, self.steps, self.observables, self.materials, self.packing.periodic)).encode())
        return h.hexdigest()

    def to_particles(self) -> Particles:
        """Spheres for LAMMPS, box padded by one diameter in free directions."""
        pk = self.packing
        lo, hi = pk.box_lo.copy(), pk.box_hi.copy()
        pad = 2.0 * pk.radii.max()
        for k in range(3):
            if not pk.periodic[k]:
                lo[k] -= pad
                hi[k] += pad
        return Particles.from_per_sphere(
            positions=pk.positions, radii=pk.radii, densities=self.densities, E=self._kind_values("E"),
            nu=self._kind_values("nu"), velocities=self.impact.velocities(pk), periodic=pk.periodic,
            dimension=pk.dimension, axis=pk.axis, box=(lo, hi), layers=pk.layers,
        )


_SECTIONS = {
    "packing": {"lattice"},
    "impact": {"kind", "speed_m_per_s", "theta_deg", "index"},
    "materials": {"big", "intruder"},
    "randomness": {"eps", "dist"},
    "time": {"duration_s", "dt_s"},
}


def _table(data: dict, name: str, required: bool = True) -> dict:
    if required:
        require(name in data, f"[{name}]", "a table present in the scene file")
    table = dict(data.get(name, {}))
    allowed = _SECTIONS[name]
    if name != "packing":
        unknown = set(table) - allowed
        if unknown:
            raise ScenarioError(f"{name}: unknown key(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    return table


def packing_scene_from_dict(data: dict) -> PackingScene:
    """Parse ``{name, seed, [packing], [impact], [materials], [randomness], [time], [observables]}``.

    ``[packing]`` holds ``lattice`` (a name of :data:`granlammps.build.packings.PACKINGS`)
    and that generator's own keyword arguments (``n_layers``, ``R``, ``nx`` ...).
    """
    from granlammps.physics.materials import material
    from granlammps.build.packings import make_packing

    pk = _table(data, "packing")
    require("lattice" in pk, "packing.lattice", "given (required field)")
    lattice = pk.pop("lattice")
    packing = make_packing(lattice, **pk)
    imp = _table(data, "impact")
    require("speed_m_per_s" in imp, "impact.speed_m_per_s", "given (required field)")
    impact = Impact(kind=imp.get("kind", "planar"), speed=float(imp["speed_m_per_s"]),
                    theta_deg=float(imp.get("theta_deg", 90.0)), index=int(imp.get("index", 0)))
    mats = _table(data, "materials", required=False)
    materials = (material(mats.get("big", "steel")), material(mats.get("intruder", mats.get("big", "steel"))))
    rnd = _table(data, "randomness", required=False)
    t = _table(data, "time")
    require("duration_s" in t, "time.duration_s", "given (required field, > 0 s)")
    return PackingScene.timed(
        packing, impact, duration=float(t["duration_s"]), dt=None if "dt_s" not in t else float(t["dt_s"]),
        observables=Observables.from_dict(data.get("observables", {})), materials=materials,
        randomness=MassRandomness(float(rnd.get("eps", 0.0)), rnd.get("dist", "uniform")),
        seed=int(data.get("seed", 12345)), name=str(data.get("name", lattice)),
    )
