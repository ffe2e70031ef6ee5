"""Scenes carry only what they ask for: generated decks and chain-engine plans hold nothing unrequested."""

import re

import numpy as np
import pytest

from granlammps.engines.chain.solver import rk4
from granlammps.engines.lammps.deck import render_deck
from granlammps.observe.observables import Observables
from granlammps.engines.lammps.runner import event_steps
from granlammps.scene.chain import ChainScene

#: Observables -> what the LAMMPS deck may contain, and the chain engine's output keys.
CASES = {
    "nothing": Observables(),
    "velocity": Observables(velocity_beads=(0, 3)),
    "contact_force": Observables(contact_forces=(2,)),
    "peak_force": Observables(peak_force=True, peak_every=5),
    "peak_ke": Observables(peak_ke=True),
    "energy": Observables(energy=True),
    "histories": Observables(histories=True),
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


def _deck(obs: Observables) -> str:
    scene = ChainScene.uniform(8, duration=1e-5, dt=1e-7, observables=obs)
    return render_deck(scene.to_particles(), obs, scene.dt, scene.steps, "t", "t").text


def _commands(deck: str) -> list[str]:
    return [line.split("#")[0].strip() for line in deck.splitlines() if line.split("#")[0].strip()]


@pytest.mark.parametrize("name", CASES)
def test_deck_holds_only_the_requested_computes_and_dumps(name):
    obs = CASES[name]
    cmds = _commands(_deck(obs))
    dumps = [c for c in cmds if re.match(r"dump\b|dump_modify\b", c)]
    pair_local = [c for c in cmds if "pair/local" in c or "property/local" in c]
    ke = [c for c in cmds if re.match(r"compute\s+\S+\s+all\s+ke\b", c)]
    displace = [c for c in cmds if "displace/atom" in c]
    assert bool(dumps) == obs.histories, dumps
    assert bool(displace) == obs.histories, displace
    # per-contact forces only for force observables (contact histories, peak force) and energy (V = 2/5 F delta)
    assert bool(pair_local) == bool(obs.contact_forces or obs.peak_force or obs.energy), pair_local
    assert bool(ke) == obs.energy, ke
    # nothing else: every compute / dump / fix of the deck is one of the above or the integrator
    extra = [c for c in cmds if re.match(r"(compute|dump|fix|variable)\b", c)
             and c not in pair_local + ke + dumps + displace and not re.match(r"fix\s+integrate\s+all\s+nve$", c)]
    assert extra == []


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
@pytest.mark.parametrize("name", CASES)
def test_chain_engine_returns_and_stores_only_what_was_asked(name, kernel):
    scene = ChainScene.uniform(8, duration=1e-5, dt=1e-7, observables=CASES[name])
    out = rk4(scene.to_system(), scene.dt, scene.steps, scene.observables, kernel=kernel)
    assert set(out) - {"time"} == CHAIN_KEYS[name]
    if name != "histories":  # no per-bead history is ever held without the history observable
        assert all(a.shape[-1] < scene.n or a.ndim < 3 for a in out.values() if isinstance(a, np.ndarray))


def test_lammps_runner_stops_only_where_an_observable_needs_it():
    # nothing to read from Python: one run; peaks every 5 steps: the runner stops every 5;
    # without peaks: only at the samples (every 10); histories come from a dump, no stops
    assert list(event_steps(40, Observables(every=10))) == [0, 40]
    assert list(event_steps(40, Observables(every=10, histories=True))) == [0, 40]
    assert list(event_steps(40, Observables(every=10, peak_force=True, peak_every=5))) == list(range(0, 41, 5))
    assert list(event_steps(25, Observables(every=10, velocity_beads=(1,)))) == [0, 10, 20, 25]
