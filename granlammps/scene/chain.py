"""Scenes: what is simulated (beads, materials, impact, time, observables).

A :class:`ChainScene` is a 1D chain of N spheres along x, bead 0 struck with
``impact_velocity`` [m/s] towards +x.  Both engines run it: the chain engine
through :meth:`ChainScene.to_system`, LAMMPS through :meth:`ChainScene.to_particles`.
All quantities are SI: m, kg, s, Pa.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granlammps.physics import contact
from granlammps.engines.chain.system import ChainSystem
from granlammps.errors import ScenarioError, require
from granlammps.physics.materials import STEEL, Material, material
from granlammps.observe.observables import Observables
from granlammps.engines.lammps.particles import Particles
from granlammps.physics.timestep import suggest_dt  # noqa: F401  (kept importable from here)


def _check(values: np.ndarray, ok: np.ndarray, name: str, allowed: str) -> None:
    """Raise naming ``name`` and the first offending value unless ``ok`` holds everywhere."""
    if not np.all(ok):
        bad = int(np.flatnonzero(~np.asarray(ok))[0])
        raise ScenarioError(f"{name}: must be {allowed} (got {float(values[bad])!r} at index {bad})")


def _per_bead(value, n: int, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, float), (n,)).copy() if np.ndim(value) == 0 else np.asarray(value, float)
    require(arr.shape == (n,), name, f"a scalar or a list of {n} values", arr.shape)
    return arr


@dataclass
class ChainScene:
    """A 1D Hertz chain struck at bead 0.

    radii [m], masses [kg], E [Pa], nu [-]: per bead (N,).
    gaps [m]: (N-1,) initial gap of each contact (0 = just touching).
    impact_velocity [m/s] given to bead 0; dt [s]; steps.
    precompression [m]: uniform static overlap of every contact (chain engine).
    """

    radii: np.ndarray
    masses: np.ndarray
    E: np.ndarray
    nu: np.ndarray
    impact_velocity: float
    dt: float
    steps: int
    observables: Observables = field(default_factory=Observables)
    gaps: np.ndarray | None = None
    precompression: float = 0.0
    name: str = "chain"
    seed: int | None = None

    def __post_init__(self):
        n = len(np.atleast_1d(self.radii))
        require(n >= 2, "chain.n_beads", "an integer >= 2", n)
        self.radii = _per_bead(self.radii, n, "chain.radius_m")
        self.masses = _per_bead(self.masses, n, "chain.mass_kg")
        self.E = _per_bead(self.E, n, "chain.E_Pa")
        self.nu = _per_bead(self.nu, n, "chain.nu")
        self.gaps = np.zeros(n - 1) if self.gaps is None else _per_bead(self.gaps, n - 1, "chain.gaps_m")
        self.validate()

    def validate(self) -> None:
        """Refuse non-physical values, naming the field and the allowed range."""
        _check(self.radii, self.radii > 0, "chain.radius_m", "> 0 m")
        _check(self.masses, self.masses > 0, "chain.mass_kg (or chain.density_kg_per_m3)", "> 0")
        _check(self.E, self.E > 0, "chain.E_Pa", "> 0 Pa")
        _check(self.nu, (self.nu > -1) & (self.nu < 0.5), "chain.nu", "in (-1, 0.5)")
        _check(self.gaps, self.gaps >= 0, "chain.gaps_m", ">= 0 m (beads may not overlap)")
        require(self.precompression >= 0, "chain.precompression_m", ">= 0 m", self.precompression)
        require(np.isfinite(self.impact_velocity), "chain.impact_velocity_m_per_s", "a finite number", self.impact_velocity)
        require(self.dt > 0, "time.dt_s", "> 0 s", self.dt)
        require(int(self.steps) == self.steps and self.steps >= 1, "time.duration_s", "> 0 s (at least one step)", self.steps)
        self.steps = int(self.steps)
        self.observables.check_indices(self.n)

    # ------------------------------------------------------------------ build
    @classmethod
    def uniform(
        cls,
        n: int,
        radius: float = 5e-3,
        mat: Material = STEEL,
        impact_velocity: float = 1.0,
        duration: float = 1e-3,
        dt: float | None = None,
        observables: Observables | None = None,
        **kw,
    ) -> "ChainScene":
        """An ordered chain of ``n`` identical spheres; dt defaults to :func:`suggest_dt`."""
        require(int(n) == n and n >= 2, "chain.n_beads", "an integer >= 2", n)
        require(radius > 0, "chain.radius_m", "> 0 m", radius)
        mass = 4.0 / 3.0 * np.pi * radius**3 * mat.rho
        scene = cls(
            radii=np.full(n, radius), masses=np.full(n, mass), E=np.full(n, mat.E), nu=np.full(n, mat.nu),
            impact_velocity=impact_velocity, dt=1.0, steps=1, observables=observables or Observables(), **kw,
        )
        return scene.with_duration(duration, dt)

    def with_duration(self, duration: float, dt: float | None = None) -> "ChainScene":
        """A copy that runs for ``duration`` [s] with step ``dt`` [s].

        dt defaults to :func:`granlammps.physics.timestep.suggest_dt`; a given dt above
        the stability limit is refused, one above the accuracy fraction warns
        (:func:`granlammps.physics.timestep.check_dt`).
        """
        from granlammps.physics.timestep import timed

        return timed(self, duration, dt)

    @classmethod
    def from_dict(cls, data: dict) -> "ChainScene":
        """Build from a parsed scene file (see ``inputs/*.toml``)."""
        return _scene_from_dict(data)

    @classmethod
    def from_toml(cls, path: str | Path) -> "ChainScene":
        return _scene_from_dict(_read_toml(path))

    # ---------------------------------------------------------------- derived
    @property
    def n(self) -> int:
        return len(self.radii)

    @property
    def densities(self) -> np.ndarray:
        """Per-bead density [kg/m^3] giving the bead masses."""
        return self.masses / (4.0 / 3.0 * np.pi * self.radii**3)

    @property
    def contact_stiffness(self) -> np.ndarray:
        """k of contact (c, c+1) [N/m^1.5], (N-1,)."""
        r, E, nu = self.radii, self.E, self.nu
        return contact.stiffness(E[:-1], nu[:-1], r[:-1], E[1:], nu[1:], r[1:])

    @property
    def positions(self) -> np.ndarray:
        """Bead centres on x [m]: bead 0 at x = R_0, neighbours touching (plus gaps)."""
        steps = self.radii[:-1] + self.radii[1:] + self.gaps
        return self.radii[0] + np.concatenate([[0.0], np.cumsum(steps)])

    @property
    def impact_energy(self) -> float:
        """Kinetic energy given to bead 0 [J]."""
        return 0.5 * self.masses[0] * self.impact_velocity**2

    @property
    def duration(self) -> float:
        return self.dt * self.steps

    def to_system(self) -> ChainSystem:
        """The chain engine's arrays (batch of one)."""
        k = self.contact_stiffness
        delta0 = self.precompression - self.gaps
        v0 = np.zeros(self.n)
        v0[0] = self.impact_velocity
        load = k[0] * self.precompression**1.5
        return ChainSystem(masses=self.masses[None], k=k[None], delta0=delta0[None], v0=v0[None], end_load=np.array([load]))

    def to_particles(self) -> Particles:
        """Spheres for LAMMPS: one type per distinct (E, nu) pair."""
        require(self.precompression == 0, "chain.precompression_m", "0 for the LAMMPS engine (use --engine chain)", self.precompression)
        pos = np.zeros((self.n, 3))
        pos[:, 0] = self.positions
        vel = np.zeros((self.n, 3))
        vel[0, 0] = self.impact_velocity
        return Particles.from_per_sphere(
            positions=pos, radii=self.radii, densities=self.densities, E=self.E, nu=self.nu,
            velocities=vel, periodic=(False, False, False), dimension=3, axis=0,
        )


_CHAIN_KEYS = {
    "n_beads", "radius_m", "material", "E_Pa", "nu", "density_kg_per_m3", "mass_kg",
    "impact_velocity_m_per_s", "precompression_m", "gaps_m",
}


def _scene_from_dict(data: dict) -> ChainScene:
    """Parse ``{name, [chain], [time], [observables]}`` into a :class:`ChainScene`."""
    for key in ("chain", "time"):
        require(key in data, f"[{key}]", "a table present in the scene file")
    c, t = data["chain"], data["time"]
    unknown = set(c) - _CHAIN_KEYS
    if unknown:
        raise ScenarioError(f"chain: unknown key(s) {sorted(unknown)}; allowed: {sorted(_CHAIN_KEYS)}")
    for key in ("n_beads", "radius_m", "impact_velocity_m_per_s"):
        require(key in c, f"chain.{key}", "given (required field)")
    require("duration_s" in t, "time.duration_s", "given (required field, > 0 s)")
    n = c["n_beads"]
    require(isinstance(n, int) and n >= 2, "chain.n_beads", "an integer >= 2", n)
    mat = material(c["material"]) if "material" in c else None
    require(mat is not None or ("E_Pa" in c and "nu" in c), "chain.material", "given, or both chain.E_Pa and chain.nu")
    E = c.get("E_Pa", mat.E if mat else None)
    nu = c.get("nu", mat.nu if mat else None)
    radii = _per_bead(c["radius_m"], n, "chain.radius_m")
    require(np.all(radii > 0), "chain.radius_m", "> 0 m", float(np.min(radii)))
    if "mass_kg" in c:
        masses = c["mass_kg"]
    else:
        rho = c.get("density_kg_per_m3", mat.rho if mat else None)
        require(rho is not None, "chain.density_kg_per_m3", "given (or chain.mass_kg, or chain.material)")
        rho = _per_bead(rho, n, "chain.density_kg_per_m3")
        require(np.all(rho > 0), "chain.density_kg_per_m3", "> 0 kg/m^3", float(np.min(rho)))
        masses = 4.0 / 3.0 * np.pi * radii**3 * rho
    obs = Observables.from_dict(data.get("observables", {}))
    scene = ChainScene(
        radii=radii, masses=masses, E=E, nu=nu, impact_velocity=float(c["impact_velocity_m_per_s"]),
        dt=1.0, steps=1, observables=obs, gaps=c.get("gaps_m"), precompression=float(c.get("precompression_m", 0.0)),
        name=str(data.get("name", "chain")), seed=data.get("seed"),
    )
    return scene.with_duration(float(t["duration_s"]), t.get("dt_s"))


def _read_toml(path: str | Path) -> dict:
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(f"scene file {path}: cannot be read ({exc})") from exc


def load_scene(path: str | Path):
    """A scene file: ``[chain]`` gives a :class:`ChainScene`, ``[packing]`` a
    :class:`~granlammps.scene.packing.PackingScene`."""
    data = _read_toml(path)
    if "packing" in data:
        from granlammps.scene.packing import packing_scene_from_dict

        return packing_scene_from_dict(data)
    return _scene_from_dict(data)


def bundled_scene(name: str):
    """A scene file shipped in ``inputs/`` (e.g. ``"plane-equivalence-fcc.quick"``)."""
    from importlib import resources

    path = resources.files("granlammps.inputs").joinpath(f"{name}.toml")
    require(path.is_file(), "scene", f"a file of inputs/ (no {name}.toml)", name)
    return load_scene(Path(str(path)))
