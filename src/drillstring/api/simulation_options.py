"""The options of ``simulate()`` applied to a configuration: ``simulation_config()``.

The models (``MODELS``), the variants of the full model (``FULL_VARIANTS``, Figs 3.22-3.24)
and the command-line-like options (``t_end``, ``rpm``, ``fc``, ``dt``, ...) turned into
configuration overrides; :mod:`drillstring.api.simulation` runs the result.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Literal

from drillstring.config import (
    BIT_LAWS,
    Config,
    ConfigError,
    axial_torsional_config,
    thesis_config,
    with_overrides,
)

__all__ = ["FULL_VARIANTS", "MODELS", "simulation_config"]

log = logging.getLogger(__name__)

MODELS = ("axial-torsional", "full")
Model = Literal["axial-torsional", "full"]
# variants of the full model to run beside it (Figs 3.22-3.24): name -> configuration overrides
FULL_VARIANTS: dict[str, list[str]] = {
    "no-fluid": ["full_model.fluid=false"],
    "linear-structure": ["full_model.geometric_nonlinearity=false"],
}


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
    >>> from drillstring.api.simulation_options import simulation_config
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
    return cfg, notes
