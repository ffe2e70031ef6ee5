"""Impact velocities: directions, momentum, energy, refused inputs."""

import math

import numpy as np
import pytest

from granlammps.build import impacts as I
from granlammps.build import packings as P
from granlammps.errors import ScenarioError
from granlammps.build.randomness import sphere_masses

R = 5e-3


def test_point_impact_momentum_zero_energy_and_directions():
    p = P.square_intruder_2d(6, R_b=R)
    v = I.point(p)  # default speed sqrt(2) m/s
    moving = np.flatnonzero(np.any(v != 0, axis=1))
    k, bigs = P.central_intruder(p)
    assert set(moving) == set(bigs) and np.all(p.kinds[moving] == 0)
    m = sphere_masses(p.radii, 7850.0)
    assert np.allclose(m[moving], m[moving[0]])
    momentum = (m[:, None] * v).sum(axis=0)
    assert np.all(np.abs(momentum) <= 1e-15 * m[moving[0]])
    energy = 0.5 * (m * (v**2).sum(axis=1)).sum()
    assert energy == pytest.approx(4 * 0.5 * m[moving[0]] * 2.0, rel=1e-14)
    # along the diagonals (|vx| = |vy| = 1 m/s), away from the central intruder
    assert np.allclose(np.abs(v[bigs, :2]), 1.0, rtol=1e-15) and np.all(v[:, 2] == 0)
    outward = ((p.positions[bigs] - p.positions[k]) * v[bigs]).sum(axis=1)
    assert np.all(outward > 0)
    assert {tuple(np.sign(row[:2])) for row in v[bigs]} == {(1, 1), (-1, 1), (-1, -1), (1, -1)}


def test_point_impact_needs_point_mode_square_packing():
    with pytest.raises(ScenarioError, match="packing"):
        I.point(P.square_intruder_2d(4, mode="planar"))
    with pytest.raises(ScenarioError, match="packing"):
        I.point(P.hexagonal_2d(4))


@pytest.mark.parametrize("p", [P.hexagonal_2d(5), P.fcc(4), P.bcc(4),
                               P.square_intruder_2d(3, mode="planar")], ids=lambda p: p.lattice)
def test_planar_normal_and_shear(p):
    normal = I.planar(p, 2.0, 90)
    top = p.layers == 0
    assert np.all(normal[~top] == 0)
    assert np.all(normal[top, 0] == 0)  # no x component, exactly
    assert np.all(normal[top, p.axis] == -2.0)  # into the packing (-axis)
    shear = I.planar(p, 2.0, 0)
    assert np.all(shear[top, p.axis] == 0) and np.all(shear[top, 0] == 2.0)
    oblique = I.planar(p, 2.0, 30)
    assert np.allclose(np.linalg.norm(oblique[top], axis=1), 2.0, rtol=1e-15)
    assert np.allclose(oblique[top, p.axis] / oblique[top, 0], -math.tan(math.radians(30)))


@pytest.mark.parametrize("theta", [-1.0, 90.5, 180, float("nan")])
def test_planar_angle_outside_range_is_refused(theta):
    with pytest.raises(ScenarioError, match=r"theta_deg.*\[0, 90\]"):
        I.planar(P.fcc(3), 1.0, theta)


def test_single_bead_along_propagation():
    c = P.chain(4, R=R)
    v = I.single_bead(c, speed=1.0)
    assert np.array_equal(v[0], [1.0, 0, 0]) and np.all(v[1:] == 0)
    f = P.fcc(3)
    top = int(np.flatnonzero(f.layers == 0)[0])
    v = I.single_bead(f, index=top, speed=0.5)
    assert np.array_equal(v[top], [0, 0, -0.5])
    with pytest.raises(ScenarioError, match="index"):
        I.single_bead(c, index=4)
    with pytest.raises(ScenarioError, match="speed"):
        I.single_bead(c, speed=-1.0)
