"""Gains of the top-drive speed controllers from the string's torsional impedance.

The torsional impedance of the top section (a uniform shaft, wave speed c = sqrt(G / rho))

    zeta = J sqrt(G rho),  N m s                                                     (1)

is the torque per unit speed of a torsional wave travelling down it.  A top drive whose
impedance C(i 2 pi f) equals zeta at a frequency absorbs the waves coming up at it
(:mod:`.reflection`).  Controllers (docs/top-drive.md; defaults of ``[top_drive]``):

* ``stiff-pi``: K_p = 100 zeta, K_i = 5 I_td s^-2 -- a conventional stiff speed loop, the top
  reflects nearly all of a wave (R ~ 1): the Dirichlet condition of the thesis;
* ``soft-torque``: K_p = zeta (times ``soft_proportional_factor``), K_i = (2 pi f_c)^2 I_td,
  so that the inertia and the integral cancel at f_c (I_td s + K_i / s = 0 at s = i 2 pi f_c)
  and C(i 2 pi f_c) = K_p = zeta: no reflection at the stick-slip frequency (SoftTorque /
  SoftSpeed, Kyllingstad and Nessjoen, SPE 118753, 2009; Dwars, SPE 173037, 2015);
* ``z-torque``: the stiff loop with the speed set point lowered by Z HP(LP(tau_top)),
  Z = 1/zeta (Aarsnes, di Meglio and Shor, IFAC-PapersOnLine 51(8), 2018): the top moves
  with the upcoming wave's torque as a matched line end would.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from drillstring.config import TopDrive

__all__ = ["Gains", "controller_gains", "torsional_impedance"]


class Gains(NamedTuple):
    """A controller's constants, SI units."""

    controller: str
    inertia: float              # I_td, kg m^2
    max_torque: float           # tau_max, N m
    min_torque: float           # tau_min, N m (0; negative: a drive that brakes)
    proportional: float         # K_p, N m s/rad
    integral: float             # K_i, N m/rad
    torque_feedback: float      # Z, rad/(N m s); 0 without torque feedback
    highpass_time: float        # t_hp, s
    lowpass_time: float         # t_lp, s
    impedance: float            # zeta of the top section, N m s
    tuning_frequency_hz: float  # f_c of SoftTorque (the first torsional frequency), Hz


def torsional_impedance(polar_inertia: float, shear_modulus: float, density: float) -> float:
    """zeta = J sqrt(G rho) of a uniform section (1), N m s.

    Parameters
    ----------
    polar_inertia : J, m^4; shear_modulus : G, Pa; density : rho, kg/m^3
    """
    return polar_inertia * math.sqrt(shear_modulus * density)


def controller_gains(top: TopDrive, impedance: float, first_torsional_hz: float) -> Gains:
    """The gains of ``top.controller`` (``imposed``: none needed, zeros) with the tuning rules
    of the module docstring; a non-zero gain of the configuration replaces the rule."""
    name, inertia = top.controller, top.inertia
    f_c = top.tuning_frequency_hz or first_torsional_hz
    if name == "soft-torque":
        kp = top.soft_proportional_factor * impedance
        ki = (2.0 * math.pi * f_c) ** 2 * inertia
    elif name in ("stiff-pi", "z-torque"):
        kp, ki = 100.0 * impedance, 5.0 * inertia
    else:
        kp = ki = 0.0
    z = (top.torque_feedback_gain or 1.0 / impedance) if name == "z-torque" else 0.0
    return Gains(controller=name, inertia=inertia, max_torque=top.max_torque,
                 min_torque=top.min_torque,
                 proportional=top.proportional_gain or kp, integral=top.integral_gain or ki,
                 torque_feedback=z, highpass_time=top.highpass_time_constant,
                 lowpass_time=top.lowpass_time_constant, impedance=impedance,
                 tuning_frequency_hz=f_c)
