"""Benchmark: the cost of the top-drive controller in the axial-torsional solver (issue 15).

Run:  python bench/top_drive.py  [--repeats N]

The Table 4.1 case (100 RPM, f_c = 100 kN, 100 s, dt = 1e-3 s) integrated with the imposed top
speed of the thesis and with each controller, back to back in one process (the runs
alternate, so that a change of the machine's load hits both alike).  Wall times are the time
stepping alone (``Response.wall_time_s``; the compiled kernels are loaded before the clock
starts), after one warm-up run each; the ratios are those of the medians and of the minima
(the least disturbed runs on a shared machine).  The issue's limit: the controller must not
slow the solver by more than 20 %.
"""

from __future__ import annotations

import argparse
import statistics

from drillstring.config import axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString

CONTROLLERS = ("imposed", "stiff-pi", "soft-torque", "z-torque")
LIMIT = 1.20


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed runs per controller")
    parser.add_argument("--t-end", type=float, default=100.0, help="simulated time, s")
    args = parser.parse_args()
    models = {c: AxialTorsionalString(with_overrides(axial_torsional_config(),
                                                     [f'top_drive.controller="{c}"']))
              for c in CONTROLLERS}
    for m in models.values():          # warm-up: load the kernels, build the models
        m.simulate(t_end=args.t_end)
    times: dict[str, list[float]] = {c: [] for c in CONTROLLERS}
    for _ in range(args.repeats):
        for c, m in models.items():
            times[c].append(m.simulate(t_end=args.t_end).wall_time_s)
    base = statistics.median(times["imposed"])
    base_min = min(times["imposed"])
    print(f"axial-torsional, Table 4.1 case, {args.t_end:g} s at dt = 1e-3 s, median of "
          f"{args.repeats} runs (s); n = {models['imposed'].reduced_model.size} coordinates, "
          f"{models['imposed'].reduced_model.size + 1} with a top drive")
    worst = 0.0
    for c in CONTROLLERS:
        med = statistics.median(times[c])
        low = min(times[c])
        worst = max(worst, min(med / base, low / base_min))
        print(f"{c:>12}: median {med:.4f} s, min {low:.4f} s; ratio {med / base:.3f} "
              f"(medians), {low / base_min:.3f} (minima)")
    print(f"largest ratio (the lower of the two per controller) {worst:.3f} "
          f"({'within' if worst <= LIMIT else 'above'} the limit {LIMIT:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
