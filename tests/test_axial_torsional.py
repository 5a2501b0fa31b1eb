"""The axial-torsional model of Section 4.7.1 (Eqs. 4-35 to 4-47) and its response at the
operating point of Section 4.8 (100 RPM, f_c = 100 kN, Table 4.1).

References:
- the 4-DOF element: symmetry, definiteness, rigid motions; [K] + [K_g] (4-42, 4-43) against
  the finite-difference Hessian of an independent strain energy written here from the
  displacement field (4-40) and the Green-Lagrange strains (4-41), integrated numerically over
  the annular section and along the element (sigma_xx = E eps_xx, tau = 2 G eps_xy);
- a uniform bar: free-free axial and fixed-free torsional (G I_p, as printed in 4-42)
  frequencies, continuum and exact discrete (linear elements, consistent mass);
- the self-excited limit cycle of the Table 4.1 case: mean weight on bit = f_c (NOTES.md on
  4-45), mean bit speed = top speed, dominant frequency near the first torsional mode.
"""

import numpy as np
import pytest

from drillstring.config import Config, Material, Section, axial_torsional_config
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import integrate
from drillstring.fem import axial_torsional_element as at
from drillstring.fem.geometry import Mesh
from drillstring.post.integrity import mean_rate_of_penetration
from drillstring.post.spectra import dominant_frequency

MAT = Material()
E, G, RHO = MAT.young_modulus, MAT.shear_modulus, MAT.density


def one_element(le=1.0, do=0.12, di=0.095) -> Mesh:
    return Mesh(x=np.array([0.0, le]), length=np.array([le]), section=np.array([0]),
                outer_diameter=np.array([do]), inner_diameter=np.array([di]),
                young_modulus=E, shear_modulus=G, density=RHO, shear_factor=MAT.shear_factor)


# ------------------------------------------------------------------------ element

def test_element_matrices_symmetric_definite_rigid_motions():
    mesh = one_element(le=13.33, do=0.15)
    M, K = at.mass(mesh)[0], at.stiffness(mesh)[0]
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.abs(M).max())
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())
    assert np.linalg.eigvalsh(M).min() > 0.0
    lam = np.linalg.eigvalsh(K)
    assert lam.min() > -1e-12 * lam.max()
    assert np.sum(lam > 1e-9 * lam.max()) == 2                   # rank 2: one strain each
    for rigid in ([1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0]):  # uniform u, uniform theta_x
        assert np.abs(K @ rigid).max() < 1e-12 * np.abs(K).max()
    # consistent mass: total mass rho A l_e and polar inertia rho I_p l_e of the rigid motions
    le, a, ip = mesh.length[0], mesh.area[0], mesh.polar_inertia[0]
    u, t = np.array([1.0, 0, 1.0, 0]), np.array([0, 1.0, 0, 1.0])
    assert u @ M @ u == pytest.approx(RHO * a * le, rel=1e-13)
    assert t @ M @ t == pytest.approx(RHO * ip * le, rel=1e-13)
    assert u @ M @ t == 0.0
    # K on a uniform strain: E A / l_e and G I_p / l_e (no shear factor, 4-42)
    assert K[0, 0] == pytest.approx(E * a / le, rel=1e-13)
    assert K[1, 1] == pytest.approx(G * ip / le, rel=1e-13)


def _annulus_quadrature(ro, ri, n_r=8, n_phi=16):
    """Points (y, z) and weights of int_A dA: Gauss-Legendre in r (exact for the r^5 of the
    quartic terms), trapezoid in phi (exact for trigonometric polynomials of degree < n_phi)."""
    x, w = np.polynomial.legendre.leggauss(n_r)
    r = 0.5 * (ro - ri) * x + 0.5 * (ro + ri)
    wr = 0.5 * (ro - ri) * w * r
    phi = 2 * np.pi * np.arange(n_phi) / n_phi
    rr, pp = np.meshgrid(r, phi, indexing="ij")
    ww = np.outer(wr, np.full(n_phi, 2 * np.pi / n_phi))
    return (rr * np.cos(pp)).ravel(), (rr * np.sin(pp)).ravel(), ww.ravel()


