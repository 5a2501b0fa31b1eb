"""The stick-slip map of the top-drive controllers (issue 15; docs/top-drive.md).

The axial-torsional model run with each controller (``top_drive.controller``) over a range of
top speeds (the set point), with the stick-slip factor (4-57), the mean rate of penetration
(4-50), the surface torque and the top-drive speed range over the steady window, and the
reflection coefficient R(f) of each controller's top
(:func:`drillstring.interactions.top.reflection.reflection_coefficient`).  One run at a time,
in this process (a 100 s run takes about 0.3 s).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from drillstring.config import TOP_DRIVE_CONTROLLERS, Config, ConfigError, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import IntegrationError
from drillstring.interactions.top.reflection import reflection_coefficient
from drillstring.post.integrity import mean_rate_of_penetration, stick_slip_factor
from drillstring.post.measures import fundamental_frequency
from drillstring.post.top_drive import top_drive_status, top_of_string

__all__ = ["MAP_KEYS", "check_controllers", "map_point", "reflection_curves", "run_map"]

#: the measures of one point of the map
MAP_KEYS = ("stick_slip_factor", "mean_rop_m_s", "fundamental_frequency_hz",
            "surface_torque_mean_n_m", "surface_torque_max_n_m", "top_speed_min_rad_s",
            "top_speed_max_rad_s")


def check_controllers(controllers: Sequence[str]) -> list[str]:
    """The controllers, checked (unknown names: ConfigError naming ``controllers``)."""
    names = list(controllers)
    for name in names:
        if name not in TOP_DRIVE_CONTROLLERS:
            raise ConfigError(f"controllers: unknown controller {name!r}; expected one of "
                              f"{', '.join(TOP_DRIVE_CONTROLLERS)}", parameter="controllers")
    if not names:
        raise ConfigError("controllers: no controller given", parameter="controllers")
    return names


def map_point(base: Config, controller: str, rpm: float, t_end: float,
              window: tuple[float, float]) -> dict:
    """The measures of one run (``MAP_KEYS``, ``status``; ``error`` when the run failed or
    its status is not ``"ok"``: ``"top-drive-runaway"``, ``"top-drive-stalled"``...;
    ``fundamental_frequency_hz`` None for a steady rotation, as in ``simulate``'s summary)
    and, with a top drive, the share of the window at a torque limit
    (``motor_saturated_fraction``)."""
    cfg = with_overrides(base, [f'top_drive.controller="{controller}"',
                                f"operation.top_speed_hz={rpm / 60.0!r}",
                                f"simulation.t_end={t_end!r}",
                                f"simulation.window=[{window[0]!r}, {window[1]!r}]"])
    model = AxialTorsionalString(cfg)
    record: dict = {"controller": controller, "rpm": float(rpm)}
    try:
        response = model.simulate()
    except IntegrationError as err:
        return {**record, "status": "failed", "error": str(err)}
    ds = response.dataset
    top = top_of_string(model, ds, window)
    t, (t0, t1) = ds["time"].values, window
    if response.status != "ok" or t[-1] < t1:
        return {**record, "status": response.status, **top,
                "error": f"the run ended at t = {t[-1]:.3f} s, before the end of the window"}
    speed = ds["bit_speed"].values
    status = top_drive_status(t, ds.get("top_drive_speed"), window,
                              2 * math.pi * cfg.operation.top_speed_hz)
    try:        # a stalled top drive: the bit hardly turns, the factor may be undefined
        measures = {"stick_slip_factor": stick_slip_factor(
                        t, speed, t0, t1, definition=cfg.integrity.stick_slip_definition),
                    "mean_rop_m_s": mean_rate_of_penetration(t, ds["rop"].values, t0, t1)}
    except ValueError as err:
        return {**record, "status": status[0] if status[1] else "measures-undefined",
                **top, "error": status[1] or str(err)}
    try:        # the same rule as simulate's summary: a steady rotation has None
        fundamental, why = fundamental_frequency(t, speed, t0, t1)
    except ValueError as err:
        return {**record, "status": "measures-undefined", **measures, **top,
                "error": str(err)}
    return {**record, "status": status[0], **measures, "fundamental_frequency_hz": fundamental,
            "fundamental_frequency_reason": why, **top,
            **({} if status[1] is None else {"error": status[1]})}


def run_map(base: Config, controllers: Sequence[str], rpms: Sequence[float], t_end: float,
            window: tuple[float, float],
            progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """:func:`map_point` for every controller and top speed (RPM), in that order."""
    total, records = len(controllers) * len(rpms), []
    for name in controllers:
        for rpm in rpms:
            records.append(map_point(base, name, float(rpm), t_end, window))
            if progress is not None:
                progress(len(records), total)
    return records


def reflection_curves(base: Config, controllers: Sequence[str], frequency_hz: np.ndarray
                      ) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, dict]]:
    """|R(f)| of each controller (``imposed``: R = 1) at the frequencies ``frequency_hz``
    and the tuning frequencies f_c (where SoftTorque's dip is), and the controllers' gains
    (SI units).  Returns (frequencies, curves, gains)."""
    models = {name: AxialTorsionalString(with_overrides(
        base, [f'top_drive.controller="{name}"'])) for name in controllers if name != "imposed"}
    gains = {name: m.top_drive_gains for name, m in models.items()}
    f = np.unique(np.concatenate([frequency_hz,
                                  [g.tuning_frequency_hz for g in gains.values()]]))
    curves = {name: (np.ones_like(f) if name == "imposed"
                     else reflection_coefficient(gains[name], f)) for name in controllers}
    return f, curves, {name: g._asdict() for name, g in gains.items()}
