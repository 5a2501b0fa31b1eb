"""The top-drive controllers compared: ``top_drive_map()`` -> ``TopDriveMapResult``
(issue 15; docs/top-drive.md).

>>> import drillstring
>>> r = drillstring.top_drive_map(rpm=[100.0], controllers=["imposed", "soft-torque"],
...                               t_end=20.0)
>>> sorted(r.operating_point)
['imposed', 'soft-torque']
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from drillstring.api.preflight import check_runs, with_run_options
from drillstring.api.result import Provenance, Result, python_call, write_run_folder
from drillstring.config import (
    TOP_DRIVE_CONTROLLERS,
    Config,
    ConfigError,
    axial_torsional_config,
)
from drillstring.output.runfolder import locked

__all__ = ["DEFAULT_RPM", "TopDriveMapResult", "top_drive_map"]

#: the top speeds of the map, RPM
DEFAULT_RPM = tuple(float(r) for r in range(60, 150, 10))
FREQUENCIES_HZ = np.logspace(-2, 1, 400)


def top_drive_map(config: Config | None = None, *, rpm: Sequence[float] = DEFAULT_RPM,
                  controllers: Sequence[str] = TOP_DRIVE_CONTROLLERS,
                  t_end: float | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  allow_implausible: bool = False,
                  bit_law: str | None = None) -> TopDriveMapResult:
    """Run the axial-torsional model with each top-drive controller at the operating point of
    ``config`` (default Table 4.1: 100 RPM, 100 kN) and over the top speeds ``rpm``, and the
    reflection coefficient R(f) of each controller's top.

    Parameters
    ----------
    config : the case (its ``top_drive`` settings tune the controllers; its
        ``operation.top_speed_hz`` is the operating point); default ``axial_torsional_config()``.
    rpm : the top speeds (set points) of the map, RPM.
    controllers : from ``imposed``, ``stiff-pi``, ``soft-torque``, ``z-torque``.
    t_end : simulated time, s (default ``simulation.t_end``); the window is the configured one,
        or [0.6 t_end, t_end] when the run is shorter.
    progress : called as ``progress(done, total)`` runs.
    allow_implausible : run implausible values, or a time step that cannot resolve the model,
        anyway (every run is checked before the first, :mod:`drillstring.api.preflight`):
        ImplausibleWarnings instead of the error, recorded in ``run.json``.
    bit_law : the bit-rock law of every run (``bitrock.law``, default the configuration's;
        docs/bit-rock-laws.md); the regenerative ``"rgd"`` runs with the imposed top speed
        only.

    Raises
    ------
    ConfigError
        an unknown controller, a top speed <= 0, or an invalid configuration.
    """
    from drillstring.studies.top_drive_map import (
        check_controllers,
        point_config,
        reflection_curves,
        run_map,
    )

    started = time.time()
    base = with_run_options(config if config is not None else axial_torsional_config(),
                            bit_law=bit_law)
    names = check_controllers(controllers)
    speeds = [float(r) for r in rpm]
    if not speeds or min(speeds) <= 0.0:
        raise ConfigError("rpm: give top speeds > 0 RPM", parameter="rpm")
    sim = base.simulation
    t_end = float(sim.t_end if t_end is None else t_end)
    window = (tuple(sim.window) if sim.window[1] <= t_end else (0.6 * t_end, t_end))
    point = base.operation.top_speed_hz * 60.0
    all_speeds = sorted({*speeds, round(point, 9)})
    notes = check_runs([point_config(base, name, r, t_end, window) for name in names
                        for r in all_speeds], allow_implausible=allow_implausible)
    records = run_map(base, names, all_speeds, t_end, window, progress)
    frequency, curves, gains = reflection_curves(base, names, FREQUENCIES_HZ)
    call = python_call("top_drive_map", config is not None, rpm=speeds, controllers=names,
                       t_end=t_end, bit_law=bit_law)
    result = TopDriveMapResult(base, records, point, window, frequency, curves, gains, notes)
    result._provenance = Provenance.of_call("top-drive-map", call, started, notes)
    return result


class TopDriveMapResult(Result):
    """The controllers compared (returned by ``top_drive_map()``).

    Attributes
    ----------
    records : list of dict
        One per run: ``controller``, ``rpm``, ``status``, ``stick_slip_factor``,
        ``mean_rop_m_s``, ``fundamental_frequency_hz``, ``surface_torque_mean_n_m``,
        ``surface_torque_max_n_m``, ``top_speed_min_rad_s``, ``top_speed_max_rad_s`` (and
        ``error`` when a run failed).
    operating_point : dict of str to dict
        The record of each controller at the operating point of the configuration.
    rpm : float
        The operating point's top speed, RPM.
    window : tuple of float
        The steady window of the measures, s.
    frequency_hz, reflection : numpy.ndarray, dict of str to numpy.ndarray
        |R(f)| of each controller's top.
    gains : dict of str to dict
        The constants of each controller (SI units).
    """

    def __init__(self, config: Config, records: list[dict], rpm: float,
                 window: tuple[float, float], frequency_hz: np.ndarray,
                 reflection: dict[str, np.ndarray],
                 gains: dict[str, dict], warnings: list[str] | None = None):
        self.config = config
        self.records = records
        self.rpm = float(rpm)
        self.window = (float(window[0]), float(window[1]))
        self.operating_point = {r["controller"]: r for r in records
                                if abs(r["rpm"] - self.rpm) < 1e-6}
        self.frequency_hz = frequency_hz
        self.reflection = reflection
        self.gains = gains
        self.warnings = list(warnings or [])
        self._provenance = Provenance("top-drive-map")

    def to_dict(self) -> dict:
        """What ``top_drive_map.json`` holds."""
        return {"rpm": self.rpm, "window": list(self.window),
                "operating_point": self.operating_point, "records": self.records,
                "gains": self.gains}

    def stick_slip(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(top speeds in RPM, stick-slip factor per controller; NaN where a run failed)."""
        speeds = np.array(sorted({r["rpm"] for r in self.records}))
        out = {}
        for r in self.records:
            ss = out.setdefault(r["controller"], np.full(speeds.size, np.nan))
            ss[np.searchsorted(speeds, r["rpm"])] = r.get("stick_slip_factor", np.nan)
        return speeds, out

    def text(self) -> str:
        """The operating point per controller, one line each."""
        lines = [f"at {self.rpm:g} RPM (window {self.window[0]:g}-{self.window[1]:g} s):",
                 f"{'controller':>12} {'stick-slip':>10} {'ROP (m/h)':>10} "
                 f"{'torque (kN m)':>14} {'top speed (RPM)':>16}"]
        for name, r in self.operating_point.items():
            if "error" in r:
                lines.append(f"{name:>12} {r['status']}: {r['error']}")
                continue
            rpm = 60 / (2 * np.pi)
            # off bottom the bit drills nothing: its axial creep is no rate of penetration
            rop = ("-" if self.config.operation.off_bottom
                   else f"{r['mean_rop_m_s'] * 3600:.2f}")
            lines.append(f"{name:>12} {r['stick_slip_factor']:10.3f} {rop:>10} "
                         f"{r['surface_torque_mean_n_m'] / 1e3:6.2f} "
                         f"(max {r['surface_torque_max_n_m'] / 1e3:5.2f}) "
                         f"{r['top_speed_min_rad_s'] * rpm:7.1f}-"
                         f"{r['top_speed_max_rad_s'] * rpm:.1f}")
        return "\n".join(lines)

    def plot(self, out_dir: str | Path) -> list[Path]:
        """``stick_slip_map.png`` (stick-slip factor against top speed per controller) and
        ``reflection.png`` (|R(f)| per controller, f_c marked)."""
        from drillstring.output.plots.top_drive import plot_reflection, plot_stick_slip_map

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        speeds, ss = self.stick_slip()
        marks = {f"f_c = {g['tuning_frequency_hz']:.3g} Hz": g["tuning_frequency_hz"]
                 for g in self.gains.values()}
        return [plot_stick_slip_map(speeds, ss, out / "stick_slip_map.png",
                                    self.config.integrity.stick_slip_limit),
                plot_reflection(self.frequency_hz, self.reflection, out / "reflection.png",
                                dict(list(marks.items())[:1]))]

    @locked
    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write ``top_drive_map.json``, the figures of ``plot()``, ``run.json`` and
        ``config.toml`` into ``out_dir``; returns the paths written."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "top_drive_map.json").write_text(self.to_json() + "\n")
        written = [out / "top_drive_map.json"]
        if plot:
            written += self.plot(out)
        prov = (provenance or self._provenance).with_warnings(self.warnings)
        written += write_run_folder(out, prov, model="axial-torsional",
                                    defaults="axial-torsional", config=self.config,
                                    results=["top_drive_map.json"], report=report)
        return written

    def _repr_fields(self) -> dict:
        return {"rpm": self.rpm, "controllers": list(self.operating_point),
                "runs": len(self.records)}
