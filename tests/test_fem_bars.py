"""Hertz bar elements and Newmark-Newton time stepping (SPEC.md §6): bars alone vs the RK4 chain engine.

Measured values (in the comments) from /work/venv/bin/python: 40 steel spheres, D = 4 mm, the first at
1 m/s, bars with N = 2 (node = sphere), no beam; the chain engine at dt = 1e-7 s (its own error there:
4.2e-7 of the peak against dt = 2.5e-8 s).
"""
import numpy as np
import pytest
import scipy.sparse as sp

import granlammps
from granlammps.engines.fem import assembly, bars, mesh, newmark
from granlammps.errors import ScenarioError
from granlammps.observe import Every, ParticleVelocity
from granlammps.physics import contact
from granlammps.physics.materials import STEEL

R, N_SPHERES, WATCH = 2e-3, 40, 20            # m; spheres; the 21st sphere
MASS = 4.0 / 3.0 * np.pi * R**3 * STEEL.rho   # kg
DT_CHAIN, DURATION = 1e-7, 1.5e-4             # s: the pulse passes sphere 21 between 1.1e-4 and 1.4e-4 s


def _chain_bars():
    return bars.bar_chain(np.arange(N_SPHERES), STEEL.E, STEEL.nu, R)


def _newmark_chain(dt, tol=1e-3):
    """Velocity of sphere 21 [m/s] on the chain engine's time grid, and the relative energy drift."""
    b = _chain_bars()
    v0 = np.zeros(N_SPHERES)
    v0[0] = 1.0
    steps = int(round(DURATION / dt))
    sub = int(round(DT_CHAIN / dt))
    vel, energy = [], []
    for _, d, v, _ in newmark.newmark(None, np.full(N_SPHERES, MASS), b, None, dt, steps, v0=v0, tol=tol):
        vel.append(v[WATCH])
        energy.append(0.5 * MASS * v @ v + b.energy(d))
    energy = np.array(energy)
    return np.array(vel)[::sub], np.abs(energy / energy[0] - 1.0).max()


@pytest.fixture(scope="module")
def chain_velocity():
    scene = granlammps.ChainScene.uniform(N_SPHERES, radius=R, mat=STEEL, impact_velocity=1.0,
                                          duration=DURATION, dt=DT_CHAIN,
                                          observers=(ParticleVelocity(Every(1), particles=(WATCH,)),))
    res = granlammps.run(scene, "chain")
    return res["time"], res["velocity"][0, :, 0]


@pytest.fixture(scope="module")
def fem_runs():
    return {dt: _newmark_chain(dt) for dt in (1e-7, 5e-8)}


# ----------------------------------------------------------------------------- verification vs chain

def test_bar_constant_is_the_hertz_constant_of_two_equal_spheres():
    k = bars.hertz_constant(STEEL.E, STEEL.nu, R)
    e_star, r_star = STEEL.E / (2 * (1 - STEEL.nu**2)), R / 2
    assert k == pytest.approx(4 / 3 * e_star * np.sqrt(r_star), rel=1e-14)
    assert k == pytest.approx(contact.stiffness(STEEL.E, STEEL.nu, R, STEEL.E, STEEL.nu, R), rel=1e-14)
    # SPEC.md §6: 4.63 N per contact at Delta = delta0 / R = 5e-4 (measured 4.633 N)
    b = bars.make_bars([[0, 1]], k, 2.0, 5e-4 * R)
    assert b.force(np.zeros(2))[0] == pytest.approx(4.63, abs=0.005)


def test_bars_agree_with_chain_engine_on_sphere_21(chain_velocity, fem_runs):
    t, v_chain = chain_velocity
    peak = np.abs(v_chain).max()                  # measured 0.6816 m/s at t = 1.236e-4 s
    assert 0.6 < peak < 0.75 and t[-1] == pytest.approx(DURATION)
    diff = {dt: np.abs(v - v_chain).max() / peak for dt, (v, _) in fem_runs.items()}
    # max |v_fem - v_chain| / peak: measured 8.38e-4 (dt 1e-7 s), 2.09e-4 (5e-8 s), 5.2e-5 (2.5e-8 s)
    assert diff[5e-8] < 1e-3                      # the 1e-3
    assert 3.5 < diff[1e-7] / diff[5e-8] < 4.5    # second order: measured 4.00


