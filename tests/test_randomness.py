"""Random property factors: distribution, bounds, reproducibility, refused inputs."""

import math

import numpy as np
import pytest
from scipy import stats

from granlammps.errors import ScenarioError
from granlammps.build.randomness import (densities_from_mass_factors, random_factors,
                                   random_property, realization_rngs, sphere_masses)

N = 200_000


@pytest.mark.parametrize("eps", [0.1, 0.5, 0.9])
def test_uniform_factors_mean_bounds_and_distribution(eps):
    f = random_factors(realization_rngs(7, 1)[0], N, eps, "uniform")
    # 1 + eps r, r ~ U[-1, 1]: std eps/sqrt(3); 5 standard errors: a false failure
    # has probability ~6e-7 (and the seed is fixed anyway)
    sigma = eps / math.sqrt(3)
    assert abs(f.mean() - 1) < 5 * sigma / math.sqrt(N)
    assert f.min() >= 1 - eps and f.max() <= 1 + eps
    assert f.std() == pytest.approx(sigma, rel=0.01)
    assert stats.kstest((f - 1) / eps, stats.uniform(-1, 2).cdf).pvalue > 1e-3


@pytest.mark.parametrize("eps", [0.1, 0.6, 0.9])
def test_normal_factors_are_truncated_at_three_sigma(eps):
    f = random_factors(realization_rngs(8, 1)[0], N, eps, "normal")
    sigma = eps / 3  # the truncated law has a smaller std: the bound below is conservative
    assert abs(f.mean() - 1) < 5 * sigma / math.sqrt(N)
    assert f.min() >= 1 - eps and f.max() <= 1 + eps
    truncated = stats.truncnorm(-3, 3)  # resampling outside [1-eps, 1+eps] = +-3 sigma
    assert f.std() == pytest.approx(sigma * truncated.std(), rel=0.01)
    assert stats.kstest((f - 1) / sigma, truncated.cdf).pvalue > 1e-3


@pytest.mark.parametrize("dist", ["uniform", "normal"])
def test_eps_zero_gives_ordered(dist):
    assert np.array_equal(random_factors(realization_rngs(1, 1)[0], (3, 4), 0.0, dist), np.ones((3, 4)))


def test_same_seed_same_draws_and_realizations_independent_of_ensemble_size():
    a = [random_factors(r, 50, 0.5) for r in realization_rngs(123, 3)]
    b = [random_factors(r, 50, 0.5) for r in realization_rngs(123, 10)]
    for k in range(3):
        assert np.array_equal(a[k], b[k])
    assert not np.array_equal(b[0], b[1])
    c = random_factors(realization_rngs(124, 1)[0], 50, 0.5)
    assert not np.array_equal(a[0], c)


def test_densities_give_the_randomised_masses():
    radii = np.array([5e-3, (math.sqrt(2) - 1) * 5e-3, 5e-3])
    factors = np.array([0.5, 1.0, 1.7])
    rho = densities_from_mass_factors(7850.0, factors)
    m0 = 4 / 3 * math.pi * radii**3 * 7850.0
    assert np.allclose(sphere_masses(radii, rho), m0 * factors, rtol=1e-15)
    assert np.allclose(random_property(realization_rngs(3, 1)[0], 200e9, 4, 0.0), 200e9)


@pytest.mark.parametrize("eps", [1.0, 1.5, -0.1, float("nan")])
@pytest.mark.parametrize("dist", ["uniform", "normal"])
def test_eps_outside_range_is_refused(eps, dist):
    with pytest.raises(ScenarioError, match=r"eps.*\[0, 1\)"):
        random_factors(realization_rngs(1, 1)[0], 10, eps, dist)


def test_other_refused_inputs():
    with pytest.raises(ScenarioError, match="dist"):
        random_factors(realization_rngs(1, 1)[0], 10, 0.3, "lognormal")
    with pytest.raises(ScenarioError, match="seed"):
        realization_rngs(-1, 2)
    with pytest.raises(ScenarioError, match="seed"):
        realization_rngs(None, 2)
    with pytest.raises(ScenarioError, match="n_realizations"):
        realization_rngs(1, -2)