def strain_energy(ue, mesh: Mesh):
    """U = int_0^1 int_A [E/2 eps_xx^2 + 2 G (eps_xy^2 + eps_xz^2)] dA l_e dxi of the field
    (4-40) u_x = u, u_y = y cos th - z sin th - y, u_z = y sin th + z cos th - z, with the
    Green-Lagrange strains (4-41) evaluated term by term (finite rotation th, not simplified)."""
    le = mesh.length[0]
    y, z, wa = _annulus_quadrature(mesh.outer_diameter[0] / 2, mesh.inner_diameter[0] / 2)
    u1, t1, u2, t2 = ue
    du, dth = (u2 - u1) / le, (t2 - t1) / le
    total = 0.0
    for xi, wx in zip(*np.polynomial.legendre.leggauss(2), strict=True):
        s = 0.5 * (xi + 1)
        th = (1 - s) * t1 + s * t2
        c, sn = np.cos(th), np.sin(th)
        ux_x, ux_y, ux_z = du, 0.0, 0.0
        uy_x, uy_y, uy_z = (-y * sn - z * c) * dth, c - 1.0, -sn
        uz_x, uz_y, uz_z = (y * c - z * sn) * dth, sn, c - 1.0
        exx = ux_x + 0.5 * (ux_x**2 + uy_x**2 + uz_x**2)
        exy = 0.5 * (uy_x + ux_y + ux_x * ux_y + uy_x * uy_y + uz_x * uz_y)
        exz = 0.5 * (uz_x + ux_z + ux_x * ux_z + uy_x * uy_z + uz_x * uz_z)
        dens = 0.5 * E * exx**2 + 2.0 * G * (exy**2 + exz**2)
        total += 0.5 * wx * le * np.sum(wa * dens)
    return total


def fd_hessian(fun, x, h):
    """Central second differences, Richardson-extrapolated (the energy is a quartic in the
    strains, so the extrapolation removes the truncation error entirely)."""
    def central(hv):
        n = x.size
        hess = np.empty((n, n))
        for i in range(n):
            for j in range(n):
                ei, ej = np.eye(n)[i] * hv[i], np.eye(n)[j] * hv[j]
                hess[i, j] = (fun(x + ei + ej) - fun(x + ei - ej) - fun(x - ei + ej)
                              + fun(x - ei - ej)) / (4 * hv[i] * hv[j])
        return hess
    return (4 * central(h / 2) - central(h)) / 3


@pytest.mark.parametrize(("strain", "twist"), [(5e-3, 0.0), (5e-3, 0.5), (0.0, 0.5),
                                               (-2e-3, 0.3)])
def test_geometric_stiffness_is_the_energy_hessian(strain, twist):
    """[K] + [K_g(u', theta_x')] of (4-42)/(4-43) = d^2 U / d u_e^2 at a state of uniform axial
    strain u' and twist rate theta_x' (a finite rotation 0.7 rad is added at node 1: the energy
    does not depend on it).  twist != 0 exercises the I22 and Ip4 terms.  Measured agreement:
    <= 3e-9 of the entry's scale (tolerance 1e-6)."""
    mesh = one_element()
    le = mesh.length[0]
    state = np.array([0.0, 0.7, strain * le, 0.7 + twist * le])
    k = at.stiffness(mesh)[0]
    kg = at.geometric_stiffness(mesh, np.array([strain]), np.array([twist]))[0]
    h = np.array([2e-4, 2e-2, 2e-4, 2e-2])
    kg_fd = fd_hessian(lambda ue: strain_energy(ue, mesh), state, h) - k
    scale = np.maximum(np.abs(kg), np.sqrt(np.outer(np.abs(np.diag(kg)), np.abs(np.diag(kg)))))
    err = np.abs(kg_fd - kg)
    assert np.all(err <= 1e-6 * scale + 1e-10 * np.abs(k).max()), (kg, kg_fd)
    np.testing.assert_allclose(kg, kg.T, rtol=1e-14)
    if twist:
        # the test resolves the fourth-moment terms: 3 E I22 theta'^2 alone is >> the error
        i22, _ = at.section_fourth_moments(mesh)
        assert 3 * E * i22[0] * twist**2 / le > 1e3 * err[1, 1]


