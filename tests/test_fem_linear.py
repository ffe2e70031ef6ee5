"""The linear core of the beam FEM (SPEC.md §6): Q4 plane stress vs scikit-fem, beam theory, rigid modes.

Measured values (in the comments) from /work/venv/bin/python on the 100 x 6 epoxy beam of SPEC.md §6.
"""
import numpy as np
import pytest
import scipy.sparse as sp

from granlammps.engines.fem import assembly, mesh, modes, q4
from granlammps.errors import ScenarioError

#: epoxy beam of SPEC.md §6: E [Pa], nu, rho [kg/m^3], thickness [m]
E, NU, RHO, T = 2.3e9, 0.37, 1200.0, 0.01
F_MAX = 0.01  # N, the point load of SPEC.md §6


def _system(m, fixed):
    """Global K [N/m], lumped mass [kg] and the condensation for ``fixed`` dofs."""
    k = assembly.assemble(m, q4.element_stiffness(m, E, NU, T))
    return k, q4.lumped_mass(m, RHO, T), assembly.condensation(m.n_dofs, fixed)


def _first_modes(m, fixed, count=1):
    k, mass, c = _system(m, fixed)
    return modes.natural_frequencies(c.matrix(k), c.vector(mass), count)


def _second_moment(height):
    return T * height**3 / 12.0  # m^4


def _euler_bernoulli_hz(beta_l, length, height):
    """Euler-Bernoulli natural frequency [Hz] for the root beta L of the end conditions."""
    return beta_l**2 / (2 * np.pi) * np.sqrt(E * _second_moment(height) / (RHO * height * T * length**4))


# ----------------------------------------------------------------------------- scikit-fem, same mesh

def _skfem_system(m):
    skfem = pytest.importorskip("skfem")
    from skfem.helpers import dot
    from skfem.models.elasticity import linear_elasticity

    sm = skfem.MeshQuad(m.nodes.T.copy(), m.elements.T.copy())
    basis = skfem.Basis(sm, skfem.ElementVector(skfem.ElementQuad1()))
    assert np.array_equal(basis.nodal_dofs, np.arange(m.n_dofs).reshape(-1, 2).T)  # dof = 2 node + c
    lam_plane_stress, mu = E * NU / (1 - NU**2), E / (2 * (1 + NU))

    @skfem.BilinearForm
    def mass(u, v, w):
        return RHO * T * dot(u, v)

    k = T * linear_elasticity(lam_plane_stress, mu).assemble(basis)
    lumped = np.asarray(mass.assemble(basis).sum(axis=1)).ravel()
    return skfem, k, lumped


@pytest.fixture(scope="module")
def beam():
    return mesh.rectangle(0.5, 0.01, 100, 6)


def test_matrices_match_scikit_fem(beam):
    _, k_ref, m_ref = _skfem_system(beam)
    k, m, _ = _system(beam, beam.clamped_ends())
    # measured 6.1e-15 (K) and 4.7e-15 (lumped M), relative to the largest entry
    assert abs(k - k_ref).max() / abs(k_ref).max() < 1e-13
    assert np.abs(m - m_ref).max() / m_ref.max() < 1e-13


def test_static_deflection_matches_scikit_fem(beam):
    skfem, k_ref, _ = _skfem_system(beam)
    k, _, c = _system(beam, beam.clamped_ends())
    f = np.zeros(beam.n_dofs)
    f[2 * beam.top_centre() + 1] = -F_MAX
    u = c.expand(modes.static_solve(c.matrix(k), c.vector(f)))
    u_ref = skfem.solve(*skfem.condense(k_ref, f, D=c.fixed))
    # measured 6.1e-10 (round-off amplified by cond(K)); the issue asks for 1e-8
    assert np.abs(u - u_ref).max() / np.abs(u_ref).max() < 1e-8
    # centre deflection -3.106e-6 m vs Euler-Bernoulli -F L^3/(192 E I) = -3.397e-6 m: Q4 is stiff
    eb = -F_MAX * 0.5**3 / (192 * E * _second_moment(0.01))
    assert 0.85 < u[2 * beam.top_centre() + 1] / eb < 1.0


