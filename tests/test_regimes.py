"""The rules of the oblique-impact study (granlammps.analysis.regimes) on constructed profiles."""
import math

import numpy as np
import pytest

from granlammps.analysis.regimes import equal_from, fit_r1, initial_directions, shear_profile, shear_regimes

R = 5e-3


def _profile():
    lay = np.arange(40)
    p = np.empty(40)
    p[:8] = 0.5 * 0.69 ** lay[:8]  # R1, exponential
    a = p[7] * 0.9
    p[8:16] = a - 2e-3 * (lay[8:16] - 8)  # R2
    p[16:26] = p[15] - 5e-4 * (lay[16:26] - 15)  # R3
    p[26:32] = p[25] - 1.5e-4 * (lay[26:32] - 25)  # R4
    p[32:] = p[31] * 0.3 ** (lay[32:] - 31)  # not reached: fast decay
    return p


def test_shear_regimes_rule_on_a_constructed_profile():
    p = _profile()
    reg = shear_regimes(p)
    assert reg["r1"] == (1, 7)
    assert reg["starts"] == [8, 15, 25]  # first layer whose slope to the next is the new one
    assert reg["end"] == 31
    assert fit_r1(p, math.sqrt(3) * R, reg["r1"]) == pytest.approx(-math.log(0.69) / (math.sqrt(3) * R), rel=1e-10)


def test_shear_profile_reads_the_peak_x_velocity_of_each_layer():
    p = _profile()
    t = np.linspace(0.0, 1.0, 50)
    lv = np.zeros((50, 40, 3))
    lv[:, :, 0] = np.sin(np.pi * t)[:, None] * p[None, :]  # peak p_l at mid-run
    lv[:, :, 1] = -1.0  # the normal component does not enter
    prof = shear_profile(lv, math.sqrt(3) * R)
    assert np.allclose(prof.peaks, p * np.sin(np.pi * t).max(), rtol=1e-12)
    assert prof.regimes["r1"] == (1, 7) and prof.regimes["starts"] == [8, 15, 25]
    assert prof.r1_rate == pytest.approx(-math.log(0.69) / (math.sqrt(3) * R), rel=1e-10)


def test_equal_from_and_directions_rules():
    assert equal_from([1.0, 2.0, 2.9, 3.0, 3.0], [3.0, 3.5, 3.0, 3.0, 3.05]) == 2
    assert equal_from([1.0, 1.0], [1.0, 1.01]) == 0
    lv = np.zeros((5, 2, 3))
    lv[2:, 0] = [1.0, -1.0, 0.0]  # 45 degrees into the packing (-y)
    lv[3:, 1] = [0.0, -2.0, 0.0]  # normal
    assert np.allclose(initial_directions(lv), [45.0, 90.0])
