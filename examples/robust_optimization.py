"""Robust optimisation of the operating point on a coarse grid (Sections 4.7.4, 4.8.3; 4-60).

Run:  python examples/robust_optimization.py [--samples 8] [--t-end 40] [--workers 2]
      [--out out/examples/robust]

For each grid point (top speed, f_c) a Monte Carlo store of the stochastic axial-torsional
model (4-48; delta_G = 0.005, delta_M = delta_C = delta_K = 0.001 as in Section 4.8) is
computed with common random numbers; the objective J = E{R} (4-49, 4-50) is maximised under
the chance constraints P(ss > ss_max), P(d > d_max), P(sigma > sigma_max) <= P_risk.  The
deterministic optimum (4-61) of the same grid is printed for comparison.  The thesis uses a
5 x 5 grid, 150 realisations and 100 s; this 2 x 2 grid with 8 realisations of 40 s runs in
about a minute (figures and grid.json in OUT).  Command-line equivalent:
``drillstring optimize --robust --rpm 80,90 --fc 90e3,95e3 --samples 8 --report``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import drillstring as dst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=8, help="realisations per grid point")
    ap.add_argument("--t-end", type=float, default=40.0, help="simulated time, s")
    ap.add_argument("--p-risk", type=float, default=0.1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("out/examples/robust"))
    args = ap.parse_args()

    cfg = dst.with_overrides(dst.axial_torsional_config(), [
        f"simulation.t_end={args.t_end!r}",
        f"simulation.window=[{args.t_end / 3!r}, {args.t_end!r}]"])
    # the feasible corner of the thesis grid; the dispersions of Section 4.8 are the defaults
    best = dst.optimize(cfg, robust=True, rpm=[80.0, 90.0], fc=[90e3, 95e3],
                        samples=args.samples, p_risk=args.p_risk, store=args.out / "stores",
                        workers=args.workers)
    print(f"{'RPM':>5} {'f_c (kN)':>8} {'E{ROP} (m/h)':>12} {'feasible':>8}")
    for g in best.grid:
        print(f"{g.rpm:>5g} {g.fc_n / 1e3:>8g} {g.J_m_s * 3600:>12.3f} "
              f"{'yes' if g.feasible else 'no':>8}")
    for label, b in (("robust", best.optimum), ("deterministic", best.deterministic_optimum)):
        print(f"{label} optimum: " + ("none feasible" if b is None else
              f"{b.rpm:g} RPM, f_c = {b.fc_n / 1e3:g} kN, J = {b.J_m_s * 3600:.3f} m/h"))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "grid.json").write_text(best.to_json() + "\n")
    best.plot(args.out)
    print(f"grid.json and figures in {args.out}")


if __name__ == "__main__":
    main()