def test_newton_tolerance_does_not_move_the_chain_result(chain_velocity):
    _, v_chain = chain_velocity
    coarse, _ = _newmark_chain(1e-7, tol=1e-3)
    fine, _ = _newmark_chain(1e-7, tol=1e-10)
    # measured 3.5e-11 of the peak: at this dt the predictor is already nearly Newton-converged
    assert np.abs(coarse - fine).max() < 5e-10 * np.abs(v_chain).max()


def test_average_acceleration_energy_on_the_conservative_chain(fem_runs):
    # max |E(t)/E(0) - 1|: measured 8.18e-5 (dt 1e-7 s), 2.07e-5 (5e-8 s); not exact (nonlinear), O(dt^2)
    drift = {dt: e for dt, (_, e) in fem_runs.items()}
    assert drift[5e-8] < 2e-4
    assert 3.5 < drift[1e-7] / drift[5e-8] < 4.5


# ----------------------------------------------------------------------------- Newmark, linear closed forms

def test_average_acceleration_oscillator_matches_its_closed_form():
    """Trapezoidal rule on m x'' + k x = 0, x(0) = 1: x_n = cos(n theta), theta = 2 arctan(omega dt / 2),
    energy conserved exactly (linear system)."""
    m, k, dt = 2.0, 800.0, 0.01                   # omega = 20 rad/s, omega dt = 0.2
    out = list(newmark.newmark(sp.csr_matrix([[k]]), [m], None, None, dt, 300, d0=[1.0]))
    d = np.array([s[1][0] for s in out])
    v = np.array([s[2][0] for s in out])
    theta = 2 * np.arctan(np.sqrt(k / m) * dt / 2)
    assert np.abs(d - np.cos(theta * np.arange(301))).max() < 2e-13          # measured 1.2e-14
    energy = 0.5 * m * v**2 + 0.5 * k * d**2
    assert np.abs(energy / energy[0] - 1).max() < 2e-13                      # measured 1.9e-14


def test_static_load_on_a_linear_spring_chain_oscillates_about_the_static_solution():
    n, k, m = 5, 1e3, 0.1                          # springs to ground at node 0, chain of n dofs
    main = np.full(n, 2 * k)
    main[-1] = k
    kmat = sp.diags([main, -k * np.ones(n - 1), -k * np.ones(n - 1)], [0, -1, 1]).tocsr()
    f = np.zeros(n)
    f[-1] = 1.0
    static = np.linalg.solve(kmat.toarray(), f)    # tip: n f / k
    d = np.array([s[1] for s in newmark.newmark(kmat, np.full(n, m), None, lambda t: f, 1e-3, 4000)])
    # undamped: the time average is the static solution (measured rel. 5.3e-3 over 4 s, finite window)
    assert np.abs(d.mean(axis=0) - static).max() < 5e-2 * static.max()
    assert d[:, -1].max() == pytest.approx(2 * static[-1], rel=0.02)          # dynamic factor: measured 1.988


# ----------------------------------------------------------------------------- bar elements

def test_bar_force_tangent_and_compression_only():
    b = bars.make_bars([[0, 1], [1, 2], [2, -1]], 1e9, [2.0, 2.25, 3.0], [0.0, 0.0, 1e-7])
    d = np.array([2e-6, 1e-6, 3e-6])               # bar 0 compressed, bar 1 in tension, bar 2 against a fixed end
    s = b.shortening(d)
    assert np.allclose(s, [1e-6, -2e-6, 3e-6 + 2e-7])
    f = b.force(d)
    assert f[1] == 0 and b.stiffness(d)[1] == 0
    assert f[0] == pytest.approx(1e9 * 1e-9) and f[2] == pytest.approx(1e9 / 2**1.5 * (3.2e-6) ** 1.5)
    fi = b.internal_force(d)
    assert np.allclose(fi, [f[0], -f[0], f[2]])     # +F on the left dof, -F on the right (fixed: dropped)
    jac = np.column_stack([(b.internal_force(d + h) - b.internal_force(d - h)) / 2e-12
                           for h in 1e-12 * np.eye(3)])
    assert np.allclose(b.tangent(d).toarray(), jac, rtol=1e-6, atol=1e-6 * np.abs(jac).max())
    h = 1e-12                                       # F = dV/ds
    assert (b.energy(d + [h, 0, 0]) - b.energy(d - [h, 0, 0])) / (2 * h) == pytest.approx(f[0], rel=1e-5)


