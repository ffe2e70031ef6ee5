"""Random ordered + random chains (granlammps.build.random_chain): draws, layout, batching, refusals."""
import numpy as np
import pytest

from granlammps.physics import contact
from granlammps.engines.chain.solver import rk4
from granlammps.errors import ScenarioError
from granlammps.observe.observables import Observables
from granlammps.build.random_chain import RandomChain, batch, slices, stable_dt


def test_realizations_reproducible_and_independent_of_ensemble_size():
    a = RandomChain(n_ordered=5, n_random=50, eps=0.5, n_realizations=3, seed=7).beads()["masses"]
    b = RandomChain(n_ordered=5, n_random=50, eps=0.5, n_realizations=5, seed=7).beads()["masses"]
    np.testing.assert_array_equal(a, b[:3])
    c = RandomChain(n_ordered=5, n_random=50, eps=0.5, n_realizations=3, seed=8).beads()["masses"]
    assert not np.allclose(a, c)
    assert not np.allclose(a[0], a[1])  # one SeedSequence child per realization


@pytest.mark.parametrize("dist", ["uniform", "normal"])
def test_mass_randomness_only_in_random_part_and_within_bounds(dist):
    ch = RandomChain(n_ordered=10, n_random=2000, eps=0.6, dist=dist, n_realizations=2, seed=1)
    b = ch.beads()
    m0 = ch.m0
    np.testing.assert_array_equal(b["masses"][:, :10], m0)
    f = b["masses"][:, 10:] / m0
    assert f.min() >= 0.4 - 1e-12 and f.max() <= 1.6 + 1e-12
    assert abs(f.mean() - 1) < 0.02  # same mean bead (2000 draws, sd 0.35/sqrt(4000) * 3)
    np.testing.assert_array_equal(b["radii"], ch.radius)
    np.testing.assert_array_equal(ch.stiffness(b), ch.k0)  # stiffness untouched


def test_modulus_and_radius_randomness():
    e = RandomChain(n_ordered=3, n_random=40, prop="E", eps=0.5, n_realizations=1, seed=2)
    b = e.beads()
    np.testing.assert_array_equal(b["masses"], e.m0)
    k = e.stiffness(b)[0]
    np.testing.assert_allclose(k[:2], e.k0)
    assert np.ptp(k[3:]) > 0
    r = RandomChain(n_ordered=3, n_random=40, prop="radius", eps=0.5, n_realizations=1, seed=2)
    br = r.beads()
    np.testing.assert_allclose(br["masses"] / r.m0, (br["radii"] / r.radius) ** 3)  # constant density
    # same underlying draws for E and radius (common random numbers)
    np.testing.assert_allclose(br["radii"] / r.radius, b["E"] / e.material.E)
    kr = r.stiffness(br)[0]
    np.testing.assert_allclose(kr, contact.stiffness(2e11, 0.3, br["radii"][0, :-1], 2e11, 0.3, br["radii"][0, 1:]))


def test_positions_from_the_interface():
    r = RandomChain(n_ordered=4, n_random=10, prop="radius", eps=0.5, n_realizations=2, seed=3)
    b = r.beads()
    x = r.positions(b)
    # first random bead's centre is its own radius after the interface; neighbours touch
    np.testing.assert_allclose(x[:, 4], b["radii"][:, 4])
    np.testing.assert_allclose(np.diff(x, axis=1), b["radii"][:, :-1] + b["radii"][:, 1:])
    np.testing.assert_allclose(r.mean_positions()[4], r.radius)


@pytest.mark.parametrize("field,kw", [
    ("eps", {"eps": 1.0}), ("random_chain.property", {"prop": "density"}),
    ("random_chain.distribution", {"dist": "cauchy"}), ("random_chain.n_random", {"n_random": 0}),
    ("random_chain.n_realizations", {"n_realizations": 0}),
    ("random_chain.impact_velocity_m_per_s", {"impact_velocity": -1.0}),
])
def test_refused_inputs_name_the_field(field, kw):
    with pytest.raises(ScenarioError, match=field):
        RandomChain(**kw)


def test_random_modulus_is_refused_by_lammps_with_a_reason():
    ch = RandomChain(n_ordered=5, n_random=100, prop="E", eps=0.5, n_realizations=1)
    scene = ch.scene(0, 1e-7, 10)
    with pytest.raises(ScenarioError, match="64"):
        scene.to_particles()


def test_scene_matches_batch_row_and_batched_run_equals_single_runs():
    ch = RandomChain(n_ordered=10, n_random=30, eps=0.5, n_realizations=3, seed=4)
    sysb = ch.system()
    scene = ch.scene(1, 1e-7, 10)
    np.testing.assert_allclose(scene.contact_stiffness, sysb.k[1], rtol=1e-14)
    np.testing.assert_array_equal(scene.masses, sysb.masses[1])
    two = [ch, RandomChain(n_ordered=10, n_random=30, eps=0.2, dist="normal", n_realizations=2, seed=4)]
    big = batch(two)
    dt = stable_dt(big, 1.0)
    obs = Observables(every=50, peak_force=True)
    out = rk4(big, dt, 1500, obs)
    single = rk4(scene.to_system(), dt, 1500, obs)
    np.testing.assert_allclose(out["peak_force"][slices(two)[0]][1], single["peak_force"][0], rtol=1e-12)


def test_energy_and_virial_of_a_random_batch():
    """RK4 at 30 steps per shortest contact conserves energy; dG/dt = 2T - (5/2)V (Hertz, free ends)."""
    ch = RandomChain(n_ordered=10, n_random=60, eps=0.9, n_realizations=2, seed=5)
    s = ch.system()
    dt = stable_dt(s, 1.0, 30)
    out = rk4(s, dt, 6000, Observables(every=1, energy=True, virial=True))
    e = out["ke"] + out["pe"]
    assert np.max(np.abs(e - e[:, :1])) / e[0, 0] < 1e-5
    g_int = np.trapezoid(2 * out["ke"] - 2.5 * out["pe"], out["time"], axis=1)
    # trapezoidal integral of a smooth integrand at 30 samples per contact: O(dt^2) error, far below 1e-4
    np.testing.assert_allclose(out["virial"][:, -1] - out["virial"][:, 0], g_int, rtol=1e-4)
