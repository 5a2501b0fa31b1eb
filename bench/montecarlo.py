"""Benchmark: the Monte Carlo driver (drillstring.stochastic.runner) on the axial-torsional case
(Table 4.1, 100 RPM, f_c = 100 kN; default 100 s simulated, window [0.6 t_end, t_end]).

Run:  python bench/montecarlo.py  [--t-end 100] [--samples-serial 200] [--samples-parallel 400]
                                  [--workers 2] [--repeats 5] [--memory-samples 50 500] ...

Every number is measured in this run, on this machine.  Throughput and overhead are measured
in ``--repeats`` rounds of (paired 1-worker run at delta = 0, 1-worker run, Dask run, bare
reference), each on fresh stores.  The rates reported are the best round of each kind: on a
shared machine other load only slows a run down, so the fastest round is the closest to the
code's own cost.  The targets use ratios measured close together instead, whose noise cancels:
the parallel efficiency of each round (its two runs follow each other) and the overhead (b0)
paired within one run, each the median of the rounds.  Every round is printed.

1. Throughput: realisations per minute with 1 worker (in-process) and with ``--workers``
   Dask worker processes (LocalCluster, one thread each), each on a fresh Zarr store.  The
   driver writes rows in batches (run_montecarlo's ``flush_interval``, default 1 s) and calls
   its progress callback once per batch; the rate is the steady one, (k_last - k_first) /
   (t_last - t_first) between the first and the last batch written to the store, so it
   excludes the model build, the deterministic reference run, the store creation and the
   cluster start-up and shut-down.  Those fixed costs are printed: the whole call minus
   N / rate, and, separately, the construction (and the close) of a LocalCluster + Client of
   the same shape, timed on its own.  Parallel efficiency = rate(N) / (N rate(1)): the
   in-process driver against N worker processes, while the driver process (Zarr writes, the
   scheduler) shares the same cores.  The target uses the median of the rounds' efficiencies
   (a round's two runs follow each other, so they see nearly the same machine); the
   efficiency of the best rates is printed too, but those may come from rounds under
   different outside load, which hurts a run on every core more than a run on one.
2. Driver overhead: the time per realisation of the in-process driver against a bare
   deterministic ``integrate`` + ``summarize`` of the same model, in wall time and in CPU time
   of the whole process (the writer thread included, which the wall time hides on a second
   core).  (b0), the target: the driver at zero dispersion, where a realisation integrates
   exactly the deterministic model, so the difference is the layer's own cost (sampling,
   set-up, summary, writes, loop).  It is paired: in the same run, each realisation is
   followed by a bare run in the same thread, and the driver's time is the time from one
   realisation's start to the next's minus the bare run's, so load that comes and goes on a
   shared machine hits both alike (comparing separate runs, as before, left +-10 % of noise
   on a few-% difference).  The pairing halves the rate, so that run's flush interval is
   doubled (same rows per batch).  (b): the unpaired driver at the benchmark's dispersions
   (1 / steady rate) against the bare runs' best round (mean of ``--bare-runs``), which also
   counts the random law's extra cost (its cross term, a property of the random model).  (c):
   against the integrate + summarize of the same random model timed inside the driver.  The
   1-worker runs also split the driver's time (``realisation`` and ``_write`` wrapped in
   timers).
3. Peak memory: the RSS high-water mark of a fresh subprocess per measurement that runs the
   1-worker driver for each of ``--memory-samples`` realisations with a shortened simulation
   (``--memory-t-end``, default 100 s: the realisations of the throughput runs; much shorter
   ones finish 50 realisations within one flush interval, so the small run never reaches
   the steady batch size the large one has, and the writer's bounded buffers look like
   growth).  The high-water mark is the kernel's VmHWM
   (/proc/self/status), reset to the current RSS after the imports, so it covers the
   run_montecarlo call (model build, reference run, store creation, the loop); not
   ``ru_maxrss``, which a child of this process inherits from it (printed for comparison;
   it is the fallback off Linux).  Also the current RSS (psutil) when the first and the last
   row are written, which isolates the streaming loop.  Results stream to the store, so
   none of it may grow with N.

Targets: parallel efficiency >= 85 %, driver overhead < 5 %, flat memory (peak RSS for the
largest N within ``--memory-tolerance`` of the smallest).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from drillstring.config import Config, axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import integrate
from drillstring.post.measures import summarize
from drillstring.stochastic.runner import FLUSH_INTERVAL, run_montecarlo
from drillstring.stochastic.store import QUANTITIES, SUMMARY
from drillstring.stochastic.uncertainty import Uncertainty

TARGET_EFFICIENCY = 0.85
TARGET_OVERHEAD = 0.05
MIB = 1024.0 * 1024.0


def case(t_end: float) -> Config:
    """Table 4.1 case at 100 RPM, 100 kN, simulated over [0, t_end], window [0.6, 1] t_end."""
    cfg = with_overrides(axial_torsional_config(), [
        "operation.top_speed_hz=" + repr(100.0 / 60.0),
        "operation.static_bit_force=100e3",
        f"simulation.t_end={t_end!r}",
        f"simulation.window=[{0.6 * t_end!r}, {t_end!r}]"])
    return cfg


def uncertainty(args) -> Uncertainty:
    return Uncertainty(bitrock=args.delta_bitrock, mass=args.delta_m, damping=args.delta_c,
                       stiffness=args.delta_k)


def _children_cpu(proc) -> float:
    """CPU seconds (user + system) of the live descendants of ``proc`` (the Dask workers)."""
    import psutil

    total = 0.0
    for child in proc.children(recursive=True):
        try:
            t = child.cpu_times()
            total += t.user + t.system
        except psutil.Error:
            pass
    return total


def timed_run(cfg: Config, unc: Uncertainty, samples: int, seed: int, store: Path,
              workers: int, paired=None) -> dict:
    """One run_montecarlo call on a fresh store: the whole call, the instants at which batches
    of rows reached the store (progress callback, once per flush) and the CPU time of this
    process (driver, writer thread, Dask scheduler and client threads) and of its child
    processes (the workers) between the first and the last flush.  With 1 worker the
    realisations run in this process and ``realisation`` of drillstring.stochastic.runner and
    ``_write`` of drillstring.stochastic.writer are wrapped in timers (both are looked up as
    module globals; they are restored afterwards).

    ``paired`` (1 worker only): a callable run right after each realisation, in the same
    thread (a bare deterministic run): its wall and thread CPU time are recorded, and the
    driver's own time per realisation is the time from one realisation's start to the next's,
    minus the paired run's.  Both are sampled at the same moments, so a change of the
    machine's load during the run affects both alike.  The pairing halves the rate at which
    rows arrive, so the run's flush interval is doubled: its batches hold as many rows as an
    unpaired run's (the cost of a row's writes falls with the batch size)."""
    import psutil

    from drillstring.stochastic import runner as mc
    from drillstring.stochastic import writer as wr

    if samples < 2:
        raise ValueError("at least 2 realisations are needed for a steady rate")
    proc = psutil.Process()
    stamps: list[tuple[float, int, float, float]] = []   # (time, rows on disk, CPU drv, wrk)
    inner_s, real_s, write_s = [], [], []
    marks: list[tuple[float, float]] = []   # (wall, process CPU) at each realisation's start
    pair_s: list[tuple[float, float]] = []  # (wall, thread CPU) of each paired run
    realisation, write = mc.realisation, wr._write

    def progress(k: int, n: int, rate: float) -> None:
        if k > 0:   # the call at the start of the computing (k = 0 on a fresh store) is no batch
            stamps.append((time.perf_counter(), k, time.process_time(),
                           _children_cpu(proc) if workers > 1 else 0.0))

    def timed_realisation(*a, **kw):
        t0 = time.perf_counter()
        marks.append((t0, time.process_time()))
        res = realisation(*a, **kw)
        real_s.append(time.perf_counter() - t0)
        inner_s.append(res.get("wall_time_s", np.nan))
        if paired is not None:
            p0, c0 = time.perf_counter(), time.thread_time()
            paired()
            pair_s.append((time.perf_counter() - p0, time.thread_time() - c0))
        return res

    def timed_write(writer, batch):
        t0 = time.perf_counter()
        write(writer, batch)
        write_s.append((time.perf_counter() - t0, len(batch)))

    if workers == 1:
        mc.realisation, wr._write = timed_realisation, timed_write
    t0 = time.perf_counter()
    try:
        counts = run_montecarlo(cfg, unc, samples, seed, store, workers=workers,
                                progress=progress,
                                flush_interval=FLUSH_INTERVAL * (2 if paired else 1))
    finally:
        mc.realisation, wr._write = realisation, write
    t1 = time.perf_counter()
    if counts["computed_now"] != samples or stamps[-1][1] != samples or len(stamps) < 2:
        raise RuntimeError(f"{store}: expected {samples} realisations in several flushes, "
                           f"got {counts}, {len(stamps)} flushes")
    (ta, ka, ca, wa), (tb, kb, cb, wb) = stamps[0], stamps[-1]
    steady = (kb - ka) / (tb - ta)  # realisations per second
    out = {"workers": workers, "samples": samples, "counts": counts, "call_s": t1 - t0,
           "first_s": ta - t0, "tail_s": t1 - tb, "rate": steady,
           "fixed_s": (t1 - t0) - samples / steady, "flushes": len(stamps),
           "driver_cpu": (cb - ca) / (kb - ka), "worker_cpu": (wb - wa) / (kb - ka)}
    if paired is not None:
        # realisations k0 .. N-2 (from each start to the next): past the first batch's writes
        k0 = min(10, samples // 4)
        mark, pair = np.array(marks), np.array(pair_s)
        span = mark[-1] - mark[k0]
        n = len(mark) - 1 - k0
        bare_wall, bare_cpu = pair[k0:-1].sum(axis=0)
        out |= {"paired_n": n, "driver_wall_s": (span[0] - bare_wall) / n,
                "driver_cpu_s": (span[1] - bare_cpu) / n, "bare_wall_s": bare_wall / n,
                "bare_cpu_s": bare_cpu / n}
    if workers == 1:
        out |= {"realisation_s": float(np.mean(real_s)),
                "integrate_summarize_s": float(np.nanmean(inner_s)),
                "write_s": sum(w for w, _ in write_s) / samples,
                "rows_per_flush": samples / len(write_s)}
    return out


def cluster_startup(workers: int) -> tuple[float, float]:
    """Seconds to start, and to close, a LocalCluster + Client like the driver's."""
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    client.wait_for_workers(workers)
    t1 = time.perf_counter()
    client.close()
    cluster.close()
    return t1 - t0, time.perf_counter() - t1


