"""The store's writer: finished realisations' rows written in batches into the Zarr arrays."""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path

import numpy as np

from drillstring.stochastic.adapters import AXIAL_TORSIONAL, StoreSpec
from drillstring.stochastic.store import FAILED, PENDING

WRITES_AT_ONCE = 2   # chunk writes in flight together (memory: each holds copies of its chunk)
#: A batch is written once its rows hold this many bytes, whatever the flush interval (many
#: fast workers would otherwise gather a large batch in memory).
MAX_BATCH_BYTES = 64 * 2**20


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
                 *(["measures"] if self.measures else spec.summary),
                 *(["friction_factor"] if "friction_factor" in self.group else []), "status")
        self.arrays = {name: self.group[name].async_array for name in names}
        self.cache: dict[tuple[str, int], np.ndarray] = {}   # (array, chunk) -> its values
        self.pending = self.group["status"][:] == PENDING   # rows not yet on disk

    def status(self) -> np.ndarray:
        """The ``status`` flag of every sample, as on disk."""
        return self.group["status"][:]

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
        if "friction_factor" in self.arrays:
            out["friction_factor"] = res.get("friction_factor", np.nan)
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


def _nbytes(res: dict) -> int:
    return sum(np.asarray(v).nbytes for v in res.get("series", {}).values())


class _Rows:
    """One store's writer thread: it takes the rows as they arrive and writes them in
    batches: it waits ``flush_interval`` after the first row of a batch, collecting the rows
    that arrive meanwhile, then writes them all (the integration kernels release the GIL, so
    computing goes on meanwhile).  The progress callback follows the rows on disk.  A SIGKILL
    loses at most the rows not yet written, which a rerun recomputes."""

    def __init__(self, path, nt, spec, lock, progress, done_before, samples, flush_interval):
        import queue
        import threading

        self.writer = _RowWriter(path, nt, spec)
        self.rows: queue.Queue = queue.Queue(maxsize=64)   # bounded: memory stays flat
        self.end = object()
        self.failure: list[BaseException] = []
        self.lock, self.progress, self.flush_interval = lock, progress, flush_interval
        self.done_before, self.samples = done_before, samples
        self.start = time.perf_counter()
        if progress:   # a progress bar starts with the computing, not with the first batch
            progress(done_before, samples, 0.0)
        self.thread = threading.Thread(target=self._write_batches, name="zarr-rows",
                                       daemon=True)
        self.thread.start()

    def _write_batches(self) -> None:
        import queue

        done, finished = 0, False
        while not finished:
            first = self.rows.get()
            if first is self.end:
                return
            batch, deadline = [first], time.perf_counter() + self.flush_interval
            size = _nbytes(first)
            while size < MAX_BATCH_BYTES:
                try:
                    item = self.rows.get(timeout=max(deadline - time.perf_counter(), 0.0))
                except queue.Empty:
                    break
                if item is self.end:
                    finished = True
                    break
                batch.append(item)
                size += _nbytes(item)
            try:
                self.lock.check()   # never write a store another run has taken over
                _write(self.writer, batch)
            except BaseException as err:   # re-raised by the main thread
                self.failure.append(err)
                return
            done += len(batch)
            if self.progress:
                self.progress(self.done_before + done, self.samples,
                              done / (time.perf_counter() - self.start))

    def put(self, res: dict) -> None:
        import queue

        while not self.failure:
            try:
                self.rows.put(res, timeout=0.5)
                return
            except queue.Full:
                continue
        raise self.failure[0]

    def close(self) -> None:
        """Write the last rows and end the thread (re-raising the writer's error)."""
        if self.thread.is_alive() and not self.failure:
            self.rows.put(self.end)
        self.thread.join()
        if self.failure:
            raise self.failure[0]
