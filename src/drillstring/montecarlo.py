"""Monte Carlo simulation of the stochastic models (Sections 4.1-4.4, 4-48): the
axial-torsional model and the full 3D model (``model="full"``), through the adapters of
:mod:`drillstring.stochastic_models` (each runs its model's own solver on the random germ and
matrices, and says what to store).

A realisation is a pure function (model, uncertainty levels, seed, index) -> response:
its generator is ``SeedSequence(seed, spawn_key=(index,))`` (the index-th child of
``SeedSequence(seed).spawn``), so the numbers do not depend on the number of workers or on the
order in which realisations finish.  The deterministic model (matrices, modes) is built once
by the driver (with one BLAS thread, see :mod:`drillstring.axial_torsional`) and shipped to
the workers, so every realisation sees bit-identical matrices.  Realisations run on Dask (a
local cluster of processes by default, or an existing scheduler) and stream into a Zarr store
as they finish: rows are written in small batches (those finished within ``flush_interval``,
2 s by default), then their status flags, so an interrupted run loses at most the last
interval's rows and a rerun of the same command computes only the missing ones.  A failed
realisation is recorded with its reason.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import os
import time
from collections.abc import Callable
from contextlib import contextmanager, nullcontext, suppress
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from drillstring import __version__
from drillstring.config import Config, ConfigError
from drillstring.integrate import IntegrationError
from drillstring.random_matrices import (
    dispersion_bound,
    random_reduced_matrices,
    se_plus,
    valid_dispersion,
)
from drillstring.stochastic_models import (
    AXIAL_TORSIONAL,
    MODELS,
    StoreSpec,
    adapter_for,
    make_adapter,
    spec_of,
)

__all__ = [
    "FAILURES",
    "MODELS",
    "QUANTITIES",
    "SUMMARY",
    "Uncertainty",
    "open_store",
    "realisation",
    "run_montecarlo",
]

QUANTITIES = AXIAL_TORSIONAL.series   # the axial-torsional layout (the full one: SPECS["full"])
SUMMARY = AXIAL_TORSIONAL.summary
PENDING, DONE, FAILED = 0, 1, 2
SAMPLE_CHUNK = 1024   # samples per chunk of the per-sample arrays (measures, germ, flags)
ROW_CHUNK_BYTES = 2**20   # about this many bytes of whole rows per chunk of a series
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
FAILURES = {1: "bit lifted off (simulation.lift_off = 'stop')", 2: "integration failed",
            3: "measures undefined in the window (e.g. the bit does not advance)"}


@dataclass(frozen=True)
class Uncertainty:
    """Dispersion parameters: delta_G of the bit-rock law (4-16) and delta_M, delta_C, delta_K
    of the reduced matrices (4-7)."""

    bitrock: float = 0.0
    mass: float = 0.0
    damping: float = 0.0
    stiffness: float = 0.0

    def check(self, n_modes: int) -> None:
        for name, d, n in (("bitrock", self.bitrock, 2), ("mass", self.mass, n_modes),
                           ("damping", self.damping, n_modes),
                           ("stiffness", self.stiffness, n_modes - 1)):
            if not valid_dispersion(d, n):
                raise ConfigError(f"--delta-{name}: {d} is outside [0, {dispersion_bound(n):.4f}) "
                                  f"(SE+ of dimension {n}: delta < sqrt((n+1)/(n+5)))")


def realisation(model, uncertainty: Uncertainty, seed: int, index: int) -> dict:
    """Simulate realisation ``index``: random [G_b] (4-15) and random M_r, C_r, K_r (4-2),
    drawn in that order from the index's own generator.

    ``model`` is an :class:`~drillstring.axial_torsional.AxialTorsionalString`, a
    :class:`~drillstring.full_model.FullString` or their adapter
    (:mod:`drillstring.stochastic_models`), which runs the solver and gives the rows."""
    adapter = adapter_for(model)
    spec = adapter.spec
    mass, damping, stiffness = adapter.matrices()
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    # the eigen-decompositions of large reduced matrices (full model: 166) depend on the BLAS
    # thread count at round-off: one thread, as in the Dask workers
    with threadpool_limits(limits=1) if adapter.single_blas_thread else nullcontext():
        germ = se_plus(2, uncertainty.bitrock, 1, rng)[0]
        m, c, k = random_reduced_matrices(mass, damping, stiffness,
                                          (uncertainty.mass, uncertainty.damping,
                                           uncertainty.stiffness), rng)
    out = {"index": index, "status": DONE, "failure": 0, "reason": "", "germ": germ}
    start = time.perf_counter()
    try:
        response = adapter.simulate(germ, (m, c, k))
    except IntegrationError as err:
        return {**out, "status": FAILED, "failure": 2, "reason": str(err)}
    ds = response.dataset
    out["series"] = {q: ds[q].values for q in (*spec.series, *spec.fields)}
    if response.status != "ok":
        return {**out, "status": FAILED, "failure": 1,
                "reason": f"bit lifted off at t = {response.lift_off_time:.4g} s"}
    try:
        out["summary"] = adapter.summarize(response)
    except ValueError as err:
        return {**out, "status": FAILED, "failure": 3, "reason": str(err)}
    out["wall_time_s"] = time.perf_counter() - start
    return out


def _remove_partial_files(path: Path) -> None:
    """Delete the temporary files of Zarr's atomic writes (``<name>.<32 hex>.partial``) that a
    killed run left behind: never part of the store, but listed (with a warning) by every
    later open.  The driver is the store's only writer, so none is in use."""
    import re

    for f in path.rglob("*.partial"):
        if re.fullmatch(r".*\.[0-9a-f]{32}\.partial", f.name):
            f.unlink(missing_ok=True)