def bare_run(model: AxialTorsionalString):
    """One deterministic integrate + summarize: the reference of the overhead."""
    cfg = model.config
    response = integrate(model.reduced(), cfg.simulation, cfg.bitrock)
    summarize(model, response, cfg.integrity, tuple(cfg.simulation.window))
    return response


def bare_reference(model: AxialTorsionalString, runs: int) -> dict:
    """Mean wall and CPU time of a deterministic integrate + summarize (after one warm-up
    run)."""
    bare_run(model)  # warm-up: JIT compilation / cache load
    walls, integ = [], []
    c0 = time.process_time()
    for _ in range(runs):
        t0 = time.perf_counter()
        response = bare_run(model)
        walls.append(time.perf_counter() - t0)
        integ.append(response.wall_time_s)
    return {"mean_s": float(np.mean(walls)), "min_s": float(np.min(walls)),
            "cpu_s": (time.process_time() - c0) / runs,
            "integrate_s": float(np.mean(integ)), "n_steps": response.n_steps}


def store_creation(cfg: Config, store: Path, samples: int, nt: int) -> dict:
    """Wall time, traced peak memory and files of _create_store for a large ensemble."""
    import tracemalloc

    import xarray as xr

    from drillstring.stochastic.store import _create_store

    t = np.arange(nt) * cfg.simulation.output_interval
    det = xr.Dataset({q: ("time", np.zeros(nt)) for q in QUANTITIES}, coords={"time": t})
    tracemalloc.start()
    t0 = time.perf_counter()
    _create_store(store, cfg, Uncertainty(), 1, samples, det)
    wall = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return {"wall_s": wall, "peak": peak, "dense": 8 * len(QUANTITIES) * samples * nt,
            "files": sum(1 for p in store.rglob("*") if p.is_file())}


