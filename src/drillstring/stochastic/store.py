"""The Monte Carlo store (Zarr): its layout, creation and reading.

One store holds an ensemble: the configuration, uncertainty levels and seed that define it
(attributes), the deterministic response, and per realisation (``sample``) the stored series,
the scalar summary measures (one ``measures`` (sample, measure) array), the germ [G_b], with
random friction along the string the factor ``friction_factor`` (sample), and two flags:
``status`` (:data:`PENDING`, :data:`DONE`, :data:`FAILED`) and, for a failed one, ``failure``
(a key of :data:`FAILURES`; :data:`NO_FAILURE` otherwise).  These constants are the one
definition of both flags: compare with them, never with bare numbers.  The layout of each
model is its :class:`~drillstring.stochastic.adapters.StoreSpec` (off bottom another one, and
the attribute ``operation = "off-bottom"``).

Every chunk of every array of a store of format :data:`FORMAT_VERSION` (the ``format_version``
attribute; stores without it are format 1) ends with a CRC-32C checksum (Zarr's
``Crc32cCodec``), checked on every read: :func:`open_store` gives a Dataset whose reads raise
:class:`DamagedStoreError` naming the realisations of a damaged chunk, and
:mod:`drillstring.stochastic.integrity` checks and repairs whole stores.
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
from drillstring.stochastic.lock import StoreError

__all__ = ["DONE", "FAILED", "FAILURES", "FORMATS", "FORMAT_VERSION", "INTEGRATION_FAILED",
           "LIFTED_OFF", "MEASURES_UNDEFINED", "NOT_DRILLING", "NO_FAILURE", "PENDING",
           "QUANTITIES", "SUMMARY", "TOP_DRIVE_OFF", "DamagedStoreError", "StoreFormatError",
           "format_version", "is_store", "open_store", "per_sample"]

QUANTITIES = AXIAL_TORSIONAL.series   # the axial-torsional layout (the full one: SPECS["full"])
SUMMARY = AXIAL_TORSIONAL.summary
#: ``status`` of a realisation in a store (Zarr's fill value 0 is PENDING).
PENDING, DONE, FAILED = 0, 1, 2
#: ``failure`` code of a FAILED realisation, and its meaning; NO_FAILURE (0, Zarr's fill value)
#: for the others.
NO_FAILURE, LIFTED_OFF, INTEGRATION_FAILED, MEASURES_UNDEFINED, TOP_DRIVE_OFF = 0, 1, 2, 3, 4
NOT_DRILLING = 5
FAILURES = {LIFTED_OFF: "bit lifted off (simulation.lift_off = 'stop')",
            INTEGRATION_FAILED: "integration failed",
            MEASURES_UNDEFINED: "measures undefined in the window (e.g. the bit does not advance)",
            TOP_DRIVE_OFF: "the top drive stalled or ran away from its set point "
                           "(post.top_drive.top_drive_status)",
            NOT_DRILLING: "the bit does not drill in the window: it lifted off at the first "
                          "step, left the rock, stayed stuck, or the response is not finite "
                          "(post.status.run_status)"}
SAMPLE_CHUNK = 1024   # samples per chunk of the per-sample arrays (measures, germ, flags)
ROW_CHUNK_BYTES = 2**20   # about this many bytes of whole rows per chunk of a series
#: The format of the stores this version writes (attribute ``format_version``), and what each
#: format holds.  A store of a newer format is refused (:class:`StoreFormatError`).
FORMAT_VERSION = 2
FORMATS = {1: "no chunk checksums (stores written before format_version existed)",
           2: "a CRC-32C checksum on every chunk of every array; one writer at a time"}


class DamagedStoreError(StoreError):
    """A store with chunks that cannot be read (a checksum that does not match, a chunk that
    cannot be decoded or is missing): the message names the realisations concerned."""


class StoreFormatError(StoreError):
    """A store of a format this version cannot read (newer, or not a format number)."""


def is_store(path: str | Path) -> bool:
    """Whether ``path`` holds a Zarr store (its root metadata)."""
    return (Path(path) / "zarr.json").is_file()


def format_version(attrs, path: str | Path) -> int:
    """The format of a store from its attributes, checked: 1 for stores without the
    attribute; :class:`StoreFormatError` for a newer or unknown one."""
    v = attrs.get("format_version", 1)
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise StoreFormatError(f"store {path} has an unknown format_version {v!r} (this "
                               f"drillstring {__version__} reads formats 1 to {FORMAT_VERSION})")
    if v > FORMAT_VERSION:
        raise StoreFormatError(f"store {path} has format version {v}, newer than this "
                               f"drillstring {__version__} reads (1 to {FORMAT_VERSION})",
                               hint="upgrade drillstring to read it")
    return v


def _checksums() -> list:
    from zarr.codecs import Crc32cCodec

    return [Crc32cCodec()]


def _cause(err: BaseException) -> str:
    """Why a chunk could not be read, in words."""
    text = str(err)
    if "checksum" in text.lower():
        return "its checksum does not match: damaged on disk"
    text = " ".join(text.split())
    return f"{type(err).__name__}: {text[:160]}"


def ranges(indices) -> str:
    """Sample indices as compact ranges: ``0-199, 405, 410-420``."""
    idx = sorted({int(i) for i in indices})
    out, start = [], None
    for k, i in enumerate(idx):
        if start is None:
            start = i
        if k + 1 == len(idx) or idx[k + 1] != i + 1:
            out.append(f"{start}" if start == i else f"{start}-{i}")
            start = None
    return ", ".join(out)


def damage_hint(path) -> str:
    return (f"`drillstring verify {path}` lists every damaged realisation; rerunning the "
            "command that filled the store recomputes them")


class _Guarded:
    """A Zarr array whose reads that fail raise :class:`DamagedStoreError` naming the
    realisations (first dimension ``sample``) or the array concerned."""

    def __init__(self, array, name: str, path: Path, per_sample: bool):
        self.array, self.name, self.path, self.per_sample = array, name, path, per_sample
        self.shape, self.dtype, self.ndim = array.shape, array.dtype, array.ndim

    def __getitem__(self, key):
        try:
            return self.array[key]
        except Exception as err:   # a checksum, a decoding error, an I/O error
            if self.per_sample:
                first = key[0] if isinstance(key, tuple) else key
                a, b, _ = first.indices(self.shape[0])
                what = f"realisations {ranges(range(a, b))} of {self.name}"
            else:
                what = f"{self.name} (not a per-realisation array)"
            raise DamagedStoreError(f"store {self.path}: {what} cannot be read: "
                                    f"{_cause(err)}", hint=damage_hint(self.path)) from None


def _guarded(ds: xr.Dataset, path: Path) -> xr.Dataset:
    """``ds`` (opened without dask) with every variable that is not an index read lazily
    through :class:`_Guarded`, one dask chunk per Zarr chunk."""
    import uuid

    import dask.array
    import zarr

    group = zarr.open_group(str(path), mode="r")
    out = {}
    for name, var in ds.variables.items():
        if name in ds.indexes or name not in group:
            continue
        arr = group[name]
        if arr.dtype != var.dtype or arr.shape != var.shape:   # decoded by xarray: keep it
            continue
        guard = _Guarded(arr, str(name), path, bool(var.dims) and var.dims[0] == "sample")
        data = dask.array.from_array(guard, chunks=arr.chunks, lock=False, asarray=True,
                                     name=f"store-{name}-{uuid.uuid4().hex}")
        out[name] = var.copy(data=data)
    return ds.assign({k: v for k, v in out.items() if k in ds.data_vars}).assign_coords(
        {k: v for k, v in out.items() if k not in ds.data_vars})


def _remove_partial_files(path: Path) -> None:
    """Delete the temporary files of Zarr's atomic writes (``<name>.<32 hex>.partial``) that a
    killed run left behind: never part of the store, but listed (with a warning) by every
    later open.  The run holding the store's lock is its only writer, so none is in use."""
    import re

    for f in path.rglob("*.partial"):
        if re.fullmatch(r".*\.[0-9a-f]{32}\.partial", f.name):
            f.unlink(missing_ok=True)


