"""Nonlinear dynamics at one operating point: ``simulate()`` -> ``SimulationResult``.

Two models with one interface (their ``simulate`` method): the axial-torsional model of
Section 4.7.1 (``drillstring.dynamics.axial_torsional.AxialTorsionalString``, Table 4.1 case)
and the full 3D model of Chapter 3 (``drillstring.dynamics.full.FullString``, Section 3.7.2,
Appendix F case).  The measures over the steady window are computed here:
``drillstring.post.measures.summarize()`` and
``drillstring.post.full_summary.summarize_full()``.

>>> import drillstring
>>> r = drillstring.simulate(t_end=10.0)
>>> r.status, r.summary["n_steps"]
('ok', 10000)
"""

from __future__ import annotations

import json
import logging
import math
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import xarray as xr

from drillstring import __version__
from drillstring.api.result import (
    Provenance,
    Result,
    jsonable,
    python_call,
    write_run_folder,
)
from drillstring.config import (
    BIT_LAWS,
    Config,
    ConfigError,
    ImplausibleWarning,
    axial_torsional_config,
    check_plausible,
    enforce,
    thesis_config,
    with_overrides,
)
from drillstring.output.runfolder import locked

__all__ = ["FULL_VARIANTS", "MODELS", "SimulationResult", "simulate", "simulation_config"]

log = logging.getLogger(__name__)

MODELS = ("axial-torsional", "full")
Model = Literal["axial-torsional", "full"]
# variants of the full model to run beside it (Figs 3.22-3.24): name -> configuration overrides
FULL_VARIANTS: dict[str, list[str]] = {
    "no-fluid": ["full_model.fluid=false"],
    "linear-structure": ["full_model.geometric_nonlinearity=false"],
}
# summary keys shown by SimulationResult.text()
_SHOWN = {"axial-torsional": ("status", "status_reason", "controller", "mean_rop_m_s",
                              "stick_slip_factor", "surface_torque_mean_n_m",
                              "motor_saturated_fraction", "top_drive_stalled",
                              "max_von_mises_pa", "fatigue_damage", "fundamental_frequency_hz",
                              "fundamental_frequency_reason", "bit_lift_off", "lift_off_time_s",
                              "n_steps", "wall_time_s"),
          "full": ("status", "status_reason", "controller", "mean_rop_m_s",
                   "surface_torque_mean_n_m", "motor_saturated_fraction",
                   "top_drive_stalled", "fundamental_frequency_hz",
                   "fundamental_frequency_reason",
                   "first_torsional_frequency_hz", "stick_slip_field_index",
                   "max_nodes_on_wall", "bit_lift_off", "n_steps", "wall_time_s")}
_SHOWN_AT_POSITION = ("axial_speed_frequency_hz", "rotation_speed_frequency_hz",
                      "v_frequency_hz", "theta_z_frequency_hz", "radial_max_steady_m")


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise ConfigError(f"model: unknown model {model!r}; expected one of "
                          f"{', '.join(MODELS)}")


def _variants(compare: str | Sequence[str] | None) -> list[str]:
    names = [compare] if isinstance(compare, str) else list(compare or [])
    for name in names:
        if name not in FULL_VARIANTS:
            raise ConfigError(f"compare: unknown variant {name!r}; expected one of "
                              f"{', '.join(FULL_VARIANTS)}")
    return names


def simulation_config(config: Config | None = None, *, model: Model = "axial-torsional",
                      t_end: float | None = None, rpm: float | None = None,
                      fc: float | None = None, dt: float | None = None,
                      scheme: str | None = None, lift_off: str | None = None,
                      fluid: bool | None = None,
                      geometric_nonlinearity: bool | None = None,
                      top_drive: str | None = None,
                      bit_law: str | None = None) -> Config:
    """The configuration ``simulate()`` runs: ``config`` (default: the case of ``model``)
    with the options applied (see ``simulate()`` for their meaning).

    A ``t_end`` shorter than the end of the steady window moves the window to
    [0.6 t_end, t_end]; a ``dt`` longer than the output interval makes it the output
    interval (both logged at INFO level on the ``drillstring`` logger).

    Examples
    --------
    >>> from drillstring.api.simulation import simulation_config
    >>> cfg = simulation_config(t_end=20.0, rpm=90.0)
    >>> cfg.simulation.window, cfg.operation.top_speed_hz
    ([12.0, 20.0], 1.5)
    """
    cfg, notes = _with_options(config, model=model, t_end=t_end, rpm=rpm, fc=fc, dt=dt,
                               scheme=scheme, lift_off=lift_off, fluid=fluid,
                               geometric_nonlinearity=geometric_nonlinearity,
                               top_drive=top_drive, bit_law=bit_law)
    for note in notes:
        log.info(note)
    return cfg


