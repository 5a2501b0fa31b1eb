"""The integrity of Monte Carlo stores: ``drillstring verify`` (:func:`verify_store`).

>>> import tempfile
>>> from pathlib import Path
>>> import drillstring as dst
>>> cfg = dst.with_overrides(dst.axial_torsional_config(),
...                          ["simulation.t_end=2.0", "simulation.window=[1.0, 2.0]"])
>>> store = Path(tempfile.mkdtemp()) / "mc.zarr"
>>> _ = dst.monte_carlo(cfg, samples=2, delta_bitrock=0.01, out=store, workers=1)
>>> check = dst.verify_store(store)
>>> check.clean, check.checksums, check.damaged_samples
(True, True, [])
"""

from __future__ import annotations

from pathlib import Path

from drillstring.api.records import Record

__all__ = ["VerifyResult", "verify_store"]


class VerifyResult(Record):
    """What :func:`verify_store` found (``drillstring verify --json`` prints it).

    Attributes
    ----------
    store : the store.
    format_version, format : its format and what that format holds
        (:data:`drillstring.stochastic.store.FORMATS`).
    checksums : whether its chunks carry checksums (format 2 and later; older stores are
        checked only for chunks that cannot be decoded).
    n_samples : realisations the store holds room for.
    arrays, chunks_read : arrays of the store and chunks read (every one).
    clean : no damage found.
    damaged_samples : indices of the damaged realisations (a resume recomputes them).
    damaged_arrays : damaged arrays that are not per realisation (a resume rewrites them from
        the deterministic response).
    damage : one entry per damaged chunk: array, chunk coordinates, realisations (first,
        last; None for an array not per realisation) and reason.
    writer : who holds the store's lock now (a run filling it), or None.
    """

    store: str
    format_version: int
    format: str
    checksums: bool
    n_samples: int
    arrays: int
    chunks_read: int
    clean: bool
    damaged_samples: list[int]
    damaged_arrays: list[str]
    damage: list[dict]
    writer: str | None
    _shown = ("store", "format_version", "clean", "damaged_samples", "damaged_arrays")


def verify_store(store: str | Path) -> VerifyResult:
    """Read every chunk of every array of a Monte Carlo store (one at a time) and report the
    damaged realisations by index: chunks whose checksum does not match or that cannot be
    decoded, series chunks missing or empty where realisations are flagged done.  The store is
    only read (a run may be filling it meanwhile: ``writer`` names it).

    Raises ConfigError when ``store`` is not a store, StoreFormatError for a store of a newer
    format, DamagedStoreError when its metadata cannot be read."""
    from drillstring.stochastic.integrity import scan_store
    from drillstring.stochastic.lock import Lock, describe, store_lock_path

    scan = scan_store(store)
    holder = Lock(store_lock_path(store), "")._read()
    return VerifyResult.from_dict({**scan.to_dict(),
                                   "writer": describe(holder) if holder else None})
