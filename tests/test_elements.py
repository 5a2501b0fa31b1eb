"""Element-level physics of the 12-DOF Timoshenko beam (Section 3.1, Appendix A).

The reference for [K] (3-24) and [K_g] (3-25) is an independent numerical strain energy written
here from (3-22)/(3-23): Green-Lagrange strains of the displacement field with a finite torsion
theta_x and small rotations theta_y, theta_z about the fixed axes (shared/NOTES.md), integrated by
quadrature over the annular section and along the element.  Its Hessian is taken numerically
(complex step inside a central difference), so no formula of the package is reused except the
Appendix A shape functions, which are themselves tested against finite differences and exact
static solutions below.

DOF order per node: (u, v, theta_z, w, theta_y, theta_x).
"""

import numpy as np
import pytest

from drillstring.config import Material
from drillstring.fem import timoshenko as tim
from drillstring.fem.geometry import Mesh

MAT = Material()
E, G, RHO, KS = MAT.young_modulus, MAT.shear_modulus, MAT.density, MAT.shear_factor
U, V, TZ, W, TY, TX = range(6)


def one_element(le=1.0, do=0.2, di=0.1) -> Mesh:
    return Mesh(x=np.array([0.0, le]), length=np.array([le]), section=np.array([0]),
                outer_diameter=np.array([do]), inner_diameter=np.array([di]),
                young_modulus=E, shear_modulus=G, density=RHO, shear_factor=KS)


def props(mesh: Mesh):
    return (mesh.length[0], mesh.area[0], mesh.inertia[0], mesh.polar_inertia[0])


def rigid_motions(le: float) -> dict[str, np.ndarray]:
    """The six rigid-body motions of a free element with node 1 at x = 0, node 2 at x = le."""
    r = {k: np.zeros(12) for k in ("tx", "ty", "tz", "rx", "ry", "rz")}
    for n in (0, 1):
        o = 6 * n
        r["tx"][o + U] = r["ty"][o + V] = r["tz"][o + W] = r["rx"][o + TX] = 1.0
        r["rz"][o + TZ] = 1.0          # v = theta_z x
        r["rz"][o + V] = n * le
        r["ry"][o + TY] = 1.0          # w = -theta_y x
        r["ry"][o + W] = -n * le
    return r


def rotation_about_x(alpha: float) -> np.ndarray:
    """DOF transformation of a rigid rotation by alpha about x: (v, w) and (theta_y, theta_z)
    turn as fixed-frame vectors."""
    c, s = np.cos(alpha), np.sin(alpha)
    t = np.eye(12)
    for n in (0, 1):
        o = 6 * n
        t[o + V, [o + V, o + W]] = c, -s
        t[o + W, [o + V, o + W]] = s, c
        t[o + TY, [o + TY, o + TZ]] = c, -s
        t[o + TZ, [o + TY, o + TZ]] = s, c
    return t


