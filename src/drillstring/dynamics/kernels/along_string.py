"""The axial-torsional step with friction along the string (a deviated well), for the driver.

The reduced model (imposed top speed: the basis [Phi] and the lifting; with a top drive the
basis B = [Phi r] of :mod:`drillstring.dynamics.top_drive`) is loaded at every node i lying
on the wall by the friction of :func:`drillstring.interactions.wall.along_string.wall_friction`
against the node's sliding velocity (u'_i, r_i omega_i), u'_i = P_u,i . q',
omega_i = Omega + P_t,i . q' (P_u, P_t: the rows of the basis at the node's DOFs):

    M q'' + C q' + K q = g + b_u (f_bit + f_c) + b_t t_bit + sum_i (P_u,i F_u,i
                         + r_i P_t,i F_w,i) [+ e_r tau_m]

The loads depend on every node's speed, so the step cannot be condensed onto the bit: Newton
iterates on all the reduced coordinates q1 of the average-acceleration Newmark step
(Appendix D), with q1' = b1 (q1 - q) - ... affine in q1, on the residual

    R(q1) = K_eff q1 - f_eff - G(q1'),      K_eff = K + b0 M + b1 C,

with the exact Jacobian  J = K_eff - b1 dG/dq' [+ e_r dtau_m], b1 = delta_NM / (alpha_NM h)
(the loads G of the wall and the bit and dG/dq': :mod:`.along_string_loads`).  The
top-drive motor torque, when a controller turns the top, is the PI law of
:mod:`drillstring.interactions.top.controller` (as in the top drive's step), affine in q1'_r
and in the surface torque tau_top1 = b_top . q1 before its clamp.  Convergence:
max |b1 dq| <= tol (max |q1'| + v_scale), v_scale the generalised speed of the top speed, or
a correction at the round-off of q1.

Cost.  Newton stays on the n reduced coordinates: condensing the step onto the 2 m sliding
speeds of the m wall nodes (the equation written in the nodal speeds, with the matrix
P K_eff^-1 P^T) or a low-rank (Woodbury) update of K_eff would pay only with 2 m < n, and the
example has m = 78 wall nodes for n = 9 coordinates.  An iteration costs the m laws and the
friction's Jacobian, O(m n^2) (the symmetric Gram product P^T (D P):
:mod:`drillstring.dynamics.kernels.along_string_loads`).  Here: the nodes without a normal
force left out once for all (:func:`bundle`), the buffers in the :class:`Plan` (no
allocation in a step) and the n x n system solved in place (Gaussian elimination with
partial pivoting).  Against the dense rank-2 update of each node, the allocations and
np.linalg.solve of the first version: half the time per step at the same 2.0 iterations
(bench/along_string.py, docs/deviated-dynamics.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring.dynamics.kernels import driver
from drillstring.dynamics.kernels.along_string_loads import (
    WORK_SIZE,
    U,
    W,
    bit_loads,
    loads,
    node_speeds,
    project,
    unpack,
    wall_laws,
)
from drillstring.dynamics.kernels.driver import (
    CONTACT,
    FIRST_LIFT,
    HOLE,
    ITERATIONS,
    ST_SIZE,
    StepResult,
)
from drillstring.dynamics.kernels.newmark import _constants
from drillstring.dynamics.kernels.topdrive import (
    Output,  # the top drive's state, output rows, accept and record: the same fields
    State,
    accept,
    record,
)
from drillstring.interactions.top.controller import (
    CTL_SIZE,
    LP,
    TAU_M,
    TAU_MAX,
    TAU_MIN,
    TAU_TOP,
    controller_update,
    initial_controller,
    motor_affine,
)
from drillstring.interactions.top.filters import highpass_coefficients, lowpass_coefficients

__all__ = ["Model", "Output", "Plan", "State", "accept", "advance", "bundle", "initial_state",
           "prepare", "record", "step"]


class Model(NamedTuple):
    """The reduced model with friction along the string, as the kernels take it (the wall
    nodes: those with a normal force)."""

    M: np.ndarray          # reduced mass (n, n)
    C: np.ndarray          # reduced damping (n, n)
    K: np.ndarray          # reduced stiffness (n, n)
    g: np.ndarray          # constant reduced source (n,)
    bu: np.ndarray         # row of the basis at the bit's axial DOF (n,)
    bt: np.ndarray         # row at the bit's rotation DOF (n,)
    PuT: np.ndarray        # the rows at the wall nodes' axial DOFs, transposed (n, m)
    PtT: np.ndarray        # at their rotation DOFs (n, m)
    normal: np.ndarray     # normal force N of each wall node, N (m,)
    radius: np.ndarray     # contact radius r, m (m,)
    mu_k: np.ndarray       # kinetic friction coefficient (m,)
    mu_s: np.ndarray       # static friction coefficient (m,)
    eps: float             # regularisation speed, m/s
    v_s: float             # Stribeck speed, m/s
    v_scale: float         # scale of the generalised speeds (convergence)
    btop: np.ndarray       # surface torque tau_top = btop . q (n,), N m
    omega_top: float       # imposed top speed Omega or the set point, rad/s
    f_c: float             # static bit reaction, N
    p: np.ndarray          # bit-law constants (kernels/newmark.py)
    ctl: np.ndarray        # controller constants (interactions/top/controller.py)
    controlled: bool       # a top drive turns the top: the last coordinate is q_r


class Plan(NamedTuple):
    """What a step of size h needs: K_eff, the filters' coefficients and the buffers."""

    keff: np.ndarray       # K + b0 M + b1 C
    kp: np.ndarray         # its upper triangle, packed row by row (n (n + 1) / 2,)
    coef: np.ndarray       # Tustin coefficients (a, b) low-pass, (c, d) high-pass
    jp: np.ndarray         # buffer: the packed symmetric part of the Jacobian
    jac: np.ndarray        # buffer: the Jacobian (n, n)
    vec: np.ndarray        # buffers: the residual, f_eff (2, n)
    work: np.ndarray       # buffers: the wall nodes' speeds and laws (WORK_SIZE, m)
    Y: np.ndarray          # buffer: D P, (2, n, m) (:func:`.along_string_loads.project`)


