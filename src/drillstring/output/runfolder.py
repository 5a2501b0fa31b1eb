"""The run-folder convention: what every analysis command writes beside its results.

A *run folder* is the directory a command writes its results into (``--out DIR``).  Besides
its own files (``summary.json``, ``grid.json``, figures ...) every command writes:

``run.json``
    provenance, one JSON object with the keys of :data:`RUN_KEYS`:
    ``schema`` ("drillstring-run/1"), ``command`` (e.g. "simulate"), ``argv`` (the command
    line, a list of strings; for a result saved from Python, one string: the call, e.g.
    ``drillstring.simulate(t_end=20.0)``), ``model`` ("3d", "full" or "axial-torsional"),
    ``defaults`` (the name of the configuration the values are compared with: "thesis" for
    :class:`Config` (Appendix F) or "axial-torsional" for :func:`axial_torsional_config`
    (Table 4.1)), ``drillstring_version``,
    ``python_version``, ``date_utc`` (start, ISO 8601), ``wall_time_s``, ``seed`` (an int, or
    null for a deterministic run), ``results`` (the main result files, relative names) and
    ``extra`` (anything else the command wants to record, an object) and ``warnings`` (the
    implausible inputs run anyway with ``--allow-implausible`` and the resolution warnings
    of the time step, one string each; empty for a run without any).
``config.toml``
    the complete configuration the command used (``Config.to_toml()``).

A run folder has one writer at a time: every ``save`` holds its lock
(:func:`run_folder_lock`, the file ``.drillstring.lock`` in the folder) while it writes, so
two commands given the same ``--out`` never mix their files; the second waits up to
:data:`RUN_FOLDER_WAIT_S` for the first to finish writing, then is refused with one line
naming it.

:mod:`drillstring.output.report` reads only these two files plus the JSON results and PNG figures
it finds, so that a new command that follows this convention gets a report for free.
"""

from __future__ import annotations

import functools
import json
import platform
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from drillstring import __version__
from drillstring.config import Config, axial_torsional_config

__all__ = ["CONFIG_FILE", "DEFAULTS", "LOCK_FILE", "RUN_FILE", "RUN_FOLDER_WAIT_S", "RUN_KEYS",
           "SCHEMA", "default_config_for", "locked", "read_run", "run_folder_lock", "run_record",
           "write_run"]

RUN_FILE = "run.json"
CONFIG_FILE = "config.toml"
SCHEMA = "drillstring-run/1"
RUN_KEYS = ("schema", "command", "argv", "model", "defaults", "drillstring_version",
            "python_version", "date_utc", "wall_time_s", "seed", "results", "extra",
            "warnings")

LOCK_FILE = ".drillstring.lock"
#: Seconds a command waits for another one to finish writing the same run folder.
RUN_FOLDER_WAIT_S = 60.0


def run_folder_lock(directory: str | Path):
    """The lock of a run folder (a context manager; re-entrant within a process), see
    :mod:`drillstring.stochastic.lock`."""
    from drillstring.stochastic.lock import Lock

    d = Path(directory)
    return Lock(d / LOCK_FILE, f"run folder {d}", wait=RUN_FOLDER_WAIT_S)


def locked(save: Callable) -> Callable:
    """Decorate ``save(result, out_dir, ...)`` to hold the lock of ``out_dir`` meanwhile."""
    @functools.wraps(save)
    def wrapper(result, out_dir, *args, **kwargs):
        with run_folder_lock(out_dir):
            return save(result, out_dir, *args, **kwargs)
    return wrapper


# name in run.json "defaults" -> the configuration whose values count as the default ones
DEFAULTS: dict[str, Callable[[], Config]] = {"thesis": Config,
                                              "axial-torsional": axial_torsional_config}


def default_config_for(name: str | None, model: str | None = None) -> Config:
    """The reference configuration of a run: ``defaults`` of its ``run.json``; failing that,
    the axial-torsional case for the axial-torsional model and the thesis case otherwise."""
    if name not in DEFAULTS:
        name = "axial-torsional" if model == "axial-torsional" else "thesis"
    return DEFAULTS[name]()


def run_record(*, command: str, argv: list[str], model: str | None, defaults: str,
               started: float, seed: int | None = None, results: list[str] | None = None,
               extra: dict[str, Any] | None = None,
               wall_time_s: float | None = None,
               warnings: list[str] | None = None) -> dict[str, Any]:
    """The ``run.json`` object. ``started`` is the start time (``time.time()``); the wall time
    is measured up to now unless given."""
    if defaults not in DEFAULTS:
        raise ValueError(f"defaults must be one of {', '.join(DEFAULTS)}, got {defaults!r}")
    return {
        "schema": SCHEMA, "command": command, "argv": list(argv), "model": model,
        "defaults": defaults, "drillstring_version": __version__,
        "python_version": platform.python_version(),
        "date_utc": datetime.fromtimestamp(started, UTC).isoformat(timespec="seconds"),
        "wall_time_s": round(time.time() - started if wall_time_s is None else wall_time_s, 3),
        "seed": seed, "results": list(results or []), "extra": dict(extra or {}),
        "warnings": list(warnings or []),
    }


def write_run(directory: str | Path, *, config: Config | None, **record: Any) -> Path:
    """Write ``run.json`` (the keyword arguments of :func:`run_record`) and, when ``config``
    is given, ``config.toml`` into ``directory``."""
    info = run_record(**record)
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    if config is not None:
        (d / CONFIG_FILE).write_text(config.to_toml())
    path = d / RUN_FILE
    path.write_text(json.dumps(info, indent=2, default=str) + "\n")
    return path


def read_run(directory: str | Path) -> dict[str, Any]:
    """The ``run.json`` of a run folder ({} when there is none or it is not valid JSON)."""
    p = Path(directory) / RUN_FILE
    try:
        out = json.loads(p.read_text())
    except (OSError, ValueError):
        return {}
    return out if isinstance(out, dict) else {}
