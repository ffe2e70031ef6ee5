"""The time-step rule's view of a :class:`ChainSystem` (for hand-made batches that no scene describes)."""
from __future__ import annotations

import numpy as np

from granlammps.engines.chain.system import ChainSystem
from granlammps.physics.timestep import ContactTable


def contact_table(system: ChainSystem) -> ContactTable:
    """Nearest (and second-neighbour) contacts, reference overlaps [m] and impact energy [J] of ``system``,
    as :meth:`granlammps.scene.chain.ChainScene.contact_table` gives them for a scene."""
    m = system.masses
    N = m.shape[1]
    i = np.arange(N - 1)
    pairs = [(i, i + 1, system.k, system.delta0)]
    if system.k2 is not None:
        j = np.arange(N - 2)
        pairs.append((j, j + 2, system.k2, system.delta0_2))
    # a chain at rest has no impact time scale: count it as struck at 1 um/s (as scenes do)
    energy = np.maximum(0.5 * np.sum(m * system.v0**2, axis=1), 0.5 * np.max(m, axis=1) * 1e-12)
    return ContactTable(masses=m, pairs=tuple(pairs), energy=energy)
