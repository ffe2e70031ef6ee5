"""Closed forms of chapter 4: B, the (4.13) units, (4.14), (4.15)-(4.20) and the two-layer ODEs."""
import math

import numpy as np
import pytest

from granlammps.errors import ScenarioError
from granlammps.build.layers import layer_geometry
from granlammps.physics.materials import STEEL
from granlammps.build.packings import bcc, fcc, hcp, hexagonal_2d
from granlammps.theory import planar, two_layer

R = 5e-3


def test_B_matches_nesterenko_and_hat_is_4_over_sqrt5():
    from granlammps.physics.contact import nesterenko_A

    s = STEEL
    B = planar.B_constant(s.E, s.nu, R, s.rho)
    assert B == pytest.approx(nesterenko_A(s.E, s.nu, R, s.rho), rel=2e-3)  # 0.68 vs (384/125 pi^3)^(1/6)
    # B_hat from its definition with steel equals the material-free closed form 4/sqrt5
    numeric = B * planar.time_scale(s.E, s.nu, R, s.rho) / R * (planar.contact_stiffness(s.E, s.nu, R) * R**1.5) ** (1 / 6)
    assert numeric == pytest.approx(planar.B_hat(), rel=1e-12)
    assert planar.B_hat() == pytest.approx(4 / math.sqrt(5), rel=1e-14)
    # and for another material too (material independence)
    numeric2 = planar.B_constant(70e9, 0.33, 2e-3, 2700) * planar.velocity_hat(1.0, 70e9, 0.33, 2e-3, 2700) \
        * (planar.contact_stiffness(70e9, 0.33, 2e-3) * 2e-3**1.5) ** (1 / 6)
    assert numeric2 == pytest.approx(4 / math.sqrt(5), rel=1e-12)


def test_velocity_unit_of_spec():
    s = STEEL
    assert planar.velocity_hat(1.0, s.E, s.nu, R, s.rho) == pytest.approx(5.6336e-4, rel=1e-4)


def test_speed_factor_of_generated_packings():
    cases = {"hex2d": (hexagonal_2d(6), 3 / (2 * math.sqrt(2))), "fcc": (fcc(6), 2 / math.sqrt(3)),
             "hcp": (hcp(6), 2 / math.sqrt(3)), "bcc": (bcc(6), 2 / 3)}
    for name, (pk, expected) in cases.items():
        g = layer_geometry(pk)
        assert planar.speed_factor(g.n_c, g.h_bar) == pytest.approx(expected, rel=1e-12), name
    # the thesis' hex2d and FCC/HCP constants are the derived ones; its BCC constant (1) is not
    for name in ("hex2d", "fcc", "hcp"):
        assert planar.THESIS_FACTOR[name] == pytest.approx(cases[name][1], rel=1e-12)
    assert planar.THESIS_FACTOR["bcc"] / cases["bcc"][1] == pytest.approx(1.5)
    # ... it is that of 4 contacts at 45 degrees (FCC seen along [001])
    assert planar.speed_factor(4, 1 / math.sqrt(2)) == pytest.approx(planar.THESIS_FACTOR["bcc"])


def test_amplitude_ratio_closed_forms():
    th = np.array([0.0, 15.0, 30.0, 60.0])
    expected = np.cos(np.radians(60 - th)) ** 1.2
    assert np.allclose(planar.amplitude_ratio(th), expected, rtol=1e-13)
    assert planar.amplitude_ratio(0.0) == pytest.approx(0.25**0.6)
    assert planar.amplitude_ratio(60.0) == pytest.approx(1.0)


def test_direction_normal_impact_has_no_shear_and_iteration_converges():
    assert planar.direction_step(90.0) == pytest.approx(90.0, abs=1e-12)
    # theta = 60: contact II along the velocity (share 1), contact I share 1/2
    a, b = 1.0, 0.5**1.2
    assert planar.direction_step(60.0) == pytest.approx(math.degrees(math.atan(math.sqrt(3) * (a + b) / (a - b))))
    seq = planar.direction_sequence(60.0, 30)
    assert seq[0] == 60.0 and np.all(np.diff(seq) >= 0) and seq[-1] == pytest.approx(90.0, abs=1e-5)
    # theta <= 30: contact I opens and pushes nothing -> tan alpha = sqrt3
    assert planar.direction_step(10.0) == pytest.approx(60.0)
    with pytest.raises(ScenarioError, match="theta_deg"):
        planar.direction_step(95.0)
    with pytest.raises(ScenarioError, match="theta_deg"):
        planar.amplitude_ratio(-1.0)


def test_two_layer_normal_collision_by_symmetry():
    v0 = 5.6e-4
    for model in two_layer.MODELS:
        c = two_layer.collide(0.0, v0, model)
        assert np.max(np.abs(c.y[0])) == 0.0  # theta = 90: no shear ever
        assert c.dv_final == pytest.approx(-v0, rel=1e-8)  # elastic: relative normal velocity reverses
        assert c.du_final == 0.0


def test_two_layer_424_conserves_energy_and_427_is_its_expansion():
    v0 = 5.6e-4
    th = math.radians(60)
    c = two_layer.collide(v0 * math.cos(th), v0 * math.sin(th), "4.24")
    e = two_layer.energy_424(c.y)
    assert np.ptp(e) / e[0] < 1e-8
    # far from separation (sqrt3 v >> u) the two right-hand sides agree to second order in u/(sqrt3 v)
    u, v = 1e-6, 1e-4
    f24 = np.array(two_layer.rhs_424(0, [u, v, 0, 0])[2:])
    f27 = np.array(two_layer.rhs_427(0, [u, v, 0, 0])[2:])
    x = u / (math.sqrt(3) * v)
    assert np.all(np.abs(f27 / f24 - 1) < 5 * x**2)


def test_two_layer_iteration_readings():
    v0 = 5.6e-4
    kept = two_layer.iterate(v0, 60.0, R, 3, "4.24", "kept")
    resc = two_layer.iterate(v0, 60.0, R, 3, "4.24", "rescaled")
    assert kept["q"][0] == pytest.approx(resc["q"][0], rel=1e-12)
    # homogeneity of the Hertz law: scaling both initial velocities leaves u_final/u(0) unchanged
    assert np.allclose(resc["q"], resc["q"][0], rtol=1e-8)
    assert kept["q"][1] > kept["q"][0]  # relatively more normal push: slower decay per layer
    for q, r in zip(kept["q"], kept["r_per_m"]):
        assert 0 < q < 1 and math.exp(-r * math.sqrt(3) * R) == pytest.approx(q, rel=1e-12)
    # momentum bookkeeping (4.29): u2_i = (u2_{i-1} - u_final)/2
    c = two_layer.collide(v0 * 0.5, v0 * math.sqrt(3) / 2)
    assert kept["u2"][1] == pytest.approx(0.5 * (kept["u2"][0] - c.du_final), rel=1e-12)
    with pytest.raises(ScenarioError, match="theta_deg"):
        two_layer.iterate(v0, 90.0, R)
    with pytest.raises(ScenarioError, match="normal"):
        two_layer.iterate(v0, 60.0, R, normal="sideways")
