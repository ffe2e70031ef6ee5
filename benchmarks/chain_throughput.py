"""Chain-solver throughput: bead-steps per second (RK4 steps, four force evaluations each), one core.

    python benchmarks/chain_throughput.py [--quick] [--out benchmarks/out]

Cases: one chain of 1000 beads, one of 20000, a batch of 256 chains of 520
beads; steel beads struck at 1 m/s, the running peak force per bead recorded
every step (what the chapter-2 reproductions ask for).  Each case runs the
compiled kernel (granlammps.engines.chain.kernels) and the pure-NumPy reference in the
same process; the figure is the best of a few repeats (the machine may be
shared), after a warm-up that compiles the kernel.

Runs go through ``granlammps.run`` (a batch is an Ensemble of the chain, run as
one batch).  Writes out/chain_throughput.json: bead_steps_per_s[case] for the
compiled path (the default), and the NumPy reference and the ratio beside it.

Two rates for the compiled path: ``bead_steps_per_s`` counts every bead of the
chain at every step (N x steps / wall: what a run of that size costs), and
``integrated_bead_steps_per_s`` only the beads the kernel integrated (its active
window, engines/chain/window.py: the beads the wave has not reached are skipped,
bit-identically), the kernel's own arithmetic rate.  The NumPy reference integrates
every bead.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core (NumPy's BLAS is not used, but be explicit)

from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

import granlammps  # noqa: E402
from granlammps.observe import Every, PeakForce  # noqa: E402
from granlammps.physics.materials import STEEL  # noqa: E402
from granlammps.scene.chain import ChainScene  # noqa: E402
from granlammps.scene.ensemble import Ensemble  # noqa: E402

GOAL = 5e7
CASES = {"1x1000": (1, 1000), "1x20000": (1, 20000), "256x520": (256, 520)}
WORK = {"quick": 2e8, "full": 2e9}  # bead-steps per timed run of the compiled path


def batch(n_chains: int, n_beads: int):
    """(scene or ensemble of ``n_chains`` identical ordered chains, (B, N)), the peak force recorded every step."""
    scene = ChainScene.uniform(n_beads, radius=5e-3, mat=STEEL, impact_velocity=1.0, duration=1e-3,
                               observers=(PeakForce(Every(1)),))
    return (scene if n_chains == 1 else Ensemble(scene, realizations=n_chains)), (n_chains, n_beads)


def measure(target, shape, steps, kernel, repeats, integrator="rk4"):
    scene = target.scene if isinstance(target, Ensemble) else target
    timed = replace(scene, steps=steps)
    timed = replace(target, scene=timed) if isinstance(target, Ensemble) else timed
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = granlammps.run(timed, "chain", kernel=kernel, integrator=integrator, progress=False)
        best = min(best, time.perf_counter() - t0)
    B, N = shape
    return B * N * steps / best, res.provenance["bead_steps_integrated"] / best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
    ap.add_argument("--integrator", default="rk4", help="chain scheme (rk4: the goal's scheme; bm6: the default)")
    args = ap.parse_args(argv)
    mode = "quick" if args.quick else "full"
    args.out.mkdir(parents=True, exist_ok=True)
    warm, shape = batch(1, 10)
    measure(warm, shape, 10, "numba", 1, args.integrator)  # compile (or load) the kernel
    result = {"mode": mode, "integrator": args.integrator, "goal_bead_steps_per_s": GOAL, "bead_steps_per_s": {},
              "integrated_bead_steps_per_s": {}, "numpy_bead_steps_per_s": {}, "speedup_over_numpy": {}, "steps": {}}
    for name, (B, N) in CASES.items():
        target, shape = batch(B, N)
        steps = max(10, int(WORK[mode] / (B * N)))
        fast, kernel_rate = measure(target, shape, steps, "numba", 3, args.integrator)
        ref, _ = measure(target, shape, max(10, steps // 20), "numpy", 2, args.integrator)
        result["bead_steps_per_s"][name] = fast
        result["integrated_bead_steps_per_s"][name] = kernel_rate
        result["numpy_bead_steps_per_s"][name] = ref
        result["speedup_over_numpy"][name] = fast / ref
        result["steps"][name] = steps
        print(f"{name:>8}: compiled {fast:.3g} bead-steps/s ({kernel_rate:.3g} of the beads it integrated, "
              f"{kernel_rate / fast:.2f} of the chain), NumPy {ref:.3g}, ratio {fast / ref:.1f}, "
              f"goal {'met' if fast >= GOAL else 'NOT met'}", flush=True)
    name = "chain_throughput.json" if args.integrator == "rk4" else f"chain_throughput_{args.integrator}.json"
    (args.out / name).write_text(json.dumps(result, indent=1))
    print(f"wrote {args.out / name}")


if __name__ == "__main__":
    main()
