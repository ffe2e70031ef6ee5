"""Scenes carry only what they ask for: generated decks and chain-engine outputs hold nothing unrequested."""

import re

import numpy as np
import pytest

from granlammps.engines.chain.solver import integrate
from granlammps.engines.chain.system import system_of
from granlammps.engines.lammps.deck import render_deck
from granlammps.engines.lammps.particles import particles_of
from granlammps.engines.lammps.runner import event_steps
from granlammps.observe import At, ContactForce, Energy, Every, ParticleVelocity, PeakForce, PeakKE, Snapshot
from granlammps.scene.chain import ChainScene

#: observers -> what the LAMMPS deck may contain, and the chain engine's output keys.
CASES = {
    "nothing": (),
    "velocity": (ParticleVelocity(Every(10), particles=(0, 3)),),
    "contact_force": (ContactForce(Every(10), contacts=(2,)),),
    "peak_force": (PeakForce(Every(5)),),
    "peak_ke": (PeakKE(Every(1)),),
    "energy": (Energy(Every(10)),),
    "histories": (Snapshot(Every(10)),),
}
CHAIN_KEYS = {
    "nothing": set(),
    "velocity": {"velocity", "velocity_beads"},
    "contact_force": {"contact_force", "contact_index"},
    "peak_force": {"peak_force", "peak_force_time"},
    "peak_ke": {"peak_ke"},
    "energy": {"ke", "pe"},
    "histories": {"u_history", "v_history"},
}


def _scene(obs) -> ChainScene:
    return ChainScene.uniform(8, duration=1e-5, dt=1e-7, observers=obs)


def _deck(obs) -> str:
    scene = _scene(obs)
    return render_deck(particles_of(scene), scene.observers, scene.dt, scene.steps, "t", "t").text


def _commands(deck: str) -> list[str]:
    return [line.split("#")[0].strip() for line in deck.splitlines() if line.split("#")[0].strip()]


@pytest.mark.parametrize("name", CASES)
def test_deck_holds_only_the_requested_computes_and_dumps(name):
    kinds = {o.kind for o in CASES[name]}
    cmds = _commands(_deck(CASES[name]))
    dumps = [c for c in cmds if re.match(r"dump\b|dump_modify\b", c)]
    pair_local = [c for c in cmds if "pair/local" in c or "property/local" in c]
    ke = [c for c in cmds if re.match(r"compute\s+\S+\s+all\s+ke\b", c)]
    displace = [c for c in cmds if "displace/atom" in c]
    assert bool(dumps) == ("snapshot" in kinds), dumps
    assert bool(displace) == ("snapshot" in kinds), displace
    # per-contact forces: always (the energy check of the first and last step reads them; a compute costs
    # nothing until it is read), once
    assert len(pair_local) == 2, pair_local
    assert bool(ke) == ("energy" in kinds), ke
    # nothing else: every compute / dump / fix of the deck is one of the above or the integrator
    extra = [c for c in cmds if re.match(r"(compute|dump|fix|variable)\b", c)
             and c not in pair_local + ke + dumps + displace and not re.match(r"fix\s+integrate\s+all\s+nve$", c)]
    assert extra == []


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
@pytest.mark.parametrize("name", CASES)
def test_chain_engine_returns_and_stores_only_what_was_asked(name, kernel):
    scene = _scene(CASES[name])
    out = integrate(system_of(scene), scene.dt, scene.steps, scene.observers, kernel=kernel)
    assert set(out) - {"time"} == CHAIN_KEYS[name]
    if name != "histories":  # no per-bead history is ever held without the history observer
        assert all(a.shape[-1] < scene.n or a.ndim < 3 for a in out.values() if isinstance(a, np.ndarray))


def test_lammps_runner_stops_only_where_an_observer_needs_it():
    # nothing to read from Python: one run; peaks every 5 steps: the runner stops every 5;
    # without peaks: only at the samples (every 10); histories come from a dump, no stops
    dt = 1e-7
    assert list(event_steps(40, (), dt)) == [0, 40]
    assert list(event_steps(40, (Snapshot(Every(10)),), dt)) == [0, 40]
    assert list(event_steps(40, (PeakForce(Every(5)),), dt)) == list(range(0, 41, 5))
    assert list(event_steps(25, (ParticleVelocity(Every(10), particles=(1,)),), dt)) == [0, 10, 20, 25]
    # At(times): the steps nearest those times, and nothing else
    assert list(event_steps(40, (Energy(At((1.5e-6, 3e-6))),), dt)) == [0, 15, 30, 40]
