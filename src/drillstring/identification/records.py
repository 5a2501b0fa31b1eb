"""Measured records for the identification (Section 4.5): reading, units, resampling.

Formats
-------
CSV : one header line naming the columns, then one row per sample; comma, semicolon or tab
    separated; lines starting with ``#`` are comments.  The columns needed are ``time`` and
    every observed quantity (``bit_speed`` by default; ``rop``, ``weight_on_bit``,
    ``torque_on_bit`` when observed (``quantities``); case-insensitive, a space may replace the
    underscore), each with its unit in brackets or parentheses, e.g.
    ``time [s],bit_speed [rpm],weight_on_bit [kN]``.  Other columns are ignored.
NetCDF : variables (or coordinates) ``time`` and the observed quantities, 1-D along the same
    dimension, each with a ``units`` attribute; ``time`` may be "s" or "seconds since ...".

Units: time in s, ms, min or h; bit speed in rad/s, rpm (rev/min, 1/min), rev/s (Hz) or deg/s;
ROP in m/s, m/h, mm/s, ft/h; weight on bit in N, kN, lbf, klbf, kgf, tf; torque on bit in N m,
kN m, ft lbf, kft lbf (spaces, dots, hyphens and ``*`` inside a unit are ignored: ``N.m``,
``kNm``, ``ft-lbf``).  A column without a unit is taken in SI (s, rad/s, m/s, N, N m) and the
record says so (``assumed_units``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from drillstring.config import ConfigError

__all__ = ["UNITS", "ObservedRecord", "check_mean_speed", "on_model_grid", "read_observed"]

TIME_UNITS = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "min": 60.0,
              "minute": 60.0, "minutes": 60.0, "h": 3600.0, "hour": 3600.0, "hours": 3600.0}
SPEED_UNITS = {"rad/s": 1.0, "rad s-1": 1.0, "rad.s-1": 1.0, "rad/sec": 1.0,
               "rpm": 2 * np.pi / 60, "rev/min": 2 * np.pi / 60, "1/min": 2 * np.pi / 60,
               "rev/s": 2 * np.pi, "rps": 2 * np.pi, "hz": 2 * np.pi, "deg/s": np.pi / 180}
LBF, FT = 4.4482216152605, 0.3048
UNITS = {  # quantity -> (unit -> SI factor); SI unit first
    "bit_speed": SPEED_UNITS,
    "rop": {"m/s": 1.0, "m/h": 1 / 3600, "m/hr": 1 / 3600, "mm/s": 1e-3, "ft/h": FT / 3600,
            "ft/hr": FT / 3600},
    "weight_on_bit": {"N": 1.0, "kN": 1e3, "lbf": LBF, "klbf": 1e3 * LBF, "kgf": 9.80665,
                      "tf": 9806.65},
    "torque_on_bit": {"N m": 1.0, "kN m": 1e3, "ft lbf": FT * LBF, "lbf ft": FT * LBF,
                      "kft lbf": 1e3 * FT * LBF},
}
SI = {"bit_speed": "rad/s", "rop": "m/s", "weight_on_bit": "N", "torque_on_bit": "N m"}


@dataclass(frozen=True)
class ObservedRecord:
    """A measured record in SI units: times t (s, strictly increasing) and the series read
    (``series[q]``: bit speed in rad/s, ROP in m/s, WOB in N, TOB in N m)."""

    time: NDArray
    series: dict[str, NDArray]
    source: str
    units: dict[str, str]
    assumed_units: list[str] = field(default_factory=list)

    @property
    def bit_speed(self) -> NDArray:
        return self.series["bit_speed"]


def _squash(unit: str) -> str:
    return re.sub(r"[\s.*·\-]", "", unit.strip().lower())


def _factor(unit: str | None, table: dict[str, float], what: str, path: Path) -> float:
    if unit is None:
        return 1.0
    squashed = {_squash(k): v for k, v in table.items()}
    key = _squash(unit)
    if key not in squashed:
        raise ConfigError(f"{path}: unknown {what} unit {unit!r}; expected one of "
                          f"{', '.join(sorted(set(table)))}")
    return squashed[key]


def _header(cell: str) -> tuple[str, str | None]:
    m = re.fullmatch(r"\s*([^\[\(]*?)\s*(?:[\[\(]\s*([^\]\)]*?)\s*[\]\)])?\s*", cell)
    name = (m.group(1) if m else cell).strip().lower().replace(" ", "_")
    return name, (m.group(2) if m else None) or None


def _needed(quantities: tuple[str, ...]) -> str:
    return ", ".join(["'time [s]'"] + [f"'{q} [{SI[q]} or ...]'" for q in quantities])


def _read_csv(path: Path, quantities: tuple[str, ...]) -> tuple[dict, dict]:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: not a UTF-8 text file ({err.reason} at byte "
                          f"{err.start})") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and
             not ln.lstrip().startswith("#")]
    if len(lines) < 3:
        raise ConfigError(f"{path}: a header line and at least two samples are needed")
    sep = max((",", ";", "\t"), key=lines[0].count)
    cols = [_header(c) for c in lines[0].split(sep)]
    names = [c[0] for c in cols]
    wanted = ("time", *quantities)
    missing = [n for n in wanted if n not in names]
    if missing:
        raise ConfigError(f"{path}: missing column(s) {', '.join(missing)}; the header must "
                          f"name {_needed(quantities)} (found: {', '.join(names)})")
    idx = [names.index(n) for n in wanted]
    values = []
    for k, row in enumerate(lines[1:], start=1):
        cells = row.split(sep)
        try:
            values.append([float(cells[i]) for i in idx])
        except (ValueError, IndexError) as err:
            why = (f"{len(cells)} cells, {len(cols)} in the header" if isinstance(err, IndexError)
                   else str(err))
            shown = row if len(row) <= 60 else row[:57] + "..."
            raise ConfigError(f"{path}: unreadable data row {k} ({shown!r}): {why}") from None
    rows = np.array(values)
    return ({n: rows[:, k] for k, n in enumerate(wanted)},
            {n: cols[i][1] for n, i in zip(wanted, idx, strict=True)})


def _read_netcdf(path: Path, quantities: tuple[str, ...]) -> tuple[dict, dict]:
    import xarray as xr

    wanted = ("time", *quantities)
    with xr.open_dataset(path, decode_times=False) as ds:
        missing = [n for n in wanted if n not in ds.variables]
        if missing:
            raise ConfigError(f"{path}: missing variable(s) {', '.join(missing)}; need "
                              f"{', '.join(wanted)} with units attributes")
        t = ds["time"]
        for q in quantities:
            if ds[q].ndim != 1 or t.ndim != 1 or ds[q].sizes != t.sizes:
                raise ConfigError(f"{path}: '{q}' must be 1-D along the dimension of 'time'")
        units = {n: ds[n].attrs.get("units") for n in wanted}
        if units["time"] is not None and " since " in units["time"]:
            units["time"] = units["time"].split(" since ")[0]
        return {n: ds[n].values.astype(float) for n in wanted}, units


def read_observed(path: str | Path, quantities: tuple[str, ...] = ("bit_speed",)
                  ) -> ObservedRecord:
    """Read a measured record of the time and ``quantities`` (CSV or NetCDF, see the module
    docstring) into SI units.

    Raises
    ------
    ConfigError : missing file or columns, unknown units, non-finite values, times not
        strictly increasing.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"observed: file not found: {p}", parameter="observed")
    reader = _read_netcdf if p.suffix.lower() in (".nc", ".nc4", ".netcdf") else _read_csv
    values, units = reader(p, tuple(quantities))
    si = {"time": "s", **SI}
    assumed = [f"{n} in {si[n]}" for n, u in units.items() if u is None]
    with np.errstate(over="ignore", invalid="ignore"):   # overflows: refused just below
        t = values.pop("time") * _factor(units["time"], TIME_UNITS, "time", p)
        series = {q: x * _factor(units[q], UNITS[q], q.replace("_", "-"), p)
                  for q, x in values.items()}
    bad = int(np.sum(~np.isfinite(t) | ~np.all([np.isfinite(x) for x in series.values()],
                                               axis=0)))
    if bad:
        raise ConfigError(f"{p}: {bad} sample(s) hold NaN or infinite values")
    if t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise ConfigError(f"{p}: the times must be strictly increasing")
    return ObservedRecord(t, series, str(p), {n: u or si[n] for n, u in units.items()},
                          assumed)


