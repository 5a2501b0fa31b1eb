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

A study's stores (:func:`run_stores`) share one pool: their realisations form one stream of
tasks (:mod:`drillstring.stochastic.dispatch`), each store with its own lock and writer.

A store has one writer at a time: :func:`run_montecarlo` holds its lock
(:mod:`drillstring.stochastic.lock`, ``STORE.lock`` beside it) from before it looks at the
store until the last row is written, creates a new store by one atomic rename, and on a
resume first reads every chunk (:mod:`drillstring.stochastic.integrity`): damaged
realisations are recomputed, after a warning that says which.
"""

from __future__ import annotations

import itertools
import os
import warnings
from collections.abc import Callable
from contextlib import ExitStack, contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from drillstring.config import Config, ConfigError
from drillstring.stochastic import dispatch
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
from drillstring.stochastic.writer import _Rows

__all__ = ["FLUSH_INTERVAL", "StoreJob", "dask_client", "run_montecarlo", "run_stores"]

#: Default of ``flush_interval`` (s): how long finished rows may wait to be written together.
#: A batch costs about the same whatever its size (Zarr's cost is per chunk file), so when rows
#: arrive slowly the writer's share of a core is about that cost over this interval: 2 s keeps
#: it near 1 % for 100 s axial-torsional realisations on one worker (bench/montecarlo.py).
FLUSH_INTERVAL = 2.0


@dataclass
class StoreJob:
    """One Monte Carlo store of a study (:func:`run_stores`): what :func:`run_montecarlo`
    takes, for one store.  ``progress`` is called as ``progress(done, samples, rate)``
    (this store's rows); ``warnings`` (the implausible inputs run anyway and the resolution
    warnings of the checks before the study, :mod:`drillstring.api.preflight`) are recorded
    in the store's ``warnings`` attribute (a JSON list, added to those of earlier runs)."""

    cfg: Config
    unc: Uncertainty
    samples: int
    seed: int
    path: Path
    model: str = "axial-torsional"
    deterministic: xr.Dataset | None = None
    progress: Callable[[int, int, float], None] | None = None
    warnings: tuple[str, ...] = ()


def run_montecarlo(cfg: Config, unc: Uncertainty, samples: int, seed: int, store: str | Path,
                   workers: int | None = None, scheduler: str | None = None,
                   progress: Callable[[int, int, float], None] | None = None,
                   client=None, model: str = "axial-torsional",
                   flush_interval: float = FLUSH_INTERVAL,
                   deterministic: xr.Dataset | None = None,
                   warnings: tuple[str, ...] = ()) -> dict:
    """Compute the missing realisations of ``store`` (created if absent): the one-store case
    of :func:`run_stores`.

    model : 'axial-torsional' (default) or 'full' (the 3D model of Section 3.7 built on
        ``cfg``: the same germ and random matrices drawn in the same order, its own layout,
        see :mod:`drillstring.stochastic.adapters`).
    workers : local processes (default: one per core); 1 runs in this process.
    scheduler : address of an existing Dask scheduler (tcp://host:port) instead.
    client : an open :func:`dask_client` to reuse; overrides ``workers`` and ``scheduler``.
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
    warnings : recorded in the store (:class:`StoreJob`).
    Returns counts: requested, done, failed, computed now.
    """
    job = StoreJob(cfg, unc, samples, seed, Path(store), model, deterministic, progress,
                   tuple(warnings))
    return run_stores([job], workers, scheduler, client, flush_interval)[0]


