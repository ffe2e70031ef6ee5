"""Run every benchmark: chain throughput, history cost, stability suite, work-precision, LAMMPS overhead.

    python benchmarks/run_all.py [--quick] [--out benchmarks/out]

--quick runs all of them in a few minutes (shorter ladders, 1e5-step long run);
without it the figures of benchmarks/README.md are reproduced (~15 minutes).
Each script also runs on its own; outputs go to --out (git-ignored).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ["chain_throughput.py", "history_cost.py", "stability.py", "work_precision.py", "lammps_overhead.py",
           "chain_schemes.py", "fem_step_cost.py", "fem_locking.py"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=HERE / "out")
    args = ap.parse_args(argv)
    failed = []
    for script in SCRIPTS:
        if not (HERE / script).exists():  # a benchmark still being written
            print(f"== {script}: not present, skipped", flush=True)
            continue
        cmd = [sys.executable, str(HERE / script), "--out", str(args.out)] + (["--quick"] if args.quick else [])
        print(f"== {' '.join(cmd[1:])}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call(cmd)
        print(f"== {script}: exit {rc}, {time.perf_counter() - t0:.0f} s", flush=True)
        if rc:
            failed.append(script)
    if failed:
        print(f"failed: {failed}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
