"""The axial-torsional step for the driver: Newmark on a reduced model with the bit-rock law.

Plain arrays and NamedTuples in, plain arrays out.  The equation in reduced coordinates q is

    M q'' + C q' + K q = g + b_u (f_bit + f_c) + b_t t_bit                 (3-49, 4-46)

with u_dot_bit = b_u . q', omega_bit = Omega + b_t . q' (the lifting of the imposed top rotation
turns the whole string at Omega) and the law (3-31) evaluated by
:func:`drillstring.interactions.bit.thesis.bit_force_torque`.  f_bit replaces the static reaction
-f_c balanced by the prestress, so the load about u_S is f_bit + f_c (NOTES.md on 4-45).

This module supplies the model's part of the time stepping: the step condensed onto the two bit
speeds (:func:`step`), its matrices per step size (:func:`prepare`), :func:`accept` and the
output rows (:func:`record`); the loop (step halving, lift-off and bounce, output sampling) is
:func:`drillstring.dynamics.kernels.driver.advance`, compiled here into :func:`advance`.
"""

from __future__ import annotations

import math
import types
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
from drillstring.dynamics.kernels.simd import transposed_products
from drillstring.interactions.bit import rgd
from drillstring.interactions.bit.laws import bit_law
from drillstring.interactions.bit.thesis import bit_force_torque, random_bit_force_torque

__all__ = ["Model", "Output", "Plan", "Regenerative", "Start", "State", "accept",
           "accept_regenerative", "advance", "bundle", "initial_state", "prepare", "record",
           "step", "step_regenerative"]


class Model(NamedTuple):
    """The reduced model with the bit-rock law, as the kernels take it."""

    M: np.ndarray          # reduced mass (n, n)
    C: np.ndarray          # reduced damping (n, n)
    K: np.ndarray          # reduced stiffness (n, n)
    g: np.ndarray          # constant reduced source (n,)
    bu: np.ndarray         # row of the basis at the bit's axial DOF (n,)
    bt: np.ndarray         # row at the bit's rotation DOF (n,)
    U: np.ndarray          # [bu bt] (n, 2), C-contiguous
    omega_top: float       # imposed top speed Omega, rad/s
    f_c: float             # static bit reaction, N
    p: np.ndarray          # law constants (a1..a5, e), germ (G11, G12, G22), law (laws.py)


class State(NamedTuple):
    """Newmark state: q, q', q'' (n,) each; also the buffers of a trial step."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


class Output(NamedTuple):
    """Stored rows: q, q' (rows, n), f_bit, t_bit (rows,), bit on the rock (rows,) int8."""

    q: np.ndarray
    v: np.ndarray
    f: np.ndarray
    t: np.ndarray
    contact: np.ndarray


class Plan(NamedTuple):
    """What a step of size h needs (:func:`_step_matrices`)."""

    km_t: np.ndarray       # (K_eff^-1 M)^T, C-contiguous
    kc_t: np.ndarray       # (K_eff^-1 C)^T
    c0: np.ndarray         # K_eff^-1 (g + b_u f_c)
    ku: np.ndarray         # K_eff^-1 U
    S: np.ndarray          # b1 U^T K_eff^-1 U
    b: tuple               # the Newmark constants b0..b7 of h (:func:`_constants`)
    law: tuple             # p[0:10], the law's constants and code (constant over a run)


class Start(NamedTuple):
    """Result of :func:`initial_state`."""

    a: np.ndarray          # q''(0)
    st: np.ndarray         # the driver's scalar state
    f_bit: float
    t_bit: float


def bundle(M, C, K, g, bu, bt, omega_top: float, f_c: float, p) -> Model:
    """The :class:`Model` of these arrays (see its fields)."""
    return Model(M, C, K, g, bu, bt, np.ascontiguousarray(np.column_stack([bu, bt])),
                 float(omega_top), float(f_c), p)


