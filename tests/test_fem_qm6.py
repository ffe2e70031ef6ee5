"""The incompatible-modes quadrilateral QM6 (issue 12 item 5): patch test, extension, bending, rigid modes,
and the clamped-clamped epoxy beam of SPEC.md §6 against Euler-Bernoulli and Timoshenko.

Measured values (in the comments) from /work/venv/bin/python.
"""
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

from granlammps.engines.fem import assembly, mesh, modes, q4, qm6
from granlammps.errors import ScenarioError

#: epoxy beam of SPEC.md §6: E [Pa], nu, rho [kg/m^3], thickness [m]
E, NU, RHO, T = 2.3e9, 0.37, 1200.0, 0.01
ELEMENTS = {"q4": q4, "qm6": qm6}


def _distorted(m, amount=0.25):
    """``m`` with every interior node moved by up to ``amount`` of an element size (fixed pattern)."""
    nodes = m.nodes.copy()
    hx, hy = m.length / m.nx, m.height / m.ny
    for j in range(1, m.ny):
        for i in range(1, m.nx):
            s = (-1.0) ** (i + j)
            nodes[m.node(i, j)] += amount * np.array([s * hx, 0.6 * s * (-1) ** i * hy])
    return mesh.QuadMesh(m.length, m.height, m.nx, m.ny, nodes, m.elements)


def _stiffness(el, m):
    return assembly.assemble(m, ELEMENTS[el].element_stiffness(m, E, NU, T))


def _linear_field(m, c=(1e-4, -2e-4), grad=((3e-4, -1e-4), (2e-4, -5e-4))):
    """Nodal values (n_dofs,) [m] of u = c + grad . x: constant strain."""
    return (np.asarray(c) + m.nodes @ np.asarray(grad).T).ravel()


def _boundary(m):
    edges = [m.left_edge(), m.right_edge(), m.bottom_edge(), m.top_edge()]
    return np.unique(np.concatenate(edges))


# ----------------------------------------------------------------------------- patch test, extension

@pytest.mark.parametrize("el", ["q4", "qm6"])
@pytest.mark.parametrize("distort", [False, True])
def test_patch_test_constant_strain_reproduced(el, distort):
    """Boundary nodes prescribed by a linear field, no loads: the interior reproduces it exactly
    (the distorted case needs Taylor's centre-Jacobian modification in QM6)."""
    m = mesh.rectangle(1.0, 0.6, 4, 3)
    m = _distorted(m) if distort else m
    u_exact = _linear_field(m)
    c = assembly.condensation(m.n_dofs, mesh.dofs(_boundary(m)))
    k = _stiffness(el, m)
    rhs = -c.coupling(k) @ u_exact[c.fixed]
    u = c.expand(modes.static_solve(c.matrix(k), rhs), u_exact[c.fixed])
    # measured max |u - u_exact| / max |u_exact|: <= 2.7e-16 for both elements, both meshes
    assert np.abs(u - u_exact).max() < 3e-15 * np.abs(u_exact).max()
    if el == "qm6":   # no bubble is excited by a constant strain; measured 3.4e-20 m (u ~ 5e-4 m)
        assert np.abs(qm6.internal_displacements(m, E, NU, T, u)).max() < 1e-15 * np.abs(u_exact).max()


def test_qm6_equals_q4_for_pure_extension():
    m = mesh.rectangle(0.5, 0.01, 20, 4)
    k4, k6 = _stiffness("q4", m), _stiffness("qm6", m)
    for grad in [((1e-3, 0), (0, 0)), ((0, 0), (0, 1e-3)), ((0, 1e-3), (1e-3, 0))]:
        u = _linear_field(m, grad=grad)
        # measured: max |K6 u - K4 u| <= 1.8e-13 of max |K4 u| (nodal reactions of a constant strain)
        assert np.abs(k6 @ u - k4 @ u).max() < 2e-12 * np.abs(k4 @ u).max()
    # a bar pulled at x = L by a uniform traction sigma [Pa], minimal supports
    sigma, tip = 1e5, m.right_edge()
    w = np.full(tip.size, 1.0)
    w[[0, -1]] = 0.5
    f = np.zeros(m.n_dofs)
    f[2 * tip] = sigma * m.height * T * w / w.sum()
    c = assembly.condensation(m.n_dofs, np.r_[2 * m.left_edge(), 1])
    u4, u6 = (c.expand(modes.static_solve(c.matrix(k), c.vector(f))) for k in (k4, k6))
    exact = _linear_field(m, c=(0, 0), grad=((sigma / E, 0), (0, -NU * sigma / E)))
    # measured, relative to the tip extension sigma L / E = 2.2e-5 m: |u6 - u4| 2.7e-11, |u6 - exact|
    # 2.0e-11, |u4 - exact| 6.7e-12 (round-off: the slender beam on minimal supports has cond(K) ~ 1e10)
    assert np.abs(u6 - u4).max() < 3e-10 * np.abs(exact).max()
    assert np.abs(u6 - exact).max() < 3e-10 * np.abs(exact).max()


