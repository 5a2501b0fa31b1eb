"""The top drive's PI speed controller, discretised for the Newmark step (issue 15).

The motor torque of the PI loop, discretised with the trapezoidal rule of the average-
acceleration Newmark step (:mod:`.filters`),

    e1 = -q_r'1 - Z z1,   xi1 = xi0 + h/2 (e0 + e1),   tau_m1 = sat(K_p e1 + K_i xi1)

(q_r': the speed of the top drive in the frame turning at the set point; z: the high-passed,
low-passed torque at the top of the string tau_top of Z-Torque, Z = 0 otherwise; sat: the
clamp to [tau_min, tau_max], tau_min = 0 unless the drive brakes) is affine in q_r'1 and
tau_top1 within a step (:func:`motor_affine`), so each model's step keeps an exact Jacobian.
Anti-windup by clamping: the integral stops while the motor is saturated and the error
pushes further into saturation (:func:`controller_update`).  The constants and the state
are arrays of the layouts below, as the compiled steps take them (the axial-torsional steps
:mod:`drillstring.dynamics.kernels.topdrive` and
:mod:`drillstring.dynamics.kernels.along_string`, the full model's
:mod:`drillstring.dynamics.kernels.full`); the gains are :mod:`.tuning`'s.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["CTL_SIZE", "ERR", "HP", "KI", "KP", "LP", "SAT", "TAU_M", "TAU_MAX", "TAU_MIN",
           "TAU_TOP", "T_HP", "T_LP", "XI", "ZF", "constants_of", "controller_constants",
           "controller_update", "initial_controller", "motor_affine"]

# layout of the controller state c: integral xi (rad), error e (rad/s), low-passed torque y,
# high-passed torque z (N m), motor torque tau_m, torque at the top tau_top (N m), saturated
XI, ERR, LP, HP, TAU_M, TAU_TOP, SAT, CTL_SIZE = range(8)
# layout of the controller constants: K_p, K_i, Z, t_hp, t_lp, tau_max, tau_min
KP, KI, ZF, T_HP, T_LP, TAU_MAX, TAU_MIN = range(7)


def controller_constants(kp: float, ki: float, z: float, t_hp: float, t_lp: float,
                         tau_max: float, tau_min: float = 0.0) -> np.ndarray:
    """The controller constants ``ctl`` of the layout above (SI units)."""
    return np.array([kp, ki, z, t_hp, t_lp, tau_max, tau_min], dtype=float)


def constants_of(g) -> np.ndarray:
    """:func:`controller_constants` of the gains ``g``
    (:class:`~drillstring.interactions.top.tuning.Gains`)."""
    return controller_constants(g.proportional, g.integral, g.torque_feedback, g.highpass_time,
                                g.lowpass_time, g.max_torque, g.min_torque)


@njit(cache=True, inline="always")
def motor_affine(ctl, coef, c, h):
    """The PI law of a step of size h from the controller state c, before its clamp:
    tau_m1 = P - G q_r'1 - W tau_top1 with P = p0 (p0 - W tl once tau_top1 = tl + ... is
    written through the step's loads).  Returns (G, W, p0, ly0, cz): the low-passed torque
    y1 = ly0 + lb tau_top1 and the high-passed z1 = cz + hd lb tau_top1."""
    kp, ki, zf = ctl[KP], ctl[KI], ctl[ZF]
    la, lb, hc, hd = coef[0], coef[1], coef[2], coef[3]
    g_ = kp + 0.5 * h * ki
    ly0 = la * c[LP] + lb * c[TAU_TOP]           # y1 = ly0 + lb tau_top1
    cz = hc * c[HP] + hd * (ly0 - c[LP])         # z1 = cz + hd lb tau_top1
    w_ = g_ * zf * hd * lb
    return g_, w_, ki * (c[XI] + 0.5 * h * c[ERR]) - g_ * zf * cz, ly0, cz


@njit(cache=True, inline="always")
def controller_update(ctl, coef, c, c1, tau, tau_top, v_r, ly0, h):
    """The controller state c1 at the end of a step of size h (the motor torque tau, the
    surface torque tau_top, the speed q_r'1 = v_r in the turning frame; ly0 of
    :func:`motor_affine`), anti-windup by clamping."""
    zf, tau_max, tau_min = ctl[ZF], ctl[TAU_MAX], ctl[TAU_MIN]
    lb, hc, hd = coef[1], coef[2], coef[3]
    y1 = ly0 + lb * tau_top
    z1 = hc * c[HP] + hd * (y1 - c[LP])
    e1 = -v_r - zf * z1
    saturated = (tau >= tau_max and e1 > 0.0) or (tau <= tau_min and e1 < 0.0)
    c1[XI] = c[XI] if saturated else c[XI] + 0.5 * h * (c[ERR] + e1)
    c1[ERR], c1[LP], c1[HP] = e1, y1, z1
    c1[TAU_M], c1[TAU_TOP] = tau, tau_top
    c1[SAT] = 1.0 if (tau >= tau_max or tau <= tau_min) else 0.0


@njit(cache=True)
def initial_controller(demand, ctl, tau_top):
    """The controller state at t = 0, the top drive at the set point: the motor gives the
    torque ``demand`` of the steady rotation, clamped to [tau_min, tau_max], held by the
    integral (xi = tau_m / K_i) when K_i > 0 (else tau_m = 0); ``tau_top`` the torque at
    the top of the string (the low-pass starts there)."""
    tau = min(max(demand, ctl[TAU_MIN]), ctl[TAU_MAX])
    c = np.zeros(CTL_SIZE)
    if ctl[KI] > 0.0:
        c[XI] = tau / ctl[KI]
    else:
        tau = 0.0
    c[TAU_M] = tau
    c[TAU_TOP] = tau_top
    c[LP] = c[TAU_TOP]
    return c