# --- independent strain energy (3-22), (3-23) -------------------------------------------------
def strain_energy(q, mesh: Mesh, literal: bool = False, n_xi=5, n_r=4, n_psi=16) -> np.ndarray:
    """U(q) of one element for a batch of DOF vectors q (B, 12), real or complex.

    Consistent field (default): (Y, Z) = R_x(theta_x)(y, z); u_x = u + theta_y Z - theta_z Y,
    u_y = v + Y - y, u_z = w + Z - z.  ``literal``: Eq. (3-19) as printed,
    u_x = u - y theta_z + z theta_y (the negative control).
    """
    q = np.atleast_2d(q)
    le = mesh.length[0]
    xg, wg = np.polynomial.legendre.leggauss(n_xi)
    xi, wxi = 0.5 * (xg + 1.0), 0.5 * wg
    N, dN = tim.shape_functions(xi, mesh.length, mesh.shear_parameter)

    def field(name):
        return (q @ getattr(N, name)[0].T)[..., None], (q @ getattr(dN, name)[0].T / le)[..., None]

    # u, v, w enter only through their derivatives (translation invariance)
    _, du = field("u")
    _, dv = field("v")
    _, dw = field("w")
    tx, dtx = field("theta_x")
    ty, dty = field("theta_y")
    tz, dtz = field("theta_z")
    # annulus: Gauss in r (with the Jacobian r), uniform in the angle
    ro, ri = mesh.outer_diameter[0] / 2, mesh.inner_diameter[0] / 2
    rg, rw = np.polynomial.legendre.leggauss(n_r)
    r = ri + (ro - ri) * 0.5 * (rg + 1.0)
    psi = 2 * np.pi * np.arange(n_psi) / n_psi
    y = (r[:, None] * np.cos(psi)[None, :]).ravel()[None, None, :]
    z = (r[:, None] * np.sin(psi)[None, :]).ravel()[None, None, :]
    wa = ((ro - ri) * 0.5 * rw * r)[:, None] * np.full(n_psi, 2 * np.pi / n_psi)[None, :]
    wa = wa.ravel()

    c, s = np.cos(tx), np.sin(tx)
    Y, Z = c * y - s * z, s * y + c * z
    dY, dZ = -Z * dtx, Y * dtx                     # x-derivatives of Y, Z
    if literal:
        ux_x = du - y * dtz + z * dty
        ux_y, ux_z = -tz + 0 * s, ty + 0 * s
    else:
        ux_x = du + dty * Z + ty * dZ - dtz * Y - tz * dY
        ux_y = ty * s - tz * c                     # dY/dy = c, dZ/dy = s
        ux_z = ty * c + tz * s                     # dY/dz = -s, dZ/dz = c
    uy_x, uz_x = dv + dY, dw + dZ
    uy_y, uz_y = c - 1.0, s
    uy_z, uz_z = -s, c - 1.0
    exx = ux_x + 0.5 * (ux_x**2 + uy_x**2 + uz_x**2)
    exy = 0.5 * (uy_x + ux_y + ux_x * ux_y + uy_x * uy_y + uz_x * uz_y)
    exz = 0.5 * (uz_x + ux_z + ux_x * ux_z + uy_x * uy_z + uz_x * uz_z)
    dens = E * exx**2 + 4.0 * KS * G * (exy**2 + exz**2)
    return 0.5 * np.einsum("bqp,q,p->b", dens, wxi * le, wa)


def numerical_hessian(mesh: Mesh, q0: np.ndarray, rel_step=1e-6) -> np.ndarray:
    """H_ij = d/dq_j (dU/dq_i): complex step (h = 1e-30) for d/dq_i, central difference for
    d/dq_j with a step of rel_step (times l_e for translations)."""
    le, h = mesh.length[0], 1e-30
    delta = np.where(np.isin(np.arange(12) % 6, [TZ, TY, TX]), 1.0, le) * rel_step
    n = 12
    q = np.empty((n, 2, n, 12), dtype=complex)
    for j in range(n):
        for k, sign in enumerate((1.0, -1.0)):
            q[j, k] = q0 + sign * delta[j] * np.eye(n)[j] + 1j * h * np.eye(n)
    g = strain_energy(q.reshape(-1, 12), mesh).imag.reshape(n, 2, n) / h
    return ((g[:, 0, :] - g[:, 1, :]) / (2 * delta[:, None])).T


def scaled_error(a: np.ndarray, b: np.ndarray, ref: np.ndarray) -> float:
    """max |a - b|_ij / sqrt(ref_ii ref_jj): scale-free over translation and rotation DOFs."""
    d = np.sqrt(np.diag(ref))
    return float(np.max(np.abs(a - b) / np.outer(d, d)))


@pytest.fixture(scope="module")
def el():
    mesh = one_element(le=1.0)
    return mesh, tim.mass(mesh)[0], tim.stiffness(mesh)[0]


# --- symmetry, definiteness, null space ---------------------------------------------------------
def test_element_matrices_are_symmetric(el):
    mesh, m, k = el
    kg = tim.geometric_stiffness(mesh, np.array([1e-3]))[0]
    # assembled from a^T b + b^T a sums: symmetric to round-off (1e-14 of the largest entry)
    for a in (m, k, kg):
        assert np.max(np.abs(a - a.T)) <= 1e-14 * np.max(np.abs(a))


