"""Benchmark: the cost per step of friction along a deviated string (issue 17).

Run:  python bench/along_string.py  [--repeats N]  [--against SRC [--compare T]]  [--parts]

examples/s_shaped_well.toml drilling (60 RPM, f_c = 100 kN, 20 s, dt = 1e-3 s) with its
survey, so the step with friction at every node (Newton on all the reduced coordinates,
dynamics/kernels/along_string.py), and with a vertical survey, so the condensed two-speed
step of the thesis (dynamics/kernels/newmark.py): the same mesh (89 nodes) and modes (the
deviated basis has one more column, the static correction).  The runs alternate in one
process, after one warm-up each; wall times are the time stepping alone
(``Response.wall_time_s``).

``--against SRC``: A/B against another source tree SRC (a ``src`` folder holding the package,
e.g. one exported by ``git archive``): two worker processes, this tree's and SRC's, each
with its compiled models, run their vertical and deviated cases in turn, back to back (the
order of the two trees swapped at every repeat), and the ratios are taken repeat by repeat.
Both the wall time of the stepping and the CPU time of the worker's
thread over the whole ``simulate`` call (the set-up included: a few ms) are given per step.
``--parts``: the CPU time of the parts of a Newton iteration of the deviated step and of
a whole step, each in a compiled loop from a state 0.2 s into the run (best of five).
``--compare T`` also runs T s of the deviated case in both trees and prints the largest
difference of each series, relative to the series' largest magnitude.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "s_shaped_well.toml"
HERE_SRC = Path(__file__).resolve().parent.parent / "src"
SERIES = ("bit_displacement", "rop", "bit_speed", "weight_on_bit", "torque_on_bit",
          "surface_torque", "q", "q_dot")


def _models():
    from drillstring.config import load_config, with_overrides
    from drillstring.dynamics.axial_torsional import AxialTorsionalString

    base = with_overrides(load_config(EXAMPLE), ["simulation.t_end=20.0",
                                                 "simulation.window=[10.0, 20.0]"])
    models = {"vertical": AxialTorsionalString(with_overrides(
                  base, ["trajectory.survey=[]", 'operation.initial_rotation="turning"'])),
              "deviated": AxialTorsionalString(with_overrides(
                  base, ['operation.initial_rotation="steady"']))}
    for m in models.values():
        m.simulate(t_end=0.1)
    return models


def _worker() -> None:
    """Answer the parent's requests, one JSON line each: ``run NAME`` (us per step and
    iterations per step), ``series T PATH`` (the deviated series of T s into PATH, .npz)."""
    import numpy as np

    models = _models()
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        cmd = line.split()
        if cmd[0] == "run":
            start = time.thread_time()
            r = models[cmd[1]].simulate()
            reply = {"us": 1e6 * r.wall_time_s / r.n_steps,
                     "cpu_us": 1e6 * (time.thread_time() - start) / r.n_steps,
                     "iterations": r.dataset.attrs["iterations"] / r.n_steps}
        else:
            t_end = float(cmd[1])
            r = models["deviated"].simulate(t_end=t_end)
            np.savez(cmd[2], **{k: r.dataset[k].values for k in SERIES if k in r.dataset})
            reply = {"status": r.status}
        print(json.dumps(reply), flush=True)


class _Tree:
    """A worker process on the package of the source tree ``src``."""

    def __init__(self, src: Path) -> None:
        env = dict(os.environ, PYTHONPATH=str(src))
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.ask(None)

    def ask(self, request: str | None) -> dict:
        if request is not None:
            self.proc.stdin.write(request + "\n")
            self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("the worker stopped")
        return json.loads(line)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def _against(other: Path, repeats: int, compare: float) -> None:
    trees = {"new": _Tree(HERE_SRC), "old": _Tree(other)}
    try:
        us = {(t, c): [] for t in trees for c in ("vertical", "deviated")}
        cpu = {key: [] for key in us}
        its = {}
        for k in range(repeats):
            order = ("new", "old") if k % 2 == 0 else ("old", "new")
            for name in order:
                for case in ("vertical", "deviated"):
                    reply = trees[name].ask(f"run {case}")
                    us[name, case].append(reply["us"])
                    cpu[name, case].append(reply["cpu_us"])
                    its[name, case] = reply["iterations"]
        def med(a, b):
            return statistics.median(x / y for x, y in zip(a, b, strict=True))
        for label, t in (("wall", us), ("cpu", cpu)):
            for (name, case), times in t.items():
                print(f"{label:>4} {name:>3} {case:>9}: {' '.join(f'{x:.2f}' for x in times)}"
                      f" us/step, {its[name, case]:.2f} iterations/step")
            new, old = t["new", "deviated"], t["old", "deviated"]
            print(f"{label:>4} deviated new / old per step: median {med(new, old):.3f} "
                  f"(of the minima {min(new) / min(old):.3f})")
            for name in trees:
                print(f"{label:>4} {name} deviated / vertical: median "
                      f"{med(t[name, 'deviated'], t[name, 'vertical']):.1f}")
        if compare > 0.0:
            import tempfile

            import numpy as np

            with tempfile.TemporaryDirectory() as tmp:
                series = {}
                for name, tree in trees.items():
                    path = str(Path(tmp) / f"{name}.npz")
                    print(f"{name}: {compare:g} s deviated, {tree.ask(f'series {compare} {path}')}")
                    series[name] = dict(np.load(path))
            new, old = series["new"], series["old"]
            for key in new:
                scale = float(np.abs(old[key]).max()) or 1.0
                diff = float(np.abs(new[key] - old[key]).max())
                print(f"  {key:>16}: max |new - old| = {diff:.3e} "
                      f"({diff / scale:.2e} of max |old| = {scale:.4g})")
    finally:
        for tree in trees.values():
            tree.close()


def _parts() -> None:
    import numpy as np
    from numba import njit

    from drillstring.dynamics.kernels import along_string as kernel
    from drillstring.dynamics.kernels import along_string_loads as loads

    captured = []
    bundle = kernel.bundle

    def spy(*args, **kwargs):
        captured.append(bundle(*args, **kwargs))
        return captured[-1]
    kernel.bundle = spy
    r = _models()["deviated"].simulate(t_end=0.2)
    kernel.bundle = bundle
    model = captured[-1]
    plan = kernel.prepare(model, 1e-3)
    q, v = r.dataset["q"].values[-1].copy(), r.dataset["q_dot"].values[-1].copy()
    n = q.size
    a, c, q1, v1, a1, c1 = (np.zeros(n), np.zeros(8), np.empty(n), np.empty(n), np.empty(n),
                            np.zeros(8))

    @njit
    def speeds(model, plan, v, count):
        for _ in range(count):
            loads.node_speeds(model, v, plan.work[loads.U], plan.work[loads.W])

    @njit
    def laws(model, plan, count):
        for _ in range(count):
            loads.wall_laws(model, plan.work, 2000.0)

    @njit
    def project(model, plan, count):
        for _ in range(count):
            loads.project(model.PuT, model.PtT, plan.work, plan.Y, plan.vec[0], plan.jp)

    @njit
    def solve(plan, count):
        for _ in range(count):
            plan.jp[:] = plan.kp
            loads.unpack(plan.jp, plan.jac)
            plan.vec[0, :] = 1.0
            kernel._solve(plan.jac, plan.vec[0])

    @njit
    def steps(model, plan, q, v, a, c, q1, v1, a1, c1, count):
        it = 0
        for _ in range(count):
            it += kernel._step(model, plan, q, v, a, c, 1e-3, 1e-9, 50, True, q1, v1, a1,
                               c1)[3]
        return it

    steps(model, plan, q, v, a, c, q1, v1, a1, c1, 1)     # a consistent acceleration
    q, v, a = q1.copy(), v1.copy(), a1.copy()
    count = 5000
    runs = {"node speeds": lambda: speeds(model, plan, v, count),
            f"wall laws ({model.normal.size} nodes)": lambda: laws(model, plan, count),
            "projection (loads, Jacobian)": lambda: project(model, plan, count),
            f"unpack and solve ({n} x {n})": lambda: solve(plan, count),
            "whole step": lambda: steps(model, plan, q, v, a, c, q1, v1, a1, c1, count)}
    for name, run in runs.items():
        run()
        best = float("inf")
        for _ in range(5):
            start = time.thread_time()
            run()
            best = min(best, time.thread_time() - start)
        print(f"{name:>30}: {1e6 * best / count:.2f} us (CPU)")
    print(f"iterations per step: {steps(model, plan, q, v, a, c, q1, v1, a1, c1, 100) / 100}")
    print(f"load average: {os.getloadavg()[0]:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--against", type=Path, help="another source tree (its src folder)")
    parser.add_argument("--compare", type=float, default=0.0,
                        help="with --against: seconds of a deviated run to compare")
    parser.add_argument("--parts", action="store_true",
                        help="the CPU time of the parts of the deviated step")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.parts:
        _parts()
        return
    if args.worker:
        _worker()
        return
    if args.against is not None:
        _against(args.against, args.repeats, args.compare)
        return
    models = _models()
    per_step: dict[str, list[float]] = {k: [] for k in models}
    for _ in range(args.repeats):
        for name, m in models.items():
            r = m.simulate()
            per_step[name].append(r.wall_time_s / r.n_steps)
    for name, times in per_step.items():
        print(f"{name:>9}: {models[name].reduced_model.size} coordinates, "
              f"{' '.join(f'{1e6 * t:.2f}' for t in times)} us/step")
    ratios = [d / v for d, v in zip(per_step["deviated"], per_step["vertical"], strict=True)]
    print(f"deviated / vertical per step: median {statistics.median(ratios):.1f}, "
          f"of the minima {min(per_step['deviated']) / min(per_step['vertical']):.1f}")


if __name__ == "__main__":
    main()
