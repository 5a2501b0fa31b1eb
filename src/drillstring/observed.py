"""Measured bit-speed records for the identification (Section 4.5): reading, units, resampling.

Formats
-------
CSV : one header line naming the columns, then one row per sample; comma, semicolon or tab
    separated; lines starting with ``#`` are comments.  Two columns are needed, ``time`` and
    ``bit_speed`` (case-insensitive; a space may replace the underscore), each with its unit in
    brackets or parentheses, e.g. ``time [s],bit_speed [rpm]``.  Other columns are ignored.
NetCDF : variables (or coordinates) ``time`` and ``bit_speed``, 1-D along the same dimension,
    each with a ``units`` attribute; ``time`` may be "s" or "seconds since ...".

Units: time in s, ms, min or h; bit speed in rad/s, rpm (rev/min, 1/min), rev/s (Hz) or deg/s.
A column without a unit is taken in SI (s, rad/s) and the record says so (``assumed_units``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from drillstring.config import ConfigError

__all__ = ["ObservedRecord", "check_mean_speed", "on_model_grid", "read_observed"]

TIME_UNITS = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "min": 60.0,
              "minute": 60.0, "minutes": 60.0, "h": 3600.0, "hour": 3600.0, "hours": 3600.0}
SPEED_UNITS = {"rad/s": 1.0, "rad s-1": 1.0, "rad.s-1": 1.0, "rad/sec": 1.0,
               "rpm": 2 * np.pi / 60, "rev/min": 2 * np.pi / 60, "1/min": 2 * np.pi / 60,
               "rev/s": 2 * np.pi, "rps": 2 * np.pi, "hz": 2 * np.pi, "deg/s": np.pi / 180}
NAMES = {"time": "time", "bit_speed": "bit_speed"}


@dataclass(frozen=True)
class ObservedRecord:
    """A measured record in SI units: times t (s, strictly increasing) and bit speed (rad/s)."""

    time: NDArray
    bit_speed: NDArray
    source: str
    units: dict[str, str]
    assumed_units: list[str] = field(default_factory=list)


def _factor(unit: str | None, table: dict[str, float], what: str, path: Path) -> float:
    if unit is None:
        return 1.0
    key = unit.strip().lower()
    if key not in table:
        raise ConfigError(f"{path}: unknown {what} unit {unit!r}; expected one of "
                          f"{', '.join(sorted(set(table)))}")
    return table[key]


def _header(cell: str) -> tuple[str, str | None]:
    m = re.fullmatch(r"\s*([^\[\(]*?)\s*(?:[\[\(]\s*([^\]\)]*?)\s*[\]\)])?\s*", cell)
    name = (m.group(1) if m else cell).strip().lower().replace(" ", "_")
    return name, (m.group(2) if m else None) or None


def _read_csv(path: Path) -> tuple[NDArray, NDArray, str | None, str | None]:
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and
             not ln.lstrip().startswith("#")]
    if len(lines) < 3:
        raise ConfigError(f"{path}: a header line and at least two samples are needed")
    sep = max((",", ";", "\t"), key=lines[0].count)
    cols = [_header(c) for c in lines[0].split(sep)]
    names = [c[0] for c in cols]
    missing = [n for n in NAMES if n not in names]
    if missing:
        raise ConfigError(f"{path}: missing column(s) {', '.join(missing)}; the header must "
                          f"name 'time [s]' and 'bit_speed [rad/s or rpm]' (found: "
                          f"{', '.join(names)})")
    i_t, i_w = names.index("time"), names.index("bit_speed")
    try:
        rows = np.array([[float(r.split(sep)[i_t]), float(r.split(sep)[i_w])]
                         for r in lines[1:]])
    except (ValueError, IndexError) as err:
        raise ConfigError(f"{path}: unreadable data row ({err})") from None
    return rows[:, 0], rows[:, 1], cols[i_t][1], cols[i_w][1]


def _read_netcdf(path: Path) -> tuple[NDArray, NDArray, str | None, str | None]:
    import xarray as xr

    with xr.open_dataset(path, decode_times=False) as ds:
        missing = [n for n in NAMES if n not in ds.variables]
        if missing:
            raise ConfigError(f"{path}: missing variable(s) {', '.join(missing)}; need 'time' "
                              "and 'bit_speed' with units attributes")
        t, w = ds["time"], ds["bit_speed"]
        if w.ndim != 1 or t.ndim != 1 or w.sizes != t.sizes:
            raise ConfigError(f"{path}: 'bit_speed' must be 1-D along the dimension of 'time'")
        t_unit = t.attrs.get("units")
        if t_unit is not None and " since " in t_unit:
            t_unit = t_unit.split(" since ")[0]
        return (t.values.astype(float), w.values.astype(float), t_unit,
                w.attrs.get("units"))


def read_observed(path: str | Path) -> ObservedRecord:
    """Read a measured bit-speed record (CSV or NetCDF, see the module docstring) into SI
    units.

    Raises
    ------
    ConfigError : missing file or columns, unknown units, non-finite values, times not
        strictly increasing.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"--observed: file not found: {p}")
    reader = _read_netcdf if p.suffix.lower() in (".nc", ".nc4", ".netcdf") else _read_csv
    t, w, t_unit, w_unit = reader(p)
    assumed = [f"{n} in {u}" for n, unit, u in (("time", t_unit, "s"),
                                                ("bit_speed", w_unit, "rad/s")) if unit is None]
    t = t * _factor(t_unit, TIME_UNITS, "time", p)
    w = w * _factor(w_unit, SPEED_UNITS, "bit-speed", p)
    bad = int(np.sum(~np.isfinite(t) | ~np.isfinite(w)))
    if bad:
        raise ConfigError(f"{p}: {bad} sample(s) hold NaN or infinite values")
    if t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise ConfigError(f"{p}: the times must be strictly increasing")
    return ObservedRecord(t, w, str(p), {"time": t_unit or "s", "bit_speed": w_unit or "rad/s"},
                          assumed)


