"""Study: how the 90 % interval of δ narrows with the number K of independent records.

Run:  python bench/joint_identification.py --ensembles out/id/ensembles [--samples 150]
          [--experiments 200] [--sizes 1 2 5 10] [--json bench/results/joint_identification.json]

Computes (or reuses) the candidate ensembles δ ∈ {0.01, ..., 0.10} and ``--experiments``
synthetic records at δ_true = 0.06 (the axial-torsional Table 4.1 case, 100 RPM, 100 kN, bit
speed observed: ``drillstring identify`` with its defaults), then, for each K of ``--sizes``,
splits the records into disjoint groups of K and identifies δ from each group jointly
(:mod:`drillstring.identification.joint`: Σ_k L_k, tempering τ_K calibrated on groups of K
held-out realisations).  Reported per K: the groups, τ_K, how many joint 90 % HPD intervals
contain 0.06 and how many exclude δ <= 0.02, the mean interval width and |δ_opt − 0.06|; and
the same over the held-out pseudo-experiments of δ = 0.06 grouped by K (many more groups,
from the ensemble itself), and with the single-record τ_1 kept (to show why τ_K is needed).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import drillstring
from drillstring.identification import joint as jt
from drillstring.identification import likelihood as lk

DELTA_TRUE = 0.06


def _rates(L: np.ndarray, grid: np.ndarray, tau: float, level: float) -> dict:
    """Intervals of the joint posteriors of the rows of L (one group each, L summed)."""
    hits, excl, width, err = 0, 0, [], []
    for row in L:
        lo, hi, _ = lk.credible_interval(grid, lk.posterior(row / tau), level)
        hits += lo - 1e-9 <= DELTA_TRUE <= hi + 1e-9
        excl += lo > 0.02 + 1e-9
        width.append(hi - lo)
        err.append(abs(grid[np.argmax(row)] - DELTA_TRUE))
    n = len(L)
    return {"groups": n, "contains_0.06": int(hits), "excludes_le_0.02": int(excl),
            "coverage": hits / n, "exclusion": excl / n, "mean_width": float(np.mean(width)),
            "mean_abs_error": float(np.mean(err))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ensembles", type=Path, required=True)
    p.add_argument("--samples", type=int, default=150)
    p.add_argument("--experiments", type=int, default=200)
    p.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 5, 10])
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--level", type=float, default=0.9)
    p.add_argument("--json", type=Path)
    args = p.parse_args()
    start = time.perf_counter()
    r = drillstring.identify(ensembles=args.ensembles, synthetic_delta=DELTA_TRUE,
                             experiments=args.experiments, samples=args.samples, bootstrap=0,
                             workers=args.workers, level=args.level)
    grid = np.asarray(r.delta_grid)
    L = r.data.log_likelihood                               # (records, n_δ)
    L_cv = r.data.cross_validation["L"][:, :, r.n_red - 1]
    truth = r.data.cross_validation["truth"]
    j0 = int(np.argmin(np.abs(grid - DELTA_TRUE)))
    print(f"{len(L)} records at δ_true = {DELTA_TRUE}; {args.samples} realisations x "
          f"{grid.size} candidates; N_red = {r.n_red}, τ_1 = {r.temperature:g}; "
          f"identification {time.perf_counter() - start:.0f} s")
    rows = []
    for K in args.sizes:
        rng = np.random.default_rng(K)
        tau, cov, _, n_cal = jt.joint_temperature(L_cv, truth, grid, args.level, K, rng)
        groups = jt.disjoint_groups(len(L), K)
        sums = np.array([L[g].sum(axis=0) for g in groups])
        Gcv, _ = jt.grouped_pseudo_experiments(L_cv[truth == j0], truth[truth == j0], K,
                                               np.random.default_rng(100 + K))
        row = {"K": K, "tau_K": tau, "calibration_groups": n_cal,
               "calibration_coverage": cov,
               "records": _rates(sums, grid, tau, args.level),
               "records_tau_1": _rates(sums, grid, r.temperature, args.level),
               "held_out_at_0.06": _rates(Gcv, grid, tau, args.level)}
        rows.append(row)
        a, b, c = row["records"], row["records_tau_1"], row["held_out_at_0.06"]
        print(f"K = {K:2d}: τ_K = {tau:g} (held-out coverage {cov:.2f}, {n_cal} groups); "
              f"{a['groups']} joint experiments: contain 0.06 {a['contains_0.06']}/"
              f"{a['groups']}, exclude δ<=0.02 {a['excludes_le_0.02']}/{a['groups']}, "
              f"width {a['mean_width']:.3f}, |err| {a['mean_abs_error']:.3f} | τ_1: "
              f"{b['contains_0.06']}/{b['groups']}, {b['excludes_le_0.02']}/{b['groups']} | "
              f"held-out δ=0.06: {c['coverage']:.2f}, {c['exclusion']:.2f} of {c['groups']}")
    if args.json:
        args.json.write_text(json.dumps({
            "delta_true": DELTA_TRUE, "samples": args.samples, "records": len(L),
            "n_red": r.n_red, "tau_1": r.temperature, "level": args.level,
            "delta_grid": grid.tolist(), "by_K": rows,
            "wall_time_s": time.perf_counter() - start}, indent=2) + "\n")


if __name__ == "__main__":
    main()
