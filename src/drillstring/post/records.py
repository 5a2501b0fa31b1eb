"""Measured (or simulated) records: reading CSV and NetCDF files into SI units, in chunks.

A record is the time and some of the bit speed ω_bit, the top (surface) speed Ω, the torque on
bit TOB, the weight on bit WOB and the rate of penetration ROP.  It is read by
:func:`read_record` into a :class:`MeasuredRecord`, the input of ``drillstring analyze``
(:mod:`drillstring.post.analysis`), of the identification (Section 4.5,
:mod:`drillstring.identification.records`) and of the calibration of a bit-rock law.

Formats
-------
CSV : one header line naming the columns, then one row per sample; comma, semicolon or tab
    separated; lines starting with ``#`` and blank lines are skipped.  A column is named by its
    quantity (``time``, ``bit_speed``, ``top_speed``, ``torque_on_bit``, ``weight_on_bit``,
    ``rop``; case-insensitive, a space may replace an underscore; ``wob``, ``tob`` accepted) and
    its unit, either in brackets or parentheses (``bit_speed [rpm]``, ``weight_on_bit (kN)``)
    or as a suffix (``time_s``, ``bit_speed_rpm``, ``top_speed_rad_s``, ``torque_on_bit_n_m``,
    ``weight_on_bit_kn``, ``rop_m_h``: the unit with ``/``, spaces and dots written as ``_``).
    Other columns are ignored.  The file is read in blocks of rows (``chunk_rows``), keeping
    only the columns asked for and, with ``window``, only the rows inside it: a record larger
    than memory can be read when its window and columns fit.
NetCDF : variables (or coordinates) ``time`` and the quantities, 1-D along the same
    dimension, each with a ``units`` attribute; ``time`` may be "s" or "seconds since ...".
    A ``response.nc`` written by ``drillstring simulate`` is a record: its constant top
    speed is the attribute ``top_speed_rad_s``, its ``rop`` the bit's axial speed.  Only the
    window's slice of each variable is loaded.

Units: time in s, ms, min or h; bit and top speed in rad/s, rpm (rev/min, 1/min), rev/s (Hz)
or deg/s; ROP in m/s, m/h, mm/s, ft/h; weight on bit in N, kN, lbf, klbf, kgf, tf; torque on
bit in N m, kN m, ft lbf, kft lbf (spaces, dots, hyphens and ``*`` inside a unit are ignored:
``N.m``, ``kNm``, ``ft-lbf``).  A column without a unit is taken in SI (s, rad/s, m/s, N, N m)
and the record says so (``assumed_units``).
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from drillstring.config import ConfigError

__all__ = ["QUANTITIES", "SI", "TIME_UNITS", "UNITS", "MeasuredRecord", "read_record"]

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
    "top_speed": SPEED_UNITS,
}
SI = {q: next(iter(table)) for q, table in UNITS.items()}
QUANTITIES = tuple(UNITS)
ALIASES = {"wob": "weight_on_bit", "tob": "torque_on_bit"}
CHUNK_ROWS = 200_000   # rows parsed at once by the CSV reader (~10 MB of text)
_ALL_UNITS = {"time": TIME_UNITS, **UNITS}


@dataclass(frozen=True)
class MeasuredRecord:
    """A record in SI units.

    Attributes
    ----------
    time : t, s, strictly increasing, shape (n,).
    series : quantity -> samples, shape (n,): ``bit_speed`` ω_bit and ``top_speed`` Ω in
        rad/s, ``torque_on_bit`` in N m, ``weight_on_bit`` in N, ``rop`` in m/s.
    source : the file read.
    units : quantity (and ``time``) -> the unit the file gave (SI where it gave none).
    assumed_units : the columns read without a unit, e.g. ``"bit_speed in rad/s"``.
    span : (first, last) time of the whole file, s (the record may hold only a window of it).
    """

    time: NDArray
    series: dict[str, NDArray]
    source: str
    units: dict[str, str]
    assumed_units: list[str] = field(default_factory=list)
    span: tuple[float, float] | None = None

    def get(self, quantity: str) -> NDArray | None:
        """The samples of ``quantity`` (SI), or None when the record lacks it."""
        return self.series.get(quantity)

    @property
    def bit_speed(self) -> NDArray:
        """ω_bit, rad/s (every record read has it unless asked otherwise)."""
        return self.series["bit_speed"]

    @property
    def top_speed(self) -> NDArray | None:
        return self.series.get("top_speed")

    @property
    def torque_on_bit(self) -> NDArray | None:
        return self.series.get("torque_on_bit")

    @property
    def weight_on_bit(self) -> NDArray | None:
        return self.series.get("weight_on_bit")

    @property
    def rop(self) -> NDArray | None:
        return self.series.get("rop")

    @property
    def quantities(self) -> tuple[str, ...]:
        return tuple(self.series)

    def window(self, t0: float, t1: float) -> MeasuredRecord:
        """The samples with t0 <= t <= t1 (s).

        Raises
        ------
        ConfigError : the window is reversed, not inside the record, or holds < 2 samples.
        """
        keep = _window_mask(self.time, (t0, t1), self.source, self.span)
        return replace(self, time=self.time[keep],
                       series={q: x[keep] for q, x in self.series.items()})


def _window_mask(t: NDArray, window: tuple[float, float], source: str,
                 span: tuple[float, float] | None = None) -> NDArray:
    """The samples of t (s) inside the window, checked against the record's span (s)."""
    t0, t1 = (float(w) for w in window)
    first, last = span or (float(t[0]), float(t[-1]))
    if not t0 < t1:
        raise ConfigError(f"window: ({t0:g}, {t1:g}) s must satisfy t0 < t1", parameter="window")
    tol = 1e-9 * (last - first)
    if t0 < first - tol or t1 > last + tol:
        raise ConfigError(f"window: [{t0:g}, {t1:g}] s is outside the record [{first:g}, "
                          f"{last:g}] s of {source}", parameter="window")
    keep = (t >= t0 - tol) & (t <= t1 + tol)
    if keep.sum() < 2:
        raise ConfigError(f"window: [{t0:g}, {t1:g}] s holds fewer than two samples of "
                          f"{source}", parameter="window")
    return keep


