"""The thesis' bit-rock law (Section 3.1.5, Eqs. 3-30 to 3-32) and its random form (4-12 to 4-15).

The law is that of Tucker and Wang for PDC bits, rewritten with the regularisation Z:

    u_dot_bit = -a1 - a2 f_bit + a3 omega_bit                                   (3-30)
    t_bit     = -a4 DOC - a5,   DOC = u_dot_bit / omega_bit
    f_bit = -u_dot_bit/(a2 Z^2) + a3 omega_bit/(a2 Z) - a1/a2                   (3-31)
    t_bit = -u_dot_bit a4 Z^2/omega_bit - a5 Z
    Z(omega) = omega / sqrt(omega^2 + e^2)                                      (3-32)

f_bit < 0 while the rock pushes the bit up: the weight on bit is -f_bit.  This is the only
place the law is written: the compiled scalar kernels below are what every integrator calls;
the array functions at the end evaluate them for Python callers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring.config import BitRock

__all__ = ["bit_force", "bit_force_torque", "bit_torque", "law_parameters",
           "random_bit_force_torque", "rate_of_penetration", "regularization",
           "regularization_scalar"]


@njit(cache=True)
def regularization_scalar(omega: float, e: float) -> float:
    """Z(omega) = omega / sqrt(omega^2 + e^2), Eq. (3-32)."""
    return omega / math.sqrt(omega * omega + e * e)


@njit(cache=True)
def bit_force_torque(rop: float, omega: float, a1: float, a2: float, a3: float, a4: float,
                     a5: float, e: float):
    """Axial force f_bit (N) and torque t_bit (N m) of the rock on the bit, Eq. (3-31),
    with their partial derivatives.

    f_bit = -rop / (a2 Z^2) + a3 omega / (a2 Z) - a1 / a2
    t_bit = -rop a4 Z^2 / omega - a5 Z

    1/Z^2 = 1 + e^2/omega^2, omega/Z = sqrt(omega^2 + e^2) and Z^2/omega = omega/(omega^2 + e^2)
    are evaluated in these forms, which stay finite except 1/Z^2 at omega = 0 (the bit cannot
    penetrate without turning: the axial dashpot 1/(a2 Z^2) becomes infinite).

    Returns
    -------
    f, t, df/drop, df/domega, dt/drop, dt/domega
    """
    w2e2 = omega * omega + e * e
    inv_z2 = w2e2 / (omega * omega) if omega != 0.0 else math.inf
    f = -rop * inv_z2 / a2 + a3 * math.sqrt(w2e2) / a2 - a1 / a2
    z = omega / math.sqrt(w2e2)
    z2_over_w = omega / w2e2
    t = -rop * a4 * z2_over_w - a5 * z
    df_drop = -inv_z2 / a2
    df_dw = (2.0 * rop * e * e / (omega * omega * omega) if omega != 0.0 else 0.0) / a2 \
        + a3 * z / a2
    dt_drop = -a4 * z2_over_w
    dt_dw = (-rop * a4 * (e * e - omega * omega) / (w2e2 * w2e2)
             - a5 * e * e / (w2e2 * math.sqrt(w2e2)))
    return f, t, df_drop, df_dw, dt_drop, dt_dw


# Speeds below which the random cross term is faded out, relative to a1 (m/s) and e (rad/s).
CROSS_FLOOR = 1e-3


@njit(cache=True)
def _inverse_speed(s: float, floor: float):
    """g(s) ~ 1/s of the cross term, faded out below ``floor``: 1/s for s >= floor,
    s^2/floor^3 for 0 < s < floor (continuous, <= 1/s, and sqrt(g) linear near 0 so that the
    cross term has a finite slope at s = 0) and 0 for s <= 0; and dg/ds."""
    if s >= floor:
        return 1.0 / s, -1.0 / (s * s)
    if s > 0.0:
        f3 = floor * floor * floor
        return s * s / f3, 2.0 * s / f3
    return 0.0, 0.0


@njit(cache=True)
def random_bit_force_torque(rop: float, omega: float, a1: float, a2: float, a3: float,
                            a4: float, a5: float, e: float, g11: float, g12: float, g22: float):
    """Random bit force and torque F = -L_b^T [G_b] L_b x_dot, Eqs. (4-12) to (4-15), with
    their partial derivatives.

    [A_b] = diag(-f/u_dot, -t/omega) (4-12) and L_b = diag(sqrt(A_11), sqrt(A_22)) give
        F_1 = G11 f - G12 k omega,   F_2 = G22 t - G12 k u_dot,   k = sqrt(A_11 A_22).
    [A_b] is positive definite only for u_dot > 0, omega > 0, f < 0, t < 0, and k grows like
    u_dot^(-1/2) or omega^(-1/2) towards its boundary.  Outside that region, and near it, the
    thesis is silent; here (docs/stochastic.md) A_11 = max(-f, 0) g(u_dot) and
    A_22 = max(-t, 0) g(omega), where g(s) = 1/s above a floor (1e-3 a1, 1e-3 e) and fades
    continuously to zero below it (see :func:`_inverse_speed`).  Then A_11, A_22 never exceed
    the printed ones, so the random law stays dissipative wherever the deterministic one is; the
    cross term vanishes at stick, backwards motion and lift-off (f >= 0 or t >= 0), where only
    G11 f and G22 t remain.  With G = I this is exactly :func:`bit_force_torque`.
    """
    f, t, fu, fw, tu, tw = bit_force_torque(rop, omega, a1, a2, a3, a4, a5, e)
    if g12 == 0.0:
        return g11 * f, g22 * t, g11 * fu, g11 * fw, g22 * tu, g22 * tw
    phi1, dphi1_u, dphi1_w = (-f, -fu, -fw) if f < 0.0 else (0.0, 0.0, 0.0)
    phi2, dphi2_u, dphi2_w = (-t, -tu, -tw) if t < 0.0 else (0.0, 0.0, 0.0)
    g1, dg1 = _inverse_speed(rop, CROSS_FLOOR * a1)
    g2, dg2 = _inverse_speed(omega, CROSS_FLOOR * e)
    A11, A22 = phi1 * g1, phi2 * g2
    dA11_u = dphi1_u * g1 + phi1 * dg1
    dA11_w = dphi1_w * g1
    dA22_u = dphi2_u * g2
    dA22_w = dphi2_w * g2 + phi2 * dg2
    k = math.sqrt(A11 * A22)
    if k > 0.0:
        dk_u = (dA11_u * A22 + A11 * dA22_u) / (2.0 * k)
        dk_w = (dA11_w * A22 + A11 * dA22_w) / (2.0 * k)
    else:
        dk_u = dk_w = 0.0
    F = g11 * f - g12 * k * omega
    T = g22 * t - g12 * k * rop
    return (F, T, g11 * fu - g12 * dk_u * omega, g11 * fw - g12 * (dk_w * omega + k),
            g22 * tu - g12 * (dk_u * rop + k), g22 * tw - g12 * dk_w * rop)

def law_parameters(p: BitRock, germ: np.ndarray | None = None) -> np.ndarray:
    """The constant vector of the compiled law, (a1, a2, a3, m a4, m a5, e, G11, G12, G22).

    m = ``p.torque_multiplier`` scales t_bit of (3-31) (Section 3.7.3, Fig. 3.27: x4, x8); the
    force f_bit does not involve a4, a5.  ``germ`` is the 2x2 random germ [G_b] of (4-15)
    (default the identity: the deterministic law).  With a germ the multiplier scales the
    mean law's torque, from which the random law is built.
    """
    g = np.eye(2) if germ is None else np.asarray(germ, dtype=float)
    m = p.torque_multiplier
    return np.array([p.a1, p.a2, p.a3, m * p.a4, m * p.a5, p.regularization,
                     g[0, 0], g[0, 1], g[1, 1]])


def regularization(omega, e: float):
    """Z(omega_bit), Eq. (3-32), -."""
    return np.vectorize(regularization_scalar, otypes=[float])(omega, e)


def _apply(rop, omega, p: BitRock, k: int):
    c = law_parameters(p)
    fn = np.vectorize(lambda r, w: bit_force_torque(r, w, *c[:6])[k], otypes=[float])
    return fn(rop, omega)


def bit_force(rop, omega, p: BitRock):
    """Axial force of the rock on the bit f_bit (N), Eq. (3-31); rop in m/s, omega in rad/s."""
    return _apply(rop, omega, p, 0)


def bit_torque(rop, omega, p: BitRock):
    """Torque of the rock on the bit t_bit (N m), Eq. (3-31), times ``p.torque_multiplier``."""
    return _apply(rop, omega, p, 1)


def rate_of_penetration(f_bit, omega, p: BitRock, regularized: bool = True):
    """The rate of penetration (m/s) that the law (3-31) gives for a bit force f_bit (N) and
    speed omega (rad/s): u_dot = Z^2 (-a1 - a2 f_bit) + a3 omega Z, which is (3-30) when Z = 1."""
    z = regularization(omega, p.regularization) if regularized else 1.0
    return z**2 * (-p.a1 - p.a2 * np.asarray(f_bit)) + p.a3 * np.asarray(omega) * z