def _identity(cfg: Config, unc: Uncertainty, seed: int, samples: int) -> dict:
    return {"config": cfg.to_toml(), "uncertainty": json.dumps(dataclasses.asdict(unc)),
            "seed": int(seed), "samples": int(samples)}


def open_store(path: str | Path) -> xr.Dataset:
    """The Monte Carlo store as an xarray Dataset (lazy), one (sample,) variable per summary
    measure (the store keeps them together in ``measures`` (sample, measure), see
    :func:`_create_store`; stores written before that hold the variables themselves)."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"store not found: {p}")
    ds = xr.open_zarr(p, consolidated=False)
    if "measures" not in ds:
        return ds
    units = json.loads(ds["measures"].attrs["units"])
    split = {str(m): ds["measures"].sel(measure=m, drop=True).assign_attrs(units=units[str(m)])
             for m in ds["measure"].values}
    return ds.drop_vars(["measures", "measure"]).assign(split)


def _create_store(path: Path, cfg: Config, unc: Uncertainty, seed: int, samples: int,
                  deterministic: xr.Dataset, spec: StoreSpec = AXIAL_TORSIONAL) -> None:
    """Create the store: metadata, the deterministic response and the per-sample flags.  The
    samples x time arrays are declared lazily (a never-computed dask array; Zarr's fill value
    NaN stands for the rows not yet written), so neither memory nor disk grows with the
    ensemble before rows are computed.  ``spec`` is the model's layout; the (time, position)
    fields and per-position measures of the full model get a ``position`` dimension."""
    import dask.array

    t = deterministic["time"].values
    n, nt = samples, t.size
    nan2 = dask.array.full((n, nt), np.nan, chunks=(n, nt))
    data = {q: (("sample", "time"), nan2, {"units": u}) for q, u in spec.series.items()}
    data |= {f"deterministic_{q}": ("time", deterministic[q].values, {"units": u})
             for q, u in spec.series.items()}
    # the scalar measures as one array: Zarr's cost is per array written (~1 ms a batch each)
    data["measures"] = (("sample", "measure"),
                        dask.array.full((n, len(spec.summary)), np.nan,
                                        chunks=(n, len(spec.summary))),
                        {"long_name": "summary measures of each realisation",
                         "units": json.dumps(spec.summary)})
    coords = {"sample": np.arange(n), "time": ("time", t, {"units": "s"}),
              "measure": ("measure", np.array(list(spec.summary), dtype=object))}
    if spec.fields or spec.summary_fields:
        pos = deterministic["position"].values
        npos = pos.size
        nan3 = dask.array.full((n, nt, npos), np.nan, chunks=(n, nt, npos))
        data |= {q: (("sample", "time", "position"), nan3, {"units": u})
                 for q, u in spec.fields.items()}
        data |= {f"deterministic_{q}": (("time", "position"), deterministic[q].values,
                                        {"units": u}) for q, u in spec.fields.items()}
        nanp = dask.array.full((n, npos), np.nan, chunks=(n, npos))
        data |= {s: (("sample", "position"), nanp, {"units": u})
                 for s, u in spec.summary_fields.items()}
        coords["position"] = ("position", pos, {"units": "m", "long_name": "depth from the top"})
        if "clearance" in deterministic.coords:   # R_ch - R_o at each position
            coords["clearance"] = ("position", deterministic["clearance"].values, {"units": "m"})
    data["bitrock_germ"] = (("sample", "row", "col"),
                            dask.array.full((n, 2, 2), np.nan, chunks=(n, 2, 2)),
                            {"long_name": "[G_b] of the random bit-rock law (4-15)"})
    zeros = dask.array.zeros(n, dtype=np.int8, chunks=n)    # Zarr's fill value 0 = PENDING
    data["status"] = ("sample", zeros, {"flag_values": "0 pending, 1 done, 2 failed"})
    data["failure"] = ("sample", zeros, {"codes": json.dumps(FAILURES)})
    attrs = {**_identity(cfg, unc, seed, samples), "drillstring_version": __version__,
             "window": json.dumps(list(cfg.simulation.window)), "failures": "{}",
             "seed_rule": "numpy SeedSequence(seed, spawn_key=(index,))", "model": spec.name}
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    # Zarr's cost is per chunk file: the series in chunks of ~ROW_CHUNK_BYTES (whole rows),
    # the per-sample arrays in chunks of SAMPLE_CHUNK samples (a store of 10^4 samples would
    # otherwise hold 10^4 tiny files per measure).  Nothing is compressed: zstd saves 6-10 % of
    # the float64 records and costs a quarter of their writing (30 % of a small array's).
    def chunks(name: str) -> tuple[int, ...]:
        shape = data[name][1].shape
        if name in spec.series or name in spec.fields:
            row_bytes = 8 * int(np.prod(shape[1:]))
            return (max(1, min(n, ROW_CHUNK_BYTES // row_bytes)), *shape[1:])
        return (min(n, SAMPLE_CHUNK), *shape[1:])

    nan_filled = (*spec.series, *spec.fields, "measures", *spec.summary_fields,
                  "bitrock_germ")
    encoding = {v: {"chunks": chunks(v), "_FillValue": np.nan, "compressors": None}
                for v in nan_filled}
    encoding |= {v: {"chunks": chunks(v), "compressors": None} for v in ("status", "failure")}
    # compute=False writes the metadata and the in-memory variables, never the lazy rows
    ds.to_zarr(path, mode="w-", encoding=encoding, consolidated=False, compute=False)


class _RowWriter:
    """Writes batches of realisations' rows straight into the open Zarr arrays of a store.

    The arrays are opened once.  Every array is chunked along the samples (see
    :func:`_create_store`); the writer keeps a copy of each chunk while later rows will touch
    it (read from the store the first time, unless none of its rows is on disk yet; the driver
    is the store's only writer, so the copy stays current), puts a batch's rows into those
    copies and writes each touched chunk once, whole (a partial write would make Zarr read the
    chunk first): one gather of writes on Zarr's event loop for everything but the status
    flags, then the flags, so a row is done only once everything else is on disk.  Zarr
    writes every chunk file atomically (a temporary file, then a rename), so a kill never
    leaves a torn chunk.  Zarr's cost is per chunk (~1 ms) rather than per byte, which is why
    rows are batched; filling the copies in place allocates nothing per row, so memory stays
    flat."""

    def __init__(self, path: Path, nt: int, spec: StoreSpec = AXIAL_TORSIONAL):
        import zarr

        self.group = zarr.open_group(str(path), mode="r+")
        self.nt = nt
        self.spec = spec
        # the scalar measures: one (sample, measure) array, or one array each (older stores)
        self.measures = ([str(m) for m in self.group["measure"][:]]
                         if "measures" in self.group else None)
        names = (*spec.series, *spec.fields, *spec.summary_fields, "bitrock_germ", "failure",
                 *(["measures"] if self.measures else spec.summary), "status")
        self.arrays = {name: self.group[name].async_array for name in names}
        self.cache: dict[tuple[str, int], np.ndarray] = {}   # (array, chunk) -> its values
        self.pending = self.group["status"][:] == PENDING   # rows not yet on disk

    @staticmethod
    def _run(coroutines) -> None:
        from zarr.core.sync import sync  # runs a coroutine on Zarr's own event loop

        async def run():
            # a few chunks at a time: each write holds copies of its chunk while it runs
            # (the write time hardly depends on it: the writes share Zarr's one loop thread)
            slots = asyncio.Semaphore(WRITES_AT_ONCE)

            async def one(co):
                async with slots:
                    await co

            await asyncio.gather(*(one(co) for co in coroutines))

        sync(run())

    def _span(self, name: str, c: int) -> slice:
        arr = self.arrays[name]
        size = arr.chunks[0]
        return slice(c * size, min((c + 1) * size, arr.shape[0]))

    def _row_values(self, res: dict) -> dict:
        """What row ``res`` puts in each array (NaN where the realisation has nothing; a
        series cut short by a lift-off is NaN after it)."""
        summary, series = res.get("summary", {}), res.get("series", {})
        out = {q: series[q][:self.nt] if q in series else np.nan
               for q in (*self.spec.series, *self.spec.fields)}
        out |= {s: summary.get(s, np.nan) for s in self.spec.summary_fields}
        if self.measures:
            out["measures"] = [summary.get(s, np.nan) for s in self.measures]
        else:
            out |= {s: summary.get(s, np.nan) for s in self.spec.summary}
        return out | {"bitrock_germ": res["germ"], "failure": res["failure"],
                      "status": res["status"]}

    def __call__(self, batch: list[dict]) -> None:
        rows = [(res["index"], self._row_values(res)) for res in batch]
        touched = {(name, i // self.arrays[name].chunks[0])
                   for i, _ in rows for name in self.arrays}

        async def read(key):
            self.cache[key] = np.asarray(await self.arrays[key[0]].getitem(
                self._span(*key))).copy()

        reads = []
        for key in touched - self.cache.keys():
            span, arr = self._span(*key), self.arrays[key[0]]
            if self.pending[span].all():   # nothing there to keep: start from the fill value
                self.cache[key] = np.full((span.stop - span.start, *arr.shape[1:]),
                                          arr.metadata.fill_value, arr.dtype)
            else:
                reads.append(read(key))
        self._run(reads)
        for i, values in rows:
            for name, v in values.items():
                size = self.arrays[name].chunks[0]
                block, j = self.cache[name, i // size], i % size
                v = np.asarray(v)
                if v.ndim and v.shape[0] < block.shape[1]:
                    block[j, v.shape[0]:] = np.nan
                    block[j, :v.shape[0]] = v
                else:
                    block[j] = v
        failed = {str(res["index"]): res["reason"] for res in batch if res["status"] == FAILED}
        if failed:
            failures = json.loads(self.group.attrs.get("failures", "{}"))
            self.group.attrs["failures"] = json.dumps(failures | failed)

        def writes(keys):
            return (self.arrays[k[0]].setitem(self._span(*k), self.cache[k]) for k in keys)

        self._run(writes(k for k in touched if k[0] != "status"))
        # the status flags last: a row is done only once everything else is on disk
        self._run(writes(k for k in touched if k[0] == "status"))
        # keep only the chunks this batch touched that later rows will touch again
        self.pending[[i for i, _ in rows]] = False
        self.cache = {key: v for key, v in self.cache.items()
                      if key in touched and self.pending[self._span(*key)].any()}


def _write(writer: _RowWriter, batch: list[dict]) -> None:
    """Write a batch of realisations (a seam for bench/montecarlo.py's timers)."""
    writer(batch)


def run_montecarlo(cfg: Config, unc: Uncertainty, samples: int, seed: int, store: str | Path,
                   workers: int | None = None, scheduler: str | None = None,
                   progress: Callable[[int, int, float], None] | None = None,
                   client=None, model: str = "axial-torsional",
                   flush_interval: float = FLUSH_INTERVAL,
                   deterministic: xr.Dataset | None = None) -> dict:
    """Compute the missing realisations of ``store`` (created if absent).

    model : 'axial-torsional' (default) or 'full' (the 3D model of Section 3.7 built on
        ``cfg``: the same germ and random matrices drawn in the same order, its own layout,
        see :mod:`drillstring.stochastic_models`).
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
        raise ConfigError(f"--samples: must be at least 1 (got {samples})")
    if not (np.isfinite(flush_interval) and flush_interval >= 0.0):
        raise ConfigError(f"--flush-interval: must be a finite number >= 0 s "
                          f"(got {flush_interval})")
    path = Path(store)
    if model not in MODELS:
        raise ConfigError(f"--model: unknown model {model!r}; expected one of "
                          f"{', '.join(MODELS)}")
    if path.exists():   # refuse another model's store before building this one
        got = spec_of(open_store(path)).name
        if got != model:
            raise ConfigError(f"store {path} holds the {got} model, not {model}; refusing to "
                              "mix realisations (use a new --out, or the same --model)")
    adapter = make_adapter(model, cfg)
    unc.check(adapter.n_modes)
    if path.exists():
        _remove_partial_files(path)
        ds = open_store(path)
        want = _identity(cfg, unc, seed, samples)
        for key, value in want.items():
            if ds.attrs.get(key) != value:
                raise ConfigError(f"store {path} was created with another {key}; refusing to "
                                  "mix realisations (use a new --out, or the same settings)")
    else:
        det = adapter.simulate().dataset if deterministic is None else deterministic
        _create_store(path, cfg, unc, seed, samples, det, adapter.spec)
        ds = open_store(path)
    nt = ds.sizes["time"]
    status = ds["status"].values
    missing = [int(i) for i in np.flatnonzero(status == PENDING)]
    done_before = int((status != PENDING).sum())
    if missing:
        args = (path, adapter, unc, seed, missing, nt)
        kw = {"progress": progress, "done_before": done_before, "samples": samples,
              "flush_interval": flush_interval}
        if client is None:
            with dask_client(workers, scheduler) as own:
                _compute(*args, own, **kw)
        else:
            _compute(*args, client, **kw)
    status = open_store(path)["status"].values
    return {"requested": samples, "done": int((status == DONE).sum()),
            "failed": int((status == FAILED).sum()), "computed_now": len(missing)}


def _nbytes(res: dict) -> int:
    return sum(np.asarray(v).nbytes for v in res.get("series", {}).values())


def _compute(path, model, unc, seed, missing, nt, client, *, progress, done_before, samples,
             flush_interval):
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
            raise ConfigError(f"--scheduler: cannot reach {scheduler}: {err}") from None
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
