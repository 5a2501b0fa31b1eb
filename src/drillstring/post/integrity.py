"""Integrity limits of Section 4.7.3: von Mises stress, fatigue damage, stick-slip, mean ROP.

Pure functions on NumPy arrays, SI units: Pa, N, N m, m, s, rad/s. Appendix I gives the stress,
Appendix J the damage (Goodman-Wöhler-Miner), (4-54) its extrapolation to p_r metres drilled,
(4-57) the stick-slip factor and (4-50) the mean rate of penetration.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import rainflow
from numpy.typing import ArrayLike, NDArray

from drillstring.post.spectra import time_window

__all__ = [
    "count_oscillations", "count_revolutions", "damage_for_penetration", "fatigue_damage",
    "goodman_equivalent_stress", "mean_rate_of_penetration", "miner_damage", "rainflow_cycles",
    "stick_slip_factor", "turning_points", "von_mises", "von_mises_stress",
    "von_mises_stress_from_displacements", "wohler_cycles_to_failure",
]

ULTIMATE_STRESS = 650e6    # σ_max in Goodman's relation (J-1), Pa (Section 4.8)
WOHLER_C = 4.16e11         # c in N σ^b = c, σ in MPa (J-3)
WOHLER_B = 3.0             # b in (J-3)
STRESS_CONCENTRATION = 5.0  # k_f (Appendix I)

Cycles = Literal["rainflow", "oscillations", "revolutions"]


def _positive(**values: float) -> None:
    for name, value in values.items():
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {value}")


# ------------------------------------------------------------------------ stress (Appendix I)

def von_mises(sigma_xx: ArrayLike, tau_xy: ArrayLike, tau_xz: ArrayLike,
              stress_concentration: float = STRESS_CONCENTRATION) -> NDArray[np.float64]:
    """Von Mises stress of a beam's stress state, amplified by k_f (Eq. I-4).

    σ = sqrt((k_f σ_xx)² + 3 ((k_f τ_xy)² + (k_f τ_xz)²)), in Pa, with σ_xx, τ_xy, τ_xz in Pa
    (broadcast together) and k_f > 0 the stress concentration factor for fatigue (thesis: 5).
    """
    _positive(stress_concentration=stress_concentration)
    sxx, txy, txz = (np.asarray(a, dtype=float) for a in (sigma_xx, tau_xy, tau_xz))
    return stress_concentration * np.sqrt(sxx**2 + 3.0 * (txy**2 + txz**2))


def von_mises_stress(axial_force: ArrayLike, torque: ArrayLike, y: float, z: float,
                     outer_diameter: float, inner_diameter: float, *,
                     bending_moment_y: ArrayLike = 0.0, bending_moment_z: ArrayLike = 0.0,
                     stress_concentration: float = STRESS_CONCENTRATION) -> NDArray[np.float64]:
    """Von Mises stress at the point (y, z) of a hollow circular section from internal forces.

    Linear beam stresses consistent with the kinematics (I-1), u_x = u − y θz + z θy:
    σ_xx = N/A − y M_z/I + z M_y/I,  τ_xy = −T z/I_p,  τ_xz = T y/I_p,
    then (I-4) with k_f. A = π(D_o² − D_i²)/4, I = π(D_o⁴ − D_i⁴)/64, I_p = 2 I (Eq. 3-8).
    (I-3) with the Green-Lagrange strains of (I-1) reduces to these for small strains (see
    `von_mises_stress_from_displacements` for the full expressions). Transverse shear forces
    are neglected (their stress vanishes at the outer fibre, where σ is largest).

    Parameters
    ----------
    axial_force : N, N (tension > 0), any shape.
    torque : T, N m, about x.
    y, z : point of the section, m, with D_i/2 <= sqrt(y² + z²) <= D_o/2 (Section 4.8:
        y = z = r_0 cos(π/4), r_0 = D_o/2, at x = 1400 m on the drill-pipe side).
    outer_diameter, inner_diameter : D_o > D_i >= 0, m.
    bending_moment_y, bending_moment_z : M_y = E I θy', M_z = E I θz', N m (0 for the
        axial-torsional model of Section 4.7).
    stress_concentration : k_f (Appendix I: 5).

    Returns
    -------
    σ : Pa, shape of the broadcast inputs.

    Notes
    -----
    If a model's torque is T = k_s G I_p θx' (Eq. 3-24 prints k_s G I_p), the shear stress of
    (I-3), G r θx', is T r / (k_s I_p): divide the torque by k_s to reproduce Appendix I.
    """
    _positive(outer_diameter=outer_diameter)
    if not 0.0 <= inner_diameter < outer_diameter:
        raise ValueError(f"need 0 <= inner_diameter < outer_diameter, got {inner_diameter} "
                         f"and {outer_diameter}")
    r, tol = math.hypot(y, z), 1e-9 * outer_diameter
    if not inner_diameter / 2.0 - tol <= r <= outer_diameter / 2.0 + tol:
        raise ValueError(f"point (y, z) at radius {r} m lies outside the section "
                         f"[{inner_diameter / 2.0}, {outer_diameter / 2.0}] m")
    area = np.pi / 4.0 * (outer_diameter**2 - inner_diameter**2)
    inertia = np.pi / 64.0 * (outer_diameter**4 - inner_diameter**4)
    n, t = np.asarray(axial_force, dtype=float), np.asarray(torque, dtype=float)
    sxx = n / area - y * np.asarray(bending_moment_z) / inertia \
        + z * np.asarray(bending_moment_y) / inertia
    return von_mises(sxx, -t * z / (2.0 * inertia), t * y / (2.0 * inertia),
                     stress_concentration)


def von_mises_stress_from_displacements(
        y: float, z: float, du_dx: ArrayLike, dthetax_dx: ArrayLike, young_modulus: float,
        shear_modulus: float, *, theta_x: ArrayLike = 0.0, dv_dx: ArrayLike = 0.0,
        dw_dx: ArrayLike = 0.0, theta_y: ArrayLike = 0.0, theta_z: ArrayLike = 0.0,
        dthetay_dx: ArrayLike = 0.0, dthetaz_dx: ArrayLike = 0.0,
        stress_concentration: float = STRESS_CONCENTRATION) -> NDArray[np.float64]:
    """Von Mises stress from the neutral-line displacements, as in Appendix I (I-1)-(I-4).

    u_x = u − y θz + z θy, u_y = v + y(cos θx − 1) − z sin θx, u_z = w + z(cos θx − 1)
    + y sin θx (I-1); Green-Lagrange ε_xx, ε_xy, ε_xz (I-2) with their quadratic terms;
    σ_xx = E ε_xx, τ_xy = 2 G ε_xy, τ_xz = 2 G ε_xz (I-3); σ by (I-4).
    For the axial-torsional model (θy = θz = v = w = 0) this gives exactly
    σ_xx = E (u' + (u'² + r² θx'²)/2), τ_xy = −G z θx', τ_xz = G y θx', independent of θx.

    Parameters
    ----------
    y, z : point of the section, m.
    du_dx, dthetax_dx : u' (-) and θx' (rad/m) at the section, any shape.
    young_modulus, shear_modulus : E, G, Pa.
    theta_x, dv_dx, dw_dx, theta_y, theta_z, dthetay_dx, dthetaz_dx : the other quantities of
        (I-1) and their x-derivatives (rad, -, rad/m); 0 by default.
    stress_concentration : k_f (Appendix I: 5).

    Returns
    -------
    σ : Pa.
    """
    _positive(young_modulus=young_modulus, shear_modulus=shear_modulus)
    c, s = np.cos(theta_x), np.sin(theta_x)
    a = np.asarray(dthetax_dx, dtype=float)
    ux_x = np.asarray(du_dx) - y * np.asarray(dthetaz_dx) + z * np.asarray(dthetay_dx)
    ux_y, ux_z = -np.asarray(theta_z, dtype=float), np.asarray(theta_y, dtype=float)
    uy_x = np.asarray(dv_dx) - (y * s + z * c) * a
    uz_x = np.asarray(dw_dx) + (y * c - z * s) * a
    uy_y, uy_z, uz_y, uz_z = c - 1.0, -s, s, c - 1.0
    exx = ux_x + 0.5 * (ux_x**2 + uy_x**2 + uz_x**2)
    gxy = uy_x + ux_y + ux_x * ux_y + uy_x * uy_y + uz_x * uz_y  # 2 ε_xy
    gxz = uz_x + ux_z + ux_x * ux_z + uy_x * uy_z + uz_x * uz_z  # 2 ε_xz
    return von_mises(young_modulus * exx, shear_modulus * gxy, shear_modulus * gxz,
                     stress_concentration)


# ------------------------------------------------------------------------ fatigue (Appendix J)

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