def on_model_grid(record: ObservedRecord, t_grid: NDArray, f_max: float) -> NDArray:
    """The record resampled on the model's output times ``t_grid`` (s): box averages over each
    output interval when the record is finer (an anti-aliasing filter, exact for the running
    integral), linear interpolation otherwise.

    Raises
    ------
    ConfigError : ``t_grid`` is not inside the record, or the record is sampled too coarsely
        for the band (Δt must be below 1/(2 f_max)).
    """
    t, x = record.time, record.bit_speed
    tol = 1e-9 * (t[-1] - t[0])
    if t_grid[0] < t[0] - tol or t_grid[-1] > t[-1] + tol:
        raise ConfigError(f"--observed: the window [{t_grid[0]:g}, {t_grid[-1]:g}] s is "
                          f"outside the record [{t[0]:g}, {t[-1]:g}] s (choose it with "
                          "--observed-window)")
    dt_rec = float(np.max(np.diff(t)))
    if dt_rec >= 0.5 / f_max:
        raise ConfigError(f"--observed: the record is sampled every {dt_rec:g} s, too coarsely "
                          f"for the band up to {f_max:g} Hz (needs < {0.5 / f_max:g} s)")
    dt = float(np.median(np.diff(t_grid)))
    if float(np.median(np.diff(t))) >= dt / 2:
        return np.interp(t_grid, t, x)
    running = np.concatenate([[0.0], np.cumsum(np.diff(t) * (x[1:] + x[:-1]) / 2)])
    lo = np.clip(t_grid - dt / 2, t[0], t[-1])
    hi = np.clip(t_grid + dt / 2, t[0], t[-1])
    return (np.interp(hi, t, running) - np.interp(lo, t, running)) / (hi - lo)


def check_mean_speed(bit_speed: NDArray, top_speed: float, tolerance: float = 0.2) -> float:
    """The mean bit speed must equal the top speed Ω (rad/s) on average (the string cannot wind
    up indefinitely); a large mismatch is a unit error (rpm read as rad/s) or the wrong --rpm.
    Returns the ratio of the means."""
    ratio = float(np.mean(bit_speed) / top_speed)
    if abs(ratio - 1.0) > tolerance:
        raise ConfigError(f"--observed: mean bit speed {np.mean(bit_speed):.4g} rad/s is "
                          f"{ratio:.3g} x the model's top speed {top_speed:.4g} rad/s; check "
                          "the units of the bit_speed column (rad/s or rpm) and --rpm")
    return ratio
