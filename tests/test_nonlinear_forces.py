"""Nonlinear internal forces of the full 3D model (3-11, 3-22 to 3-26, Appendix C).

References are independent of the generated code: finite differences of the energies, the
linear matrices [K] (3-24) and [K_g] (3-25) of fem/timoshenko.py (derived separately),
the Lagrangian derivative of T3 taken numerically along a trajectory, and the physical
invariance of the energy under a rigid rotation.  Thesis mesh (56 elements) throughout.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from drillstring.dynamics.kernels import nonlinear as nl
from drillstring.fem import timoshenko as tim
from drillstring.fem.linear_string import DrillString

U, V, TZ, W, TY, TX = range(6)


@pytest.fixture(scope="module")
def string():
    ds = DrillString.from_config()
    return ds, nl.nonlinear_data(ds.mesh), ds.prestress()


def dofs(ds, name):
    return 6 * np.arange(ds.mesh.n_nodes) + {"u": U, "v": V, "tz": TZ, "w": W, "ty": TY,
                                             "tx": TX}[name]


def realistic_state(ds, rng, u_s, twist=3.0):
    """u_S + axial strain ~1e-4, lateral ~0.1 m per element, theta_y,z ~ 1e-3..1e-2 and a
    total torsion of several radians (a large rigid part plus an elastic twist)."""
    x = ds.mesh.x
    u = u_s.copy()
    u[dofs(ds, "u")] += 1e-4 * x * rng.uniform(0.5, 1.5)
    for f in ("v", "w"):
        u[dofs(ds, f)] = 0.1 * rng.standard_normal(x.size)
    for f in ("ty", "tz"):
        u[dofs(ds, f)] = rng.choice([-1, 1], x.size) * rng.uniform(1e-3, 1e-2, x.size)
    u[dofs(ds, "tx")] = twist + 0.05 * np.sin(x / 200.0) + 1e-3 * rng.standard_normal(x.size)
    return u


def scaled_direction(ds, rng, family=None):
    """A random direction with each family at the scale of the state (m or rad)."""
    scale = {"u": 1e-4, "v": 0.1, "w": 0.1, "tz": 1e-2, "ty": 1e-2, "tx": 1e-2}
    d = np.zeros(ds.n_dof)
    for f, s in scale.items():
        if family in (None, f):
            d[dofs(ds, f)] = s * rng.standard_normal(ds.mesh.n_nodes)
    return d


@pytest.mark.parametrize("family", [None, "u", "v", "w", "tz", "ty", "tx"])
def test_strain_gradient_matches_finite_differences_of_energy(string, family):
    ds, data, ps = string
    rng = np.random.default_rng(1)
    for twist in (0.0, 3.0, -7.5):
        u = realistic_state(ds, rng, ps.displacement, twist)
        g = nl.strain_gradient(data, u)
        d = scaled_direction(ds, rng, family)
        # The discrete energy is a polynomial of degree 8 in u; central differences with
        # h = 1e-3 of the state scale leave a truncation ~1e-6 x 1e-6 and round-off
        # ~1e-16 U / h, both far below the tolerance.
        h = 1e-3
        fd = (nl.strain_energy(data, u + h * d) - nl.strain_energy(data, u - h * d)) / (2 * h)
        scale = np.linalg.norm(g[d != 0]) * np.linalg.norm(d)
        assert abs(fd - g @ d) < 1e-6 * scale


def test_strain_hessian_matches_finite_differences_of_gradient(string):
    ds, data, ps = string
    rng = np.random.default_rng(2)
    u = realistic_state(ds, rng, ps.displacement, twist=4.0)
    H = nl.strain_hessian(data, u)
    for family in (None, "u", "v", "tx", "ty"):
        d = scaled_direction(ds, rng, family)
        h = 1e-3
        fd = (nl.strain_gradient(data, u + h * d) - nl.strain_gradient(data, u - h * d)) / (2 * h)
        assert np.linalg.norm(fd - H @ d) < 1e-6 * np.linalg.norm(H @ d)


def test_hessian_at_rest_is_the_linear_stiffness_3_24(string):
    ds, data, _ = string
    k = tim.stiffness(ds.mesh)
    h = nl.element_hessians(data, np.zeros(ds.n_dof))
    # Both are exact integrals of the same quadratic form: agreement to round-off.
    assert np.abs(h - k).max() < 1e-12 * np.abs(k).max()


def test_hessian_at_prestress_is_k_plus_geometric_stiffness_3_25(string):
    ds, data, ps = string
    k = tim.stiffness(ds.mesh)
    kg = tim.geometric_stiffness(ds.mesh, ps.axial_strain)
    h = nl.element_hessians(data, ps.displacement)
    # K_g as implemented (the sign-corrected 3-25, docs/nonlinear-forces.md) is exactly the
    # second-order part of this energy about a purely axial state: round-off only, against
    # a K_g that is ~7e-3 of K.
    assert np.abs(h - k - kg).max() < 1e-12 * np.abs(k).max()
    assert np.abs(kg).max() > 1e-3 * np.abs(k).max()
    state = nl.prestressed(data, ps.displacement)
    np.testing.assert_array_equal(state.hess, h)


def rigid_rotation(ds, u, alpha):
    """Rotate the whole deformed string by alpha about x: theta_x + alpha, and (v, w),
    (theta_y, theta_z) turn as fixed-frame vectors."""
    c, s = np.cos(alpha), np.sin(alpha)
    r = u.copy()
    v, w, ty, tz = (u[dofs(ds, f)] for f in ("v", "w", "ty", "tz"))
    r[dofs(ds, "v")], r[dofs(ds, "w")] = c * v - s * w, s * v + c * w
    r[dofs(ds, "ty")], r[dofs(ds, "tz")] = c * ty - s * tz, s * ty + c * tz
    r[dofs(ds, "tx")] += alpha
    return r


def bent_string(ds, u_s):
    """u_S plus a smooth Euler-Bernoulli bend (theta_z = v', theta_y = -w'), 0.1 m."""
    x, L = ds.mesh.x, ds.mesh.x[-1]
    k = 3 * np.pi / L
    u = u_s.copy()
    u[dofs(ds, "v")], u[dofs(ds, "tz")] = 0.1 * np.sin(k * x), 0.1 * k * np.cos(k * x)
    u[dofs(ds, "w")], u[dofs(ds, "ty")] = 0.05 * np.sin(2 * k * x), -0.1 * k * np.cos(2 * k * x)
    return u


def test_rigid_rotation_stores_no_strain_energy(string):
    ds, data, ps = string
    u = bent_string(ds, ps.displacement)
    bend = nl.strain_energy(data, u) - nl.strain_energy(data, ps.displacement)
    for alpha in (0.3, 2.0, 5.0, 40.0):
        change = nl.strain_energy(data, rigid_rotation(ds, u, alpha)) - nl.strain_energy(data, u)
        # theta_x enters only through theta_x': the change is round-off of U (~4e5 J).
        assert abs(change) < 1e-9 * nl.strain_energy(data, u)
    assert bend > 0


def test_literal_reading_3_19_pumps_energy_under_rigid_rotation(string):
    """Negative control: with the total theta_x in cos/sin and body-frame theta_y, theta_z the
    same rigid rotation creates a spurious shear strain ~ v' (1 - cos alpha) + w' sin alpha."""
    ds, data, ps = string
    u = bent_string(ds, ps.displacement)
    bend = nl.literal_strain_energy(data, u) - nl.literal_strain_energy(data, ps.displacement)
    change = nl.literal_strain_energy(data, rigid_rotation(ds, u, 2.0)) \
        - nl.literal_strain_energy(data, u)
    assert change > 100 * bend


def test_literal_and_consistent_agree_without_torsion(string):
    """With theta_x = 0 everywhere both fields (3-19) and the consistent one coincide."""
    ds, data, ps = string
    u = realistic_state(ds, np.random.default_rng(3), ps.displacement)
    u[dofs(ds, "tx")] = 0.0
    assert nl.literal_strain_energy(data, u) == pytest.approx(nl.strain_energy(data, u),
                                                              rel=1e-12)


def moving_state(ds):
    """A smooth displacement about u_S: the bend of :func:`bent_string`, an elastic twist of
    0.5 rad and an axial stretch of 1e-4 (Euler-Bernoulli, so shear strains stay small)."""
    x = ds.mesh.x
    u = bent_string(ds, np.zeros(ds.n_dof))
    u[dofs(ds, "tx")] = 0.5 * np.sin(np.pi * x / x[-1])
    u[dofs(ds, "u")] = 1e-4 * x
    return u


def test_remainder_force_is_zero_at_rest_and_quadratic(string):
    ds, data, ps = string
    state = nl.prestressed(data, ps.displacement)
    # At u = 0 only the round-off of grad U(u_S) - grad U(u_S) remains.
    assert np.abs(nl.remainder_force(data, state, np.zeros(ds.n_dof))).max() \
        < 1e-13 * np.abs(state.grad).max()
    d = moving_state(ds)
    ratios = [np.linalg.norm(nl.remainder_force(data, state, d * a))
              / np.linalg.norm(nl.remainder_force(data, state, d * a / 2))
              for a in (1.0, 0.5, 0.25)]
    # Quadratic leading term, cubic and higher corrections of relative size ~|d|:
    # the halving ratio is ~4 and tends to 4 as the amplitude falls.
    assert all(abs(r - 4.0) < 0.1 for r in ratios)
    assert abs(ratios[-1] - 4.0) <= abs(ratios[0] - 4.0) + 1e-6


def test_remainder_force_is_gradient_minus_linear_part(string):
    """f_se = grad U(u_S + u) - grad U(u_S) - (K + K_g) u with independently built K, K_g."""
    ds, data, ps = string
    state = nl.prestressed(data, ps.displacement)
    kk = nl.assemble(tim.stiffness(ds.mesh)
                     + tim.geometric_stiffness(ds.mesh, ps.axial_strain), ds.mesh.n_nodes)
    for u in (realistic_state(ds, np.random.default_rng(5), np.zeros(ds.n_dof), twist=1.0),
              moving_state(ds)):
        ref = (nl.strain_gradient(data, ps.displacement + u)
               - nl.strain_gradient(data, ps.displacement) - kk @ u)
        f = nl.remainder_force(data, state, u)
        # Cancellation of grad U(u_S) at 1e-16 relative: 1e-9 of |K u| is ample.
        assert np.linalg.norm(f - ref) < 1e-9 * np.linalg.norm(kk @ u)


def test_geometric_forces_are_small_for_a_smooth_bend(string):
    """NOTES.md: at the thesis' amplitudes the geometric forces are 1e-4..1e-3 of the linear
    ones.  For a 0.1 m bend with 0.5 rad of twist they stay below 1 %."""
    ds, data, ps = string
    state = nl.prestressed(data, ps.displacement)
    u = moving_state(ds)
    kk = nl.assemble(tim.stiffness(ds.mesh)
                     + tim.geometric_stiffness(ds.mesh, ps.axial_strain), ds.mesh.n_nodes)
    assert np.linalg.norm(nl.remainder_force(data, state, u)) < 1e-2 * np.linalg.norm(kk @ u)


def trajectory(ds, t):
    """A smooth motion with a top spin: theta_x = Omega t + twist, bending in both planes."""
    x = ds.mesh.x / ds.mesh.x[-1]
    q = np.zeros(ds.n_dof)
    q[dofs(ds, "tx")] = 10.0 * t + 0.2 * np.sin(3 * t) * x
    q[dofs(ds, "ty")] = 1e-2 * np.sin(2 * t + x) * np.sin(np.pi * x)
    q[dofs(ds, "tz")] = 2e-2 * np.cos(1.3 * t - x) * np.sin(2 * np.pi * x)
    q[dofs(ds, "v")] = 0.1 * np.sin(t) * np.sin(np.pi * x)
    return q


def test_kinetic_force_3_11_is_the_lagrangian_derivative_of_t3(string):
    ds, data, _ = string
    t0, dt = 0.7, 1e-4

    def state(t):
        q = trajectory(ds, t)
        qd = (trajectory(ds, t + dt) - trajectory(ds, t - dt)) / (2 * dt)
        qdd = (trajectory(ds, t + dt) - 2 * q + trajectory(ds, t - dt)) / dt**2
        return q, qd, qdd

    def grad(fun, a, h=1e-3):
        # T3 is linear in u and quadratic in u_dot: central differences are exact.
        e = np.eye(a.size)
        return np.array([(fun(a + h * e[i]) - fun(a - h * e[i])) / (2 * h)
                         for i in range(a.size)])

    def dT_dqdot(t):
        q, qd, _ = state(t)
        return grad(lambda v: nl.kinetic_cubic_energy(data, q, v), qd)

    q, qd, qdd = state(t0)
    lagrange = ((dT_dqdot(t0 + 1e-3) - dT_dqdot(t0 - 1e-3)) / 2e-3
                - grad(lambda p: nl.kinetic_cubic_energy(data, p, qd), q))
    f = nl.kinetic_force(data, q, qd, qdd)
    # Time differences of O(dt^2) = 1e-6 relative on a smooth trajectory.
    assert np.linalg.norm(f - lagrange) < 1e-5 * np.linalg.norm(f)
    assert np.linalg.norm(f) > 0


def test_kinetic_jacobians_match_finite_differences(string):
    ds, data, _ = string
    rng = np.random.default_rng(6)
    q, qd, qdd = (trajectory(ds, t) for t in (0.3, 1.1, 2.4))
    jac = nl.kinetic_jacobians(data, q, qd, qdd)
    for k, j in enumerate(jac):
        d = rng.standard_normal(ds.n_dof)
        args_p, args_m = [q, qd, qdd], [q, qd, qdd]
        args_p[k], args_m[k] = args_p[k] + d, args_m[k] - d
        # f_ke is at most quadratic in each argument: central differences are exact.
        fd = (nl.kinetic_force(data, *args_p) - nl.kinetic_force(data, *args_m)) / 2
        assert np.linalg.norm(fd - j @ d) < 1e-10 * np.linalg.norm(j @ d)


def test_generated_code_is_up_to_date(tmp_path):
    if importlib.util.find_spec("sympy") is None:
        pytest.skip("sympy (the dev/test extra) is needed to regenerate the kernels")
    from drillstring.dynamics.kernels import _derive_nonlinear as derive

    target = tmp_path / "generated.py"
    derive.write(target)
    current = Path(nl.gen.__file__).read_text()
    assert target.read_text() == current, \
        "run python -m drillstring.dynamics.kernels._derive_nonlinear"


def test_appendix_c_is_the_literal_energy_except_linear_terms_f6_sign_and_f7_typo():
    """Appendix C (B1-B9) against the derivatives of the literal energy (3-19), symbolically
    (docs/nonlinear-forces.md): f1, f4, f5 agree; f2, f3, f8, f9 keep the linear k_s G A
    couplings that [K] holds; f6 has the sign of k_s G I theta_x' theta_y flipped; f7 has
    theta_z for theta_y in one term."""
    if importlib.util.find_spec("sympy") is None:
        pytest.skip("sympy (the dev/test extra) is needed for the symbolic comparison")
    import sympy as sp

    from drillstring.dynamics.kernels import _derive_nonlinear as derive

    s = {n: sp.Symbol(n, real=True) for n in derive.LITERAL_STRAINS}
    kGA, kGI = sp.symbols("kGA kGI", positive=True)
    expected = {"f1": 0, "f2": -kGA * s["tz"], "f3": kGA * s["ty"], "f4": 0, "f5": 0,
                "f6": 2 * kGI * s["dtx"] * s["ty"],
                "f7": kGA * s["dv"] * sp.cos(s["tx"]) * (1 + s["du"]) * (s["ty"] - s["tz"]),
                "f8": kGA * s["dw"], "f9": -kGA * s["dv"]}
    diffs = derive.appendix_c_differences()
    for k, e in expected.items():
        assert sp.expand(diffs[k]["literal"] - e) == 0, k