def bundle(M, C, K, g, bu, bt, Pu, Pt, normal, radius, mu_k, mu_s, eps: float, v_s: float,
           v_scale: float, btop, omega_top: float, f_c: float, p, ctl, controlled: bool) -> Model:
    """The :class:`Model` of these arrays (see its fields); the nodes of zero normal force
    carry no friction and are left out."""
    def arr(x):
        return np.ascontiguousarray(x, dtype=float)
    wall = np.asarray(normal) != 0.0
    return Model(arr(M), arr(C), arr(K), arr(g), arr(bu), arr(bt), arr(np.asarray(Pu)[wall].T),
                 arr(np.asarray(Pt)[wall].T), arr(normal)[wall], arr(radius)[wall],
                 arr(mu_k)[wall], arr(mu_s)[wall], float(eps), float(v_s), float(v_scale),
                 arr(btop), float(omega_top), float(f_c), p, arr(ctl), bool(controlled))


@njit(cache=True, inline="always")
def _solve(A, b):
    """b <- A^-1 b by Gaussian elimination with partial pivoting, in place (A destroyed).
    A system with an infinite or NaN entry, or singular, raises LinAlgError, as
    np.linalg.solve does (the integration reports it as a diverged response)."""
    n = b.size
    check = 0.0             # x - x is 0 for a finite x, NaN otherwise
    for i in range(n):
        check += b[i] - b[i]
        for j in range(n):
            check += A[i, j] - A[i, j]
    if check != 0.0:
        raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
    for k in range(n):
        piv, big = k, abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                piv, big = i, abs(A[i, k])
        if piv != k:
            for j in range(k, n):
                A[k, j], A[piv, j] = A[piv, j], A[k, j]
            b[k], b[piv] = b[piv], b[k]
        if big == 0.0:
            raise np.linalg.LinAlgError("Matrix is singular to machine precision.")
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            lik = A[i, k] * inv
            if lik != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= lik * A[k, j]
                b[i] -= lik * b[k]
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, n):
            s -= A[k, j] * b[j]
        b[k] = s / A[k, k]


