"""Natural frequencies of uniform strings against analytic solutions.

Boundary conditions of the package (Section 3.4): top v, w, theta_y, theta_z, theta_x fixed and u
free; bit v, w fixed.  So the axial problem is free-free, the torsional one fixed-free and the
lateral one clamped (top) - pinned (bit).  Unless stated: gravity 0, f_c = 0, no fluid, no
stabilizer, so the families decouple.

Lateral references are the exact solutions of the beam equations, written here: the roots of
the characteristic determinant of the clamped-pinned Euler-Bernoulli and Timoshenko beams (with
an optional axial tension), found by a sign-change scan and Brent's method.  The Timoshenko
solver is itself checked against the closed-form pinned-pinned frequencies.
"""

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from drillstring import Config, DrillString
from drillstring.config import Material, Operation, Section
from drillstring.fem import timoshenko as tim
from drillstring.fem.assembly import assemble_matrix, dof, family_of_dofs
from drillstring.fem.geometry import Mesh
from drillstring.fem.modes import solve_modes
from drillstring.fem.prestress import solve_prestress

MAT = Material()
E, G, RHO, KS = MAT.young_modulus, MAT.shear_modulus, MAT.density, MAT.shear_factor


def uniform(length, do, di, elements, sections=None) -> Config:
    """A uniform string; ``sections`` = [(length, elements), ...] splits it (same tube) to
    refine part of the mesh."""
    parts = sections or [(length, elements)]
    return Config(sections=[Section(name=f"tube {i}", length=float(ln), outer_diameter=do,
                                    inner_diameter=di, elements=n)
                            for i, (ln, n) in enumerate(parts)],
                  stabilizers=[], gravity=0.0, operation=Operation(static_bit_force=0.0))


def section_props(do, di):
    A = np.pi / 4 * (do**2 - di**2)
    I = np.pi / 64 * (do**4 - di**4)
    return A, I


# --- exact beam solutions -----------------------------------------------------------------------
def timoshenko_det(om, L, EI, kGA, rA, rI, T=0.0, left="clamped", right="pinned"):
    """Characteristic determinant of (k_s G A + T) v'' - k_s G A theta' + rho A om^2 v = 0,
    EI theta'' + k_s G A (v' - theta) + rho I om^2 theta = 0 (below the cut-off frequency).
    Clamped: v = theta = 0; pinned: v = theta' = 0.  Decaying exponentials avoid overflow."""
    a = (kGA + T) * EI
    b = om**2 * ((kGA + T) * rI + rA * EI) - T * kGA
    c = rA * om**2 * (rI * om**2 - kGA)
    disc = np.sqrt(b * b - 4 * a * c)
    s2 = (-b - disc) / (2 * a) if b > 0 else 2 * c / (-b + disc)   # lambda^2 < 0 (no cancel.)
    s1 = c / (a * s2)                                                # lambda^2 > 0
    al, be = np.sqrt(s1), np.sqrt(-s2)
    g = (rA * om**2 - (kGA + T) * be**2) / kGA       # theta' = g v for v = cos, sin(be x)
    h = ((kGA + T) * al**2 + rA * om**2) / kGA       # theta' = h v for v = exp(-+ al x)

    def rows(x, kind):
        cb, sb = np.cos(be * x), np.sin(be * x)
        e1, e2 = np.exp(-al * x), np.exp(-al * (L - x))
        v = [cb, sb, e1, e2]
        th = [g * sb / be, -g * cb / be, -h * e1 / al, h * e2 / al]
        dth = [g * cb, g * sb, h * e1, h * e2]
        return [v, th] if kind == "clamped" else [v, dth]

    m = np.array(rows(0.0, left) + rows(L, right))
    return np.linalg.det(m / np.linalg.norm(m, axis=0))


def euler_det(om, L, EI, rA, T=0.0):
    """Clamped (x = 0) - pinned (x = L) Euler-Bernoulli beam under tension T:
    EI v'''' - T v'' - rho A om^2 v = 0."""
    d = np.sqrt(T * T + 4 * EI * rA * om**2)
    al, be = np.sqrt((T + d) / (2 * EI)), np.sqrt((d - T) / (2 * EI))
    cb, sb = np.cos(be * L), np.sin(be * L)
    e = np.exp(-al * L)
    m = np.array([[1.0, 0.0, 1.0, e],                                 # v(0)
                  [0.0, be, -al, al * e],                             # v'(0)
                  [cb, sb, e, 1.0],                                   # v(L)
                  [-be**2 * cb, -be**2 * sb, al**2 * e, al**2]])      # v''(L)
    return np.linalg.det(m / np.linalg.norm(m, axis=0))


