"""Cost of a beam-sweep point: single Newmark runs vs the frequencies stepped as one batch (issue 12).

Solver "schur" throughout (the reference; since the "bars" solver became the sweeps' default its costs
are measured by benchmarks/fem_bar_newton.py).

    python benchmarks/fem_sweep_cost.py [--steps 2000] [--out benchmarks/out]

Case: the ``beam-embedded-sweep`` full-size system (SPEC.md §6: 100 x 6 epoxy beam, 1386 free dofs, the
steel chain of 100 bars on its top edge, spheres on the beam), dt 1e-4 s, Newton tol 1e-8 (``chain_tol``),
``--steps`` steps from rest under 0.01 N at frequencies of the coarse grid (0.5 Hz apart, 44-51.5 Hz,
about the linearised mode 47.8 Hz).  Measured in this one process: ``harmonic_run`` (one frequency;
4 of them, two before and two after the batches) and ``harmonic_runs`` (one
:func:`~granlammps.engines.fem.newmark.newmark_batch`) of 4, 8 and 16 frequencies; wall time per
point, the ratio single / batch and the largest difference of a batch column from its single run.

Projection of the full embedded sweep on 2 ranks: per reading 41 coarse points (40-60 Hz), then the
refinement rounds of 18 (0.05 Hz) and 8 (0.01 Hz) new points (``refined_peak`` about an inner peak),
the points of each round split over the 2 ranks (the busier rank: 21, 9, 4 points, as batches of that
many); two readings; 60 000 steps a point.  The busier rank's coarse batch (21 points) is costed at the
16-batch's per-point wall, its refinement batches at the 8- and 4-batches'; each rank assumed to have a
core of its own.  The early steps measured here have fewer active bars and Newton iterations per step
than a whole 6 s run (2.16 at 1e-8, inputs/beam.toml), so the projection scales the per-step cost by
2.16 / the iterations per step measured here.  Writes out/fem_sweep_cost.json.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from granlammps.reproduce import beam  # noqa: E402
from granlammps.scene.files import sizes  # noqa: E402

HERE = Path(__file__).resolve().parent
FREQS = tuple(44.0 + 0.5 * i for i in range(16))        # [Hz]
SINGLES = (45.0, 47.5, 48.5, 51.0)                       # [Hz], all in FREQS
BATCHES = {4: FREQS[::4], 8: FREQS[::2], 16: FREQS}
FULL_STEPS = 60_000                                      # 6 s at 1e-4 s
BUSY_RANK_POINTS = (21, 9, 4)                            # coarse, 0.05 Hz and 0.01 Hz rounds, per reading
READINGS = 2
ITERATIONS_WHOLE_RUN = 2.16                              # Newton iterations per step over a 6 s run at 1e-8


def single(system, freq, steps, dt, tol):
    t0 = time.perf_counter()
    res = beam.harmonic_run(system, freq, steps * dt, dt, tol, solver="schur")
    return time.perf_counter() - t0, res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--out", type=Path, default=HERE / "out")
    args = ap.parse_args(argv)
    sz = sizes("beam", "full", "beam-embedded-sweep")
    dt, tol = float(sz["dt_s"]), float(sz["chain_tol"])
    system = beam.beam_system(sz, int(sz["nx"]), int(sz["ny"]), "on_beam")
    load = [os.getloadavg()[0]]
    singles = {}
    for f in SINGLES[:2]:
        singles[f] = single(system, f, args.steps, dt, tol)
    batches = {}
    stats = {}
    for size, freqs in BATCHES.items():
        t0 = time.perf_counter()
        runs = beam.harmonic_runs(system, freqs, args.steps * dt, dt, tol, stats=stats, solver="schur")
        batches[size] = (time.perf_counter() - t0, dict(zip(freqs, runs)))
        load.append(os.getloadavg()[0])
    for f in SINGLES[2:]:
        singles[f] = single(system, f, args.steps, dt, tol)
    load.append(os.getloadavg()[0])
    per_single = float(np.mean([w for w, _ in singles.values()]))
    diff = 0.0
    for _, runs in batches.values():
        for f, res in runs.items():
            if f in singles:
                diff = max(diff, float(np.abs(res["displacement"] - singles[f][1]["displacement"]).max()))
    out = {size: {"frequencies_hz": list(BATCHES[size]), "wall_s": w, "wall_per_point_s": w / size,
                  "ratio_single_over_batch": per_single / (w / size)} for size, (w, _) in batches.items()}
    per_step = float(stats["iterations"].mean()) / args.steps   # of the last batch, the 16 frequencies
    scale = FULL_STEPS / args.steps * ITERATIONS_WHOLE_RUN / per_step
    cost = {21: out[16]["wall_per_point_s"], 9: out[8]["wall_per_point_s"], 4: out[4]["wall_per_point_s"]}
    batched = READINGS * scale * sum(n * cost[n] for n in BUSY_RANK_POINTS)
    alone = READINGS * scale * sum(BUSY_RANK_POINTS) * per_single
    doc = {"case": "beam-embedded-sweep full: 100x6 Q4 epoxy beam + 100-bar steel chain on_beam, dt 1e-4 s, "
                   "Newton tol 1e-8, 0.01 N", "steps": args.steps, "free_dofs": int(system.mass.size),
           "single_wall_per_point_s": per_single, "single_walls_s": {f: w for f, (w, _) in singles.items()},
           "batches": out, "max_abs_diff_batch_vs_single_m": diff, "newton_iterations_per_step": per_step,
           "projection_full_embedded_sweep_2_ranks_s": {"batched": batched, "single_runs": alone},
           "projection_assumptions": "busier rank: 21 + 9 + 4 points per reading (41 coarse, 18 + 8 refinement "
                                     "points over 2 ranks), 2 readings, 60000 steps, per-step cost x 2.16 / newton_iterations_per_step "
                                     "(Newton iterations of a whole run vs these early steps), a core per rank",
           "load_average_1min": load}
    for size, rec in out.items():
        print(f"batch of {size:2d}: {rec['wall_per_point_s']:.2f} s per point, single {per_single:.2f} s: "
              f"ratio {rec['ratio_single_over_batch']:.2f}")
    print(f"max |batch - single| = {diff:.3g} m; projected full embedded sweep on 2 ranks: {batched / 60:.1f} min "
          f"batched, {alone / 60:.1f} min single runs; load {load}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fem_sweep_cost.json").write_text(json.dumps(doc, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