@njit(cache=True)
def _step(model, plan, q, v, a, c, h, tol, max_iter, contact, q1, v1, a1, c1):
    """One average-acceleration Newmark step of size h, Newton on all the coordinates
    (module docstring), from (q, v, a, c) into (q1, v1, a1, c1).  Returns (converged, f_bit,
    t_bit, iterations, u_bit)."""
    b0, b1, b2, b3, b4, b5, b6, b7 = _constants(h)
    n = q.size
    keff, kp, jp, jac = plan.keff, plan.kp, plan.jp, plan.jac
    rhs, f_eff = plan.vec[0], plan.vec[1]
    work, Y = plan.work, plan.Y
    ud, wd = work[U], work[W]
    M, C, g, bu = model.M, model.C, model.g, model.bu
    # f_eff = g + b_u f_c + M (b0 q + b2 v + b3 a) + C (b1 q + b4 v + b5 a); a1, v1 as buffers
    for i in range(n):
        a1[i] = b0 * q[i] + b2 * v[i] + b3 * a[i]
        v1[i] = b1 * q[i] + b4 * v[i] + b5 * a[i]
    for i in range(n):
        s = g[i] + bu[i] * model.f_c
        for j in range(n):
            s += M[i, j] * a1[j] + C[i, j] * v1[j]
        f_eff[i] = s
    controlled = model.controlled
    ctl, btop = model.ctl, model.btop
    r = n - 1
    g_ = w_ = p0 = ly0 = 0.0
    if controlled:
        g_, w_, p0, ly0, _ = motor_affine(ctl, plan.coef, c, h)
    for i in range(n):      # start from the speeds extrapolated over the step
        q1[i] = q[i] + h * v[i] + 0.5 * h * h * a[i]
    f = t = tau = 0.0
    for it in range(1, max_iter + 1):
        for i in range(n):
            a1[i] = b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i]
            v1[i] = v[i] + b6 * a[i] + b7 * a1[i]
            rhs[i] = f_eff[i]
        for e in range(kp.size):
            jp[e] = kp[e]
        node_speeds(model, v1, ud, wd)
        wall_laws(model, work, b1)
        project(model.PuT, model.PtT, work, Y, rhs, jp)
        unpack(jp, jac)
        f, t = bit_loads(model, v1, contact, rhs, jac, b1)
        if controlled:
            tau_top = 0.0
            for j in range(n):
                tau_top += btop[j] * q1[j]
            tau = p0 - g_ * v1[r] - w_ * tau_top     # the PI law before its clamp
            if tau > ctl[TAU_MAX]:
                tau = ctl[TAU_MAX]
            elif tau < ctl[TAU_MIN]:
                tau = ctl[TAU_MIN]
            else:
                for j in range(n):
                    jac[r, j] += w_ * btop[j]
                jac[r, r] += g_ * b1
            rhs[r] += tau
        for i in range(n):
            s = -rhs[i]
            for j in range(n):
                s += keff[i, j] * q1[j]
            rhs[i] = -s
        _solve(jac, rhs)          # rhs <- the correction dq
        big = speed = size = 0.0
        for i in range(n):
            q1[i] += rhs[i]
            big = max(big, abs(rhs[i]))
            speed = max(speed, abs(v1[i]))
            size = max(size, abs(q1[i]))
        if not math.isfinite(big):
            break
        if b1 * big <= tol * (speed + model.v_scale) or big <= 1e-14 * size:
            for i in range(n):
                a1[i] = b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i]
                v1[i] = v[i] + b6 * a[i] + b7 * a1[i]
            u_bit = 0.0
            tau_top = 0.0
            for i in range(n):
                u_bit += model.bu[i] * q1[i]
                tau_top += btop[i] * q1[i]
            if controlled:
                controller_update(ctl, plan.coef, c, c1, tau, tau_top, v1[r], ly0, h)
            else:
                c1[TAU_TOP] = tau_top
            return True, f, t, it, u_bit
    return False, 0.0, 0.0, max_iter, 0.0


