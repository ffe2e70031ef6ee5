"""Packing scenes in LAMMPS: impacts, random masses, observers, and the 1D equivalents."""
import numpy as np
import pytest

from granlammps.build import packings
from granlammps.physics.contact import stiffness
from granlammps.engines import run
from granlammps.build.equivalents import dimer_parameters, equivalent_chain
from granlammps.errors import ScenarioError
from granlammps.physics.materials import STEEL
from granlammps.observe import Energy, Every, LayerContactForce, LayerVelocity, Momentum, PeakForce
from granlammps.scene.files import bundled_scene
from granlammps.scene.packing import Impact, MassRandomness, PackingScene

DT = 2.5e-8


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def _equivalence_diff(pk, speed, duration):
    layers = tuple(range(0, pk.n_layers, 4))
    obs = (LayerVelocity(Every(40), layers=layers), Energy(Every(40)), Momentum(Every(40)))
    scene = PackingScene.timed(pk, Impact("planar", speed), duration=duration, dt=DT, observers=obs)
    lmp = run(scene, "lammps")
    chain = run(scene, "chain")  # the 1D equivalent chain
    return _rel(lmp["layer_velocity"][0] @ pk.propagation, chain["velocity"][0]), lmp


def test_hexagonal_packing_follows_its_equivalent_chain():
    diff, lmp = _equivalence_diff(packings.hexagonal_2d(20), 1.0, 2.5e-4)
    assert diff < 1e-2  # measured 1.66e-3: the neglected geometric terms du/R (next test), not round-off
    e = lmp["ke"][0] + lmp["pe"][0]
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-6
    p = lmp["momentum"][0]  # no external force: momentum is conserved to round-off (thesis: 1e-12)
    assert np.max(np.linalg.norm(p - p[0], axis=1)) / np.linalg.norm(p[0]) < 1e-12
    # lateral periodicity: a normal impact moves no layer sideways
    assert np.max(np.abs(lmp["layer_velocity"][0][..., 0])) < 1e-9


def test_equivalence_error_is_the_small_displacement_term():
    """The neglected geometric terms are ~ du/R ~ v^(4/5): 10x slower impact, 10^0.8 smaller difference."""
    pk = packings.bcc(16)
    fast, _ = _equivalence_diff(pk, 1.0, 2e-4)
    slow, _ = _equivalence_diff(pk, 0.1, 2e-4 * 10**0.2)
    assert np.log10(fast / slow) == pytest.approx(0.8, abs=0.005)  # measured 0.8004


def test_dimer_parameters_match_closed_forms():
    scene = bundled_scene("dimer-equivalence.quick")
    eps, alpha = dimer_parameters(equivalent_chain(scene))
    assert eps == pytest.approx((np.sqrt(2) - 1) ** 3, abs=1e-4)
    ratio_34 = np.sqrt(np.sqrt(2) * (np.sqrt(2) - 1))  # (3.4) for E_s = E_b
    assert alpha == pytest.approx(2 ** -0.25 * ratio_34, abs=1e-4)
    r_b = 5e-3
    k1 = stiffness(STEEL.E, STEEL.nu, r_b, STEEL.E, STEEL.nu, r_b)
    k2 = stiffness(STEEL.E, STEEL.nu, r_b, STEEL.E, STEEL.nu, (np.sqrt(2) - 1) * r_b)
    assert k2 / k1 == pytest.approx(ratio_34, rel=1e-12)


def test_dimer_chain_has_heavy_heavy_second_neighbours_only():
    eq = equivalent_chain(bundled_scene("dimer-equivalence.quick"))
    assert np.all(eq.k_nonlocal[0::2] > 0) and np.all(eq.k_nonlocal[1::2] == 0)  # light beads never touch
    assert np.allclose(eq.masses[1::2] / eq.masses[0::2][: len(eq.masses[1::2])], (np.sqrt(2) - 1) ** 3)


def test_point_impact_energy_and_symmetry():
    pk = packings.square_intruder_2d(8, mode="point")
    obs = (PeakForce(Every(5)), Energy(Every(20)))
    # the light intruders' contacts are ~2x shorter than big-big ones: half the step keeps
    # velocity Verlet's O(dt^2) energy error below 1e-6
    scene = PackingScene.timed(pk, Impact("point", np.sqrt(2)), duration=6e-5, dt=DT / 2, observers=obs)
    lmp = run(scene, "lammps")
    m_big = scene.masses[pk.kinds == 0][0]
    e = lmp["ke"][0] + lmp["pe"][0]
    assert e[0] == pytest.approx(4 * 0.5 * m_big * 2.0, rel=1e-12)
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-6
    # peak force (3.3) is symmetric under x -> -x and y -> -y about the central intruder
    pos = np.round(pk.positions[:, :2] / 1e-6).astype(np.int64)
    index = {tuple(p): i for i, p in enumerate(pos)}
    mirror = np.array([index[(-x, y)] for x, y in pos])
    peak = lmp["peak_force"][0]
    assert peak.max() > 0 and _rel(peak[mirror], peak) < 1e-9


