"""Convergence of the dimer chain's solitary-wave eps in the time step and in the scan step (issue 11).

    python benchmarks/dimer_convergence.py [--small] [--out benchmarks/out]

At alpha = 0.6436 on the quick scan range (eps 0.12 .. 0.9, SW6 .. SW8, 320-bead chain), the solitary
waves are located with dt = f x the shortest contact time for f = 0.02, 0.01 (the default), 0.005, and
with grid steps 0.03 and 0.015 (f = 0.01), each refined to 1e-5 in eps; the JSON gives every SW eps
and its change against the reference (the bm6 scheme at f = 0.005), the chains integrated: bm6 at
f = 0.04, 0.02, 0.01, RK4 (the former default) at 0.02 and 0.01, and bm6 at f = 0.02 with the grid step
halved.  Peaks are read between steps (Hermite).  Goal: each SW eps converged to 1e-4 at the default step.

``--small``: the same for SW2 .. SW5 at thesis size (520 beads, contacts 100 and 500, eps 0.005 .. 0.07
on the thesis' 0.001 grid and on 0.0005), bm6 at f = 0.02 (the scans' step), 0.01 and 0.005 (the
reference); writes dimer_convergence_small.json.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path


SMALL = {"mode": "full", "eps": (0.005, 0.07)}  # --small: thesis sizes, where SW2 .. SW5 lie at alpha = 0.6436
QUICK = {"mode": "quick", "eps": (0.12, 0.9)}


def _sw(fraction: float, step: float, work: Path, integrator: str, refine: bool = False, case: dict = QUICK) -> dict:
    import warnings

    from granlammps.physics.timestep import TimeStepWarning
    from granlammps.reproduce import Context

    warnings.simplefilter("ignore", TimeStepWarning)  # f > 0.01 is the point here
    from granlammps.reproduce.dimer_scan import Scanner, eps_grid, solitary_waves
    from granlammps.scene.files import sizes

    lo, hi = case["eps"]
    sz = dict(sizes("dimer", case["mode"], "dimer-eps-scan"), dt_fraction=fraction, refine_tol=1e-5, refine_points=9,
              eps_ranges=[[lo, hi, step]], integrator=integrator, refine_events=refine)
    ctx = Context(id="bench", mode=case["mode"], seed=0, out=work / f"{integrator}{refine}-f{fraction}-h{step}")
    scan = Scanner(ctx, sz, sz["alpha"])
    t0 = time.perf_counter()
    eps = eps_grid(sz)
    F, _ = scan.amplitudes(eps)
    sw = solitary_waves(scan, eps, F)
    return {"integrator": integrator, "refine_events": refine, "dt_fraction": fraction, "grid_step": step,
            "sw_eps": sw["sw_eps"].tolist(),
            "max_decay_eps": sw["max_decay_eps"].tolist(), "chains": scan.chains, "bead_steps": scan.bead_steps,
            "wall_s": time.perf_counter() - t0}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "out"))
    ap.add_argument("--small", action="store_true", help="SW2 .. SW5 at thesis size (a few minutes)")
    args = ap.parse_args(argv)
    if args.small:
        return _small(Path(args.out))
    with tempfile.TemporaryDirectory() as tmp:
        # the reference: bm6 at the finest step (event refinement costs 4-10x here and changes the peaks by
        # ~1e-8: the light beads rattle, most steps hold a contact event)
        runs = [_sw(0.005, 0.03, Path(tmp), "bm6")]
        runs += [_sw(f, 0.03, Path(tmp), "bm6") for f in (0.04, 0.02, 0.01)]
        runs += [_sw(f, 0.03, Path(tmp), "rk4") for f in (0.02, 0.01)] + [_sw(0.02, 0.015, Path(tmp), "bm6")]
    _report(runs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "dimer_convergence.json").write_text(json.dumps({"runs": runs}, indent=1))


def _report(runs: list) -> None:
    """Each run's SW eps and their largest change against the first run's (the reference), printed and kept."""
    ref = runs[0]["sw_eps"]
    for r in runs:
        same = len(r["sw_eps"]) == len(ref)
        r["max_change_vs_reference"] = max(abs(a - b) for a, b in zip(r["sw_eps"], ref)) if same else None
        print(f"{r['integrator']} dt fraction {r['dt_fraction']}, grid {r['grid_step']}: SW "
              f"{['%.6f' % e for e in r['sw_eps']]}, change vs the first: {r['max_change_vs_reference']}, "
              f"{r['chains']} chains, {r['wall_s']:.0f} s", flush=True)


def _small(out: Path) -> None:
    """SW2 .. SW5 at thesis size: dt fractions 0.005 (reference), 0.01, 0.02 and the grid step halved at 0.02."""
    with tempfile.TemporaryDirectory() as tmp:
        runs = [_sw(f, 0.001, Path(tmp), "bm6", case=SMALL) for f in (0.005, 0.01, 0.02)]
        runs.append(_sw(0.02, 0.0005, Path(tmp), "bm6", case=SMALL))
    _report(runs)
    out.mkdir(parents=True, exist_ok=True)
    (out / "dimer_convergence_small.json").write_text(json.dumps({"runs": runs}, indent=1))


if __name__ == "__main__":
    main()