def _with_options(config: Config | None, *, model: str, t_end, rpm, fc, dt, scheme, lift_off,
                  fluid, geometric_nonlinearity, top_drive=None,
                  bit_law=None) -> tuple[Config, list[str]]:
    """``simulation_config()`` and its notes (not logged yet)."""
    _check_model(model)
    full = model == "full"
    if not full and (fluid is not None or geometric_nonlinearity is not None):
        raise ConfigError("fluid and geometric_nonlinearity: options of model='full'")
    cfg = config if config is not None else (thesis_config() if full
                                             else axial_torsional_config())
    over, notes = [], []
    if rpm is not None:
        over.append(f"operation.top_speed_hz={float(rpm) / 60.0!r}")
    if fc is not None:
        over.append(f"operation.static_bit_force={float(fc)!r}")
    if fluid is not None:
        over.append(f"full_model.fluid={str(bool(fluid)).lower()}")
    if geometric_nonlinearity is not None:
        over.append(f"full_model.geometric_nonlinearity={str(bool(geometric_nonlinearity)).lower()}")
    sim = cfg.simulation
    if t_end is not None:
        t_end = float(t_end)
        over.append(f"simulation.t_end={t_end!r}")
        if 0 < t_end < sim.window[1]:  # keep a window inside the shorter run
            over.append(f"simulation.window=[{0.6 * t_end!r}, {t_end!r}]")
            notes.append(f"note: window set to [{0.6 * t_end:g}, {t_end:g}] s to fit t_end")
    if dt is not None:
        dt = float(dt)
        over.append(f"simulation.time_step={dt!r}")
        if dt > sim.output_interval:
            over.append(f"simulation.output_interval={dt!r}")
            notes.append(f"note: output interval set to the time step {dt:g} s")
    if scheme is not None:
        over.append(f'simulation.scheme="{scheme}"')
    if lift_off is not None:
        over.append(f'simulation.lift_off="{lift_off}"')
    if top_drive is not None:
        over.append(f'top_drive.controller="{top_drive}"')
    if bit_law is not None:
        if bit_law not in BIT_LAWS:
            raise ConfigError(f"bit_law: unknown law {bit_law!r}; expected one of "
                              f"{', '.join(BIT_LAWS)}", parameter="bit_law")
        over.append(f'bitrock.law="{bit_law}"')
    cfg = with_overrides(cfg, over)
    if full and cfg.bitrock.law == "rgd":
        raise ConfigError("bitrock.law = 'rgd' (regenerative) runs in the axial-torsional model "
                          "only", parameter="bit_law" if bit_law else "bitrock.law")
    return cfg, notes


