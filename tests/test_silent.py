"""granlammps.analysis.silent: the diagonal of the folded packing and the silent-region rule."""
import numpy as np
import pytest

from granlammps.analysis import quadrants, silent
from granlammps.build.packings import square_intruder_2d


def test_rule_on_a_profile_with_a_loud_tail():
    F = np.array([5.0, 6.0, 0.5, 0.2, 0.1, 3.0, 10.0, 2.0, 0.0])
    r = silent.silent_region(F)
    # front: last above 1 % of 10 (index 7); lead: first local max inward (6); the pulse extends to 5
    # (3 >= 20 % of 10); behind it 0.1, 0.2, 0.5 are quiet and 6 is loud: extent 3
    assert (r.front, r.lead, r.lead_force, r.back, r.extent) == (7, 6, 10.0, 5, 3)


def test_rule_silent_to_the_centre_and_empty_profile():
    r = silent.silent_region([0.0, 0.0, 0.0, 1.0, 5.0, 1.0])
    assert (r.front, r.lead, r.back, r.extent) == (5, 4, 3, 3)
    assert silent.silent_region(np.zeros(4)).front == -1
    assert silent.silent_extents(np.array([[[0.0, 0.0, 0.0, 1.0, 5.0, 1.0]] * 2])).tolist() == [[3, 3]]


def test_diagonal_profiles_of_a_symmetric_field_on_the_packing():
    pk = square_intruder_2d(10)
    q = quadrants.quadrants(pk.positions, pk.kinds, 0)
    d = silent.diagonal_sites(q.xy)
    assert len(d) == 5  # big spheres (k + 1/2) sqrt2 2R_b from the centre, k = 0..4
    np.testing.assert_allclose(q.xy[d, 0], (np.arange(5) + 0.5) * 2 * 5e-3)
    r = np.hypot(pk.positions[:, 0], pk.positions[:, 1])
    field = np.exp(-r / 0.02)  # any function of the distance: the same in every quadrant
    maps = np.stack([field, 2 * field])[None]  # (B=1, T=2, N)
    prof = silent.diagonal_profiles(maps, q.index, d)
    assert prof.shape == (4, 2, 5)
    expect = np.exp(-(np.arange(5) + 0.5) * np.sqrt(2) * 1e-2 / 0.02)
    for s in range(4):
        np.testing.assert_allclose(prof[s, 0], expect, rtol=1e-12)
        np.testing.assert_allclose(prof[s, 1], 2 * expect, rtol=1e-12)


def test_diagonal_profiles_keep_runs_and_quadrants_apart():
    pk = square_intruder_2d(6)
    q = quadrants.quadrants(pk.positions, pk.kinds, 0)
    d = silent.diagonal_sites(q.xy)
    maps = np.zeros((2, 1, pk.n))
    maps[1, 0, q.index[2, d[0]]] = 7.0  # run 1, quadrant 2, first diagonal sphere
    prof = silent.diagonal_profiles(maps, q.index, d)
    assert prof.shape == (8, 1, 3)
    assert prof[4 + 2, 0, 0] == 7.0 and prof.sum() == pytest.approx(7.0)
