"""The axial-torsional step with a top drive and its speed controller, for the driver.

The reduced model of :mod:`drillstring.dynamics.top_drive` has one more coordinate than the
imposed-speed model: q_r, the rigid rotation of the whole string (theta_x = 1 at every node),
which carries the top drive's rotation (its inertia I_td lumped on the top DOF).  In the frame
turning at the set point omega_sp the equation is

    M q'' + C q' + K q = g + b_u (f_bit + f_c) + b_t t_bit + e_r tau_m

with omega_td = omega_sp + q_r', omega_bit = omega_sp + b_t . q' and the torque at the top of
the string tau_top = b_top . q (the elastic torque of the top element).  The motor torque of
the PI loop (:mod:`drillstring.interactions.top.controller`: the PI law discretised with the
trapezoidal rule of the Newmark step, saturated, anti-windup by clamping) is affine in q_r'1
and tau_top1 within a step, and tau_top1 is affine in the step's loads
F = (f_bit, t_bit, tau_m).  The step is condensed exactly onto the three speeds
x = U^T v1, U = [b_u b_t e_r]: x = x_lin + S F(x), S = b1 U^T K_eff^-1 U, with tau_m
eliminated in closed form, and Newton solves this 3x3 system with the exact Jacobian (zero
in tau_m where it saturates).

:func:`_step` is inlined into the loop (``inline="always"``): called, with its 27 arguments,
it made the run 25-30 % slower than the imposed-speed one (bench/top_drive.py).  numba's
pedantic SSA check warns about its loop variables when it compiles the loop
(NumbaIRAssumptionWarning, silenced by
:func:`drillstring.dynamics.top_drive.integrate_top_drive`); the inlined and the called
step give the same response to the last digit.

What else keeps the step near the imposed-speed one's cost (bench/top_drive.py; each change
leaves the response the same to the last digit):

* the bit law is :func:`drillstring.dynamics.kernels.newmark._law`, the same functions as in
  the imposed-speed step, inlined into the step down to the thesis' law (``_law``): called,
  the law left the run 30-40 % slower (a call stores and reloads the step's ~30 live
  scalars: x86-64 keeps no float register across a call);
* the :class:`Plan` is two arrays and tuples of floats: the driver's loop takes the plan
  anew at every step and counts a reference to each array in it, a call each, twice a
  step (seven arrays: 14 calls a step).

With these two, the run with a controller takes 1.02-1.11 times the CPU time of the
imposed-speed one (medians of the rounds' ratios; docs/top-drive.md), against 1.09-1.23
before them.

What remains is the rigid coordinate: the two n x n products of a step grow as n^2 (13^2
against 12^2 for Table 4.1).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring.dynamics.kernels import driver
from drillstring.dynamics.kernels.driver import (
    CONTACT,
    FIRST_LIFT,
    HOLE,
    ITERATIONS,
    ST_SIZE,
    StepResult,
)
from drillstring.dynamics.kernels.newmark import _constants, _inlined, _thesis_law
from drillstring.dynamics.kernels.newmark import _law as _called_law
from drillstring.dynamics.kernels.newmark import _step_matrices as _imposed_step_matrices
from drillstring.interactions.top.controller import (
    T_HP,
    T_LP,
    TAU_M,
    TAU_MAX,
    TAU_MIN,
    TAU_TOP,
    controller_update,
    initial_controller,
    motor_affine,
)
from drillstring.interactions.top.filters import highpass_coefficients, lowpass_coefficients

# the bit law of the imposed-speed step, the same functions inlined into the step down to the
# thesis' law (module docstring): a call stores and reloads the step's live scalars
_law = _inlined(_called_law, random_bit_force_torque=_thesis_law)

__all__ = ["Model", "Output", "Plan", "State", "accept", "advance", "bundle", "initial_state",
           "prepare", "record", "step"]


class Model(NamedTuple):
    """The reduced model with the top drive, as the kernels take it."""

    M: np.ndarray          # reduced mass, I_td included (n, n)
    C: np.ndarray          # reduced damping (n, n)
    K: np.ndarray          # reduced stiffness (n, n)
    g: np.ndarray          # constant reduced source (n,)
    bu: np.ndarray         # row of the basis at the bit's axial DOF (n,)
    bt: np.ndarray         # row at the bit's rotation DOF (n,)
    U: np.ndarray          # [bu bt e_r] (n, 3), C-contiguous
    btop: np.ndarray       # tau_top = btop . q (n,), N m
    omega_top: float       # set point omega_sp, rad/s
    f_c: float             # static bit reaction, N
    p: np.ndarray          # law constants (as the imposed-speed step)
    ctl: np.ndarray        # controller constants K_p, K_i, Z, t_hp, t_lp, tau_max, tau_min


class State(NamedTuple):
    """Newmark state q, q', q'' (n,) and the controller state c (CTL_SIZE,)."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    c: np.ndarray


