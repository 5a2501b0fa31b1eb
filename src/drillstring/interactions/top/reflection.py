"""Reflection coefficient of the top of the string for torsional waves.

A torsional wave travelling up a uniform string of impedance zeta meets the top drive, whose
impedance (torque per speed, Laplace variable s) with a PI speed loop is

    C(s) = K_p + K_i / s + I_td s                                                     (1)

and is reflected with the amplitude ratio (Kyllingstad and Nessjoen, SPE 118753, 2009)

    R(f) = |(C(i 2 pi f) - zeta) / (C(i 2 pi f) + zeta)|                              (2)

R = 1: a stiff top (the imposed speed of the thesis); R = 0: the top absorbs the wave.  The
Z-Torque loop adds torque feedback: with e = -omega_td - Z H(s) tau_top the motor's torque
is -P(s)(omega_td + Z H tau_top), P(s) = K_p + K_i / s, and the top obeys
I s omega_td = -P omega_td - P Z H tau_top - tau_top; the top's impedance seen by the string,
tau_top / (-omega_td), is then C(s) = (P + I s) / (1 + P Z H), H = HP(LP) of the filters.
"""

from __future__ import annotations

import numpy as np

from drillstring.interactions.top.tuning import Gains

__all__ = ["reflection_coefficient", "top_impedance"]


def top_impedance(gains: Gains, frequency_hz: np.ndarray) -> np.ndarray:
    """C(i 2 pi f) of the top drive with its controller (1), N m s (complex); the Z-Torque
    loop divides it by 1 + P Z H (module docstring)."""
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    p = gains.proportional + gains.integral / s
    c = p + gains.inertia * s
    if gains.torque_feedback > 0.0:
        h = (s * gains.highpass_time / (1.0 + s * gains.highpass_time)
             / (1.0 + s * gains.lowpass_time))
        c = c / (1.0 + p * gains.torque_feedback * h)
    return c


def reflection_coefficient(gains: Gains, frequency_hz: np.ndarray) -> np.ndarray:
    """|R(f)| of (2) for a string of impedance ``gains.impedance``, -."""
    c = top_impedance(gains, frequency_hz)
    return np.abs((c - gains.impedance) / (c + gains.impedance))