def friction_factor_attrs(dispersion: float) -> dict:
    """The attributes of a store's ``friction_factor`` (sample): its units and distribution
    (:func:`drillstring.stochastic.uncertainty.friction_factor`)."""
    return {"units": "1", "long_name": "random factor on the friction coefficients along the "
                                       "string (mu_k and mu_s of every node and interval)",
            "distribution": f"Gamma(shape = 1/delta_f^2, scale = delta_f^2): mean 1, "
                            f"coefficient of variation delta_f = {dispersion!r}",
            "delta_f": float(dispersion)}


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
    if not is_store(p):
        raise ConfigError(f"{p} is not a Monte Carlo store (no zarr.json)")
    try:
        import zarr

        format_version(zarr.open_group(str(p), mode="r").attrs, p)
        ds = _guarded(xr.open_zarr(p, consolidated=False, chunks=None), p)
    except StoreError:
        raise
    except Exception as err:   # damaged metadata or coordinates: name what is damaged
        from drillstring.stochastic.integrity import scan_store

        try:
            scan = scan_store(p)
        except StoreError:
            raise
        except Exception:
            scan = None
        if scan is not None and not scan.clean:
            raise DamagedStoreError(scan.summary(), hint=damage_hint(p)) from None
        raise DamagedStoreError(f"store {p} cannot be opened: {_cause(err)}") from None
    if "measures" not in ds:
        return ds
    units = json.loads(ds["measures"].attrs["units"])
    split = {str(m): ds["measures"].sel(measure=m, drop=True).assign_attrs(units=units[str(m)])
             for m in ds["measure"].values}
    return ds.drop_vars(["measures", "measure"]).assign(split)