def test_mass_matrix_is_positive_definite_and_gives_rigid_body_inertia(el):
    mesh, m, _ = el
    le, A, I, Ip = props(mesh)
    lam = np.linalg.eigvalsh(m)
    assert lam.min() > 1e-6 * lam.max()  # well away from singular (measured ratio 1.3e-3)
    r = rigid_motions(le)
    # Exact: the shape functions reproduce rigid fields and 4 Gauss points integrate degree 6.
    expected = {"tx": RHO * A * le, "ty": RHO * A * le, "tz": RHO * A * le, "rx": RHO * Ip * le,
                "rz": RHO * A * le**3 / 3 + RHO * I * le, "ry": RHO * A * le**3 / 3 + RHO * I * le}
    for name, val in expected.items():
        assert r[name] @ m @ r[name] == pytest.approx(val, rel=1e-12), name  # round-off


def test_rigid_motions_store_no_strain_energy(el):
    mesh, _, k = el
    scale = np.max(np.abs(k))
    for name, r in rigid_motions(mesh.length[0]).items():
        # K r = 0 up to round-off of the ~1e10 N/m entries (relative 1e-12)
        assert np.max(np.abs(k @ r)) <= 1e-12 * scale * np.max(np.abs(r)), name


def test_stiffness_null_space_is_exactly_the_six_rigid_motions(el):
    mesh, _, k = el
    lam = np.linalg.eigvalsh(k)
    # six zero eigenvalues (round-off 1e-12 of the largest) and a clear gap to the 7th
    assert np.all(np.abs(lam[:6]) <= 1e-12 * lam[-1])
    assert lam[6] > 1e-6 * lam[-1]
    rig = np.column_stack(list(rigid_motions(mesh.length[0]).values()))
    assert np.linalg.matrix_rank(rig) == 6  # the six motions are independent: they span it


def test_printed_plus_sign_of_3_24_would_store_energy_in_rigid_rotation(el):
    # Guard of the (3-24) sign correction: flipping the v-theta_z coupling to the printed '+'
    # turns the shear strain of the rotation about z into v' + theta_z = 2 theta, so
    # r^T K r = k_s G A l_e (2 theta)^2; the null-space tests above would catch it.
    mesh, _, k = el
    le, A, _, _ = props(mesh)
    N, dN, w = tim.at_gauss(mesh, 3)
    flip = 2 * tim.outer(dN.v, N.theta_z, w * KS * G * A)[0]
    k_printed = k + flip + flip.T
    r = rigid_motions(le)["rz"]
    # exact quadratic integrand, 3 Gauss points: round-off only
    assert r @ k_printed @ r == pytest.approx(4 * KS * G * A * le, rel=1e-12)


def test_geometric_stiffness_is_psd_in_tension_and_nsd_in_compression(el):
    mesh = el[0]
    for eps in (1e-3, 0.05):
        kg_t = tim.geometric_stiffness(mesh, np.array([eps]))[0]
        kg_c = tim.geometric_stiffness(mesh, np.array([-eps]))[0]
        # pointwise the (v', theta_z) form E A (e + e^2/2) v'^2 - 2 e k_s G A v' theta_z +
        # k_s G A (2e + e^2) theta_z^2 is definite since k_s G < 2 E: round-off bound 1e-12
        tol = 1e-12 * np.max(np.abs(kg_t))
        assert np.linalg.eigvalsh(kg_t).min() >= -tol
        assert np.linalg.eigvalsh(kg_c).max() <= tol


