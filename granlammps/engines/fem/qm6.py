"""Wilson-Taylor incompatible-modes quadrilateral (QM6, "Q6"): plane-stress stiffness without shear locking.

The bilinear displacement field of Q4 is enriched, inside each element, with the
two bubble modes ``P1 = 1 - xi^2`` and ``P2 = 1 - eta^2`` per direction (four
internal amplitudes ``(a1x, a1y, a2x, a2y)`` [m]).  They let an element bend
without the parasitic shear strain that makes Q4 stiff in bending (SPEC.md §6);
they are condensed statically element by element, so the element has the same
eight nodal dofs, dof order and assembly as :mod:`granlammps.engines.fem.q4`:
``K = K_uu - K_ua K_aa^{-1} K_au``.

Taylor's modification (Taylor, Beresford & Wilson 1976): the bubble gradients
use the Jacobian ``J0`` at the element centre and the weight ``det J0 / det J``,
so that ``sum_g G_g det J_g = 0`` and the element passes the patch test on
distorted meshes too (on the rectangles of :func:`granlammps.engines.fem.mesh.rectangle`
Wilson's and Taylor's versions coincide).  2 x 2 Gauss integration throughout.
The bubbles carry no mass: use :func:`granlammps.engines.fem.q4.lumped_mass`.
"""
from __future__ import annotations

import numpy as np

from granlammps.engines.fem.q4 import _geometry, check_material, plane_stress, shape_functions, \
    strain_displacement, GAUSS

#: number of condensed internal dofs per element (two bubble modes x two directions)
N_INTERNAL = 4


def _centre_jacobian(coords: np.ndarray):
    """Jacobian dx_i/dxi_j at the element centre (e, 2, 2) [m] and its determinant (e,) [m^2]."""
    _, dn0 = shape_functions(np.zeros((1, 2)))
    jac0 = np.einsum("eai,aj->eij", coords, dn0[0])
    return jac0, np.linalg.det(jac0)


def bubble_gradients(coords: np.ndarray, det: np.ndarray) -> np.ndarray:
    """Taylor-modified physical gradients of the bubbles ``1 - xi^2``, ``1 - eta^2`` at the 2 x 2 Gauss
    points, (e, g, 2, 2) [1/m]: ``(det J0 / det J_g) dP/dxi J0^{-1}``, for element corners ``coords``
    (e, 4, 2) [m] and Gauss-point Jacobian determinants ``det`` (e, g) [m^2]."""
    jac0, det0 = _centre_jacobian(coords)
    xi, eta = GAUSS[:, 0], GAUSS[:, 1]
    dp = np.zeros((GAUSS.shape[0], 2, 2))            # (g, mode, d/dxi_j)
    dp[:, 0, 0] = -2.0 * xi
    dp[:, 1, 1] = -2.0 * eta
    dpdx = np.einsum("gmj,eji->egmi", dp, np.linalg.inv(jac0))
    return dpdx * (det0[:, None] / det)[..., None, None]


def bubble_strain(dpdx: np.ndarray) -> np.ndarray:
    """Strain-amplitude matrices G (e, g, 3, 4) [1/m] of the internal dofs (a1x, a1y, a2x, a2y)."""
    g = np.zeros(dpdx.shape[:2] + (3, 2 * dpdx.shape[2]))
    g[..., 0, 0::2] = dpdx[..., 0]
    g[..., 1, 1::2] = dpdx[..., 1]
    g[..., 2, 0::2] = dpdx[..., 1]
    g[..., 2, 1::2] = dpdx[..., 0]
    return g


def element_blocks(mesh, E: float, nu: float, thickness: float):
    """Uncondensed blocks of every element [N/m]: ``K_uu`` (e, 8, 8) (the Q4 stiffness), ``K_ua`` (e, 8, 4)
    and ``K_aa`` (e, 4, 4), each ``t sum_g X^T D Y det J`` (2 x 2 Gauss), plane stress."""
    check_material(E, nu, thickness)
    coords = mesh.nodes[mesh.elements]
    dndx, det = _geometry(coords)
    b = strain_displacement(dndx)
    g = bubble_strain(bubble_gradients(coords, det))
    d = plane_stress(E, nu)

    def block(x, y):
        return thickness * np.einsum("egki,kl,eglj,eg->eij", x, d, y, det)

    return block(b, b), block(b, g), block(g, g)


def element_stiffness(mesh, E: float, nu: float, thickness: float) -> np.ndarray:
    """Plane-stress QM6 stiffness of every element, (n_el, 8, 8) [N/m], bubbles condensed statically.

    Same signature, dof order and units as :func:`granlammps.engines.fem.q4.element_stiffness`
    (``E`` [Pa], Poisson ratio ``nu``, ``thickness`` [m]); symmetric to round-off (symmetrised).
    """
    kuu, kua, kaa = element_blocks(mesh, E, nu, thickness)
    k = kuu - np.einsum("eia,eaj->eij", kua, np.linalg.solve(kaa, kua.transpose(0, 2, 1)))
    return 0.5 * (k + k.transpose(0, 2, 1))


def internal_displacements(mesh, E: float, nu: float, thickness: float, u: np.ndarray) -> np.ndarray:
    """Bubble amplitudes (n_el, 4) [m], (a1x, a1y, a2x, a2y) per element, recovered from the global nodal
    displacements ``u`` (n_dofs,) [m]: ``a = -K_aa^{-1} K_au u_e`` (zero for any constant-strain field)."""
    kuu, kua, kaa = element_blocks(mesh, E, nu, thickness)
    u_e = np.asarray(u, dtype=float)[(2 * mesh.elements[..., None] + np.arange(2)).reshape(-1, 8)]
    return -np.linalg.solve(kaa, np.einsum("eia,ei->ea", kua, u_e)[..., None])[..., 0]
