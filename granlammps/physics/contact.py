"""Hertz contact law between two elastic spheres (SPEC.md §1), SI units.

F = k <delta>^{3/2}, k = (4/3) E* sqrt(R*),
E* = E_i E_j / [E_j (1 - nu_i^2) + E_i (1 - nu_j^2)],  R* = R_i R_j / (R_i + R_j),
V = (2/5) k delta^{5/2}.  All functions accept NumPy arrays and broadcast.
"""
from __future__ import annotations

import numpy as np


def effective_modulus(E_i, nu_i, E_j, nu_j):
    """E* [Pa] of two spheres."""
    E_i, E_j = np.asarray(E_i, float), np.asarray(E_j, float)
    return E_i * E_j / (E_j * (1.0 - np.asarray(nu_i) ** 2) + E_i * (1.0 - np.asarray(nu_j) ** 2))


def effective_radius(R_i, R_j):
    """R* [m] of two spheres."""
    R_i, R_j = np.asarray(R_i, float), np.asarray(R_j, float)
    return R_i * R_j / (R_i + R_j)


def stiffness(E_i, nu_i, R_i, E_j, nu_j, R_j):
    """Hertz constant k_ij [N/m^{3/2}] of two spheres."""
    return 4.0 / 3.0 * effective_modulus(E_i, nu_i, E_j, nu_j) * np.sqrt(effective_radius(R_i, R_j))


def force(k, delta):
    """Normal force [N] for overlap delta [m] (compression only)."""
    d = np.maximum(np.asarray(delta, float), 0.0)
    return k * d * np.sqrt(d)


def energy(k, delta):
    """Contact energy V = (2/5) k <delta>^{5/2} [J]."""
    d = np.maximum(np.asarray(delta, float), 0.0)
    return 0.4 * k * d * d * np.sqrt(d)


def effective_mass(m_i, m_j):
    """Reduced mass [kg]."""
    m_i, m_j = np.asarray(m_i, float), np.asarray(m_j, float)
    return m_i * m_j / (m_i + m_j)


def max_overlap(k, m_eff, v):
    """Largest overlap [m] in a head-on Hertz collision at approach speed v [m/s].

    From energy: (1/2) m* v^2 = (2/5) k delta_max^{5/2}.
    """
    return (1.25 * m_eff * np.asarray(v, float) ** 2 / k) ** 0.4


def contact_duration(k, m_eff, v):
    """Duration [s] of a head-on Hertz collision at approach speed v [m/s].

    t = 2 (delta_max / v) * integral_0^1 dx / sqrt(1 - x^{5/2})
      = 2.9432 delta_max / v.
    """
    return 2.0 * _COLLISION_INTEGRAL * max_overlap(k, m_eff, v) / np.asarray(v, float)


def hertz_time(m_eff, R_eff, E_eff, v):
    """LIGGGHTS' Hertz contact time t_H = 2.87 (m*^2/(R* E*^2 v))^{1/5} [s] (SPEC.md §1).

    With k = (4/3) E* sqrt(R*) this is the same quantity as
    :func:`contact_duration` written with E* and R*.
    """
    return 2.87 * (np.asarray(m_eff, float) ** 2 / (R_eff * E_eff**2 * np.asarray(v, float))) ** 0.2


def nesterenko_A(E, nu, R, rho):
    """A of V_s = A F_m^{1/6} (2.11) in SI: 0.68 (E/(R rho^{3/2} (1 - nu^2)))^{1/3}."""
    return 0.68 * (E / (R * rho**1.5 * (1.0 - nu**2))) ** (1.0 / 3.0)


def _collision_integral() -> float:
    """integral_0^1 dx / sqrt(1 - x^{5/2}) = sqrt(pi) Gamma(7/5) / Gamma(9/10)."""
    from math import gamma, pi, sqrt

    return sqrt(pi) * gamma(1.4) / gamma(0.9)


_COLLISION_INTEGRAL = _collision_integral()