def test_prestressed_stiffness_null_space_is_translations_and_spin(el):
    # K + K_g(e > 0) is PSD; its null space keeps the 3 translations and the spin about x, but a
    # linearised rotation about y or z stretches the prestressed fibres:
    # r^T K_g r = l_e theta^2 (E A (e + e^2/2) + k_s G A e^2)  (exact for the element).
    mesh, _, k = el
    le, A, _, _ = props(mesh)
    eps = 1e-3
    kt = k + tim.geometric_stiffness(mesh, np.array([eps]))[0]
    lam = np.linalg.eigvalsh(kt)
    assert np.all(np.abs(lam[:4]) <= 1e-12 * lam[-1])  # round-off
    assert lam[4] > 1e-7 * lam[-1]
    r = rigid_motions(le)
    for name in ("tx", "ty", "tz", "rx"):
        assert np.max(np.abs(kt @ r[name])) <= 1e-12 * np.max(np.abs(kt)) * le, name
    expected = le * (E * A * (eps + eps**2 / 2) + KS * G * A * eps**2)
    for name in ("ry", "rz"):
        assert r[name] @ kt @ r[name] == pytest.approx(expected, rel=1e-9), name  # round-off


def test_element_matrices_are_invariant_under_rotation_about_the_axis(el):
    # Axisymmetry: any sign slip between the x-y (v, theta_z) and x-z (w, theta_y) planes breaks
    # T^T A T = A; round-off bound 1e-13 of the largest entry.
    mesh, m, k = el
    kg = tim.geometric_stiffness(mesh, np.array([0.01]))[0]
    t = rotation_about_x(0.7)
    for a in (m, k, kg):
        assert np.max(np.abs(t.T @ a @ t - a)) <= 1e-13 * np.max(np.abs(a))


# --- shape functions (Appendix A) ---------------------------------------------------------------
def test_shape_functions_interpolate_the_nodal_dofs():
    mesh = one_element(le=0.7)
    N, _ = tim.shape_functions(np.array([0.0, 1.0]), mesh.length, mesh.shear_parameter)
    for name, d in (("u", U), ("v", V), ("theta_z", TZ), ("w", W), ("theta_y", TY),
                    ("theta_x", TX)):
        row = getattr(N, name)[0]
        # polynomial values at xi = 0, 1: exact up to round-off (1e-15)
        np.testing.assert_allclose(row[0], np.eye(12)[d], atol=1e-15, err_msg=name)
        np.testing.assert_allclose(row[1], np.eye(12)[6 + d], atol=1e-15, err_msg=name)


def test_shape_function_derivatives_match_finite_differences():
    mesh = one_element(le=0.7)
    xi, h = np.linspace(0.05, 0.95, 7), 1e-6
    _, dN = tim.shape_functions(xi, mesh.length, mesh.shear_parameter)
    Np, _ = tim.shape_functions(xi + h, mesh.length, mesh.shear_parameter)
    Nm, _ = tim.shape_functions(xi - h, mesh.length, mesh.shear_parameter)
    for name in tim.FIELDS:
        fd = (getattr(Np, name) - getattr(Nm, name)) / (2 * h)
        # central difference of a cubic: truncation h^2 ~ 1e-12, round-off 1e-16/h ~ 1e-10
        np.testing.assert_allclose(getattr(dN, name), fd, atol=1e-8, err_msg=name)


@pytest.mark.parametrize("le", [0.3, 5.0])  # stocky (phi ~ 1.3, shear dominant) and slender
def test_one_element_cantilever_reproduces_timoshenko_tip_deflection(le):
    # The Appendix A functions are the static solutions of the Timoshenko beam, so one element
    # gives the exact tip values (round-off: relative 1e-9 with cond(K) ~ 1e6).
    mesh = one_element(le=le)
    L, A, I, Ip = props(mesh)
    k = tim.stiffness(mesh)[0][6:, 6:]   # node 1 clamped
    P, Mom, T = 1e4, 3e3, 2e3

    def tip(dof, force):
        f = np.zeros(6)
        f[dof] = force
        return np.linalg.solve(k, f)

    q = tip(V, P)
    assert q[V] == pytest.approx(P * L**3 / (3 * E * I) + P * L / (KS * G * A), rel=1e-9)
    assert q[TZ] == pytest.approx(P * L**2 / (2 * E * I), rel=1e-9)
    q = tip(W, P)
    assert q[W] == pytest.approx(P * L**3 / (3 * E * I) + P * L / (KS * G * A), rel=1e-9)
    assert q[TY] == pytest.approx(-P * L**2 / (2 * E * I), rel=1e-9)
    q = tip(TZ, Mom)   # pure moment: no shear, v = M L^2 / (2 E I)
    assert q[TZ] == pytest.approx(Mom * L / (E * I), rel=1e-9)
    assert q[V] == pytest.approx(Mom * L**2 / (2 * E * I), rel=1e-9)
    assert tip(U, P)[U] == pytest.approx(P * L / (E * A), rel=1e-9)
    assert tip(TX, T)[TX] == pytest.approx(T * L / (KS * G * Ip), rel=1e-9)  # k_s G I_p (3-24)