def simulate(config: Config | None = None, *, model: Model = "axial-torsional",
             t_end: float | None = None, rpm: float | None = None, fc: float | None = None,
             dt: float | None = None, scheme: Literal["newton", "fixed-point"] | None = None,
             lift_off: Literal["bounce", "stop"] | None = None, fluid: bool | None = None,
             geometric_nonlinearity: bool | None = None,
             compare: str | Sequence[str] | None = None,
             top_drive: Literal["imposed", "stiff-pi", "soft-torque", "z-torque"] | None = None,
             bit_law: str | None = None,
             progress: bool = False, allow_implausible: bool = False) -> SimulationResult:
    """Simulate the drill string at one operating point and measure the steady response.

    Parameters
    ----------
    config : Config, optional
        The drill string and its settings; default ``axial_torsional_config()`` (Table
        4.1) for the axial-torsional model and ``thesis_config()`` (Appendix F) for the full
        model.
    model : str
        ``"axial-torsional"``: the axial-torsional model of Section 4.7.1 (Eqs 4-35 to 4-47);
        ``"full"``: the full 3D model of Chapter 3 (Eq. 3-46 reduced by 3-48 to 3-51).
    t_end : float, optional
        Simulated time, s (default ``simulation.t_end``: 100 s, full model 250 s).  A shorter
        run than the steady window moves the window to [0.6 t_end, t_end].
    rpm : float, optional
        Top speed Omega, RPM (sets ``operation.top_speed_hz``).
    fc : float, optional
        Static reaction of the rock on the bit f_c, N (``operation.static_bit_force``).
    dt : float, optional
        Time step, s (``simulation.time_step``; default 1e-3).
    scheme : str, optional
        Iterations of the implicit Newmark step (Appendix D; ``simulation.scheme``):
        ``"newton"`` or ``"fixed-point"``.
    lift_off : str, optional
        When the bit leaves the rock (``simulation.lift_off``): ``"bounce"`` goes on with
        the bit off the rock, ``"stop"`` ends the run.
    fluid : bool, optional
        Full model: with the drilling fluid (M_f, C_f, K_f, the axial fluid force;
        ``full_model.fluid``).
    geometric_nonlinearity : bool, optional
        Full model: with the geometric and gyroscopic forces f_se, f_ke (3-11, 3-26);
        False leaves the bit-rock law and the wall contact the only nonlinearities.
    compare : str or sequence of str, optional
        Full model: also run these variants (``"no-fluid"``, ``"linear-structure"``;
        Figs 3.22-3.24); their responses are ``SimulationResult.comparisons`` and their
        measures ``summary["compare_<name>"]``.
    top_drive : str, optional
        The top boundary (``top_drive.controller``; docs/top-drive.md), in both models:
        ``"imposed"`` (the thesis' imposed top speed), or a top drive turned by a speed
        controller, ``"stiff-pi"``, ``"soft-torque"`` or ``"z-torque"``, with the set point
        the top speed.
    bit_law : str, optional
        The bit-rock law (``bitrock.law``): ``"thesis"`` (3-31), ``"friction-3-33"``,
        ``"detournay"``, ``"stribeck"`` or ``"rgd"`` (regenerative; axial-torsional model
        only), with the constants of its configuration section (docs/bit-rock-laws.md).
    progress : bool
        Show a progress bar (tqdm) on stderr.
    allow_implausible : bool
        Run a configuration outside the plausible ranges of the configuration reference, or
        a time step that cannot resolve the model (:mod:`drillstring.dynamics.resolution`),
        anyway: an :class:`~drillstring.config.ImplausibleWarning` instead of the error,
        recorded in ``SimulationResult.warnings`` and the run folder's ``run.json``.

    Returns
    -------
    SimulationResult
        The response (an xarray Dataset), the summary measures, the configuration; its
        ``status`` is ``"ok"`` only when the measures mean what they say
        (:data:`drillstring.post.status.STATUSES`).

    Raises
    ------
    ConfigError
        for invalid options or configuration (the message names the setting).
    ImplausibleError
        for a value outside its plausible range or a time step that cannot resolve the
        model (names the key, the value and the limit), unless ``allow_implausible``.
    IntegrationError
        when a time step does not converge even after 12 halvings (names the time).

    Examples
    --------
    >>> import drillstring
    >>> r = drillstring.simulate(t_end=20.0, rpm=90.0, fc=95e3)
    >>> r.summary["rpm"], r.summary["fc_n"], r.window
    (90.0, 95000.0, (12.0, 20.0))
    >>> r.dataset["bit_speed"].attrs["units"]
    'rad/s'
    """
    started = time.time()
    _check_model(model)
    variants = _variants(compare)
    if variants and model != "full":
        raise ConfigError("compare: variants of model='full' only")
    cfg, options = _with_options(config, model=model, t_end=t_end, rpm=rpm, fc=fc, dt=dt,
                                 scheme=scheme, lift_off=lift_off, fluid=fluid,
                                 geometric_nonlinearity=geometric_nonlinearity,
                                 top_drive=top_drive, bit_law=bit_law)
    notes = check_plausible(cfg, allow_implausible=allow_implausible)
    for message in notes:
        warnings.warn(message, ImplausibleWarning, stacklevel=2)
    if model == "full":
        result = _simulate_full(cfg, variants, progress, allow_implausible, notes, options)
    else:
        result = _simulate_axial_torsional(cfg, progress, allow_implausible, notes, options)
    call = python_call("simulate", config is not None,
                       model=None if model == "axial-torsional" else model, t_end=t_end,
                       rpm=rpm, fc=fc, dt=dt, scheme=scheme, lift_off=lift_off, fluid=fluid,
                       geometric_nonlinearity=geometric_nonlinearity, compare=variants,
                       top_drive=top_drive, bit_law=bit_law,
                       allow_implausible=allow_implausible or None)
    result._provenance = Provenance.of_call("simulate", call, started, result.warnings)
    return result