@njit(cache=True)
def initial_state(model, q, v, contact):
    """Acceleration at t = 0 from the equation of motion with the friction and bit loads at
    the initial speeds, the controller's state (the motor giving the torque of the steady
    rotation, :func:`drillstring.interactions.top.controller.initial_controller`, as
    :func:`drillstring.dynamics.kernels.topdrive.initial_state`) and the driver's scalar
    state.  Returns (a, st, f_bit, t_bit, c)."""
    n = q.size
    rhs = model.g + model.bu * model.f_c - model.C @ v - model.K @ q
    jac = np.zeros((n, n))
    before = rhs[n - 1]
    f, t = loads(model, v, contact, rhs, jac, 0.0)
    if model.controlled:
        # the torque of the steady rotation: the friction and bit torques on the rigid
        # rotation and its damping (-t_bit - g_r without friction, as kernels/topdrive.py)
        c = initial_controller(-(rhs[n - 1] - before) - model.g[n - 1], model.ctl,
                               model.btop @ q)
        rhs[n - 1] += c[TAU_M]
    else:
        c = np.zeros(CTL_SIZE)
        c[TAU_TOP] = model.btop @ q
        c[LP] = c[TAU_TOP]       # the low-passed torque starts at the surface torque
    a = np.linalg.solve(model.M, rhs)
    st = np.zeros(ST_SIZE)
    st[CONTACT], st[HOLE], st[FIRST_LIFT] = (1.0 if contact else 0.0), model.bu @ q, -1.0
    return a, st, f, t, c


@njit(cache=True)
def _plan(M, C, K, ctl, m, h):
    b0, b1 = _constants(h)[:2]
    la, lb = lowpass_coefficients(h, ctl[4])
    hc, hd = highpass_coefficients(h, ctl[3])
    keff = K + b0 * M + b1 * C
    n = keff.shape[0]
    kp = np.empty(n * (n + 1) // 2)
    e = 0
    for j in range(n):
        for k in range(j, n):
            kp[e] = keff[j, k]
            e += 1
    return Plan(keff, kp, np.array([la, lb, hc, hd]), np.empty(kp.size), np.empty((n, n)),
                np.empty((2, n)), np.empty((WORK_SIZE, m)), np.empty((2, n, m)))


def prepare(model, h):
    """The :class:`Plan` of a step of size h."""
    return _plan(model.M, model.C, model.K, model.ctl, model.normal.size, h)


def step(model, plan, stepping, state, trial, h, contact, st):
    """One step of size h from ``state`` into ``trial`` (:func:`_step`)."""
    ok, f, t, it, u_bit = _step(model, plan, state.q, state.v, state.a, state.c, h,
                                stepping.tolerance, stepping.max_iterations, contact,
                                trial.q, trial.v, trial.a, trial.c)
    st[ITERATIONS] += it
    return StepResult(ok, f, t, u_bit)


@njit(cache=True, nogil=True)
def advance(model, state, trial, out, st, rows, n_steps, stepping):
    """Advance ``state`` and ``st`` by n_steps steps: the driver
    (:func:`drillstring.dynamics.kernels.driver.advance`) with this model's step (see
    :func:`drillstring.dynamics.kernels.newmark.advance` for the arguments)."""
    return driver.advance(model, state, trial, out, st, rows, n_steps, stepping)


driver.register(Model, driver.ModelFunctions(prepare, step, accept, record))