def _squash(unit: str) -> str:
    return re.sub(r"[\s.*·\-]", "", unit.strip().lower())


def _suffix_key(unit: str) -> str:
    """A unit as a column-name suffix: ``rad/s`` -> ``rads``, ``N m`` -> ``nm``."""
    return re.sub(r"[\s.*·\-/_]", "", unit.strip().lower())


def _factor(unit: str | None, table: dict[str, float], what: str, path: Path) -> float:
    if unit is None:
        return 1.0
    squashed = {_squash(k): v for k, v in table.items()}
    key = _squash(unit)
    if key not in squashed:
        raise ConfigError(f"{path}: unknown {what} unit {unit!r}; expected one of "
                          f"{', '.join(sorted(set(table)))}")
    return squashed[key]


def _header(cell: str) -> tuple[str, str | None, bool]:
    """(quantity or name, unit, whether the unit is a recognised suffix) of a header cell."""
    m = re.fullmatch(r"\s*([^\[\(]*?)\s*(?:[\[\(]\s*([^\]\)]*?)\s*[\]\)])?\s*", cell)
    name = (m.group(1) if m else cell).strip().lower().replace(" ", "_")
    unit = (m.group(2) if m else None) or None
    name = ALIASES.get(name, name)
    if unit is not None or name in _ALL_UNITS:
        return name, unit, False
    for q, table in _ALL_UNITS.items():
        for alias in [q] + [a for a, v in ALIASES.items() if v == q]:
            if name.startswith(alias + "_"):
                suffix = _suffix_key(name[len(alias) + 1:])
                known = {_suffix_key(u): u for u in table}
                return q, known.get(suffix, name[len(alias) + 1:]), suffix in known
    return name, None, False


def _needed(quantities: tuple[str, ...]) -> str:
    return ", ".join(["'time [s]'"] + [f"'{q} [{SI[q]} or ...]'" for q in quantities])


def _columns(header: list[tuple[str, str | None, bool]], wanted: tuple[str, ...],
             optional: tuple[str, ...], path: Path, cells: list[str]) -> dict[str, int]:
    """quantity -> column index; among several columns of one quantity, the one whose unit
    is known (``bit_speed_rpm`` beside ``bit_speed_filtered``)."""
    found: dict[str, int] = {}
    for q in (*wanted, *optional):
        cand = [i for i, (n, _, _) in enumerate(header) if n == q]
        if len(cand) > 1:
            table = {_squash(u) for u in _ALL_UNITS[q]}
            sure = [i for i in cand if header[i][2] or (header[i][1] is not None
                    and _squash(header[i][1]) in table)]
            if len(sure) != 1:
                raise ConfigError(f"{path}: {len(cand)} columns hold {q}; keep one")
            cand = sure
        if cand:
            found[q] = cand[0]
    missing = [q for q in wanted if q not in found]
    if missing:
        names = [c.strip() for c in cells]
        raise ConfigError(f"{path}: missing column(s) {', '.join(missing)}; the header must "
                          f"name {_needed(tuple(q for q in wanted if q != 'time'))} (found: "
                          f"{', '.join(names)})")
    return found


