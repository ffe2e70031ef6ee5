"""Stability suite: stiff and extreme chains, run with the time step from physics or refused up front.

    python benchmarks/stability.py [--quick] [--out benchmarks/out]

Each case is a ChainScene (SI) run through ``granlammps.run``, its dt taken from
granlammps.physics.timestep.suggest_dt and checked by check_dt, with the energy
recorded; a second attempt with the thesis' dt = 1e-7 s shows whether a fixed dt would
have been refused (above the stability limit), warned about (above the
accuracy fraction) or accepted.  Cases:

* ptfe-steel:      alternating steel / PTFE beads (soft, light against hard, heavy)
* impact-10, impact-100: ordered steel chain struck at 10 and 100 m/s
* mass-eps0.99:    uniform random mass, eps = 0.99 (masses down to 1 % of m0)
* ordered-1e6:     ordered chain, 1e6 RK4 steps (1e5 in --quick)
* precompressed-1e6: the same, precompressed (delta0 = 1 um) and held by end loads
* eps-1.0, dt-above-limit: refused inputs (the message names the limit)

* dimer-eps0.001:  nonlocal dimer chain (5.4), eps = m2/m1 = 0.001, alpha = 0.6436
* dimer-alpha1.28: alpha = 1.28 (alpha_max ~ 1.287), eps = 0.07107
  (ChainScene with given stiffness tables: in-line alpha K1, heavy-heavy second neighbours K1)

Writes out/stability.json: a list of {case, outcome, energy_rel_drift, dt, steps, ...}.
"""
from __future__ import annotations

import argparse
import json
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

import granlammps
from granlammps.analysis.drift import energy_drift
from granlammps.build.randomness import random_factors, realization_rngs
from granlammps.errors import ScenarioError
from granlammps.observe import Energy, Every
from granlammps.physics import contact, timestep
from granlammps.physics.materials import STEEL, material
from granlammps.scene.chain import ChainScene

R = 5e-3
THESIS_DT = 1e-7


def dimer(n: int, eps: float, alpha: float, v0: float = 1.0) -> ChainScene:
    """Nonlocal dimer chain (5.4) in SI: heavy steel beads (even), light beads of mass eps*m1 (odd).

    Heavy-heavy (i, i+2) contacts have the steel Hertz constant K1; every
    in-line (heavy-light) contact has alpha*K1, so that (5.4) holds with this alpha.
    """
    m1 = 4 / 3 * np.pi * R**3 * STEEL.rho
    k1 = float(contact.stiffness(STEEL.E, STEEL.nu, R, STEEL.E, STEEL.nu, R))
    masses = np.where(np.arange(n) % 2 == 0, m1, eps * m1)
    k2 = np.where(np.arange(n - 2) % 2 == 0, k1, 0.0)  # only heavy-heavy second neighbours touch
    return ChainScene(radii=np.full(n, R), masses=masses, E=STEEL.E, nu=STEEL.nu, impact_velocity=v0, dt=1.0,
                      steps=1, stiffness=np.full(n - 1, alpha * k1), stiffness2=k2, name=f"dimer-{eps:g}-{alpha:g}")


