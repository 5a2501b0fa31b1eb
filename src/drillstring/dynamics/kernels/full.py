"""The full 3D model's step for the driver: Newmark on the reduced model (3-46, 3-49, App. D).

Plain arrays and NamedTuples in, plain arrays out.  In reduced coordinates q
(u = Omega t r + [Phi] q about u_S)

    M q'' + C q' + K q = g + Phi^T (f_bit + f_wall - f_NL(u, u', u''))

The forces split in two by how stiff they are:

* interface forces, stiff and local: the bit-rock law (3-31) on the bit's (u, theta_x) and
  the wall contact (3-27, 3-28) on the (v, w, theta_x) of the nodes that touch the wall.
  They are solved *exactly* with the linear part: with K_eff^-1 precomputed, the step
  condenses onto the interface unknowns Y (bit speeds, lateral displacements of the touching
  nodes), Y = Y_lin + D S F(Y) with S = W^T K_eff^-1 W, and Newton solves that small system
  with the exact Jacobians of both laws (a contact stiffness of 1e8 N/m would need a step of
  ~1e-5 s with fixed-point iterations): :mod:`drillstring.dynamics.kernels.interface`.
* the geometric and gyroscopic forces f_NL = f_se + f_ke (1e-4 of the linear ones at the
  thesis' operating point): outer fixed-point iterations around the interface solve, until
  they no longer change q beyond the tolerance.

The contact set is the nodes whose radial displacement exceeds the clearance; it is updated
within the step until no new node penetrates.

With a top drive (``Model.top_drive``; issue 15) the last coordinate is the rigid rotation
q_r, the PI loop's motor torque tau_m acts on it, and the interface holds two more rows, e_r
(the unknown q_r') and b_top (the torque at the top tau_top): the motor torque of
:func:`drillstring.interactions.top.controller.motor_affine` is affine in both within a step, so
the interface Newton solves it with the bit and the wall with its exact Jacobian, and the
controller's state moves on once the step has converged
(:func:`~drillstring.interactions.top.controller.controller_update`).

This module supplies the model's part of the time stepping (:func:`step`, :func:`prepare`,
:func:`accept`, :func:`record`); the loop (step halving, lift-off and bounce, output sampling)
is :func:`drillstring.dynamics.kernels.driver.advance`, compiled here into :func:`advance`.
The step's matrices per step size are :mod:`drillstring.dynamics.kernels.full_plan`, f_NL
:mod:`drillstring.dynamics.kernels.structural`, and the step of the regenerative law ``rgd``
:mod:`drillstring.dynamics.kernels.full_regenerative`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring.dynamics.kernels import blocks, driver, interface
from drillstring.dynamics.kernels.driver import (
    CONTACT,
    FIRST_LIFT,
    HOLE,
    ITERATIONS,
    ST_SIZE,
    StepResult,
)
from drillstring.dynamics.kernels.full_plan import Plan, effective_inverse
from drillstring.dynamics.kernels.newmark import _constants as coefficients
from drillstring.dynamics.kernels.structural import nonlinear_force
from drillstring.interactions.top import controller
from drillstring.interactions.top.filters import highpass_coefficients, lowpass_coefficients
from drillstring.interactions.wall.contact import wall_contact

__all__ = ["OUTER", "WALL_STEPS", "Model", "Output", "Start", "State", "accept", "advance",
           "initial_state", "prepare", "record", "step"]

# the model's counters in the driver's scalar state st: outer f_NL iterations, steps with a
# node on the wall
OUTER, WALL_STEPS, STATE_SIZE = ST_SIZE, ST_SIZE + 1, ST_SIZE + 2
MAX_OUTER = 20


class Model(NamedTuple):
    """The full reduced model with its interface and nonlinear forces, as the kernels take it."""

    M: np.ndarray            # reduced mass (n, n)
    C: np.ndarray            # reduced damping (n, n)
    K: np.ndarray            # reduced stiffness (n, n)
    W: np.ndarray            # interface columns (n, 2 + 3 n_c), W = Wt^T, C-contiguous
    Wt: np.ndarray           # interface rows (2 + 3 n_c, n): [Phi] at the bit's u, theta_x,
    #                          then at (v, w, theta_x) of each candidate contact node
    basis: tuple             # [Phi] over all DOFs (n_dof, n), a blocks.BlockOperator
    lateral: tuple           # the (v, w) rows of Wt, interleaved, a blocks.BlockOperator
    groups: np.ndarray       # the modes of each group that M, C, K couple, one after another
    group_ptr: np.ndarray    # group b: groups[group_ptr[b]:group_ptr[b + 1]]
    lift_rows: np.ndarray    # theta_x DOFs (the lifting r), int64
    g: np.ndarray            # reduced source of the imposed top speed (n,)
    omega_top: float         # Omega, rad/s
    f_c: float               # static bit reaction, N, if the bit-rock law acts (else 0)
    p: np.ndarray            # law constants (a1..a5, e) and germ (G11, G12, G22) of (4-15)
    clearance: np.ndarray    # R_ch - R_o of each candidate node, m
    r_out: np.ndarray        # R_o of each candidate node, m
    k_ip: float              # impact stiffness, N/m
    mu_ip: float             # rubbing friction coefficient, -
    bit_on: bool             # bit-rock law (3-31)
    wall_on: bool            # wall contact (3-27, 3-28)
    nonlinear_on: bool       # f_NL = f_se + f_ke (3-11, 3-26)
    nl_data: tuple           # the arrays of :func:`.structural.structural_force`
    # a top drive (issue 15; dynamics/full.py): the last coordinate is the rigid rotation
    # q_r, Wt's last two rows e_r and b_top (tau_top = b_top . q), ``ctl`` the controller
    # constants of :func:`drillstring.interactions.top.controller.controller_constants`
    top_drive: bool = False
    ctl: np.ndarray = np.zeros(7)


class State(NamedTuple):
    """Newmark state and f_NL, (n,) each, also the buffers of a trial step; ``wall`` (2,):
    the largest number of nodes on the wall and normal wall force, N, over the output interval
    (of a trial: in that step)."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    fnl: np.ndarray          # reduced -Phi^T f_NL
    fnl_rate: np.ndarray     # its rate over the last step (unused in a trial)
    wall: np.ndarray
    c: np.ndarray = np.zeros(controller.CTL_SIZE)   # the controller state (a top drive)


