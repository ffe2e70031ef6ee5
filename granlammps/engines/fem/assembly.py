"""Global sparse matrices (COO -> CSR, assembled once) and fixed dofs removed by condensation.

Fixed dofs carry prescribed displacements (zero for the clamped ends of
SPEC.md §6); the free system is ``K_ff u_f = f_f - K_fc u_c``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from granlammps.engines.fem import q4, qm6
from granlammps.errors import require

#: element name -> its vectorised ``element_stiffness(mesh, E, nu, thickness)`` -> (n_el, 8, 8) [N/m]
ELEMENTS = {"q4": q4.element_stiffness, "qm6": qm6.element_stiffness}


def element_stiffness_function(element: str):
    """The element-stiffness function of ``element``: "q4" (bilinear, 2 x 2 Gauss: locks in shear) or
    "qm6" (Wilson-Taylor incompatible modes, condensed); both take ``(mesh, E, nu, thickness)``."""
    require(isinstance(element, str) and element in ELEMENTS, "element",
            " or ".join(repr(k) for k in ELEMENTS), element)
    return ELEMENTS[element]


def element_dofs(mesh) -> np.ndarray:
    """Global dofs of every element, (n_el, 8), in the element order (u0x, u0y, ..., u3y)."""
    return (2 * mesh.elements[..., None] + np.arange(2)).reshape(-1, 8)


def assemble(mesh, element_matrices: np.ndarray) -> sp.csr_matrix:
    """Sum the element matrices (n_el, 8, 8) into the global (n_dofs, n_dofs) CSR matrix (same units)."""
    require(element_matrices.shape == (mesh.n_elements, 8, 8), "element_matrices",
            f"shape {(mesh.n_elements, 8, 8)}", element_matrices.shape)
    d = element_dofs(mesh)
    rows = np.broadcast_to(d[:, :, None], element_matrices.shape).ravel()
    cols = np.broadcast_to(d[:, None, :], element_matrices.shape).ravel()
    coo = sp.coo_matrix((element_matrices.ravel(), (rows, cols)), shape=(mesh.n_dofs, mesh.n_dofs))
    return coo.tocsr()   # duplicates summed once here


@dataclass(frozen=True, eq=False)
class Condensation:
    """Index arrays splitting ``n_dofs`` into ``free`` and ``fixed`` dofs (both sorted)."""

    n_dofs: int
    free: np.ndarray
    fixed: np.ndarray

    def matrix(self, a: sp.spmatrix) -> sp.csr_matrix:
        """The free-free block ``A_ff`` of a global matrix."""
        a = sp.csr_matrix(a)
        return a[self.free][:, self.free].tocsr()

    def coupling(self, a: sp.spmatrix) -> sp.csr_matrix:
        """The free-fixed block ``A_fc`` of a global matrix."""
        a = sp.csr_matrix(a)
        return a[self.free][:, self.fixed].tocsr()

    def vector(self, v: np.ndarray) -> np.ndarray:
        """The free entries of a global vector (n_dofs, ...)."""
        return np.asarray(v)[self.free]

    def expand(self, v_free: np.ndarray, fixed_values=0.0) -> np.ndarray:
        """A global vector (n_dofs, ...) with ``v_free`` on the free dofs and ``fixed_values`` on the fixed."""
        v_free = np.asarray(v_free)
        out = np.zeros((self.n_dofs,) + v_free.shape[1:], dtype=v_free.dtype)
        out[self.free] = v_free
        out[self.fixed] = fixed_values
        return out


def condensation(n_dofs: int, fixed) -> Condensation:
    """Split ``n_dofs`` dofs into free and ``fixed`` (any order, duplicates ignored)."""
    fixed = np.unique(np.asarray(fixed, dtype=np.int64))
    require(fixed.size == 0 or (fixed[0] >= 0 and fixed[-1] < n_dofs), "fixed",
            f"dof numbers in [0, {n_dofs})", fixed.tolist()[:5])
    free = np.setdiff1d(np.arange(n_dofs), fixed)
    require(free.size > 0, "fixed", "leaving at least one free dof", fixed.size)
    for a in (free, fixed):
        a.flags.writeable = False
    return Condensation(int(n_dofs), free, fixed)
