"""Fatigue damage (Appendix J): Goodman's equivalent stress, Wöhler's curve, Miner's sum, the
cycle counts (rainflow, revolutions, oscillations) and the extrapolation of the damage to
p_r metres drilled (4-54).  Pure functions on NumPy arrays, SI units: Pa, m, s, rad/s."""

from __future__ import annotations

from typing import Literal

import numpy as np
import rainflow
from numpy.typing import ArrayLike, NDArray

from drillstring.post.spectra import time_window
from drillstring.post.stress import _positive

__all__ = [
    "count_oscillations", "count_revolutions", "damage_for_penetration", "fatigue_damage",
    "goodman_equivalent_stress", "miner_damage", "rainflow_cycles", "turning_points",
    "wohler_cycles_to_failure",
]

ULTIMATE_STRESS = 650e6    # σ_max in Goodman's relation (J-1), Pa (Section 4.8)
WOHLER_C = 4.16e11         # c in N σ^b = c, σ in MPa (J-3)
WOHLER_B = 3.0             # b in (J-3)

Cycles = Literal["rainflow", "oscillations", "revolutions"]


def goodman_equivalent_stress(amplitude: ArrayLike, mean: ArrayLike,
                              ultimate_stress: float = ULTIMATE_STRESS) -> NDArray[np.float64]:
    """Equivalent fully reversed stress by Goodman's relation (Eq. J-1).

    σ_eq = σ_a / (1 − σ_m / σ_max), σ_max the ultimate stress (Section 4.8: 650 MPa, a
    separate setting from the stress limit of (4-51) although both default to 650 MPa).

    Parameters
    ----------
    amplitude : σ_a >= 0, Pa.
    mean : σ_m, Pa (von Mises stresses are >= 0; (J-1) is applied as printed).
    ultimate_stress : σ_max > 0, Pa.

    Returns
    -------
    σ_eq : Pa; +inf where σ_m >= σ_max with σ_a > 0 (static failure), 0 where σ_a = 0.
    """
    _positive(ultimate_stress=ultimate_stress)
    sa, sm = np.broadcast_arrays(np.asarray(amplitude, float), np.asarray(mean, float))
    if np.any(sa < 0.0):
        raise ValueError("stress amplitudes must be >= 0")
    margin = 1.0 - sm / ultimate_stress
    with np.errstate(divide="ignore", invalid="ignore"):
        eq = np.where(margin > 0.0, sa / np.where(margin > 0.0, margin, 1.0), np.inf)
    return np.where(sa == 0.0, 0.0, eq)


def wohler_cycles_to_failure(stress: ArrayLike, wohler_c: float = WOHLER_C,
                             wohler_b: float = WOHLER_B) -> NDArray[np.float64]:
    """Cycles to crack initiation from Wöhler's curve N σ^b = c, σ in MPa (Eq. J-3).

    Parameters
    ----------
    stress : σ_eq >= 0, Pa (converted to MPa inside, the unit of c).
    wohler_c, wohler_b : c, b > 0 (thesis: 4.16e11, 3).

    Returns N, cycles (+inf at zero stress, 0 at infinite stress).
    """
    _positive(wohler_c=wohler_c, wohler_b=wohler_b)
    s = np.asarray(stress, dtype=float) / 1e6
    if np.any(s < 0.0):
        raise ValueError("stresses must be >= 0")
    with np.errstate(divide="ignore"):
        return wohler_c / s**wohler_b


def miner_damage(counts: ArrayLike, amplitudes: ArrayLike, means: ArrayLike, *,
                 ultimate_stress: float = ULTIMATE_STRESS, wohler_c: float = WOHLER_C,
                 wohler_b: float = WOHLER_B) -> float:
    """Miner's cumulated damage of cycle blocks through Goodman and Wöhler (Eqs. J-1, J-3, J-4).

    d̃ = Σ_i n_i / N_i = Σ_i n_i σ_eq,i^b / c, σ_eq,i = goodman(σ_a,i, σ_m,i), σ in MPa.

    Parameters
    ----------
    counts : n_i >= 0, cycles per block (0.5 for a rainflow half cycle).
    amplitudes, means : σ_a,i, σ_m,i, Pa.
    ultimate_stress, wohler_c, wohler_b : see `goodman_equivalent_stress`,
        `wohler_cycles_to_failure`.

    Returns d̃ (-).
    """
    n = np.asarray(counts, dtype=float)
    if np.any(n < 0.0):
        raise ValueError("cycle counts must be >= 0")
    s_eq = goodman_equivalent_stress(amplitudes, means, ultimate_stress)
    n_fail = wohler_cycles_to_failure(s_eq, wohler_c, wohler_b)
    with np.errstate(divide="ignore", invalid="ignore"):  # n / 0 = inf: static failure
        return float(np.sum(np.where(n > 0.0, n / n_fail, 0.0)))


