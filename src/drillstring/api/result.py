"""What every analysis result shares: named attributes, a short repr, JSON, and the
provenance written into a run folder."""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Provenance", "Result", "jsonable", "python_call", "write_run_folder"]


def jsonable(value: Any) -> Any:
    """``value`` with NumPy scalars and arrays, paths and non-finite floats made JSON-safe
    (NaN and inf become None, as in the command line's JSON)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


@dataclass(frozen=True)
class Provenance:
    """Where a result came from: what a run folder's ``run.json`` records of the call.

    Attributes
    ----------
    command : str
        The analysis, as the command line names it (``"modes"``, ``"simulate"``, ...); the
        report picks its headline table from it.
    argv : list of str
        The command line, or, for a call from Python, one string: the call itself
        (``drillstring.simulate(t_end=20.0)``).
    started : float
        Start of the analysis, ``time.time()``.
    wall_time_s : float or None
        Its duration, s (None: measured up to the moment the folder is written, as the
        command line does).
    warnings : list of str
        The implausible inputs run anyway (``allow_implausible``, ``--allow-implausible``)
        and the resolution warnings, one line each.
    """

    command: str
    argv: list[str] = field(default_factory=list)
    started: float = field(default_factory=time.time)
    wall_time_s: float | None = None
    warnings: list[str] = field(default_factory=list)

    @classmethod
    def of_call(cls, command: str, call: str, started: float,
                warnings: list[str] | None = None) -> Provenance:
        """The provenance of a Python call that began at ``started`` and ends now."""
        return cls(command=command, argv=[call], started=started,
                   wall_time_s=time.time() - started, warnings=list(warnings or []))

    def with_warnings(self, more: list[str]) -> Provenance:
        """This provenance with the warnings ``more`` added (each once, in order)."""
        merged = list(dict.fromkeys([*self.warnings, *more]))
        return self if merged == self.warnings else replace(self, warnings=merged)


def python_call(function: str, config_given: bool, **options: Any) -> str:
    """The text of a call, e.g. ``drillstring.simulate(config, t_end=20.0)``: the options
    that were given (not None, not empty); the configuration itself is in ``config.toml``."""
    args = ["config"] if config_given else []
    args += [f"{k}={v!r}" for k, v in options.items()
             if v is not None and not (isinstance(v, list | tuple) and not v)]
    return f"drillstring.{function}({', '.join(args)})"


def write_run_folder(out_dir: str | Path, provenance: Provenance, *, model: str | None,
                     defaults: str, config, results: list[str], seed: int | None = None,
                     extra: dict[str, Any] | None = None, report: bool = False) -> list[Path]:
    """Write ``run.json`` and ``config.toml`` (``drillstring.output.runfolder``) and, with
    ``report``, ``report.html`` (``drillstring.output.report.build_report()``) into
    ``out_dir``; returns the paths written."""
    from drillstring.output.runfolder import CONFIG_FILE, run_folder_lock, write_run

    out = Path(out_dir)
    with run_folder_lock(out):   # one writer at a time (re-entrant: a save holds it already)
        written = [write_run(out, command=provenance.command, argv=provenance.argv,
                             model=model, defaults=defaults, config=config,
                             started=provenance.started, wall_time_s=provenance.wall_time_s,
                             seed=seed, results=results, extra=extra,
                             warnings=provenance.warnings)]
        if config is not None:
            written.append(out / CONFIG_FILE)
        if report:
            from drillstring.output.report import build_report

            written.append(Path(build_report(out)))
    return written


class Result:
    """Base of the analysis results (scipy's ``OptimizeResult`` convention: attributes, not
    string-keyed dicts).  A subclass narrows ``to_dict()`` (the JSON content) where some
    attributes are not JSON (datasets, models) and, where the analysis has figures, defines
    ``plot(out_dir) -> list[Path]``."""

    def to_dict(self) -> dict:
        """The public attributes (override to leave out what is not JSON)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_")}

    def to_json(self, indent: int | None = 2) -> str:
        """The result as JSON text: what the command's ``--json`` prints."""
        return json.dumps(jsonable(self.to_dict()), indent=indent)

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={_short(v)}" for k, v in self._repr_fields().items())
        return f"{type(self).__name__}({fields})"

    def _repr_fields(self) -> dict:
        """The few attributes shown by ``repr`` (a subclass narrows them)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_")}


def _short(v: Any) -> str:
    if isinstance(v, np.ndarray):
        return f"<array {v.shape}>"
    if isinstance(v, dict | list | tuple) and len(v) > 4:
        return f"<{type(v).__name__} of {len(v)}>"
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."