def test_nodal_mass_carries_n_minus_1_spheres_per_bar():
    b = _chain_bars()
    m = bars.nodal_mass(b, N_SPHERES, MASS)
    assert m.sum() == pytest.approx((N_SPHERES - 1) * MASS, rel=1e-14)
    assert m[0] == pytest.approx(MASS / 2) and np.allclose(m[1:-1], MASS) and m[-1] == pytest.approx(MASS / 2)
    wide = bars.bar_chain([0, 2, 4], STEEL.E, STEEL.nu, R, n_spheres=2.25)
    assert np.allclose(bars.nodal_mass(wide, 6, MASS), [0.625 * MASS, 0, 1.25 * MASS, 0, 0.625 * MASS, 0])


def test_precompressed_chain_between_clamped_ends_stays_at_rest():
    """Bars on the top-edge x dofs of a clamped beam mesh, condensed: the precompression is held by the ends."""
    m = mesh.rectangle(0.02, 0.005, 4, 1)
    cond = assembly.condensation(m.n_dofs, m.clamped_ends())
    top = mesh.dofs(m.top_edge(), 0)
    b = bars.bar_chain(top, STEEL.E, STEEL.nu, R, n_spheres=2.25, delta0=5e-4 * R).condensed(cond)
    assert b.dofs[0, 0] == -1 and b.dofs[-1, 1] == -1 and b.n_bars == 4
    mass = np.full(cond.free.size, 1e-4)
    last = None
    for last in newmark.newmark(None, mass, b, None, 1e-6, 20):
        pass
    assert np.abs(last[1]).max() == 0.0 and np.abs(last[3]).max() == 0.0    # exact equilibrium
    assert np.allclose(b.force(last[1]), b.force(last[1])[0])


# ----------------------------------------------------------------------------- refused input

@pytest.mark.parametrize("kwargs, field", [
    (dict(dt=0.0), "dt"), (dict(dt=-1e-6), "dt"), (dict(beta=0.0), "beta"), (dict(beta=0.6), "beta"),
    (dict(gamma=0.4), "gamma"), (dict(tol=0.0), "tol"), (dict(max_iter=0), "max_iter"),
    (dict(mass=[1.0, 0.0]), "mass"), (dict(stiffness=sp.eye(3)), "stiffness"), (dict(steps=-1), "steps"),
    (dict(d0=[0.0]), "d0"),
])
def test_refused_newmark_input(kwargs, field):
    args = dict(stiffness=None, mass=[1.0, 1.0], dt=1e-6, steps=2) | kwargs
    with pytest.raises(ScenarioError, match=rf"^{field}: must be"):
        newmark.newmark(**args)


def test_newton_failure_names_the_step():
    b = bars.make_bars([[0, 1]], 1e9)
    gen = newmark.newmark(None, [1e-3, 1e-3], b, None, 1e-6, 3, v0=[1.0, 0.0], tol=1e-15, max_iter=1)
    next(gen)                                      # the initial state
    with pytest.raises(ScenarioError, match=r"^newmark: Newton did not converge .* at step 1 "):
        next(gen)


@pytest.mark.parametrize("args, field", [
    (([[0, 0]], 1e9), "bars.dofs"), (([[-1, -1]], 1e9), "bars.dofs"), (([[0, -2]], 1e9), "bars.dofs"),
    (([[0, 1]], 0.0), "bars.K"), (([[0, 1]], 1e9, 1.0), "bars.n_spheres"), (([[0, 1]], 1e9, 2.0, -1e-9), "bars.delta0"),
])
def test_refused_bars(args, field):
    with pytest.raises(ScenarioError, match=rf"^{field}: must be"):
        bars.make_bars(*args)