@pytest.mark.filterwarnings("ignore:Casting complex values")  # skfem.solve casts the eigs vectors
def test_first_modes_match_scikit_fem(beam):
    skfem, k_ref, m_ref = _skfem_system(beam)
    k, m, c = _system(beam, beam.clamped_ends())
    ours = modes.natural_frequencies(c.matrix(k), c.vector(m), 5)
    lam, _ = skfem.solve(*skfem.condense(k_ref, sp.diags(m_ref).tocsr(), D=c.fixed),
                         solver=skfem.solver_eigen_scipy(k=5, sigma=0.0))   # ARPACK eigs, not our eigsh
    ref = np.sort(np.sqrt(np.real(lam))) / (2 * np.pi)
    # measured: 59.5166, 163.466, 318.915, 523.990, 777.092 Hz; max rel diff 2.9e-10 (issue: 1e-8)
    assert np.max(np.abs(ours - ref) / ref) < 1e-8


# ----------------------------------------------------------------------------- beam theory

def test_clamped_clamped_first_mode_above_euler_bernoulli_and_converging_along_x():
    eb = _euler_bernoulli_hz(4.7300, 0.5, 0.01)  # 56.923 Hz
    meshes = {s: mesh.rectangle(0.5, 0.01, *s) for s in [(20, 2), (20, 6), (100, 6), (200, 6)]}
    f = {s: _first_modes(m, m.clamped_ends())[0] for s, m in meshes.items()}
    # measured: 20x2 103.657, 20x6 103.172, 100x6 59.517, 200x6 57.595 Hz (shear locking, stiff in bending)
    assert f[(20, 2)] > f[(20, 6)] > f[(100, 6)] > f[(200, 6)] > eb
    assert abs(f[(100, 6)] / eb - 1.0456) < 0.005   # measured 4.56 % above
    assert abs(f[(200, 6)] / eb - 1.0118) < 0.003   # measured 1.18 % above


def _cantilever():
    m = mesh.rectangle(0.4, 0.05, 20, 10)   # SPEC.md §6 (b)
    return m, mesh.dofs(m.left_edge())


def test_cantilever_first_mode_near_euler_bernoulli():
    m, fixed = _cantilever()
    eb = _euler_bernoulli_hz(1.8751, 0.4, 0.05)   # 69.888 Hz
    f1 = _first_modes(m, fixed)[0]
    # measured 71.292 Hz, 2.0 % above (refined 320 x 40: 69.166 Hz, below EB as Timoshenko says)
    assert 1.0 < f1 / eb < 1.04


def test_cantilever_tip_deflection_vs_euler_bernoulli_and_timoshenko():
    """Timoshenko adds the shear term P L / (k G A), k = 5/6; justified by the refined 2D solution
    (320 x 40 elements: 0.9963 of Timoshenko, 1.0091 of Euler-Bernoulli)."""
    m, fixed = _cantilever()
    k, _, c = _system(m, fixed)
    p, length, height = -1.0, 0.4, 0.05
    tip = m.right_edge()
    w = np.ones(tip.size)
    w[[0, -1]] = 0.5                              # uniform shear traction on the tip, consistent nodal loads
    f = np.zeros(m.n_dofs)
    f[2 * tip + 1] = p * w / w.sum()
    u = c.expand(modes.static_solve(c.matrix(k), c.vector(f)))[2 * tip + 1].mean()
    eb = p * length**3 / (3 * E * _second_moment(height))
    timoshenko = eb + p * length / (5 / 6 * E / (2 * (1 + NU)) * height * T)
    # measured: u = -8.448e-5 m, 0.9488 of EB (-8.904e-5), 0.9367 of Timoshenko (-9.019e-5): Q4 locks
    assert abs(u / eb - 0.9488) < 0.005
    assert abs(u / timoshenko - 0.9367) < 0.005


# ----------------------------------------------------------------------------- element properties

def test_rigid_body_modes_and_element_semidefinite():
    m = mesh.rectangle(0.5, 0.01, 10, 2)
    ke = q4.element_stiffness(m, E, NU, T)
    assert np.abs(ke - ke.transpose(0, 2, 1)).max() < 1e-14 * np.abs(ke).max()  # measured 1.7e-16
    ev_e = np.linalg.eigvalsh(ke)
    assert ev_e.min() > -1e-12 * ev_e.max()                                     # measured -2.6e-16
    assert np.all(ev_e[:, 3] > 1e-6 * ev_e[:, -1])                              # exactly three zeros each
    ev = np.linalg.eigvalsh(assembly.assemble(m, ke).toarray())
    # measured: three |lambda| < 8e-17 lambda_max, the fourth 2.3e-6 lambda_max
    assert np.all(np.abs(ev[:3]) < 1e-12 * ev[-1]) and ev[3] > 1e-7 * ev[-1]
    # the null space: x and y translations and the rotation (-y, x)
    x, y = m.nodes[:, 0], m.nodes[:, 1]
    rigid = [np.ravel(np.column_stack(v)) for v in ([np.ones_like(x), 0 * x], [0 * x, np.ones_like(x)], [-y, x])]
    k = assembly.assemble(m, ke)
    for r in rigid:
        assert np.abs(k @ r).max() < 1e-10 * np.abs(k).max() * np.abs(r).max()


