"""Force maps read back from a LAMMPS-format dump (``forces.dump`` of a ForceSnapshot run) with MDAnalysis.

The dump's columns are ``id type x y z fm`` (SI: positions [m], total compressive
force (3.3) fm [N]); MDAnalysis sorts atoms by id, so frame rows follow the
packing's sphere order.  Units are left as written (``convert_units=False``).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np


def read_force_dump(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(steps (T,), fm (T, N) [N]) of every frame of the dump at ``path``."""
    import MDAnalysis as mda

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(str(path), topology_format="LAMMPSDUMP", format="LAMMPSDUMP",
                         additional_columns=["fm"], convert_units=False)
        steps, fm = [], []
        for ts in u.trajectory:  # MDAnalysis warns that the dump has no dt: time is not used here
            steps.append(ts.data["step"])
            fm.append(np.array(ts.data["fm"], dtype=float))
    return np.array(steps, dtype=np.int64), np.array(fm)
