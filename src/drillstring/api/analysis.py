"""A measured (or simulated) record analysed: ``analyze()`` -> ``RecordAnalysisResult``.

Reads the record (:func:`drillstring.post.records.read_record`: CSV with the units in
brackets or as column suffixes, or NetCDF such as ``simulate``'s ``response.nc``; only the
window's rows of the needed columns are kept) and measures it with the functions of a
simulation's summary (:func:`drillstring.post.analysis.analyze_record`).

>>> import drillstring
>>> a = drillstring.analyze("out/simulate/response.nc", window=(60.0, 100.0))  # doctest: +SKIP
>>> a.stick_slip_field_index, a.fundamental_frequency_hz, a.stick_fraction  # doctest: +SKIP
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import ClassVar

from drillstring.api.records import Record, write_folder
from drillstring.api.result import Provenance

__all__ = ["RecordAnalysisResult", "analyze"]

OPTIONAL = ("top_speed", "torque_on_bit", "weight_on_bit", "rop")


class Statistics(Record):
    """Statistics of one series over the window: ``mean_<u>`` (sample mean, as
    ``summary.json``), ``time_mean_<u>`` (trapezoidal), ``std_<u>``, ``min_<u>``, ``max_<u>``,
    ``p05_<u>``, ``p95_<u>``; ``<u>`` the SI unit (``n_m``, ``n``)."""


class Rainflow(Record):
    """Rainflow cycles of the torque on bit (ASTM E1049-85): ``cycles`` (half cycles count
    0.5), ``max_range_n_m``, ``mean_of_largest_range_n_m``, ``cycles_above_half_max_range``,
    and the histogram of the ranges, ``range_edges_n_m`` and ``range_counts``."""


class RecordAnalysisResult(Record):
    """The measures of one record over a window (``analysis.json``).

    Attributes
    ----------
    source : str
        The file read.
    window_s : list of float
        [t0, t1], s.
    n_samples, sampling_s, resampled
        Samples in the window, their interval (s), whether an unevenly sampled record was
        interpolated onto a uniform grid first.
    mean_bit_speed_rad_s, mean_bit_speed_rpm, mean_top_speed_rad_s : float
        Mean bit speed and top speed Ω (None without a top-speed column).
    bit_speed_min_rad_s, bit_speed_max_rad_s : float
    stick_slip_field_index : float
        (ω_max − ω_min) / (2 ω_mean).
    stick_slip_factor : float
        (4-57) as printed, (ω_max − ω_min) / (ω_max + ω_min).
    stick_threshold_rad_s, stick_fraction : float
        Fraction of the window's time with |ω_bit| below the threshold.
    fundamental_frequency_hz : float or None
        Highest spectral peak of the bit speed above 0.02 Hz.
    spectrum_resolution_hz : float
    torque_on_bit, weight_on_bit : Statistics or None
    torque_rainflow : Rainflow or None
    mean_rop_m_s, mean_rop_m_h : float or None
    notes : list of str
        Why a measure is undefined.
    time, series, frequency_hz, spectrum
        The arrays of the figures (not in the JSON): times (s), the series in SI, the
        spectrum's frequencies (Hz) and modulus |ŵ| (rad).
    """

    _records: ClassVar = {"torque_on_bit": Statistics, "weight_on_bit": Statistics,
                "torque_rainflow": Rainflow}
    _extra = frozenset({"time", "series", "frequency_hz", "spectrum", "config"})
    _shown = ("source", "window_s", "mean_bit_speed_rad_s", "stick_slip_field_index",
              "stick_slip_factor", "stick_fraction", "fundamental_frequency_hz")
    config = None
    torque_on_bit = weight_on_bit = torque_rainflow = None
    mean_rop_m_s = mean_rop_m_h = None

    def text(self) -> str:
        """The headline measures, one ``key: value`` line each (what the command prints)."""
        keys = ["window_s", "mean_bit_speed_rad_s", "mean_top_speed_rad_s",
                "stick_slip_field_index", "stick_slip_factor", "stick_fraction",
                "fundamental_frequency_hz", "mean_rop_m_h"]
        lines = [f"{k:>26}: {getattr(self, k)}" for k in keys if getattr(self, k) is not None]
        if self.torque_on_bit is not None:
            lines.append(f"{'mean_torque_on_bit_n_m':>26}: {self.torque_on_bit.mean_n_m}")
            lines.append(f"{'torque_rainflow_cycles':>26}: {self.torque_rainflow.cycles}")
        if self.weight_on_bit is not None:
            lines.append(f"{'mean_weight_on_bit_n':>26}: {self.weight_on_bit.mean_n}")
        lines += [f"{'note':>26}: {n}" for n in self.notes]
        return "\n".join(lines)

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Write ``record_series.png``, ``bit_speed_spectrum.png`` and, where the record has
        them, ``torque_speed.png`` and ``wob_speed.png`` into ``out_dir``."""
        from drillstring.output.plots.analysis import plot_record_analysis

        return plot_record_analysis(self.time, self.series, self.frequency_hz, self.spectrum,
                                    self.to_dict(), out_dir)

    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring analyze --out DIR``: ``analysis.json``,
        ``analysis.nc`` (the window's series and the bit speed's spectrum, units in attrs),
        the figures, ``run.json``.  Returns the paths written."""
        return write_folder(self, out_dir, "analysis.json", plot=plot, report=report,
                            provenance=provenance, model=None, defaults="thesis",
                            data=[("analysis.nc", self._write_netcdf)])

    def _write_netcdf(self, path: Path) -> None:
        import xarray as xr

        from drillstring.output.netcdf import write_netcdf
        from drillstring.post.records import SI

        ds = xr.Dataset({q: ("time", x, {"units": SI[q]}) for q, x in self.series.items()},
                        coords={"time": ("time", self.time, {"units": "s"})})
        ds["spectrum"] = ("frequency", self.spectrum,
                          {"units": "rad", "long_name": "|FT| of the bit speed (4-20), mean "
                                                        "removed"})
        ds = ds.assign_coords(frequency=("frequency", self.frequency_hz, {"units": "Hz"}))
        ds.attrs["source"] = self.source
        write_netcdf(ds, path)


def analyze(record: str | Path, *, window: tuple[float, float] | None = None,
            stick_threshold: float | None = None, f_max: float | None = None,
            chunk_rows: int | None = None) -> RecordAnalysisResult:
    """Analyse a measured or simulated record with the measures of ``simulate``'s summary.

    Parameters
    ----------
    record : path
        CSV (``time [s],bit_speed [rpm],...`` or ``time_s,bit_speed_rpm,...``) or NetCDF
        (e.g. a ``response.nc`` of ``simulate``) with the time and the bit speed, and any of
        the top speed, torque on bit, weight on bit and ROP (:mod:`drillstring.post.records`).
    window : (t0, t1), s, optional
        The part analysed (default: the whole record); only its rows are kept in memory.
    stick_threshold : float, optional
        |ω_bit| below it counts as stick, rad/s (default 0.5 rad/s ≈ 4.8 RPM).
    f_max : float, optional
        Upper end of the band of the fundamental frequency, Hz (default Nyquist).
    chunk_rows : int, optional
        Rows read at once (default 200 000).

    Returns
    -------
    RecordAnalysisResult

    Raises
    ------
    ConfigError
        a missing file or column (the message lists those found), an unknown unit, times
        not strictly increasing, a window outside the record.
    """
    from drillstring.post.analysis import STICK_THRESHOLD_RAD_S, analyze_record
    from drillstring.post.records import CHUNK_ROWS, read_record

    started = time.time()
    rec = read_record(record, ("bit_speed",), OPTIONAL, window=window,
                      chunk_rows=chunk_rows or CHUNK_ROWS)
    measures = analyze_record(rec, window, f_max=f_max, stick_threshold=STICK_THRESHOLD_RAD_S
                              if stick_threshold is None else stick_threshold)
    result = RecordAnalysisResult.from_dict(
        dict(measures), time=measures.time, series=measures.series,
        frequency_hz=measures.frequency_hz, spectrum=measures.spectrum)
    options = {"window": window, "stick_threshold": stick_threshold, "f_max": f_max,
               "chunk_rows": chunk_rows}
    call = f"drillstring.analyze({str(record)!r}" + "".join(
        f", {k}={v!r}" for k, v in options.items() if v is not None) + ")"
    result._provenance = Provenance.of_call("analyze", call, started)
    return result