@njit(cache=True)
def _law(u_dot, omega, contact, p):
    """Bit force and torque at bit speeds (u_dot_bit, omega_bit), zero off-bottom, and
    their Jacobian d(f, t)/d(u_dot, omega).  p = (a1, a2, a3, a4, a5, e, G11, G12, G22, law
    code, law constants): the law of :func:`drillstring.interactions.bit.laws.bit_law` (by
    default (3-31) with the germ [G_b] of the random law (4-15); G = I is the deterministic
    law)."""
    if not contact:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if p[9] == 0.0:     # the thesis' law, called directly: the hot path as compiled before
        return random_bit_force_torque(u_dot, omega, p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                                       p[7], p[8])
    return bit_law(u_dot, omega, p)


def _inlined(dispatcher, **callees):
    """The function of the compiled ``dispatcher`` compiled again to be inlined into its
    callers (``inline="always"``), the global functions it calls named in ``callees``
    replaced by these (inlined ones): the same source, the same floats."""
    f = dispatcher.py_func
    return njit(inline="always")(types.FunctionType(
        f.__code__, {**f.__globals__, **callees}, f.__name__, f.__defaults__, f.__closure__))


# the thesis' law of the step, inlined: a call stores and reloads the step's live scalars,
# and inlined, the last evaluation of a step computes no derivatives
_thesis_law = _inlined(random_bit_force_torque, bit_force_torque=_inlined(bit_force_torque))


@njit(cache=True)
def _constants(h):
    """Newmark constants b0..b7 of Appendix D, average acceleration (alpha = 1/4, delta = 1/2)."""
    alpha_nm, delta_nm = 0.25, 0.5
    return (1.0 / (alpha_nm * h * h), delta_nm / (alpha_nm * h), 1.0 / (alpha_nm * h),
            1.0 / (2.0 * alpha_nm) - 1.0,          # Appendix D prints 1/(2 + alpha) - 1: typo
            delta_nm / alpha_nm - 1.0, h / 2.0 * (delta_nm / alpha_nm - 2.0),
            h * (1.0 - delta_nm), delta_nm * h)


@njit(cache=True)
def _step_matrices(M, C, K, g, U, f_c, h):
    """What a step of size h needs, computed once per step size: K_eff^-1 M and K_eff^-1 C
    (D-4), c = K_eff^-1 (g + b_u f_c), K_eff^-1 U and S = b1 U^T K_eff^-1 U.

    With them the linear part of a step costs two n x n matrix-vector products."""
    b0, b1 = _constants(h)[:2]
    kinv = np.linalg.inv(K + b0 * M + b1 * C)
    ku = kinv @ U
    return kinv @ M, kinv @ C, kinv @ (g + U[:, 0] * f_c), ku, b1 * (U.T @ ku)


@njit(cache=True, inline="always")
def _plan_law(u_dot, omega, contact, p, c):
    """:func:`_law` with p[0:10] given as the values c (:attr:`Plan.law`): read once per
    step size, not at each call, they are loop invariants of the driver's loop, and so is
    what the law computes from them alone (a1/a2, e^2, the cross term's floors)."""
    if not contact:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if c[9] == 0.0:
        return _thesis_law(u_dot, omega, c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8])
    return bit_law(u_dot, omega, p)


