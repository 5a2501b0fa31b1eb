"""Benchmark: what a user waits for at start-up, and how honest ``wall_time_s`` is.

Run:  python bench/startup.py [--runs 5] [--json bench/results/startup.json] [--vs OTHER_SRC]

Every figure is measured in this run, on this machine, each process a fresh interpreter (the
way a user starts the command line), the numba cache warm (one unmeasured run first).  On a
shared machine absolute times move with the load, so each command is timed in turn with a
yardstick process (A B A B ...) and the ratio is taken pair by pair; the medians are printed.

1. ``drillstring --help`` against a bare interpreter (``python -c pass``).
2. ``drillstring simulate`` of the axial-torsional default (Table 4.1, 100 s; response.nc,
   summary.json, five figures, run.json) against a process that only imports what the command
   needs (NumPy, SciPy, pydantic, numba, xarray, netCDF4, matplotlib): the ratio is the price
   of the work itself above the imports.
3. The first and the next ``wall_time_s`` of the same run in one process, in ``--runs`` fresh
   processes (the issue's bound: the first at most 20 % above the next).
4. Writing ``response.nc`` in a fresh process by ``Dataset.to_netcdf`` (which imports
   ``dask.distributed`` to choose a lock) against ``drillstring.output.netcdf.write_netcdf``.
5. Where one ``drillstring simulate`` spends its CPU time, phase by phase (process time, less
   sensitive to the load than wall time), and whether it imported ``dask.array``.
6. With ``--vs OTHER_SRC`` (the ``src`` folder of another checkout, e.g. the tree before a
   change): ``drillstring simulate`` of this tree and of that one in turn, whole processes, CPU
   (user + system of the child) and wall, the medians and the median of the pairwise ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
IMPORTS = ("import numpy, scipy.sparse, scipy.linalg, pydantic, numba, xarray, netCDF4, "
           "matplotlib.figure, matplotlib.backends.backend_agg")   # the figures need no pyplot

FIRST_AND_NEXT = """
import json
import drillstring
print(json.dumps([drillstring.simulate().wall_time_s for _ in range(3)]))
"""

WRITE = """
import json, sys, time
import drillstring
r = drillstring.simulate(t_end=10.0)
started = time.perf_counter()
{write}
took, distributed = time.perf_counter() - started, "distributed" in sys.modules
r.dataset.to_netcdf({other!r})   # after the clock: the same bytes, written by xarray
print(json.dumps([took, distributed]))
"""

PHASES = """
import json, sys, time
from pathlib import Path
clock, marks = time.process_time, []
def mark(name):
    marks.append((name, clock()))
mark("start")
from drillstring.cli import build_parser
mark("command line")
import numpy, scipy.sparse, scipy.linalg, pydantic, numba, xarray
from drillstring.config import axial_torsional_config
from drillstring.api.simulation import simulate
mark("imports (NumPy, SciPy, pydantic, numba, xarray, the model)")
r = simulate(axial_torsional_config())
mark("simulate(): model, kernels, time stepping, measures")
out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
from drillstring.output.netcdf import write_netcdf
write_netcdf(r.dataset, out / "response.nc")
mark("response.nc")
import matplotlib.figure, matplotlib.backends.backend_agg
mark("matplotlib import")
r.plot(out)
mark("the five figures")
r.save(out / "folder", plot=False)
mark("the rest of the run folder")
print(json.dumps({"phases": [(n, t - p) for (_, p), (n, t) in zip(marks, marks[1:])],
                  "wall_time_s": r.wall_time_s,
                  "dask_array_imported": "dask.array" in sys.modules}))
"""


def _env(src: Path = SRC) -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(src), *filter(None, [os.environ.get("PYTHONPATH")])])}


def _wall(argv: list[str], src: Path = SRC) -> float:
    started = time.perf_counter()
    subprocess.run(argv, env=_env(src), check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def _cpu_and_wall(argv: list[str], src: Path) -> tuple[float, float]:
    """CPU (user + system of the finished child) and wall seconds of one whole process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = _wall(argv, src)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime), wall


def versus(argv: list[str], other: Path, runs: int) -> dict:
    """``argv`` with this tree's ``src`` (A) and with ``other`` (B) in turn, ``runs`` times
    after one unmeasured run of each: CPU and wall medians, medians of the ratios A/B."""
    _wall(argv, SRC), _wall(argv, other)
    a, b = [], []
    for _ in range(runs):
        a.append(_cpu_and_wall(argv, SRC))
        b.append(_cpu_and_wall(argv, other))
    out = {}
    for i, what in enumerate(("cpu", "wall")):
        out[what] = {"a_median_s": statistics.median(x[i] for x in a),
                     "b_median_s": statistics.median(y[i] for y in b),
                     "ratio_median": statistics.median(x[i] / y[i]
                                                       for x, y in zip(a, b, strict=True))}
    return out


