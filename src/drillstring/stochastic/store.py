"""The Monte Carlo store (Zarr): its layout, creation and reading.

One store holds an ensemble: the configuration, uncertainty levels and seed that define it
(attributes), the deterministic response, and per realisation (``sample``) the stored series,
the scalar summary measures (one ``measures`` (sample, measure) array), the germ [G_b] and two
flags: ``status`` (:data:`PENDING`, :data:`DONE`, :data:`FAILED`) and, for a failed one,
``failure`` (a key of :data:`FAILURES`; :data:`NO_FAILURE` otherwise).  These constants are
the one definition of both flags: compare with them, never with bare numbers.  The layout of
each model is its :class:`~drillstring.stochastic.adapters.StoreSpec`.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import xarray as xr

from drillstring import __version__
from drillstring.config import Config, ConfigError
from drillstring.stochastic.adapters import AXIAL_TORSIONAL, StoreSpec

__all__ = ["DONE", "FAILED", "FAILURES", "INTEGRATION_FAILED", "LIFTED_OFF",
           "MEASURES_UNDEFINED", "NO_FAILURE", "PENDING", "QUANTITIES", "SUMMARY", "TOP_DRIVE_OFF",
           "open_store"]

QUANTITIES = AXIAL_TORSIONAL.series   # the axial-torsional layout (the full one: SPECS["full"])
SUMMARY = AXIAL_TORSIONAL.summary
#: ``status`` of a realisation in a store (Zarr's fill value 0 is PENDING).
PENDING, DONE, FAILED = 0, 1, 2
#: ``failure`` code of a FAILED realisation, and its meaning; NO_FAILURE (0, Zarr's fill value)
#: for the others.
NO_FAILURE, LIFTED_OFF, INTEGRATION_FAILED, MEASURES_UNDEFINED, TOP_DRIVE_OFF = 0, 1, 2, 3, 4
FAILURES = {LIFTED_OFF: "bit lifted off (simulation.lift_off = 'stop')",
            INTEGRATION_FAILED: "integration failed",
            MEASURES_UNDEFINED: "measures undefined in the window (e.g. the bit does not advance)",
            TOP_DRIVE_OFF: "the top drive stalled or ran away from its set point "
                           "(post.top_drive.top_drive_status)"}
SAMPLE_CHUNK = 1024   # samples per chunk of the per-sample arrays (measures, germ, flags)
ROW_CHUNK_BYTES = 2**20   # about this many bytes of whole rows per chunk of a series


def _remove_partial_files(path: Path) -> None:
    """Delete the temporary files of Zarr's atomic writes (``<name>.<32 hex>.partial``) that a
    killed run left behind: never part of the store, but listed (with a warning) by every
    later open.  The driver is the store's only writer, so none is in use."""
    import re

    for f in path.rglob("*.partial"):
        if re.fullmatch(r".*\.[0-9a-f]{32}\.partial", f.name):
            f.unlink(missing_ok=True)


def _identity(cfg: Config, unc, seed: int, samples: int) -> dict:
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


def _create_store(path: Path, cfg: Config, unc, seed: int, samples: int,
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
    data["status"] = ("sample", zeros,
                      {"flag_values": f"{PENDING} pending, {DONE} done, {FAILED} failed"})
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
