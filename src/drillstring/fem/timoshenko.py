"""Two-node, 12-DOF Timoshenko beam element (Section 3.1, Appendix A).

DOF order per node: (u, v, theta_z, w, theta_y, theta_x); element vector
u_e = (u1 v1 tz1 w1 ty1 tx1 u2 v2 tz2 w2 ty2 tx2).  With the Appendix A shape functions the
Euler-Bernoulli limit is theta_z = v' and theta_y = -w', so the shear strains are
gamma_xy = v' - theta_z and gamma_xz = w' + theta_y.

Every function is vectorised over the elements of a :class:`~drillstring.fem.geometry.Mesh` and
returns an array of shape (n_elements, 12, 12) (matrices) or (n_elements, 12) (loads).
Derivatives written N' below are d/dxi; d/dx = (1/l_e) d/dxi.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from drillstring.fem.geometry import Mesh

__all__ = [
    "DOF",
    "FIELDS",
    "Shape",
    "at_gauss",
    "column",
    "gauss",
    "geometric_stiffness",
    "gravity_load",
    "mass",
    "outer",
    "shape_functions",
    "stiffness",
]

FIELDS = ("u", "v", "w", "theta_x", "theta_y", "theta_z")
# Position of each DOF in the 6-DOF node vector (u v theta_z w theta_y theta_x).
DOF = {"u": 0, "v": 1, "theta_z": 2, "w": 3, "theta_y": 4, "theta_x": 5}


def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre points and weights on [0, 1]; exact for polynomials of degree 2n - 1."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


class Shape(NamedTuple):
    """Shape functions (Appendix A) at quadrature points, each of shape (n_el, n_q, 12)."""

    u: np.ndarray
    v: np.ndarray
    w: np.ndarray
    theta_x: np.ndarray
    theta_y: np.ndarray
    theta_z: np.ndarray


def shape_functions(xi: np.ndarray, le: np.ndarray, phi: np.ndarray) -> tuple[Shape, Shape]:
    """Values and xi-derivatives of N_u, N_v, N_w, N_theta_x, N_theta_y, N_theta_z (App. A).

    Parameters
    ----------
    xi : local coordinates in [0, 1], shape (n_q,)
    le : element lengths l_e, m, shape (n_el,)
    phi : shear parameter 12 E I / (k_s G A l_e^2), shape (n_el,)
    """
    x = np.asarray(xi, dtype=float)[None, :]
    L = np.asarray(le, dtype=float)[:, None]
    p = np.asarray(phi, dtype=float)[:, None]
    c = 1.0 / (1.0 + p)
    nw = (c * (1 - 3 * x**2 + 2 * x**3 + p * (1 - x)),
          c * L * (-x + 2 * x**2 - x**3 + p / 2 * (x**2 - x)),
          c * (3 * x**2 - 2 * x**3 + p * x),
          c * L * (x**2 - x**3 + p / 2 * (x - x**2)))
    dnw = (c * (-6 * x + 6 * x**2 - p),
           c * L * (-1 + 4 * x - 3 * x**2 + p / 2 * (2 * x - 1)),
           c * (6 * x - 6 * x**2 + p),
           c * L * (2 * x - 3 * x**2 + p / 2 * (1 - 2 * x)))
    nt = (c / L * (6 * x - 6 * x**2),
          c * (1 - 4 * x + 3 * x**2 + p * (1 - x)),
          c / L * (-6 * x + 6 * x**2),
          c * (-2 * x + 3 * x**2 + p * x))
    dnt = (c / L * (6 - 12 * x),
           c * (-4 + 6 * x - p),
           c / L * (-6 + 12 * x),
           c * (-2 + 6 * x + p))
    lin = (1 - x + 0 * L, x + 0 * L)
    dlin = (-1 + 0 * x + 0 * L, 1 + 0 * x + 0 * L)
    return _place(lin, nw, nt), _place(dlin, dnw, dnt)


def _place(lin, nw, nt) -> Shape:
    shape = np.broadcast(*lin, *nw).shape
    rows = {f: np.zeros((*shape, 12)) for f in FIELDS}
    for node in (0, 1):
        o = 6 * node
        rows["u"][..., o + 0] = lin[node]
        rows["theta_x"][..., o + 5] = lin[node]
        # N_v = [0 Nw1 -Nw2 0 0 0 | 0 Nw3 -Nw4 0 0 0], N_w = [0 0 0 Nw1 Nw2 0 | ...]
        rows["v"][..., o + 1] = nw[2 * node]
        rows["v"][..., o + 2] = -nw[2 * node + 1]
        rows["w"][..., o + 3] = nw[2 * node]
        rows["w"][..., o + 4] = nw[2 * node + 1]
        # N_ty = [0 0 0 Nt1 Nt2 0 | ...], N_tz = [0 -Nt1 Nt2 0 0 0 | ...]
        rows["theta_y"][..., o + 3] = nt[2 * node]
        rows["theta_y"][..., o + 4] = nt[2 * node + 1]
        rows["theta_z"][..., o + 1] = -nt[2 * node]
        rows["theta_z"][..., o + 2] = nt[2 * node + 1]
    return Shape(**rows)


def outer(a: np.ndarray, b: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """sum_q weight[e, q] a[e, q, :]^T b[e, q, :]  ->  (n_el, 12, 12)."""
    return np.einsum("eq,eqi,eqj->eij", weight, a, b)


def _sym(a: np.ndarray, b: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """a^T b + b^T a, weighted (the symmetric coupling terms of 3-24, 3-25)."""
    m = outer(a, b, weight)
    return m + m.transpose(0, 2, 1)


def at_gauss(mesh: Mesh, n: int):
    xi, wq = gauss(n)
    N, dN = shape_functions(xi, mesh.length, mesh.shear_parameter)
    return N, dN, np.broadcast_to(wq, (mesh.n_elements, n))


def column(a) -> np.ndarray:
    return np.asarray(a, dtype=float).reshape(-1, 1)


def mass(mesh: Mesh) -> np.ndarray:
    """Element mass matrix [M]^(e), Eq. (3-10), kg (kg m^2 for rotations).

    Integrand of degree 6 (cubic x cubic): 4 Gauss points are exact.
    """
    N, _, w = at_gauss(mesh, 4)
    rho, le = mesh.density, column(mesh.length)
    wl = w * le
    return (outer(N.u, N.u, wl * rho * column(mesh.area))
            + outer(N.v, N.v, wl * rho * column(mesh.area))
            + outer(N.w, N.w, wl * rho * column(mesh.area))
            + outer(N.theta_y, N.theta_y, wl * rho * column(mesh.inertia))
            + outer(N.theta_z, N.theta_z, wl * rho * column(mesh.inertia))
            + outer(N.theta_x, N.theta_x, wl * rho * column(mesh.polar_inertia)))


def stiffness(mesh: Mesh) -> np.ndarray:
    """Element elastic stiffness matrix [K]^(e), Eq. (3-24), N/m.

    The v-theta_z coupling carries a minus sign (printed '+' in 3-24): with the Appendix A
    shape functions the shear strain is v' - theta_z, and only then does a rigid rotation store
    no energy.  Torsion uses k_s G I_p as printed.  Integrand of degree 4: 3 Gauss points.
    """
    N, dN, w = at_gauss(mesh, 3)
    le = column(mesh.length)
    E, G, ks = mesh.young_modulus, mesh.shear_modulus, mesh.shear_factor
    A, I, Ip = column(mesh.area), column(mesh.inertia), column(mesh.polar_inertia)
    kga = ks * G * A
    return (outer(dN.u, dN.u, w * E * A / le)
            + outer(dN.theta_x, dN.theta_x, w * ks * G * Ip / le)
            + outer(dN.theta_y, dN.theta_y, w * E * I / le)
            + outer(dN.theta_z, dN.theta_z, w * E * I / le)
            + outer(dN.v, dN.v, w * kga / le) + outer(dN.w, dN.w, w * kga / le)
            + outer(N.theta_y, N.theta_y, w * kga * le) + outer(N.theta_z, N.theta_z, w * kga * le)
            - _sym(dN.v, N.theta_z, w * kga) + _sym(dN.w, N.theta_y, w * kga))


def geometric_stiffness(mesh: Mesh, axial_strain: np.ndarray) -> np.ndarray:
    """Element geometric stiffness [K_g(u_S)]^(e), Eq. (3-25), N/m.

    Parameters
    ----------
    axial_strain : (u_e)' = (u_2 - u_1) / l_e of the prestressed state u_S, per element, -.
        Positive in tension.

    It is the Hessian of the Green-Lagrange strain energy (3-22) at the purely axial state u_S,
    minus [K]: terms linear and quadratic in the prestrain.  Same sign correction as in
    :func:`stiffness` for the v-theta_z shear coupling.  Integrand of degree 4: 3 Gauss points.
    """
    N, dN, w = at_gauss(mesh, 3)
    le = column(mesh.length)
    e1 = column(axial_strain)
    e2 = e1**2
    E, G, ks = mesh.young_modulus, mesh.shear_modulus, mesh.shear_factor
    A, I = column(mesh.area), column(mesh.inertia)
    ea, ei, kga = E * A / le, E * I / le, ks * G * A
    return (outer(dN.u, dN.u, w * ea * (3 * e1 + 1.5 * e2))
            + outer(dN.v, dN.v, w * ea * (e1 + 0.5 * e2))
            + outer(dN.w, dN.w, w * ea * (e1 + 0.5 * e2))
            + outer(dN.theta_x, dN.theta_x, w * ei * (2 * e1 + e2))
            + outer(dN.theta_y, dN.theta_y, w * ei * (3 * e1 + 1.5 * e2))
            + outer(dN.theta_z, dN.theta_z, w * ei * (3 * e1 + 1.5 * e2))
            + (-_sym(dN.v, N.theta_z, w * kga * e1) + _sym(dN.w, N.theta_y, w * kga * e1))
            + outer(N.theta_y, N.theta_y, w * kga * le * (2 * e1 + e2))
            + outer(N.theta_z, N.theta_z, w * kga * le * (2 * e1 + e2)))


def gravity_load(mesh: Mesh, gravity: float) -> np.ndarray:
    """Element gravity load (f_g)^(e) = int N_u^T rho g A l_e dxi, Eq. (3-5), N.

    Linear integrand: 2 Gauss points are more than enough.
    """
    N, _, w = at_gauss(mesh, 2)
    q = mesh.density * gravity * mesh.area * mesh.length
    return np.einsum("eq,eqi->ei", w * column(q), N.u)