def on_model_grid(record: ObservedRecord, t_grid: NDArray, f_max: float,
                  quantity: str = "bit_speed") -> NDArray:
    """The series ``quantity`` of the record resampled on the model's output times ``t_grid``
    (s): box averages over each output interval when the record is finer (an anti-aliasing
    filter, exact for the running integral), linear interpolation otherwise.

    Raises
    ------
    ConfigError : ``t_grid`` is not inside the record, or the record is sampled too coarsely
        for the band (Δt must be below 1/(2 f_max)).
    """
    t, x = record.time, record.series[quantity]
    tol = 1e-9 * (t[-1] - t[0])
    if t_grid[0] < t[0] - tol or t_grid[-1] > t[-1] + tol:
        raise ConfigError(f"observed_window: the window [{t_grid[0]:g}, {t_grid[-1]:g}] s is "
                          f"outside the record [{t[0]:g}, {t[-1]:g}] s of {record.source}",
                          parameter="observed_window")
    dt_rec = float(np.max(np.diff(t)))
    if dt_rec >= 0.5 / f_max:
        raise ConfigError(f"observed: the record {record.source} is sampled every {dt_rec:g} s, "
                          f"too coarsely for the band up to {f_max:g} Hz (needs < "
                          f"{0.5 / f_max:g} s)", parameter="observed")
    dt = float(np.median(np.diff(t_grid)))
    if float(np.median(np.diff(t))) >= dt / 2:
        return np.interp(t_grid, t, x)
    running = np.concatenate([[0.0], np.cumsum(np.diff(t) * (x[1:] + x[:-1]) / 2)])
    lo = np.clip(t_grid - dt / 2, t[0], t[-1])
    hi = np.clip(t_grid + dt / 2, t[0], t[-1])
    return (np.interp(hi, t, running) - np.interp(lo, t, running)) / (hi - lo)


def check_mean_speed(bit_speed: NDArray, top_speed: float, tolerance: float = 0.2) -> float:
    """The mean bit speed must equal the top speed Ω (rad/s) on average (the string cannot wind
    up indefinitely); a large mismatch is a unit error (rpm read as rad/s) or the wrong top
    speed.
    Returns the ratio of the means."""
    ratio = float(np.mean(bit_speed) / top_speed)
    if abs(ratio - 1.0) > tolerance:
        raise ConfigError(f"observed: mean bit speed {np.mean(bit_speed):.4g} rad/s is "
                          f"{ratio:.3g} x the model's top speed {top_speed:.4g} rad/s; check "
                          "the units of the bit_speed column (rad/s or rpm) and the top speed "
                          "(operation.top_speed_hz)", parameter="observed")
    return ratio
