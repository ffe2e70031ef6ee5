"""Malformed API arguments, generated (Hypothesis): ChainScene, ChainScene.uniform, the packing scenes and their
builders, Ensemble, the observers and triggers, ``granlammps.run`` with a bad engine, BeamScene, the dimer chain
and the CLI.  Each bad argument raises a ScenarioError naming the field and the allowed range -- never another
exception -- and a huge size is refused before anything of that size is allocated (tracemalloc).  Mixed draws
(each argument valid or not) must give a scene or a ScenarioError; ``--hypothesis-show-statistics`` counts the
outcomes ("valid" / "refused: <field>").
"""
from __future__ import annotations

import math
import re
import subprocess
import sys
import tracemalloc
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, currently_in_test_context, event, given, settings
from hypothesis import strategies as st

import granlammps
from granlammps import cli
from granlammps.build import packings
from granlammps.engines import ENGINES
from granlammps.errors import ScenarioError
from granlammps.observe import (At, AtEnd, ContactForce, Energy, Every, LayerVelocity, ParticleVelocity,
                                PeakContactForce, PeakForce, Snapshot)
from granlammps.physics.materials import STEEL, Material
from granlammps.physics.timestep import stability_limit
from granlammps.scene.beam import BeamChain, BeamScene, NodeDisplacement
from granlammps.scene.chain import ChainRandomness, ChainScene
from granlammps.scene.dimer import dimer_scene
from granlammps.scene.ensemble import Ensemble
from granlammps.scene.packing import Impact, MassRandomness, PackingScene

FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
MIXED = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# ----------------------------------------------------------------------------- values

finite = st.floats(allow_nan=False, allow_infinity=False)
non_finite = st.sampled_from([math.nan, math.inf, -math.inf])
text = st.text(max_size=6)
not_text = st.one_of(st.booleans(), st.none(), st.lists(st.integers(-2, 2), min_size=2, max_size=3),
                     st.dictionaries(st.just("a"), st.integers(), max_size=1), st.just(object()), st.just(1j))
junk = st.one_of(text, not_text)  # for numbers: any string is wrong; for names use not_a(choices)


def not_a(choices):
    """Anything but one of the names ``choices``."""
    return st.one_of(text.filter(lambda s: s not in choices), not_text)

scalar_junk = st.one_of(text, st.booleans(), st.none(), st.dictionaries(st.just("a"), st.integers(), max_size=1),
                        st.just(object()), st.just(1j))  # junk that no per-bead array of any length accepts
not_positive = st.one_of(st.floats(max_value=0.0, allow_nan=False), non_finite, junk)
negative = st.one_of(st.floats(max_value=-1e-300, allow_nan=False), non_finite, junk)
not_a_count = st.one_of(st.integers(max_value=1), st.integers(min_value=10**7 + 1, max_value=10**15),
                        st.floats().filter(lambda x: not (math.isfinite(x) and x.is_integer())), junk)


def maybe(valid, bad):
    """Mostly ``valid``, one draw in five ``bad``: mixed draws where several arguments are often valid at once."""
    return st.integers(0, 4).flatmap(lambda k: bad if k == 0 else valid)


def _count(outcome: str) -> None:
    if currently_in_test_context():
        event(outcome)


