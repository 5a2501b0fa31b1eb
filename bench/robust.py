"""Benchmark: wall time of the robust optimisation (Section 4.8.3), projected to the thesis-size
study (5 x 5 grid, 150 realisations per point, 100 s each) from a measured fraction.

Run:  python bench/robust.py [--samples 30] [--points 2] [--workers 1 2]

Times `run_robust_grid` on the first ``--points`` points of the thesis grid with ``--samples``
realisations each, for each worker count (a fresh store every time), and projects
points x samples to 25 x 150.  The projection is linear in the number of realisations (each
grid point also pays one deterministic reference run and, with Dask, the task start-up).
"""

from __future__ import annotations

import argparse
import tempfile
import time

from drillstring.config import axial_torsional_config
from drillstring.stochastic.uncertainty import Uncertainty
from drillstring.studies.optimize import run_robust_grid

THESIS = {"points": 25, "samples": 150}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=30)
    p.add_argument("--points", type=int, default=2)
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = p.parse_args()
    cfg = axial_torsional_config()
    unc = Uncertainty(bitrock=0.005, mass=0.001, damping=0.001, stiffness=0.001)
    pairs = [(80.0 + 10 * i, 90e3) for i in range(args.points)]
    print(f"{args.points} grid points x {args.samples} realisations of 100 s")
    print(f"{'workers':>8} {'wall (s)':>9} {'per realisation (s)':>20} "
          f"{'projected 25 x 150 (min)':>25} {'speed-up':>9}")
    base = None
    for w in args.workers:
        with tempfile.TemporaryDirectory() as d:
            start = time.perf_counter()
            run_robust_grid(cfg, unc, [r for r, _ in pairs], [90e3], args.samples, 0, d, 0.1,
                            workers=w)
            wall = time.perf_counter() - start
        per = wall / (args.points * args.samples)
        projected = per * THESIS["points"] * THESIS["samples"] / 60
        base = base or wall
        print(f"{w:>8} {wall:>9.1f} {per:>20.3f} {projected:>25.1f} {base / wall:>9.2f}")
    print("target: the thesis-size study under 60 min on 2 cores")


if __name__ == "__main__":
    main()
