"""The chain engine's arrays (:class:`ChainSystem`) and the adapters that build them from scenes.

A batch of B chains of N beads (arrays B x N), SI units.  Displacements u [m]
are measured from the reference state; the overlap of contact c (beads c,
c+1) is delta_c = u_c - u_{c+1} + delta0_c (precompression > 0, gap < 0).

Two contact laws (``LAWS``): "hertz", the force k <delta>^{3/2}; "exact", the
exact-geometry law of a packing's layer chain under normal planar impact (issue 15,
:mod:`granlammps.engines.chain.geometry`): a contact of lateral offset ell, axial
spacing h and contact distance D has overlap delta = D - sqrt(ell^2 + (h - du)^2),
du = u_c - u_{c+1}, and axial force k <delta>^{3/2} (h - du) / sqrt(ell^2 + (h - du)^2),
k the layer pair's summed Hertz constant.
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

#: the chain engine's contact laws
LAWS = ("hertz", "exact")


@dataclass
class ChainSystem:
    """Arrays of a batch of chains (SI units).

    masses:   (B, N) kg;   k: (B, N-1) N/m^1.5;   delta0: (B, N-1) m
    k2, delta0_2: (B, N-2) second-neighbour contacts, or None
    v0:       (B, N) initial velocities, m/s
    end_load: (B,) constant end load, N (0 unless precompressed)
    ell, h, D: (B, N-1) m, the exact-geometry law's lateral offsets, axial spacings and contact
        distances of the contacts (c, c+1), or None (Hertz law); ell2, h2, D2: (B, N-2) those of
        (c, c+2) (with k2).  With them k (k2) are the layer pairs' summed Hertz constants, the
        reference state is just touching (delta0 = 0, no end load) and rows without a contact
        have k = 0, D = 0 and h > 0.
    """

    masses: np.ndarray
    k: np.ndarray
    delta0: np.ndarray
    v0: np.ndarray
    k2: np.ndarray | None = None
    delta0_2: np.ndarray | None = None
    end_load: np.ndarray | None = None
    ell: np.ndarray | None = None
    h: np.ndarray | None = None
    D: np.ndarray | None = None
    ell2: np.ndarray | None = None
    h2: np.ndarray | None = None
    D2: np.ndarray | None = None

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
        if self.ell is not None:
            self._exact_arrays(B, N)

    def _exact_arrays(self, B: int, N: int) -> None:
        """Broadcast and check the exact-geometry law's arrays."""
        names = ("ell", "h", "D") + (("ell2", "h2", "D2") if self.k2 is not None else ())
        for name in names:
            require(getattr(self, name) is not None, f"chain.{name}", "given with the other exact-law arrays")
            size = N - 1 if name in ("ell", "h", "D") else N - 2
            setattr(self, name, np.broadcast_to(np.asarray(getattr(self, name), float), (B, size)).copy())
        for name in names[1::3]:
            require(np.all(getattr(self, name) > 0), f"chain.{name}", "> 0 m (layers ordered along the axis)")
        require(not np.any(self.delta0) and not np.any(self.end_load), "chain.delta0",
                "0 for the exact-geometry law (reference state: just touching, no end load)")
        require(self.k2 is None or not np.any(self.delta0_2), "chain.delta0_2", "0 for the exact-geometry law")

    @property
    def shape(self) -> tuple[int, int]:
        return self.masses.shape

    @property
    def law(self) -> str:
        """The contact law: "exact" if the exact-geometry arrays are given, else "hertz"."""
        return "hertz" if self.ell is None else "exact"

    def law_arrays(self) -> tuple:
        """(exact, G) as the compiled loops take them (kernels_base): True and G (B, 6, N-1) [m], rows ell, h,
        D, ell2, h2, D2 (the second-neighbour rows padded with 0, 1, 0 to N-1, or all so without (c, c+2)),
        or None (Hertz law; None, not False, so that numba compiles the Hertz kernels without the exact
        branch) and a (B, 6, 1) dummy."""
        B, N = self.shape
        if self.ell is None:
            return None, np.zeros((B, 6, 1))
        G = np.zeros((B, 6, N - 1))
        G[:, 0], G[:, 1], G[:, 2], G[:, 4] = self.ell, self.h, self.D, 1.0
        if self.k2 is not None:
            G[:, 3, :N - 2], G[:, 4, :N - 2], G[:, 5, :N - 2] = self.ell2, self.h2, self.D2
        return True, G

    def row(self, b: int) -> "ChainSystem":
        """Chain ``b`` alone, as a batch of one (same arrays, same law)."""
        def pick(x):
            return None if x is None else x[b:b + 1]

        fields = ("k2", "delta0_2", "ell", "h", "D", "ell2", "h2", "D2")
        return ChainSystem(masses=self.masses[b:b + 1], k=self.k[b:b + 1], delta0=self.delta0[b:b + 1],
                           v0=self.v0[b:b + 1], end_load=self.end_load[b:b + 1], **{f: pick(getattr(self, f)) for f in fields})

    def params(self, b: int) -> tuple:
        """``P`` of chain ``b`` (:mod:`granlammps.engines.chain.kernels_base`) for the shared compiled functions."""
        B = self.shape[0]
        flat = np.zeros((B, 1))
        k2, d02 = (self.k2, self.delta0_2) if self.k2 is not None else (flat, flat)
        exact, G = self.law_arrays()
        return (self.k[b], self.delta0[b], self.k2 is not None, k2[b], d02[b], float(self.end_load[b]),
                1.0 / self.masses[b], exact, G[b])


