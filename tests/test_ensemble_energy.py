"""granlammps.analysis.ensemble_energy and force_dumps on synthetic data with known answers."""
import numpy as np
import pytest

from granlammps.analysis import ensemble_energy as ee
from granlammps.analysis.force_dumps import read_force_dump


def _members(C, t, a=0.1, w=2 * np.pi / 1e-4):
    """Members of impact energy C: KE = C (1 + a sin wt) (KE(0) = C), PE = C a (1 - sin wt) (KE + PE constant)."""
    ke = np.array([c * (1.0 + a * np.sin(w * t)) for c in C])
    pe = np.array([c * a * (1.0 - np.sin(w * t)) for c in C])
    return ke, pe


def test_share_is_per_member_impact_energy():
    t = np.linspace(0, 1e-3, 1001)
    ke, _ = _members([2.0, 5.0], t)
    s = ee.ke_share(ke)
    assert s[:, 0].tolist() == [1.0, 1.0]
    np.testing.assert_allclose(s[0], s[1], rtol=1e-14)  # the same shape whatever each member's C


def test_time_mean_over_whole_periods():
    t = np.linspace(0, 1e-3, 10001)
    ke, pe = _members([2.0, 5.0], t)
    m = ee.share_means(t, ke, pe, 1e-4, 6e-4)  # five periods of the 1e-4 s oscillation
    np.testing.assert_allclose(m, 1.0, atol=1e-6)
    m = ee.share_means(t, ke, pe, 1.25e-4, 1.5e-4)  # a quarter period: mean of sin over [pi/2, pi] = 2/pi
    np.testing.assert_allclose(m, 1.0 + 0.1 * 2 / np.pi, rtol=1e-5)


def test_window_ends_at_the_earliest_boundary_time():
    t = np.linspace(0, 1e-3, 11)
    assert ee.window(t, 1e-4, np.array([5e-4, 3e-4])) == (1e-4, 3e-4)
    assert ee.window(t, 1e-4, np.array([np.inf, np.inf])) == (1e-4, 1e-3)  # never reached: the record's end
    assert ee.VIRIAL_SHARE == pytest.approx(5 / 9)


def test_force_dump_read_back_sorted_by_id(tmp_path):
    frames = {0: [(2, 1, 0.0, 0.5, 0.0, 3.25), (1, 2, 0.1, 0.0, 0.0, 0.0)],
              40: [(1, 2, 0.1, 0.0, 0.0, 1.5e-3), (2, 1, 0.0, 0.5, 0.0, 12.0)]}
    text = ""
    for step, rows in frames.items():
        text += (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n"
                 "ITEM: ATOMS id type x y z fm\n" + "".join(" ".join(map(repr, r)) + "\n" for r in rows))
    path = tmp_path / "forces.dump"
    path.write_text(text)
    steps, fm = read_force_dump(path)
    assert steps.tolist() == [0, 40]
    np.testing.assert_array_equal(fm, [[0.0, 3.25], [1.5e-3, 12.0]])
