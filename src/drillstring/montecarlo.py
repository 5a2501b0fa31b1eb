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
one at a time: each row is written, then its status flag, so an interrupted run loses nothing
and a rerun of the same command computes only the missing rows.  A failed realisation is
recorded with its reason.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import os
import time
from collections.abc import Callable
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from drillstring import __version__
from drillstring.config import Config, ConfigError
from drillstring.integrate import IntegrationError
from drillstring.random_matrices import dispersion_bound, random_reduced_matrices, se_plus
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
            bound = dispersion_bound(n)
            if not (np.isfinite(d) and 0.0 <= d < bound):
                raise ConfigError(f"--delta-{name}: {d} is outside [0, {bound:.4f}) "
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


def _identity(cfg: Config, unc: Uncertainty, seed: int, samples: int) -> dict:
    return {"config": cfg.to_toml(), "uncertainty": json.dumps(dataclasses.asdict(unc)),
            "seed": int(seed), "samples": int(samples)}


def open_store(path: str | Path) -> xr.Dataset:
    """The Monte Carlo store as an xarray Dataset (lazy)."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"store not found: {p}")
    return xr.open_zarr(p, consolidated=False)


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
    nan1 = dask.array.full(n, np.nan, chunks=n)
    data |= {s: ("sample", nan1, {"units": u}) for s, u in spec.summary.items()}
    coords = {"sample": np.arange(n), "time": ("time", t, {"units": "s"})}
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
    encoding = {q: {"chunks": (1, nt), "_FillValue": np.nan} for q in spec.series}
    encoding |= {v: {"chunks": (1,), "_FillValue": np.nan} for v in spec.summary}
    encoding |= {q: {"chunks": (1, nt, data[q][1].shape[2]), "_FillValue": np.nan}
                 for q in spec.fields}
    encoding |= {v: {"chunks": (1, data[v][1].shape[1]), "_FillValue": np.nan}
                 for v in spec.summary_fields}
    encoding |= {v: {"chunks": (1,)} for v in ("status", "failure")}
    encoding["bitrock_germ"] = {"chunks": (1, 2, 2), "_FillValue": np.nan}
    # compute=False writes the metadata and the in-memory variables, never the lazy rows
    ds.to_zarr(path, mode="w-", encoding=encoding, consolidated=False, compute=False)


class _RowWriter:
    """Writes realisations' rows straight into the open Zarr arrays of a store.

    The arrays are opened once, and a row's 17 writes (4 series, 11 summary measures, the germ,
    the failure code) go to Zarr's event loop as one batch, then the status flag as a second
    one: a row is done only once everything else is on disk.  Issued one by one, each write
    costs a round trip to that loop (~1 ms) plus a metadata read when the array is looked up,
    which was most of the driver's time per row."""

    def __init__(self, path: Path, nt: int, spec: StoreSpec = AXIAL_TORSIONAL):
        import zarr

        self.group = zarr.open_group(str(path), mode="r+")
        self.nt = nt
        self.spec = spec
        names = (*spec.series, *spec.fields, *spec.summary, *spec.summary_fields)
        self.arrays = {name: self.group[name].async_array
                       for name in (*names, "bitrock_germ", "failure", "status")}
        self.npos = self.group["position"].shape[0] if "position" in self.group else 0

    def _batch(self, writes) -> None:
        from zarr.core.sync import sync  # runs a coroutine on Zarr's own event loop

        async def run():
            await asyncio.gather(*(self.arrays[name].setitem(sel, value)
                                   for name, sel, value in writes))

        sync(run())

    def __call__(self, res: dict) -> None:
        i = res["index"]
        writes = []
        for q in self.spec.series:
            row = np.full(self.nt, np.nan)
            if "series" in res:
                v = res["series"][q][:self.nt]
                row[:v.size] = v
            writes.append((q, (slice(i, i + 1), slice(None)), row[None, :]))
        summary = res.get("summary", {})
        for q in self.spec.fields:
            row = np.full((self.nt, self.npos), np.nan)
            if "series" in res:
                v = res["series"][q][:self.nt]
                row[:v.shape[0]] = v
            writes.append((q, (slice(i, i + 1), slice(None), slice(None)), row[None]))
        writes += [(s, slice(i, i + 1), np.array([summary.get(s, np.nan)]))
                   for s in self.spec.summary]
        writes += [(s, (slice(i, i + 1), slice(None)),
                    np.asarray(summary.get(s, np.full(self.npos, np.nan)), float)[None])
                   for s in self.spec.summary_fields]
        writes.append(("bitrock_germ", slice(i, i + 1), np.asarray(res["germ"])[None]))
        writes.append(("failure", slice(i, i + 1), np.array([res["failure"]], np.int8)))
        if res["status"] == FAILED:
            failures = json.loads(self.group.attrs.get("failures", "{}"))
            failures[str(i)] = res["reason"]
            self.group.attrs["failures"] = json.dumps(failures)
        self._batch(writes)
        # the status flag last: a row is done only once everything else is on disk
        self._batch([("status", slice(i, i + 1), np.array([res["status"]], np.int8))])


