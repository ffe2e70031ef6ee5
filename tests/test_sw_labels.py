"""Names of the dimer solitary waves matched to the asymptotic roots, and minima deep relative to their scale."""
import numpy as np
import pytest

from granlammps.analysis.minima import local_minima
from granlammps.analysis.sw_labels import label_solitary_waves
from granlammps.errors import ScenarioError

# the asymptotic roots at alpha = 0.6436 above 0.005 (theory.dimer_asymptotic.solitary_eps, (0.002, 0.6), 100)
ROOTS = [0.0051089, 0.0064842, 0.0085064, 0.0116606, 0.0169963, 0.0271987, 0.0515470, 0.1535292]


def test_names_follow_the_roots_not_the_count():
    # the full scan's minima (dimer-eps-scan --full, prominence 1e-4 / relative 0.5): SW1 (~0.0085) is not
    # resolved by the 0.001 grid, so counting from the smallest would call 0.012 "SW1"
    found = [0.01201, 0.01702, 0.02734, 0.05249, 0.16501, 0.46946, 0.81508]
    names = label_solitary_waves(found, ROOTS)
    assert names == dict(zip(["SW2", "SW3", "SW4", "SW5", "SW6", "SW7", "SW8"], found))
    # the quick grid (eps >= 0.12) finds SW6..SW8 only
    assert list(label_solitary_waves(found[4:], ROOTS)) == ["SW6", "SW7", "SW8"]
    # a minimum below SW1 takes the name of its own root
    assert list(label_solitary_waves([0.0065, 0.0086], ROOTS)) == ["below-SW1-1", "SW1"]


def test_unmatched_and_shared_roots_are_named_so():
    names = label_solitary_waves([0.0116, 0.0125, 0.038], ROOTS)  # 0.038: between SW4 and SW5, > 1.3x from both
    assert names == {"SW2": 0.0116, "unmatched-0.0125": 0.0125, "unmatched-0.038": 0.038}
    with pytest.raises(ScenarioError, match="roots"):
        label_solitary_waves([0.1], [])
    with pytest.raises(ScenarioError, match="match"):
        label_solitary_waves([0.1], ROOTS, match=1.0)


def test_relative_prominence_keeps_deep_minima_of_a_small_curve():
    # the full scan's loss near eps ~0.012 and 0.017 (measured values, dimer-eps-scan --full): minima 5.8e-5
    # and 4.6e-6 below maxima 3.4e-4 .. 1.7e-3, and noise ripples of ~1e-6 near eps -> 0
    loss = np.array([4.0e-8, 6.2e-7, 1.46e-6, 2.6e-6, 1.82e-6, 3.4e-5, 5.1e-5, 3.35e-4, 1.0e-4, 5.8e-5, 5.9e-4,
                     1.19e-3, 2.96e-4, 4.6e-6, 4.5e-4, 1.67e-3, 5.9e-3, 5.4e-5, 3.3e-3])
    assert list(local_minima(loss, 2e-3)) == [17]  # the old absolute threshold: only the deep SW4
    assert list(local_minima(loss, 1e-4, 0.5)) == [9, 13, 17]  # SW2, SW3, SW4; the ripple at index 4 is not
    assert 4 in local_minima(loss, 0.0)  # ... though it is a minimum
    with pytest.raises(ScenarioError, match="relative"):
        local_minima(loss, 1e-4, 1.5)
