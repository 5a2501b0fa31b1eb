"""Benchmark: where the time of a whole robust optimisation (Section 4.8.3) goes, as
`drillstring optimize --robust --out DIR` runs it (issue 19, item 4).

Run:  python bench/robust.py [--samples 12] [--rpm 80:120:10] [--fc 90e3:110e3:5e3]
                             [--workers 2] [--json FILE]

Runs `optimize(robust=True, ...)` and `save` (grid.json and the figures) on a fresh folder and
prints, for the whole run and for each phase, the wall time, the CPU time of this process (the
driver: Dask's scheduler and nannies, the client, the stores' writers, the figures) and the CPU
time of its child processes (the Dask workers, and the deterministic grid's processes where it
runs on its own pool), with the load average before and after.  The phases are timed by
wrapping the functions of `drillstring.studies.optimize` and `drillstring.stochastic` that the
study calls (those missing in an older version are skipped), so the same script measures the
code before and after a change: run it on both trees one after the other, alternating, on a
shared machine.  The child CPU of a phase counts only the children reaped within it (the Dask
workers are reaped when the pool closes: within ``run_stores`` before the pool was shared with
the deterministic grid, at the end of ``optimize`` since).  The thesis-size study is
``--samples 150`` on the default 5 x 5 grid.

It also records Dask's task stream of the pool and prints how busy each worker was between
its first and last task, and its idle gaps between tasks (the gaps of 0.4-0.8 s at each store
of a worker waiting for a model that Dask's active memory manager had dropped were found so).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import resource
import tempfile
import time
from pathlib import Path

PHASES = (("drillstring.api.optimization", "check_runs"),
          ("drillstring.studies.optimize", "deterministic_study"),
          ("drillstring.studies.optimize", "run_robust_grid"),
          ("drillstring.stochastic.runner", "run_stores"),
          ("drillstring.stochastic.runner", "_prepare"),
          ("drillstring.stochastic.writer", "_write"),
          ("drillstring.studies.optimize", "robust_measures"))


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _timed(module, name: str, totals: dict):
    """Wrap ``module.name`` so that its calls add wall, driver CPU and child CPU to
    ``totals[name]``."""
    f = getattr(module, name)

    def wrapper(*args, **kwargs):
        wall, cpu, children = time.perf_counter(), time.process_time(), _children_cpu()
        try:
            return f(*args, **kwargs)
        finally:
            t = totals.setdefault(name, {"calls": 0, "wall_s": 0.0, "driver_cpu_s": 0.0,
                                         "children_cpu_s": 0.0})
            t["calls"] += 1
            t["wall_s"] += time.perf_counter() - wall
            t["driver_cpu_s"] += time.process_time() - cpu
            t["children_cpu_s"] += _children_cpu() - children

    setattr(module, name, wrapper)


def _record_task_stream(streams: list) -> None:
    """Make ``runner.dask_client`` record its pool's task stream into ``streams``."""
    import contextlib

    from drillstring.stochastic import runner

    opened = runner.dask_client

    @contextlib.contextmanager
    def recorded(*args, **kwargs):
        with opened(*args, **kwargs) as client:
            if client is None:
                yield client
                return
            client.get_task_stream()          # installs the scheduler's task-stream plugin
            started = time.time()
            try:
                yield client
            finally:
                streams.extend(client.get_task_stream(start=started))

    runner.dask_client = recorded


def _worker_use(streams: list) -> dict:
    """Per worker: its busy seconds, span from first to last task, the idle gaps between."""
    spans: dict = {}
    for task in streams:
        for part in task["startstops"]:
            if part["action"] == "compute":
                spans.setdefault(task["worker"], []).append((part["start"], part["stop"]))
    out = {}
    for k, (_, s) in enumerate(sorted(spans.items())):
        s.sort()
        gaps = [max(0.0, b[0] - a[1]) for a, b in itertools.pairwise(s)]
        out[f"worker {k}"] = {"tasks": len(s), "busy_s": sum(b - a for a, b in s),
                              "span_s": s[-1][1] - s[0][0], "idle_gaps_s": sum(gaps),
                              "largest_gap_s": max(gaps, default=0.0)}
    return out


def main() -> None:
    import importlib

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=12, help="realisations per grid point")
    p.add_argument("--rpm", default="80:120:10")
    p.add_argument("--fc", default="90e3:110e3:5e3")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--json", type=Path, help="write the figures to this file")
    args = p.parse_args()
    load_before = os.getloadavg()
    wall0, cpu0, children0 = time.perf_counter(), time.process_time(), _children_cpu()
    from drillstring.api.optimization import optimize

    phases: dict = {}
    for module, name in PHASES:
        mod = importlib.import_module(module)
        if hasattr(mod, name):
            _timed(mod, name, phases)
    streams: list = []
    _record_task_stream(streams)
    imported = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        result = optimize(robust=True, rpm=args.rpm, fc=args.fc, samples=args.samples,
                          store=Path(d) / "stores", workers=args.workers)
        studied, cpu_studied = time.perf_counter(), time.process_time()
        result.save(Path(d) / "out")
        saved, cpu_saved = time.perf_counter(), time.process_time()
    n = len(result.grid) * args.samples
    report = {
        "grid_points": len(result.grid), "samples": args.samples, "realisations": n,
        "workers": args.workers, "load_before": load_before, "load_after": os.getloadavg(),
        "wall_s": saved - wall0, "imports_s": imported - wall0,
        "study_wall_s": studied - imported, "save_wall_s": saved - studied,
        "driver_cpu_s": time.process_time() - cpu0,
        "save_driver_cpu_s": cpu_saved - cpu_studied,
        "children_cpu_s": _children_cpu() - children0, "phases": phases,
        "workers_use": _worker_use(streams)}
    report["cpu_per_realisation_s"] = (report["driver_cpu_s"] + report["children_cpu_s"]) / n
    print(f"{len(result.grid)} grid points x {args.samples} realisations, {args.workers} "
          f"workers; load {load_before[0]:.2f} -> {report['load_after'][0]:.2f}")
    print(f"wall {report['wall_s']:.1f} s (imports {report['imports_s']:.1f}, study "
          f"{report['study_wall_s']:.1f}, save {report['save_wall_s']:.1f}); CPU: driver "
          f"{report['driver_cpu_s']:.1f} s, children {report['children_cpu_s']:.1f} s, "
          f"{report['cpu_per_realisation_s']:.3f} s per realisation")
    print(f"{'phase':>20} {'calls':>6} {'wall s':>8} {'driver CPU s':>13} {'child CPU s':>12}")
    for name, t in phases.items():
        print(f"{name:>20} {t['calls']:>6} {t['wall_s']:>8.2f} {t['driver_cpu_s']:>13.2f} "
              f"{t['children_cpu_s']:>12.2f}")
    for worker, u in report["workers_use"].items():
        print(f"{worker}: {u['tasks']} tasks, busy {u['busy_s']:.1f} s of its {u['span_s']:.1f} s "
              f"from first to last task; idle gaps {u['idle_gaps_s']:.2f} s, largest "
              f"{u['largest_gap_s']:.2f} s")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
