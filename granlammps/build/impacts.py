"""Initial velocities (m/s) of an impact, one (n, 3) array per packing.

Directions follow the packing's convention (see :mod:`granlammps.build.packings`):
"into the packing" is ``packing.propagation`` (-axis for 2D/3D packings,
+x for the chain).
"""

from __future__ import annotations

import math

import numpy as np

from granlammps.errors import require
from granlammps.build.packings import Packing, central_intruder


def _speed(value) -> float:
    ok = isinstance(value, (int, float, np.number)) and math.isfinite(value) and value >= 0
    require(ok, "speed", "a finite number >= 0 (m/s)", value)
    return float(value)


def single_bead(packing: Packing, index: int = 0, speed: float = 1.0) -> np.ndarray:
    """Sphere ``index`` moves at ``speed`` (m/s) along the propagation direction; all others rest."""
    ok = isinstance(index, (int, np.integer)) and not isinstance(index, bool) and 0 <= index < packing.n
    require(ok, "index", f"an integer in [0, {packing.n - 1}]", index)
    v = np.zeros((packing.n, 3))
    v[index] = _speed(speed) * packing.propagation
    return v


def shear_axis(packing: Packing) -> int:
    """Tangential direction of a planar impact: x, or y when the propagation axis is x."""
    return 1 if packing.axis == 0 else 0


def planar(packing: Packing, speed: float, theta_deg: float = 90.0) -> np.ndarray:
    """Every sphere of layer 0 moves at ``speed`` (m/s) at angle ``theta_deg`` to the layer.

    theta = 90: normal impact, into the packing (``packing.propagation``);
    theta = 0: pure shear along +x (+y for a chain).  Components at 0 and 90
    degrees are exactly zero.
    """
    ok = isinstance(theta_deg, (int, float, np.number)) and 0 <= theta_deg <= 90
    require(ok, "theta_deg", "in [0, 90] degrees", theta_deg)
    speed = _speed(speed)
    normal = math.sin(math.radians(theta_deg))
    tangential = math.sin(math.radians(90.0 - theta_deg))
    u = normal * packing.propagation + 0.0  # + 0.0 turns -0.0 into 0.0
    u[shear_axis(packing)] += tangential
    v = np.zeros((packing.n, 3))
    v[packing.layers == 0] = speed * u
    return v


def point(packing: Packing, speed: float = math.sqrt(2.0)) -> np.ndarray:
    """The four big spheres around the central intruder move at ``speed`` (m/s) along the diagonals.

    Velocities point away from the central intruder, one per quadrant
    (our reading of SPEC.md §3): total momentum is zero for equal masses and
    the energy is 4 * (1/2) m speed^2.
    """
    speed = _speed(speed)
    k, bigs = central_intruder(packing)
    d = packing.positions[bigs, :2] - packing.positions[k, :2]
    v = np.zeros((packing.n, 3))
    v[bigs, :2] = np.sign(d) * (speed / math.sqrt(2.0))
    return v
