"""Time integration of the axial-torsional model with friction along the string (a deviated
well, or rotation off bottom) -> Response.

The reduced model is that of the imposed top speed (:mod:`drillstring.dynamics.reduced`) or,
with a speed controller, the one on B = [Phi r] of :mod:`drillstring.dynamics.top_drive`;
the step is :mod:`drillstring.dynamics.kernels.along_string` (Newton on all the reduced
coordinates with the wall friction of every node and the bit-rock law), run by the one
driver (:mod:`drillstring.dynamics.kernels.driver`).  Off bottom the bit-rock law is off:
the bit hangs free and the driver tracks no contact.
"""

from __future__ import annotations

import warnings

import numpy as np
from numba.core.errors import NumbaIRAssumptionWarning

from drillstring.config import BitRock, Simulation
from drillstring.dynamics.integrate import (
    IntegrationError,
    Response,
    diverged,
    finished,
    output_times,
    progress_bar,
    response_dataset,
    run_chunks,
    step_chunks,
    stepping_of,
)
from drillstring.dynamics.kernels import along_string, along_string_loads
from drillstring.dynamics.reduced import ReducedModel
from drillstring.fem.deviated import WallContact
from drillstring.interactions.bit.laws import law_parameters, with_history
from drillstring.interactions.top import controller
from drillstring.interactions.top.tuning import Gains

__all__ = ["STUCK_BIT", "integrate_along_string"]

#: the likely cause of a diverged run on bottom with the thesis law (docs/deviated-dynamics.md)
STUCK_BIT = ("if the bit was stuck: the thesis bit-rock law (3-31) has no finite force at "
             "rest (1/Z^2 = 1 + e^2/omega^2), start the string wound up with "
             'operation.initial_rotation = "steady" or choose another bitrock.law')


def integrate_along_string(red: ReducedModel, wall: WallContact, axial_dofs: np.ndarray,
                           rotation_dofs: np.ndarray, top_torque_row: np.ndarray,
                           sim: Simulation, bitrock: BitRock, *, off_bottom: bool,
                           gains: Gains | None = None, t_end: float | None = None,
                           progress: bool = False, bitrock_germ: np.ndarray | None = None,
                           initial_velocity: np.ndarray | None = None,
                           wound_up: bool = False, speed_scale: float = 1.0) -> Response:
    """Integrate ``red`` with the wall friction ``wall`` at every node (rows
    ``axial_dofs``, ``rotation_dofs`` of its basis) from rest about u_S over [0, t_end]
    (default ``sim.t_end``): every point turning at the top speed (the set point with a top
    drive, ``gains`` given: the last coordinate of ``red`` is q_r) and moving down at the
    initial axial speed, or at q'(0) = ``initial_velocity``; ``wound_up``: from the
    displacement that balances the loads at these speeds, K q(0) = g + f(q'(0)) - C q'(0)
    (least squares: the rigid coordinates take no load).  ``speed_scale``: the scale of the
    generalised speeds in the convergence test.  The response is that of
    :func:`drillstring.dynamics.integrate.integrate`, plus ``top_drive_speed``,
    ``motor_torque`` and ``surface_torque`` with a top drive (``top_torque_row``: b_top,
    tau_top = b_top . q).

    Raises
    ------
    IntegrationError
        when a step does not converge even after 12 halvings (names the time).
    """
    t_end, n_steps, stepping = stepping_of(sim, t_end, bit_rock=not off_bottom)
    stepping = stepping._replace(newton=True)     # the step is Newton's (exact Jacobian)
    out_every = stepping.out_every
    p = with_history(law_parameters(bitrock, bitrock_germ), bitrock, 0.0,
                     float(red.bit_axial @ red.initial_velocity),
                     float(red.top_speed + red.bit_rotation @ red.initial_velocity))
    if gains is None:
        ctl = controller.controller_constants(0.0, 0.0, 0.0, 1.0, 1.0, 0.0)
    else:
        ctl = controller.constants_of(gains)
    basis = red.basis
    kernel = along_string.bundle(
        red.mass, red.damping, red.stiffness, red.source, red.bit_axial, red.bit_rotation,
        basis[axial_dofs], basis[rotation_dofs], wall.normal, wall.radius, wall.mu_k,
        wall.mu_s, wall.eps, wall.v_s, speed_scale, top_torque_row, red.top_speed,
        red.static_bit_force, p, ctl, gains is not None)
    n = red.size
    q = np.zeros(n)
    v = (red.initial_velocity if initial_velocity is None else initial_velocity).copy()
    if wound_up:
        rhs = red.source + red.bit_axial * red.static_bit_force - red.damping @ v
        along_string_loads.loads(kernel, v, not off_bottom, rhs, np.zeros((n, n)), 0.0)
        q = np.linalg.lstsq(red.stiffness, rhs, rcond=1e-10)[0]
    n_out = n_steps // out_every + 1
    out = along_string.Output(q=np.zeros((n_out, n)), v=np.zeros((n_out, n)),
                              f=np.zeros(n_out), t=np.zeros(n_out), tau_m=np.zeros(n_out),
                              tau_top=np.zeros(n_out), contact=np.zeros(n_out, dtype=np.int8))
    try:
        a, st, f0, t0, c = along_string.initial_state(kernel, q, v, not off_bottom)
    except np.linalg.LinAlgError:
        raise diverged(0.0) from None
    state = along_string.State(q, v, a, c)
    trial = along_string.State(np.empty(n), np.empty(n), np.empty(n), c.copy())
    out.q[0], out.v[0], out.f[0], out.t[0] = q, v, f0, t0
    out.contact[0] = 0 if off_bottom else 1
    out.tau_m[0], out.tau_top[0] = c[controller.TAU_M], c[controller.TAU_TOP]
    bounds = step_chunks(n_steps, out_every, 100 if progress else 1 + n_steps // 10**5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaIRAssumptionWarning)
        try:
            stored, status, event, wall_s = run_chunks(
                along_string.advance, (kernel, state, trial, out), st, stepping, bounds,
                progress_bar(t_end, progress, "simulating"))
        except IntegrationError as err:
            if off_bottom or bitrock.law != "thesis":
                raise
            raise IntegrationError(f"{err}; {STUCK_BIT}") from None
    t = output_times(status, event, stored, out_every, sim,
                     "simulation.time_step or trajectory.friction_regularisation_speed larger")
    qs, vs, fs, ts, tm, tt, cs = (x[:stored] for x in out)
    ds = response_dataset(red, sim, st, t, qs, vs, fs, ts, cs)
    ds.attrs.update({"scheme": "newton (all coordinates, friction along the string)",
                     "off_bottom": int(off_bottom)})
    if gains is not None:
        ds["top_drive_speed"] = ("time", red.top_speed + vs[:, -1],
                                 {"units": "rad/s", "long_name": "top-drive speed omega_td"})
        ds["motor_torque"] = ("time", tm, {"units": "N m", "long_name": "motor torque tau_m"})
        ds["surface_torque"] = ("time", tt, {"units": "N m", "long_name": "torque at the top "
                                             "of the string tau_top (top element)"})
    return finished(ds, status, st, n_steps, wall_s)

