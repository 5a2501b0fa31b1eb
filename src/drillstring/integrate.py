"""Time integration of a reduced model with the bit-rock law (Appendix D) -> Response.

Implicit Newmark, average acceleration (alpha_NM = 1/4, delta_NM = 1/2), with either the
fixed-point iterations of Appendix D or Newton iterations on the exact Jacobian of the bit-rock
law; a step whose iterations do not converge is halved (up to 12 times) before the run fails
with a clear error naming the time.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np
import xarray as xr

from drillstring.config import BitRock, Simulation
from drillstring.kernels import newmark
from drillstring.reduced import ReducedModel

__all__ = ["IntegrationError", "Response", "integrate"]


class IntegrationError(RuntimeError):
    """The time integration could not continue (message names the time and the cause)."""


@dataclass
class Response:
    """Result of a simulation: an xarray Dataset with dims (time,) and (time, mode), plus the
    run's status.  ``dataset`` attributes hold units, the configuration and the solver."""

    dataset: xr.Dataset
    status: str
    lift_off_time: float | None
    lift_off_count: int
    n_steps: int
    wall_time_s: float

    def to_netcdf(self, path) -> None:
        self.dataset.to_netcdf(path)


def integrate(model: ReducedModel, sim: Simulation, bitrock: BitRock,
              t_end: float | None = None) -> Response:
    """Integrate the reduced model from rest about u_S (q(0) = 0, uniform initial axial speed,
    rotation Omega everywhere) over [0, t_end] (default ``sim.t_end``)."""
    t_end = sim.t_end if t_end is None else t_end
    dt = sim.time_step
    n_steps = round(t_end / dt)
    out_every = max(1, round(sim.output_interval / dt))
    if n_steps < 1:
        raise IntegrationError(f"t_end ({t_end} s) is shorter than one time step ({dt} s)")
    p = np.array([bitrock.a1, bitrock.a2, bitrock.a3, bitrock.a4, bitrock.a5,
                  bitrock.regularization])
    q0 = np.zeros(model.size)
    start = _time.perf_counter()
    (qs, vs, fs, ts, cs, status, stored, first_lift, n_lift, iters, halvings,
     fail_time) = newmark.integrate_bit(
        model.mass, model.damping, model.stiffness, model.source, model.bit_axial,
        model.bit_rotation, model.top_speed, model.static_bit_force, p, q0,
        model.initial_velocity.copy(), dt, n_steps, out_every, sim.tolerance,
        sim.max_iterations, sim.scheme == "newton", sim.lift_off == "bounce")
    wall = _time.perf_counter() - start
    if status in (newmark.NOT_CONVERGED, newmark.NON_FINITE):
        cause = "iterations did not converge" if status == newmark.NOT_CONVERGED \
            else "the response became non-finite"
        raise IntegrationError(
            f"time integration failed at t = {fail_time:.6g} s: {cause} after "
            f"{newmark.MAX_HALVINGS} halvings of the step {dt:g} s (scheme {sim.scheme}); "
            "try a smaller simulation.time_step or scheme = 'newton'")
    t = np.arange(stored) * out_every * dt
    if status == newmark.LIFTED_OFF:  # the last stored state is the lift-off instant
        t[-1] = first_lift
    rop = vs @ model.bit_axial
    omega_bit = model.top_speed + vs @ model.bit_rotation
    ds = xr.Dataset(
        {"q": (("time", "mode"), qs, {"units": "generalised (mass-normalised modes)",
                                      "long_name": "reduced coordinates"}),
         "q_dot": (("time", "mode"), vs, {"units": "generalised / s"}),
         "bit_displacement": ("time", qs @ model.bit_axial,
                              {"units": "m", "long_name": "axial bit displacement about u_S"}),
         "rop": ("time", rop, {"units": "m/s", "long_name": "rate of penetration u_dot_bit"}),
         "bit_speed": ("time", omega_bit, {"units": "rad/s", "long_name": "omega_bit"}),
         "bit_rotation": ("time", model.top_speed * t + qs @ model.bit_rotation,
                          {"units": "rad", "long_name": "rotation of the bit theta_bit"}),
         "weight_on_bit": ("time", -fs, {"units": "N", "long_name": "-f_bit (3-31)"}),
         "torque_on_bit": ("time", -ts, {"units": "N m", "long_name": "-t_bit (3-31)"}),
         "in_contact": ("time", cs, {"units": "1", "long_name": "bit on the rock"})},
        coords={"time": ("time", t, {"units": "s"}),
                "mode": np.arange(model.size),
                "mode_frequency": ("mode", model.modes.frequency_hz, {"units": "Hz"}),
                "mode_type": ("mode", np.array(model.modes.types, dtype=str))},
        attrs={"scheme": sim.scheme, "time_step_s": dt, "iterations": int(iters),
               "step_halvings": int(halvings), "top_speed_rad_s": model.top_speed,
               "static_bit_force_n": model.static_bit_force})
    names = {newmark.OK: "ok", newmark.LIFTED_OFF: "lifted-off"}
    return Response(dataset=ds, status=names[status],
                    lift_off_time=None if first_lift < 0 else float(first_lift),
                    lift_off_count=int(n_lift), n_steps=n_steps, wall_time_s=wall)