def _resolved(cfg: Config, reduced, values_per_sample: int, allow_implausible: bool,
              notes: list[str], options: list[str]) -> bool:
    """Check the time step against the reduced model (``dynamics.resolution``): refuse
    (unless allowed) or warn, the warnings appended to ``notes`` and issued as
    ImplausibleWarnings; then log the ``options`` notes of ``simulation_config`` (after the
    checks: a refused run prints its error alone).  False when a refused resolution check
    was run anyway."""
    from drillstring.dynamics.resolution import resolution_findings

    findings = resolution_findings(cfg.simulation, reduced.top_speed,
                                   reduced.modes.frequency_hz, list(reduced.modes.types),
                                   values_per_sample=values_per_sample)
    more = enforce(findings, allow_implausible=allow_implausible)
    for note in options:
        log.info(note)
    for message in more:
        warnings.warn(message, ImplausibleWarning, stacklevel=4)
    notes += more
    return not any(f.refused and f.parameter == "simulation.time_step" for f in findings)


def _status(ds, window, response, cfg: Config, resolved: bool,
            measures: dict | None, undefined: str | None) -> tuple[str, str | None]:
    """The true status of a run (``drillstring.post.status``) and its reason."""
    from drillstring.post.status import measures_status, run_status

    status, reason = run_status(ds, window, stopped=response.status != "ok",
                                lift_off_time=response.lift_off_time,
                                lift_off_count=response.lift_off_count,
                                time_step=cfg.simulation.time_step,
                                top_speed=2 * math.pi * cfg.operation.top_speed_hz)
    if status == "ok" and undefined is not None:
        status, reason = "measures-undefined", undefined
    if status == "ok" and measures is not None:
        status, reason = measures_status(measures)
    if not resolved:      # the cause of whatever else went wrong
        status, reason = "under-resolved", (
            "the time step cannot resolve the model (see the warnings)"
            + ("" if status == "ok" else f"; and {status}: {reason}"))
    return status, reason