def turning_points(signal: ArrayLike) -> NDArray[np.float64]:
    """Peaks and valleys of a sequence, with its first and last points (ASTM E1049-85, 3.2).

    Plateaus count once; intermediate points of monotone runs are dropped.
    """
    x = np.asarray(signal, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("empty signal")
    x = x[np.concatenate([[True], np.diff(x) != 0.0])]
    if x.size < 3:
        return x
    d = np.diff(x)
    keep = np.concatenate([[True], d[1:] * d[:-1] < 0.0, [True]])
    return x[keep]


def rainflow_cycles(signal: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                NDArray[np.float64]]:
    """Rainflow counting of ASTM E1049-85, Section 5.4.4 (three-point rule, half cycles).

    On the turning points: with X the most recent range and Y the previous one, while X >= Y,
    count Y as one cycle and drop its two points, or as a half cycle dropping its first point
    if Y contains the starting point; the ranges left at the end are half cycles. The counting
    is the `rainflow` package's (``rainflow.extract_cycles``), run on the `turning_points`
    (the same cycles as on the whole signal, a few times faster on densely sampled records).

    Returns
    -------
    (ranges, means, counts) : per counted range, its range |Δσ|, mean, and count (0.5 or
        1.0), in the order counted.
    """
    cycles = list(rainflow.extract_cycles(turning_points(signal).tolist()))
    if not cycles:
        return np.empty(0), np.empty(0), np.empty(0)
    ranges, means, counts, _, _ = np.asarray(cycles, dtype=float).T
    return ranges, means, counts


def count_revolutions(t: ArrayLike, rotation_speed: ArrayLike | float, t0: float,
                      t1: float) -> float:
    """Number of revolutions in (t0, t1): (1/2π) ∫ |ω| dt (trapezoidal rule).

    rotation_speed : ω, rad/s; a scalar (e.g. the imposed top speed Ω) or samples on t.
    """
    t, w = np.asarray(t, dtype=float), np.asarray(rotation_speed, dtype=float)
    w = np.full(t.shape, float(w)) if w.ndim == 0 else w
    tw, ww = time_window(t, np.abs(w), t0, t1)
    return float(np.trapezoid(ww, tw) / (2.0 * np.pi))


def count_oscillations(t: ArrayLike, signal: ArrayLike, t0: float, t1: float, *,
                       hysteresis: float = 0.05) -> float:
    """Number of oscillation cycles in (t0, t1) from up-crossings of the mean-removed signal.

    The signal minus its time mean crosses upwards when it goes from below −h to above +h,
    h = hysteresis · (max − min)/2 (a Schmitt trigger that ignores ripples smaller than 2h).
    With m >= 2 up-crossings at times u_1 < ... < u_m (interpolated at +h), the mean period
    is (u_m − u_1)/(m − 1) and n = (m − 1)(t1 − t0)/(u_m − u_1), not rounded to an integer;
    with fewer, n is half the number of crossings either way.

    Returns n, cycles (0 for a constant signal).
    """
    if not 0.0 <= hysteresis < 1.0:
        raise ValueError(f"hysteresis must lie in [0, 1), got {hysteresis}")
    tw, xw = time_window(t, signal, t0, t1)
    xc = xw - np.trapezoid(xw, tw) / (tw[-1] - tw[0])
    h = hysteresis * 0.5 * np.ptp(xc)
    state = np.where(xc > h, 1, np.where(xc < -h, -1, 0))
    idx = np.flatnonzero(state)
    if idx.size == 0:
        return 0.0
    jumps = np.flatnonzero(np.diff(state[idx]) != 0)
    up = idx[jumps[state[idx[jumps]] < 0] + 1]  # first sample above +h after being below −h
    if up.size < 2:
        return 0.5 * jumps.size
    ta, tb, xa, xb = tw[up - 1], tw[up], xc[up - 1], xc[up]
    crossing = ta + (h - xa) * (tb - ta) / (xb - xa)
    return float((up.size - 1) * (t1 - t0) / (crossing[-1] - crossing[0]))


def fatigue_damage(t: ArrayLike, stress: ArrayLike, t0: float, t1: float, *,
                   cycles: Cycles = "rainflow", rotation_speed: ArrayLike | float | None = None,
                   oscillating_signal: ArrayLike | None = None, hysteresis: float = 0.05,
                   ultimate_stress: float = ULTIMATE_STRESS, wohler_c: float = WOHLER_C,
                   wohler_b: float = WOHLER_B) -> float:
    """Fatigue damage d̃ of a von Mises stress history over the window (t0, t1) (Appendix J).

    Goodman (J-1), Wöhler (J-3) and Miner (J-4). Appendix J does not define the number of
    cycles n; `cycles` selects it:

    - "rainflow" (default): ASTM E1049-85 rainflow counting of the stress history; each
      (half) cycle's amplitude range/2 and mean go through Goodman and Wöhler, summed by Miner.
      It needs nothing but the stress, and reduces to (J-2)-(J-4) with n = number of stress
      cycles for a constant-amplitude history.
    - "revolutions": (J-2) as printed, σ_a = (max σ − min σ)/2 and σ_m = (max σ + min σ)/2
      over the window, with n = number of revolutions of the string (`rotation_speed`, rad/s,
      scalar or samples on t; `count_revolutions`). Meaningful when rotation itself cycles the
      stress (rotating bending); the axial-torsional model has no bending.
    - "oscillations": (J-2) as printed with n = number of oscillation cycles of
      `oscillating_signal` (default: the stress itself, e.g. also the bit speed) from its
      mean up-crossings (`count_oscillations`).

    Parameters
    ----------
    t : times, s, shape (n,); stress : σ(t), Pa, shape (n,).
    t0, t1 : window, s (Section 4.8: (60, 100) s).
    cycles, rotation_speed, oscillating_signal, hysteresis : see above.
    ultimate_stress : σ_max of Goodman, Pa; wohler_c, wohler_b : c, b (σ in MPa).

    Returns
    -------
    d̃ : damage in the window, -; extrapolate it with `damage_for_penetration` (4-54).
    """
    _, sw = time_window(t, stress, t0, t1)
    if np.any(sw < 0.0):
        raise ValueError("a von Mises stress history must be >= 0")
    kw = {"ultimate_stress": ultimate_stress, "wohler_c": wohler_c, "wohler_b": wohler_b}
    if cycles == "rainflow":
        ranges, means, counts = rainflow_cycles(sw)
        return miner_damage(counts, ranges / 2.0, means, **kw)
    if cycles == "revolutions":
        if rotation_speed is None:
            raise ValueError('cycles="revolutions" needs rotation_speed (rad/s)')
        n = count_revolutions(t, rotation_speed, t0, t1)
    elif cycles == "oscillations":
        ref = stress if oscillating_signal is None else oscillating_signal
        n = count_oscillations(t, ref, t0, t1, hysteresis=hysteresis)
    else:
        raise ValueError(f'unknown cycles {cycles!r}: use "rainflow", "revolutions" or '
                         f'"oscillations"')
    smax, smin = float(sw.max()), float(sw.min())
    return miner_damage(n, (smax - smin) / 2.0, (smax + smin) / 2.0, **kw)


def damage_for_penetration(window_damage: float, penetration: float, mean_rop: float,
                           duration: float) -> float:
    """Damage extrapolated to p_r metres drilled (Eq. 4-54): d = d̃ p_r / p_d.

    p_d = R (t1 − t0) is the depth drilled in the window, R the mean ROP of (4-50) (the time
    integral of the bit axial speed over the window).

    Parameters
    ----------
    window_damage : d̃ >= 0 (from `fatigue_damage`).
    penetration : p_r > 0, m (Section 4.8: 2000 m).
    mean_rop : R > 0, m/s (from `mean_rate_of_penetration`).
    duration : t1 − t0 > 0, s.
    """
    _positive(penetration=penetration, duration=duration)
    if not mean_rop > 0.0:
        raise ValueError(f"the bit must advance in the window (mean ROP > 0), got {mean_rop}")
    if not window_damage >= 0.0:
        raise ValueError(f"window_damage must be >= 0, got {window_damage}")
    return float(window_damage * penetration / (mean_rop * duration))