def roots(fun, om_max, n, grid=3000):
    om = np.linspace(om_max * 1e-4, om_max, grid)
    d = np.array([fun(o) for o in om])
    idx = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    return np.array([brentq(fun, om[i], om[i + 1], xtol=1e-13, rtol=1e-14) for i in idx[:n]])


def pinned_pinned_timoshenko(L, EI, kGA, rA, rI, n):
    """Closed form: k = j pi / L, lower root of
    rho A rho I om^4 - om^2 (rho A kGA + k^2 (kGA rho I + rho A EI)) + kGA EI k^4 = 0."""
    k = np.arange(1, n + 1) * np.pi / L
    a, b, c = rA * rI, -(rA * kGA + k**2 * (kGA * rI + rA * EI)), kGA * EI * k**4
    return np.sqrt(2 * c / (-b + np.sqrt(b * b - 4 * a * c)))


def clamped_pinned_beta_l(n):
    """Roots of tan(x) = tanh(x): beta_n L = 3.9266, 7.0686, 10.2102, ..."""
    return np.array([brentq(lambda x: np.tan(x) - np.tanh(x), (j + 0.25) * np.pi - 0.1,
                            (j + 0.25) * np.pi + 0.1) for j in range(1, n + 1)])


def test_reference_solver_reproduces_closed_form_pinned_pinned_timoshenko():
    # validates timoshenko_det (used for clamped-pinned below) on a stocky beam; the roots are
    # found to brentq's 1e-14 and the closed form is exact: bound 1e-10
    A, I = section_props(0.2, 0.1)
    L = 2.0
    ref = pinned_pinned_timoshenko(L, E * I, KS * G * A, RHO * A, RHO * I, 5)
    got = roots(lambda o: timoshenko_det(o, L, E * I, KS * G * A, RHO * A, RHO * I,
                                         left="pinned"), 1.05 * ref[-1], 5)
    np.testing.assert_allclose(got, ref, rtol=1e-10)
    assert clamped_pinned_beta_l(2) == pytest.approx([3.9266, 7.0686], abs=1e-4)  # printed


# --- axial and torsional ------------------------------------------------------------------------
L_BAR, N_BAR = 100.0, 100


@pytest.fixture(scope="module")
def bar_modes():
    return DrillString(uniform(L_BAR, 0.2, 0.1, N_BAR)).modes(fluid_terms=False, prestress=False)


def discrete_linear_element(c, k, h):
    """Exact eigenfrequencies (Hz) of a uniform mesh of 2-node elements with consistent mass
    for the wave number k: om^2 = 6 c^2 / h^2 (1 - cos kh) / (2 + cos kh)."""
    return np.sqrt(6 * c**2 / h**2 * (1 - np.cos(k * h)) / (2 + np.cos(k * h))) / (2 * np.pi)


def test_axial_frequencies_are_free_free_bar(bar_modes):
    n = np.arange(1, 6)
    c = np.sqrt(E / RHO)
    f = bar_modes.frequencies_of("axial")[:5]
    # continuum f_n = n c / (2L): linear elements err by ~(n pi h / L)^2 / 24 = 1.0e-3 at n = 5
    np.testing.assert_allclose(f, n * c / (2 * L_BAR), rtol=5e-3)
    np.testing.assert_allclose(f, n * c / (2 * L_BAR), rtol=1.2e-3)
    # and exactly (round-off) the discrete dispersion of the mesh, modes cos(n pi x / L)
    np.testing.assert_allclose(f, discrete_linear_element(c, n * np.pi / L_BAR, L_BAR / N_BAR),
                               rtol=1e-9)