class Output(NamedTuple):
    """Stored rows: q, q' (rows, n); f_bit, t_bit, bit on the rock (int8), largest number of
    nodes on the wall (int64) and largest normal wall force over the output interval, N."""

    q: np.ndarray
    v: np.ndarray
    f: np.ndarray
    t: np.ndarray
    contact: np.ndarray
    nodes_on_wall: np.ndarray
    wall_force: np.ndarray
    tau_m: np.ndarray = np.zeros(0)     # motor torque, N m (a top drive; rows)
    tau_top: np.ndarray = np.zeros(0)   # torque at the top of the string, N m


class Start(NamedTuple):
    """Result of :func:`initial_state`."""

    a: np.ndarray            # q''(0)
    fnl: np.ndarray          # reduced -Phi^T f_NL at t = 0
    st: np.ndarray           # the driver's scalar state with this model's counters
    c: np.ndarray            # the controller state (a top drive; zeros without)


@njit(cache=True, no_cpython_wrapper=True)
def _step(model, plan, stepping, state, trial, h, bit_contact, st):
    """One Newmark step of size h from ``state`` into ``trial``.  ``state.fnl`` (reduced
    -Phi^T f_NL) is the value at the start of the step and ``state.fnl_rate`` its rate over
    the last step: the outer iterations start from the extrapolation fnl + h fnl_rate, which
    usually converges at once (one evaluation of f_NL per step).  The trial holds q, q', q''
    and f_NL at the end of the step and (``wall``) the number of nodes on the wall and the
    largest normal wall force; the iterations and outer iterations are added to st.
    Returns :class:`~drillstring.dynamics.kernels.driver.StepResult`."""
    kinv, km, kc, c0, kwt, G = plan
    Wt, basis, lateral, lift_rows = model.Wt, model.basis, model.lateral, model.lift_rows
    omega_top, p, clearance, r_out = model.omega_top, model.p, model.clearance, model.r_out
    k_ip, mu_ip, nl_data = model.k_ip, model.mu_ip, model.nl_data
    q, v, a, fnl, fnl_rate = state.q, state.v, state.a, state.fnl, state.fnl_rate
    q1, v1, a1 = trial.q, trial.v, trial.a
    tol, max_iter, newton = stepping.tolerance, stepping.max_iterations, stepping.newton
    b0, b1, b2, b3, b4, b5, b6, b7 = coefficients(h)
    bit_on = model.bit_on and bit_contact
    wall_on = model.wall_on
    nonlinear_on = model.nonlinear_on
    nc = clearance.size
    n = q.size
    q_base, q_c = np.empty(n), np.empty(n)
    blocks.apply(km, b0 * q + b2 * v + b3 * a, q_base)
    blocks.apply(kc, b1 * q + b4 * v + b5 * a, q_c)
    q_base += q_c
    q_base += c0
    if wall_on:   # contact set: the nodes beyond the clearance at the predicted end of step
        r = interface.radial(lateral, q + h * v + 0.5 * h * h * a, nc)
        active = np.flatnonzero(r > clearance)
    else:
        r = np.zeros(nc)
        active = np.zeros(0, dtype=np.int64)
    v_est = v + h * a
    iters = 0
    motor = np.zeros(interface.MOTOR)
    coef = np.zeros(4)
    ly0 = 0.0
    if model.top_drive:     # the motor torque of the step, affine in q_r'1 and tau_top1
        coef = np.empty(4)
        coef[0], coef[1] = lowpass_coefficients(h, model.ctl[controller.T_LP])
        coef[2], coef[3] = highpass_coefficients(h, model.ctl[controller.T_HP])
        g_, w_, pc, ly0, _ = controller.motor_affine(model.ctl, coef, state.c, h)
        motor = interface.motor_row(Wt.shape[0] - 2, pc, g_, w_, model.ctl[controller.TAU_MIN],
                                    model.ctl[controller.TAU_MAX])
    f_now = fnl + h * fnl_rate       # f_NL extrapolated to the end of the step
    q_nl = np.zeros(n)
    if nonlinear_on:
        blocks.apply(kinv, f_now, q_nl)
    f = t = 0.0
    F = np.zeros(1)
    for outer in range(1, MAX_OUTER + 1):
        q_lin = q_base + q_nl
        v_lin = v + b6 * a + b7 * (b0 * (q_lin - q) - b2 * v - b3 * a)
        while True:
            ok, it, cols, F, f, t = interface.solve(kwt, G, Wt, q_lin, v_lin, v_est, active,
                                                    bit_on, omega_top, p, clearance, r_out,
                                                    k_ip, mu_ip, b1, tol, max_iter, newton,
                                                    motor)
            iters += it
            if not ok:
                st[ITERATIONS] += iters
                st[OUTER] += outer
                return StepResult(False, 0.0, 0.0, 0.0)
            q1[:] = q_lin
            for j in range(cols.size):
                q1 += kwt[cols[j]] * F[j]
            if not wall_on:
                break
            r = interface.radial(lateral, q1, nc)
            beyond = np.flatnonzero(r > clearance)
            grown = False
            for k in beyond:
                if not np.any(active == k):
                    grown = True
            if not grown:
                break
            active = np.union1d(active, beyond)
        a1[:] = b0 * (q1 - q) - b2 * v - b3 * a
        v1[:] = v + b6 * a + b7 * a1
        v_est = v1
        if not nonlinear_on:
            break
        f_new = nonlinear_force(basis, lift_rows, omega_top, q1, v1, a1, nl_data)
        q_new = np.empty(n)
        blocks.apply(kinv, f_new, q_new)
        change = np.abs(q_new - q_nl).max()
        f_now, q_nl = f_new, q_new
        # converged when the update would move q1 by less than tol of the step's increment
        if change <= tol * np.abs(q1 - q).max() + 1e-300:
            break
        if outer == MAX_OUTER:
            st[ITERATIONS] += iters
            st[OUTER] += outer
            return StepResult(False, 0.0, 0.0, 0.0)
    n_wall = 0
    f_max = 0.0
    if wall_on:       # r: the radial displacements at the final q1 (last pass above)
        for k in active:
            if r[k] > clearance[k]:
                n_wall += 1
                f_max = max(f_max, k_ip * (r[k] - clearance[k]))
    trial.fnl[:] = f_now
    trial.wall[0], trial.wall[1] = n_wall, f_max
    if model.top_drive:
        controller.controller_update(model.ctl, coef, state.c, trial.c, F[F.size - 1],
                                     Wt[Wt.shape[0] - 1] @ q1, v1[n - 1], ly0, h)
    st[ITERATIONS] += iters
    st[OUTER] += outer
    return StepResult(True, f, t, Wt[0] @ q1)


