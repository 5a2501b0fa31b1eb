"""The result of ``simulate()``: ``SimulationResult``, the same for both models (its
measures, figures and run folder)."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from drillstring.api.result import Provenance, Result, write_run_folder
from drillstring.config import Config
from drillstring.output.netcdf import write_netcdf
from drillstring.output.runfolder import locked

__all__ = ["SimulationResult"]

# summary keys shown by SimulationResult.text()
_SHOWN = {"axial-torsional": ("status", "status_reason", "controller", "mean_rop_m_s",
                              "stick_slip_factor", "surface_torque_mean_n_m",
                              "hook_load_n", "torque_drag_surface_torque_n_m",
                              "motor_saturated_fraction", "top_drive_stalled",
                              "max_von_mises_pa", "fatigue_damage", "fatigue_damage_reason",
                              "fundamental_frequency_hz", "fundamental_frequency_reason",
                              "bit_lift_off", "lift_off_time_s",
                              "n_steps", "wall_time_s"),
          "full": ("status", "status_reason", "controller", "mean_rop_m_s",
                   "surface_torque_mean_n_m", "motor_saturated_fraction",
                   "top_drive_stalled", "fundamental_frequency_hz",
                   "fundamental_frequency_reason",
                   "first_torsional_frequency_hz", "stick_slip_field_index",
                   "max_nodes_on_wall", "bit_lift_off", "n_steps", "wall_time_s")}
_SHOWN_AT_POSITION = ("axial_speed_frequency_hz", "rotation_speed_frequency_hz",
                      "v_frequency_hz", "theta_z_frequency_hz", "radial_max_steady_m")


class SimulationResult(Result):
    """The response of one simulation and its measures (returned by ``simulate()``), the
    same for both models.

    Attributes
    ----------
    model : str
        ``"axial-torsional"`` or ``"full"``.
    config : Config
        The configuration simulated (options applied).
    dataset : xarray.Dataset
        The response, as written to ``response.nc``: dims ``time`` (and ``mode``; the full
        model also ``position``, the output depths), units in the variables' attributes, the
        configuration and the summary (JSON) in ``attrs``.  Axial-torsional: ``rop``,
        ``bit_speed``, ``weight_on_bit``, ``torque_on_bit``, ``von_mises`` at the critical
        point...; full: also ``radial``, ``v``, ``w``, ``wall_force``... per position.
    summary : dict
        The measures written to ``summary.json``: ``status``, ``model``, ``rpm``, ``fc_n``,
        the mean rate of penetration ``mean_rop_m_s`` (4-50), the stick-slip factor (4-57),
        the largest von Mises stress and the fatigue damage (axial-torsional), the
        frequencies and lateral measures at each position (full), ``n_steps``,
        ``wall_time_s``...
    status : str
        ``"ok"`` when the measures of the steady window mean what they say; otherwise why
        not (``summary["status_reason"]`` says more): ``"lifted-off"`` (the run stopped at a
        lift-off of the bit), ``"off-bottom"``, ``"lifted-off-at-start"``,
        ``"top-drive-stalled"``, ``"top-drive-runaway"`` (a top drive that does not hold its
        set point), ``"stuck"``, ``"non-finite"``, ``"measures-undefined"`` or
        ``"under-resolved"`` (:data:`drillstring.post.status.STATUSES`).  A steady rotation
        is ``"ok"``, with ``summary["fundamental_frequency_hz"]`` None and its reason in
        ``summary["fundamental_frequency_reason"]``.
    window : tuple of float
        The steady window (t0, t1) of the measures and figures, s.
    lift_off_time : float or None
        First time the bit left the rock, s.
    n_steps : int
        Time steps integrated.
    wall_time_s : float
        Wall time of the time stepping, s (the compiled kernels are loaded before the clock
        starts: the first run in a process is not charged for it).
    comparisons : dict of str to xarray.Dataset
        Full model: the responses of the ``compare`` variants (``response_<name>.nc``).
    warnings : list of str
        The implausible inputs run anyway (``allow_implausible``) and the resolution
        warnings, one line each (``run.json`` records them).
    """

    def __init__(self, model: str, config: Config, response, summary: dict,
                 window: tuple[float, float], comparisons: dict[str, xr.Dataset] | None = None,
                 warnings: list[str] | None = None):
        self.model = model
        self.config = config
        self.dataset = response.dataset
        self.summary = summary
        self.status = summary["status"]
        self.window = (float(window[0]), float(window[1]))
        self.lift_off_time = response.lift_off_time
        self.n_steps = response.n_steps
        self.wall_time_s = response.wall_time_s
        self.comparisons = dict(comparisons or {})
        self.warnings = list(warnings or [])
        self._provenance = Provenance("simulate")

    def to_dict(self) -> dict:
        """The summary (what ``summary.json`` holds)."""
        return self.summary

    def text(self) -> str:
        """The headline measures, one ``key: value`` line each (what ``drillstring simulate``
        prints)."""
        s = self.summary
        width = 26 if self.model == "axial-torsional" else 30
        lines = [f"{k:>{width}}: {s[k]}" for k in _SHOWN[self.model]
                 if k in s and not (k.endswith("_reason") and s[k] is None)]
        if self.model == "full":
            p0 = s["positions"][0]
            at = f" @{p0['x_m']:g} m"
            lines += [f"{k + at:>{width}}: {p0[k]}" for k in _SHOWN_AT_POSITION]
        return "\n".join(lines)

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Write the figures of ``drillstring simulate`` into ``out_dir`` and return their
        paths.  Axial-torsional (Figs 4.17-4.20): ``bit_axial.png``, ``bit_speed.png``,
        ``weight_on_bit.png``, ``von_mises.png``, ``bit_speed_spectrum.png`` (with a top
        drive also ``top_and_bit_speed.png`` and ``surface_torque.png``); full (Figs
        3.13-3.24): the radial response, the speeds and lateral motion at each position and
        their spectra, the bit, and with comparisons ``comparison.png``."""
        out = Path(out_dir)
        if self.model == "full":
            from drillstring.output.plots.full import plot_full_comparison, plot_full_simulation

            written = plot_full_simulation(self.dataset, self.window, out)
            if self.comparisons:
                written += plot_full_comparison({"reference": self.dataset, **self.comparisons},
                                                self.window, out)
            return written + self._plot_top(out, self.window)
        from drillstring.output.plots.simulation import plot_simulation

        window = self.window if self.status == "ok" else None
        written = plot_simulation(self.dataset, self.dataset["von_mises"].values, window, out,
                                  {"stress_limit": self.config.integrity.stress_limit})
        return written + self._plot_top(out, window)

    def _plot_top(self, out: Path, window) -> list[Path]:
        """With a top drive: ``top_and_bit_speed.png`` and ``surface_torque.png``."""
        if "top_drive_speed" not in self.dataset:
            return []
        from drillstring.output.plots.top_drive import plot_top_of_string

        return plot_top_of_string(self.dataset, window, out)

    @locked
    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring simulate --out DIR``: ``response.nc``
        (``dataset``), ``summary.json`` (``to_json()``), the figures of ``plot()``,
        ``response_<name>.nc`` per comparison, ``run.json`` and ``config.toml`` (see
        ``drillstring.output.runfolder``) and, with ``report``, ``report.html``.

        ``provenance`` replaces the record of the call (the command line passes its own).
        Returns the paths written.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        write_netcdf(self.dataset, out / "response.nc")
        written = [out / "response.nc"]
        for name, ds in self.comparisons.items():
            write_netcdf(ds, out / f"response_{name}.nc")
            written.append(out / f"response_{name}.nc")
        (out / "summary.json").write_text(self.to_json() + "\n")
        written.append(out / "summary.json")
        if plot:
            written += self.plot(out)
        full = self.model == "full"
        prov = (provenance or self._provenance).with_warnings(self.warnings)
        written += write_run_folder(out, prov, model=self.model,
                                    defaults="thesis" if full else "axial-torsional",
                                    config=self.config,
                                    results=["summary.json", "response.nc"], report=report)
        return written

    def _repr_fields(self) -> dict:
        s = self.summary
        return {"model": self.model, "status": self.status, "rpm": s["rpm"], "fc_n": s["fc_n"],
                "mean_rop_m_s": s.get("mean_rop_m_s"), "window": self.window,
                "n_steps": self.n_steps}
