"""Measured records for the identification (Section 4.5): resampling onto the model's times
and the check of the mean speed.

The reader is :func:`drillstring.post.records.read_record` (formats and units are described
there; post-processing shared with ``drillstring analyze``); :func:`read_observed` is it with
the observed quantities required.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from drillstring.config import ConfigError
from drillstring.post.records import SI, TIME_UNITS, UNITS, MeasuredRecord, read_record

__all__ = ["SI", "TIME_UNITS", "UNITS", "ObservedRecord", "check_mean_speed", "on_model_grid",
           "read_observed"]

ObservedRecord = MeasuredRecord   # the name the identification has used


def read_observed(path: str | Path, quantities: tuple[str, ...] = ("bit_speed",)
                  ) -> MeasuredRecord:
    """Read a measured record of the time and ``quantities`` (CSV or NetCDF,
    :mod:`drillstring.post.records`) into SI units.

    Raises
    ------
    ConfigError : missing file or columns, unknown units, non-finite values, times not
        strictly increasing.
    """
    return read_record(path, tuple(quantities), parameter="observed")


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