@njit(cache=True, inline="always")
def _step(km_t, kc_t, c0, ku, S, bc, lc, U, omega_top, p, q, v, a, h, tol, max_iter, newton,
          contact, q1, v1, a1):
    """One implicit average-acceleration Newmark step of size h (Appendix D), from (q, v, a)
    into the buffers (q1, v1, a1).

    The only nonlinearity is the bit load U (f_bit + f_c, t_bit), U = [b_u b_t], so the step is
    condensed exactly onto the two bit speeds x = U^T v1:  q1 = K_eff^-1 (f_eff + U F(x)) and
    v1 = v1_lin + b1 K_eff^-1 U F(x)  give  x = x_lin + b1 S F(x),  S = U^T K_eff^-1 U.
    Newton solves this 2x2 system with the exact Jacobian of the law; the fixed-point scheme of
    Appendix D iterates it (the same iterates as re-solving the full system with the previous
    load).  Convergence: |dx_k| <= tol (|x_k| + s_k) with the law's scales s = (a1, e).
    Written as explicit loops: no temporary arrays in the hot path.  bc = _constants(h) and
    lc = p[0:10], computed once per step size (:class:`Plan`).
    Returns (converged, f_bit, t_bit, iterations, u_bit = b_u . q1).
    """
    b0, b1, b2, b3, b4, b5, b6, b7 = bc
    n = q.size
    # q_lin = K_eff^-1 (g + b_u f_c + M (b0 q + b2 v + b3 a) + C (b1 q + b4 v + b5 a)), into q1
    for i in range(n):
        q1[i] = b0 * q[i] + b2 * v[i] + b3 * a[i]      # M-part of f_eff, then C-part
        a1[i] = b1 * q[i] + b4 * v[i] + b5 * a[i]
    xl0 = xl1 = x0 = x1 = 0.0
    # column by column from the transposes, in vector registers (kernels/simd.py): each
    # v1[i] takes the same sums in the same order as a row-by-row product
    transposed_products(km_t, kc_t, c0, q1, a1, v1)
    # the updates apart from the sums over i (which keep their order, one term at a time):
    # the updates then vectorise.  a1 holds v1_lin, v1 the extrapolated speeds, until the end
    for i in range(n):
        q1[i] = v1[i]
        # v1_lin = v + b6 a + b7 (b0 (q_lin - q) - b2 v - b3 a); x_lin = U^T v1_lin
        a1[i] = v[i] + b6 * a[i] + b7 * (b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i])
        v1[i] = v[i] + h * a[i]    # start from the bit speeds extrapolated over the step
    for i in range(n):
        xl0 += U[i, 0] * a1[i]
        xl1 += U[i, 1] * a1[i]
        x0 += U[i, 0] * v1[i]
        x1 += U[i, 1] * v1[i]
    xl1 += omega_top
    x1 += omega_top
    s00, s01, s10, s11 = S[0, 0], S[0, 1], S[1, 0], S[1, 1]
    for it in range(1, max_iter + 1):
        f, t, dfu, dfw, dtu, dtw = _plan_law(x0, x1, contact, p, lc)
        r0 = x0 - xl0 - (s00 * f + s01 * t)
        r1 = x1 - xl1 - (s10 * f + s11 * t)
        if newton:
            j00 = 1.0 - (s00 * dfu + s01 * dtu)
            j01 = -(s00 * dfw + s01 * dtw)
            j10 = -(s10 * dfu + s11 * dtu)
            j11 = 1.0 - (s10 * dfw + s11 * dtw)
            det = j00 * j11 - j01 * j10
            d0 = -(j11 * r0 - j01 * r1) / det
            d1 = -(-j10 * r0 + j00 * r1) / det
        else:
            d0, d1 = -r0, -r1
        x0 += d0
        x1 += d1
        if not (math.isfinite(x0) and math.isfinite(x1)):
            break
        if abs(d0) <= tol * (abs(x0) + lc[0]) and abs(d1) <= tol * (abs(x1) + lc[5]):
            f, t, _, _, _, _ = _plan_law(x0, x1, contact, p, lc)
            for i in range(n):
                q1[i] += ku[i, 0] * f + ku[i, 1] * t
                a1[i] = b0 * (q1[i] - q[i]) - b2 * v[i] - b3 * a[i]
                v1[i] = v[i] + b6 * a[i] + b7 * a1[i]
            u_bit = 0.0
            for i in range(n):
                u_bit += U[i, 0] * q1[i]
            return True, f, t, it, u_bit
    return False, 0.0, 0.0, max_iter, 0.0


@njit(cache=True)
def initial_state(model, q, v):
    """Acceleration at t = 0 from the equation of motion, and the driver's scalar state (bit on
    the rock, hole bottom at the bit).  Returns :class:`Start`."""
    bu, bt = model.bu, model.bt
    f, t, _, _, _, _ = _law(bu @ v, model.omega_top + bt @ v, True, model.p)
    a = np.linalg.solve(model.M, model.g + bu * (f + model.f_c) + bt * t - model.C @ v
                        - model.K @ q)
    st = np.zeros(ST_SIZE)
    st[CONTACT], st[HOLE], st[FIRST_LIFT] = 1.0, bu @ q, -1.0
    return Start(a, st, f, t)


