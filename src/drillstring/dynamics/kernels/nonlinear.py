"""Nonlinear internal forces of the full 3D Timoshenko model (Sections 3.1.2-3.1.3, App. C).

Strain energy (3-22) with the Green-Lagrange strains (3-23) of the *consistent* displacement
field (docs/nonlinear-forces.md): theta_y, theta_z are small rotations about the fixed y, z
axes applied after the finite torsion theta_x, so the energy depends on theta_x only through
theta_x' and a rigid rotation of a bent string stores no energy.  The section integral is exact
(annulus, moments A, I, J = int (y^2 + z^2)^2 dA); along the element the integrand is a
polynomial of degree 8 in xi (v' and theta_z quadratic, theta_z (1 + u_x,x) of degree 4,
squared), so 5 Gauss points integrate the energy, its gradient and its Hessian exactly.

At a Gauss point q of element e the generalized strains are g = B_eq u_e with
g = (u', v', w', theta_x', theta_y, theta_z, theta_y', theta_z'), and
U = sum_eq (w_q l_e) e(g), grad U = sum B^T de/dg, Hess U = sum B^T d2e/dg2 B, where e(g),
de/dg and d2e/dg2 come from ``_nonlinear_generated`` (sympy, ``_derive_nonlinear``).  B is
stored sparsely: row k of B acts on the four local DOFs ``STRAIN_DOFS[k]`` (padded with a
zero column for u' and theta_x').

The ``*_kernel`` functions are ``@njit(cache=True)`` on plain arrays (callable from numba);
the Python functions wrap them.  Global vectors as in :mod:`drillstring.fem.assembly` (6 DOFs per
node, u v theta_z w theta_y theta_x); SI units.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numba import njit

from drillstring.dynamics.kernels import _nonlinear_generated as gen
from drillstring.dynamics.kernels.remainder import remainder_data, remainder_force_kernel
from drillstring.fem.geometry import Mesh
from drillstring.fem.timoshenko import gauss, shape_functions

__all__ = [
    "ROTATION_DOFS", "STRAIN_DOFS", "NonlinearData", "Prestressed", "element_hessians",
    "kinetic_cubic_energy", "kinetic_energy_kernel", "kinetic_force", "kinetic_force_kernel",
    "kinetic_jacobians", "kinetic_jacobians_kernel", "literal_strain_energy", "nonlinear_data",
    "prestressed", "prestressed_kernel", "remainder_force", "remainder_force_kernel",
    "strain_energy", "strain_energy_kernel", "strain_gradient", "strain_gradient_kernel",
    "strain_hessian", "strain_hessians_kernel",
]

# Local DOFs (of the 12) on which each generalized strain depends, rows in the order
# u', v', w', theta_x', theta_y, theta_z, theta_y', theta_z' (u', theta_x' padded).
STRAIN_DOFS = np.array([[0, 6, 0, 6], [1, 2, 7, 8], [3, 4, 9, 10], [5, 11, 5, 11],
                        [3, 4, 9, 10], [1, 2, 7, 8], [3, 4, 9, 10], [1, 2, 7, 8]])


# Local DOFs on which N_theta_x, N_theta_y, N_theta_z are not zero (Appendix A: theta_y
# interpolates w and theta_y, theta_z interpolates v and theta_z; theta_x is linear).
ROTATION_DOFS = np.array([[5, 11, 5, 11], [3, 4, 9, 10], [1, 2, 7, 8]])


class NonlinearData(NamedTuple):
    """Plain arrays of the nonlinear element forces of a mesh (see :func:`nonlinear_data`).

    Attributes
    ----------
    b_dofs : STRAIN_DOFS, (8, 4) int
    b_vals : values of B at the strain Gauss points, (n_el, n_q, 8, 4), 1/m or -
    wl : Gauss weight x l_e, (n_el, n_q), m
    section : (E A, E I, E J, k_s G A, k_s G I, k_s G J) per element, (n_el, 6), SI
    b_full : dense B (n_el, n_q, 8, 12), for the Python helpers
    tx_row : N_theta_x at the strain Gauss points (n_el, n_q, 12) (literal reading only)
    nk : N_theta_x, N_theta_y, N_theta_z at the kinetic Gauss points, (n_el, n_k, 3, 12)
    wlk : Gauss weight x l_e at the kinetic points, (n_el, n_k), m
    rho_ip : rho I_p per element, (n_el,), kg m
    n_nodes : number of nodes (global vectors have 6 n_nodes entries)
    """

    b_dofs: np.ndarray
    b_vals: np.ndarray
    wl: np.ndarray
    section: np.ndarray
    b_full: np.ndarray
    tx_row: np.ndarray
    nk: np.ndarray
    wlk: np.ndarray
    rho_ip: np.ndarray
    n_nodes: int


class Prestressed(NamedTuple):
    """u_S at the element level (:func:`prestressed`): g, strains at the Gauss points
    (n_el, n_q, 8); grad, element gradients of U (n_el, 12), N; hess, element Hessians
    (n_el, 12, 12), N/m, whose assembly is [K] + [K_g(u_S)]."""

    g: np.ndarray
    grad: np.ndarray
    hess: np.ndarray


def section_constants(mesh: Mesh) -> np.ndarray:
    """(E A, E I, E J, k_s G A, k_s G I, k_s G J), J = pi (r_o^6 - r_i^6) / 3, per element."""
    ro, ri = mesh.outer_diameter / 2.0, mesh.inner_diameter / 2.0
    J = np.pi / 3.0 * (ro**6 - ri**6)
    E, kG = mesh.young_modulus, mesh.shear_factor * mesh.shear_modulus
    A, I = mesh.area, mesh.inertia
    return np.column_stack([E * A, E * I, E * J, kG * A, kG * I, kG * J])


def nonlinear_data(mesh: Mesh, n_gauss: int = 5, n_gauss_kinetic: int = 3) -> NonlinearData:
    """Precompute B, weights and section constants of every element.

    ``n_gauss = 5`` is exact for the strain energy (degree 8 in xi, module docstring);
    ``n_gauss_kinetic = 3`` is exact for f_ke (3-11): N_theta_x theta_y theta_z'' has degree
    1 + 2 + 2 = 5.
    """
    le = mesh.length
    xi, wq = gauss(n_gauss)
    N, dN = shape_functions(xi, le, mesh.shear_parameter)
    d = le[:, None, None]
    b = np.stack([dN.u / d, dN.v / d, dN.w / d, dN.theta_x / d, N.theta_y, N.theta_z,
                  dN.theta_y / d, dN.theta_z / d], axis=2)
    vals = np.take_along_axis(b, np.broadcast_to(STRAIN_DOFS, (*b.shape[:2], 8, 4)), 3).copy()
    vals[:, :, [0, 3], 2:] = 0.0                      # padding of u' and theta_x'
    xk, wk = gauss(n_gauss_kinetic)
    Nk, _ = shape_functions(xk, le, mesh.shear_parameter)
    nk = np.stack([Nk.theta_x, Nk.theta_y, Nk.theta_z], axis=2)
    pattern = np.zeros((3, 12), dtype=bool)
    for r in range(3):
        pattern[r, ROTATION_DOFS[r]] = True
    assert not np.any(nk[:, :, ~pattern]), "N_theta outside ROTATION_DOFS"
    return NonlinearData(
        b_dofs=STRAIN_DOFS.copy(), b_vals=np.ascontiguousarray(vals),
        wl=np.ascontiguousarray(wq[None, :] * le[:, None]), section=section_constants(mesh),
        b_full=b, tx_row=np.ascontiguousarray(N.theta_x),
        nk=np.ascontiguousarray(nk), wlk=np.ascontiguousarray(wk[None, :] * le[:, None]),
        rho_ip=mesh.density * mesh.polar_inertia, n_nodes=mesh.n_nodes)


# --- strain energy kernels ------------------------------------------------------------------
@njit(cache=True)
def _strains(u, e, q, b_dofs, b_vals, g):
    base = 6 * e
    for k in range(8):
        s = 0.0
        for m in range(4):
            s += b_vals[e, q, k, m] * u[base + b_dofs[k, m]]
        g[k] = s


@njit(cache=True)
def _scatter(f, e, q, b_dofs, b_vals, scale, out):
    base = 6 * e
    for k in range(8):
        fk = scale * f[k]
        for m in range(4):
            out[base + b_dofs[k, m]] += b_vals[e, q, k, m] * fk


@njit(cache=True)
def strain_energy_kernel(u, b_dofs, b_vals, wl, section):
    """U(u) = sum_eq w_q l_e e(B_eq u_e), Eq. (3-22), J."""
    g = np.empty(8)
    total = 0.0
    for e in range(b_vals.shape[0]):
        for q in range(b_vals.shape[1]):
            _strains(u, e, q, b_dofs, b_vals, g)
            total += wl[e, q] * gen.density(g, section[e])
    return total


@njit(cache=True)
def strain_gradient_kernel(u, b_dofs, b_vals, wl, section, out):
    """out <- grad U(u), N (N m for rotations); out has 6 n_nodes entries."""
    g, f = np.empty(8), np.empty(8)
    out[:] = 0.0
    for e in range(b_vals.shape[0]):
        for q in range(b_vals.shape[1]):
            _strains(u, e, q, b_dofs, b_vals, g)
            gen.density_gradient(g, section[e], f)
            _scatter(f, e, q, b_dofs, b_vals, wl[e, q], out)


@njit(cache=True)
def strain_hessians_kernel(u, b_dofs, b_vals, wl, section, out):
    """out[e] <- element Hessian sum_q w_q l_e B^T (d2e/dg2) B, (n_el, 12, 12), N/m."""
    g, h = np.empty(8), np.empty((8, 8))
    out[:] = 0.0
    for e in range(b_vals.shape[0]):
        for q in range(b_vals.shape[1]):
            _strains(u, e, q, b_dofs, b_vals, g)
            gen.density_hessian(g, section[e], h)
            gen.symmetrize(h)
            for k in range(8):
                for m in range(4):
                    bi = wl[e, q] * b_vals[e, q, k, m]
                    i = b_dofs[k, m]
                    for k2 in range(8):
                        hk = bi * h[k, k2]
                        for m2 in range(4):
                            out[e, i, b_dofs[k2, m2]] += hk * b_vals[e, q, k2, m2]


@njit(cache=True)
def prestressed_kernel(u_s, b_dofs, b_vals, wl, section, g_s, grad_s, hess_s):
    """Strains g_s (n_el, n_q, 8), element gradients grad_s (n_el, 12) and element Hessians
    hess_s (n_el, 12, 12) of U at the prestressed state u_S (outputs overwritten)."""
    n_el, n_q = wl.shape
    for e in range(n_el):
        for q in range(n_q):
            _strains(u_s, e, q, b_dofs, b_vals, g_s[e, q])
    strain_hessians_kernel(u_s, b_dofs, b_vals, wl, section, hess_s)
    f = np.empty(8)
    grad_s[:] = 0.0
    for e in range(n_el):
        ge = np.zeros(12)
        for q in range(n_q):
            gen.density_gradient(g_s[e, q], section[e], f)
            for k in range(8):
                for m in range(4):
                    ge[b_dofs[k, m]] += b_vals[e, q, k, m] * wl[e, q] * f[k]
        grad_s[e] = ge


# --- kinetic (3-9), (3-11) ------------------------------------------------------------------
@njit(cache=True)
def _rotations(a, e, q, nk):
    """theta_x, theta_y, theta_z of the global vector a at kinetic point q of element e (the
    non-zero entries of N_theta only: ROTATION_DOFS)."""
    base = 6 * e
    r = nk[e, q]
    tx = r[0, 5] * a[base + 5] + r[0, 11] * a[base + 11]
    ty = tz = 0.0
    for i in ROTATION_DOFS[1]:
        ty += r[1, i] * a[base + i]
    for i in ROTATION_DOFS[2]:
        tz += r[2, i] * a[base + i]
    return tx, ty, tz


@njit(cache=True)
def kinetic_energy_kernel(u, u_dot, nk, wlk, rho_ip):
    """Cubic kinetic energy T3 = int rho I_p theta_x' theta_y theta_z' dx (dots: d/dt), J."""
    total = 0.0
    for e in range(nk.shape[0]):
        for q in range(nk.shape[1]):
            _, ty, _ = _rotations(u, e, q, nk)
            vx, _, vz = _rotations(u_dot, e, q, nk)
            total += wlk[e, q] * rho_ip[e] * vx * ty * vz
    return total


@njit(cache=True)
def kinetic_force_kernel(u, u_dot, u_ddot, nk, wlk, rho_ip, out):
    """out <- f_ke = d/dt dT3/d(u_dot) - dT3/du, Eq. (3-11), N; enters (3-46) as part of f_NL.

    rho I_p int [N_tx^T (ty tz'' + ty' tz') + N_tz^T (ty tx'' + ty' tx') - N_ty^T tx' tz']
    (primes here: time derivatives).  u holds the total theta_x, u_dot the top spin.
    """
    out[:] = 0.0
    for e in range(nk.shape[0]):
        base = 6 * e
        for q in range(nk.shape[1]):
            _, ty, _ = _rotations(u, e, q, nk)
            vx, vy, vz = _rotations(u_dot, e, q, nk)
            ax, _, az = _rotations(u_ddot, e, q, nk)
            s = wlk[e, q] * rho_ip[e]
            fx, fy, fz = s * (ty * az + vy * vz), -s * vx * vz, s * (ty * ax + vy * vx)
            r = nk[e, q]
            out[base + 5] += r[0, 5] * fx      # the patterns do not overlap: one term per DOF
            out[base + 11] += r[0, 11] * fx
            for i in ROTATION_DOFS[1]:
                out[base + i] += r[1, i] * fy
            for i in ROTATION_DOFS[2]:
                out[base + i] += r[2, i] * fz


@njit(cache=True)
def kinetic_jacobians_kernel(u, u_dot, u_ddot, nk, wlk, rho_ip, d_u, d_v, d_a):
    """Element Jacobians of f_ke: d_u = df/du, d_v = df/du_dot, d_a = df/du_ddot, (n_el,12,12)."""
    for m in (d_u, d_v, d_a):
        m[:] = 0.0
    for e in range(nk.shape[0]):
        for q in range(nk.shape[1]):
            _, ty, _ = _rotations(u, e, q, nk)
            vx, vy, vz = _rotations(u_dot, e, q, nk)
            ax, _, az = _rotations(u_ddot, e, q, nk)
            s = wlk[e, q] * rho_ip[e]
            nx, ny, nz = nk[e, q, 0], nk[e, q, 1], nk[e, q, 2]
            for i in range(12):
                for j in range(12):
                    d_u[e, i, j] += s * (nx[i] * az + nz[i] * ax) * ny[j]
                    d_v[e, i, j] += s * (nx[i] * (ny[j] * vz + vy * nz[j])
                                         + nz[i] * (ny[j] * vx + vy * nx[j])
                                         - ny[i] * (nx[j] * vz + vx * nz[j]))
                    d_a[e, i, j] += s * ty * (nx[i] * nz[j] + nz[i] * nx[j])


# --- Python conveniences over the whole string ------------------------------------------------
def _args(data: NonlinearData):
    return data.b_dofs, data.b_vals, data.wl, data.section


def _f(*arrays):
    return tuple(np.ascontiguousarray(a, dtype=float) for a in arrays)


def strain_energy(data: NonlinearData, u: np.ndarray) -> float:
    """Strain energy U(u) of the whole string (3-22), J; u is the total displacement."""
    return float(strain_energy_kernel(*_f(u), *_args(data)))


def strain_gradient(data: NonlinearData, u: np.ndarray) -> np.ndarray:
    """grad U(u), global vector of internal forces, N (N m)."""
    out = np.zeros(6 * data.n_nodes)
    strain_gradient_kernel(*_f(u), *_args(data), out)
    return out


def element_hessians(data: NonlinearData, u: np.ndarray) -> np.ndarray:
    """Element Hessians of U at u, (n_el, 12, 12), N/m."""
    out = np.zeros((data.b_vals.shape[0], 12, 12))
    strain_hessians_kernel(*_f(u), *_args(data), out)
    return out


def assemble(element_matrices: np.ndarray, n_nodes: int) -> sp.csr_matrix:
    """Sum (n_el, 12, 12) element matrices into a global CSR matrix (6 DOFs per node)."""
    idx = 6 * np.arange(element_matrices.shape[0])[:, None] + np.arange(12)[None, :]
    rows, cols = np.repeat(idx, 12, axis=1).ravel(), np.tile(idx, (1, 12)).ravel()
    n = 6 * n_nodes
    return sp.coo_matrix((element_matrices.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def strain_hessian(data: NonlinearData, u: np.ndarray) -> sp.csr_matrix:
    """Global tangent stiffness Hess U(u), sparse, N/m."""
    return assemble(element_hessians(data, u), data.n_nodes)


def prestressed(data: NonlinearData, u_s: np.ndarray) -> Prestressed:
    """Strains, element gradients and Hessians at u_S (``DrillString.prestress().displacement``,
    a full global vector whose only non-zero entries are axial)."""
    n_el, n_q = data.wl.shape
    st = Prestressed(np.zeros((n_el, n_q, 8)), np.zeros((n_el, 12)), np.zeros((n_el, 12, 12)))
    prestressed_kernel(*_f(u_s), *_args(data), *st)
    return st


def remainder_force(data: NonlinearData, state: Prestressed, u: np.ndarray) -> np.ndarray:
    """f_se(u) = grad U(u_S + u) - grad U(u_S) - (K + K_g(u_S)) u, N; u about u_S."""
    out = np.zeros(6 * data.n_nodes)
    rd = remainder_data(data.b_dofs, data.b_vals, data.wl, data.section, *state)
    remainder_force_kernel(*_f(u), rd, out)
    return out


def kinetic_cubic_energy(data: NonlinearData, u: np.ndarray, u_dot: np.ndarray) -> float:
    """T3 = int rho I_p theta_x_dot theta_y theta_z_dot dx, the cubic part of (3-9), J."""
    return float(kinetic_energy_kernel(*_f(u, u_dot), data.nk, data.wlk, data.rho_ip))


def kinetic_force(data: NonlinearData, u, u_dot, u_ddot) -> np.ndarray:
    """f_ke of (3-11), global vector, N (N m)."""
    out = np.zeros(6 * data.n_nodes)
    kinetic_force_kernel(*_f(u, u_dot, u_ddot), data.nk, data.wlk, data.rho_ip, out)
    return out


def kinetic_jacobians(data: NonlinearData, u, u_dot, u_ddot):
    """Global sparse (df_ke/du, df_ke/du_dot, df_ke/du_ddot), N/m, N s/m, kg."""
    mats = [np.zeros((data.nk.shape[0], 12, 12)) for _ in range(3)]
    kinetic_jacobians_kernel(*_f(u, u_dot, u_ddot), data.nk, data.wlk, data.rho_ip, *mats)
    return tuple(assemble(m, data.n_nodes) for m in mats)


def literal_strain_energy(data: NonlinearData, u: np.ndarray) -> float:
    """Strain energy with the literal field (3-19) -- the negative control, J.

    theta_x enters through cos/sin with theta_y, theta_z read as body-frame rotations; a rigid
    rotation of a bent string then changes the energy (docs/nonlinear-forces.md).
    """
    n_el = data.wl.shape[0]
    ue = np.asarray(u, float)[6 * np.arange(n_el)[:, None] + np.arange(12)[None, :]]
    g = np.einsum("eqki,ei->keq", data.b_full, ue)
    tx = np.einsum("eqi,ei->eq", data.tx_row, ue)
    lit = np.stack([g[0], g[1], g[2], tx, *g[3:]])
    c = data.section.T[:, :, None]
    return float(np.sum(data.wl * gen.literal_density(lit, c)))