# ----------------------------------------------------------------------------- bending

def _cantilever_tip(el, length, height, nx, ny, load):
    """Mean tip deflection [m] of a cantilever under ``load`` ("moment": a couple of +-1 N at the tip's
    bottom/top nodes, supports u = 0 on x = 0 and v = 0 at (0, 0) only, so the Poisson expansion of the
    root is free; "shear": -1 N uniform shear traction on the tip, x = 0 clamped)."""
    m = mesh.rectangle(length, height, nx, ny)
    tip, f = m.right_edge(), np.zeros(m.n_dofs)
    if load == "moment":
        fixed = np.r_[2 * m.left_edge(), 1]
        f[2 * tip[0]], f[2 * tip[-1]] = 1.0, -1.0
    else:
        fixed = mesh.dofs(m.left_edge())
        w = np.ones(tip.size)
        w[[0, -1]] = 0.5
        f[2 * tip + 1] = -w / w.sum()
    c = assembly.condensation(m.n_dofs, fixed)
    u = c.expand(modes.static_solve(c.matrix(_stiffness(el, m)), c.vector(f)))
    return u[2 * tip + 1].mean()


def test_pure_bending_one_element_through_depth_is_exact_for_qm6():
    """Couple M = F H at the tip of the 0.5 x 0.01 m beam, 10 x 1 elements (aspect ratio 5): the
    Euler-Bernoulli tip deflection M L^2 / (2 E I) is exact for pure bending in 2D plane stress."""
    length, height = 0.5, 0.01
    exact = 1.0 * height * length**2 / (2 * E * T * height**3 / 12)           # 6.522e-4 m
    ratio = {el: _cantilever_tip(el, length, height, 10, 1, "moment") / exact for el in ELEMENTS}
    # measured: QM6 1 - 2.6e-9 (round-off: cond(K) ~ 1e9); Q4 0.0973 (locks: 10x too stiff)
    assert abs(ratio["qm6"] - 1.0) < 1e-6
    assert abs(ratio["q4"] - 0.0973) < 0.002


def test_tip_shear_cantilever_one_element_through_depth():
    """SPEC.md §6 (b) cantilever 0.4 x 0.05 m, tip shear load, against Timoshenko (k = 5/6)."""
    length, height = 0.4, 0.05
    i2 = T * height**3 / 12
    timoshenko = -length**3 / (3 * E * i2) - length / (5 / 6 * E / (2 * (1 + NU)) * height * T)
    r = {el: _cantilever_tip(el, length, height, 10, 1, "shear") / timoshenko for el in ELEMENTS}
    # measured: QM6 0.9954, Q4 0.7180 (refined 2D, 320 x 40 QM6: 0.9967)
    assert abs(r["qm6"] - 0.9954) < 0.002
    assert abs(r["q4"] - 0.7180) < 0.005


# ----------------------------------------------------------------------------- element properties

@pytest.mark.parametrize("m", [mesh.rectangle(0.5, 0.01, 10, 2), mesh.rectangle(1.0, 1.0, 1, 1),
                               _distorted(mesh.rectangle(1.0, 0.6, 4, 3))], ids=["beam", "square", "distorted"])
def test_free_element_symmetric_semidefinite_three_rigid_modes(m):
    ke = qm6.element_stiffness(m, E, NU, T)
    assert np.abs(ke - ke.transpose(0, 2, 1)).max() == 0.0     # symmetrised
    ev = np.linalg.eigvalsh(ke)
    # measured: three |lambda| < 3e-16 lambda_max per element, the fourth >= 2.9e-3 lambda_max (beam elements)
    assert np.all(np.abs(ev[:, :3]) < 3e-15 * ev[:, -1:])
    assert np.all(ev[:, 3] > 3e-4 * ev[:, -1])
    coords = m.nodes[m.elements]
    x, y = coords[..., 0], coords[..., 1]
    one, zero = np.ones_like(x), np.zeros_like(x)
    for r in ([one, zero], [zero, one], [-y, x]):     # translations and rotation; measured <= 7e-16
        rv = np.stack(r, axis=-1).reshape(-1, 8)
        assert np.abs(np.einsum("eij,ej->ei", ke, rv)).max() < 1e-14 * np.abs(ke).max() * np.abs(rv).max()
    # QM6 is softer than Q4: K4 - K6 = K_ua K_aa^-1 K_au is positive semi-definite (measured min -2.8e-16 of max)
    diff = np.linalg.eigvalsh(q4.element_stiffness(m, E, NU, T) - ke)
    assert diff.min() > -3e-15 * np.abs(ke).max()