@njit(cache=True)
def initial_state(model, q, v):
    """Acceleration at t = 0 from the equation of motion (f_ke's dependence on q'' resolved
    by a few fixed-point passes), the reduced f_NL and the driver's scalar state with this
    model's counters (bit on the rock, hole bottom at the bit).  Returns :class:`Start`."""
    Wt, omega_top, p, clearance = model.Wt, model.omega_top, model.p, model.clearance
    rhs = model.g - model.C @ v - model.K @ q
    if model.bit_on:
        f, t, _, _, _, _ = interface.law(Wt[0] @ v, omega_top + Wt[1] @ v, p)
        rhs += Wt[0] * (f + model.f_c) + Wt[1] * t
    if model.wall_on:
        for k in range(clearance.size):
            c = 2 + 3 * k
            spin = 1.0 if omega_top + Wt[c + 2] @ v >= 0.0 else -1.0
            res = wall_contact(Wt[c] @ q, Wt[c + 1] @ q, clearance[k], model.k_ip, model.mu_ip,
                               model.r_out[k], spin)
            rhs += Wt[c] * res[0] + Wt[c + 1] * res[1] + Wt[c + 2] * res[2]
    c = np.zeros(controller.CTL_SIZE)
    if model.top_drive:     # the motor holds the torque on the rigid rotation at the start
        n = q.size
        c = controller.initial_controller(-rhs[n - 1], model.ctl, Wt[Wt.shape[0] - 1] @ q)
        rhs[n - 1] += c[controller.TAU_M]
    a = np.linalg.solve(model.M, rhs)
    fnl = np.zeros(q.size)
    if model.nonlinear_on:
        for _ in range(5):
            fnl = nonlinear_force(model.basis, model.lift_rows, omega_top, q, v, a,
                                  model.nl_data)
            a = np.linalg.solve(model.M, rhs + fnl)
    st = np.zeros(STATE_SIZE)
    st[CONTACT], st[HOLE], st[FIRST_LIFT] = 1.0, Wt[0] @ q, -1.0
    return Start(a, fnl, st, c)


