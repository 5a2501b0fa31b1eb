"""Benchmark: long-run stability of a Monte Carlo store (issue 18, item 5).

Run:  python bench/long_run.py [--samples 10000] [--t-end 20] [--workers 1] [--kill-at 0.5]
                               [--no-corrupt] [--out DIR]

An axial-torsional ensemble (Table 4.1 case, dispersions 0.05 / 0.01 / 0.01 / 0.01, window
[t_end/2, t_end]) computed by ``drillstring montecarlo`` in a subprocess (niced), watched once
a second from this process:

- memory: the resident set of the command and its children (psutil), against the rows
  written; "flat" is the slope of a least-squares line through (rows, RSS) after the first
  10 % of each run's rows, in MiB per 1000 rows;
- the lock: the store's lock file names the running command's PID at every look once it
  appeared, and its heartbeat is never older than twice the heartbeat interval;
- faults: at ``--kill-at`` of the rows the command is SIGKILLed (its lock is left behind,
  stale) and, unless ``--no-corrupt``, one series chunk of the rows already written is
  overwritten with random bytes; the rerun must take over the lock, say it recomputes the
  damaged realisations, and complete the store;
- at the end: ``verify`` clean, no realisation pending (lost), and a few realisations (from
  the damaged chunk and random ones) recomputed here bit-identical to the stored rows.

Rows/s is the steady rate of each run (rows written between its first and last look over that
time).  Results: printed, and written to ``bench/results/long_run.json``.  It is a benchmark,
not a test: the full 10^4 realisations take about ten minutes to an hour on one core.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

DISPERSIONS = {"bitrock": 0.05, "mass": 0.01, "damping": 0.01, "stiffness": 0.01}


def command(store: Path, args) -> list[str]:
    cmd = [sys.executable, "-m", "drillstring", "montecarlo", "--samples", str(args.samples),
           "--seed", "11", "--workers", str(args.workers), "--quiet", "--out", str(store),
           "--set", f"simulation.t_end={args.t_end}",
           "--set", f"simulation.window=[{args.t_end / 2}, {args.t_end}]"]
    for k, v in DISPERSIONS.items():
        cmd += [f"--delta-{k}", str(v)]
    return cmd


def done_rows(store: Path) -> int:
    import zarr

    try:
        return int((zarr.open_group(str(store), mode="r")["status"][:] > 0).sum())
    except Exception:   # not created yet
        return -1


def watch(store: Path, args, stop_at: int | None) -> dict:
    """Run the command until it ends (or, with ``stop_at``, SIGKILL it at that many rows),
    looking once a second."""
    import psutil

    from drillstring.stochastic.lock import HEARTBEAT_S, store_lock_path

    lock = store_lock_path(store)
    proc = subprocess.Popen(command(store, args), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: os.nice(args.nice))
    ps = psutil.Process(proc.pid)
    looks, lock_seen, lock_bad, beat_max, killed = [], 0, [], 0.0, False
    while proc.poll() is None:
        time.sleep(1.0)
        try:
            rss = ps.memory_info().rss + sum(c.memory_info().rss
                                             for c in ps.children(recursive=True))
        except psutil.Error:
            break
        rows = done_rows(store)
        try:
            holder = json.loads(lock.read_text())
        except (OSError, ValueError):
            holder = None
        if proc.poll() is not None:
            break
        # from the first look at which the lock is ours until every row is written, it must
        # stay ours (before: the start-up, or a stale lock not yet taken over; after: the
        # lock released at the end)
        ours = holder is not None and holder.get("pid") == proc.pid
        if ours:
            lock_seen += 1
            beat_max = max(beat_max, time.time() - holder["heartbeat"])
        elif lock_seen and 0 <= rows < args.samples:
            lock_bad.append(None if holder is None else holder.get("pid"))
        if rss > 0:
            looks.append((time.time(), rows, rss / 2**20))
        if stop_at is not None and rows >= stop_at:
            proc.send_signal(signal.SIGKILL)
            killed = True
            break
    out, err = proc.communicate()
    return {"returncode": proc.returncode, "killed": killed, "stdout": out, "stderr": err,
            "looks": looks, "lock_looks": lock_seen, "lock_violations": lock_bad,
            "heartbeat_max_age_s": round(beat_max, 1), "heartbeat_limit_s": 2 * HEARTBEAT_S,
            "lock_left": lock.exists()}


def steady(looks: list) -> dict:
    pts = [(t, r, m) for t, r, m in looks if r >= 0]
    if len(pts) < 3:
        return {}
    t, r, m = (np.array(x, dtype=float) for x in zip(*pts, strict=True))
    moving = np.flatnonzero(r > r[0])   # from the first rows written (after the start-up)
    a = max(int(moving[0]) - 1, 0) if moving.size else 0
    rate = (r[-1] - r[a]) / (t[-1] - t[a]) if t[-1] > t[a] else float("nan")
    keep = r >= r[0] + 0.1 * (r[-1] - r[0])
    slope = np.polyfit(r[keep], m[keep], 1)[0] * 1000 if keep.sum() >= 3 else float("nan")
    at = {f"rss_mib_at_{q}pct": round(float(np.interp(r[0] + q / 100 * (r[-1] - r[0]), r, m)),
                                      1) for q in (10, 50, 100)}
    return {"rows_per_s": round(float(rate), 2), **at, "rss_mib_max": round(float(m.max()), 1),
            "rss_slope_mib_per_1000_rows": round(float(slope), 3), "looks": len(pts)}


def corrupt_a_chunk(store: Path, below: int) -> list[int]:
    """Overwrite one bit-speed chunk holding only rows already written; its rows."""
    import zarr

    arr = zarr.open_group(str(store), mode="r")["bit_speed"]
    size = arr.chunks[0]
    c = max(0, below // size // 2)
    (store / "bit_speed" / "c" / str(c) / "0").write_bytes(np.random.default_rng(0).bytes(64))
    return list(range(c * size, min((c + 1) * size, arr.shape[0])))


def spot_check(store: Path, indices: list[int]) -> int:
    """Realisations recomputed here that differ from the stored rows (0 expected)."""
    from drillstring.config import Config
    from drillstring.stochastic.adapters import make_adapter
    from drillstring.stochastic.store import open_store
    from drillstring.stochastic.uncertainty import Uncertainty, realisation

    ds = open_store(store)
    adapter = make_adapter("axial-torsional", Config.from_toml(ds.attrs["config"]))
    unc = Uncertainty(**json.loads(ds.attrs["uncertainty"]))
    bad = 0
    for i in indices:
        res = realisation(adapter, unc, int(ds.attrs["seed"]), i)
        for q, v in res.get("series", {}).items():
            if q in ds and not np.array_equal(ds[q].values[i][:len(v)], v[:ds.sizes["time"]]):
                bad += 1
                break
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--kill-at", type=float, default=0.5,
                    help="SIGKILL the run at this fraction of the rows (0: never)")
    ap.add_argument("--no-corrupt", action="store_true")
    ap.add_argument("--nice", type=int, default=10)
    ap.add_argument("--out", type=Path, default=None, help="folder of the store (temporary)")
    ap.add_argument("--results", type=Path,
                    default=Path(__file__).parent / "results" / "long_run.json")
    args = ap.parse_args()
    os.nice(args.nice)
    from drillstring.stochastic.integrity import scan_store

    folder = Path(tempfile.mkdtemp(prefix="long_run_")) if args.out is None else args.out
    store = folder / "long.zarr"
    start = time.time()
    runs, damaged = [], []
    stop = int(args.kill_at * args.samples) if args.kill_at > 0 else None
    runs.append(watch(store, args, stop))
    killed_rows = done_rows(store) if runs[-1]["killed"] else None
    if runs[-1]["killed"] and not args.no_corrupt:
        damaged = corrupt_a_chunk(store, done_rows(store))
    if runs[-1]["killed"]:
        runs.append(watch(store, args, None))
    final = runs[-1]
    t0 = time.perf_counter()
    scan = scan_store(store)
    verify_s = time.perf_counter() - t0
    size = sum(f.stat().st_size for f in store.rglob("*") if f.is_file())
    import zarr

    status = zarr.open_group(str(store), mode="r")["status"][:]
    rng = np.random.default_rng(1)
    check = sorted({*damaged[:3], *rng.choice(args.samples, 5, replace=False).tolist()})
    report = {
        "samples": args.samples, "t_end_s": args.t_end, "workers": args.workers,
        "wall_time_s": round(time.time() - start, 1),
        "faults": {"sigkill_at_rows": killed_rows,
                   "corrupted_realisations": [damaged[0], damaged[-1]] if damaged else None},
        "runs": [{"returncode": r["returncode"], "killed": r["killed"],
                  "lock_looks": r["lock_looks"], "lock_violations": len(r["lock_violations"]),
                  "heartbeat_max_age_s": r["heartbeat_max_age_s"],
                  "heartbeat_limit_s": r["heartbeat_limit_s"], "lock_left": r["lock_left"],
                  "stderr": r["stderr"].strip().splitlines(), **steady(r["looks"])}
                 for r in runs],
        "final": {"returncode": final["returncode"],
                  "counts": json.loads(final["stdout"]) if final["returncode"] == 0 else None,
                  "pending_rows_lost": int((status == 0).sum()),
                  "verify_clean": scan.clean, "chunks_read": scan.chunks_read,
                  "verify_s": round(verify_s, 2), "store_mib": round(size / 2**20, 1),
                  "spot_checked": check, "spot_check_mismatches": spot_check(store, check)},
    }
    print(json.dumps(report, indent=2))
    args.results.parent.mkdir(parents=True, exist_ok=True)
    args.results.write_text(json.dumps(report, indent=2) + "\n")
    if args.out is None:
        shutil.rmtree(folder, ignore_errors=True)
    ok = (final["returncode"] == 0 and scan.clean and not (status == 0).any()
          and all(not r["lock_violations"] for r in runs)
          and report["final"]["spot_check_mismatches"] == 0)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
