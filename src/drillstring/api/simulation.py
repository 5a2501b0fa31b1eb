"""Nonlinear dynamics at one operating point: ``simulate()`` -> ``SimulationResult``.

Two models with one interface (their ``simulate`` method): the axial-torsional model of
Section 4.7.1 (``drillstring.dynamics.axial_torsional.AxialTorsionalString``, Table 4.1 case)
and the full 3D model of Chapter 3 (``drillstring.dynamics.full.FullString``, Section 3.7.2,
Appendix F case).  The measures over the steady window are computed here:
``drillstring.post.measures.summarize()`` and
``drillstring.post.full_summary.summarize_full()``; the options are applied by
:mod:`drillstring.api.simulation_options` and the result is
:mod:`drillstring.api.simulation_result`.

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
from typing import Literal

from drillstring import __version__
from drillstring.api.result import Provenance, jsonable, python_call
from drillstring.api.simulation_options import (
    FULL_VARIANTS,
    Model,
    _check_model,
    _variants,
    _with_options,
)
from drillstring.api.simulation_result import SimulationResult
from drillstring.config import (
    Config,
    ConfigError,
    ImplausibleWarning,
    check_plausible,
    with_overrides,
)

__all__ = ["simulate"]

log = logging.getLogger(__name__)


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
        ``"detournay"``, ``"stribeck"`` or ``"rgd"`` (regenerative), in either model, with
        the constants of its configuration section (docs/bit-rock-laws.md).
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


def _resolved(cfg: Config, reduced, model: str, allow_implausible: bool,
              notes: list[str], options: list[str]) -> bool:
    """Check the time step against the reduced model (:func:`drillstring.api.preflight.
    resolution`): refuse (unless allowed) or warn, the warnings appended to ``notes`` and
    issued as ImplausibleWarnings; then log the ``options`` notes of ``simulation_config``
    (after the checks: a refused run prints its error alone).  False when a refused
    resolution check was run anyway."""
    from drillstring.api.preflight import resolution

    more, resolved = resolution(cfg, reduced, model=model, allow_implausible=allow_implausible)
    for note in options:
        log.info(note)
    for message in more:
        warnings.warn(message, ImplausibleWarning, stacklevel=4)
    notes += more
    return resolved


def _status(ds, window, response, cfg: Config, resolved: bool,
            measures: dict | None, undefined: str | None) -> tuple[str, str | None]:
    """The true status of a run (``drillstring.post.status``) and its reason."""
    from drillstring.post.status import measures_status, response_status

    status, reason = response_status(response, cfg, window)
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
    resolved = _resolved(cfg, red, "axial-torsional", allow_implausible, notes, options)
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
    if model.along_string:      # friction along the string (docs/deviated-dynamics.md)
        top.update(_along_string_keys(model))
    if cfg.operation.off_bottom:
        return _off_bottom_result(model, response, sigma, window, top, resolved, notes)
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


def _along_string_keys(model) -> dict:
    """The static hook load and the soft string's rotating surface torque of a run with
    friction along the string (the constant hook load of the free top, N)."""
    wall = model.wall_contact
    return {"hook_load_n": model.prestress().hook_load,
            "torque_drag_surface_torque_n_m": wall.surface_torque,
            "break_off_torque_n_m": wall.break_off_torque}


def _off_bottom_result(model, response, sigma, window, top: dict, resolved: bool,
                       notes: list[str]) -> SimulationResult:
    from drillstring.post.off_bottom import off_bottom_measures, off_bottom_status

    cfg, ds = model.config, response.dataset
    status, reason = off_bottom_status(ds, window, time_step=cfg.simulation.time_step,
                                       top_speed=2 * math.pi * cfg.operation.top_speed_hz,
                                       initial_rotation=cfg.operation.initial_rotation)
    measures, undefined = off_bottom_measures(ds, sigma, window,
                                              cfg.integrity.stick_slip_definition,
                                              response.n_steps, response.wall_time_s,
                                              top_speed=2 * math.pi * cfg.operation.top_speed_hz)
    if status == "ok" and undefined is not None:
        status, reason = "measures-undefined", undefined
    if not resolved:
        status, reason = "under-resolved", "the time step cannot resolve the model"
    summary = {"status": status, "status_reason": reason, "model": "axial-torsional",
               "rpm": cfg.operation.top_speed_hz * 60.0, "fc_n": 0.0, **measures, **top}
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
    resolved = _resolved(cfg, red, "full", allow_implausible, notes, options)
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
