"""Von Mises stress at a point of a cross-section (Appendix I), from the section forces or
the element displacements.  Pure functions on NumPy arrays, SI units: Pa, N, N m, m."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["von_mises", "von_mises_stress", "von_mises_stress_from_displacements"]

STRESS_CONCENTRATION = 5.0  # k_f (Appendix I)


def _positive(**values: float) -> None:
    for name, value in values.items():
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {value}")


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
