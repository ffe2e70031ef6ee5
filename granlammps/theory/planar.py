"""Closed forms of planar waves in monodisperse packings (SPEC.md §4, (4.10)-(4.20)).

SI units unless a name says ``hat`` (non-dimensional, (4.13)).

Speed-force relation of the leading solitary pulse.  A laterally periodic
packing under normal impact is a 1D chain of layers (spacing h, one sphere
mass m per lateral site, stiffness f k with f = n_c h_bar^{5/2},
h_bar = h/(2R)).  The chain's solitary wave moves h f^{1/3} / (2R) times
faster than in the 1D chain of the same spheres at the same *chain* force;
the chain force per sphere is n_c h_bar times the force F_m of one contact,
so, in terms of the contact force,

    V = n_c^{1/2} h_bar^2 B F_m^{1/6}                               (4.14)

with B of the 1D chain (4.10).  ``speed_factor(n_c, h_bar)`` is
n_c^{1/2} h_bar^2; :data:`THESIS_FACTOR` holds the constants the thesis
states (4.11, 4.12).
"""
from __future__ import annotations

import math

import numpy as np

from granlammps.physics.contact import stiffness
from granlammps.errors import require

SQRT3 = math.sqrt(3.0)

#: V / (B F_m^{1/6}) as stated by the thesis: (4.11), (4.12); HCP = FCC; 1D chain = 1.
THESIS_FACTOR = {
    "chain": 1.0,
    "hex2d": 3.0 / (2.0 * math.sqrt(2.0)),
    "fcc": 2.0 / SQRT3,
    "hcp": 2.0 / SQRT3,
    "bcc": 1.0,
}


def B_constant(E, nu, R, rho):
    """B of V = B F_m^{1/6} (4.10) [m/s N^{-1/6}]: (384/(125 pi^3))^{1/6} (E/(R rho^{3/2}(1-nu^2)))^{1/3}."""
    return (384.0 / (125.0 * math.pi**3)) ** (1 / 6) * (E / (R * rho**1.5 * (1.0 - nu**2))) ** (1 / 3)


def speed_factor(n_c, h_bar):
    """n_c^{1/2} h_bar^2: V / (B F_m^{1/6}) of a packing with n_c contacts at cos(phi) = h_bar (4.14)."""
    return np.sqrt(n_c) * np.asarray(h_bar, float) ** 2


def contact_stiffness(E, nu, R):
    """K = (4/3) E* sqrt(R/2) of two equal spheres [N/m^1.5], E* = E/(2(1-nu^2))."""
    return stiffness(E, nu, R, E, nu, R)


def sphere_mass(R, rho):
    """m = (4/3) pi R^3 rho [kg]."""
    return 4.0 / 3.0 * math.pi * R**3 * rho


def time_scale(E, nu, R, rho):
    """beta = (m / (K sqrt(R)))^{1/2} [s]: non-dimensional time tau = t / beta."""
    return math.sqrt(sphere_mass(R, rho) / (contact_stiffness(E, nu, R) * math.sqrt(R)))


def velocity_hat(V, E, nu, R, rho):
    """V_hat = (m/(K R^{5/2}))^{1/2} V = V beta / R (4.13); V [m/s]."""
    return np.asarray(V, float) * time_scale(E, nu, R, rho) / R


def force_hat(F, E, nu, R):
    """F_hat = F / (K R^{3/2}) (4.13); F [N]."""
    return np.asarray(F, float) / (contact_stiffness(E, nu, R) * R**1.5)


def B_hat() -> float:
    """B in the units (4.13): V_hat = B_hat F_hat^{1/6} for the 1D chain (material independent).

    With m = (4/3) pi R^3 rho and K = sqrt2 E sqrt(R) / (3 (1 - nu^2)):
    B_hat = (384/(125 pi^3))^{1/6} (2 sqrt2 pi)^{1/2} (sqrt2/3)^{1/6}, whose sixth power is
    384 * 32 / 375 = 4096/125, so B_hat = 4/sqrt5 exactly.
    """
    return (384.0 / (125.0 * math.pi**3)) ** (1 / 6) * math.sqrt(2 * math.sqrt(2) * math.pi) \
        * (math.sqrt(2) / 3) ** (1 / 6)


def coefficient(n_c, h_bar) -> float:
    """c of V_hat = c F_hat^{1/6} derived from the geometry: n_c^{1/2} h_bar^2 B_hat."""
    return float(speed_factor(n_c, h_bar) * B_hat())


# --------------------------------------------------------------------------
# Oblique impact on the 2D hexagonal packing


def _theta(theta_deg):
    t = np.asarray(theta_deg, float)
    require(bool(np.all(np.isfinite(t) & (t >= 0) & (t <= 90))), "theta_deg", "in [0, 90] degrees", theta_deg)
    return np.radians(t)


def contact_projections(theta_deg):
    """(cos(60-theta), cos(120-theta)): the impact velocity's share along contacts II and I.

    Contact II joins a sphere to its lower neighbour at +x (branch at 60
    degrees below the layer), contact I to the one at -x (120 degrees).
    A negative share means that contact opens.
    """
    t = _theta(theta_deg)
    return np.cos(np.radians(60.0) - t), np.cos(np.radians(120.0) - t)


def amplitude_ratio(theta_deg):
    """F_m(theta)/F_m0 ~ [cos^2(60 - theta)]^{3/5} (4.15)-(4.17), an upper bound for theta <= 30 deg.

    F_m0: the leading-pulse amplitude when the whole impact velocity v_p0 acts
    along one line of contacts (a 1D chain struck at v_p0).  Written as
    [(3 - 2 cos^2 theta + sqrt3 sin 2 theta)/4]^{3/5}.
    """
    t = _theta(theta_deg)
    return (0.25 * (3.0 - 2.0 * np.cos(t) ** 2 + SQRT3 * np.sin(2 * t))) ** 0.6


def direction_step(theta_deg):
    """alpha [deg] of the next layer's motion from the direction theta [deg] of this one (4.18)-(4.20).

    tan alpha = sqrt3 (a + b)/(a - b), a = <cos(60-theta)>^{6/5}, b = <cos(120-theta)>^{6/5}
    (<x> = max(x, 0): an opening contact pushes nothing); alpha = 90 when a = b.
    """
    c2, c1 = contact_projections(theta_deg)
    a, b = np.maximum(c2, 0.0) ** 1.2, np.maximum(c1, 0.0) ** 1.2
    return np.degrees(np.arctan2(SQRT3 * (a + b), a - b))


def direction_sequence(theta_deg: float, n_layers: int, tol_deg: float = 1e-6) -> np.ndarray:
    """alpha of layers 0 .. n_layers-1 by iterating (4.20) from alpha_0 = theta [deg].

    Once alpha is within ``tol_deg`` of 90 it is kept at 90 (the iteration's stop rule).
    """
    require(int(n_layers) == n_layers and n_layers >= 1, "n_layers", "an integer >= 1", n_layers)
    out = np.empty(int(n_layers))
    _theta(theta_deg)
    alpha = float(theta_deg)
    for i in range(int(n_layers)):
        out[i] = alpha
        alpha = 90.0 if abs(90.0 - alpha) <= tol_deg else float(direction_step(alpha))
    return out