def test_first_mode_of_free_bit_string_is_rigid_axial_translation(bar_modes):
    assert bar_modes.types[0] == "rigid" and bar_modes.types.count("rigid") == 1
    assert bar_modes.frequency_hz[0] == 0.0
    shape = bar_modes.shapes[:, 0].reshape(-1, 6)
    # u uniform, everything else zero: round-off of the eigensolver, 1e-8 of the amplitude
    np.testing.assert_allclose(shape[:, 0], shape[0, 0], rtol=1e-8)
    assert np.max(np.abs(shape[:, 1:])) <= 1e-8 * abs(shape[0, 0])


def test_torsional_frequencies_are_fixed_free_shaft_with_ks_g(bar_modes):
    n = np.arange(1, 6)
    ct = np.sqrt(KS * G / RHO)          # the thesis uses k_s G I_p in torsion (3-24)
    f = bar_modes.frequencies_of("torsional")[:5]
    fref = (2 * n - 1) * ct / (4 * L_BAR)
    np.testing.assert_allclose(f, fref, rtol=5e-3)
    np.testing.assert_allclose(f, fref, rtol=1e-3)  # discretisation (k h)^2/24: 8.3e-4 at n = 5
    k = (2 * n - 1) * np.pi / (2 * L_BAR)
    np.testing.assert_allclose(f, discrete_linear_element(ct, k, L_BAR / N_BAR), rtol=1e-9)
    # with plain G I_p every frequency would be sqrt(7/6) = 1.080 times higher
    assert np.all(np.abs(f / (fref * np.sqrt(1 / KS)) - 1) > 0.07)


# --- lateral ------------------------------------------------------------------------------------
def lateral(cfg: Config, count=40):
    m = DrillString(cfg).modes(count=count, fluid_terms=False, prestress=False)
    return m.frequencies_of("lateral")


def test_slender_lateral_frequencies_are_clamped_pinned_euler_bernoulli():
    L, n = 100.0, 50
    A, I = section_props(0.2, 0.1)
    f = lateral(uniform(L, 0.2, 0.1, n))[:5]
    f_eb = clamped_pinned_beta_l(5) ** 2 / L**2 * np.sqrt(E * I / (RHO * A)) / (2 * np.pi)
    # L / r = 1800: shear and rotary inertia lower mode 5 by 2e-4 (measured); brief: 0.5 %
    np.testing.assert_allclose(f, f_eb, rtol=5e-3)
    np.testing.assert_allclose(f, f_eb, rtol=3e-4)
    f_t = roots(lambda o: timoshenko_det(o, L, E * I, KS * G * A, RHO * A, RHO * I),
                2 * np.pi * 1.05 * f_eb[-1], 5) / (2 * np.pi)
    # against the exact Timoshenko beam: discretisation only, measured 9e-6 at mode 5
    np.testing.assert_allclose(f, f_t, rtol=5e-5)


def test_stocky_lateral_frequencies_are_clamped_pinned_timoshenko():
    L, n = 2.0, 100                     # L / r = 36: shear lowers mode 4 by 21 %
    A, I = section_props(0.2, 0.1)
    f = lateral(uniform(L, 0.2, 0.1, n))[:4]
    f_t = roots(lambda o: timoshenko_det(o, L, E * I, KS * G * A, RHO * A, RHO * I),
                2 * np.pi * 1.1 * f[-1], 4) / (2 * np.pi)
    # the element's shear strain is constant per element: frequencies converge as h^2,
    # measured 1.9e-4 at mode 4 with 100 elements; 0.5 % as asked, 5e-4 as measured
    np.testing.assert_allclose(f, f_t, rtol=5e-3)
    np.testing.assert_allclose(f, f_t, rtol=5e-4)
    f_eb = clamped_pinned_beta_l(4) ** 2 / L**2 * np.sqrt(E * I / (RHO * A)) / (2 * np.pi)
    assert np.all(f / f_eb < 0.97)      # the Euler-Bernoulli value would be wrong here