def per_sample(path: str | Path) -> xr.Dataset:
    """The per-realisation scalars of a store in memory: ``status``, ``failure``, each summary
    measure and (where random) ``friction_factor``, as (sample,) variables with their units:
    the (sample,) variables of :func:`open_store`, loaded.  Read straight from Zarr (a few
    ms), not through the lazy Dataset (0.15 s of a core per store: a robust study reads 25);
    a store of format 1 or one that cannot be read this way goes through :func:`open_store`,
    whose errors name the damaged realisations."""
    import zarr

    p = Path(path)
    try:
        group = zarr.open_group(str(p), mode="r")
        if format_version(group.attrs, p) < 2 or "measures" not in group:
            raise LookupError("an older layout")
        names = [str(m) for m in group["measure"][:]]
        measures = group["measures"][:]
        units = json.loads(group["measures"].attrs["units"])
        data = {name: ("sample", group[name][:], dict(group[name].attrs))
                for name in ("failure", "status", "friction_factor") if name in group}
    except StoreError:
        raise
    except Exception:
        ds = open_store(p)
        return ds[[v for v in ds.data_vars if ds[v].dims == ("sample",)]].load()
    for attrs in (a for _, _, a in data.values()):
        attrs.pop("_ARRAY_DIMENSIONS", None)
    data |= {m: ("sample", measures[:, j], {"units": units[m]}) for j, m in enumerate(names)}
    return xr.Dataset(data, coords={"sample": np.arange(measures.shape[0])})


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
    if unc.friction > 0.0:   # the random friction factor of each realisation (absent: 1)
        data["friction_factor"] = ("sample", dask.array.full(n, np.nan, chunks=n),
                                   friction_factor_attrs(unc.friction))
    data["bitrock_germ"] = (("sample", "row", "col"),
                            dask.array.full((n, 2, 2), np.nan, chunks=(n, 2, 2)),
                            {"long_name": "[G_b] of the random bit-rock law (4-15)"})
    zeros = dask.array.zeros(n, dtype=np.int8, chunks=n)    # Zarr's fill value 0 = PENDING
    data["status"] = ("sample", zeros,
                      {"flag_values": f"{PENDING} pending, {DONE} done, {FAILED} failed"})
    data["failure"] = ("sample", zeros, {"codes": json.dumps(FAILURES)})
    attrs = {**_identity(cfg, unc, seed, samples), "drillstring_version": __version__,
             "format_version": FORMAT_VERSION,
             "window": json.dumps(list(cfg.simulation.window)), "failures": "{}",
             "seed_rule": "numpy SeedSequence(seed, spawn_key=(index,))", "model": spec.name}
    if spec.operation != "drilling":   # absent: drilling (the stores written before it)
        attrs["operation"] = spec.operation
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    # Zarr's cost is per chunk file: the series in chunks of ~ROW_CHUNK_BYTES (whole rows),
    # the per-sample arrays in chunks of SAMPLE_CHUNK samples (a store of 10^4 samples would
    # otherwise hold 10^4 tiny files per measure).  Nothing is compressed: zstd saves 6-10 % of
    # the float64 records and costs a quarter of their writing (30 % of a small array's).
    # Every chunk of every array, coordinates included, carries a CRC-32C checksum.
    def chunks(name: str) -> tuple[int, ...]:
        shape = data[name][1].shape
        if name in spec.series or name in spec.fields:
            row_bytes = 8 * int(np.prod(shape[1:]))
            return (max(1, min(n, ROW_CHUNK_BYTES // row_bytes)), *shape[1:])
        return (min(n, SAMPLE_CHUNK), *shape[1:])

    nan_filled = (*spec.series, *spec.fields, "measures", *spec.summary_fields,
                  "bitrock_germ", *(["friction_factor"] if "friction_factor" in data else []))
    crc = _checksums()
    encoding = {v: {"chunks": chunks(v), "_FillValue": np.nan, "compressors": crc}
                for v in nan_filled}
    encoding |= {v: {"chunks": chunks(v), "compressors": crc} for v in ("status", "failure")}
    encoding |= {v: {"compressors": crc} for v in ds.variables if v not in encoding}
    # compute=False writes the metadata and the in-memory variables, never the lazy rows
    ds.to_zarr(path, mode="w-", encoding=encoding, consolidated=False, compute=False)