def test_section_fourth_moments_against_quadrature():
    mesh = one_element()
    y, z, w = _annulus_quadrature(mesh.outer_diameter[0] / 2, mesh.inner_diameter[0] / 2)
    i22, ip4 = at.section_fourth_moments(mesh)
    assert i22[0] == pytest.approx(np.sum(w * y**2 * z**2), rel=1e-12)
    assert ip4[0] == pytest.approx(np.sum(w * (y**4 + z**4)), rel=1e-12)
    assert mesh.polar_inertia[0] == pytest.approx(np.sum(w * (y**2 + z**2)), rel=1e-12)


# -------------------------------------------------------------------- uniform bar

def test_uniform_bar_frequencies():
    """1600 m uniform pipe, 120 elements, no prestress.  Top u free and bit free: free-free
    axial, f_n = n c / 2L, c = sqrt(E/rho); top theta_x fixed: fixed-free torsion,
    f_n = (2n - 1) c_t / 4L, c_t = sqrt(G/rho) (G I_p, no k_s, as printed in 4-42).
    Also the exact discrete spectrum of linear elements with consistent mass,
    w_h^2 = (6 c^2 / h^2) (1 - cos kh) / (2 + cos kh)."""
    length, n_el = 1600.0, 120
    cfg = Config(sections=[Section(name="pipe", length=length, outer_diameter=0.12,
                                   inner_diameter=0.095, elements=n_el)], stabilizers=[])
    modes = AxialTorsionalString(cfg).modes(prestress=False)
    assert modes.types[0] == "rigid" and modes.types.count("rigid") == 1   # axial rigid mode
    n = np.arange(1, 4)
    c, ct, h = np.sqrt(E / RHO), np.sqrt(G / RHO), length / n_el
    k_ax, k_to = n * np.pi / length, (2 * n - 1) * np.pi / (2 * length)
    f_ax, f_to = modes.frequencies_of("axial")[:3], modes.frequencies_of("torsional")[:3]
    np.testing.assert_allclose(f_ax, c * k_ax / (2 * np.pi), rtol=5e-3)   # measured 3e-5..3e-4
    np.testing.assert_allclose(f_to, ct * k_to / (2 * np.pi), rtol=5e-3)  # 7e-6..2e-4

    def discrete(cc, k):
        return np.sqrt(6 * cc**2 / h**2 * (1 - np.cos(k * h)) / (2 + np.cos(k * h))) / (2 * np.pi)

    np.testing.assert_allclose(f_ax, discrete(c, k_ax), rtol=1e-8)
    np.testing.assert_allclose(f_to, discrete(ct, k_to), rtol=1e-8)


# ------------------------------------------------------------- the limit cycle (4.8.1)

@pytest.fixture(scope="module")
def operating_point():
    """Table 4.1 case at 100 RPM, f_c = 100 kN, default solver (Newton, dt = 1e-3), 100 s."""
    cfg = axial_torsional_config()
    model = AxialTorsionalString(cfg)
    response = integrate(model.reduced(), cfg.simulation, cfg.bitrock)
    return cfg, model, response


