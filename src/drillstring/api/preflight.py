"""What every analysis does with its configuration before it simulates: the options shared by
the commands applied (the bit-rock law, the top drive), then the configurations it will run
checked (issue 18): each value against its plausible range
(:func:`drillstring.config.check_plausible`) and the time step against the highest retained
mode and the rotation per step (:mod:`drillstring.dynamics.resolution`).

``simulate`` checks its one configuration; the studies (``monte_carlo``, ``identify``,
``optimize``, ``sweep``, ``top_drive_map``) check every configuration they will run -- a grid
point, a variant -- in the calling process, before the first run starts: a refused value is
one error naming the key, the value and the limit, never a failure halfway through a study or
inside a worker.  With ``allow_implausible`` the refused findings become
:class:`~drillstring.config.ImplausibleWarning` s, returned (one line each) for the run's
provenance.

The retained modes depend on the configuration but not on the top speed, so a grid over top
speeds builds the reduced model once per other setting (0.1 s for the axial-torsional model of
Table 4.1, 0.3 s for the full model of Appendix F once its first build in the process is
done).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

from drillstring.config import Config, ImplausibleWarning, check_plausible, enforce

__all__ = ["check_runs", "resolution", "stored_values_per_sample", "with_run_options"]


def with_run_options(cfg: Config, *, model: str = "axial-torsional",
                     bit_law: str | None = None, top_drive: str | None = None) -> Config:
    """``cfg`` with the bit-rock law ``bit_law`` (``bitrock.law``) and the top boundary
    ``top_drive`` (``top_drive.controller``) where given, as ``simulate`` applies them
    (:func:`drillstring.api.simulation_options.simulation_config`: an unknown law or
    controller, or the regenerative law with a top drive, are refused, naming the option)."""
    if bit_law is None and top_drive is None:
        return cfg
    from drillstring.api.simulation_options import simulation_config

    return simulation_config(cfg, model=model, bit_law=bit_law, top_drive=top_drive)


def stored_values_per_sample(model: str, reduced, cfg: Config) -> int:
    """Floats a run of ``model`` holds per output sample (the size check of
    :func:`~drillstring.dynamics.resolution.resolution_findings`): the modal displacements and
    velocities of the reduced model ``reduced`` and the recorded outputs (axial-torsional: 8;
    full: 7, and 12 per output position)."""
    if model == "full":
        return 2 * reduced.size + 7 + 12 * len(cfg.full_model.positions)
    return 2 * reduced.size + 8


def _reduced(model: str, cfg: Config):
    if model == "full":
        from drillstring.dynamics.full import FullString

        return FullString(cfg).reduced_model.reduced
    from drillstring.dynamics.axial_torsional import AxialTorsionalString

    return AxialTorsionalString(cfg).reduced_model


def resolution(cfg: Config, reduced, *, model: str, allow_implausible: bool = False,
               t_end: float | None = None) -> tuple[list[str], bool]:
    """The resolution and size findings of running ``cfg`` on the reduced model ``reduced``
    (its retained modes; the top speed is ``cfg``'s): refused unless ``allow_implausible``,
    else warnings.  Returns (the warnings, one line each, not yet issued; whether the time
    step resolves the model, False when a refused step is run anyway).

    Raises
    ------
    ImplausibleError
        for a refused finding unless ``allow_implausible`` (names ``simulation.time_step``,
        ``simulation.t_end`` or ``simulation.output_interval``).
    """
    import math

    from drillstring.dynamics.resolution import resolution_findings

    findings = resolution_findings(cfg.simulation, 2 * math.pi * cfg.operation.top_speed_hz,
                                   reduced.modes.frequency_hz, list(reduced.modes.types),
                                   t_end=t_end,
                                   values_per_sample=stored_values_per_sample(model, reduced,
                                                                              cfg))
    notes = enforce(findings, allow_implausible=allow_implausible)
    resolved = not any(f.refused and f.parameter == "simulation.time_step" for f in findings)
    return notes, resolved


def _structure_key(cfg: Config) -> str:
    """The configuration without its top speed: what the retained modes depend on."""
    dump: dict[str, Any] = cfg.model_dump(mode="json")
    dump["operation"].pop("top_speed_hz", None)
    return repr(dump)


def check_runs(configs: Config | Sequence[Config], *, model: str = "axial-torsional",
               allow_implausible: bool = False, t_end: float | None = None,
               stacklevel: int = 3) -> list[str]:
    """Check the configurations an analysis will run, before it runs them: the plausible
    ranges of each and its time step against its retained modes and its top speed
    (:func:`resolution`; ``t_end`` replaces ``simulation.t_end`` where the analysis sets the
    run length itself).  The warnings (each once, in order) are issued as
    :class:`~drillstring.config.ImplausibleWarning` s and returned.

    Raises
    ------
    ImplausibleError
        for the first refused value or time step, unless ``allow_implausible``.
    """
    cfgs = [configs] if isinstance(configs, Config) else list(configs)
    notes: list[str] = []
    for cfg in cfgs:
        notes += check_plausible(cfg, allow_implausible=allow_implausible)
    reduced: dict[str, Any] = {}
    for cfg in cfgs:
        key = _structure_key(cfg)
        if key not in reduced:
            reduced[key] = _reduced(model, cfg)
        notes += resolution(cfg, reduced[key], model=model,
                            allow_implausible=allow_implausible, t_end=t_end)[0]
    notes = list(dict.fromkeys(notes))
    for message in notes:
        warnings.warn(message, ImplausibleWarning, stacklevel=stacklevel)
    return notes
