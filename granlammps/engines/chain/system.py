"""The chain engine's arrays (:class:`ChainSystem`) and the adapters that build them from scenes.

A batch of B chains of N beads (arrays B x N), SI units.  Displacements u [m]
are measured from the reference state; the overlap of contact c (beads c,
c+1) is delta_c = u_c - u_{c+1} + delta0_c (precompression > 0, gap < 0).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from granlammps.errors import ScenarioError, require
from granlammps.observe.observers import ContactForce, LayerContactForce, LayerVelocity, ParticleVelocity
from granlammps.scene.batch import Batch
from granlammps.scene.chain import ChainScene
from granlammps.scene.packing import PackingScene


@dataclass
class ChainSystem:
    """Arrays of a batch of chains (SI units).

    masses:   (B, N) kg;   k: (B, N-1) N/m^1.5;   delta0: (B, N-1) m
    k2, delta0_2: (B, N-2) second-neighbour contacts, or None
    v0:       (B, N) initial velocities, m/s
    end_load: (B,) constant end load, N (0 unless precompressed)
    """

    masses: np.ndarray
    k: np.ndarray
    delta0: np.ndarray
    v0: np.ndarray
    k2: np.ndarray | None = None
    delta0_2: np.ndarray | None = None
    end_load: np.ndarray | None = None

    def __post_init__(self):
        self.masses = np.atleast_2d(np.asarray(self.masses, float))
        B, N = self.masses.shape
        require(N >= 2, "chain.n_beads", ">= 2", N)
        self.k = np.broadcast_to(np.asarray(self.k, float), (B, N - 1)).copy()
        self.delta0 = np.broadcast_to(np.asarray(self.delta0, float), (B, N - 1)).copy()
        self.v0 = np.broadcast_to(np.asarray(self.v0, float), (B, N)).copy()
        if self.k2 is not None:
            self.k2 = np.broadcast_to(np.asarray(self.k2, float), (B, N - 2)).copy()
            d2 = 0.0 if self.delta0_2 is None else self.delta0_2
            self.delta0_2 = np.broadcast_to(np.asarray(d2, float), (B, N - 2)).copy()
        load = 0.0 if self.end_load is None else self.end_load
        self.end_load = np.broadcast_to(np.asarray(load, float), (B,)).copy()
        require(np.all(self.masses > 0), "chain.masses", "> 0 kg")
        require(np.all(self.k > 0), "chain.stiffness", "> 0 N/m^1.5")

    @property
    def shape(self) -> tuple[int, int]:
        return self.masses.shape


@functools.singledispatch
def system_of(scene, count: int = 1, start: int | None = None) -> ChainSystem:
    """The chain engine's arrays for ``scene`` (realizations ``start`` .. ``start+count-1``)."""
    raise ScenarioError(f"scene: the chain engine cannot run a {type(scene).__name__}")


@system_of.register
def _(scene: ChainScene, count: int = 1, start: int | None = None) -> ChainSystem:
    """A chain scene's beads: one batch row per realization; precompression held by an end load."""
    b = scene.beads(count, start)
    k, k2 = scene.contact_stiffnesses(b)
    delta0 = np.broadcast_to(scene.precompression - scene.gaps, k.shape)
    v0 = np.zeros_like(b["masses"])
    v0[:, 0] = scene.impact_velocity
    return ChainSystem(masses=b["masses"], k=k, delta0=delta0, v0=v0, end_load=k[:, 0] * scene.precompression**1.5,
                       k2=k2, delta0_2=None if k2 is None else 0.0)


@system_of.register
def _(batch: Batch, count: int = 1, start: int | None = None) -> ChainSystem:
    """The members of a batch, one row each (their own beads, stiffnesses and impacts)."""
    require(count == 1, "batch", "run as one batch (its members are given, not drawn)", count)
    parts = [system_of(s) for s in batch.scenes]
    has2 = [p.k2 is not None for p in parts]
    require(all(has2) or not any(has2), "batch.scenes", "all with or all without second-neighbour contacts")

    def cat(name):
        return None if getattr(parts[0], name) is None else np.concatenate([getattr(p, name) for p in parts])

    return ChainSystem(masses=cat("masses"), k=cat("k"), delta0=cat("delta0"), v0=cat("v0"), k2=cat("k2"),
                       delta0_2=cat("delta0_2"), end_load=cat("end_load"))


@system_of.register
def _(scene: PackingScene, count: int = 1, start: int | None = None) -> ChainSystem:
    """The 1D equivalent chain of a laterally periodic packing under normal planar impact
    (granlammps.build.equivalents): layer l is bead l."""
    from granlammps.build.equivalents import equivalent_chain

    require(scene.impact.kind == "planar" and scene.impact.theta_deg == 90.0, "impact",
            "a normal planar impact (theta_deg = 90) for the 1D equivalent chain; use --engine lammps",
            scene.impact.kind)
    require(scene.randomness.eps == 0.0, "randomness.eps", "0 for the 1D equivalent chain (layers move alike only "
            "when ordered); use --engine lammps", scene.randomness.eps)
    require(count == 1, "ensemble", "a single realization for the 1D equivalent chain (it is not random)", count)
    eq = equivalent_chain(scene)
    k2 = None if eq.k_nonlocal is None else eq.k_nonlocal[None]
    return ChainSystem(masses=eq.masses[None], k=eq.k_local[None], delta0=0.0, v0=eq.v0[None], k2=k2)


@functools.singledispatch
def observers_of(scene) -> tuple:
    """The observers the chain engine records for ``scene`` (a packing's layers become beads)."""
    return tuple(scene.observers)


@observers_of.register
def _(scene: PackingScene) -> tuple:
    out = []
    for o in scene.observers:
        if isinstance(o, LayerVelocity):
            o = ParticleVelocity(o.trigger, particles=o.layers)
        elif isinstance(o, LayerContactForce):
            o = ContactForce(o.trigger, contacts=o.layers)
        out.append(o)
    return tuple(out)
