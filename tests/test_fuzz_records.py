"""Property-based tests of the measured-record reader (issue 18, item 4): random CSV files --
headers with known, unknown and missing units, comments, three separators, gaps,
duplicated and decreasing times, NaN, inf, huge values, empty or extra cells, bytes that are
not UTF-8 -- through :func:`~drillstring.identification.records.read_observed` and then
resampled on a model grid.  Every file gives either a record that holds what its docstring
promises (strictly increasing finite times, finite series in SI units), or a ConfigError of
one line: never another exception.  Deterministic (``derandomize``, no example database).
"""

import math
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from drillstring.config import ConfigError
from drillstring.identification.records import (
    SI,
    TIME_UNITS,
    UNITS,
    check_mean_speed,
    on_model_grid,
    read_observed,
)

SETTINGS = {"derandomize": True, "database": None, "deadline": None,
            "suppress_health_check": [HealthCheck.too_slow]}
QUANTITIES = ("bit_speed", "rop", "weight_on_bit", "torque_on_bit")
KNOWN = {"time": sorted(TIME_UNITS), **{q: sorted(UNITS[q]) for q in QUANTITIES}}
WRONG_UNITS = ["parsec", "kg", "m/s^3", "rad", "%", "", "N.m.s", "[s]"]


@st.composite
def headers(draw) -> tuple[list[str], list[str]]:
    """Column names and their header cells: time, some quantities and an extra column, in
    any order, each with a known unit, a wrong one or none, in brackets or parentheses."""
    names = ["time", *draw(st.lists(st.sampled_from(QUANTITIES), unique=True, max_size=4))]
    if draw(st.booleans()):
        names.append("depth")
    names = draw(st.permutations(names))
    if draw(st.integers(0, 9)) == 0:
        names = names[1:]                                        # no time column
    cells = []
    for n in names:
        kind = draw(st.sampled_from(["known"] * 8 + ["wrong", "none"]))
        unit = (draw(st.sampled_from(KNOWN.get(n, ["m"]))) if kind == "known"
                else draw(st.sampled_from(WRONG_UNITS)) if kind == "wrong" else None)
        label = draw(st.sampled_from([n, n.upper(), n.replace("_", " ")]))
        if unit is None:
            cells.append(label)
        else:
            left, right = draw(st.sampled_from([("[", "]"), ("(", ")")]))
            cells.append(f"{label} {left}{unit}{right}")
    return names, cells


FAULTS = ["duplicated time", "decreasing time", "NaN", "inf", "huge", "text cell",
          "empty cell", "short row", "long row", "not UTF-8"]