def _status_kib(field: str) -> int | None:
    """A ``VmHWM`` / ``VmRSS`` line of /proc/self/status, KiB (None off Linux)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def memory_child(args) -> None:
    """In a fresh process: run the 1-worker driver, print the memory figures as JSON.

    The high-water mark is the kernel's VmHWM of this process, reset to the current RSS
    (``/proc/self/clear_refs``) once the imports are done, so that it covers the
    run_montecarlo call alone.  ru_maxrss is printed too, but it is not used: on Linux a
    process started by fork/vfork + exec inherits its parent's high-water mark in ru_maxrss
    (signal->maxrss is set from the pre-exec mm), so for a child of this benchmark it reports
    the parent's peak.  Off Linux the fallback is ru_maxrss (with that caveat).
    """
    import psutil

    proc = psutil.Process()
    cfg = case(args.memory_t_end)
    unc = uncertainty(args)
    import_peak = _status_kib("VmHWM")
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # reset VmHWM to the current RSS
        reset = True
    except OSError:
        reset = False
    baseline = proc.memory_info().rss
    rss: list[int] = []
    t0 = time.perf_counter()
    counts = run_montecarlo(cfg, unc, args.child_samples, args.seed, Path(args.child_store),
                            workers=1, progress=lambda k, n, r: k and rss.append(
                                proc.memory_info().rss))   # k = 0: the start, no row yet
    wall = time.perf_counter() - t0
    hwm = _status_kib("VmHWM")
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    maxrss *= 1 if sys.platform == "darwin" else 1024  # bytes on macOS, KiB on Linux
    if hwm is not None:
        peak, source = hwm * 1024, "VmHWM" + (" (reset after imports)" if reset else "")
    else:
        peak, source = maxrss, "ru_maxrss"
    print(json.dumps({"samples": args.child_samples, "counts": counts, "wall_s": wall,
                      "peak": peak, "peak_source": source, "ru_maxrss": maxrss,
                      "import_peak": None if import_peak is None else import_peak * 1024,
                      "baseline": baseline, "rss_first": rss[0], "rss_last": rss[-1]}))


def memory_run(args, samples: int, store: Path) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child-samples", str(samples),
           "--child-store", str(store), "--memory-t-end", repr(args.memory_t_end),
           "--seed", str(args.seed), "--delta-bitrock", repr(args.delta_bitrock),
           "--delta-m", repr(args.delta_m), "--delta-c", repr(args.delta_c),
           "--delta-k", repr(args.delta_k)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"memory child ({samples} realisations) failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=100.0,
                    help="simulated time of the throughput/overhead runs, s (window "
                         "[0.6 t_end, t_end])")
    ap.add_argument("--samples-serial", type=int, default=200,
                    help="realisations of each 1-worker (in-process) run")
    ap.add_argument("--samples-parallel", type=int, default=400,
                    help="realisations of each Dask run")
    ap.add_argument("--workers", type=int, default=2, help="Dask worker processes")
    ap.add_argument("--repeats", type=int, default=5,
                    help="rounds of (paired 1-worker run at delta = 0, 1-worker run, Dask run, "
                         "bare reference): the best rates are reported, the medians of the "
                         "rounds' efficiency and overhead are the targets")
    ap.add_argument("--bare-runs", type=int, default=20,
                    help="deterministic integrate + summarize runs of the reference, per round")
    ap.add_argument("--memory-samples", type=int, nargs="+", default=[50, 500],
                    help="realisations of each peak-memory run (fresh process each)")
    ap.add_argument("--create-samples", type=int, default=10000,
                    help="ensemble size of the store-creation memory probe")
    ap.add_argument("--memory-t-end", type=float, default=100.0,
                    help="simulated time of the memory runs, s")
    ap.add_argument("--memory-tolerance", type=float, default=0.05,
                    help="flat memory: peak RSS of the largest run within this fraction of "
                         "the smallest's")
    ap.add_argument("--delta-bitrock", type=float, default=0.005)
    ap.add_argument("--delta-m", type=float, default=0.001)
    ap.add_argument("--delta-c", type=float, default=0.001)
    ap.add_argument("--delta-k", type=float, default=0.001)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workdir", type=Path, default=None,
                    help="where the Zarr stores go (default: a temporary folder, removed)")
    ap.add_argument("--child-samples", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--child-store", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_samples is not None:
        memory_child(args)
        return

    if args.workdir is None:
        with tempfile.TemporaryDirectory(prefix="bench-mc-") as tmp:
            run(args, Path(tmp))
    else:
        args.workdir.mkdir(parents=True, exist_ok=True)
        run(args, args.workdir)


def run(args, work: Path) -> None:
    cfg = case(args.t_end)
    unc = uncertainty(args)
    red = AxialTorsionalString(cfg).reduced()
    nt = round(args.t_end / cfg.simulation.output_interval) + 1
    print("Monte Carlo driver benchmark: axial-torsional case (Table 4.1), 100 RPM, "
          f"f_c = 100 kN, {red.size} reduced coordinates")
    print(f"simulated {args.t_end:g} s (dt = {cfg.simulation.time_step:g} s, {nt} stored "
          f"instants), window {cfg.simulation.window} s; uncertainty delta_bitrock = "
          f"{unc.bitrock:g}, delta_M = {unc.mass:g}, delta_C = {unc.damping:g}, "
          f"delta_K = {unc.stiffness:g}; seed {args.seed}")
    print(f"machine: {os.cpu_count()} CPUs, Python {platform.python_version()}, "
          f"{platform.machine()}; load average at start {_load()}")
    stamp = time.strftime("%H%M%S")

    # 1. throughput, 2. overhead: rounds of (paired 1 worker at delta = 0, 1 worker, N workers,
    # bare reference), fresh stores each; for rates the best round of each kind counts (other
    # load only ever slows a run down), for the efficiency and the paired overhead the median
    # of the rounds
    model = AxialTorsionalString(cfg)
    model.reduced()
    start_s, close_s = cluster_startup(args.workers)
    rounds = []
    for k in range(args.repeats):
        zero = timed_run(cfg, Uncertainty(), args.samples_serial, args.seed,
                         work / f"w1-zero-{stamp}-{k}.zarr", 1, paired=lambda: bare_run(model))
        serial = timed_run(cfg, unc, args.samples_serial, args.seed,
                           work / f"w1-{stamp}-{k}.zarr", 1)
        par = timed_run(cfg, unc, args.samples_parallel, args.seed,
                        work / f"w{args.workers}-{stamp}-{k}.zarr", args.workers)
        rounds.append((serial, par, bare_reference(model, args.bare_runs), zero))
    serial = max((r[0] for r in rounds), key=lambda r: r["rate"])
    par = max((r[1] for r in rounds), key=lambda r: r["rate"])
    bare = min((r[2] for r in rounds), key=lambda r: r["mean_s"])
    bare_cpu = min(r[2]["cpu_s"] for r in rounds)
    best_efficiency = par["rate"] / (args.workers * serial["rate"])
    efficiency = float(np.median([r[1]["rate"] / (args.workers * r[0]["rate"])
                                  for r in rounds]))
    # (b0) the layer alone: at delta = 0 a realisation integrates exactly the deterministic
    # model (G_b = I takes the deterministic law's path), so all the difference is sampling,
    # set-up, the summary, the writes and the loop.  Paired: each realisation is followed by a
    # bare run in the same thread, so both see the same machine; the median of the rounds.
    # CPU time counts the writer thread too, which the wall time hides on a second core.
    paired = [(r[3]["driver_wall_s"] / r[3]["bare_wall_s"] - 1.0,
               r[3]["driver_cpu_s"] / r[3]["bare_cpu_s"] - 1.0) for r in rounds]
    overhead = float(np.median([w for w, _ in paired]))
    overhead_cpu = float(np.median([c for _, c in paired]))
    # (b) the same at the benchmark's dispersions: also counts the random law's extra cost
    # (its cross term), a property of the model rather than of the layer
    overhead_random = 1.0 / (serial["rate"] * bare["mean_s"]) - 1.0
    # (c) against the integrate + summarize of the same random model, inside the driver
    layer = 1.0 / (serial["rate"] * serial["integrate_summarize_s"]) - 1.0

    # 3. memory ----------------------------------------------------------------------------
    mem = [memory_run(args, n, work / f"mem{n}-{stamp}.zarr") for n in args.memory_samples]

    # report -------------------------------------------------------------------------------
    print("\n1. Throughput (steady rate between the first and the last realisation written)")
    print(f"{'round':>5} {'workers':>7} {'N':>5} {'done':>5} {'fail':>4} {'call (s)':>8} "
          f"{'first (s)':>9} {'fixed (s)':>9} {'real./min':>9} {'incl. fixed':>11} "
          f"{'effic.':>7} {'CPU drv/wrk (s)':>16}")
    for k, (s1, sn, _, _) in enumerate(rounds):
        for r in (s1, sn):
            c = r["counts"]
            eff = f"{100 * sn['rate'] / (args.workers * s1['rate']):6.1f}%" if r is sn else ""
            print(f"{k + 1:>5} {r['workers']:>7} {r['samples']:>5} {c['done']:>5} "
                  f"{c['failed']:>4} {r['call_s']:>8.2f} {r['first_s']:>9.2f} "
                  f"{r['fixed_s']:>9.2f} {60 * r['rate']:>9.1f} "
                  f"{60 * r['samples'] / r['call_s']:>11.1f} {eff:>7} "
                  f"{r['driver_cpu']:>8.3f}/{r['worker_cpu']:.3f}")
    blank = f"{'':>5} {'':>5} {'':>4} {'':>8} {'':>9} {'':>9}"
    print(f"{'best':>5} {1:>7} {blank} {60 * serial['rate']:>9.1f}")
    print(f"{'best':>5} {args.workers:>7} {blank} {60 * par['rate']:>9.1f} {'':>11} "
          f"{100 * best_efficiency:6.1f}%")
    print(f"{'median of the rounds':>57} {'':>9} {'':>11} {100 * efficiency:6.1f}%")
    print("   efficiency = rate(N workers) / (N rate(1 worker)), per round and for the best "
          "rates; the target uses the rounds' median")
    print("   call = whole run_montecarlo call; first = call start to the first row written; "
          "fixed = call - N / rate")
    print("   (model build, deterministic reference run, store creation, cluster start/stop, "
          "pipeline fill/drain)")
    print("   CPU drv/wrk = CPU seconds per realisation, between the first and the last row, of "
          "the driver process")
    print("   (loop, Zarr writes, Dask scheduler and client threads) and of the worker "
          "processes together")
    print(f"   LocalCluster({args.workers} processes) + Client, timed on its own: start "
          f"{start_s:.2f} s, close {close_s:.2f} s")
    print(f"   best rounds: 1-worker fixed cost (no cluster) {serial['fixed_s']:.2f} s; "
          f"{args.workers}-worker fixed cost minus it {par['fixed_s'] - serial['fixed_s']:.2f} s")

    print("\n2. Driver overhead (1 worker, in-process) against a bare deterministic "
          "integrate + summarize")
    print(f"(b0) paired, at delta = 0: each of {args.samples_serial} realisations followed by "
          "a bare run in the same thread; per realisation, the steady part")
    print(f"     (flush interval {2 * FLUSH_INTERVAL:g} s: the pairing halves the rate, so "
          "batches hold as many rows as the unpaired runs')")
    print(f"{'round':>5} {'n':>5} {'driver wall':>12} {'bare wall':>10} {'ratio':>8} "
          f"{'driver CPU':>11} {'bare CPU':>9} {'ratio':>8}  (s; CPU: process, all threads, "
          "minus the bare runs' thread time)")
    for k, r in enumerate(r[3] for r in rounds):
        print(f"{k + 1:>5} {r['paired_n']:>5} {r['driver_wall_s']:>12.4f} "
              f"{r['bare_wall_s']:>10.4f} {100 * paired[k][0]:>+7.1f}% "
              f"{r['driver_cpu_s']:>11.4f} {r['bare_cpu_s']:>9.4f} {100 * paired[k][1]:>+7.1f}%"
              f"  {r['rows_per_flush']:.1f} rows per flush, writes {1e3 * r['write_s']:.2f} ms "
              "per row")
    print(f"{'median':>5} {'':>5} {'':>12} {'':>10} {100 * overhead:>+7.1f}% {'':>11} {'':>9} "
          f"{100 * overhead_cpu:>+7.1f}%")
    print(f"\n{'':58} {'s / realisation':>16} {'vs bare':>9}")
    b0 = bare["mean_s"]
    rows = [(f"bare run, mean of {args.bare_runs}, best of {args.repeats} rounds", b0),
            ("  of which integrate (Response.wall_time_s)", bare["integrate_s"]),
            ("  CPU time (best round)", bare_cpu),
            ("(b) driver at the dispersions above, 1 / steady rate", 1.0 / serial["rate"]),
            ("     CPU time of the process (all threads)", serial["driver_cpu"]),
            ("     realisation()", serial["realisation_s"]),
            ("       integrate + summarize of the random model",
             serial["integrate_summarize_s"]),
            ("       sampling [G_b], M_r, C_r, K_r + set-up",
             serial["realisation_s"] - serial["integrate_summarize_s"]),
            (f"     row writes, per row ({serial['rows_per_flush']:.1f} rows per flush, "
             "writer thread)", serial["write_s"])]
    for name, t in rows:
        print(f"{name:58} {t:>16.4f} {100 * t / b0:>8.1f}%")
    print(f"   (b0) the layer: {100 * overhead:+.1f} % wall, {100 * overhead_cpu:+.1f} % CPU "
          "(paired, median of the rounds; the target uses these: at delta = 0 the "
          "realisation is the deterministic run)")
    print(f"   (b) {100 * overhead_random:+.1f} % wall: also the random law's extra cost (a "
          "property of the random model, not of the layer)")
    print(f"   (c) {100 * layer:+.1f} % wall: against the integrate + summarize of the same "
          "random model, inside the driver")

    print(f"\n3. Peak memory, 1 worker, {args.memory_t_end:g} s simulated, a fresh process "
          f"per run; peak = {mem[0]['peak_source']}")
    print(f"{'N':>6} {'done':>6} {'wall (s)':>9} {'peak (MiB)':>11} {'at start':>9} "
          f"{'peak-start':>11} {'RSS 1st row':>12} {'RSS last row':>13} {'ru_maxrss':>10}")
    for m in mem:
        print(f"{m['samples']:>6} {m['counts']['done']:>6} {m['wall_s']:>9.1f} "
              f"{m['peak'] / MIB:>11.1f} {m['baseline'] / MIB:>9.1f} "
              f"{(m['peak'] - m['baseline']) / MIB:>11.1f} {m['rss_first'] / MIB:>12.1f} "
              f"{m['rss_last'] / MIB:>13.1f} {m['ru_maxrss'] / MIB:>10.1f}")
    print("   at start = RSS after the imports, when the peak is reset; RSS 1st/last row = "
          "RSS when the first/last row is written")
    print("   ru_maxrss (not used) inherits the parent's high-water mark through fork/exec "
          "on Linux")
    lo, hi = min(mem, key=lambda m: m["samples"]), max(mem, key=lambda m: m["samples"])
    growth = hi["peak"] - lo["peak"]
    extra = hi["samples"] - lo["samples"]
    nt_mem = round(args.memory_t_end / cfg.simulation.output_interval) + 1
    row_bytes = 8 * (len(QUANTITIES) * nt_mem + len(SUMMARY))
    print(f"   peak growth {lo['samples']} -> {hi['samples']}: {growth / MIB:+.1f} MiB "
          f"({100 * growth / lo['peak']:+.1f} %); for scale, the {extra} extra rows "
          f"of results hold {extra * row_bytes / MIB:.1f} MiB ({row_bytes / 1024:.1f} KiB each)")
    setup_growth = hi["rss_first"] - lo["rss_first"]
    dense = (hi["samples"] - lo["samples"]) * nt_mem * 8
    print(f"   RSS at the first row, {lo['samples']} -> {hi['samples']}: "
          f"{setup_growth / MIB:+.1f} MiB (set-up only, before any row is computed; one dense "
          f"samples x time float64 array of the extra rows is {dense / MIB:.1f} MiB)")
    loop_growth = hi["rss_last"] - hi["rss_first"]
    print(f"   RSS growth within the {hi['samples']}-realisation loop (first -> last row): "
          f"{loop_growth / MIB:+.1f} MiB")

    big = store_creation(cfg, work / f"create-{stamp}.zarr", args.create_samples, nt)
    print(f"   store creation alone for {args.create_samples} realisations x {nt} instants: "
          f"{big['wall_s']:.2f} s, Python-heap peak {big['peak'] / MIB:.1f} MiB (tracemalloc; "
          f"dense, the 4 series would take {big['dense'] / MIB:.0f} MiB), "
          f"{big['files']} files on disk")

    mem_ok = growth <= args.memory_tolerance * lo["peak"]
    print(f"\nload average at the end {_load()} (1, 5, 15 min; the benchmark itself keeps "
          f"about {args.workers} cores busy: more means other work shared the machine)")
    print("\nTargets")
    print(f"  parallel efficiency on {args.workers} workers >= {100 * TARGET_EFFICIENCY:.0f} % "
          "(median of the rounds): "
          f"{100 * efficiency:6.1f} %   {verdict(efficiency >= TARGET_EFFICIENCY)}")
    worst = max(overhead, overhead_cpu)
    print(f"  driver overhead < {100 * TARGET_OVERHEAD:.0f} % (b0 paired, worse of wall and CPU): "
          f"{100 * worst:6.1f} %   {verdict(worst < TARGET_OVERHEAD)}")
    print(f"    (c) against the same random model:    {100 * layer:6.1f} %   "
          f"{verdict(layer < TARGET_OVERHEAD)}")
    print(f"  flat memory (peak {hi['samples']} within {100 * args.memory_tolerance:.0f} % "
          f"of peak {lo['samples']}): {100 * growth / lo['peak']:+6.1f} %   "
          f"{verdict(mem_ok)}")


if __name__ == "__main__":
    main()
