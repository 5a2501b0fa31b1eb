"""The status of a simulation: ``"ok"`` only when the measures of its steady window mean
what they say.

A run can reach its end and still not describe drilling: the bit may have left the rock for
good (``lift_off = "bounce"`` goes on without it), left it at the very first step (the
initial state does not hold the bit on the rock), never turned (stuck), the top drive may
have stalled or run away from its set point
(:func:`drillstring.post.top_drive.top_drive_status`), or the response may hold NaN or
infinite values.  :func:`run_status` names the first of these that applies,
:func:`measures_status` the measures that are NaN or infinite (but a fatigue damage of
+inf, which :mod:`drillstring.post.integrity` defines as a static failure: the mean stress
at or above the ultimate stress).  ``drillstring.simulate`` puts the
status and its reason into the summary (``status``, ``status_reason``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from drillstring.post.top_drive import top_drive_status

__all__ = ["INFINITE_ALLOWED", "STATUSES", "STUCK_AT_START", "STUCK_FRACTION", "measures_status",
           "response_status", "run_status"]

#: status -> what it means
STATUSES = {
    "ok": "the run reached its end with the bit drilling in the steady window",
    "lifted-off": "the run stopped when the bit left the rock (simulation.lift_off = 'stop')",
    "off-bottom": "the bit left the rock and did not come back (or was off it throughout "
                  "the steady window)",
    "lifted-off-at-start": "the bit left the rock at the first time step: the initial state "
                           "does not hold it on the rock",
    "top-drive-stalled": "the top drive (top_drive.controller) turns at the end of the run "
                         "below 10 % of its set point (post.top_drive.STALL_FRACTION)",
    "top-drive-runaway": "the top drive's speed leaves the band +-50 % of its set point in "
                         "the steady window (post.top_drive.SPEED_BAND): the controller "
                         "does not hold it",
    "stuck": "the bit never left stick in the steady window",
    "non-finite": "the response or its measures hold NaN or infinite values",
    "measures-undefined": "the measures of the steady window cannot be computed",
    "under-resolved": "the time step cannot resolve the model (run anyway with "
                      "allow_implausible); comes before any other status, which its reason "
                      "names",
}

#: the bit is stuck when its speed stays below this fraction of the top speed
STUCK_FRACTION = 0.01


def run_status(ds, window: tuple[float, float], *, stopped: bool,
               lift_off_time: float | None, lift_off_count: int, time_step: float,
               top_speed: float, untwisted_start: bool = False) -> tuple[str, str | None]:
    """(status, reason) of a response ``ds`` (with ``time``, ``bit_speed``, ``rop`` and
    ``in_contact``; with a top drive ``top_drive_speed``): the first of non-finite,
    lifted-off (``stopped``), off-bottom, lifted-off-at-start, top-drive-stalled,
    top-drive-runaway and stuck that applies, else ``("ok", None)``.

    ``window`` is the steady window (s), ``time_step`` the step (s) and ``top_speed`` the
    imposed speed Omega (rad/s), the top drive's set point.  ``untwisted_start``: a run with
    friction along the string from the untwisted start of the thesis; a stuck one has the
    likely cause in its reason (:data:`STUCK_AT_START`).
    """
    v = ds.variables    # the arrays, without a DataArray each (~25 us: a Monte Carlo run)
    bad = [name for name in ds.data_vars
           if np.issubdtype(v[name].dtype, np.number) and not np.isfinite(v[name].values).all()]
    if bad:
        return "non-finite", f"NaN or infinite values in {', '.join(bad)}"
    if stopped:
        return "lifted-off", f"the bit left the rock at t = {lift_off_time:.6g} s"
    t = v["time"].values
    steady = (t >= window[0]) & (t <= window[1])
    contact = v["in_contact"].values
    if lift_off_time is not None and contact[-1] == 0 and lift_off_count <= 1:
        return "off-bottom", (f"the bit left the rock at t = {lift_off_time:.6g} s and did "
                              "not come back")
    if steady.any() and not contact[steady].any():
        return "off-bottom", (f"the bit is off the rock throughout the steady window "
                              f"[{window[0]:g}, {window[1]:g}] s")
    if lift_off_time is not None and lift_off_time <= time_step * (1 + 1e-9):
        return "lifted-off-at-start", (f"the bit left the rock at the first time step (t = "
                                       f"{lift_off_time:.6g} s): the initial state "
                                       "(operation.initial_axial_speed, the top speed, the bit "
                                       "force) does not hold it on the rock")
    if "top_drive_speed" in ds:     # the cause of a stuck or racing bit: named first
        status = top_drive_status(t, ds["top_drive_speed"].values, window, top_speed)
        if status[0] != "ok":
            return status
    if steady.any():
        fastest = float(v["bit_speed"].values[steady].max())
        if fastest < STUCK_FRACTION * abs(top_speed) + 1e-9:
            reason = (f"the bit turns at {fastest:.3g} rad/s at most in the steady window: "
                      f"below {100 * STUCK_FRACTION:g} % of the top speed "
                      f"{abs(top_speed):.4g} rad/s")
            return "stuck", f"{reason}; {STUCK_AT_START}" if untwisted_start else reason
    return "ok", None


#: measures that may be +inf: a fatigue damage (static failure, Goodman's relation (J-1))
INFINITE_ALLOWED = ("fatigue_damage",)


def _non_finite(value: Any, key: str) -> list[str]:
    if isinstance(value, Mapping):
        return [k for name, v in value.items() for k in _non_finite(v, f"{key}.{name}")]
    if isinstance(value, list | tuple):
        return [k for i, v in enumerate(value) for k in _non_finite(v, f"{key}.{i}")]
    if isinstance(value, bool) or not isinstance(value, float | int | np.number):
        return []
    x = float(value)
    if math.isfinite(x) or (x == math.inf and key.startswith(INFINITE_ALLOWED)):
        return []
    return [key]


def measures_status(measures: Mapping[str, Any]) -> tuple[str, str | None]:
    """``("non-finite", reason)`` when a measure is NaN or infinite (but a fatigue damage of
    +inf: a static failure), else ``("ok", None)``."""
    bad = [k for name, v in measures.items() for k in _non_finite(v, name)]
    if bad:
        return "non-finite", f"NaN or infinite measures: {', '.join(bad)}"
    return "ok", None


def response_status(response, cfg, window: tuple[float, float] | None = None,
                    ) -> tuple[str, str | None]:
    """:func:`run_status` of a model's response (``Response`` of the axial-torsional or full
    model: ``dataset``, ``status``, ``lift_off_time``, ``lift_off_count``) run with the
    configuration ``cfg`` (its time step, its top speed and, unless ``window`` is given, its
    steady window): what a simulation, a Monte Carlo realisation and a study's run all call
    ``ok``.  A string stuck after the untwisted start of the thesis in a run with friction
    along the string has the cause in its reason (:data:`STUCK_AT_START`)."""
    along_string = not cfg.trajectory.is_vertical or cfg.operation.off_bottom
    return run_status(
        response.dataset, tuple(cfg.simulation.window) if window is None else tuple(window),
        stopped=response.status != "ok", lift_off_time=response.lift_off_time,
        lift_off_count=response.lift_off_count, time_step=cfg.simulation.time_step,
        top_speed=2 * math.pi * cfg.operation.top_speed_hz,
        untwisted_start=along_string and cfg.operation.initial_rotation == "turning")


#: why a string with friction along it sticks after the thesis' start (docs/deviated-dynamics.md)
STUCK_AT_START = (
    'after the untwisted start operation.initial_rotation = "turning" the friction along the '
    "string stops it before the twist from the top reaches it (a torsional wave needs L/c, "
    "about 1 s for 3 km), and it slips again only once the top has wound it up to the "
    "break-off torque (break_off_torque_n_m, a few seconds): in a window that early, run "
    'longer or start it wound up with operation.initial_rotation = "steady"')