@functools.singledispatch
def system_of(scene, count: int = 1, start: int | None = None, law: str = "hertz") -> ChainSystem:
    """The chain engine's arrays for ``scene`` (realizations ``start`` .. ``start+count-1``) under contact
    law ``law`` (``LAWS``; "exact" needs a packing's contact geometry)."""
    raise ScenarioError(f"scene: the chain engine cannot run a {type(scene).__name__}")


@system_of.register
def _(scene: ChainScene, count: int = 1, start: int | None = None, law: str = "hertz") -> ChainSystem:
    """A chain scene's beads: one batch row per realization; precompression held by an end load."""
    _hertz_only(law, "ChainScene")
    b = scene.beads(count, start)
    k, k2 = scene.contact_stiffnesses(b)
    delta0 = np.broadcast_to(scene.precompression - scene.gaps, k.shape)
    v0 = np.zeros_like(b["masses"])
    v0[:, 0] = scene.impact_velocity
    return ChainSystem(masses=b["masses"], k=k, delta0=delta0, v0=v0, end_load=k[:, 0] * scene.precompression**1.5,
                       k2=k2, delta0_2=None if k2 is None else 0.0)


@system_of.register
def _(batch: Batch, count: int = 1, start: int | None = None, law: str = "hertz") -> ChainSystem:
    """The members of a batch, one row each (their own beads, stiffnesses and impacts)."""
    _hertz_only(law, "Batch")
    require(count == 1, "batch", "run as one batch (its members are given, not drawn)", count)
    parts = [system_of(s) for s in batch.scenes]
    has2 = [p.k2 is not None for p in parts]
    require(all(has2) or not any(has2), "batch.scenes", "all with or all without second-neighbour contacts")

    def cat(name):
        return None if getattr(parts[0], name) is None else np.concatenate([getattr(p, name) for p in parts])

    return ChainSystem(masses=cat("masses"), k=cat("k"), delta0=cat("delta0"), v0=cat("v0"), k2=cat("k2"),
                       delta0_2=cat("delta0_2"), end_load=cat("end_load"))


@system_of.register
def _(scene: PackingScene, count: int = 1, start: int | None = None, law: str = "hertz") -> ChainSystem:
    """The 1D equivalent chain of a laterally periodic packing under normal planar impact: layer l is bead l.
    law "hertz": the small-displacement chain (4.3) (granlammps.build.equivalents); "exact": the
    exact-geometry chain (granlammps.build.exact_equivalents)."""
    from granlammps.build.equivalents import equivalent_chain

    require(law in LAWS, "law", f"one of {LAWS}", law)
    require(scene.impact.kind == "planar" and scene.impact.theta_deg == 90.0, "impact",
            "a normal planar impact (theta_deg = 90) for the 1D equivalent chain; use --engine lammps",
            scene.impact.kind)
    require(scene.randomness.eps == 0.0, "randomness.eps", "0 for the 1D equivalent chain (layers move alike only "
            "when ordered); use --engine lammps", scene.randomness.eps)
    require(count == 1, "ensemble", "a single realization for the 1D equivalent chain (it is not random)", count)
    if law == "exact":
        return _exact_system(scene)
    eq = equivalent_chain(scene)
    k2 = None if eq.k_nonlocal is None else eq.k_nonlocal[None]
    return ChainSystem(masses=eq.masses[None], k=eq.k_local[None], delta0=0.0, v0=eq.v0[None], k2=k2)


def _hertz_only(law: str, what: str) -> None:
    require(law in LAWS, "law", f"one of {LAWS}", law)
    require(law == "hertz", "law", f"hertz for a {what} (the exact-geometry law needs a packing's contact "
            "geometry: run a PackingScene)", law)


def _exact_system(scene: PackingScene) -> ChainSystem:
    """The exact-geometry layer chain of ``scene`` (granlammps.build.exact_equivalents) as one batch row.

    The contact distance is taken as sqrt(ell^2 + h^2) of the generated geometry (R_i + R_j to ~1e-15
    relative), computed as the kernels compute r at du = 0, so that the reference state is touching
    exactly in floating point: with R_i + R_j the overlaps at rest are +-1e-17 m of round-off, the
    positive ones a (negligible) force at rest and a contact whose closing the event refinement never
    sees (it starts "closed")."""
    from granlammps.build.exact_equivalents import exact_equivalent

    eq = exact_equivalent(scene)
    loc, sec = eq.local, eq.nonlocal_

    def touching(links):
        return np.where(links.count > 0, np.sqrt(links.ell * links.ell + links.h * links.h), 0.0)[None]

    second = {} if sec is None else dict(k2=sec.n_k[None], delta0_2=0.0, ell2=sec.ell[None], h2=sec.h[None],
                                         D2=touching(sec))
    return ChainSystem(masses=eq.masses[None], k=loc.n_k[None], delta0=0.0, v0=eq.v0[None], ell=loc.ell[None],
                       h=loc.h[None], D=touching(loc), **second)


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
