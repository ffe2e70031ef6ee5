"""Newton in bar space (solver "bars") against "schur" on a beam-sweep point (issue 12).

    python benchmarks/fem_bar_newton.py [--steps 2000] [--out benchmarks/out]

Case: the ``beam-embedded-sweep`` full-size system (SPEC.md §6: 100 x 6 epoxy beam, 1386 free dofs, the
steel chain of 100 bars on its top edge, spheres on the beam), dt 1e-4 s, Newton tol 1e-8 (``chain_tol``),
``--steps`` steps from rest under 0.01 N at the 16 coarse-grid frequencies 44-51.5 Hz (0.5 Hz apart, about
the linearised mode 47.8 Hz).  Measured in this one process, wall and CPU (process) time per point:
``harmonic_run`` with "schur" (two frequencies) and "bars" (one), and ``harmonic_runs`` (one
``newmark_batch`` of the 16 frequencies) with "schur" and with "bars"; the ratios.

Equivalence: the whole displacement history (every dof, every step) of a single run at 47.5 Hz (near the
peak) with "bars" against "schur": max |d_bars - d_schur| / max |d_schur| and the Newton counts; for the
16 batched frequencies the top-centre histories and the per-column Newton counts of the two batches, and
the amplitudes (half peak-to-peak of d-bar, ``steady_amplitude``) and the frequency of the largest.
"bars" solves ``A`` by banded Cholesky, "schur" by SuperLU: the histories part by ~1.6e-9 (relative) over
2000 steps, the run's amplification of round-off (each differs from a dense Cholesky's by ~1e-8).

Projection of the full embedded sweep on 2 ranks, as benchmarks/fem_sweep_cost.py: per reading the busier
rank runs 21 + 9 + 4 points (41 coarse, 18 + 8 refinement points over 2 ranks), two readings, 60 000 steps
a point, each at the 16-batch's per-point cost (CPU time: a core per rank) scaled by 2.16 / the Newton
iterations per step measured here (a whole 6 s run iterates more than these early steps).
Writes out/fem_bar_newton.json.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from granlammps.analysis.sweeps import steady_amplitude  # noqa: E402
from granlammps.engines.fem import newmark  # noqa: E402
from granlammps.reproduce import beam  # noqa: E402
from granlammps.scene.files import sizes  # noqa: E402

HERE = Path(__file__).resolve().parent
FREQS = tuple(44.0 + 0.5 * i for i in range(16))        # [Hz]
SINGLES = (45.0, 48.5)                                   # [Hz], schur single runs
NEAR_PEAK = 47.5                                         # [Hz]
FULL_STEPS = 60_000                                      # 6 s at 1e-4 s
BUSY_RANK_POINTS = 21 + 9 + 4                            # per reading
READINGS = 2
ITERATIONS_WHOLE_RUN = 2.16                              # Newton iterations per step over a 6 s run at 1e-8


def timed(fn):
    """(wall [s], CPU [s], fn())."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def trajectory(system, solver, freq, steps, dt, tol):
    """Every step's whole displacement (steps + 1, n) [m] and the Newton count of one run."""
    stats = {}
    omega = 2.0 * np.pi * freq
    ds = np.array([d for _, d, _, _ in newmark.newmark(system.stiffness, system.mass, system.bars,
                                                       lambda t: system.load * np.sin(omega * t), dt, steps,
                                                       tol=tol, solver=solver, stats=stats)])
    return ds, int(stats["iterations"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--out", type=Path, default=HERE / "out")
    args = ap.parse_args(argv)
    sz = sizes("beam", "full", "beam-embedded-sweep")
    dt, tol, steps = float(sz["dt_s"]), float(sz["chain_tol"]), args.steps
    duration = steps * dt
    system = beam.beam_system(sz, int(sz["nx"]), int(sz["ny"]), "on_beam")
    beam.harmonic_run(system, FREQS[0], 10 * dt, dt, tol, solver="bars")     # numba: load the compiled kernel
    load = [os.getloadavg()[0]]
    cost = {}
    single = [timed(lambda f=f: beam.harmonic_run(system, f, duration, dt, tol, solver="schur")) for f in SINGLES]
    cost["single_schur"] = (np.mean([w for w, _, _ in single]), np.mean([c for _, c, _ in single]))
    w, c, _ = timed(lambda: beam.harmonic_run(system, NEAR_PEAK, duration, dt, tol, solver="bars"))
    cost["single_bars"] = (w, c)
    runs, stats = {}, {}
    for solver in ("schur", "bars"):
        stats[solver] = {}
        w, c, runs[solver] = timed(lambda s=solver: beam.harmonic_runs(system, FREQS, duration, dt, tol,
                                                                      stats=stats[s], solver=s))
        cost[f"batch16_{solver}"] = (w / len(FREQS), c / len(FREQS))
        load.append(os.getloadavg()[0])
    ref, its_ref = trajectory(system, "schur", NEAR_PEAK, steps, dt, tol)
    new, its_new = trajectory(system, "bars", NEAR_PEAK, steps, dt, tol)
    load.append(os.getloadavg()[0])
    amps = {s: np.array([steady_amplitude(r["time"], r["dbar"]) for r in runs[s]]) for s in runs}
    probe = {s: np.array([r["displacement"] for r in runs[s]]) for s in runs}
    per_step = float(stats["bars"]["iterations"].mean()) / steps
    scale = FULL_STEPS / steps * ITERATIONS_WHOLE_RUN / per_step
    projection = {k: READINGS * BUSY_RANK_POINTS * scale * cost[k][1] for k in ("batch16_schur", "batch16_bars")}
    doc = {
        "case": "beam-embedded-sweep full: 100x6 Q4 epoxy beam + 100-bar steel chain on_beam, dt 1e-4 s, "
                "Newton tol 1e-8, 0.01 N", "steps": steps, "free_dofs": int(system.mass.size),
        "frequencies_hz": list(FREQS),
        "per_point_s": {k: {"wall": w, "cpu": c} for k, (w, c) in cost.items()},
        "ratios_cpu": {"single_schur_over_batch16_bars": cost["single_schur"][1] / cost["batch16_bars"][1],
                       "batch16_schur_over_batch16_bars": cost["batch16_schur"][1] / cost["batch16_bars"][1],
                       "single_schur_over_single_bars": cost["single_schur"][1] / cost["single_bars"][1]},
        "ratios_wall": {"single_schur_over_batch16_bars": cost["single_schur"][0] / cost["batch16_bars"][0],
                        "batch16_schur_over_batch16_bars": cost["batch16_schur"][0] / cost["batch16_bars"][0]},
        "equivalence": {
            "near_peak_hz": NEAR_PEAK,
            "max_rel_diff_whole_displacement": float(np.abs(new - ref).max() / np.abs(ref).max()),
            "newton_iterations": {"schur": its_ref, "bars": its_new},
            "batch16_max_rel_diff_probe": float(np.abs(probe["bars"] - probe["schur"]).max()
                                                / np.abs(probe["schur"]).max()),
            "batch16_iteration_counts_equal": bool(np.array_equal(stats["bars"]["iterations"],
                                                                  stats["schur"]["iterations"])),
            "batch16_iteration_count_max_abs_diff": int(np.abs(stats["bars"]["iterations"]
                                                               - stats["schur"]["iterations"]).max()),
            "amplitudes_max_rel_diff": float(np.abs(amps["bars"] - amps["schur"]).max() / amps["schur"].max()),
            "largest_amplitude_hz": {s: FREQS[int(np.argmax(a))] for s, a in amps.items()}},
        "newton_iterations_per_step": per_step,
        "projection_full_embedded_sweep_2_ranks_s": projection,
        "projection_assumptions": "busier rank 21 + 9 + 4 points per reading, 2 readings, 60000 steps, each "
                                  "point at the 16-batch's per-point CPU time x 2.16 / newton_iterations_per_step,"
                                  " a core per rank",
        "load_average_1min": load}
    for k, (w, c) in cost.items():
        print(f"{k:14s}: {w:.2f} s wall, {c:.2f} s CPU per point ({steps} steps)")
    print("ratios (CPU):", {k: round(v, 2) for k, v in doc["ratios_cpu"].items()})
    print("ratios (wall):", {k: round(v, 2) for k, v in doc["ratios_wall"].items()})
    print("equivalence:", doc["equivalence"])
    print(f"projected full embedded sweep on 2 ranks: schur {projection['batch16_schur'] / 60:.1f} min, "
          f"bars {projection['batch16_bars'] / 60:.1f} min; load {load}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fem_bar_newton.json").write_text(json.dumps(doc, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