def test_lumped_mass_sums_to_beam_mass():
    m = mesh.rectangle(0.5, 0.01, 7, 3)
    mass = q4.lumped_mass(m, RHO, T)
    total = RHO * 0.5 * 0.01 * T
    assert np.all(mass > 0)
    assert mass[0::2].sum() == pytest.approx(total, rel=1e-13)   # each direction carries the full mass
    assert mass[1::2].sum() == pytest.approx(total, rel=1e-13)
    # row sums of the consistent mass on a uniform mesh: corner 1/4, edge 1/2, interior 1 element share
    share = total / (m.nx * m.ny) / 4
    assert mass[2 * m.node(0, 0)] == pytest.approx(share, rel=1e-12)
    assert mass[2 * m.node(1, 1)] == pytest.approx(4 * share, rel=1e-12)


def test_mesh_layout_and_node_sets():
    m = mesh.rectangle(0.5, 0.01, 4, 2)
    assert m.nodes.shape == (15, 2) and m.elements.shape == (8, 4) and m.n_dofs == 30
    x = m.nodes[m.elements]                                   # counter-clockwise: positive signed area
    area = 0.5 * np.sum(x[:, :, 0] * np.roll(x[:, :, 1], -1, 1) - np.roll(x[:, :, 0], -1, 1) * x[:, :, 1], 1)
    assert np.allclose(area, 0.5 * 0.01 / 8)
    assert np.allclose(m.nodes[m.left_edge(), 0], 0) and np.allclose(m.nodes[m.right_edge(), 0], 0.5)
    assert np.allclose(m.nodes[m.top_edge(), 1], 0.01) and np.allclose(m.nodes[m.bottom_edge(), 1], 0)
    assert np.allclose(m.nodes[m.top_centre()], [0.25, 0.01])
    assert list(mesh.dofs([0, 3])) == [0, 1, 6, 7] and list(mesh.dofs([0, 3], 1)) == [1, 7]
    c = assembly.condensation(m.n_dofs, m.clamped_ends())
    assert c.free.size + c.fixed.size == 30 and c.fixed.size == 12
    v = np.arange(30.0)
    assert np.array_equal(c.expand(c.vector(v), v[c.fixed]), v)
    with pytest.raises(ScenarioError, match="nx"):
        mesh.rectangle(0.5, 0.01, 5, 2).top_centre()


# ----------------------------------------------------------------------------- refused input

@pytest.mark.parametrize("args, field", [
    ((0.0, 0.01, 4, 2), "length"), ((-1.0, 0.01, 4, 2), "length"), ((0.5, 0.0, 4, 2), "height"),
    ((0.5, 0.01, 0, 2), "nx"), ((0.5, 0.01, 4, 0), "ny"), ((0.5, 0.01, 2.5, 2), "nx"),
])
def test_refused_mesh(args, field):
    with pytest.raises(ScenarioError, match=rf"^{field}: must be"):
        mesh.rectangle(*args)


@pytest.mark.parametrize("kwargs, field", [
    (dict(E=0.0), "E"), (dict(nu=0.5), "nu"), (dict(nu=-1.0), "nu"), (dict(nu=0.7), "nu"),
    (dict(thickness=0.0), "thickness"), (dict(rho=-1.0), "rho"),
])
def test_refused_material(kwargs, field):
    m = mesh.rectangle(0.5, 0.01, 2, 1)
    args = dict(E=E, nu=NU, thickness=T, rho=RHO) | kwargs
    with pytest.raises(ScenarioError, match=rf"^{field}: must be"):
        if "rho" in kwargs:
            q4.lumped_mass(m, args["rho"], args["thickness"])
        else:
            q4.element_stiffness(m, args["E"], args["nu"], args["thickness"])