def _simulate_axial_torsional(cfg: Config, progress: bool, allow_implausible: bool,
                              notes: list[str], options: list[str]) -> SimulationResult:
    from drillstring.dynamics.axial_torsional import AxialTorsionalString
    from drillstring.post.measures import critical_element, critical_stress, summarize
    from drillstring.post.top_drive import top_of_string

    model = AxialTorsionalString(cfg)
    critical_element(model, cfg.integrity.critical_point_x, cfg.integrity.critical_side)
    red = model.reduced_model
    resolved = _resolved(cfg, red, 2 * red.size + 8, allow_implausible, notes, options)
    response = model.simulate(progress=progress)
    window = tuple(cfg.simulation.window)
    ds = response.dataset
    sigma, axial, torque, e = critical_stress(model, response, cfg.integrity)
    ds["von_mises"] = ("time", sigma, {"units": "Pa", "long_name": "von Mises stress at the "
                                       f"critical point (element {e}, Appendix I)"})
    ds["critical_axial_force"] = ("time", axial, {"units": "N", "long_name": "tension > 0"})
    ds["critical_torque"] = ("time", torque, {"units": "N m"})
    top = top_of_string(model, ds, window)
    measures, undefined = None, None
    if response.status == "ok":
        try:
            measures = summarize(model, response, cfg.integrity, window)
        except ValueError as err:       # e.g. the bit does not advance in the window
            undefined = str(err)
    status, reason = _status(ds, window, response, cfg, resolved, measures, undefined)
    if measures is None:
        measures = {"bit_lift_off": response.lift_off_time is not None,
                    "lift_off_time_s": response.lift_off_time,
                    "lift_off_count": response.lift_off_count, "n_steps": response.n_steps,
                    "wall_time_s": response.wall_time_s}
    summary = {"status": status, "status_reason": reason, "model": "axial-torsional",
               "rpm": cfg.operation.top_speed_hz * 60.0, "fc_n": cfg.operation.static_bit_force,
               **measures, **top}
    ds.attrs.update({"config": cfg.to_toml(), "drillstring_version": __version__,
                     "summary": json.dumps(jsonable(summary))})
    return SimulationResult("axial-torsional", cfg, response, summary, window, warnings=notes)


def _run_full(model, label: str, progress: bool):
    cfg = model.config
    log.info(f"simulating {label}: {cfg.simulation.t_end:g} s, "
             f"{model.reduced_model.reduced.size} modes, dt = {cfg.simulation.time_step:g} s")
    return model.simulate(progress=progress)


def _simulate_full(cfg: Config, variants: list[str], progress: bool, allow_implausible: bool,
                   notes: list[str], options: list[str]) -> SimulationResult:
    from drillstring.dynamics.full import FullString
    from drillstring.post.full_summary import summarize_full
    from drillstring.post.top_drive import top_of_string

    model = FullString(cfg)
    red = model.reduced_model.reduced
    per_sample = 2 * red.size + 7 + 12 * len(cfg.full_model.positions)
    resolved = _resolved(cfg, red, per_sample, allow_implausible, notes, options)
    response = _run_full(model, "the full 3D model", progress)
    ds = response.dataset
    window = tuple(cfg.simulation.window)
    if ds.time.values[-1] < window[1]:        # lifted off early: measure what there is
        window = (0.6 * float(ds.time.values[-1]), float(ds.time.values[-1]))
    # the basis holds the lowest torsional modes: no second eigen-solution unless it has none
    torsional = red.modes.frequencies_of("torsional")
    if torsional.size == 0:
        torsional = model.string.modes(fluid_terms=model.fluid_terms).frequencies_of("torsional")
    measures = summarize_full(ds, window, float(torsional[0]))
    top = top_of_string(model, ds, window)
    status, reason = _status(ds, window, response, cfg, resolved, measures, None)
    summary = {"status": status, "status_reason": reason, "model": "full",
               "rpm": cfg.operation.top_speed_hz * 60.0, "fc_n": cfg.operation.static_bit_force,
               "fluid": cfg.full_model.fluid,
               "geometric_nonlinearity": cfg.full_model.geometric_nonlinearity,
               **measures,
               "bit_lift_off": response.lift_off_time is not None,
               "lift_off_time_s": response.lift_off_time,
               "lift_off_count": response.lift_off_count,
               "n_steps": response.n_steps, "wall_time_s": response.wall_time_s,
               "n_modes": int(red.size), **top}
    ds.attrs.update({"drillstring_version": __version__,
                     "summary": json.dumps(jsonable(summary))})
    comparisons = {}
    for name in variants:
        r = _run_full(FullString(with_overrides(cfg, FULL_VARIANTS[name])), name, progress)
        comparisons[name] = r.dataset
        summary[f"compare_{name}"] = summarize_full(r.dataset, window)
    return SimulationResult("full", cfg, response, summary, window, comparisons, notes)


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
        self.dataset.to_netcdf(out / "response.nc")
        written = [out / "response.nc"]
        for name, ds in self.comparisons.items():
            ds.to_netcdf(out / f"response_{name}.nc")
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
