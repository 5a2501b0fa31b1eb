"""The integrity of a Monte Carlo store: every chunk read and checked, damaged realisations
named (``drillstring verify``), and repaired by recomputing them.

A chunk is *damaged* when it cannot be read: its CRC-32C checksum does not match (stores of
format 2, :mod:`drillstring.stochastic.store`), it cannot be decoded (format 1 stores, which
have no checksums: random bytes of the right length go unnoticed there), or reading it fails.
Two more faults are found without checksums: a series chunk file missing while realisations
in it are flagged done, and a realisation flagged done whose series hold no value (what two
writers interleaving their chunks would leave).  A damaged chunk of a per-realisation array
damages the realisations it holds; a damaged chunk of the deterministic response or of a
coordinate damages no realisation (a resume rewrites it from the deterministic run).

:func:`repair` makes a store resumable again: the damaged realisations are flagged pending
(their damaged chunks cleared), so the runner recomputes them with their own seeds (the same
numbers); the damaged arrays that are not per realisation are rewritten.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drillstring.stochastic.adapters import spec_of
from drillstring.stochastic.lock import StoreError
from drillstring.stochastic.store import (
    DONE,
    FORMATS,
    NO_FAILURE,
    PENDING,
    DamagedStoreError,
    _cause,
    format_version,
    is_store,
    ranges,
)

__all__ = ["Damage", "Scan", "open_group", "repair", "scan_store"]


@dataclass(frozen=True)
class Damage:
    """One damaged chunk (or row): its array, chunk coordinates, the realisations it holds
    (first, last; None for an array that is not per realisation) and why."""

    array: str
    chunk: tuple[int, ...]
    samples: tuple[int, int] | None
    reason: str


@dataclass
class Scan:
    """What :func:`scan_store` found."""

    store: Path
    format_version: int
    n_samples: int
    arrays: int
    chunks_read: int
    damage: list[Damage] = field(default_factory=list)

    @property
    def checksums(self) -> bool:
        return self.format_version >= 2

    @property
    def damaged_samples(self) -> np.ndarray:
        idx = [np.arange(d.samples[0], d.samples[1] + 1) for d in self.damage if d.samples]
        return np.unique(np.concatenate(idx)) if idx else np.zeros(0, dtype=int)

    @property
    def damaged_arrays(self) -> list[str]:
        """Damaged arrays that are not per realisation (deterministic response, coords)."""
        return sorted({d.array for d in self.damage if d.samples is None})

    @property
    def clean(self) -> bool:
        return not self.damage

    def summary(self) -> str:
        """One line: what is damaged."""
        if self.clean:
            return f"store {self.store}: clean ({self.chunks_read} chunks read)"
        parts = []
        d = self.damaged_samples
        if d.size:
            parts.append(f"{d.size} damaged realisations ({ranges(d)})")
        if self.damaged_arrays:
            parts.append("damaged " + ", ".join(self.damaged_arrays))
        return f"store {self.store}: " + "; ".join(parts)

    def to_dict(self) -> dict:
        return {"store": str(self.store), "format_version": self.format_version,
                "format": FORMATS.get(self.format_version, "?"),
                "checksums": self.checksums, "n_samples": self.n_samples,
                "arrays": self.arrays, "chunks_read": self.chunks_read, "clean": self.clean,
                "damaged_samples": [int(i) for i in self.damaged_samples],
                "damaged_arrays": self.damaged_arrays,
                "damage": [{"array": x.array, "chunk": list(x.chunk),
                            "samples": None if x.samples is None else list(x.samples),
                            "reason": x.reason} for x in self.damage]}


def _spans(arr, coords: tuple[int, ...]) -> tuple[slice, ...]:
    return tuple(slice(c * s, min((c + 1) * s, n))
                 for c, s, n in zip(coords, arr.chunks, arr.shape, strict=True))


def _chunks(arr):
    return itertools.product(*(range(n) for n in arr.cdata_shape))


def open_group(path: Path, mode: str = "r"):
    import zarr

    if not path.exists():
        raise StoreError(f"store not found: {path}")
    if not is_store(path):
        raise StoreError(f"{path} is not a Monte Carlo store (no zarr.json)")
    try:
        group = zarr.open_group(str(path), mode=mode)
        arrays = dict(group.arrays())
    except Exception as err:
        raise DamagedStoreError(f"store {path}: its metadata cannot be read: {_cause(err)}",
                                hint="the store cannot be repaired; compute it again") from None
    if "status" not in arrays:
        raise StoreError(f"{path} is not a Monte Carlo store (no status flags)")
    return group, arrays


def _per_sample(arr) -> bool:
    dims = getattr(arr.metadata, "dimension_names", None) or ()
    return bool(dims) and dims[0] == "sample"


def scan_store(path: str | Path) -> Scan:
    """Read every chunk of every array of the store at ``path`` (one chunk in memory at a
    time) and return what is damaged."""
    p = Path(path)
    group, arrays = open_group(p)
    version = format_version(group.attrs, p)
    spec = spec_of(group)
    status_arr = arrays["status"]
    n = status_arr.shape[0]
    status = np.full(n, -1, dtype=np.int16)   # -1: unknown (its chunk is damaged)
    scan = Scan(p, version, n, len(arrays), 0)
    for name in ["status", *sorted(set(arrays) - {"status"})]:
        arr, sample = arrays[name], name != "sample" and _per_sample(arrays[name])
        series = name in spec.series or name in spec.fields
        for coords in _chunks(arr):
            sel = _spans(arr, coords)
            rows = (sel[0].start, sel[0].stop - 1) if sample else None
            scan.chunks_read += 1
            try:
                block = np.asarray(arr[sel])
            except Exception as err:
                scan.damage.append(Damage(name, coords, rows, _cause(err)))
                continue
            if name == "status":
                status[sel[0]] = block
            if not series:
                continue
            done = status[sel[0]] == DONE
            if not done.any():
                continue
            key = arr.metadata.encode_chunk_key(coords)
            if not (p / name / key).exists():
                scan.damage.append(Damage(name, coords, rows, "chunk file missing while its "
                                          "realisations are flagged done"))
                continue
            empty = np.all(np.isnan(block.reshape(block.shape[0], -1)), axis=1) & done
            for j in np.flatnonzero(empty):
                i = sel[0].start + int(j)
                scan.damage.append(Damage(name, coords, (i, i), "flagged done but holds "
                                          "no values"))
    return scan


def _rewrite_flags(arr, damaged: np.ndarray, fill: int) -> None:
    """Write ``arr`` (a per-sample flag) whole: its readable chunks, its damaged chunks as
    ``fill``, and ``fill`` at the damaged realisations."""
    values = np.full(arr.shape, fill, dtype=arr.dtype)
    for coords in _chunks(arr):
        sel = _spans(arr, coords)
        try:
            values[sel] = arr[sel]
        except Exception:   # damaged: its realisations are in ``damaged``
            pass
    values[damaged] = fill
    arr[...] = values


def repair(path: str | Path, scan: Scan,
           deterministic: Callable[[], object] | None = None) -> None:
    """Make the store resumable after :func:`scan_store` found ``scan``: the damaged
    realisations flagged pending with no failure (status written first, so a kill during the
    repair leaves them pending), their damaged chunks cleared to the fill value (whole chunks,
    never read), their failure reasons dropped; the damaged arrays that are not per
    realisation rewritten from ``deterministic()`` (the deterministic response's Dataset)."""
    p = Path(path)
    group, arrays = open_group(p, "r+")
    damaged = scan.damaged_samples
    if damaged.size:
        _rewrite_flags(arrays["status"], damaged, PENDING)
        _rewrite_flags(arrays["failure"], damaged, NO_FAILURE)
        for d in scan.damage:
            arr = arrays[d.array]
            if d.samples is not None and d.array not in ("status", "failure"):
                if d.samples[0] == d.samples[1] and arr.chunks[0] > 1:
                    continue   # a row flagged done without values: its chunk is readable
                arr[_spans(arr, d.chunk)] = arr.metadata.fill_value
        failures = json.loads(group.attrs.get("failures", "{}"))
        gone = {str(i) for i in damaged}
        group.attrs["failures"] = json.dumps({k: v for k, v in failures.items()
                                              if k not in gone})
    if scan.damaged_arrays:
        if deterministic is None:
            raise DamagedStoreError(f"{scan.summary()}: the deterministic response is needed "
                                    "to rewrite them")
        det = deterministic()
        for name in scan.damaged_arrays:
            arrays[name][...] = _original(name, det, group)


def _original(name: str, det, group) -> np.ndarray:
    """What the array ``name`` (not per realisation) of a store holds, from its
    deterministic response ``det``."""
    if name.startswith("deterministic_"):
        return det[name.removeprefix("deterministic_")].values
    if name == "sample":
        return np.arange(group["status"].shape[0])
    if name == "measure":
        return np.array(list(spec_of(group).summary), dtype=object)
    if name in det.variables:   # time, position, clearance
        return det[name].values
    raise DamagedStoreError(f"store: the array {name} is damaged and cannot be rewritten")

