"""The bit-rock laws as the compiled kernels take them: one constant vector, one law call.

The vector (:func:`law_parameters`) is

    p = (a1, a2, a3, m a4, m a5, e, G11, G12, G22, code, c_0 ... c_10)

p[0:6] are the thesis' constants of (3-31) and (3-32) (also the axial law of ``friction-3-33``
and ``stribeck``; a1 and e are the speed scales of the Newton convergence test for every law),
p[6:9] the germ [G_b] of the random law (4-15), ``code`` the law (:data:`CODES`) and c the
constants of the other laws, c_0 = m the torque multiplier.  :func:`bit_law` is what every
integrator calls: for ``thesis`` it is exactly
:func:`~drillstring.interactions.bit.thesis.random_bit_force_torque` (the same floating-point
operations: the thesis results are unchanged).  For the other laws the germ gives random
factors on the law's force and torque, F = G11 f, T = G22 t (docs/bit-rock-laws.md).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring.config import BIT_LAWS, BitRock, ConfigError
from drillstring.interactions.bit import detournay, friction_3_33, rgd, stribeck
from drillstring.interactions.bit.thesis import random_bit_force_torque

__all__ = ["CODES", "N_PARAMETERS", "bit_law", "evaluate", "figure_3_9_torques", "force_torque",
           "law_parameters", "with_history"]

#: the law's code in p[9]
CODES = {name: float(i) for i, name in enumerate(BIT_LAWS)}
#: length of the vector p
N_PARAMETERS = 21


def _constants(p: BitRock) -> list[float]:
    """c_0 ... c_10 of the selected law (c_0: the torque multiplier m)."""
    m = p.torque_multiplier
    if p.law == "friction-3-33":
        c = p.friction_3_33
        return [m, c.mu_bit, c.alpha1, c.alpha2]
    if p.law == "detournay":
        d = p.detournay
        return [m, d.specific_energy, d.force_ratio, d.contact_strength, d.wear_flat_length,
                d.friction, d.gamma, d.radius, d.contact_regularization, d.weakening,
                d.weakening_speed]
    if p.law == "stribeck":
        s = p.stribeck
        if s.proportional_to_wob:
            static, kinetic = s.static_friction * s.radius, s.kinetic_friction * s.radius
        else:
            static, kinetic = s.static_torque, s.kinetic_torque
        return [m, static, kinetic, s.stribeck_speed, s.viscous,
                1.0 if s.proportional_to_wob else 0.0]
    if p.law == "rgd":
        g = p.rgd
        return [m, g.specific_energy, g.force_ratio, g.contact_strength, g.wear_flat_length,
                g.friction, g.gamma, g.radius, g.contact_regularization, float(g.blades),
                g.depth_regularization]
    return []


def law_parameters(p: BitRock, germ: np.ndarray | None = None) -> np.ndarray:
    """The constant vector of the compiled law (module docstring), length
    :data:`N_PARAMETERS`.

    m = ``p.torque_multiplier`` scales t_bit (Section 3.7.3, Fig. 3.27: x4, x8): through a4,
    a5 for ``thesis``, as c_0 for the others.  ``germ``: the 2x2 random germ [G_b] of (4-15)
    (default the identity: the deterministic law).
    """
    g = np.eye(2) if germ is None else np.asarray(germ, dtype=float)
    m = p.torque_multiplier
    out = np.zeros(N_PARAMETERS)
    out[:10] = [p.a1, p.a2, p.a3, m * p.a4, m * p.a5, p.regularization,
                g[0, 0], g[0, 1], g[1, 1], CODES[p.law]]
    c = _constants(p)
    out[10:10 + len(c)] = c
    return out


def with_history(p: np.ndarray, bitrock: BitRock, u0: float, v0: float,
                 omega0: float) -> np.ndarray:
    """The law vector ``p`` with the state of a law that has one (``rgd``: the hole-bottom
    profile of steady drilling at the initial speeds, :func:`.rgd.initial_history`); ``p``
    itself for the others.  The kernels update that state in place at each accepted step."""
    if bitrock.law != "rgd":
        return p
    if not omega0 > 0:
        raise ConfigError(f"bitrock.law = 'rgd' needs a forward initial bit speed (got "
                          f"{omega0:g} rad/s)", parameter="bitrock.law")
    return rgd.initial_history(p, bitrock.rgd.bins_per_blade, u0, v0, omega0)


@njit(cache=True)
def _other(u_dot, omega, p):
    """f, t and their derivatives of the law of code p[9] > 0, before the germ."""
    code = p[9]
    if code == 1.0:
        return friction_3_33.torque_force(u_dot, omega, p[0], p[1], p[2], p[5], p[11], p[12],
                                          p[13])
    if code == 2.0:
        return detournay.torque_force(u_dot, omega, p[5], p[11], p[12], p[13], p[14], p[15],
                                      p[16], p[17], p[18], p[19], p[20])
    if code == 3.0:
        return stribeck.torque_force(u_dot, omega, p[0], p[1], p[2], p[5], p[11], p[12],
                                     p[13], p[14], p[15])
    return rgd.torque_force(u_dot, omega, p)


@njit(cache=True)
def bit_law(u_dot, omega, p):
    """Bit force f_bit (N), torque t_bit (N m) at the bit speeds (u_dot m/s, omega rad/s) and
    their Jacobian: f, t, df/du_dot, df/domega, dt/du_dot, dt/domega."""
    if p[9] == 0.0:
        return random_bit_force_torque(u_dot, omega, p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                                       p[7], p[8])
    f, t, fu, fw, tu, tw = _other(u_dot, omega, p)
    g1, g2 = p[6], p[8] * p[10]     # G11; G22 times the torque multiplier m
    return g1 * f, g2 * t, g1 * fu, g1 * fw, g2 * tu, g2 * tw


@njit(cache=True)
def evaluate(rop, omega, p):
    """:func:`bit_law` at every sample of the arrays rop, omega: (6, n) array of f, t and
    the four derivatives."""
    out = np.empty((6, rop.size))
    for i in range(rop.size):
        r = bit_law(rop[i], omega[i], p)
        for k in range(6):
            out[k, i] = r[k]
    return out


def force_torque(rop, omega, p: BitRock, germ: np.ndarray | None = None):
    """(f_bit N, t_bit N m) of the law ``p.law`` at the speeds rop (m/s) and omega (rad/s)
    (arrays or scalars, broadcast).  Not for ``rgd``, whose forces depend on its history
    (:func:`with_history`, :mod:`.rgd`)."""
    if p.law == "rgd":
        raise ConfigError("bitrock.law = 'rgd': its force and torque depend on the stored "
                          "hole-bottom profile, not on the speeds alone", parameter="bitrock.law")
    r, w = np.broadcast_arrays(np.asarray(rop, float), np.asarray(omega, float))
    out = evaluate(np.ascontiguousarray(r.ravel()), np.ascontiguousarray(w.ravel()),
                   law_parameters(p, germ))
    return out[0].reshape(r.shape), out[1].reshape(r.shape)


def figure_3_9_torques(omega, f_bit: float = -100e3, mu_bit: float = 0.04, alpha1: float = 1.0,
                       alpha2: float = 1.0, bitrock: BitRock | None = None):
    """The two torques of Fig. 3.9 against the bit speed omega (rad/s): t_bit of (3-31) at
    the rate of penetration that (3-31) gives for the weight ``f_bit`` (N), and t_bit of
    (3-33) with mu_bit, alpha1, alpha2 (Fig. 3.9: -100 kN, 0.04, 1, 1).  Returns
    (t_3_31, t_3_33), N m (negative: the rock resists the rotation)."""
    from drillstring.interactions.bit.thesis import bit_torque, rate_of_penetration
    p = BitRock() if bitrock is None else bitrock
    w = np.asarray(omega, dtype=float)
    t31 = bit_torque(rate_of_penetration(f_bit, w, p), w, p)
    g = np.vectorize(lambda x: friction_3_33.speed_function(x, alpha1, alpha2)[0],
                     otypes=[float])(w)
    return t31, mu_bit * f_bit * g