def attempt(build):
    """``build()``: the object, or the ScenarioError it raised (anything else propagates: a failed test)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # stable but coarse dt: a warning, not an error
        try:
            obj = build()
        except ScenarioError as exc:
            _count(f"refused: {str(exc).split(':')[0][:40]}")
            return exc
    _count("valid")
    return obj


def refused(build, *fields):
    """``build()`` raises a one-line ScenarioError naming one of ``fields`` and what is allowed."""
    result = attempt(build)
    assert isinstance(result, ScenarioError), f"accepted: {result!r}"
    msg = str(result)
    assert "\n" not in msg and any(f in msg for f in fields), (fields, msg)
    assert re.search(r"must be|unknown key|give one of|cannot run", msg), msg
    return msg


def _chain(**kw) -> dict:
    args = dict(radii=np.full(4, 5e-3), masses=np.full(4, 4e-3), E=200e9, nu=0.3, impact_velocity=1.0, dt=1e-8,
                steps=10)
    return args | kw


# ----------------------------------------------------------------------------- ChainScene

CHAIN_BAD = {
    "radii": st.one_of(st.floats(max_value=0.0, allow_nan=False), non_finite, scalar_junk,
                       st.lists(st.floats(max_value=0.0), min_size=4, max_size=4),
                       st.just([[5e-3, 5e-3], [5e-3]]), st.just(np.ones((2, 2)))),
    "masses": st.one_of(not_positive, st.lists(finite, min_size=5, max_size=6)),
    "E": not_positive,
    "nu": st.one_of(st.floats(min_value=0.5), st.floats(max_value=-1.0), non_finite, junk),
    "impact_velocity": st.one_of(non_finite, junk, st.sampled_from([1e300, -1e300])),
    "dt": not_positive,
    "steps": st.one_of(st.integers(max_value=0), st.integers(min_value=10**10 + 1), st.floats(0.1, 9.9).filter(
        lambda x: not x.is_integer()), non_finite, junk),
    "observers": st.one_of(st.integers(), text, st.just(Energy()), st.just((1, 2)), st.just((Energy(5),)),
                           st.just((Energy(), Energy(Every(2))))),
    "gaps": st.one_of(st.lists(st.floats(max_value=-1e-300, allow_nan=False), min_size=3, max_size=3), non_finite,
                      st.lists(finite, min_size=4, max_size=5), scalar_junk.filter(lambda v: v is not None)),
    "precompression": negative,
    "seed": st.one_of(st.integers(max_value=-1), st.floats(0.1, 0.9), text),
    "density": st.one_of(not_positive.filter(lambda v: v is not None), st.lists(finite, min_size=2, max_size=3)),
    "randomness": st.one_of(st.dictionaries(text, st.integers(), max_size=1), st.integers(min_value=1), text),
    "realization": st.one_of(st.integers(max_value=-1), st.floats(0.1, 0.9), text),
    "stiffness": st.one_of(st.floats(max_value=0.0, allow_nan=False), non_finite,
                           scalar_junk.filter(lambda v: v is not None), st.lists(finite, min_size=4, max_size=5)),
    "stiffness2": st.one_of(st.floats(max_value=-1e-300, allow_nan=False), non_finite, st.just([1.0])),
}
CHAIN_FIELD = {"radii": "chain.radius_m", "masses": "chain.mass_kg", "E": "chain.E_Pa", "nu": "chain.nu",
               "impact_velocity": "chain.impact_velocity_m_per_s", "dt": "time.dt_s", "steps": "time.duration_s",
               "observers": "observe", "gaps": "chain.gaps_m", "precompression": "chain.precompression_m",
               "seed": "seed", "density": "chain.density_kg_per_m3", "randomness": "randomness",
               "realization": "realization", "stiffness": "chain.stiffness", "stiffness2": "chain.stiffness2"}


@FUZZ
@given(st.data())
def test_chain_scene_refuses_each_bad_argument_naming_its_field(data):
    name = data.draw(st.sampled_from(sorted(CHAIN_BAD)), label="argument")
    value = data.draw(CHAIN_BAD[name], label="value")
    fields = [CHAIN_FIELD[name]] + (["chain.n_beads"] if name == "radii" else [])
    refused(lambda: ChainScene(**_chain(**{name: value})), *fields)


@FUZZ
@given(gap=st.floats(-1e-2, -1e-300), pre=st.floats(0.0, 1e-3), at=st.integers(0, 2))
def test_overlapping_beads_are_refused_whatever_the_precompression(gap, pre, at):
    # a static overlap is precompression_m (uniform); a negative gap (an overlap of one contact) is refused
    gaps = np.zeros(3)
    gaps[at] = gap
    msg = refused(lambda: ChainScene(**_chain(gaps=gaps, precompression=pre)), "chain.gaps_m")
    assert ">= 0 m" in msg and f"at index {at}" in msg


# ----------------------------------------------------------------------------- ChainScene.uniform

UNIFORM_BAD = {
    "n": not_a_count,
    "radius": not_positive,
    "mat": st.one_of(text, st.integers(), st.none()),
    "impact_velocity": st.one_of(non_finite, junk, st.sampled_from([1e300, -1e300])),
    "duration": st.one_of(not_positive, st.floats(min_value=1e4, max_value=1e300)),
    "dt": not_positive.filter(lambda v: v is not None),
    "observers": st.one_of(st.integers(), st.just(Energy()), st.just(("energy",))),
}
UNIFORM_FIELD = {"n": "chain.n_beads", "radius": "chain.radius_m", "mat": "mat", "duration": "time.duration_s",
                 "dt": "time.dt_s", "impact_velocity": "chain.impact_velocity_m_per_s", "observers": "observe"}


@FUZZ
@given(st.data())
def test_uniform_chain_refuses_each_bad_argument(data):
    name = data.draw(st.sampled_from(sorted(UNIFORM_BAD)), label="argument")
    value = data.draw(UNIFORM_BAD[name], label="value")
    refused(lambda: ChainScene.uniform(**({"n": 5, "duration": 1e-5} | {name: value})), UNIFORM_FIELD[name])


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["gap", "precompresion", "seeds", "randomnes", "stifness", "realisation", "names"]))
def test_uniform_chain_refuses_an_unknown_keyword_naming_the_nearest(typo):
    msg = refused(lambda: ChainScene.uniform(5, duration=1e-5, **{typo: 1}), "ChainScene.uniform: unknown key")
    assert re.search(r"did you mean '(gaps|precompression|seed|randomness|stiffness|realization|name)'\?", msg), msg


@MIXED
@given(n=maybe(st.integers(2, 200), not_a_count), radius=maybe(st.floats(1e-4, 0.1), not_positive),
       v=maybe(st.floats(-100, 100), st.one_of(non_finite, junk)),
       duration=maybe(st.floats(1e-6, 1e-3), not_positive),
       dt=maybe(st.one_of(st.none(), st.floats(1e-10, 1e-3)), not_positive),
       eps=maybe(st.floats(0.0, 0.99), st.one_of(st.floats(min_value=1.0), st.floats(max_value=-1e-9), non_finite,
                                                 text)),
       prop=maybe(st.sampled_from(["mass", "E", "radius"]), not_a(("mass", "E", "radius"))))
def test_uniform_chain_mixed_arguments_give_a_scene_or_a_scenario_error(n, radius, v, duration, dt, eps, prop):
    def build():
        rnd = ChainRandomness(prop=prop, eps=eps)
        return ChainScene.uniform(n, radius=radius, impact_velocity=v, duration=duration, dt=dt, randomness=rnd,
                                  seed=3)
    result = attempt(build)
    if not isinstance(result, ScenarioError):
        assert result.steps >= 1 and result.dt <= stability_limit(result)


@FUZZ
@given(eps=st.one_of(st.floats(min_value=1.0), st.floats(max_value=-1e-300), non_finite, junk),
       which=st.sampled_from(["chain", "packing"]))
def test_randomness_degree_outside_0_1_is_refused(eps, which):
    refused(lambda: ChainRandomness(eps=eps) if which == "chain" else MassRandomness(eps=eps), "randomness.eps")


@FUZZ
@given(prop=not_a(("mass", "E", "radius")), dist=not_a(("uniform", "normal")),
       first=st.one_of(st.integers(max_value=-1), st.floats(0.1, 0.9), junk), which=st.integers(0, 2))
def test_randomness_property_distribution_and_first_bead(prop, dist, first, which):
    kw = [{"prop": prop}, {"dist": dist}, {"first": first}][which]
    refused(lambda: ChainRandomness(eps=0.3, **kw), f"randomness.{next(iter(kw))}")


# ----------------------------------------------------------------------------- dt against the stability limit

@FUZZ
@given(n=st.integers(2, 30), radius=st.floats(1e-4, 5e-2), v=st.floats(1e-3, 20.0), factor=st.floats(1.0001, 1e8),
       kind=st.sampled_from(["uniform", "dimer"]))
def test_dt_above_the_stability_limit_is_refused_naming_the_limit(n, radius, v, factor, kind):
    if kind == "uniform":
        limit = stability_limit(ChainScene.uniform(n, radius=radius, impact_velocity=v, duration=1e-3))

        def build(dt):
            return ChainScene.uniform(n, radius=radius, impact_velocity=v, duration=1e-3, dt=dt)
    else:
        n, eps = n + 4, radius * 19  # eps in (0, 1]
        limit = stability_limit(dimer_scene(eps, n=n, v0=v * 1e-3, duration=10.0))

        def build(dt):
            return dimer_scene(eps, n=n, v0=v * 1e-3, duration=10.0, dt=dt)
    msg = refused(lambda: build(limit * factor), "time.dt_s")
    assert f"must be <= {limit:.3g} s, the stability limit" in msg
    assert not isinstance(attempt(lambda: build(limit * 0.999)), ScenarioError)


@settings(max_examples=30, deadline=None)
@given(factor=st.floats(1.0001, 1e6), lattice=st.sampled_from(["fcc", "bcc", "hexagonal_2d"]))
def test_packing_dt_above_the_stability_limit_is_refused(factor, lattice):
    pk = packings.make_packing(lattice, n_layers=4)
    limit = stability_limit(PackingScene.timed(pk, Impact(), 1e-5))
    msg = refused(lambda: PackingScene.timed(pk, Impact(), 1e-5, dt=limit * factor), "time.dt_s")
    assert f"{limit:.3g} s" in msg


# ----------------------------------------------------------------------------- packings

PACKING_BAD = {
    "n_layers": st.one_of(st.integers(max_value=1), st.integers(min_value=10**6, max_value=10**15),
                          st.floats(2.5, 9.5), junk),
    "R": not_positive,
    "nx": st.one_of(st.integers(max_value=0), st.integers(min_value=10**6, max_value=10**15), junk),
}


@FUZZ
@given(st.data())
def test_packing_builders_refuse_bad_sizes(data):
    lattice = data.draw(st.sampled_from(["fcc", "hcp", "bcc", "hexagonal_2d"]), label="lattice")
    name = data.draw(st.sampled_from(sorted(PACKING_BAD)), label="argument")
    value = data.draw(PACKING_BAD[name], label="value")
    refused(lambda: packings.make_packing(lattice, **({"n_layers": 4} | {name: value})), f"{name}: ", f"{lattice}: ")


@FUZZ
@given(lattice=not_a(packings.PACKINGS),
       typo=st.sampled_from(["n_layer", "r", "nz", "Nx", "layers"]))
def test_make_packing_refuses_unknown_lattices_and_keys(lattice, typo):
    refused(lambda: packings.make_packing(lattice, n_layers=3), "packing.lattice")
    msg = refused(lambda: packings.make_packing("fcc", n_layers=3, **{typo: 2}), "unknown key")
    assert "did you mean '" in msg


@FUZZ
@given(radius_over_half_spacing=st.floats(1.0001, 2.0), nx=st.integers(2, 4), n_layers=st.integers(2, 4))
def test_spheres_larger_than_half_the_spacing_are_refused(radius_over_half_spacing, nx, n_layers):
    a = 1e-2  # a simple cubic lattice of spacing a, periodic in x and y, radius above a / 2
    lat = packings.Lattice("cubic", 3, (a, a, a), ((0, 0, 0),), (0,), (0.5 * a * radius_over_half_spacing,), (6,), 2)
    pk = packings.replicate(lat, (nx, nx, n_layers), (True, True, False))
    msg = refused(lambda: PackingScene.timed(pk, Impact(), 1e-6, dt=1e-9), "packing.radii")
    assert "half the spacing" in msg and "overlap" in msg


def test_touching_user_lattice_is_accepted():
    a = 1e-2
    lat = packings.Lattice("cubic", 3, (a, a, a), ((0, 0, 0),), (0,), (0.5 * a,), (6,), 2)
    scene = PackingScene.timed(packings.replicate(lat, (2, 2, 3), (True, True, False)), Impact(), 1e-6)
    assert scene.packing.n == 12


IMPACT_BAD = {
    "kind": not_a(("planar", "point", "single")),
    "speed": st.one_of(st.floats(max_value=-1e-300, allow_nan=False), non_finite, junk),
    "theta_deg": st.one_of(st.floats(min_value=90.0001), st.floats(max_value=-1e-300), non_finite, junk),
    "index": st.one_of(st.integers(max_value=-1), st.floats(0.1, 0.9), junk),
}


@FUZZ
@given(st.data())
def test_impact_refuses_bad_arguments(data):
    name = data.draw(st.sampled_from(sorted(IMPACT_BAD)), label="argument")
    value = data.draw(IMPACT_BAD[name], label="value")
    field = {"speed": "impact.speed_m_per_s"}.get(name, f"impact.{name}")
    refused(lambda: Impact(**{name: value}), field)


PK4 = packings.fcc(4)
SCENE_BAD = {
    "packing": st.one_of(text, st.integers(), st.just(PK4.positions)),
    "impact": st.one_of(text, st.just(Impact(kind="single", index=10**6)), st.just(Impact(kind="point"))),
    "materials": st.one_of(text, st.just((1, 2)), st.just(()), st.just(STEEL)),
    "randomness": st.one_of(st.floats(0, 0.5), st.dictionaries(text, st.floats(), max_size=1)),
    "seed": st.one_of(st.integers(max_value=-1), st.floats(0.1, 0.9), text),
    "duration": st.one_of(not_positive, st.floats(min_value=1e5, max_value=1e300)),
    "dt": not_positive.filter(lambda v: v is not None),
}


@FUZZ
@given(st.data())
def test_packing_scene_refuses_bad_arguments(data):
    name = data.draw(st.sampled_from(sorted(SCENE_BAD)), label="argument")
    value = data.draw(SCENE_BAD[name], label="value")
    args = {"packing": PK4, "impact": Impact(), "duration": 1e-6} | {name: value}
    fields = {"duration": ["time.duration_s"], "dt": ["time.dt_s"], "impact": ["impact", "packing"]}.get(name, [name])
    refused(lambda: PackingScene.timed(args.pop("packing"), args.pop("impact"), **args), *fields)


# ----------------------------------------------------------------------------- Ensemble, run

@FUZZ
@given(scene=st.one_of(st.just(None), text, st.integers()),
       realizations=st.one_of(st.integers(max_value=0), st.integers(min_value=10**6 + 1), st.floats(0.5, 3.5), junk),
       seed=st.one_of(st.integers(max_value=-1), st.floats(0.5, 1.5), junk), which=st.integers(0, 2))
def test_ensemble_refuses_bad_arguments(scene, realizations, seed, which):
    good = ChainScene.uniform(5, duration=1e-6)
    args = [(scene, 2, 1), (good, realizations, 1), (good, 2, seed)][which]
    refused(lambda: Ensemble(*args), ["ensemble.scene", "ensemble.realizations", "ensemble.seed"][which])


SMALL = ChainScene.uniform(3, duration=1e-6)


@FUZZ
@given(engine=not_a(ENGINES))
def test_run_refuses_an_unknown_engine_listing_the_engines(engine):
    msg = refused(lambda: granlammps.run(SMALL, engine), "engine")
    assert all(e in msg for e in ENGINES)


def test_run_refuses_a_scene_on_the_wrong_engine():
    refused(lambda: granlammps.run(SMALL, "fem"), "engine", "scene")
    refused(lambda: granlammps.run(BeamScene(frequency=1.0, steps=2), "chain"), "engine")


# ----------------------------------------------------------------------------- observers and triggers

INDEX_BAD = st.one_of(st.lists(st.integers(max_value=-1), min_size=1, max_size=2),
                      st.lists(st.integers(min_value=10**6, max_value=10**18), min_size=1, max_size=2),
                      st.lists(st.floats(0.1, 0.9), min_size=1), st.lists(non_finite, min_size=1, max_size=1),
                      st.just([]), st.just([[1], [2, 3]]), text, st.none(), st.just({}))


@FUZZ
@given(st.data())
def test_observers_refuse_bad_indices_against_the_scene(data):
    idx = data.draw(INDEX_BAD, label="indices")
    cls, kw, field = data.draw(st.sampled_from([
        (ParticleVelocity, "particles", "observe.velocity.particles"),
        (ContactForce, "contacts", "observe.contact_force.contacts"),
        (PeakContactForce, "contacts", "observe.peak_contact_force.contacts"),
        (LayerVelocity, "layers", "observe.layer_velocity.layers"),
        (NodeDisplacement, "nodes", "observe.displacement.nodes"),
    ]), label="observer")
    if cls is NodeDisplacement and idx == []:
        idx = [10**6]  # no nodes = the load node, allowed
    if cls is LayerVelocity:  # a packing's observer
        refused(lambda: PackingScene.timed(PK4, Impact(), 1e-6, observers=(cls(Every(1), **{kw: idx}),)), field)
    elif cls is NodeDisplacement:
        refused(lambda: BeamScene(frequency=1.0, steps=3, observers=(cls(**{kw: idx}),)), field)
    else:
        refused(lambda: ChainScene.uniform(5, duration=1e-6, observers=(cls(Every(1), **{kw: idx}),)), field)


@FUZZ
@given(st.data())
def test_triggers_refuse_bad_steps_and_times(data):
    which = data.draw(st.sampled_from(["every", "at", "late", "trigger", "refine", "neighbour"]), label="case")
    if which == "every":
        k = data.draw(st.one_of(st.integers(max_value=0), st.floats(0.5, 9.5), non_finite, junk), label="k")
        refused(lambda: Every(k), "observe.every")
    elif which == "at":
        t = data.draw(st.one_of(st.lists(st.floats(max_value=-1e-300, allow_nan=False), min_size=1, max_size=2),
                                st.lists(non_finite, min_size=1, max_size=1), st.just([]), text, st.none(),
                                st.just([[1e-7], [1e-7, 2e-7]])), label="times")
        refused(lambda: At(t), "observe.at_s")
    elif which == "late":
        t = data.draw(st.floats(2e-6, 1e300), label="time")
        refused(lambda: ChainScene.uniform(5, duration=1e-6, observers=(Snapshot(At((0.0, t))),)), "at_s", "duration")
    elif which == "trigger":
        trig = data.draw(st.one_of(st.integers(), text, st.none(), st.just(AtEnd)), label="trigger")
        refused(lambda: ChainScene.uniform(5, duration=1e-6, observers=(Energy(trig),)), "observe.energy.trigger")
    elif which == "refine":
        r = data.draw(st.one_of(text, st.integers(), st.none()), label="refine")
        refused(lambda: PeakForce(Every(1), refine=r), "observe.peak_force.refine")
    else:
        nb = data.draw(st.one_of(st.integers().filter(lambda x: x not in (1, 2)), st.floats(1.1, 1.9), junk),
                       label="neighbour")
        refused(lambda: PeakContactForce(contacts=(1,), neighbour=nb), "observe.peak_contact_force.neighbour")


def test_a_history_too_large_to_record_is_refused_before_the_run():
    # 1e9 steps (allowed) recorded every step for 3 beads: 9e9 values, refused naming the observer
    dt = stability_limit(SMALL) / 4
    msg = refused(lambda: ChainScene.uniform(3, duration=1.0e9 * dt, dt=dt,
                                             observers=(ParticleVelocity(Every(1), particles=(0, 1, 2)),)),
                  "observe.velocity")
    assert "at most 1e9 recorded values" in msg


# ----------------------------------------------------------------------------- huge sizes, before allocating

HUGE = {
    "ChainScene.uniform n_beads 1e9": (lambda: ChainScene.uniform(10**9), "chain.n_beads"),
    "steps 1e13": (lambda: ChainScene(**_chain(steps=10**13)), "time.duration_s"),
    "duration for 1e13 steps": (lambda: ChainScene.uniform(5, duration=1e13 * 3e-7), "time.duration_s"),
    "dimer n_beads 1e9": (lambda: dimer_scene(0.5, n=10**9), "dimer.n_beads"),
    "fcc n_layers 1e9": (lambda: packings.fcc(10**9), "fcc"),
    "square packing 1e5 x 1e5": (lambda: packings.square_intruder_2d(10**5), "square_intruder_2d"),
    "chain packing 1e9": (lambda: packings.chain(10**9), "n"),
    "ensemble 1e9 members": (lambda: Ensemble(SMALL, 10**9), "ensemble.realizations"),
    "beam mesh 1e9 x 6": (lambda: BeamScene(frequency=1.0, steps=2, nx=10**9), "beam.nx"),
    "beam steps 1e13": (lambda: BeamScene(frequency=1.0, steps=10**13), "time.steps"),
    "snapshot every step of 1e9": (lambda: ChainScene(**_chain(steps=10**9, observers=(Snapshot(Every(1)),))),
                                          "observe.snapshot"),
}


@pytest.mark.parametrize("case", sorted(HUGE))
def test_huge_sizes_are_refused_before_allocating(case):
    build, field = HUGE[case]
    tracemalloc.start()
    try:
        msg = refused(build, field)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 5e6, f"{case}: {peak / 1e6:.1f} MB allocated before the refusal"  # measured < 0.2 MB
    assert re.search(r"at most|<= \d|>= \d+ and <=", msg), msg  # the allowed range


# ----------------------------------------------------------------------------- beam and dimer

BEAM_BAD = {
    "frequency": st.one_of(st.floats(max_value=-1e-300, allow_nan=False), non_finite, junk),
    "steps": st.one_of(st.integers(max_value=0), st.floats(0.5, 5.5), junk),
    "dt": not_positive,
    "F_max": not_positive,
    "length": not_positive,
    "nu": st.one_of(st.floats(min_value=0.5), st.floats(max_value=-1.0), non_finite, junk),
    "nx": st.one_of(st.integers(max_value=1), st.integers(3, 99).filter(lambda x: x % 2), junk),
    "beta": st.one_of(st.floats(max_value=0.0), st.floats(min_value=0.5001), non_finite, junk),
    "gamma": st.one_of(st.floats(max_value=0.4999), st.floats(min_value=1.0001), non_finite, junk),
    "chain": st.one_of(text, st.integers()),
}
BEAM_FIELD = {"steps": "time.steps", "dt": "time.dt", "beta": "newmark.beta", "gamma": "newmark.gamma",
              "chain": "chain"}


@FUZZ
@given(st.data())
def test_beam_scene_refuses_bad_arguments(data):
    name = data.draw(st.sampled_from(sorted(BEAM_BAD)), label="argument")
    value = data.draw(BEAM_BAD[name], label="value")
    refused(lambda: BeamScene(**({"frequency": 100.0, "steps": 5} | {name: value})),
            BEAM_FIELD.get(name, f"beam.{name}"))


@FUZZ
@given(name=st.sampled_from(["E", "nu", "rho", "diameter", "n_spheres", "delta0", "mass"]), data=st.data())
def test_beam_chain_refuses_bad_arguments(name, data):
    bad = {"nu": st.one_of(st.floats(min_value=0.5), non_finite, junk), "n_spheres": st.one_of(st.floats(max_value=1.0),
           non_finite, junk), "delta0": negative, "mass": not_a(("on_beam", "in_channel"))}.get(name, not_positive)
    refused(lambda: BeamChain(**{name: data.draw(bad, label="value")}), f"chain.{name}")


@FUZZ
@given(st.data())
def test_dimer_scene_refuses_bad_arguments(data):
    bad = {"eps": st.one_of(st.floats(max_value=0.0), st.floats(min_value=1.0000001), non_finite, junk),
           "alpha": not_positive, "n": st.one_of(st.integers(max_value=3), st.integers(min_value=10**7 + 1), junk),
           "v0": not_positive, "duration": not_positive}
    name = data.draw(st.sampled_from(sorted(bad)), label="argument")
    value = data.draw(bad[name], label="value")
    field = {"n": "dimer.n_beads", "duration": "time.duration_s"}.get(name, f"dimer.{name}")
    refused(lambda: dimer_scene(**({"eps": 0.5, "n": 10, "duration": 5.0} | {name: value})), field)


@FUZZ
@given(E=maybe(st.floats(1e6, 1e12), not_positive), nu=maybe(st.floats(-0.99, 0.49), st.one_of(non_finite, junk)),
       rho=maybe(st.floats(100, 2e4), not_positive))
def test_material_gives_a_material_or_a_scenario_error(E, nu, rho):
    result = attempt(lambda: Material("m", E, nu, rho))
    if isinstance(result, ScenarioError):
        assert re.search(r"m\.(E|nu|rho): must be", str(result)), str(result)


# ----------------------------------------------------------------------------- CLI

BAD_FILES = {
    "malformed.toml": "[chain\nn_beads = 5\n",
    "negative.toml": ('[chain]\nn_beads = 5\nradius_m = -1.0\nmaterial = "steel"\nimpact_velocity_m_per_s = 1.0\n'
                      "[time]\nduration_s = 1e-5\n"),
    "typo.toml": ('[chain]\nn_beads = 5\nradius = 5e-3\nmaterial = "steel"\nimpact_velocity_m_per_s = 1.0\n'
                  "[time]\nduration_s = 1e-5\n"),
    "huge.toml": ('[chain]\nn_beads = 1000000000\nradius_m = 5e-3\nmaterial = "steel"\nimpact_velocity_m_per_s = 1.0\n'
                  "[time]\nduration_s = 1e-5\n"),
    "unstable.toml": ('[chain]\nn_beads = 5\nradius_m = 5e-3\nmaterial = "steel"\nimpact_velocity_m_per_s = 1.0\n'
                      "[time]\nduration_s = 1e-3\ndt_s = 1e-3\n"),
    "name.toml": ('name = "../../escape"\n[chain]\nn_beads = 5\nradius_m = 5e-3\nmaterial = "steel"\n'
                  "impact_velocity_m_per_s = 1.0\n[time]\nduration_s = 1e-5\n"),
}
EXPECTED = {"malformed.toml": "line 1", "negative.toml": "chain.radius_m", "typo.toml": "did you mean 'radius_m'?",
            "huge.toml": "chain.n_beads", "unstable.toml": "stability limit", "name.toml": "name: must be"}


@pytest.mark.parametrize("name", sorted(BAD_FILES) + ["missing.toml"])
def test_cli_run_of_a_bad_file_prints_one_line_and_exits_2(name, tmp_path, capsys):
    path = tmp_path / name
    if name in BAD_FILES:
        path.write_text(BAD_FILES[name])
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granlammps: error: scene file "), out.err
    assert str(path) in lines[0] and EXPECTED.get(name, "cannot be read") in lines[0], lines[0]
    assert out.out == "" and not (tmp_path / "out").exists()


def test_cli_process_exits_2_without_a_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[chain]\nn_beads = \xff\n")
    proc = subprocess.run([sys.executable, "-m", "granlammps.cli", "run", str(bad)], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and "UTF-8" in proc.stderr and "line 2" in proc.stderr
