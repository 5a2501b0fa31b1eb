"""Bit-rock interaction (Section 3.1.5, Eqs. 3-30 to 3-32), for Python callers.

The law is that of Tucker and Wang for PDC bits, rewritten with the regularisation Z:

    u_dot_bit = -a1 - a2 f_bit + a3 omega_bit                                   (3-30)
    t_bit     = -a4 DOC - a5,   DOC = u_dot_bit / omega_bit
    f_bit = -u_dot_bit/(a2 Z^2) + a3 omega_bit/(a2 Z) - a1/a2                   (3-31)
    t_bit = -u_dot_bit a4 Z^2/omega_bit - a5 Z
    Z(omega) = omega / sqrt(omega^2 + e^2)                                      (3-32)

f_bit < 0 while the rock pushes the bit up: the weight on bit is -f_bit. The compiled kernels
in :mod:`drillstring.kernels.bitrock` are the single source used by the integrators.
"""

from __future__ import annotations

import numpy as np

from drillstring.config import BitRock
from drillstring.kernels.bitrock import bit_force_torque as _law
from drillstring.kernels.bitrock import regularization as _z

__all__ = ["bit_force", "bit_torque", "law_parameters", "rate_of_penetration", "regularization"]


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
    return np.vectorize(_z, otypes=[float])(omega, e)


def _apply(rop, omega, p: BitRock, k: int):
    c = law_parameters(p)
    fn = np.vectorize(lambda r, w: _law(r, w, *c[:6])[k], otypes=[float])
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