def _write(writer: _RowWriter, res: dict) -> None:
    """Write one realisation (a seam for bench/montecarlo.py's timers)."""
    writer(res)


def run_montecarlo(cfg: Config, unc: Uncertainty, samples: int, seed: int, store: str | Path,
                   workers: int | None = None, scheduler: str | None = None,
                   progress: Callable[[int, int, float], None] | None = None,
                   client=None, model: str = "axial-torsional") -> dict:
    """Compute the missing realisations of ``store`` (created if absent).

    model : 'axial-torsional' (default) or 'full' (the 3D model of Section 3.7 built on
        ``cfg``: the same germ and random matrices drawn in the same order, its own layout,
        see :mod:`drillstring.stochastic_models`).
    workers : local processes (default: one per core); 1 runs in this process.
    scheduler : address of an existing Dask scheduler (tcp://host:port) instead.
    client : an open :func:`dask_client` to reuse (e.g. across the points of an optimisation);
        overrides ``workers`` and ``scheduler``.
    Returns counts: requested, done, failed, computed now.
    """
    if samples < 1:
        raise ConfigError(f"--samples: must be at least 1 (got {samples})")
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
        ds = open_store(path)
        want = _identity(cfg, unc, seed, samples)
        for key, value in want.items():
            if ds.attrs.get(key) != value:
                raise ConfigError(f"store {path} was created with another {key}; refusing to "
                                  "mix realisations (use a new --out, or the same settings)")
    else:
        det = adapter.simulate().dataset
        _create_store(path, cfg, unc, seed, samples, det, adapter.spec)
        ds = open_store(path)
    nt = ds.sizes["time"]
    status = ds["status"].values
    missing = [int(i) for i in np.flatnonzero(status == PENDING)]
    done_before = int((status != PENDING).sum())
    if missing:
        if client is None:
            with dask_client(workers, scheduler) as own:
                _compute(path, adapter, unc, seed, missing, nt, own, progress, done_before,
                         samples)
        else:
            _compute(path, adapter, unc, seed, missing, nt, client, progress, done_before,
                     samples)
    status = open_store(path)["status"].values
    return {"requested": samples, "done": int((status == DONE).sum()),
            "failed": int((status == FAILED).sum()), "computed_now": len(missing)}


def _compute(path, model, unc, seed, missing, nt, client, progress, done_before, samples):
    """Stream the realisations into the store.  Row k is written by one background thread
    while realisation k + 1 is computed (the integration kernel releases the GIL), one row in
    flight at most, in order; the progress callback follows the rows on disk.  A SIGKILL loses
    at most the row in flight, which a rerun recomputes."""
    from concurrent.futures import ThreadPoolExecutor

    writer = _RowWriter(path, nt, model.spec)
    start = time.perf_counter()

    def written(pending, k):
        pending.result()   # re-raises a failed write here
        if progress:
            progress(done_before + k + 1, samples, (k + 1) / (time.perf_counter() - start))

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="zarr-rows") as pool:
        pending = None
        for k, res in enumerate(_results(model, unc, seed, missing, client)):
            if pending is not None:
                written(pending, k - 1)
            pending = pool.submit(_write, writer, res)
        if pending is not None:
            written(pending, len(missing) - 1)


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
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _results(model, unc: Uncertainty, seed: int, indices: list[int], client):
    """Realisations as they complete: in this process (client None), or on Dask."""
    if client is None:
        for i in indices:
            yield realisation(model, unc, seed, i)
        return
    from concurrent.futures import CancelledError

    from dask.distributed import KilledWorker, as_completed

    shared = client.scatter(model, broadcast=True)
    futures = client.map(realisation, [shared] * len(indices), [unc] * len(indices),
                         [seed] * len(indices), indices, pure=False, retries=2)
    index_of = dict(zip(futures, indices, strict=True))
    resubmitted: dict[int, int] = {}
    queue = as_completed(futures)
    for fut in queue:
        i = index_of.pop(fut)
        try:
            res = fut.result()
        except (CancelledError, KilledWorker, OSError):
            # A worker died and took a task (or the scattered model) with it: Dask's own
            # retries do not cover a cancelled future.  Resubmit this index (same seed, so
            # the same numbers), a few times at most.
            resubmitted[i] = resubmitted.get(i, 0) + 1
            if resubmitted[i] > 3:
                raise
            shared = client.scatter(model, broadcast=True)
            new = client.submit(realisation, shared, unc, seed, i, pure=False, retries=2)
            index_of[new] = i
            queue.add(new)
            continue
        yield res
        fut.release()
