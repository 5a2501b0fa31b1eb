"""The measures of one record, measured or simulated (``drillstring analyze``).

The same functions as a simulation's summary (:mod:`drillstring.post.measures`,
:mod:`drillstring.post.integrity`, :mod:`drillstring.post.spectra`) applied to a
:class:`~drillstring.post.records.MeasuredRecord` over a window [t0, t1]:

- the mean bit speed (sample mean over the window, as ``summary.json``) and the mean top
  speed Ω, rad/s;
- both stick-slip indices: the field index (ω_max − ω_min)/(2 ω_mean) and the factor (4-57)
  as printed, (ω_max − ω_min)/(ω_max + ω_min) (:func:`integrity.stick_slip_factor`);
- the stick fraction: the fraction of the window's time with |ω_bit| < ω_stick (threshold
  stated in the result, default :data:`STICK_THRESHOLD_RAD_S`); the time of each sample is its
  trapezoidal weight, so a square wave gives its duty cycle to O(Δt / (t1 − t0));
- the fundamental frequency of the bit speed (:func:`spectra.dominant_frequency`, band above
  ``F_MIN_HZ`` as ``summary.json``) and its spectrum, the modulus of (4-20) with the mean
  removed (:func:`spectra.fourier_modulus`);
- the statistics of the torque and weight on bit and the mean ROP;
- the rainflow cycles of the torque on bit (:func:`integrity.rainflow_cycles`, ASTM E1049).

A record sampled at uneven intervals is first interpolated linearly onto a uniform grid at
its median interval (the spectral measures need one); the result says so (``resampled``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from drillstring.config import ConfigError
from drillstring.post import integrity, spectra
from drillstring.post.records import MeasuredRecord

__all__ = ["F_MIN_HZ", "STICK_THRESHOLD_RAD_S", "RecordAnalysis", "analyze_record"]

STICK_THRESHOLD_RAD_S = 0.5   # |ω_bit| below it counts as stick (≈ 4.8 RPM)
F_MIN_HZ = 0.02               # the band of the fundamental starts there (post.measures)
RAINFLOW_BINS = 20            # bins of the torque's rainflow range histogram


class RecordAnalysis(dict):
    """The JSON-ready measures (a dict) and, as attributes, the arrays the figures need:
    ``time`` (s), ``series`` (SI, on the uniform grid, inside the window), ``frequency_hz``
    and ``spectrum`` (|ŵ| of the bit speed, rad/s · s)."""

    time: NDArray
    series: dict[str, NDArray]
    frequency_hz: NDArray
    spectrum: NDArray


def _uniform(t: NDArray, series: dict[str, NDArray]) -> tuple[NDArray, dict, bool]:
    dt = np.diff(t)
    if np.ptp(dt) <= 1e-6 * np.mean(dt):
        return t, series, False
    step = float(np.median(dt))
    grid = t[0] + step * np.arange(int(np.floor((t[-1] - t[0]) / step * (1 + 1e-12))) + 1)
    return grid, {q: np.interp(grid, t, x) for q, x in series.items()}, True


def _statistics(t: NDArray, x: NDArray, unit: str) -> dict:
    w = spectra._trapezoid_weights(t)
    mean = float(np.sum(w * x) / (t[-1] - t[0]))
    return {f"mean_{unit}": float(np.mean(x)), f"time_mean_{unit}": mean,
            f"std_{unit}": float(np.std(x)), f"min_{unit}": float(x.min()),
            f"max_{unit}": float(x.max()), f"p05_{unit}": float(np.percentile(x, 5)),
            f"p95_{unit}": float(np.percentile(x, 95))}


def _rainflow(torque: NDArray) -> dict:
    ranges, means, counts = integrity.rainflow_cycles(torque)
    if ranges.size == 0:
        return {"cycles": 0.0, "max_range_n_m": 0.0, "range_edges_n_m": [],
                "range_counts": []}
    edges = np.linspace(0.0, float(ranges.max()), RAINFLOW_BINS + 1)
    hist, _ = np.histogram(ranges, bins=edges, weights=counts)
    big = ranges >= 0.5 * ranges.max()
    return {"cycles": float(counts.sum()), "max_range_n_m": float(ranges.max()),
            "mean_of_largest_range_n_m": float(means[np.argmax(ranges)]),
            "cycles_above_half_max_range": float(counts[big].sum()),
            "range_edges_n_m": edges.tolist(), "range_counts": hist.tolist()}


def analyze_record(record: MeasuredRecord, window: tuple[float, float] | None = None, *,
                   stick_threshold: float = STICK_THRESHOLD_RAD_S,
                   f_max: float | None = None) -> RecordAnalysis:
    """The measures of ``record`` over ``window`` (s; default the whole record).

    Parameters
    ----------
    record : times (s) and at least the bit speed ω_bit (rad/s).
    window : (t0, t1), s, inside the record.
    stick_threshold : ω_stick, rad/s (> 0): samples with |ω_bit| < ω_stick are in stick.
    f_max : upper end of the band of the fundamental, Hz (default Nyquist).

    Returns
    -------
    RecordAnalysis : the measures named in the module docstring (units in the key names:
        ``_rad_s``, ``_hz``, ``_n``, ``_n_m``, ``_m_s``), ``None`` where undefined (e.g. no
        fundamental frequency of a constant speed; ``notes`` says why).

    Raises
    ------
    ConfigError : no bit speed, a window outside the record, ω_stick <= 0.
    """
    if not (np.isfinite(stick_threshold) and stick_threshold > 0.0):
        raise ConfigError(f"stick_threshold: {stick_threshold} rad/s must be > 0",
                          parameter="stick_threshold")
    if "bit_speed" not in record.series:
        raise ConfigError(f"{record.source}: the record has no bit speed (found: "
                          f"{', '.join(record.quantities) or 'time only'})")
    if window is not None:
        record.window(*window)                  # checks it against the record's span
    t_all, all_series, resampled = _uniform(record.time, record.series)
    t0, t1 = (float(t_all[0]), float(t_all[-1])) if window is None else \
        (float(window[0]), float(window[1]))
    t0, t1 = max(t0, float(t_all[0])), min(t1, float(t_all[-1]))
    inside = (t_all >= t0) & (t_all <= t1)     # the samples of summary.json's means
    t, series = t_all[inside], {q: x[inside] for q, x in all_series.items()}
    if t.size < 3:
        where = "the record" if window is None else f"window: [{t0:g}, {t1:g}] s of"
        raise ConfigError(f"{where} {record.source} holds {t.size} sample(s); at least 3 are "
                          "needed", parameter=None if window is None else "window")
    omega = series["bit_speed"]
    notes = []
    out: dict = {"source": record.source, "window_s": [t0, t1], "n_samples": int(t.size),
                 "sampling_s": float(np.median(np.diff(t))), "resampled": resampled,
                 "quantities": list(record.quantities), "units_read": record.units,
                 "assumed_units": list(record.assumed_units)}
    out["mean_bit_speed_rad_s"] = float(omega.mean())
    out["mean_bit_speed_rpm"] = out["mean_bit_speed_rad_s"] * 30.0 / np.pi
    top = series.get("top_speed")
    out["mean_top_speed_rad_s"] = None if top is None else float(top.mean())
    out["bit_speed_min_rad_s"], out["bit_speed_max_rad_s"] = float(omega.min()), \
        float(omega.max())
    for key, definition in (("stick_slip_field_index", "field"),
                            ("stick_slip_factor", "thesis")):
        try:
            out[key] = float(integrity.stick_slip_factor(t_all, all_series["bit_speed"], t0, t1,
                                                         definition=definition))
        except ValueError as err:
            out[key] = None
            notes.append(f"{key}: {err}")
    out["stick_slip_factor_definition"] = "(4-57): (w_max - w_min) / (w_max + w_min)"
    w = spectra._trapezoid_weights(t)    # each sample's share of the window's time
    out["stick_threshold_rad_s"] = float(stick_threshold)
    out["stick_fraction"] = float(np.sum(w[np.abs(omega) < stick_threshold]) / w.sum())
    try:
        out["fundamental_frequency_hz"] = spectra.dominant_frequency(
            t_all, all_series["bit_speed"], t0, t1, f_min=F_MIN_HZ, f_max=f_max)
    except ValueError as err:
        out["fundamental_frequency_hz"] = None
        notes.append(f"fundamental_frequency_hz: {err}")
    f, modulus = spectra.fourier_modulus(t_all, all_series["bit_speed"], t0, t1,
                                         remove_mean=True)
    out["spectrum_resolution_hz"] = float(f[1] - f[0]) if f.size > 1 else None
    if "torque_on_bit" in series:
        out["torque_on_bit"] = _statistics(t, series["torque_on_bit"], "n_m")
        out["torque_rainflow"] = _rainflow(series["torque_on_bit"])
    if "weight_on_bit" in series:
        out["weight_on_bit"] = _statistics(t, series["weight_on_bit"], "n")
    if "rop" in series:
        out["mean_rop_m_s"] = integrity.mean_rate_of_penetration(t_all, all_series["rop"],
                                                                 t0, t1)
        out["mean_rop_m_h"] = out["mean_rop_m_s"] * 3600.0
    out["notes"] = notes
    result = RecordAnalysis(out)
    result.time, result.series, result.frequency_hz, result.spectrum = t, series, f, modulus
    return result