class Output(NamedTuple):
    """Stored rows: q, q' (rows, n), f_bit, t_bit, tau_m, tau_top (rows,), bit on the rock."""

    q: np.ndarray
    v: np.ndarray
    f: np.ndarray
    t: np.ndarray
    tau_m: np.ndarray
    tau_top: np.ndarray
    contact: np.ndarray


class Plan(NamedTuple):
    """What a step of size h needs (:func:`_step_matrices`): two arrays and tuples of floats
    (the driver counts a reference to each array of the plan at every step: module
    docstring)."""

    lin: np.ndarray        # (2, n, n): (K_eff^-1 M)^T, (K_eff^-1 C)^T, C-contiguous (the
    #                        order _step reads them)
    loads: np.ndarray      # (n, 4): K_eff^-1 U (columns 0-2), K_eff^-1 (g + b_u f_c) (3)
    S: tuple               # b1 U^T K_eff^-1 U (3, 3), row by row
    T: tuple               # btop^T K_eff^-1 U (3,): tau_top per load
    coef: tuple            # Tustin coefficients (a, b) low-pass, (c, d) high-pass



def bundle(M, C, K, g, bu, bt, btop, omega_top: float, f_c: float, p, ctl) -> Model:
    """The :class:`Model` of these arrays; the last coordinate is the rigid rotation q_r."""
    e_r = np.zeros(bu.size)
    e_r[-1] = 1.0
    return Model(M, C, K, g, bu, bt, np.ascontiguousarray(np.column_stack([bu, bt, e_r])),
                 np.ascontiguousarray(btop, dtype=float), float(omega_top), float(f_c), p,
                 np.ascontiguousarray(ctl, dtype=float))


@njit(cache=True)
def _step_matrices(M, C, K, g, U, btop, f_c, ctl, h):
    """The fields of :class:`Plan`: (K_eff^-1 M)^T and (K_eff^-1 C)^T, K_eff^-1 U and
    K_eff^-1 (g + b_u f_c), S = b1 U^T K_eff^-1 U, T = btop^T K_eff^-1 U and the filters'
    coefficients, once per step size (the transposes as in :func:`.newmark._plan`)."""
    km, kc, c0, ku, S = _imposed_step_matrices(M, C, K, g, U, f_c, h)
    n = c0.size
    lin = np.empty((2, n, n))
    lin[0], lin[1] = km.T, kc.T
    loads = np.empty((n, 4))
    loads[:, :3], loads[:, 3] = ku, c0
    T = btop @ ku
    la, lb = lowpass_coefficients(h, ctl[T_LP])
    hc, hd = highpass_coefficients(h, ctl[T_HP])
    return (lin, loads, (S[0, 0], S[0, 1], S[0, 2], S[1, 0], S[1, 1], S[1, 2], S[2, 0],
                         S[2, 1], S[2, 2]), (T[0], T[1], T[2]), (la, lb, hc, hd))


@njit(cache=True, inline="always")
def _motor(x0, x1, x2, f, t, dfu, dfw, dtu, dtw, pc, g_, w_, t0, t1, den, tau_max,
           tau_min):
    """tau_m1 (affine in x2 and in tau_top1 = tl + T0 f + T1 t + T2 tau_m, solved for tau_m;
    den = 1 / (1 + W T2)) clamped to [tau_min, tau_max], and its derivatives by (x0, x1,
    x2)."""
    tau = (pc - g_ * x2 - w_ * (t0 * f + t1 * t)) * den
    if tau > tau_max:
        return tau_max, 0.0, 0.0, 0.0
    if tau < tau_min:
        return tau_min, 0.0, 0.0, 0.0
    return tau, -w_ * (t0 * dfu + t1 * dtu) * den, -w_ * (t0 * dfw + t1 * dtw) * den, -g_ * den



