"""The nonlocal dimer chain (5.4) of chapter 5 (SPEC.md §5), non-dimensional.

Bead 0 is the struck heavy bead; even beads are heavy (mass 1), odd beads light
(mass eps = m2/m1).  Every bead touches its neighbours through contacts of
stiffness alpha = 2^(-1/4) K2/K1 (the 45-degree big-intruder contacts), and each
heavy bead touches the next heavy bead (i, i+2) with stiffness 1 (the vertical
big-big contacts); light beads never touch each other.  Units: displacement in
R1, time tau = t / (m1 / (K1 sqrt R1))^(1/2), masses in m1, forces in K1 R1^(3/2)
(a heavy-heavy contact force is (u_i - u_{i+2})^(3/2) in these units).
"""
from __future__ import annotations

import numpy as np

from granlammps.errors import integer, real, require
from granlammps.scene.chain import ChainScene, bead_count

#: the thesis' scan: 520 beads, first-bead velocity 5.63e-4 (non-dimensional), alpha of the all-steel crystal
N_BEADS = 520
V0 = 5.63e-4
ALPHA_STEEL = 0.6436
#: heavy-heavy contacts (i, i+2) whose force amplitude the scan compares (100-102 and 500-502)
MONITOR = (100, 500)


def dimer_scene(eps: float, alpha: float = ALPHA_STEEL, n: int = N_BEADS, v0: float = V0,
                duration: float = 1.0, dt: float | None = None, observers=(), name: str | None = None) -> ChainScene:
    """The chain (5.4) of ``n`` beads with mass ratio ``eps`` and stiffness ratio ``alpha``, bead 0 struck at
    ``v0``, run for ``duration`` (non-dimensional time; dt from the dt rule unless given)."""
    real(eps, "dimer.eps", "in (0, 1] (light over heavy mass)", low=0.0, low_open=True, high=1.0)
    real(alpha, "dimer.alpha", "a finite number > 0", low=0.0, low_open=True)
    n = bead_count(n, "dimer.n_beads", 4)
    real(v0, "dimer.v0", "a finite number > 0 (non-dimensional impact velocity)", low=0.0, low_open=True)
    beads = np.arange(n)
    heavy = beads % 2 == 0
    scene = ChainScene(radii=np.ones(n), masses=np.where(heavy, 1.0, float(eps)), E=np.ones(n), nu=np.zeros(n),
                       impact_velocity=float(v0), dt=1.0, steps=1, observers=tuple(observers),
                       stiffness=np.full(n - 1, float(alpha)), stiffness2=np.where(heavy[:-2], 1.0, 0.0),
                       name=name or f"dimer-eps{eps:g}-alpha{alpha:g}")
    return scene.with_duration(duration, dt)


def heavy_contacts(first: int, count: int = 1) -> tuple[int, ...]:
    """Indices of ``count`` heavy-heavy contacts (i, i+2) from heavy bead ``first`` on (second-neighbour index i)."""
    first = integer(first, "dimer.contact", 0, allowed="an even (heavy) bead index >= 0")
    require(first % 2 == 0, "dimer.contact", "an even (heavy) bead index >= 0", first)
    integer(count, "dimer.count", 1)
    return tuple(range(first, first + 2 * count, 2))
