"""Benchmark: the 2-worker efficiency of a whole study (issue 19, item 3): a robust
optimisation's grid (`run_robust_grid`) and an identification's candidate stores
(`compute_stores`), with 1 worker (in-process) and with 2 Dask workers.

Run:  python bench/study_pool.py [--study robust identify] [--points 4] [--samples 8]
                                 [--t-end 30] [--repeats 2]

Each run computes a fresh set of stores (a temporary folder), the whole call timed: the store
creation, every point's deterministic reference, the cluster start (2 workers) and the writes
included, as a user running the study sees it.  Efficiency = T(1) / (2 T(2)): the study's
2-worker rate against twice its 1-worker rate.  Each repeat times the 1- and 2-worker runs back
to back and the median of the repeats' efficiencies is reported (on a shared machine other load
only slows a run down, and close runs see nearly the same load); the load average is printed
before each run.  Sizes are small on purpose (a study of a few stores of short runs is where a
store's tail weighs most); the same script runs on older code for the before/after comparison
(it uses only `run_robust_grid` and `compute_stores`, whose signatures did not change).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

from drillstring.config import axial_torsional_config, with_overrides
from drillstring.identification.ensembles import compute_stores, identification_config
from drillstring.stochastic.uncertainty import Uncertainty
from drillstring.studies.optimize import run_robust_grid


def robust(cfg, points: int, samples: int, workers: int, folder: Path) -> None:
    unc = Uncertainty(bitrock=0.05, mass=0.01, damping=0.01, stiffness=0.01)
    rpms = [80.0 + 10 * i for i in range(points)]
    run_robust_grid(cfg, unc, rpms, [100e3], samples, 0, folder, 0.1, workers=workers)


def identify(cfg, points: int, samples: int, workers: int, folder: Path) -> None:
    deltas = [round(0.01 * (k + 1), 12) for k in range(points)]
    jobs = [(d, samples, 0, folder / f"delta{d:g}.zarr") for d in deltas]
    compute_stores(cfg, jobs, workers)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--study", nargs="+", choices=("robust", "identify"),
                   default=["robust", "identify"])
    p.add_argument("--points", type=int, default=4, help="stores in the study")
    p.add_argument("--samples", type=int, default=8, help="realisations per store")
    p.add_argument("--t-end", type=float, default=30.0, help="simulated time, s")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--json", type=Path, help="write the figures to this file")
    args = p.parse_args()
    base = axial_torsional_config()
    window = (0.6 * args.t_end, args.t_end)
    cfgs = {"robust": with_overrides(base, [f"simulation.t_end={args.t_end!r}",
                                            f"simulation.window=[{window[0]!r}, "
                                            f"{window[1]!r}]"]),
            "identify": identification_config(base, args.t_end, window)}
    studies = {"robust": robust, "identify": identify}
    report = {"points": args.points, "samples": args.samples, "t_end_s": args.t_end,
              "cores": os.cpu_count(), "studies": {}}
    print(f"{args.points} stores x {args.samples} realisations of {args.t_end:g} s")
    print(f"{'study':>9} {'repeat':>6} {'load 1 min':>10} {'T(1) s':>8} {'T(2) s':>8} "
          f"{'efficiency':>10}")
    for name in args.study:
        rounds = []
        for r in range(args.repeats):
            wall, load = {}, os.getloadavg()[0]
            for w in (1, 2):
                with tempfile.TemporaryDirectory() as d:
                    start = time.perf_counter()
                    studies[name](cfgs[name], args.points, args.samples, w, Path(d))
                    wall[w] = time.perf_counter() - start
            eff = wall[1] / (2 * wall[2])
            rounds.append({"load_1min": load, "wall_1_s": wall[1], "wall_2_s": wall[2],
                           "efficiency": eff})
            print(f"{name:>9} {r:>6} {load:>10.2f} {wall[1]:>8.1f} {wall[2]:>8.1f} {eff:>10.2f}")
        med = statistics.median(x["efficiency"] for x in rounds)
        report["studies"][name] = {"rounds": rounds, "median_efficiency": med}
        print(f"{name:>9} median efficiency {med:.2f}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