def _json(code: str, *args: str):
    done = subprocess.run([sys.executable, "-c", code, *args], env=_env(), check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def pairs(a: list[str], b: list[str], runs: int) -> dict:
    """A and B in turn, ``runs`` times after one unmeasured run of each: the medians and the
    median of the pairwise ratios A/B."""
    _wall(a), _wall(b)
    ta, tb = [], []
    for _ in range(runs):
        ta.append(_wall(a))
        tb.append(_wall(b))
    return {"a_median_s": statistics.median(ta), "b_median_s": statistics.median(tb),
            "ratio_median": statistics.median(x / y for x, y in zip(ta, tb, strict=True)),
            "a_s": ta, "b_s": tb}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="measured runs of each (5)")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--vs", type=Path, metavar="OTHER_SRC",
                        help="also time drillstring simulate against the src folder of another "
                             "checkout (A: this tree, B: that one)")
    args = parser.parse_args(argv)
    py = sys.executable
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "simulate")
        results["help_vs_bare_python"] = pairs([py, "-m", "drillstring", "--help"],
                                               [py, "-c", "pass"], args.runs)
        results["simulate_vs_imports"] = pairs(
            [py, "-m", "drillstring", "simulate", "--out", out, "-q"],
            [py, "-c", IMPORTS], args.runs)
        runs = [_json(FIRST_AND_NEXT) for _ in range(args.runs)]   # a fresh process each
        results["first_vs_next_wall_time_s"] = {
            "first_s": [first for first, *_ in runs], "next_s": [min(later) for _, *later in runs],
            "ratio": statistics.median(first / min(later) for first, *later in runs)}
        ratios, imported = [], []
        for _ in range(args.runs):
            (t_xr, dist_xr) = _json(WRITE.format(
                write=f"r.dataset.to_netcdf({out + '_xr.nc'!r})", other=out + "_xr2.nc"))
            (t_own, dist_own) = _json(WRITE.format(
                write="from drillstring.output.netcdf import write_netcdf\n"
                      f"write_netcdf(r.dataset, {out + '_a.nc'!r})", other=out + "_b.nc"))
            ratios.append(t_xr / t_own)
            imported.append((dist_xr, dist_own))
        results["to_netcdf_vs_write_netcdf"] = {
            "ratio_median": statistics.median(ratios),
            "distributed_imported_(to_netcdf, write_netcdf)": imported[0],
            "same_bytes": Path(out + "_a.nc").read_bytes() == Path(out + "_b.nc").read_bytes()}
        results["simulate_cpu_phases_s"] = _json(PHASES, str(Path(tmp) / "phases"))
        if args.vs:
            results["simulate_vs_other_tree"] = versus(
                [py, "-m", "drillstring", "simulate", "--out", out, "-q"], args.vs.resolve(),
                args.runs)
    h, s = results["help_vs_bare_python"], results["simulate_vs_imports"]
    f, w = results["first_vs_next_wall_time_s"], results["to_netcdf_vs_write_netcdf"]
    print(f"drillstring --help          {h['a_median_s']:6.3f} s  "
          f"(python -c pass {h['b_median_s']:.3f} s; ratio {h['ratio_median']:.2f})")
    print(f"drillstring simulate (AT)   {s['a_median_s']:6.3f} s  "
          f"(its imports alone {s['b_median_s']:.3f} s; ratio {s['ratio_median']:.2f})")
    print(f"wall_time_s first / next    {f['ratio']:6.3f}    (median of {args.runs} processes; "
          f"{statistics.median(f['first_s']):.3f} s vs {statistics.median(f['next_s']):.3f} s)")
    print(f"to_netcdf / write_netcdf    {w['ratio_median']:6.2f}    (distributed imported: "
          f"{w['distributed_imported_(to_netcdf, write_netcdf)']}; same bytes: "
          f"{w['same_bytes']})")
    phases = results["simulate_cpu_phases_s"]
    total = sum(t for _, t in phases["phases"])
    print(f"CPU time of one simulate, {total:.2f} s in all:")
    for name, t in phases["phases"]:
        print(f"  {t:6.3f} s  {100 * t / total:4.1f} %  {name}")
    print(f"  dask.array imported: {phases['dask_array_imported']}")
    if args.vs:
        for what, v in results["simulate_vs_other_tree"].items():
            print(f"simulate, this tree / {args.vs}: {what} {v['a_median_s']:.3f} s / "
                  f"{v['b_median_s']:.3f} s, ratio {v['ratio_median']:.3f}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
