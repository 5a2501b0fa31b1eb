"""Records: groups of named values that print as the JSON objects of the command line.

The ensembles and studies return nested results (an identification holds its calibration, one
record per candidate and per experiment; an optimisation one record per grid point).  A
:class:`Record` is one such group: its attributes are the keys of the JSON object the command
writes, set in the same order, so that ``to_json()`` prints exactly what the command prints
and a Python caller reads ``result.calibration.by_n_red.temperature`` instead of
``summary["calibration"]["by_n_red"]["temperature"]``.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar, Self

import numpy as np

from drillstring.api.result import Provenance, Result, python_call, write_run_folder
from drillstring.output.runfolder import locked

__all__ = ["Record", "call_text", "write_folder"]


class Record(Result):
    """Named values in the order of the JSON object they print as.

    A subclass documents its attributes (class annotations; those that some results lack
    default to None at class level and are left out of the JSON when absent) and declares

    ``_records``
        attribute -> Record subclass, for a value that is a mapping or a list of mappings;
    ``_record_maps``
        attribute -> Record subclass, for a mapping name -> mapping (e.g. one per measure);
    ``_arrays``
        attributes held as NumPy arrays (lists of numbers in the JSON);
    ``_keys``
        attribute -> JSON key, where the key is not an identifier;
    ``_extra``
        attributes that are not part of the JSON (configuration, arrays for the figures);
    ``_shown``
        the attributes ``repr`` shows (default: every JSON attribute).
    """

    _records: ClassVar[dict[str, type[Record]]] = {}
    _record_maps: ClassVar[dict[str, type[Record]]] = {}
    _arrays: ClassVar[frozenset[str]] = frozenset()
    _keys: ClassVar[dict[str, str]] = {}
    _extra: ClassVar[frozenset[str]] = frozenset()
    _shown: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], /, **extra: Any) -> Self:
        """The record of a JSON-ready mapping (nested mappings become their records), with the
        non-JSON attributes ``extra``."""
        obj = cls.__new__(cls)
        names = {key: attr for attr, key in cls._keys.items()}
        for key, value in values.items():
            name = names.get(key, key)
            setattr(obj, name, cls._convert(name, value))
        for name, value in extra.items():
            setattr(obj, name, value)
        return obj

    @classmethod
    def _convert(cls, name: str, value: Any) -> Any:
        if value is None:
            return None
        if name in cls._records:
            sub = cls._records[name]
            return [sub.from_dict(v) for v in value] if isinstance(value, list) \
                else sub.from_dict(value)
        if name in cls._record_maps:
            sub = cls._record_maps[name]
            return {k: sub.from_dict(v) for k, v in value.items()}
        if name in cls._arrays:
            return np.asarray(value)
        return value

    def to_dict(self) -> dict:
        """The JSON object: the attributes in their order, nested records as mappings."""
        return {self._keys.get(k, k): _plain(v) for k, v in vars(self).items()
                if not k.startswith("_") and k not in self._extra}

    def _repr_fields(self) -> dict:
        names = self._shown or [k for k in vars(self)
                                if not k.startswith("_") and k not in self._extra]
        return {k: getattr(self, k) for k in names if k in vars(self)}


def _plain(value: Any) -> Any:
    """Records, dataclasses and containers of them as plain mappings and lists (NumPy values
    are left to :func:`drillstring.api.result.jsonable`)."""
    if isinstance(value, Result):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def call_text(function: Callable, config_given: bool, values: Mapping[str, Any]) -> str:
    """The text of a call of ``function`` for ``run.json`` (``drillstring.identify(config,
    samples=20)``): the options of ``values`` (its arguments) that differ from their
    defaults; the configuration itself is in ``config.toml``."""
    options = {}
    for name, p in inspect.signature(function).parameters.items():
        if name in ("config", "progress", "client", "provenance") or name not in values:
            continue
        v = values[name]
        try:
            if p.default is not inspect.Parameter.empty and bool(v == p.default):
                continue
        except (TypeError, ValueError):   # e.g. an array
            pass
        options[name] = str(v) if isinstance(v, Path) else v
    return python_call(function.__name__, config_given, **options)


@locked
def write_folder(result: Result, out_dir: str | Path, json_name: str, *, plot: bool,
                 report: bool, provenance: Provenance | None, model: str, defaults: str,
                 seed: int | None = None, extra: dict[str, Any] | None = None,
                 data: Sequence[tuple[str, Callable[[Path], Any]]] = ()) -> list[Path]:
    """Write a result's run folder as its command does: ``json_name`` (``to_json()``), the
    files of ``data`` (name, writer), the figures (``plot``), then ``run.json`` and
    ``config.toml`` (and, with ``report``, ``report.html``); ``provenance`` replaces the
    result's record of its call.  Returns the paths written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / json_name
    path.write_text(result.to_json() + "\n")
    written = [path]
    for name, write in data:
        write(out / name)
        written.append(out / name)
    if plot:
        written += result.plot(out)
    written += write_run_folder(out, provenance or result._provenance, model=model,
                                defaults=defaults, config=result.config, results=[json_name],
                                seed=seed, extra=extra, report=report)
    return written