@njit(cache=True, inline="always")
def _step(lin, loads, S, T, coef, U, btop, omega_top, p, ctl, q, v, a, c, h, tol, max_iter,
          newton, contact, q1, v1, a1, c1):
    """One average-acceleration Newmark step of size h with the controller (module
    docstring), from (q, v, a, c) into (q1, v1, a1, c1).  Convergence: |dx_k| <= tol
    (|x_k| + s_k), s = (a1, e, |omega_sp| + e).  Returns (converged, f_bit, t_bit,
    iterations, u_bit)."""
    b0, b1, b2, b3, b4, b5, b6, b7 = _constants(h)
    n = q.size
    for i in range(n):
        q1[i] = b0 * q[i] + b2 * v[i] + b3 * a[i]
        a1[i] = b1 * q[i] + b4 * v[i] + b5 * a[i]
    # column by column, as newmark._step: the same sums in the same order, vectorised over i
    for i in range(n):
        v1[i] = loads[i, 3]
    for j in range(n):
        qj, aj = q1[j], a1[j]
        for i in range(n):
            v1[i] += lin[0, j, i] * qj + lin[1, j, i] * aj
    xl0 = xl1 = x0 = x1 = tl = 0.0
    for i in range(n):
        q1[i] = v1[i]
        vl = v[i] + b6 * a[i] + b7 * (b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i])
        ve = v[i] + h * a[i]
        xl0 += U[i, 0] * vl
        xl1 += U[i, 1] * vl
        x0 += U[i, 0] * ve
        x1 += U[i, 1] * ve
        tl += btop[i] * q1[i]
    r = n - 1       # U[:, 2] = e_r: the third speed is q_r'
    xl2 = v[r] + b6 * a[r] + b7 * (b0 * (q1[r] - q[r]) - b2 * v[r] - b3 * a[r])
    x2 = v[r] + h * a[r]
    xl1 += omega_top
    x1 += omega_top
    # the motor torque: u = P - G x2 - W tau_top1 before the clamp (module docstring)
    tau_max, tau_min = ctl[TAU_MAX], ctl[TAU_MIN]
    g_, w_, p0, ly0, _ = motor_affine(ctl, coef, c, h)
    pc = p0 - w_ * tl
    den = 1.0 / (1.0 + w_ * T[2])
    t0, t1 = T[0], T[1]
    scale2 = abs(omega_top) + p[5]
    tau = 0.0
    s00, s01, s02, s10, s11, s12, s20, s21, s22 = S
    for it in range(1, max_iter + 1):
        f, t, dfu, dfw, dtu, dtw = _law(x0, x1, contact, p)
        tau, m0, m1, m2 = _motor(x0, x1, x2, f, t, dfu, dfw, dtu, dtw, pc, g_, w_, t0, t1,
                                 den, tau_max, tau_min)
        r0 = x0 - xl0 - (s00 * f + s01 * t + s02 * tau)
        r1 = x1 - xl1 - (s10 * f + s11 * t + s12 * tau)
        r2 = x2 - xl2 - (s20 * f + s21 * t + s22 * tau)
        if newton:
            # J = I - S dF/dx, dF/dx rows: (dfu, dfw, 0), (dtu, dtw, 0), (m0, m1, m2)
            j00 = 1.0 - (s00 * dfu + s01 * dtu + s02 * m0)
            j01 = -(s00 * dfw + s01 * dtw + s02 * m1)
            j02 = -s02 * m2
            j10 = -(s10 * dfu + s11 * dtu + s12 * m0)
            j11 = 1.0 - (s10 * dfw + s11 * dtw + s12 * m1)
            j12 = -s12 * m2
            j20 = -(s20 * dfu + s21 * dtu + s22 * m0)
            j21 = -(s20 * dfw + s21 * dtw + s22 * m1)
            j22 = 1.0 - s22 * m2
            k00 = j11 * j22 - j12 * j21
            k01 = j02 * j21 - j01 * j22
            k02 = j01 * j12 - j02 * j11
            k10 = j12 * j20 - j10 * j22
            k11 = j00 * j22 - j02 * j20
            k12 = j02 * j10 - j00 * j12
            k20 = j10 * j21 - j11 * j20
            k21 = j01 * j20 - j00 * j21
            k22 = j00 * j11 - j01 * j10
            inv = -1.0 / (j00 * k00 + j01 * k10 + j02 * k20)
            d0 = (k00 * r0 + k01 * r1 + k02 * r2) * inv
            d1 = (k10 * r0 + k11 * r1 + k12 * r2) * inv
            d2 = (k20 * r0 + k21 * r1 + k22 * r2) * inv
        else:
            d0, d1, d2 = -r0, -r1, -r2
        x0 += d0
        x1 += d1
        x2 += d2
        if not (math.isfinite(x0) and math.isfinite(x1) and math.isfinite(x2)):
            break
        if (abs(d0) <= tol * (abs(x0) + p[0]) and abs(d1) <= tol * (abs(x1) + p[5])
                and abs(d2) <= tol * (abs(x2) + scale2)):
            f, t, dfu, dfw, dtu, dtw = _law(x0, x1, contact, p)
            tau = _motor(x0, x1, x2, f, t, dfu, dfw, dtu, dtw, pc, g_, w_, t0, t1, den,
                         tau_max, tau_min)[0]
            u_bit = 0.0
            tau_top = 0.0
            for i in range(n):
                q1[i] += loads[i, 0] * f + loads[i, 1] * t + loads[i, 2] * tau
                a1[i] = b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i]
                v1[i] = v[i] + b6 * a[i] + b7 * a1[i]
                u_bit += U[i, 0] * q1[i]
                tau_top += btop[i] * q1[i]
            controller_update(ctl, coef, c, c1, tau, tau_top, v1[n - 1], ly0, h)
            return True, f, t, it, u_bit
    return False, 0.0, 0.0, max_iter, 0.0


