"""Natural frequencies of the lumped-mass beam and the static solve ``K u = f``, on the free dofs."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granlammps.errors import require


def natural_frequencies(stiffness: sp.spmatrix, mass: np.ndarray, count: int = 3,
                        return_modes: bool = False):
    """The ``count`` lowest natural frequencies [Hz] of ``K x = omega^2 M x`` with ``M = diag(mass)``.

    ``stiffness`` [N/m] and ``mass`` [kg] are the free-dof (condensed) system, which must be
    positive definite.  Shift-invert Lanczos about 0 (scipy ``eigsh``, ``sigma=0``).  With
    ``return_modes`` also the mass-normalised mode shapes (n_free, count).
    """
    mass = np.asarray(mass, dtype=float)
    n = stiffness.shape[0]
    require(stiffness.shape == (n, n) and mass.shape == (n,), "mass", f"a vector of {n} free-dof masses",
            mass.shape)
    require(bool(np.all(mass > 0)), "mass", "positive on every free dof [kg]", float(mass.min()))
    require(1 <= count < n - 1, "count", f"an integer in [1, {n - 2}]", count)
    # a fixed start vector (ARPACK's default is random): the same modes to the last bit on every run
    v0 = np.random.default_rng(0).random(n)
    lam, vec = spla.eigsh(sp.csc_matrix(stiffness), k=count, M=sp.diags(mass).tocsc(), sigma=0.0,
                          which="LM", v0=v0)
    order = np.argsort(lam)
    freqs = np.sqrt(np.clip(lam[order], 0.0, None)) / (2.0 * np.pi)
    return (freqs, vec[:, order]) if return_modes else freqs


def static_solve(stiffness: sp.spmatrix, force: np.ndarray) -> np.ndarray:
    """Displacements u [m] of the free dofs from ``K u = f`` (K [N/m], f [N]) by sparse LU."""
    return spla.splu(sp.csc_matrix(stiffness)).solve(np.asarray(force, dtype=float))
