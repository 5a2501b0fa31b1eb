"""Measures of the top of the string (issue 15): surface torque and top-drive speed.

The surface torque is the torque at the top of the string, the elastic torque of the top
element k_0 (theta_0 - theta_1) (what a torque sub under the top drive reads).  With the
imposed top speed of the thesis the top turns at Omega; with a top drive the response holds
``top_drive_speed``, ``motor_torque`` and ``surface_torque``
(:mod:`drillstring.dynamics.top_drive`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SPEED_BAND", "STALL_FRACTION", "add_surface_torque", "top_drive_status",
           "top_measures", "top_of_string"]

#: the top drive has stalled when its speed at the end of the run is below this fraction of
#: the set point
STALL_FRACTION = 0.1
#: the top drive holds its set point omega_sp while its speed stays in (1 +- SPEED_BAND)
#: omega_sp over the steady window; outside it has run away (the controllers that hold the
#: set point swing by 25 % at most in the Table 4.1 map, a Z-Torque runaway by 180-410 %)
SPEED_BAND = 0.5


def _rpm(speed: float) -> str:
    return f"{speed * 30 / math.pi:.4g} RPM"


def top_drive_status(t: np.ndarray, top_speed, window: tuple[float, float],
                     set_point: float) -> tuple[str, str | None]:
    """(status, reason) of the top drive: ``"top-drive-stalled"`` when its speed at the end
    of the run is below ``STALL_FRACTION`` of the set point (rad/s), else
    ``"top-drive-runaway"`` when its speed (rad/s, ``top_speed`` at the times ``t``, s)
    leaves the band (1 +- ``SPEED_BAND``) of the set point in the window (t0, t1), s; else
    ``("ok", None)``, and so for an imposed top speed (``top_speed`` None)."""
    if top_speed is None:
        return "ok", None
    speed, t0, t1 = np.asarray(top_speed, dtype=float), *window
    if speed[-1] < STALL_FRACTION * set_point:
        return "top-drive-stalled", (f"the top drive turns at {_rpm(speed[-1])} at the end: "
                                     f"below {100 * STALL_FRACTION:g} % of the set point "
                                     f"{_rpm(set_point)} (a motor torque limit below the "
                                     "string's torque)")
    w = (t >= t0) & (t <= t1)
    if not w.any():
        return "ok", None
    lo, hi = float(speed[w].min()), float(speed[w].max())
    if lo < (1 - SPEED_BAND) * set_point or hi > (1 + SPEED_BAND) * set_point:
        return "top-drive-runaway", (f"the top drive turns at {lo * 30 / math.pi:.4g}-"
                                     f"{_rpm(hi)} in the steady window [{t0:g}, {t1:g}] "
                                     f"s: outside the band +-{100 * SPEED_BAND:g} % of the "
                                     "set point "
                                     f"{_rpm(set_point)} (the controller does not hold it)")
    return "ok", None


def top_measures(t: np.ndarray, surface_torque: np.ndarray, top_speed: np.ndarray,
                 motor_torque: np.ndarray | None, window: tuple[float, float],
                 controller: str, set_point: float, limits: tuple[float, float]) -> dict:
    """The summary keys of the top over the window (t0, t1), s: surface torque mean and
    largest (N m), top speed range (rad/s), the controller and, with a top drive, the share
    of the window the motor spends at a torque limit and whether it stalled."""
    t0, t1 = window
    w = (t >= t0) & (t <= t1)
    if not w.any():
        w = np.ones(t.size, dtype=bool)
    out = {"controller": controller,
           "surface_torque_mean_n_m": float(surface_torque[w].mean()),
           "surface_torque_max_n_m": float(surface_torque[w].max()),
           "top_speed_min_rad_s": float(top_speed[w].min()),
           "top_speed_max_rad_s": float(top_speed[w].max())}
    if motor_torque is not None:
        lo, hi = limits
        m = motor_torque[w]
        out["motor_torque_mean_n_m"] = float(m.mean())
        out["motor_saturated_fraction"] = float(((m >= hi) | (m <= lo)).mean())
        out["top_drive_stalled"] = (top_drive_status(t, top_speed, window, set_point)[0]
                                    == "top-drive-stalled")
    return out


def add_surface_torque(model, ds) -> None:
    """Add the surface torque ``surface_torque`` (N m) to a response ``ds`` of an
    imposed-speed run of the axial-torsional ``model`` that does not hold it yet: the
    elastic torque of the top element, from q (a run with a top drive holds it from its
    integration)."""
    if model.has_top_drive or "surface_torque" in ds:
        return
    from drillstring.dynamics.top_drive import top_element_stiffness

    k0 = top_element_stiffness(model.mesh)
    rows = model.response_basis[[model.dof(0, "theta_x"), model.dof(1, "theta_x")]]
    ds["surface_torque"] = ("time", k0 * (ds["q"].values @ (rows[0] - rows[1])), {
        "units": "N m", "long_name": "torque at the top of the string (top element)"})


def top_of_string(model, ds, window: tuple[float, float]) -> dict:
    """The summary keys of the top (:func:`top_measures`) of a response ``ds`` of the
    axial-torsional ``model``; for an imposed-speed run the surface torque is added to ``ds``
    first (:func:`add_surface_torque`)."""
    t, top = ds["time"].values, model.config.top_drive
    set_point = 2 * math.pi * model.config.operation.top_speed_hz
    add_surface_torque(model, ds)
    speed = (ds["top_drive_speed"].values if model.has_top_drive
             else np.full(t.size, set_point))
    motor = ds["motor_torque"].values if model.has_top_drive else None
    return top_measures(t, ds["surface_torque"].values, speed, motor, window, top.controller,
                        set_point, (top.min_torque, top.max_torque))
