"""Monte Carlo simulation of the stochastic axial-torsional model (Sections 4.1-4.4, 4-48).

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
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from drillstring import __version__
from drillstring.axial_torsional import AxialTorsionalString
from drillstring.config import Config, ConfigError
from drillstring.integrate import IntegrationError, integrate
from drillstring.post.measures import summarize
from drillstring.random_matrices import dispersion_bound, random_reduced_matrices, se_plus

__all__ = [
    "FAILURES",
    "QUANTITIES",
    "SUMMARY",
    "Uncertainty",
    "open_store",
    "realisation",
    "run_montecarlo",
]

QUANTITIES = {"rop": "m/s", "bit_speed": "rad/s", "weight_on_bit": "N", "torque_on_bit": "N m"}
SUMMARY = {"mean_rop_m_s": "m/s", "stick_slip_factor": "1", "max_von_mises_pa": "Pa",
           "fatigue_damage": "1", "fundamental_frequency_hz": "Hz", "lift_off_count": "1",
           "stick_slip_thesis": "1", "stick_slip_field": "1", "fatigue_damage_rainflow": "1",
           "fatigue_damage_revolutions": "1", "fatigue_damage_oscillations": "1"}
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


def realisation(model: AxialTorsionalString, uncertainty: Uncertainty, seed: int,
                index: int) -> dict:
    """Simulate realisation ``index``: random [G_b] (4-15) and random M_r, C_r, K_r (4-2),
    drawn in that order from the index's own generator."""
    cfg = model.config
    red = model.reduced()
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    germ = se_plus(2, uncertainty.bitrock, 1, rng)[0]
    m, c, k = random_reduced_matrices(red.mass, red.damping, red.stiffness,
                                      (uncertainty.mass, uncertainty.damping,
                                       uncertainty.stiffness), rng)
    random_model = dataclasses.replace(red, mass=m, damping=c, stiffness=k)
    out = {"index": index, "status": DONE, "failure": 0, "reason": "", "germ": germ}
    start = time.perf_counter()
    try:
        response = integrate(random_model, cfg.simulation, cfg.bitrock, bitrock_germ=germ)
    except IntegrationError as err:
        return {**out, "status": FAILED, "failure": 2, "reason": str(err)}
    ds = response.dataset
    out["series"] = {q: ds[q].values for q in QUANTITIES}
    if response.status != "ok":
        return {**out, "status": FAILED, "failure": 1,
                "reason": f"bit lifted off at t = {response.lift_off_time:.4g} s"}
    try:  # U = [Phi] Q: the stress uses the deterministic basis with the random coordinates
        s = summarize(model, response, cfg.integrity, tuple(cfg.simulation.window))
    except ValueError as err:
        return {**out, "status": FAILED, "failure": 3, "reason": str(err)}
    s |= {f"stick_slip_{d}": v for d, v in s["stick_slip_by_definition"].items()}
    s |= {f"fatigue_damage_{c}": v for c, v in s["fatigue_damage_by_cycles"].items()}
    out["summary"] = {key: float(s[key]) for key in SUMMARY}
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
                  deterministic: xr.Dataset) -> None:
    """Create the store: metadata, the deterministic response and the per-sample flags.  The
    samples x time arrays are declared lazily (a never-computed dask array; Zarr's fill value
    NaN stands for the rows not yet written), so neither memory nor disk grows with the
    ensemble before rows are computed."""
    import dask.array

    t = deterministic["time"].values
    n, nt = samples, t.size
    nan2 = dask.array.full((n, nt), np.nan, chunks=(n, nt))
    data = {q: (("sample", "time"), nan2, {"units": u}) for q, u in QUANTITIES.items()}
    data |= {f"deterministic_{q}": ("time", deterministic[q].values, {"units": u})
             for q, u in QUANTITIES.items()}
    nan1 = dask.array.full(n, np.nan, chunks=n)
    data |= {s: ("sample", nan1, {"units": u}) for s, u in SUMMARY.items()}
    data["bitrock_germ"] = (("sample", "row", "col"),
                            dask.array.full((n, 2, 2), np.nan, chunks=(n, 2, 2)),
                            {"long_name": "[G_b] of the random bit-rock law (4-15)"})
    zeros = dask.array.zeros(n, dtype=np.int8, chunks=n)    # Zarr's fill value 0 = PENDING
    data["status"] = ("sample", zeros, {"flag_values": "0 pending, 1 done, 2 failed"})
    data["failure"] = ("sample", zeros, {"codes": json.dumps(FAILURES)})
    attrs = {**_identity(cfg, unc, seed, samples), "drillstring_version": __version__,
             "window": json.dumps(list(cfg.simulation.window)), "failures": "{}",
             "seed_rule": "numpy SeedSequence(seed, spawn_key=(index,))"}
    ds = xr.Dataset(data, coords={"sample": np.arange(n), "time": ("time", t, {"units": "s"})},
                    attrs=attrs)
    encoding = {q: {"chunks": (1, nt), "_FillValue": np.nan} for q in QUANTITIES}
    encoding |= {v: {"chunks": (1,), "_FillValue": np.nan} for v in SUMMARY}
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

    def __init__(self, path: Path, nt: int):
        import zarr

        self.group = zarr.open_group(str(path), mode="r+")
        self.nt = nt
        self.arrays = {name: self.group[name].async_array
                       for name in (*QUANTITIES, *SUMMARY, "bitrock_germ", "failure", "status")}

    def _batch(self, writes) -> None:
        from zarr.core.sync import sync  # runs a coroutine on Zarr's own event loop

        async def run():
            await asyncio.gather(*(self.arrays[name].setitem(sel, value)
                                   for name, sel, value in writes))

        sync(run())

    def __call__(self, res: dict) -> None:
        i = res["index"]
        writes = []
        for q in QUANTITIES:
            row = np.full(self.nt, np.nan)
            if "series" in res:
                v = res["series"][q][:self.nt]
                row[:v.size] = v
            writes.append((q, (slice(i, i + 1), slice(None)), row[None, :]))
        summary = res.get("summary", {})
        writes += [(s, slice(i, i + 1), np.array([summary.get(s, np.nan)])) for s in SUMMARY]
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
                   client=None) -> dict:
    """Compute the missing realisations of ``store`` (created if absent).

    workers : local processes (default: one per core); 1 runs in this process.
    scheduler : address of an existing Dask scheduler (tcp://host:port) instead.
    client : an open :func:`dask_client` to reuse (e.g. across the points of an optimisation);
        overrides ``workers`` and ``scheduler``.
    Returns counts: requested, done, failed, computed now.
    """
    if samples < 1:
        raise ConfigError(f"--samples: must be at least 1 (got {samples})")
    path = Path(store)
    model = AxialTorsionalString(cfg)
    unc.check(model.reduced().size)
    if path.exists():
        ds = open_store(path)
        want = _identity(cfg, unc, seed, samples)
        for key, value in want.items():
            if ds.attrs.get(key) != value:
                raise ConfigError(f"store {path} was created with another {key}; refusing to "
                                  "mix realisations (use a new --out, or the same settings)")
    else:
        det = integrate(model.reduced(), cfg.simulation, cfg.bitrock).dataset
        _create_store(path, cfg, unc, seed, samples, det)
        ds = open_store(path)
    nt = ds.sizes["time"]
    status = ds["status"].values
    missing = [int(i) for i in np.flatnonzero(status == PENDING)]
    done_before = int((status != PENDING).sum())
    if missing:
        if client is None:
            with dask_client(workers, scheduler) as own:
                _compute(path, model, unc, seed, missing, nt, own, progress, done_before,
                         samples)
        else:
            _compute(path, model, unc, seed, missing, nt, client, progress, done_before,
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

    writer = _RowWriter(path, nt)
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


def _results(model: AxialTorsionalString, unc: Uncertainty, seed: int, indices: list[int],
             client):
    """Realisations as they complete: in this process (client None), or on Dask."""
    if client is None:
        for i in indices:
            yield realisation(model, unc, seed, i)
        return
    from dask.distributed import as_completed

    shared = client.scatter(model, broadcast=True)
    futures = client.map(realisation, [shared] * len(indices), [unc] * len(indices),
                         [seed] * len(indices), indices, pure=False, retries=2)
    for fut in as_completed(futures):
        yield fut.result()
        fut.release()