@njit(cache=True)
def initial_state(model, q, v):
    """Acceleration at t = 0 and the controller's state: the top drive turns at the set point
    and the motor gives the torque of the steady rotation, -t_bit - g_r (bit torque and the
    damping of the rigid rotation), clamped to [0, tau_max]; the integral holds it
    (xi = tau_m / K_i) when K_i > 0.  Returns (a, st, f_bit, t_bit, c)."""
    bu, bt, ctl = model.bu, model.bt, model.ctl
    n = bu.size
    f, t, _, _, _, _ = _law(bu @ v, model.omega_top + bt @ v, True, model.p)
    c = initial_controller(-t - model.g[n - 1], ctl, model.btop @ q)
    rhs = model.g + bu * (f + model.f_c) + bt * t - model.C @ v - model.K @ q
    rhs[n - 1] += c[TAU_M]
    a = np.linalg.solve(model.M, rhs)
    st = np.zeros(ST_SIZE)
    st[CONTACT], st[HOLE], st[FIRST_LIFT] = 1.0, bu @ q, -1.0
    return a, st, f, t, c


def prepare(model, h):
    """The :class:`Plan` of a step of size h."""
    return Plan(*_step_matrices(model.M, model.C, model.K, model.g, model.U, model.btop,
                                model.f_c, model.ctl, h))


def step(model, plan, stepping, state, trial, h, contact, st):
    """One step of size h from ``state`` into ``trial`` (:func:`_step`)."""
    ok, f, t, it, u_bit = _step(plan.lin, plan.loads, plan.S, plan.T, plan.coef, model.U,
                                model.btop, model.omega_top, model.p, model.ctl, state.q,
                                state.v, state.a, state.c, h, stepping.tolerance,
                                stepping.max_iterations, stepping.newton, contact, trial.q,
                                trial.v, trial.a, trial.c)
    st[ITERATIONS] += it
    return StepResult(ok, f, t, u_bit)


def accept(model, state, trial, h, st):
    """state <- trial (the controller's state with it)."""
    q, v, a, q1, v1, a1 = state.q, state.v, state.a, trial.q, trial.v, trial.a
    for i in range(q.size):
        q[i], v[i], a[i] = q1[i], v1[i], a1[i]
    c, c1 = state.c, trial.c
    for i in range(c.size):
        c[i] = c1[i]


def record(model, out, row, src, f_bit, t_bit, contact):
    """Output row ``row``: q, q', f_bit, t_bit, tau_m, tau_top and the contact flag."""
    out.q[row], out.v[row], out.f[row], out.t[row] = src.q, src.v, f_bit, t_bit
    out.tau_m[row], out.tau_top[row] = src.c[TAU_M], src.c[TAU_TOP]
    out.contact[row] = contact


@njit(cache=True, nogil=True)
def advance(model, state, trial, out, st, rows, n_steps, stepping):
    """Advance ``state`` and ``st`` by n_steps steps: the driver
    (:func:`drillstring.dynamics.kernels.driver.advance`) with this model's step (see
    :func:`drillstring.dynamics.kernels.newmark.advance` for the arguments)."""
    return driver.advance(model, state, trial, out, st, rows, n_steps, stepping)


driver.register(Model, driver.ModelFunctions(prepare, step, accept, record))
