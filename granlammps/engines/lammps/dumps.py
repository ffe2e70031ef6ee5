"""Reading LAMMPS dump files back through MDAnalysis.

MDAnalysis sorts atoms by id and stores positions and velocities as float32;
displacements are therefore taken from the ``compute displace/atom`` columns
(read as float64 additional columns), not from differences of float32
positions of a metre-sized box.  Units are left as written (SI): no unit
conversion is applied.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from granlammps.engines.lammps.deck import DISPLACEMENT
from granlammps.engines.lammps.particles import Particles


def read_histories(path: Path, p: Particles, dt: float) -> dict:
    """``u_history`` [m] and ``v_history`` [m/s] along the propagation axis, (1, T, N)."""
    import MDAnalysis as mda

    col = f"c_{DISPLACEMENT}[{p.axis + 1}]"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(
            str(path), topology_format="LAMMPSDUMP", format="LAMMPSDUMP",
            additional_columns=[col], convert_units=False, dt=dt,
        )
    disp, vel = [], []
    for ts in u.trajectory:
        disp.append(np.array(ts.data[col], dtype=float))
        vel.append(ts.velocities[:, p.axis].astype(float))
    return {"u_history": np.array(disp)[None], "v_history": np.array(vel)[None]}
