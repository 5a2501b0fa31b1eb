"""Calibration of a bit-rock law to a measured record (``drillstring calibrate``).

>>> import drillstring as dst
>>> cal = dst.calibrate("record.csv", law="stribeck", window=(10.0, 60.0))  # doctest: +SKIP
>>> cal.parameters, cal.standard_errors, cal.r_squared                     # doctest: +SKIP
>>> cal.save("out/calibrate")  # doctest: +SKIP
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import tomli_w

from drillstring.api.result import Provenance, Result, python_call, write_run_folder
from drillstring.config import Config, ConfigError, axial_torsional_config, check_plausible
from drillstring.output.runfolder import locked

__all__ = ["CalibrationResult", "calibrate"]

#: default stick threshold: |omega_bit| below it the torque is a stick reaction, rad/s
STICK_SPEED = 0.5


class CalibrationResult(Result):
    """A bit-rock law fitted to a record.

    Attributes
    ----------
    law : the law's name.
    parameters, standard_errors : fitted values and their standard errors, by configuration
        key (``bitrock.<key>``), SI units of the configuration reference.
    r_squared : R^2 of the torque on bit.
    rms_residual_n_m, residual_mean_n_m, residual_max_n_m : torque residuals, N m.
    n_samples : samples fitted; n_stick, n_off_bottom : samples excluded in stick
        (|omega_bit| < ``stick_speed_rad_s``) and off bottom (weight on bit <= 0).
    window_s : the time window fitted, s.
    fitted_quantities : the measured series the residuals compare (torque, wob, rop).
    config : the configuration with the fitted law (``fitted_config.toml``).
    """

    _JSON = ("law", "parameters", "standard_errors", "r_squared", "rms_residual_n_m",
             "residual_mean_n_m", "residual_max_n_m", "n_samples", "n_stick", "n_off_bottom",
             "stick_speed_rad_s", "window_s", "fitted_quantities", "record")

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self._JSON}

    def _repr_fields(self) -> dict:
        return {k: getattr(self, k) for k in ("law", "parameters", "r_squared", "n_samples")}

    def fragment(self) -> str:
        """The fitted law as a configuration fragment (TOML): ``[bitrock]`` with ``law`` and
        the fitted values; ``simulate --config`` takes it (or the full
        :attr:`config`, ``fitted_config.toml``)."""
        table: dict = {"law": self.law}
        for key, value in self.parameters.items():
            *sections, name = key.removeprefix("bitrock.").split(".")
            node = table
            for s in sections:
                node = node.setdefault(s, {})
            node[name] = value
        return tomli_w.dumps({"bitrock": table})

    def text(self) -> str:
        lines = [f"law: {self.law} ({self.n_samples} samples; {self.n_stick} in stick and "
                 f"{self.n_off_bottom} off bottom excluded)"]
        for k, v in self.parameters.items():
            lines.append(f"  {k:38s} {v:12.6g} ± {self.standard_errors[k]:.3g}")
        lines.append(f"R² = {self.r_squared:.4f}, RMS torque residual "
                     f"{self.rms_residual_n_m:.4g} N m")
        return "\n".join(lines)

    def plot(self, out_dir: str | Path) -> list[Path]:
        """``calibration.png``: measured and fitted torque against the bit speed."""
        from drillstring.output.plots.bitlaws import plot_calibration
        return plot_calibration(self, out_dir)

    @locked
    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write ``calibration.json``, ``bit_law.toml`` (:meth:`fragment`),
        ``fitted_config.toml``, the figure, ``run.json`` and ``config.toml``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "calibration.json").write_text(self.to_json() + "\n")
        (out / "bit_law.toml").write_text(self.fragment())
        self.config.save(out / "fitted_config.toml")
        written = [out / "calibration.json", out / "bit_law.toml", out / "fitted_config.toml"]
        if plot:
            written += self.plot(out)
        written += write_run_folder(out, provenance or self._provenance, model=None,
                                    defaults="axial-torsional", config=self.config,
                                    results=["calibration.json"], report=report)
        return written


def _window(t: np.ndarray, window, source: str) -> tuple[float, float]:
    if window is None:
        return float(t[0]), float(t[-1])
    t0, t1 = (float(x) for x in window)
    if not (t0 < t1 and t0 <= t[-1] and t1 >= t[0]):
        raise ConfigError(f"window = {t0:g}:{t1:g} s is outside the record {source} "
                          f"({t[0]:g} to {t[-1]:g} s) or empty", parameter="window")
    return t0, t1


def calibrate(record: str | Path, law: str, *, window: tuple[float, float] | None = None,
              config: Config | None = None, stick_speed: float = STICK_SPEED,
              allow_implausible: bool = False) -> CalibrationResult:
    """Fit the parameters of the bit-rock ``law`` to a measured record by nonlinear least
    squares (:mod:`drillstring.identification.calibration`).

    Parameters
    ----------
    record : a CSV or NetCDF record (:mod:`drillstring.identification.records`) with the time,
        bit speed, torque on bit and weight on bit; with a rate of penetration (``rop``) the
        laws that predict it (thesis, detournay) fit it too.
    law : ``"thesis"``, ``"friction-3-33"``, ``"detournay"`` or ``"stribeck"``.
    window : (t0, t1), s: the part of the record fitted (default all of it).
    config : the starting values (its ``bitrock``; default the Table 4.1 case with the
        laws' defaults); the fitted configuration is this one with the fitted law.
    stick_speed : |omega_bit| below which a sample is stick and excluded, rad/s.

    Raises
    ------
    ConfigError : an unknown law, a missing column or unknown unit, a window outside the
        record, a starting value outside the bounds of the fit.
    """
    from drillstring.config import BIT_LAWS
    from drillstring.identification.calibration import RecordSamples, fit_law
    from drillstring.post.records import read_record

    started = time.time()
    if law not in BIT_LAWS:
        raise ConfigError(f"law = {law!r} is not a bit-rock law; expected one of "
                          f"{', '.join(BIT_LAWS)}", parameter="law")
    if not stick_speed >= 0:
        raise ConfigError(f"stick_speed = {stick_speed} must be >= 0 rad/s",
                          parameter="stick_speed")
    cfg = config if config is not None else axial_torsional_config()
    notes = check_plausible(cfg, allow_implausible=allow_implausible)
    needed = ("bit_speed", "torque_on_bit", "weight_on_bit")
    rec = read_record(record, needed, optional=("rop",))
    t = rec.time
    t0, t1 = _window(t, window, rec.source)
    inside = (t >= t0) & (t <= t1)
    w, torque, wob = (rec.series[q][inside] for q in needed)
    rop = rec.series["rop"][inside] if "rop" in rec.series else None
    stick = np.abs(w) < stick_speed
    off = ~stick & (wob <= 0.0)
    use = ~stick & ~off
    samples = RecordSamples(w[use], torque[use], wob[use], None if rop is None else rop[use])
    cal = fit_law(law, samples, cfg.bitrock)
    out = CalibrationResult()
    out.law = law
    out.parameters = {f"bitrock.{k}": v for k, v in cal.parameters.items()}
    out.standard_errors = {f"bitrock.{k}": v for k, v in cal.standard_errors.items()}
    out.r_squared, out.rms_residual_n_m = cal.r_squared, cal.rms_residual_n_m
    out.residual_mean_n_m, out.residual_max_n_m = cal.residual_mean_n_m, cal.residual_max_n_m
    out.n_samples, out.n_stick, out.n_off_bottom = cal.n_samples, int(stick.sum()), int(off.sum())
    out.stick_speed_rad_s = float(stick_speed)
    out.window_s = [t0, t1]
    out.fitted_quantities = list(cal.fitted_quantities)
    out.record = rec.source
    out.config = cfg.model_copy(update={"bitrock": cal.bitrock})
    out._data = {"omega": samples.omega, "torque": samples.torque,
                 "predicted": cal.predicted_torque, "excluded_omega": w[~use],
                 "excluded_torque": torque[~use]}
    call = python_call("calibrate", config is not None, record=str(record), law=law,
                       window=None if window is None else (t0, t1),
                       stick_speed=None if stick_speed == STICK_SPEED else stick_speed)
    out._provenance = Provenance.of_call("calibrate", call, started, notes)
    return out