def _parse_rows(block: list[tuple[int, str]], sep: str, idx: list[int], n_header: int,
                path: Path) -> NDArray:
    """Float values of the columns ``idx`` of the rows ``block`` ((row number, text)); the
    compiled parser first, Python's ``float`` to name the first bad row."""
    try:
        return np.loadtxt([row for _, row in block], delimiter=sep, usecols=idx, ndmin=2,
                          comments=None, dtype=float)
    except ValueError:
        pass
    values = []
    for k, row in block:
        cells = row.split(sep)
        try:
            values.append([float(cells[i]) for i in idx])
        except (ValueError, IndexError) as err:
            why = (f"{len(cells)} cells, {n_header} in the header" if isinstance(err, IndexError)
                   else str(err))
            shown = row if len(row) <= 60 else row[:57] + "..."
            raise ConfigError(f"{path}: unreadable data row {k} ({shown!r}): {why}") from None
    return np.array(values, dtype=float).reshape(len(block), len(idx))


def _lines(path: Path):
    """(line, text) of the non-blank, non-comment lines, decoded as UTF-8."""
    offset = 0
    with path.open("rb") as f:
        for raw in f:
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as err:
                raise ConfigError(f"{path}: not a UTF-8 text file ({err.reason} at byte "
                                  f"{offset + err.start})") from None
            offset += len(raw)
            text = text.rstrip("\r\n")
            if text.strip() and not text.lstrip().startswith("#"):
                yield text


class _Scaler:
    """Converts a block to SI, checks it (finite, increasing across blocks) and keeps the
    rows inside the window; remembers the span of the whole file."""

    def __init__(self, names: tuple[str, ...], factors: list[float], path: Path,
                 window: tuple[float, float] | None):
        self.names, self.factors, self.path, self.window = names, factors, path, window
        self.first = self.last = None
        self.blocks: list[NDArray] = []

    def add(self, rows: NDArray) -> None:
        with np.errstate(over="ignore", invalid="ignore"):   # overflows: refused just below
            si = rows * np.asarray(self.factors)
        bad = int(np.sum(~np.all(np.isfinite(si), axis=1)))
        if bad:
            raise ConfigError(f"{self.path}: {bad} sample(s) hold NaN or infinite values")
        t = si[:, 0]
        prev = [] if self.last is None else [self.last]
        if np.any(np.diff(np.concatenate([prev, t])) <= 0.0):
            raise ConfigError(f"{self.path}: the times must be strictly increasing")
        if t.size:
            self.first = float(t[0]) if self.first is None else self.first
            self.last = float(t[-1])
        if self.window is None:
            self.blocks.append(si)
        else:
            pad = 0.01 * (self.window[1] - self.window[0])   # trimmed by _window_mask
            inside = (t >= self.window[0] - pad) & (t <= self.window[1] + pad)
            if inside.any():
                self.blocks.append(si[inside])

    def values(self) -> NDArray:
        return np.concatenate(self.blocks) if self.blocks else np.empty((0, len(self.names)))


def _read_csv(path: Path, wanted: tuple[str, ...], optional: tuple[str, ...],
              window: tuple[float, float] | None, chunk_rows: int):
    lines = _lines(path)
    first = next(lines, None)
    if first is None:
        raise ConfigError(f"{path}: a header line and at least two samples are needed")
    sep = max((",", ";", "\t"), key=first.count)
    cells = first.split(sep)
    header = [_header(c) for c in cells]
    cols = _columns(header, wanted, optional, path, cells)
    names = tuple(cols)
    units = {n: header[cols[n]][1] for n in names}
    factors = [_factor(units[n], _ALL_UNITS[n], n.replace("_", "-"), path) for n in names]
    scaler = _Scaler(names, factors, path, window)
    numbered = enumerate(lines, start=1)
    n_rows = 0
    while block := list(itertools.islice(numbered, chunk_rows)):
        scaler.add(_parse_rows(block, sep, [cols[n] for n in names], len(header), path))
        n_rows += len(block)
    if n_rows < 2:
        raise ConfigError(f"{path}: a header line and at least two samples are needed")
    return names, scaler.values(), units, (scaler.first, scaler.last)


