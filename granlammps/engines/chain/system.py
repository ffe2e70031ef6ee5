"""The chain engine's arrays (:class:`ChainSystem`) and the adapters that build them from scenes.

A batch of B chains of N beads (arrays B x N), SI units.  Displacements u [m]
are measured from the reference state; the overlap of contact c (beads c,
c+1) is delta_c = u_c - u_{c+1} + delta0_c (precompression > 0, gap < 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granlammps.errors import require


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
