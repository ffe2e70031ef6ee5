"""Plane waves in LAMMPS packings vs the 1D chain and the closed forms; the rules of the angular study."""
import math

import numpy as np
import pytest

from granlammps.build.layers import layer_geometry
from granlammps.build.packings import bcc, fcc, hcp, hexagonal_2d
from granlammps.reproduce import Context
from granlammps.reproduce.angular import equal_from, fit_r1, initial_directions, shear_regimes
from granlammps.reproduce.plane_waves import chain_run, normalised, packing_run
from granlammps.theory import planar, two_layer

R = 5e-3


def _ctx(tmp_path):
    return Context(id="test", mode="quick", seed=1, out=tmp_path)


def _coeff(run):
    vh, fh = normalised(run)
    return vh / fh ** (1 / 6)


@pytest.mark.parametrize("make", [hexagonal_2d, bcc])
def test_packing_coefficient_matches_derivation_and_chain(tmp_path, make):
    pk = make(30, R=R)
    g = layer_geometry(pk)
    run = packing_run(_ctx(tmp_path), pk.lattice, pk, 1.0, 90.0, 2.5e-8, 20)
    c = _coeff(run)
    assert c == pytest.approx(planar.coefficient(g.n_c, g.h_bar), rel=0.03)
    # the LAMMPS packing and the 1D chain (chain engine) deviate from the long-wave B alike
    chain = _coeff(chain_run(30, 1.0, 2.5e-8, 20))
    assert c / planar.coefficient(g.n_c, g.h_bar) == pytest.approx(chain / planar.B_hat(), rel=2e-3)
    assert run.energy_rel_drift < 1e-6  # velocity Verlet, dt = 2.5e-8 s: O(dt^2) error ~ 6e-7
    assert run.momentum_rel_drift < 1e-12


@pytest.mark.slow
def test_hcp_equals_fcc(tmp_path):
    c = [_coeff(packing_run(_ctx(tmp_path), m.__name__, m(30, R=R), 0.5, 90.0, 2.5e-8, 20)) for m in (fcc, hcp)]
    assert c[0] == pytest.approx(c[1], rel=1e-3)


def test_shear_regimes_rule_on_a_constructed_profile():
    lay = np.arange(40)
    p = np.empty(40)
    p[:8] = 0.5 * 0.69 ** lay[:8]  # R1, exponential
    a = p[7] * 0.9
    p[8:16] = a - 2e-3 * (lay[8:16] - 8)  # R2
    p[16:26] = p[15] - 5e-4 * (lay[16:26] - 15)  # R3
    p[26:32] = p[25] - 1.5e-4 * (lay[26:32] - 25)  # R4
    p[32:] = p[31] * 0.3 ** (lay[32:] - 31)  # not reached: fast decay
    reg = shear_regimes(p)
    assert reg["r1"] == (1, 7)
    assert reg["starts"] == [8, 15, 25]  # first layer whose slope to the next is the new one
    assert reg["end"] == 31
    assert fit_r1(p, math.sqrt(3) * R, reg["r1"]) == pytest.approx(-math.log(0.69) / (math.sqrt(3) * R), rel=1e-10)


def test_equal_from_and_directions_rules():
    assert equal_from([1.0, 2.0, 2.9, 3.0, 3.0], [3.0, 3.5, 3.0, 3.0, 3.05]) == 2
    lv = np.zeros((5, 2, 3))
    lv[2:, 0] = [1.0, -1.0, 0.0]  # 45 degrees into the packing (-y)
    lv[3:, 1] = [0.0, -2.0, 0.0]  # normal
    assert np.allclose(initial_directions(lv), [45.0, 90.0])


def test_two_layer_ode_424_against_lammps(tmp_path):
    """The two-layer periodic system in LAMMPS follows (4.24) to 1e-2 (theta = 60, 1 m/s)."""
    from granlammps.reproduce.angular_two_layer import LammpsTwoLayer, _scales

    _, vs = _scales()
    v0 = 1.0 / vs
    du0, dv0 = v0 * 0.5, v0 * math.sqrt(3) / 2
    t, du, dv, res = LammpsTwoLayer(_ctx(tmp_path)).run(du0, dv0)
    ode = two_layer.collide(du0, dv0, "4.24", t_out=t)
    n = ode.t.size
    assert n > 50
    assert np.max(np.abs(du[:n] - ode.y[2])) < 1e-2 * np.max(np.abs(ode.y[2]))
    assert np.max(np.abs(dv[:n] - ode.y[3])) < 1e-2 * np.max(np.abs(ode.y[3]))
    # after separation LAMMPS' relative velocities are the ODE's final ones
    assert du[-1] == pytest.approx(ode.du_final, rel=1e-2)