def _read_netcdf(path: Path, wanted: tuple[str, ...], optional: tuple[str, ...],
                 window: tuple[float, float] | None, chunk_rows: int):
    import xarray as xr

    with xr.open_dataset(path, decode_times=False) as ds:
        const = {}
        if "top_speed" not in ds.variables and "top_speed_rad_s" in ds.attrs:
            const["top_speed"] = float(ds.attrs["top_speed_rad_s"])   # a simulated response
        present = set(ds.variables) | set(const)
        missing = [n for n in wanted if n not in present]
        if missing:
            raise ConfigError(f"{path}: missing variable(s) {', '.join(missing)}; need "
                              f"{', '.join(wanted)} with units attributes (found: "
                              f"{', '.join(str(v) for v in ds.variables)})")
        names = tuple(n for n in (*wanted, *optional) if n in present)
        t = ds["time"]
        for q in names:
            if q not in const and (ds[q].ndim != 1 or t.ndim != 1 or ds[q].sizes != t.sizes):
                raise ConfigError(f"{path}: '{q}' must be 1-D along the dimension of 'time'")
        units = {n: "rad/s" if n in const else ds[n].attrs.get("units") for n in names}
        if units["time"] is not None and " since " in units["time"]:
            units["time"] = units["time"].split(" since ")[0]
        factors = [_factor(units[n], _ALL_UNITS[n], n.replace("_", "-"), path) for n in names]
        scaler = _Scaler(names, factors, path, window)
        for k in range(0, t.size, chunk_rows):
            part = slice(k, k + chunk_rows)
            cols = [np.full(t[part].size, const[n]) if n in const
                    else ds[n][part].values.astype(float) for n in names]
            scaler.add(np.column_stack(cols))
        if t.size < 2:
            raise ConfigError(f"{path}: a header line and at least two samples are needed")
        return names, scaler.values(), units, (scaler.first, scaler.last)


def read_record(path: str | Path, quantities: tuple[str, ...] = ("bit_speed",),
                optional: tuple[str, ...] = (), *, window: tuple[float, float] | None = None,
                chunk_rows: int = CHUNK_ROWS, parameter: str = "record") -> MeasuredRecord:
    """Read a record (CSV or NetCDF, see the module docstring) into SI units.

    Parameters
    ----------
    path : the file (``.nc``, ``.nc4``, ``.netcdf``: NetCDF; anything else: CSV).
    quantities : the quantities needed (besides the time): an error names those missing.
    optional : quantities read when the file has them.
    window : (t0, t1), s: keep only the samples inside it (checked against the whole
        record's span; the rows outside are parsed and dropped block by block).
    chunk_rows : rows (CSV) or samples (NetCDF) read at once.
    parameter : the name a missing file is reported under (the option that gave it).

    Raises
    ------
    ConfigError : missing file or columns (the message lists those found), unknown units or
        quantities, non-finite values, times not strictly increasing, a window outside the
        record.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{parameter}: file not found: {p}", parameter=parameter)
    unknown = [q for q in (*quantities, *optional) if q not in UNITS]
    if unknown:
        raise ConfigError(f"record: unknown quantity {unknown[0]!r}; expected one of "
                          f"{', '.join(QUANTITIES)}")
    if window is not None and not float(window[0]) < float(window[1]):
        raise ConfigError(f"window: ({window[0]:g}, {window[1]:g}) s must satisfy t0 < t1",
                          parameter="window")
    reader = _read_netcdf if p.suffix.lower() in (".nc", ".nc4", ".netcdf") else _read_csv
    optional = tuple(q for q in optional if q not in quantities)
    names, rows, units, span = reader(p, ("time", *quantities), optional, window,
                                      max(int(chunk_rows), 2))
    si = {"time": "s", **SI}
    assumed = [f"{n} in {si[n]}" for n, u in units.items() if u is None]
    t = rows[:, 0]
    if window is not None:
        keep = _window_mask(t, window, str(p), span)
        t, rows = t[keep], rows[keep]
    series = {n: rows[:, k] for k, n in enumerate(names) if n != "time"}
    return MeasuredRecord(t, series, str(p), {n: u or si[n] for n, u in units.items()},
                          assumed, span)