def test_weight_on_bit_oscillates_about_f_c(operating_point):
    """Measured in (60, 100) s: mean 99.98 kN (0.02 % below f_c), std 354 N, range ~1.5 kN.

    The std is well below 1 kN: the bit's axial dashpot 1/a2 = 1.8e7 N s/m ties the ROP to
    a3 omega_bit (ROP swings 2.4 - 5.4 mm/s), which the soft string (E A / L ~ 5e5 N/m)
    absorbs with ~0.6 mm of axial motion, i.e. a few hundred N.  The check that it oscillates
    is therefore std > 100 N."""
    cfg, _, r = operating_point
    assert r.status == "ok" and r.lift_off_count == 0
    w = r.dataset.sel(time=slice(*cfg.simulation.window))
    wob = w.weight_on_bit.values
    f_c = cfg.operation.static_bit_force
    assert abs(wob.mean() / f_c - 1) < 0.01
    assert wob.std() > 100.0
    assert wob.min() > 0.9 * f_c                                  # always on the rock


def test_mean_bit_speed_is_the_top_speed(operating_point):
    """Over a long window the bit turns on average with the top (the string cannot wind up
    indefinitely): measured 10.4735 rad/s vs 10.4720 (0.015 %)."""
    cfg, _, r = operating_point
    ds = r.dataset
    omega = 2 * np.pi * cfg.operation.top_speed_hz
    assert omega == pytest.approx(10.472, rel=1e-4)
    mean = mean_rate_of_penetration(ds.time.values, ds.bit_speed.values, *cfg.simulation.window)
    assert mean == pytest.approx(omega, rel=5e-3)
    # and it is a genuine stick-slip limit cycle (bit speed ~1 - 23 rad/s)
    w = ds.sel(time=slice(*cfg.simulation.window)).bit_speed
    assert float(w.max() - w.min()) > omega


def test_dominant_frequency_near_first_torsional_mode(operating_point):
    """Measured: 0.3744 Hz (same at dt = 1e-4) vs the first torsional mode 0.3975 Hz, 5.8 %
    below.  Linearised about steady drilling, the bit law turns that mode unstable at
    0.3912 Hz (growth 0.55 1/s); the large-amplitude limit cycle settles lower still.
    Tolerance: 0.90 f1 < f < f1 (the next torsional mode is at 3.3 f1)."""
    cfg, model, r = operating_point
    f1 = model.modes().frequencies_of("torsional")[0]
    assert f1 == pytest.approx(0.3975, abs=5e-4)
    ds = r.dataset
    f = dominant_frequency(ds.time.values, ds.bit_speed.values, *cfg.simulation.window,
                           f_max=5.0)
    assert 0.90 * f1 < f < f1, (f, f1)
    # the weight on bit oscillates on the same limit cycle
    f_wob = dominant_frequency(ds.time.values, ds.weight_on_bit.values,
                               *cfg.simulation.window, f_max=5.0)
    assert f_wob == pytest.approx(f, rel=1e-3)


# ------------------------------------------------------------- one interface for both models

def test_both_models_simulate_through_the_same_signature():
    import inspect

    from drillstring.dynamics.full import FullString

    assert inspect.signature(AxialTorsionalString.simulate) == \
        inspect.signature(FullString.simulate)


def test_simulate_is_the_integration_of_the_reduced_model_and_takes_the_random_hooks():
    # the method only wires the configuration to the integrator: the same numbers bit for bit;
    # the identity germ and the deterministic matrices reproduce them, a stiffer K_r does not
    cfg = axial_torsional_config()
    model = AxialTorsionalString(cfg)
    red = model.reduced()
    ref = integrate(red, cfg.simulation, cfg.bitrock, t_end=2.0).dataset
    a = model.simulate(t_end=2.0)
    assert a.status == "ok" and a.n_steps == 2000
    b = model.simulate(t_end=2.0, bitrock_germ=np.eye(2),
                       matrices=(red.mass, red.damping, red.stiffness)).dataset
    c = model.simulate(t_end=2.0, matrices=(red.mass, red.damping, 1.05 * red.stiffness))
    for name in ("q", "bit_speed", "weight_on_bit"):
        np.testing.assert_array_equal(a.dataset[name].values, ref[name].values)
        np.testing.assert_array_equal(b[name].values, ref[name].values)
    assert np.abs(c.dataset.bit_speed.values - ref.bit_speed.values).max() > 1e-6
