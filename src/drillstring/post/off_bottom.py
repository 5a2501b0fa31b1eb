"""Measures of a rotation off bottom (``operation.off_bottom``; docs/deviated-dynamics.md):
no bit-rock law, so no rate of penetration nor fatigue per metre drilled; the stick-slip of
the bit speed, its fundamental frequency, the time the bit spends stuck, the surface torque
(mean, range and swing: what the rig reads) and the stress are what the run tells.  The same
keys are a simulation's summary and a Monte Carlo realisation's row
(:mod:`drillstring.stochastic.adapters`).
"""

from __future__ import annotations

import numpy as np

from drillstring.post import integrity
from drillstring.post.measures import fundamental_frequency
from drillstring.post.status import STUCK_FRACTION, run_status

__all__ = ["off_bottom_measures", "off_bottom_status"]


def off_bottom_status(ds, window: tuple[float, float], *, time_step: float,
                      top_speed: float, initial_rotation: str = "turning"
                      ) -> tuple[str, str | None]:
    """:func:`drillstring.post.status.run_status` of a run off bottom by design: the checks
    of the bit's contact (off-bottom, lift-off) do not apply.  A string stuck after the
    untwisted start (``initial_rotation``) has the cause in its reason
    (:data:`drillstring.post.status.STUCK_AT_START`)."""
    on_rock = ds.assign(in_contact=("time", np.ones(ds.sizes["time"], dtype=np.int8)))
    return run_status(on_rock, window, stopped=False, lift_off_time=None, lift_off_count=0,
                      time_step=time_step, top_speed=top_speed,
                      untwisted_start=initial_rotation == "turning")


def off_bottom_measures(ds, von_mises: np.ndarray, window: tuple[float, float],
                        definition: str, n_steps: int, wall_time_s: float, *,
                        top_speed: float | None = None) -> tuple[dict, str | None]:
    """The summary keys of an off-bottom run over the window (t0, t1), s: the stick-slip
    factor of the bit speed (``definition`` and both, 4-57), its fundamental frequency, the
    mean, least and largest bit speed (rad/s), the largest von Mises stress at the critical
    point (Pa), and where ``ds`` holds ``surface_torque`` its least and the swing
    max - min (N m; the torque swing of Aarsnes & Shor 2018, about
    2 tau_max (1 - mu_k / mu_s) in stick-slip).  With the top speed Omega (``top_speed``,
    rad/s) also ``stuck_fraction``: the share of the window's samples where the bit turns
    below ``STUCK_FRACTION`` Omega (the threshold of a stuck run,
    :func:`drillstring.post.status.run_status`).  Second, why the stick-slip factor or the
    frequency is undefined (None when both are defined).

    A bit stuck in the window creeps at speeds of the friction law's regularisation, its mean
    may be negative: the stick-slip factor and the frequency are then None (the run's status
    says ``stuck``), not an error."""
    t, omega = ds["time"].values, ds["bit_speed"].values
    t0, t1 = window
    w = (t >= t0) & (t <= t1)
    undefined = None
    try:
        ss = {d: integrity.stick_slip_factor(t, omega, t0, t1, definition=d)
              for d in ("thesis", "field")}
        fundamental, why = fundamental_frequency(t, omega, t0, t1)
    except ValueError as err:       # a bit stuck or turning backwards in the window
        ss, fundamental, why = {"thesis": None, "field": None}, None, str(err)
        undefined = why
    out = {"off_bottom": True, "stick_slip_factor": ss[definition],
           "stick_slip_definition": definition, "stick_slip_by_definition": ss,
           "fundamental_frequency_hz": fundamental, "fundamental_frequency_reason": why,
           "mean_bit_speed_rad_s": float(omega[w].mean()),
           "bit_speed_min_rad_s": float(omega[w].min()),
           "bit_speed_max_rad_s": float(omega[w].max()),
           "max_von_mises_pa": float(von_mises[w].max()), "n_steps": n_steps,
           "wall_time_s": wall_time_s}
    if top_speed is not None:
        out["stuck_fraction"] = float(np.mean(omega[w] < STUCK_FRACTION * abs(top_speed)))
    if "surface_torque" in ds:
        torque = ds["surface_torque"].values[w]
        out["surface_torque_min_n_m"] = float(torque.min())
        out["surface_torque_swing_n_m"] = float(torque.max() - torque.min())
    return out, undefined
