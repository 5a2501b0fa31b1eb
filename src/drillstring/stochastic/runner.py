"""Monte Carlo simulation of the stochastic models (Sections 4.1-4.4, 4-48): the
axial-torsional model and the full 3D model (``model="full"``), through the adapters of
:mod:`drillstring.stochastic.adapters` (each runs its model's own solver on the random germ and
matrices, and says what to store).

A realisation (:mod:`drillstring.stochastic.uncertainty`) is a pure function of (model,
uncertainty, seed, index).  The deterministic model (matrices, modes) is built once
by the driver (with one BLAS thread, see :mod:`drillstring.dynamics.axial_torsional`) and shipped to
the workers, so every realisation sees bit-identical matrices.  Realisations run on Dask (a
local cluster of processes by default, or an existing scheduler) and stream into a Zarr store
as they finish: rows are written in small batches (those finished within ``flush_interval``,
2 s by default), then their status flags, so an interrupted run loses at most the last
interval's rows and a rerun of the same command computes only the missing ones.  A failed
realisation is recorded with its reason.

A store has one writer at a time: :func:`run_montecarlo` holds its lock
(:mod:`drillstring.stochastic.lock`, ``STORE.lock`` beside it) from before it looks at the
store until the last row is written, creates a new store by one atomic rename, and on a
resume first reads every chunk (:mod:`drillstring.stochastic.integrity`): damaged
realisations are recomputed, after a warning that says which.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable
from contextlib import contextmanager, suppress
from pathlib import Path

import numpy as np
import xarray as xr

from drillstring.config import Config, ConfigError
from drillstring.stochastic.adapters import MODELS, make_adapter, spec_of
from drillstring.stochastic.lock import Lock, StoreWarning, store_lock_path
from drillstring.stochastic.store import (
    DONE,
    FAILED,
    PENDING,
    _create_store,
    _identity,
    _remove_partial_files,
    format_version,
    is_store,
    open_store,
)
from drillstring.stochastic.uncertainty import Uncertainty, realisation
from drillstring.stochastic.writer import _RowWriter, _write

__all__ = ["FLUSH_INTERVAL", "dask_client", "run_montecarlo"]

#: Default of ``flush_interval`` (s): how long finished rows may wait to be written together.
#: A batch costs about the same whatever its size (Zarr's cost is per chunk file), so when rows
#: arrive slowly the writer's share of a core is about that cost over this interval: 2 s keeps
#: it near 1 % for 100 s axial-torsional realisations on one worker (bench/montecarlo.py).
FLUSH_INTERVAL = 2.0
#: A batch is written once its rows hold this many bytes, whatever the flush interval (many
#: fast workers would otherwise gather a large batch in memory).
MAX_BATCH_BYTES = 64 * 2**20
WRITES_AT_ONCE = 2   # chunk writes in flight together (memory: each holds copies of its chunk)
#: Seconds of computing a Dask task aims at: short realisations are grouped so that the
#: scheduler's, the client's and the worker's per-task costs (a few ms each) stay small.
TASK_SECONDS = 1.0


def run_montecarlo(cfg: Config, unc: Uncertainty, samples: int, seed: int, store: str | Path,
                   workers: int | None = None, scheduler: str | None = None,
                   progress: Callable[[int, int, float], None] | None = None,
                   client=None, model: str = "axial-torsional",
                   flush_interval: float = FLUSH_INTERVAL,
                   deterministic: xr.Dataset | None = None) -> dict:
    """Compute the missing realisations of ``store`` (created if absent).

    model : 'axial-torsional' (default) or 'full' (the 3D model of Section 3.7 built on
        ``cfg``: the same germ and random matrices drawn in the same order, its own layout,
        see :mod:`drillstring.stochastic.adapters`).
    workers : local processes (default: one per core); 1 runs in this process.
    scheduler : address of an existing Dask scheduler (tcp://host:port) instead.
    client : an open :func:`dask_client` to reuse (e.g. across the points of an optimisation);
        overrides ``workers`` and ``scheduler``.
    progress : called as ``progress(done, samples, rate)`` when the computing starts and
        after each batch reaches the disk (rate: realisations per second of this call).
    flush_interval : seconds (>= 0).  A finished row is written at most this long after it
        arrives, together with the rows that arrive meanwhile (0: each row as soon as the
        writer is free).  Zarr's cost is per chunk file, so batching makes short realisations
        much cheaper to store; a kill loses at most the rows of the last interval (a rerun
        recomputes them, with the same numbers).
    deterministic : the deterministic response of ``cfg`` and ``model`` (``Response.dataset``
        of the adapter's ``simulate()``), if already computed: stores of the same
        configuration that differ only in their dispersions (an identification's candidates)
        share it instead of each recomputing it (21 s for the full model).
    Returns counts: requested, done, failed, computed now.
    """
    if samples < 1:
        raise ConfigError(f"samples = {samples} is below 1 (at least one realisation)",
                          parameter="samples")
    if not (np.isfinite(flush_interval) and flush_interval >= 0.0):
        raise ConfigError(f"flush_interval = {flush_interval} is not a finite number >= 0 s",
                          parameter="flush_interval")
    path = Path(store)
    if model not in MODELS:
        raise ConfigError(f"model = {model!r} is not a model (expected one of "
                          f"{', '.join(MODELS)})", parameter="model")
    # one writer per store: held from before the store is looked at until its last row
    with Lock(store_lock_path(path), f"store {path}") as lock:
        return _fill(cfg, unc, samples, seed, path, lock, workers, scheduler, progress,
                     client, model, flush_interval, deterministic)


def _fill(cfg, unc, samples, seed, path: Path, lock: Lock, workers, scheduler, progress,
          client, model, flush_interval, deterministic) -> dict:
    """:func:`run_montecarlo` once the store's lock is held."""
    from drillstring.stochastic.integrity import open_group, repair, scan_store

    exists = is_store(path)
    if exists:   # refuse another model's or another ensemble's store before building this one
        group = open_group(path)[0]
        attrs = dict(group.attrs)
        version = format_version(attrs, path)
        got = spec_of(group).name
        if got != model:
            raise ConfigError(f"store {path} holds the {got} model, not {model}; refusing to "
                              "mix realisations (use a new store, or the same model)")
        for key, value in _identity(cfg, unc, seed, samples).items():
            if attrs.get(key) != value:
                raise ConfigError(f"store {path} was created with another {key}; refusing to "
                                  "mix realisations (use a new store, or the same settings)")
    elif path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise ConfigError(f"{path} exists and is not a Monte Carlo store; refusing to "
                          "overwrite it (use a new store)")
    adapter = make_adapter(model, cfg)
    unc.check(adapter.n_modes)

    def det():
        return adapter.simulate().dataset if deterministic is None else deterministic

    if exists:
        _remove_partial_files(path)
        if version < 2:
            warnings.warn(f"store {path} is of format {version}, written without chunk "
                          "checksums: a damaged chunk is found only where it cannot be "
                          "decoded", StoreWarning, stacklevel=3)
        scan = scan_store(path)
        if not scan.clean:
            what = ["they are recomputed with their own seeds (the same numbers)"] \
                if scan.damaged_samples.size else []
            what += [f"{', '.join(scan.damaged_arrays)} rewritten from the deterministic "
                     "response"] if scan.damaged_arrays else []
            warnings.warn(f"{scan.summary()}: {'; '.join(what)}", StoreWarning, stacklevel=3)
            repair(path, scan, det)
    else:
        _create_atomically(path, cfg, unc, seed, samples, det(), adapter.spec)
    ds = open_store(path)
    nt = ds.sizes["time"]
    status = ds["status"].values
    missing = [int(i) for i in np.flatnonzero(status == PENDING)]
    done_before = int((status != PENDING).sum())
    if missing:
        args = (path, adapter, unc, seed, missing, nt)
        kw = {"progress": progress, "done_before": done_before, "samples": samples,
              "flush_interval": flush_interval, "lock": lock}
        if client is None:
            with dask_client(workers, scheduler) as own:
                _compute(*args, own, **kw)
        else:
            _compute(*args, client, **kw)
    status = open_store(path)["status"].values
    return {"requested": samples, "done": int((status == DONE).sum()),
            "failed": int((status == FAILED).sum()), "computed_now": len(missing)}


def _create_atomically(path: Path, cfg, unc, seed, samples, deterministic, spec) -> None:
    """Create the store under a private name beside it, then rename it into place (one
    atomic step: no run ever sees a half-created store; a kill leaves only the private
    folder, removed by the next run)."""
    import secrets
    import shutil

    for old in path.parent.glob(f".{path.name}.creating-*"):   # left by a killed creation
        shutil.rmtree(old, ignore_errors=True)
    tmp = path.with_name(f".{path.name}.creating-{secrets.token_hex(4)}")
    try:
        _create_store(tmp, cfg, unc, seed, samples, deterministic, spec)
        os.replace(tmp, path)   # onto nothing, or an empty folder
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _nbytes(res: dict) -> int:
    return sum(np.asarray(v).nbytes for v in res.get("series", {}).values())


def _compute(path, model, unc, seed, missing, nt, client, *, progress, done_before, samples,
             flush_interval, lock):
    """Stream the realisations into the store.  A writer thread takes the rows as they
    arrive and writes them in batches: it waits ``flush_interval`` after the first row of a
    batch, collecting the rows that arrive meanwhile, then writes them all (the integration
    kernels release the GIL, so computing goes on meanwhile).  The progress callback follows
    the rows on disk.  A SIGKILL loses at most the rows not yet written, which a rerun
    recomputes."""
    import queue
    import threading

    writer = _RowWriter(path, nt, model.spec)
    rows: queue.Queue = queue.Queue(maxsize=64)   # bounded: memory stays flat
    end = object()
    failure: list[BaseException] = []
    start = time.perf_counter()

    def write_batches():
        done, finished = 0, False
        while not finished:
            first = rows.get()
            if first is end:
                return
            batch, deadline = [first], time.perf_counter() + flush_interval
            size = _nbytes(first)
            while size < MAX_BATCH_BYTES:
                try:
                    item = rows.get(timeout=max(deadline - time.perf_counter(), 0.0))
                except queue.Empty:
                    break
                if item is end:
                    finished = True
                    break
                batch.append(item)
                size += _nbytes(item)
            try:
                lock.check()   # never write a store another run has taken over
                _write(writer, batch)
            except BaseException as err:   # re-raised by the main thread
                failure.append(err)
                return
            done += len(batch)
            if progress:
                progress(done_before + done, samples, done / (time.perf_counter() - start))

    if progress:   # a progress bar starts with the computing, not with the first batch
        progress(done_before, samples, 0.0)
    thread = threading.Thread(target=write_batches, name="zarr-rows", daemon=True)
    thread.start()
    try:
        for res in _results(model, unc, seed, missing, client):
            while not failure:
                try:
                    rows.put(res, timeout=0.5)
                    break
                except queue.Full:
                    continue
            if failure:
                break
    finally:
        if not failure:
            rows.put(end)
        thread.join()
    if failure:
        raise failure[0]


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A Dask client: on ``scheduler`` if given, else on a local cluster of ``workers``
    processes (default one per core, one thread each); None (in-process) for workers = 1."""
    if scheduler is None and workers == 1:
        yield None
        return
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="5s")
        except (OSError, TimeoutError) as err:
            raise ConfigError(f"scheduler = {scheduler!r} cannot be reached: {err}",
                              parameter="scheduler") from None
        cluster = None
    else:
        import dask

        # Dask's statistical profiler samples every worker's threads every 10 ms: ~5 % of a
        # core for a profile nobody reads here (workers inherit the setting from this process)
        with dask.config.set({"distributed.worker.profile.enabled": False}):
            # no dashboard; the scheduler's small HTTP server (health routes) on a free port
            # rather than 8787, so that runs side by side do not collide
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                   threads_per_worker=1, processes=True,
                                   dashboard_address=None,
                                   scheduler_kwargs={"dashboard_address": ":0"})
        client = Client(cluster)
    try:
        yield client
    finally:
        if cluster is not None:
            # our own workers may still send a heartbeat while the scheduler closes, and log
            # it as an error with a traceback: nothing is wrong, so keep it off the terminal
            with suppress(Exception):
                client.run(_quiet_worker_logs)
        client.close()
        if cluster is not None:
            cluster.close()


def _quiet_worker_logs() -> None:
    import logging

    for name in ("distributed.worker", "distributed.nanny", "distributed.core"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _realisations(model, unc: Uncertainty, seed: int, indices: list[int]) -> list[dict]:
    """Several realisations in one Dask task (see :func:`_results`)."""
    return [realisation(model, unc, seed, i) for i in indices]


def _results(model, unc: Uncertainty, seed: int, indices: list[int], client):
    """Realisations as they complete: in this process (client None), or on Dask.

    On Dask, about two tasks per worker are kept in flight (so a worker never waits for the
    next and the scheduler never holds the whole ensemble).  The first tasks hold one
    realisation each; later ones group consecutive indices so that a task lasts about
    TASK_SECONDS (from the realisations' measured wall times), but never more than an even
    share of what is left, so the end of the run stays balanced.  Grouping changes no number:
    each realisation draws from its own index's generator."""
    if client is None:
        for i in indices:
            yield realisation(model, unc, seed, i)
        return
    from collections import deque
    from concurrent.futures import CancelledError

    from dask.distributed import KilledWorker, as_completed

    todo = deque(indices)
    shared = client.scatter(model, broadcast=True)
    chunk_of: dict = {}
    resubmitted: dict[int, int] = {}
    queue = as_completed()
    size, seconds, checked, n_workers = 1, None, 0.0, 1

    def submit(chunk: list[int]) -> None:
        fut = client.submit(_realisations, shared, unc, seed, chunk, pure=False, retries=2)
        chunk_of[fut] = chunk
        queue.add(fut)

    def refill() -> None:
        nonlocal checked, n_workers
        if time.monotonic() - checked > 2.0:   # the cluster may grow or shrink
            n_workers = max(1, sum(client.nthreads().values()))
            checked = time.monotonic()
        while todo and len(chunk_of) < 2 * n_workers:
            share = max(1, len(todo) // (2 * n_workers))
            submit([todo.popleft() for _ in range(min(size, share, len(todo)))])

    refill()
    for fut in queue:
        chunk = chunk_of.pop(fut)
        try:
            results = fut.result()
        except (CancelledError, KilledWorker, OSError):
            # A worker died and took a task (or the scattered model) with it: Dask's own
            # retries do not cover a cancelled future.  Resubmit these indices (same seeds, so
            # the same numbers), a few times at most.
            key = chunk[0]
            resubmitted[key] = resubmitted.get(key, 0) + 1
            if resubmitted[key] > 3:
                raise
            shared = client.scatter(model, broadcast=True)
            submit(chunk)
            continue
        fut.release()
        times = [r["wall_time_s"] for r in results if "wall_time_s" in r]
        if times:
            t = float(np.median(times))
            seconds = t if seconds is None else 0.5 * (seconds + t)
            size = max(1, int(TASK_SECONDS / max(seconds, 1e-6)))
        yield from results
        refill()