def run_stores(jobs: list[StoreJob], workers: int | None = None, scheduler: str | None = None,
               client=None, flush_interval: float = FLUSH_INTERVAL,
               finished: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Compute the missing realisations of several stores (a study) on one Dask pool.

    The stores are opened in order, each as the pool is about to need its realisations: its
    lock taken, the store checked, created or repaired as by :func:`run_montecarlo`; their
    realisations then form one stream of tasks (:func:`drillstring.stochastic.dispatch.results`),
    so the next store's realisations start while the current one's last still run and no
    worker waits for a store's tail.  Each store has its own writer thread and is closed (its
    last rows written, its lock released) as soon as its last realisation is in, and
    ``finished(k, counts)`` called.  The stores are the same, bit for bit, as the same
    :func:`run_montecarlo` calls one after another.  A pool (``client``, else one started
    from ``workers`` / ``scheduler``) is started only if a realisation is missing.
    Returns each job's counts, in order."""
    if not (np.isfinite(flush_interval) and flush_interval >= 0.0):
        raise ConfigError(f"flush_interval = {flush_interval} is not a finite number >= 0 s",
                          parameter="flush_interval")
    for job in jobs:
        if job.samples < 1:
            raise ConfigError(f"samples = {job.samples} is below 1 (at least one realisation)",
                              parameter="samples")
        if job.model not in MODELS:
            raise ConfigError(f"model = {job.model!r} is not a model (expected one of "
                              f"{', '.join(MODELS)})", parameter="model")
    paths = [Path(job.path).resolve() for job in jobs]
    if len(set(paths)) < len(paths):
        raise ConfigError("a store appears twice in one study (each store has one writer)")
    out: list[dict | None] = [None] * len(jobs)
    open_: dict[int, _OpenStore] = {}

    def close(k: int) -> None:
        st = open_.pop(k)
        try:
            if st.rows is not None:
                st.rows.close()
                status = st.rows.writer.status()   # its open arrays, not a new Dataset
            else:
                status = open_store(st.path)["status"].values
        finally:
            st.lock.release()
        out[k] = {"requested": st.samples, "done": int((status == DONE).sum()),
                  "failed": int((status == FAILED).sum()), "computed_now": st.missing}
        if finished:
            finished(k, out[k])

    def groups():
        """Open each store in turn: the pending ones become the pool's next work."""
        for k, job in enumerate(jobs):
            lock = Lock(store_lock_path(job.path), f"store {job.path}").acquire()
            open_[k] = st = _OpenStore(Path(job.path), job.samples, lock)
            adapter, nt, missing, done_before = _prepare(job, lock)
            st.missing, st.left = len(missing), len(missing)
            if not missing:
                close(k)
                continue
            st.rows = _Rows(st.path, nt, adapter.spec, lock, job.progress, done_before,
                            job.samples, flush_interval)
            yield k, adapter, job.unc, job.seed, missing

    try:
        stream = groups()
        first = next(stream, None)   # no pool is started for complete stores
        if first is not None:
            with ExitStack() as stack:
                pool = client if client is not None else \
                    stack.enter_context(dask_client(workers, scheduler))
                for k, res in _results(itertools.chain([first], stream), pool):
                    st = open_[k]
                    st.rows.put(res)
                    st.left -= 1
                    if st.left == 0:
                        close(k)
    finally:   # an error: end every open store's writer (its written rows stay) and lock
        for st in open_.values():
            with suppress(BaseException):
                if st.rows is not None:
                    st.rows.close()
            st.lock.release()
    return out


@dataclass
class _OpenStore:
    path: Path
    samples: int
    lock: Lock
    rows: _Rows | None = None
    missing: int = 0
    left: int = 0


def _results(groups, client):
    """(store, realisation) as they complete: in this process (client None), or on Dask."""
    if client is None:
        for key, model, unc, seed, indices in groups:
            for i in indices:
                yield key, realisation(model, unc, seed, i)
        return
    yield from dispatch.results(groups, client)