# --- K and K_g against the independent strain energy --------------------------------------------
def test_strain_energy_hessian_at_rest_equals_element_stiffness(el):
    mesh, _, k = el
    h = numerical_hessian(mesh, np.zeros(12))
    # FD truncation ~ (1e-6)^2, complex step exact: measured 3e-11, bound 1e-8
    assert scaled_error(h, k, k) < 1e-8


@pytest.mark.parametrize("eps", [1e-3, 0.05])
def test_strain_energy_hessian_at_axial_prestrain_equals_k_plus_kg(el, eps):
    mesh, _, k = el
    le = mesh.length[0]
    q0 = np.zeros(12)
    q0[6 + U] = eps * le          # u2 - u1 = eps l_e
    kg = tim.geometric_stiffness(mesh, np.array([eps]))[0]
    h = numerical_hessian(mesh, q0)
    h0 = numerical_hessian(mesh, np.zeros(12))
    assert scaled_error(h, k + kg, k) < 1e-8
    # K_g alone, relative to its own size eps: catches a missing O(eps^2) term at eps = 0.05
    # (those are 2.5 % of K_g) and any O(eps) slip at 1e-3; numerical noise measured 3e-9.
    assert scaled_error(h - h0, kg, k) / eps < 1e-7


def test_finite_rotation_about_axis_of_bent_element_leaves_energy_unchanged():
    mesh = one_element(le=1.0)
    rng = np.random.default_rng(7)
    q = np.zeros(12)
    for n in (0, 1):
        o = 6 * n
        q[o + U] = 1e-3 * rng.standard_normal()
        q[[o + V, o + W]] = 0.02 * rng.standard_normal(2)
        q[[o + TY, o + TZ]] = 0.03 * rng.standard_normal(2)
        q[o + TX] = 0.4 * rng.standard_normal()
    t = rotation_about_x(1.1)
    qr = t @ q
    qr[[TX, 6 + TX]] += 1.1
    u0, u1 = strain_energy(q, mesh)[0], strain_energy(qr, mesh)[0]
    assert u0 > 1e3      # a genuinely strained state (J), not a trivial zero
    # the Green-Lagrange strains are invariant pointwise: round-off only (relative 1e-12)
    assert abs(u1 - u0) <= 1e-12 * u0
    # negative control: the literal (3-19), read with fixed-frame theta_y, theta_z as the FE
    # basis and the kinetic energy do, changes by O(1) under the same rotation
    l0, l1 = strain_energy(q, mesh, literal=True)[0], strain_energy(qr, mesh, literal=True)[0]
    assert abs(l1 - l0) > 1e-2 * l0


# --- loads --------------------------------------------------------------------------------------
def test_gravity_load_sums_to_element_weight_split_equally():
    mesh = one_element(le=3.0, do=0.2286, di=0.0762)
    f = tim.gravity_load(mesh, 9.81)[0]
    weight = RHO * 9.81 * mesh.area[0] * 3.0
    assert f.sum() == pytest.approx(weight, rel=1e-13)            # round-off
    assert f[U] == pytest.approx(weight / 2, rel=1e-13)           # consistent load, linear N_u
    assert np.count_nonzero(f) == 2                               # axial DOFs only
