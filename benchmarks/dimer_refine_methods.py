"""Solitary-wave refinement of the dimer scans: batched grid rounds against Brent's method (issue 11).

    python benchmarks/dimer_refine_methods.py [--full]

At alpha = 0.6436 the grid is scanned once (quick: 320 beads, eps 0.12 .. 0.9 step 0.03, SW6 .. SW8;
``--full``: 520 beads, eps 0.005 .. 0.07 step 0.001, SW2 .. SW5), then each solitary wave's bracket is
refined to 1e-5 in eps by the grid rounds (9 points a round, :func:`granlammps.analysis.minima.refine_minima`)
and by Brent's method (:func:`granlammps.analysis.minima.brent_minima`, what dimer-sw-map uses).  Prints
each method's eps, the loss at them, the chains each integrated and the largest difference between them.
"""
from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np


def main(argv=None) -> None:
    from granlammps.reproduce import Context
    from granlammps.reproduce.dimer_scan import Scanner, eps_grid, refined, sw_brackets
    from granlammps.scene.files import sizes

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="SW2 .. SW5 at thesis size (about a minute)")
    args = ap.parse_args(argv)
    mode = "full" if args.full else "quick"
    warnings.simplefilter("ignore")  # the scans' step is above the dt rule's default on purpose
    with tempfile.TemporaryDirectory() as tmp:
        sz = dict(sizes("dimer", mode, "dimer-eps-scan"), refine_tol=1e-5, refine_points=9,
                  eps_ranges=[[0.005, 0.07, 0.001]] if args.full else [[0.12, 0.9, 0.03]])
        ctx = Context(id="bench", mode=mode, seed=0, out=Path(tmp) / "scan")
        eps = eps_grid(sz)
        F, _ = Scanner(ctx, sz, sz["alpha"]).amplitudes(eps)
        _, brackets = sw_brackets(sz, eps, F)
        found = {}
        for method in ("grid", "brent"):
            scan = Scanner(ctx, dict(sz, refine_method=method), sz["alpha"])
            scan.amplitudes(eps)  # the grid again, from the cache: the refinement's chains alone are counted
            before, t0 = scan.chains, time.perf_counter()
            x, loss, evals = refined(scan.loss, brackets, scan.sz)
            found[method] = x
            print(f"{method:5s}: eps {np.round(x, 7).tolist()}, loss {np.array2string(loss, precision=2)}, "
                  f"{evals} evaluations, {scan.chains - before} chains, {time.perf_counter() - t0:.1f} s", flush=True)
    print(f"largest |brent - grid| = {np.max(np.abs(found['brent'] - found['grid'])):.2g}")


if __name__ == "__main__":
    main()