@njit(cache=True)
def _plan(M, C, K, g, U, f_c, h):
    """:func:`_step_matrices` with K_eff^-1 M and K_eff^-1 C transposed (the order in which
    :func:`_step` reads them)."""
    km, kc, c0, ku, S = _step_matrices(M, C, K, g, U, f_c, h)
    return np.ascontiguousarray(km.T), np.ascontiguousarray(kc.T), c0, ku, S


def prepare(model, h):
    """The :class:`Plan` of a step of size h."""
    p = model.p
    return Plan(*_plan(model.M, model.C, model.K, model.g, model.U, model.f_c, h), _constants(h),
                (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9]))


def step(model, plan, stepping, state, trial, h, contact, st):
    """One step of size h from ``state`` into ``trial`` (:func:`_step`); counts its
    iterations in st.  Returns :class:`~drillstring.dynamics.kernels.driver.StepResult`."""
    ok, f, t, it, u_bit = _step(plan.km_t, plan.kc_t, plan.c0, plan.ku, plan.S, plan.b,
                                plan.law, model.U, model.omega_top, model.p, state.q, state.v,
                                state.a, h, stepping.tolerance, stepping.max_iterations,
                                stepping.newton, contact, trial.q, trial.v, trial.a)
    st[ITERATIONS] += it
    return StepResult(ok, f, t, u_bit)


def accept(model, state, trial, h, st):
    """state <- trial."""
    q, v, a, q1, v1, a1 = state.q, state.v, state.a, trial.q, trial.v, trial.a
    for i in range(q.size):
        q[i], v[i], a[i] = q1[i], v1[i], a1[i]


def record(model, out, row, src, f_bit, t_bit, contact):
    """Output row ``row``: q, q', f_bit, t_bit and the contact flag."""
    out.q[row], out.v[row], out.f[row], out.t[row] = src.q, src.v, f_bit, t_bit
    out.contact[row] = contact


@njit(cache=True, nogil=True)
def advance(model, state, trial, out, st, rows, n_steps, stepping):
    """Advance ``state`` and ``st`` (in place) by n_steps steps of ``stepping.dt``, storing
    every ``stepping.out_every`` steps into ``out`` from row ``rows`` on: the driver
    (:func:`drillstring.dynamics.kernels.driver.advance`) with this model's step.

    Parameters
    ----------
    model : :class:`Model`; state, trial : :class:`State` (trial: the step's buffers)
    out : :class:`Output`; st : the driver's scalar state; rows : rows stored so far
    stepping : :class:`~drillstring.dynamics.kernels.driver.Stepping` (``bit_rock`` True)

    Returns
    -------
    :class:`~drillstring.dynamics.kernels.driver.Advance` (status, rows, event)
    """
    return driver.advance(model, state, trial, out, st, rows, n_steps, stepping)


driver.register(Model, driver.ModelFunctions(prepare, step, accept, record))


class Regenerative(Model):
    """The :class:`Model` of a law with a state, the regenerative law ``rgd``
    (:mod:`drillstring.interactions.bit.rgd`): its own type, so that the step of every other
    law is compiled without the state's updates."""


# step and accept as compiled functions, for step_regenerative and accept_regenerative (the
# registered ones are plain Python: the driver inlines them, a compiled body cannot call them)
_plain_step = njit(inline="always")(step)
_accept = njit(inline="always")(accept)


def step_regenerative(model, plan, stepping, state, trial, h, contact, st):
    """:func:`step`, with h stored for the law: it integrates the bit's position and angle
    over the step from its end speeds."""
    rgd.begin_step(model.p, h)
    return _plain_step(model, plan, stepping, state, trial, h, contact, st)


def accept_regenerative(model, state, trial, h, st):
    """:func:`accept`, and the hole-bottom profile advanced to the accepted state
    (:func:`.rgd.accept_bit`, shared with the full model)."""
    _accept(model, state, trial, h, st)
    rgd.accept_bit(model.p, model.bu, model.bt, model.omega_top, state.q, state.v, h)


driver.register(Regenerative, driver.ModelFunctions(prepare, step_regenerative,
                                                    accept_regenerative, record))