@st.composite
def csv_files(draw) -> tuple[bytes, tuple[str, ...]]:
    """(content, quantities to read): a record sampled every 1e-4 to 0.05 s with gaps of
    0.5 to 5 s, with no fault (two files in five) or up to three of :data:`FAULTS` at random
    rows; the quantities mostly among the header's, sometimes others."""
    names, cells = draw(headers())
    sep = draw(st.sampled_from([",", ";", "\t"]))
    n = draw(st.integers(0, 40))
    steps = draw(st.lists(st.one_of(st.floats(1e-4, 0.05), st.floats(1e-4, 0.05),
                                    st.floats(0.5, 5.0)), min_size=n, max_size=n))
    t = list(np.cumsum([0.0, *steps])[:n] + draw(st.floats(-10.0, 10.0)))
    rows = [[float(t[i]) if name == "time" else draw(st.floats(-1e3, 1e3)) for name in names]
            for i in range(n)]
    faults = draw(st.sampled_from([[]] * 2 + [FAULTS] * 3))
    faults = draw(st.lists(st.sampled_from(faults), max_size=3)) if faults else []
    for fault in faults:
        event(f"fault: {fault}")
        if not rows or fault == "not UTF-8":
            continue
        i = draw(st.integers(0, n - 1))
        if not rows[i]:
            continue
        j = draw(st.integers(0, len(rows[i]) - 1))
        if fault in ("duplicated time", "decreasing time"):
            k = names.index("time") if "time" in names else -1
            if i > 0 and 0 <= k < min(len(rows[i]), len(rows[i - 1])) \
                    and isinstance(rows[i - 1][k], float):
                rows[i][k] = rows[i - 1][k] - (0.0 if fault == "duplicated time" else 0.01)
        elif fault in ("NaN", "inf", "huge"):
            rows[i][j] = {"NaN": math.nan, "inf": -math.inf, "huge": 1e308}[fault]
        elif fault in ("text cell", "empty cell"):
            rows[i][j] = draw(st.sampled_from(["abc", "1,5", "1e", "--1", "0x10"])) \
                if fault == "text cell" else ""
        elif fault == "short row":
            rows[i] = rows[i][:-1]
        elif fault == "long row":
            rows[i] = [*rows[i], 7.0]
    lines = [draw(st.sampled_from(["", "# measured on the rig", "  "]))] if n % 3 == 0 else []
    lines.append(sep.join(cells))
    for row in rows:
        lines.append(sep.join(x if isinstance(x, str) else repr(x) for x in row))
        if draw(st.integers(0, 20)) == 0:
            lines.append(draw(st.sampled_from(["# pause", ""])))
    text = "\n".join(lines).encode()
    if "not UTF-8" in faults:
        text = text[: len(text) // 2] + b"\xff\xfe\x00" + text[len(text) // 2:]
    present = [n for n in names if n in QUANTITIES]
    if present and draw(st.sampled_from([True] * 4 + [False])):
        quantities = draw(st.lists(st.sampled_from(present), min_size=1, unique=True))
    else:
        quantities = draw(st.lists(st.sampled_from(QUANTITIES), min_size=1, max_size=3,
                                   unique=True))
    return text, tuple(quantities)


def _check_record(record, quantities) -> None:
    t = record.time
    assert t.ndim == 1 and t.size >= 2 and np.isfinite(t).all() and (np.diff(t) > 0).all()
    assert set(record.series) == set(quantities)
    for q in quantities:
        x = record.series[q]
        assert x.shape == t.shape and np.isfinite(x).all(), q
        assert record.units[q] and (record.units[q] in UNITS[q] or q in
                                    " ".join(record.assumed_units)), record.units
    # resampled on a model grid inside the record: finite values, or a ConfigError of one line
    grid = np.linspace(t[0], t[-1], 7)
    for q in quantities:
        try:
            y = on_model_grid(record, grid, f_max=1.0, quantity=q)
        except ConfigError as err:
            _check_error(err)
            continue
        assert y.shape == grid.shape and np.isfinite(y).all()
    if "bit_speed" in quantities:
        try:
            assert math.isfinite(check_mean_speed(record.bit_speed, 10.0))
        except ConfigError as err:
            _check_error(err)


def _check_error(err: ConfigError) -> None:
    text = str(err)
    assert text and "\n" not in text and "Traceback" not in text, text


@settings(max_examples=400, **SETTINGS)
@given(csv_files())
def test_random_csv_records_give_a_valid_record_or_one_line(file):
    content, quantities = file
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "record.csv"
        path.write_bytes(content)
        try:
            record = read_observed(path, quantities)
        except ConfigError as err:
            event("refused: " + str(err).split(": ", 1)[1][:24])
            _check_error(err)
            return
    event("read")
    _check_record(record, quantities)


@pytest.mark.parametrize("body, message", [
    ("time [s],bit_speed [rpm]\n0,60\n0,61\n1,62\n", "strictly increasing"),     # duplicate
    ("time [s],bit_speed [rpm]\n0,60\n1,nan\n2,62\n", "NaN or infinite"),
    ("time [s],bit_speed [furlong/fortnight]\n0,1\n1,2\n", "unknown bit-speed unit"),
    ("time [s],rop [m/h]\n0,1\n1,2\n", "missing column(s) bit_speed"),
    ("time [s],bit_speed [rpm]\n# one sample\n0,60\n", "at least two samples"),
    ("time [s],bit_speed [rpm]\n0,60\n1\n", "data row 2 ('1'): 1 cells, 2 in the header"),
    ("time [s],bit_speed [rpm]\n0,60\n1,6 1\n2,3\n", "unreadable data row 2 ('1,6 1')"),
])
def test_the_reader_names_what_is_wrong(tmp_path, body, message):
    path = tmp_path / "r.csv"
    path.write_text(body)
    with pytest.raises(ConfigError, match=re.escape(message)):
        read_observed(path)


def test_a_file_that_is_not_text_is_one_line(tmp_path):
    path = tmp_path / "r.csv"
    path.write_bytes(b"time [s],bit_speed [rpm]\n0,60\n\xff\xfe1,61\n")
    with pytest.raises(ConfigError, match="not a UTF-8 text file") as info:
        read_observed(path)
    _check_error(info.value)


def test_the_si_units_are_the_first_of_each_table():
    assert SI == {q: next(iter(UNITS[q])) for q in UNITS}
