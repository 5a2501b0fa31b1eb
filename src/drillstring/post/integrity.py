"""Integrity limits of Section 4.7.3: von Mises stress, fatigue damage, stick-slip, mean ROP.

Pure functions on NumPy arrays, SI units: Pa, N, N m, m, s, rad/s. Appendix I gives the stress,
Appendix J the damage (Goodman-Wöhler-Miner), (4-54) its extrapolation to p_r metres drilled,
(4-57) the stick-slip factor and (4-50) the mean rate of penetration.

The stress is in :mod:`drillstring.post.stress`, the damage in :mod:`drillstring.post.fatigue`;
this module holds the stick-slip factor and the mean rate of penetration, and gives every
integrity measure under one name.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from drillstring.post.fatigue import (
    count_oscillations,
    count_revolutions,
    damage_for_penetration,
    fatigue_damage,
    goodman_equivalent_stress,
    miner_damage,
    rainflow_cycles,
    turning_points,
    wohler_cycles_to_failure,
)
from drillstring.post.spectra import time_window
from drillstring.post.stress import (
    von_mises,
    von_mises_stress,
    von_mises_stress_from_displacements,
)

__all__ = [
    "count_oscillations", "count_revolutions", "damage_for_penetration", "fatigue_damage",
    "goodman_equivalent_stress", "mean_rate_of_penetration", "miner_damage", "rainflow_cycles",
    "stick_slip_factor", "turning_points", "von_mises", "von_mises_stress",
    "von_mises_stress_from_displacements", "wohler_cycles_to_failure",
]


# --------------------------------------------------------------- stick-slip and ROP (4-50, 4-57)

def stick_slip_factor(t: ArrayLike, bit_speed: ArrayLike, t0: float, t1: float, *,
                      definition: Literal["field", "thesis"] = "field") -> float:
    """Stick-slip factor of the bit speed over (t0, t1).

    - "thesis": (4-57) as printed, ss = (ω_max − ω_min)/(ω_max + ω_min), extrema of (4-58).
      It cannot exceed 1 unless the bit turns backwards (ω_min < 0).
    - "field" (default): ss = (ω_max − ω_min)/(2 ω_mean), ω_mean the time mean. Section 4.8
      reports points above ss_max = 1.20 (Fig. 4.22); with ω_min >= 0 only this index can
      exceed 1 ("thesis" exceeds 1.20 only if ω_min < −ω_max/11).
    Both equal a/ω_0 for a sinusoidal ω_0 + a sin(·); they differ for asymmetric waveforms.

    Parameters
    ----------
    t : s; bit_speed : ω_bit, rad/s (or any unit: ss is dimensionless).

    Raises
    ------
    ValueError : unknown definition, or a non-positive denominator.
    """
    tw, ww = time_window(t, bit_speed, t0, t1)
    w_max, w_min = float(ww.max()), float(ww.min())
    if definition == "thesis":
        denom = w_max + w_min
    elif definition == "field":
        denom = 2.0 * float(np.trapezoid(ww, tw)) / (tw[-1] - tw[0])
    else:
        raise ValueError(f'unknown definition {definition!r}: use "thesis" or "field"')
    if not denom > 0.0:
        raise ValueError(f"stick-slip factor undefined: denominator {denom} <= 0 (bit speed "
                         f"mostly backwards)")
    return (w_max - w_min) / denom


def mean_rate_of_penetration(t: ArrayLike, bit_axial_speed: ArrayLike, t0: float,
                             t1: float) -> float:
    """Mean rate of penetration R = (1/(t1 − t0)) ∫_{t0}^{t1} u̇_bit dt (Eqs. 4-50, 4-62), m/s.

    Trapezoidal rule on the samples, with the ends interpolated at t0 and t1; on a uniform grid
    this equals the sample mean of (3-53) up to the end samples (O(1/n_t)).
    """
    tw, vw = time_window(t, bit_axial_speed, t0, t1)
    return float(np.trapezoid(vw, tw) / (t1 - t0))