# ----------------------------------------------------------------------------- clamped-clamped beam

def _timoshenko_clamped_hz(length, height, kappa=5 / 6, ends="clamped"):
    """First bending frequency [Hz] of a Timoshenko beam (shear k G A, rotary inertia rho I) by a transfer
    matrix over the state (w, w', psi, psi'); ends "clamped" (w = psi = 0) or "pinned" (w = psi' = 0)."""
    a_, i_, g = height * T, T * height**3 / 12, E / (2 * (1 + NU))
    free, ends_idx = ([1, 3], [0, 2]) if ends == "clamped" else ([1, 2], [0, 3])

    def det(f):
        w2 = (2 * np.pi * f) ** 2
        s = kappa * g * a_ / (E * i_)
        a = np.array([[0, 1, 0, 0], [-RHO * w2 / (kappa * g), 0, 0, 1], [0, 0, 0, 1],
                      [0, -s, s - RHO * w2 / E, 0]])
        return np.linalg.det(expm(a * length)[np.ix_(ends_idx, free)])

    beta_l = 4.7300407 if ends == "clamped" else np.pi
    eb = beta_l**2 / (2 * np.pi) * np.sqrt(E * i_ / (RHO * a_ * length**4))
    return brentq(det, 0.95 * eb, 1.0001 * eb, xtol=1e-10)


def test_timoshenko_reference_matches_pinned_closed_form():
    """The transfer matrix against the pinned-pinned Timoshenko closed form (a quadratic in omega^2)."""
    length, height = 0.5, 0.01
    a_, i_, kga = height * T, T * height**3 / 12, 5 / 6 * E / (2 * (1 + NU)) * height * T
    k = np.pi / length
    w2 = np.roots([RHO * a_ * RHO * i_, -(kga * k * k * RHO * i_ + RHO * a_ * (E * i_ * k * k + kga)),
                   kga * k**4 * E * i_]).min()
    # measured relative difference 1.4e-9 (25.0932 Hz)
    assert _timoshenko_clamped_hz(length, height, ends="pinned") == pytest.approx(np.sqrt(w2) / (2 * np.pi),
                                                                                  rel=1e-8)


def test_clamped_clamped_epoxy_first_frequency_vs_euler_bernoulli_and_timoshenko():
    """SPEC.md §6 beam 0.5 x 0.01 m: f1 = (4.7300^2 / 2 pi) sqrt(EI / (rho A L^4)) = 56.923 Hz."""
    length, height = 0.5, 0.01
    eb = 4.7300**2 / (2 * np.pi) * np.sqrt(E * T * height**3 / 12 / (RHO * height * T * length**4))
    timoshenko = _timoshenko_clamped_hz(length, height)
    # measured 56.758 Hz: the Timoshenko correction (shear + rotary inertia) is -0.289 % at L/H = 50
    assert abs(timoshenko / eb - 1 + 0.00290) < 2e-4
    err = {}
    for nx, ny in [(20, 2), (50, 2), (100, 6), (200, 6)]:
        m = mesh.rectangle(length, height, nx, ny)
        c = assembly.condensation(m.n_dofs, m.clamped_ends())
        mass = c.vector(q4.lumped_mass(m, RHO, T))
        for el in ELEMENTS:
            f1 = modes.natural_frequencies(c.matrix(_stiffness(el, m)), mass, 1)[0]
            err[el, nx, ny] = f1 / eb - 1
    # measured f1/EB - 1: QM6 +0.849 %, +0.065 %, -0.092 %, -0.170 %; Q4 +82.1 %, +18.4 %, +4.56 %, +1.18 %
    assert all(abs(e) < 0.01 for (el, *_), e in err.items() if el == "qm6")
    assert all(err["q4", *s] > 5 * abs(err["qm6", *s]) for s in [(20, 2), (50, 2), (100, 6), (200, 6)])
    assert abs(err["qm6", 20, 2] - 0.00849) < 5e-4 and abs(err["q4", 20, 2] - 0.821) < 0.01
    # the 200 x 6 QM6 value lies between Timoshenko and Euler-Bernoulli (2D clamping is a bit stiffer)
    assert timoshenko / eb - 1 < err["qm6", 200, 6] < 0


# ----------------------------------------------------------------------------- refused input

def test_refused_input():
    m = mesh.rectangle(0.5, 0.01, 2, 1)
    with pytest.raises(ScenarioError, match=r"^nu: must be"):
        qm6.element_stiffness(m, E, 0.5, T)
    with pytest.raises(ScenarioError, match=r"^element: must be 'q4' or 'qm6'"):
        assembly.element_stiffness_function("q8")
    assert assembly.element_stiffness_function("qm6") is qm6.element_stiffness
