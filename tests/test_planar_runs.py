"""Sizes files and scenes of the planar-impact studies (granlammps.analysis.planar_runs)."""
import pytest

from granlammps import run
from granlammps.analysis.drift import drifts
from granlammps.analysis.planar_runs import chain_scene, impact_scene, oblique_scene
from granlammps.scene.files import sizes
from granlammps.build.packings import hexagonal_2d
from granlammps.errors import ScenarioError
from granlammps.physics import timestep
from granlammps.reproduce.crosscheck import ordered_chain_scene

FAMILIES = ("plane-waves", "angular", "angular-two-layer")


@pytest.mark.parametrize("family", FAMILIES)
def test_sizes_of_both_modes_and_refused_mode(family):
    quick, full = sizes(family, "quick"), sizes(family, "full")
    assert set(quick) == set(full)  # the same sizes named in both modes
    assert quick["radius_m"] == full["radius_m"] == 5e-3
    assert full["dt_s"] < quick["dt_s"]  # the full sizes run longer (or compare closer): finer steps
    with pytest.raises(ScenarioError, match=r"\[sizes.medium\]"):
        sizes(family, "medium")


@pytest.mark.parametrize("family", ("plane-waves", "angular"))
@pytest.mark.parametrize("mode", ("quick", "full"))
def test_explicit_dt_is_finer_than_the_dt_rule(family, mode):
    """The files state dt explicitly because it must be finer than the default rule (t_c/100):
    velocity Verlet's O(dt^2) energy error.  At the fastest impact of the family."""
    sz = sizes(family, mode)
    v = max(sz.get("speeds_m_per_s", [1.0]))
    scene = impact_scene(hexagonal_2d(6, R=sz["radius_m"]), v, 90.0, 1e-5, sz["dt_s"], sz["every"])
    assert sz["dt_s"] < 0.1 * timestep.suggest_dt(scene)


@pytest.mark.parametrize("mode", ("quick", "full"))
def test_crosscheck_scene_records_the_fit_window_every_microsecond(mode):
    scene = ordered_chain_scene(mode)
    obs = {o.kind: o for o in scene.observers}
    assert obs["velocity"].trigger.k * scene.dt == pytest.approx(1e-6)
    assert obs["peak_force"].trigger.k * 10 == obs["velocity"].trigger.k
    assert obs["contact_force"].contacts[0] == 20 and obs["contact_force"].contacts[-1] == int(0.8 * scene.n)
    assert scene.dt < 0.1 * timestep.suggest_dt(scene)


def test_normal_impact_scene_runs_as_its_layer_chain_and_conserves():
    """A normal impact scene on the chain engine is the equivalent layer chain: every layer pair's force,
    energy and momentum conserved (RK4 at t_c/1200: drift ~1e-9, momentum to round-off)."""
    pk = hexagonal_2d(12, R=5e-3)
    res = run(impact_scene(pk, 1.0, 90.0, 1e-4, 2.5e-8, 20), "chain")
    assert res["contact_force"].shape[2] == pk.n_layers - 1
    e, p = drifts(res)
    assert e < 1e-7 and p < 1e-12
    chain = run(chain_scene(12, 1.0, 1e-4, 2.5e-8, 20, 5e-3), "chain")
    assert chain["contact_force"].shape == res["contact_force"].shape


def test_oblique_scene_records_layer_velocities_on_request():
    sz = sizes("angular", "quick")
    plain, with_v = (oblique_scene(sz, 60.0, 1e-5, velocities=v) for v in (False, True))
    assert {o.kind for o in with_v.observers} - {o.kind for o in plain.observers} == {"layer_velocity"}
    assert with_v.impact.theta_deg == 60.0 and with_v.impact.speed == sz["impact_speed_m_per_s"]
    assert with_v.name == "hex2d-1-60"
    with pytest.raises(ScenarioError, match="impact"):
        run(with_v, "chain")  # an oblique impact has no 1D equivalent
