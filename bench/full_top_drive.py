"""Benchmark: the cost per step of the top-drive controllers in the full 3D model (issue 15).

Run:  python bench/full_top_drive.py  [--repeats N] [--t-end S]

The full model's reference case (Appendix F, 166 modes, dt = 1e-3 s) integrated with the
imposed top speed of the thesis and with each controller, back to back in one process (the
runs alternate, in turn forwards and backwards, so that a change of the machine's load hits
all alike).  Wall times are the time stepping alone (``Response.wall_time_s``; the compiled
kernels are loaded and the reduced models built before the clock starts), after one warm-up
run each; the ratios are
those of the medians and of the minima (the least disturbed runs on a shared machine), and
the iterations per step show that Newton keeps its pace with the controller's terms.
"""

from __future__ import annotations

import argparse
import statistics

from drillstring.config import Config, with_overrides
from drillstring.dynamics.full import FullString

CONTROLLERS = ("imposed", "stiff-pi", "soft-torque", "z-torque")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per controller")
    parser.add_argument("--t-end", type=float, default=2.0, help="simulated time, s")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="configuration overrides (e.g. simulation.modes.lateral=20)")
    args = parser.parse_args()
    models = {c: FullString(with_overrides(Config(), [*args.set,
                                                      f'top_drive.controller="{c}"']))
              for c in CONTROLLERS}
    iterations = {}
    for c, m in models.items():          # warm-up: load the kernels, build the models
        ds = m.simulate(t_end=args.t_end).dataset
        iterations[c] = (ds.attrs["iterations"], ds.attrs["outer_iterations"])
    times: dict[str, list[float]] = {c: [] for c in CONTROLLERS}
    for k in range(args.repeats):      # forwards, then backwards: no controller always first
        for c, m in (models.items() if k % 2 == 0 else reversed(models.items())):
            times[c].append(m.simulate(t_end=args.t_end).wall_time_s)
    n_steps = round(args.t_end / models["imposed"].config.simulation.time_step)
    base, base_min = statistics.median(times["imposed"]), min(times["imposed"])
    n = models["imposed"].reduced_model.reduced.size
    print(f"full model, reference case, {args.t_end:g} s = {n_steps} steps, median of "
          f"{args.repeats} runs; n = {n} coordinates, {n + 1} with a top drive")
    for c in CONTROLLERS:
        med, low = statistics.median(times[c]), min(times[c])
        it, outer = iterations[c]
        print(f"{c:>12}: {1e3 * med / n_steps:.3f} ms/step (median), {1e3 * low / n_steps:.3f} "
              f"(min); ratio {med / base:.3f} (medians), {low / base_min:.3f} (minima); "
              f"{it / n_steps:.2f} interface iterations, {outer / n_steps:.2f} outer a step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
