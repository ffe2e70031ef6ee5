"""Conservation checks of a run: the one energy-drift and momentum-drift measure."""
from __future__ import annotations

import numpy as np


def energy_drift(res, member: int = 0) -> float:
    """max_t |E(t) - E(0)| / E(0) of member ``member``, E = ke + pe [J] (an Energy observer's arrays)."""
    e = res["ke"][member] + res["pe"][member]
    return float(np.max(np.abs(e - e[0])) / e[0])


def momentum_drift(res, member: int = 0) -> float:
    """max_t |P(t) - P(0)| / |P(0)| of member ``member`` (scalar chain momentum or LAMMPS' vector)."""
    p = np.asarray(res["momentum"][member], float)
    p = p.reshape(p.shape[0], -1)
    return float(np.linalg.norm(p - p[0], axis=1).max() / np.linalg.norm(p[0]))


def drifts(res, member: int = 0) -> tuple[float, float]:
    """(energy drift, momentum drift) of a run with Energy and Momentum observers."""
    return energy_drift(res, member), momentum_drift(res, member)
