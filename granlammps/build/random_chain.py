"""Ordered + random 1D chains of chapter 2 (SPEC.md §2, "Randomness", "Set-up").

A chain of ``n_ordered`` identical mean beads (R0, E0, nu0, rho0) is followed by
``n_random`` beads whose mass, Young's modulus or radius is random with degree
eps (uniform or truncated normal, :mod:`granlammps.build.randomness`).  Bead 0 (the
first ordered bead) is struck at ``impact_velocity`` [m/s].

Realization k of a :class:`RandomChain` draws its factors from child k of
``SeedSequence(seed)`` (:func:`granlammps.build.randomness.realization_rngs`), so the
same seed gives the same realizations whatever their number, and chains that
differ only in eps, property or distribution shape share their underlying
random numbers (common random numbers: smoother curves against eps).

Positions: x [m] is measured from the interface, the contact point between the
last ordered bead and the first random bead (x = 0); random beads have x > 0.
Random radius at constant density changes both the mass and the stiffness.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from granlammps.physics import contact
from granlammps.engines.chain.system import ChainSystem
from granlammps.errors import require
from granlammps.physics.materials import STEEL, Material
from granlammps.observe.observables import Observables
from granlammps.build.randomness import DISTRIBUTIONS, check_eps, random_factors, realization_rngs
from granlammps.scene.chain import ChainScene

PROPERTIES = ("mass", "E", "radius")
#: Short distribution tags used in result keys such as "0.3U", "0.5N".
DIST_TAG = {"uniform": "U", "normal": "N"}


@dataclass(frozen=True)
class RandomChain:
    """Specification of an ensemble of ordered + random chains (SI units).

    n_ordered, n_random: bead counts of the two sub-chains;
    prop: "mass", "E" or "radius"; dist: "uniform" or "normal"; eps in [0, 1);
    n_realizations, seed: the ensemble; impact_velocity [m/s] of bead 0;
    radius [m] and material: the mean bead.
    """

    n_ordered: int = 100
    n_random: int = 1000
    prop: str = "mass"
    dist: str = "uniform"
    eps: float = 0.0
    n_realizations: int = 10
    seed: int = 0
    impact_velocity: float = 1.0
    radius: float = 5e-3
    material: Material = field(default=STEEL)

    def __post_init__(self):
        for name in ("n_ordered", "n_random"):
            val = getattr(self, name)
            ok = isinstance(val, (int, np.integer)) and not isinstance(val, bool) and val >= 1
            require(ok, f"random_chain.{name}", "an integer >= 1", val)
        require(self.n_ordered + self.n_random >= 2, "random_chain.n_beads", ">= 2")
        require(self.prop in PROPERTIES, "random_chain.property", f"one of {PROPERTIES}", self.prop)
        require(self.dist in DISTRIBUTIONS, "random_chain.distribution", f"one of {DISTRIBUTIONS}", self.dist)
        object.__setattr__(self, "eps", check_eps(self.eps))
        n = self.n_realizations
        ok = isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 1
        require(ok, "random_chain.n_realizations", "an integer >= 1", n)
        require(np.isfinite(self.impact_velocity) and self.impact_velocity > 0,
                "random_chain.impact_velocity_m_per_s", "> 0 m/s", self.impact_velocity)
        require(self.radius > 0, "random_chain.radius_m", "> 0 m", self.radius)

    # ------------------------------------------------------------ mean bead
    @property
    def n(self) -> int:
        return self.n_ordered + self.n_random

    @property
    def key(self) -> str:
        """Label such as "0.3U" (eps and distribution tag)."""
        return f"{self.eps:g}{DIST_TAG[self.dist]}"

    @property
    def m0(self) -> float:
        """Mean bead mass [kg]."""
        return 4.0 / 3.0 * np.pi * self.radius**3 * self.material.rho

    @property
    def k0(self) -> float:
        """Hertz constant of two mean beads [N/m^1.5]."""
        mat = self.material
        return float(contact.stiffness(mat.E, mat.nu, self.radius, mat.E, mat.nu, self.radius))

    @property
    def tau_per_s(self) -> float:
        """tau / t = (k0 sqrt(R0) / m0)^{1/2} [1/s] (SPEC.md §2, normalised time)."""
        return float(np.sqrt(self.k0 * np.sqrt(self.radius) / self.m0))

    @property
    def impact_energy(self) -> float:
        """Kinetic energy of the struck (ordered, mean) bead [J]."""
        return 0.5 * self.m0 * self.impact_velocity**2

    # ------------------------------------------------------------ realizations
    def factors(self) -> np.ndarray:
        """Random factors p_i/p0 of the random sub-chain, (B, n_random)."""
        rngs = realization_rngs(self.seed, self.n_realizations)
        return np.stack([random_factors(rng, self.n_random, self.eps, self.dist) for rng in rngs])

    def beads(self) -> dict[str, np.ndarray]:
        """Per-bead radii [m], masses [kg], E [Pa], nu [-], each (B, N)."""
        B, N, mat = self.n_realizations, self.n, self.material
        fac = np.ones((B, N))
        fac[:, self.n_ordered:] = self.factors()
        radii = np.full((B, N), self.radius)
        masses = np.full((B, N), self.m0)
        E = np.full((B, N), mat.E)
        if self.prop == "mass":
            masses = masses * fac
        elif self.prop == "E":
            E = E * fac
        else:
            radii = radii * fac
            masses = 4.0 / 3.0 * np.pi * radii**3 * mat.rho
        return {"radii": radii, "masses": masses, "E": E, "nu": np.full((B, N), mat.nu)}

    def stiffness(self, beads: dict | None = None) -> np.ndarray:
        """Hertz constants of the N-1 contacts [N/m^1.5], (B, N-1)."""
        b = self.beads() if beads is None else beads
        r, E, nu = b["radii"], b["E"], b["nu"]
        return contact.stiffness(E[:, :-1], nu[:, :-1], r[:, :-1], E[:, 1:], nu[:, 1:], r[:, 1:])

    def positions(self, beads: dict | None = None) -> np.ndarray:
        """Bead centres x [m] from the interface contact point, (B, N)."""
        b = self.beads() if beads is None else beads
        r = b["radii"]
        centres = np.concatenate([np.zeros((r.shape[0], 1)), np.cumsum(r[:, :-1] + r[:, 1:], axis=1)], axis=1)
        interface = centres[:, self.n_ordered - 1] + r[:, self.n_ordered - 1]
        return centres - interface[:, None]

    def mean_positions(self) -> np.ndarray:
        """Positions of the mean chain [m], (N,): bead i at (i - n_ordered + 1/2) 2 R0."""
        return (np.arange(self.n) - self.n_ordered + 0.5) * 2.0 * self.radius

    def system(self) -> ChainSystem:
        """The batch (B = n_realizations) for :func:`granlammps.engines.chain.solver.rk4`."""
        b = self.beads()
        v0 = np.zeros((self.n_realizations, self.n))
        v0[:, 0] = self.impact_velocity
        return ChainSystem(masses=b["masses"], k=self.stiffness(b), delta0=0.0, v0=v0)

    def scene(self, realization: int, dt: float, steps: int, observables: Observables | None = None) -> ChainScene:
        """Realization ``realization`` as a :class:`ChainScene` (runs on both engines)."""
        require(0 <= realization < self.n_realizations, "realization", f"in [0, {self.n_realizations - 1}]", realization)
        b = self.beads()
        return ChainScene(
            radii=b["radii"][realization], masses=b["masses"][realization], E=b["E"][realization],
            nu=b["nu"][realization], impact_velocity=self.impact_velocity, dt=dt, steps=steps,
            observables=observables or Observables(), name=f"random-{self.prop}-{self.key}-r{realization}",
            seed=self.seed,
        )


def batch(chains: Sequence[RandomChain]) -> ChainSystem:
    """One :class:`ChainSystem` holding the realizations of several chains in order."""
    require(len(chains) >= 1, "chains", "at least one RandomChain")
    n = {c.n for c in chains}
    require(len(n) == 1, "chains", "RandomChains of equal length (n_ordered + n_random)", sorted(n))
    systems = [c.system() for c in chains]
    return ChainSystem(
        masses=np.concatenate([s.masses for s in systems]), k=np.concatenate([s.k for s in systems]),
        delta0=0.0, v0=np.concatenate([s.v0 for s in systems]),
    )


def slices(chains: Sequence[RandomChain]) -> list[slice]:
    """Rows of each chain in :func:`batch`."""
    edges = np.concatenate([[0], np.cumsum([c.n_realizations for c in chains])])
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def stable_dt(system: ChainSystem, velocity: float, steps_per_contact: float = 60.0) -> float:
    """Time step [s]: the shortest Hertz contact duration in ``system`` / ``steps_per_contact``.

    The duration is that of a head-on collision of two neighbours at approach
    speed ``velocity`` [m/s] (the impact speed): the lightest, stiffest
    contact of the whole batch sets it.
    """
    require(velocity > 0, "impact_velocity_m_per_s", "> 0 m/s", velocity)
    require(steps_per_contact >= 10, "steps_per_contact", ">= 10", steps_per_contact)
    m_eff = contact.effective_mass(system.masses[:, :-1], system.masses[:, 1:])
    return float(np.min(contact.contact_duration(system.k, m_eff, velocity)) / steps_per_contact)


def with_eps(chain: RandomChain, eps: float, dist: str | None = None, prop: str | None = None) -> RandomChain:
    """A copy of ``chain`` with another eps (and optionally distribution, property)."""
    return replace(chain, eps=eps, dist=dist or chain.dist, prop=prop or chain.prop)