def cases(quick: bool):
    """(name, ChainScene, duration [s], note)."""
    out = [
        ("dimer-eps0.001", dimer(100, 0.001, 0.6436), 1.0e-3, "tiny intruders: light beads 1000x lighter"),
        ("dimer-alpha1.28", dimer(100, 0.07107, 1.28), 1.0e-3, "alpha near alpha_max = 1.287"),
    ]
    steel, ptfe = STEEL, material("ptfe")
    n = 100
    mats = [steel if i % 2 == 0 else ptfe for i in range(n)]
    ps = ChainScene(radii=np.full(n, R), masses=[4 / 3 * np.pi * R**3 * m.rho for m in mats],
                    E=[m.E for m in mats], nu=[m.nu for m in mats], impact_velocity=1.0, dt=1.0, steps=1)
    out.append(("ptfe-steel", ps, 4e-3, "E ratio 400, alternating steel/PTFE"))
    for v in (10.0, 100.0):
        sc = ChainScene.uniform(n, radius=R, impact_velocity=v, duration=1e-3)
        out.append((f"impact-{v:g}", sc, 1.0e-3 * v ** -0.2, f"ordered steel chain struck at {v:g} m/s"))
    sc = ChainScene.uniform(200, radius=R, impact_velocity=1.0, duration=1e-3)
    sc = replace(sc, masses=sc.masses * random_factors(realization_rngs(99, 1)[0], 200, 0.99))
    out.append(("mass-eps0.99", sc, 3e-3, f"uniform mass eps=0.99, min mass {sc.masses.min() / sc.masses.max():.3g} of max"))
    long_steps = 100_000 if quick else 1_000_000
    sc = ChainScene.uniform(100, radius=R, impact_velocity=1.0, duration=1e-3)
    out.append(("ordered-1e6" if not quick else "ordered-1e5", sc, long_steps * timestep.suggest_dt(sc),
                f"{long_steps} steps of an ordered chain (free ends: reflections, then the end beads leave)"))
    # held together by its end loads, a precompressed chain stays together (contacts keep working) for the whole
    # run: the pulse reflects back and forth, the long-run test that free ends cannot give
    sc = ChainScene.uniform(100, radius=R, impact_velocity=1.0, duration=1e-3, precompression=1e-6)
    name = "precompressed-1e6" if not quick else "precompressed-1e5"
    out.append((name, sc, long_steps * timestep.suggest_dt(sc),
                f"{long_steps} steps, delta0 = 1 um, end loads: waves bounce between the ends throughout"))
    return out


def attempt(system, dt) -> tuple[str, str]:
    """('refused' | 'warned' | 'accepted', message) of check_dt at ``dt``."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        try:
            timestep.check_dt(system, dt)
        except ScenarioError as exc:
            return "refused", str(exc)
    msgs = [str(x.message) for x in w if issubclass(x.category, timestep.TimeStepWarning)]
    return ("warned", msgs[0]) if msgs else ("accepted", "")


def _run(scene, dt: float, steps: int, observers) -> dict:
    return granlammps.run(replace(scene, dt=dt, steps=steps, observers=observers), "chain").arrays


def run_case(name, system, duration, note):
    dt = timestep.suggest_dt(system)
    timestep.check_dt(system, dt)
    steps = max(1, int(round(duration / dt)))
    t0 = time.perf_counter()
    res = _run(system, dt, steps, (Energy(Every(max(1, steps // 2000))),))
    wall = time.perf_counter() - t0
    e = res["ke"][0] + res["pe"][0]
    finite = bool(np.all(np.isfinite(e)))
    drift = energy_drift(res) if finite else float("inf")
    thesis, msg = attempt(system, THESIS_DT)
    return {
        "case": name, "outcome": "stable" if finite and drift < 1e-2 else "unstable",
        "energy_rel_drift": drift, "dt": dt, "steps": steps, "wall_s": wall, "note": note,
        "contact_time_s": timestep.contact_time(system), "stability_limit_s": timestep.stability_limit(system),
        "thesis_dt_1e-7": thesis, "thesis_dt_message": msg,
    }


def refused_cases():
    out = []
    try:
        random_factors(realization_rngs(1, 1)[0], 10, 1.0)
        out.append({"case": "eps-1.0", "outcome": "accepted (unexpected)"})
    except ScenarioError as exc:
        out.append({"case": "eps-1.0", "outcome": "refused", "message": str(exc), "energy_rel_drift": None,
                    "dt": None, "steps": 0})
    sc = ChainScene.uniform(100, duration=1e-3)
    try:
        sc.with_duration(1e-3, dt=2e-5)
        out.append({"case": "dt-above-limit", "outcome": "accepted (unexpected)"})
    except ScenarioError as exc:
        out.append({"case": "dt-above-limit", "outcome": "refused", "message": str(exc), "energy_rel_drift": None,
                    "dt": 2e-5, "steps": 0})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, system, duration, note in cases(args.quick):
        row = run_case(name, system, duration, note)
        rows.append(row)
        print(f"{name:>16}: {row['outcome']:>8}  drift {row['energy_rel_drift']:.2e}  dt {row['dt']:.3g} s  "
              f"steps {row['steps']}  ({row['wall_s']:.2f} s); thesis dt 1e-7: {row['thesis_dt_1e-7']}", flush=True)
    for row in refused_cases():
        rows.append(row)
        print(f"{row['case']:>16}: {row['outcome']}: {row.get('message', '')}")
    (args.out / "stability.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {args.out / 'stability.json'}")


if __name__ == "__main__":
    main()
