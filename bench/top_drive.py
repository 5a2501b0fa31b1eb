"""Benchmark: the cost of the top-drive controller in the axial-torsional solver (issue 15).

Run:  python bench/top_drive.py  [--repeats N] [--t-end T]

The Table 4.1 case (100 RPM, f_c = 100 kN, 100 s, dt = 1e-3 s) integrated with the imposed top
speed of the thesis and with each controller, back to back in one process.  The times are those of
the time stepping alone (``Response.wall_time_s``; the compiled kernels are loaded before the
clock starts), after one warm-up run each, on this thread's CPU clock by default
(``--clock cpu``: the clock of ``wall_time_s`` is swapped for ``time.thread_time``, so that on
a loaded machine the time the thread waits for a core is not counted; ``--clock wall`` keeps
the wall clock).  Each round runs the four cases once, in an order that
rotates from round to round, and gives each controller its ratio to the imposed-speed run of
the same round: a change of the machine's load between rounds hits both sides of a ratio
alike.  Printed per controller: the median of the rounds' ratios, their quartiles (the
spread), and the ratio of the minima (the least disturbed runs on a shared machine).  The
issue's limit: the controller must not slow the solver by more than 20 %.
"""

from __future__ import annotations

import argparse
import statistics
import time
import types

from drillstring.config import axial_torsional_config, with_overrides
from drillstring.dynamics import integrate
from drillstring.dynamics.axial_torsional import AxialTorsionalString

CONTROLLERS = ("imposed", "stiff-pi", "soft-torque", "z-torque")
LIMIT = 1.20


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21, help="rounds (timed runs per case)")
    parser.add_argument("--t-end", type=float, default=100.0, help="simulated time, s")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="the clock of the stepping's time (module docstring)")
    args = parser.parse_args()
    if args.clock == "cpu":     # run_chunks reads its clock as integrate._time.perf_counter
        integrate._time = types.SimpleNamespace(perf_counter=time.thread_time)
    models = {c: AxialTorsionalString(with_overrides(axial_torsional_config(),
                                                     [f'top_drive.controller="{c}"']))
              for c in CONTROLLERS}
    for m in models.values():          # warm-up: load the kernels, build the models
        m.simulate(t_end=args.t_end)
    times: dict[str, list[float]] = {c: [] for c in CONTROLLERS}
    for k in range(args.repeats):
        for c in CONTROLLERS[k % 4:] + CONTROLLERS[:k % 4]:
            times[c].append(models[c].simulate(t_end=args.t_end).wall_time_s)
    base = times["imposed"]
    print(f"axial-torsional, Table 4.1 case, {args.t_end:g} s at dt = 1e-3 s, {args.repeats} "
          f"rounds, {args.clock} clock; n = {models['imposed'].reduced_model.size} coordinates, "
          f"{models['imposed'].reduced_model.size + 1} with a top drive")
    print(f"{'':>12}  {'median s':>9} {'min s':>8}  {'ratio: median':>13} {'quartiles':>13} "
          f"{'of minima':>9}")
    worst = 0.0
    for c in CONTROLLERS:
        ratios = [x / b for x, b in zip(times[c], base, strict=True)]
        q1, _, q3 = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
        low = min(times[c]) / min(base)
        worst = max(worst, statistics.median(ratios))
        print(f"{c:>12}  {statistics.median(times[c]):9.4f} {min(times[c]):8.4f}  "
              f"{statistics.median(ratios):13.3f} {q1:6.3f}-{q3:<6.3f} {low:9.3f}")
    print(f"largest median ratio {worst:.3f} "
          f"({'within' if worst <= LIMIT else 'above'} the limit {LIMIT:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