def _prepare(job: StoreJob, lock: Lock):
    """Check, create or repair the store of ``job`` once its lock is held: its adapter, time
    samples, pending indices and count of rows already there."""
    from drillstring.stochastic.integrity import open_group, repair, scan_store

    cfg, unc, samples, seed, path, model = (job.cfg, job.unc, job.samples, job.seed,
                                            Path(job.path), job.model)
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
        return adapter.simulate().dataset if job.deterministic is None else job.deterministic

    if exists:
        _remove_partial_files(path)
        if version < 2:
            warnings.warn(f"store {path} is of format {version}, written without chunk "
                          "checksums: a damaged chunk is found only where it cannot be "
                          "decoded", StoreWarning, stacklevel=5)
        scan = scan_store(path)
        if not scan.clean:
            what = ["they are recomputed with their own seeds (the same numbers)"] \
                if scan.damaged_samples.size else []
            what += [f"{', '.join(scan.damaged_arrays)} rewritten from the deterministic "
                     "response"] if scan.damaged_arrays else []
            warnings.warn(f"{scan.summary()}: {'; '.join(what)}", StoreWarning, stacklevel=5)
            repair(path, scan, det)
    else:
        _create_atomically(path, cfg, unc, seed, samples, det(), adapter.spec)
    if job.warnings:
        _record_warnings(path, job.warnings)
    # the flags and the time axis straight from Zarr (the store was just created, or
    # scanned and repaired above): opening it as a Dataset costs more than the rest here
    arrays = open_group(path)[1]
    status = arrays["status"][:]
    missing = [int(i) for i in np.flatnonzero(status == PENDING)]
    return adapter, arrays["time"].shape[0], missing, int((status != PENDING).sum())


def _record_warnings(path: Path, messages: tuple[str, ...]) -> None:
    """Add ``messages`` to the store's ``warnings`` attribute (each once, in order)."""
    import json

    import zarr

    attrs = zarr.open_group(str(path), mode="r+").attrs
    old = json.loads(attrs.get("warnings", "[]"))
    merged = list(dict.fromkeys([*old, *messages]))
    if merged != old:
        attrs["warnings"] = json.dumps(merged)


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
        # core for a profile nobody reads here (workers inherit the settings from this
        # process).  Its system monitors (psutil: CPU, memory, disk, GIL) poll every 0.5 s in
        # the scheduler, each nanny and each worker, and the nannies' memory monitors every
        # 0.1 s, most of them in this process, which also writes the rows: a quarter of its
        # event loop's time in a robust study (bench/robust.py), for a dashboard nobody
        # opens here; polled every second, memory limits are still enforced.  The active
        # memory manager would drop the copies of each store's model that dispatch scatters
        # to every worker ahead of the store's tasks, leaving a worker to fetch it from a
        # busy one at its first task of each store (0.4-0.8 s idle each time: 9 % of the
        # thesis-size robust study); our own workers' memory holds a few models at most.
        with dask.config.set({"distributed.worker.profile.enabled": False,
                              "distributed.admin.system-monitor.interval": "10s",
                              "distributed.admin.system-monitor.disk": False,
                              "distributed.admin.system-monitor.gil.enabled": False,
                              "distributed.worker.memory.monitor-interval": "1s",
                              "distributed.scheduler.active-memory-manager.start": False}):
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
                client.run(_exit_without_teardown)
        client.close()
        if cluster is not None:
            cluster.close()


def _exit_without_teardown() -> None:
    """Make this worker process end at once when it exits, without tearing down its modules.

    Registered last, this runs first at exit: the worker has closed by then (its results are
    in, its queues to the nanny closed), but the interpreter would still spend 2-4 s of a core
    unloading numba, xarray, pandas and the rest, longer than the nanny's 4 s wait, after
    which the nanny kills it with a warning; the study waits for that (bench/robust.py)."""
    import atexit
    import sys

    def now() -> None:
        for stream in (sys.stdout, sys.stderr):
            with suppress(Exception):
                stream.flush()
        os._exit(0)

    atexit.register(now)


def _quiet_worker_logs() -> None:
    import logging

    for name in ("distributed.worker", "distributed.nanny", "distributed.core"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
