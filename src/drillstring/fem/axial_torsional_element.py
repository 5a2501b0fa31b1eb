"""Two-node, 4-DOF axial-torsional element of the simplified model (Section 4.7.1).

Element vector u_e = (u1, theta_x1, u2, theta_x2) (4-37), linear shape functions (4-36).
Every function is vectorised over the elements of a :class:`~drillstring.fem.geometry.Mesh` and
returns (n_elements, 4, 4) matrices or (n_elements, 4) loads.
"""

from __future__ import annotations

import numpy as np

from drillstring.fem.geometry import Mesh
from drillstring.fem.timoshenko import column, gauss

__all__ = [
    "geometric_stiffness",
    "gravity_load",
    "mass",
    "section_fourth_moments",
    "shape_functions",
    "stiffness",
]


def shape_functions(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """N_u, N_theta_x (4-36) and their xi-derivatives at ``xi``, each (n_q, 4)."""
    x = np.asarray(xi, dtype=float)
    z = np.zeros_like(x)
    nu = np.stack([1 - x, z, x, z], axis=-1)
    nt = np.stack([z, 1 - x, z, x], axis=-1)
    dnu = np.stack([-1 + z, z, 1 + z, z], axis=-1)
    dnt = np.stack([z, -1 + z, z, 1 + z], axis=-1)
    return nu, nt, dnu, dnt


def _outer(a: np.ndarray, b: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """sum_q weight[e, q] a[q]^T b[q] -> (n_el, 4, 4)."""
    return np.einsum("eq,qi,qj->eij", weight, a, b)


def section_fourth_moments(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """I22 = int y^2 z^2 dA and Ip4 = int (y^4 + z^4) dA of the annulus (4-43), m^6:
    pi (R^6 - r^6) / 24 and pi (R^6 - r^6) / 4."""
    r6 = (mesh.outer_diameter / 2) ** 6 - (mesh.inner_diameter / 2) ** 6
    return np.pi * r6 / 24.0, np.pi * r6 / 4.0


def mass(mesh: Mesh) -> np.ndarray:
    """[M]^(e) = int [rho A N_u^T N_u + rho I_p N_tx^T N_tx] l_e dxi, Eq. (4-38), kg, kg m^2.
    Quadratic integrand: 2 Gauss points."""
    xi, wq = gauss(2)
    nu, nt, _, _ = shape_functions(xi)
    w = wq[None, :] * column(mesh.length)
    rho = mesh.density
    return (_outer(nu, nu, w * rho * column(mesh.area))
            + _outer(nt, nt, w * rho * column(mesh.polar_inertia)))


def stiffness(mesh: Mesh) -> np.ndarray:
    """[K]^(e) = int [E A/l_e N_u'^T N_u' + G I_p/l_e N_tx'^T N_tx'] dxi, Eq. (4-42), as printed
    (G I_p, without the shear factor k_s of 3-24)."""
    xi, wq = gauss(1)
    _, _, dnu, dnt = shape_functions(xi)
    w = wq[None, :] / column(mesh.length)
    return (_outer(dnu, dnu, w * mesh.young_modulus * column(mesh.area))
            + _outer(dnt, dnt, w * mesh.shear_modulus * column(mesh.polar_inertia)))


def geometric_stiffness(mesh: Mesh, axial_strain: np.ndarray,
                        twist_rate: np.ndarray | None = None) -> np.ndarray:
    """[K_g]^(e), Eq. (4-43), N/m, at the state of axial strain u' and twist rate theta_x'
    (per element; the prestressed state u_S of (4-44) has theta_x' = 0)."""
    xi, wq = gauss(1)
    _, _, dnu, dnt = shape_functions(xi)
    u1 = column(axial_strain)
    t1 = column(np.zeros_like(axial_strain) if twist_rate is None else twist_rate)
    E = mesh.young_modulus
    A, Ip = column(mesh.area), column(mesh.polar_inertia)
    i22, ip4 = (column(m) for m in section_fourth_moments(mesh))
    w = wq[None, :] / column(mesh.length)
    uu = 3 * E * A * u1 + 1.5 * E * A * u1**2 + 0.5 * E * Ip * t1**2
    ut = E * Ip * t1 + E * Ip * t1 * u1
    tt = E * Ip * u1 + 0.5 * E * Ip * u1**2 + 1.5 * E * ip4 * t1**2 + 3 * E * i22 * t1**2
    return (_outer(dnu, dnu, w * uu) + _outer(dnu, dnt, w * ut) + _outer(dnt, dnu, w * ut)
            + _outer(dnt, dnt, w * tt))


def gravity_load(mesh: Mesh, gravity: float) -> np.ndarray:
    """(f_g)^(e) = int N_u^T rho g A l_e dxi (3-5 applied to 4-35), N."""
    xi, wq = gauss(1)
    nu, _, _, _ = shape_functions(xi)
    q = mesh.density * gravity * mesh.area * mesh.length
    return np.einsum("eq,qi->ei", wq[None, :] * column(q), nu)