def test_pinned_pinned_element_assembly_matches_closed_form_timoshenko():
    # The package's element matrices with our own simply-supported conditions (v = 0 at both
    # ends, x-y plane only): the one closed-form Timoshenko reference.
    L, n = 2.0, 100
    mesh = Mesh.from_config(uniform(L, 0.2, 0.1, n))
    A, I = mesh.area[0], mesh.inertia[0]
    lat = family_of_dofs(mesh.n_nodes)["lateral_y"]
    keep = np.setdiff1d(lat, [dof(0, "v"), dof(mesh.n_nodes - 1, "v")])
    k = assemble_matrix(mesh, tim.stiffness(mesh)).toarray()[np.ix_(keep, keep)]
    m = assemble_matrix(mesh, tim.mass(mesh)).toarray()[np.ix_(keep, keep)]
    om = np.sqrt(sla.eigh(k, m, eigvals_only=True, subset_by_index=(0, 3)))
    ref = pinned_pinned_timoshenko(L, E * I, KS * G * A, RHO * A, RHO * I, 4)
    np.testing.assert_allclose(om, ref, rtol=5e-4)  # h^2 convergence as above


# --- tensioned string ---------------------------------------------------------------------------
def test_tension_dominated_lateral_frequencies_approach_taut_string():
    # gravity 0; a constant tension T = 1 MN applied at the bit (f_c cannot be negative in a
    # Config, so the prestress (3-45) is solved for a load +T on the bit's u DOF).  The top
    # 20 m are refined to resolve the clamp's bending boundary layer sqrt(EI/T) = 1.35 m.
    L, do, di, T = 1000.0, 0.127, 0.095, 1e6
    ds = DrillString(uniform(L, do, di, 0, sections=[(20.0, 40), (980.0, 98)]))
    A, I = ds.mesh.area[0], ds.mesh.inertia[0]
    load = np.zeros(ds.n_dof)
    load[dof(ds.mesh.n_nodes - 1, "u")] = T
    ps = solve_prestress(ds.mesh, ds.stiffness_matrix, load, -T)
    np.testing.assert_allclose(ps.axial_force, T, rtol=1e-10)   # uniform tension, round-off
    mats = ds.matrices(fluid_terms=False, prestress=ps)
    modes = solve_modes(mats.total_stiffness, mats.total_mass, mats.free,
                        family_of_dofs(ds.mesh.n_nodes), ds.mesh.x, count=20)
    f = modes.frequencies_of("lateral")[:6]
    n = np.arange(1, 7)
    f_string = n / (2 * L) * np.sqrt(T / (RHO * A))
    # taut string: the clamp adds ~sqrt(EI/T)/L = 1.4e-3 (bending), measured 1.7e-3..2.0e-3
    np.testing.assert_allclose(f, f_string, rtol=5e-3)
    assert np.all(f > f_string)                  # bending only stiffens
    f_eb = roots(lambda o: euler_det(o, L, E * I, RHO * A, T), 2 * np.pi * 1.05 * f[-1],
                 6) / (2 * np.pi)
    # exact clamped-pinned tensioned Euler-Bernoulli beam: the rest are O(T / EA) = 8.5e-4
    # terms of K_g (3-25) and shear; measured 3.5e-4
    np.testing.assert_allclose(f, f_eb, rtol=1e-3)
    # without K_g the string is slack: frequencies 100 times lower
    f0 = DrillString(uniform(L, do, di, 100)).modes(count=10, fluid_terms=False,
                                                    prestress=False).frequencies_of("lateral")
    assert f0[0] < 0.01 * f[0]


# --- mesh convergence of the thesis case --------------------------------------------------------
def test_thesis_case_frequencies_converge_monotonically_with_mesh():
    first = []
    for n_pipe, n_collar in ((16, 12), (32, 24), (64, 48)):
        base = Config()
        cfg = Config(sections=[base.sections[0].model_copy(update={"elements": n_pipe}),
                               base.sections[1].model_copy(update={"elements": n_collar})])
        m = DrillString(cfg).modes()
        first.append([m.frequencies_of(k)[0] for k in ("axial", "torsional", "lateral")])
    first = np.array(first)
    d1, d2 = first[1] - first[0], first[2] - first[1]
    # Ritz upper bounds on nested meshes: strictly decreasing, and the change shrinks
    # (axial, torsional: ratio 0.25 = h^2; the lowest lateral (BHA) pair is pre-asymptotic:
    # ratio 0.53 here, 0.34 between 128+96 and 256+192 elements)
    assert np.all(d1 < 0) and np.all(d2 < 0)
    assert np.all(np.abs(d2) < 0.6 * np.abs(d1))