def test_random_masses_reach_lammps_through_density():
    pk = packings.hexagonal_2d(6)
    obs = (Energy(Every(1)),)
    scene = PackingScene.timed(pk, Impact("planar", 1.0), duration=DT, dt=DT, observers=obs,
                               randomness=MassRandomness(0.5, "uniform"), seed=3)
    m = scene.masses
    top = pk.layers == 0
    m0 = 4 / 3 * np.pi * 5e-3**3 * STEEL.rho  # the nominal steel bead
    # m = m0 (1 + r eps), r uniform on [-1, 1]: every factor inside 1 -/+ 0.5 (seed 3: 0.713 .. 1.408, 12 beads);
    # the mean of 12 draws has sd 0.5/sqrt(3)/sqrt(12) = 0.083
    assert len(np.unique(m)) == pk.n == 12 and np.all(np.abs(m / m0 - 1) <= 0.5)
    assert abs(m.mean() / m0 - 1) < 3 * 0.083 and np.ptp(m) / m0 > 0.5
    ke0 = run(scene, "lammps")["ke"][0, 0]
    assert ke0 == pytest.approx(0.5 * np.sum(m[top]) * 1.0**2, rel=1e-12)
    again = PackingScene.timed(pk, Impact("planar", 1.0), duration=DT, dt=DT, randomness=MassRandomness(0.5), seed=3)
    assert np.array_equal(again.masses, m)


def test_contact_classes_equal_under_normal_impact_and_differ_under_oblique():
    pk = packings.hexagonal_2d(12)
    peaks = {}
    for theta in (90.0, 60.0):
        obs = (LayerContactForce(Every(10), layers=(0, 5)),)
        scene = PackingScene.timed(pk, Impact("planar", 1.0, theta), duration=8e-5, dt=DT, observers=obs)
        f = run(scene, "lammps")["layer_contact_force"][0]  # (T, 2 layer pairs, classes I/II)
        peaks[theta] = f.max(axis=0)
    np.testing.assert_allclose(peaks[90.0][:, 0], peaks[90.0][:, 1], rtol=1e-9)
    assert abs(peaks[60.0][0, 0] - peaks[60.0][0, 1]) > 0.05 * peaks[60.0][0].max()


def test_refused_packing_inputs():
    pk = packings.hexagonal_2d(4)
    with pytest.raises(ScenarioError, match="impact.theta_deg"):
        Impact("planar", 1.0, 95.0)
    with pytest.raises(ScenarioError, match="eps"):
        MassRandomness(1.0)
    with pytest.raises(ScenarioError, match=r"observe.layer_velocity.layers.*\[0, 3\]"):
        PackingScene(pk, Impact(), dt=DT, steps=10, observers=(LayerVelocity(Every(10), layers=(9,)),))
    with pytest.raises(ScenarioError, match="impact"):
        run(PackingScene(pk, Impact("planar", 1.0, 45.0), dt=DT, steps=10), "chain")
    with pytest.raises(ScenarioError, match="lattice"):
        packings.make_packing("diamond", n_layers=3)


def test_reproduction_resumes_from_its_checkpoints(tmp_path, monkeypatch):
    import json

    from granlammps.reproduce import run_experiment

    first = run_experiment("dimer-equivalence", out=tmp_path)
    values = (first / "result.json").read_text()
    assert list((tmp_path / "cache").glob("dimer-lammps-*.h5"))

    def no_lammps(*a, **k):
        raise AssertionError("LAMMPS should not run again: the checkpoint holds its result")

    monkeypatch.setattr("granlammps.engines.lammps.run_lammps_scene", no_lammps)  # every LAMMPS run goes through it
    again = run_experiment("dimer-equivalence", out=tmp_path)
    a, b = json.loads(values)["values"], json.loads((again / "result.json").read_text())["values"]
    assert a == b


def test_packing_time_step_from_physics():
    import warnings

    from granlammps.physics import contact
    from granlammps.physics import timestep

    pk = packings.hexagonal_2d(6)
    scene = PackingScene.timed(pk, Impact("planar", 1.0), duration=1e-5)  # dt from physics
    m = scene.masses[0]
    k = stiffness(STEEL.E, STEEL.nu, 5e-3, STEEL.E, STEEL.nu, 5e-3)
    # equal spheres struck at v: the fastest pair closes at sqrt(2) v, as in the ordered chain
    t_c = contact.contact_duration(k, m / 2, np.sqrt(2.0))
    assert timestep.contact_time(scene) == pytest.approx(t_c, rel=1e-12)
    assert scene.dt == pytest.approx(timestep.SAFETY_FRACTION * t_c, rel=1e-12)
    with pytest.raises(ScenarioError, match="time.dt_s.*stability limit"):
        PackingScene.timed(pk, Impact("planar", 1.0), duration=1e-5, dt=20 * t_c)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        PackingScene.timed(pk, Impact("planar", 1.0), duration=1e-5, dt=0.05 * t_c)
    assert any(issubclass(w.category, timestep.TimeStepWarning) for w in caught)
