"""Hertz contact law (SPEC.md §1) against hand values and an independent collision integration."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granlammps.physics import contact
from granlammps.physics.materials import STEEL, Material, material

R = 5e-3


def test_equal_steel_spheres_hand_value():
    # E* = E / (2 (1 - nu^2)) = 200e9 / 1.82, R* = R/2 = 2.5e-3, sqrt(R*) = 0.05
    e_star = 200e9 / 1.82
    assert contact.effective_modulus(STEEL.E, STEEL.nu, STEEL.E, STEEL.nu) == pytest.approx(e_star, rel=1e-15)
    assert contact.effective_radius(R, R) == pytest.approx(2.5e-3, rel=1e-15)
    k = contact.stiffness(STEEL.E, STEEL.nu, R, STEEL.E, STEEL.nu, R)
    assert k == pytest.approx(4 / 3 * e_star * 0.05, rel=1e-14)


def test_two_materials_against_compliance_form():
    # 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j is the textbook form of SPEC.md's E*.
    al = Material("al", 70e9, 0.33, 2700.0)
    r_al = 3e-3
    e_star = 1.0 / ((1 - 0.3**2) / 200e9 + (1 - 0.33**2) / 70e9)
    r_star = 1.0 / (1 / R + 1 / r_al)
    k = contact.stiffness(STEEL.E, STEEL.nu, R, al.E, al.nu, r_al)
    assert k == pytest.approx(4 / 3 * e_star * np.sqrt(r_star), rel=1e-14)
    # symmetric in the two spheres
    assert contact.stiffness(al.E, al.nu, r_al, STEEL.E, STEEL.nu, R) == pytest.approx(k, rel=1e-15)


def test_force_and_energy():
    k, d = 7.3e9, 1e-5
    assert contact.force(k, d) == pytest.approx(k * d**1.5, rel=1e-15)
    assert contact.force(k, -d) == 0.0  # tension: no force
    assert contact.energy(k, d) == pytest.approx(0.4 * contact.force(k, d) * d, rel=1e-15)
    # V is the integral of F: dV/d(delta) = F
    h = 1e-9
    assert (contact.energy(k, d + h) - contact.energy(k, d - h)) / (2 * h) == pytest.approx(contact.force(k, d), rel=1e-7)


def test_contact_duration_matches_integrated_collision():
    """Two steel spheres approaching at 1 m/s: integrate the collision and time it."""
    m = 4 / 3 * np.pi * R**3 * STEEL.rho
    k = contact.stiffness(STEEL.E, STEEL.nu, R, STEEL.E, STEEL.nu, R)
    m_eff, v = contact.effective_mass(m, m), 1.0

    def rhs(t, y):  # y = (delta, d delta/dt)
        return [y[1], -contact.force(k, y[0]) / m_eff]

    def separated(t, y):
        return y[0] if t > 1e-7 else 1.0

    def turning(t, y):
        return y[1]

    separated.terminal, separated.direction = True, -1
    sol = solve_ivp(rhs, (0, 1e-3), [0.0, v], events=(separated, turning), rtol=1e-12, atol=1e-20, method="DOP853")
    t_numeric = sol.t_events[0][0]
    assert contact.contact_duration(k, m_eff, v) == pytest.approx(t_numeric, rel=1e-6)
    assert contact.max_overlap(k, m_eff, v) == pytest.approx(sol.y_events[1][0][0], rel=1e-6)
    # LIGGGHTS' 2.87 is a rounded form of the same coefficient
    t_h = contact.hertz_time(m_eff, R / 2, contact.effective_modulus(STEEL.E, STEEL.nu, STEEL.E, STEEL.nu), v)
    assert t_h == pytest.approx(t_numeric, rel=2e-3)


def test_contact_duration_scales_as_v_to_minus_one_fifth():
    k, m_eff = 7.3e9, 2e-3
    ratio = contact.contact_duration(k, m_eff, 10.0) / contact.contact_duration(k, m_eff, 1.0)
    assert ratio == pytest.approx(10 ** (-0.2), rel=1e-12)


def test_material_validation():
    with pytest.raises(Exception, match="nu"):
        Material("bad", 1e9, 0.5, 1000)
    with pytest.raises(Exception, match="E"):
        Material("bad", 0.0, 0.3, 1000)
    with pytest.raises(Exception, match="material"):
        material("unobtainium")