def prepare(model, h):
    """The :class:`~drillstring.dynamics.kernels.full_plan.Plan` of a step of size h."""
    return Plan(*effective_inverse(model.M, model.C, model.K, model.W, model.g, model.f_c, h,
                                   model.groups, model.group_ptr))


def step(model, plan, stepping, state, trial, h, contact, st):
    """One step of size h from ``state`` into ``trial`` (:func:`_step`)."""
    return _step(model, plan, stepping, state, trial, h, contact, st)


def accept(model, state, trial, h, st):
    """state <- trial, the rate of f_NL over the step, and the wall tallies: steps with a node
    on the wall (st) and the largest values over the output interval (``state.wall``)."""
    state.fnl_rate[:] = (trial.fnl - state.fnl) / h
    state.q[:], state.v[:], state.a[:], state.fnl[:] = trial.q, trial.v, trial.a, trial.fnl
    st[WALL_STEPS] += trial.wall[0] > 0.0        # one more step with a node on the wall
    state.c[:] = trial.c
    state.wall[0] = max(state.wall[0], trial.wall[0])
    state.wall[1] = max(state.wall[1], trial.wall[1])


def record(model, out, row, src, f_bit, t_bit, contact):
    """Output row ``row``: q, q', f_bit, t_bit, the contact flag and the wall tallies of
    ``src``, which start again from zero."""
    out.q[row], out.v[row], out.f[row], out.t[row] = src.q, src.v, f_bit, t_bit
    out.contact[row] = contact
    out.nodes_on_wall[row], out.wall_force[row] = src.wall[0], src.wall[1]
    if model.top_drive:
        out.tau_m[row], out.tau_top[row] = src.c[controller.TAU_M], src.c[controller.TAU_TOP]
    src.wall[0] = src.wall[1] = 0.0


@njit(cache=True)
def advance(model, state, trial, out, st, rows, n_steps, stepping):
    """Advance ``state`` and ``st`` (in place) by n_steps steps of ``stepping.dt``, storing
    every ``stepping.out_every`` steps into ``out`` from row ``rows`` on: q, q', f_bit, t_bit,
    bit contact and, over the output interval, the largest number of nodes touching the wall
    and the largest normal wall force.  The driver
    (:func:`drillstring.dynamics.kernels.driver.advance`) with this model's step.

    Parameters
    ----------
    model : :class:`Model`; state, trial : :class:`State` (trial: the step's buffers)
    out : :class:`Output`; st : the driver's scalar state (:func:`initial_state`); rows : rows
        stored so far
    stepping : :class:`~drillstring.dynamics.kernels.driver.Stepping`

    Returns
    -------
    :class:`~drillstring.dynamics.kernels.driver.Advance` (status, rows, event)
    """
    return driver.advance(model, state, trial, out, st, rows, n_steps, stepping)


driver.register(Model, driver.ModelFunctions(prepare, step, accept, record))
