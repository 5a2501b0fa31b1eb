"""Modal analysis of the thesis case (default Config: 32 drill-pipe + 24 collar elements,
f_c = 100 kN, stabilizer at 1400 m) against Tables 3.2 and 3.3 and the statements of
Section 3.7.1, and the prestressed state (3-45) against statics."""

import numpy as np
import pytest

from drillstring import Config, DrillString, FluidTerms, mac
from drillstring.fem.assembly import dof, family_of_dofs
from drillstring.fem.modes import solve_modes

NO_FLUID = FluidTerms.none()

# Table 3.2 (axial) and Table 3.3 (torsional), Hz, no fluid
AXIAL_PRESTRESS = [1.202, 2.882, 4.676, 6.503, 8.343]
AXIAL_NO_PRESTRESS = [1.201, 2.879, 4.672, 6.496, 8.336]
TORSION_PRESTRESS = [0.2144, 1.1105, 2.1526, 3.2138, 4.2850]
TORSION_NO_PRESTRESS = [0.2141, 1.1094, 2.1505, 3.2107, 4.2809]


@pytest.fixture(scope="module")
def ds():
    return DrillString.from_config(Config())


@pytest.fixture(scope="module")
def pre(ds):
    return ds.modes(fluid_terms=NO_FLUID, prestress=True)


@pytest.fixture(scope="module")
def nopre(ds):
    return ds.modes(fluid_terms=NO_FLUID, prestress=False)


@pytest.fixture(scope="module")
def fluid(ds):
    return ds.modes(fluid_terms=True, prestress=True)


# --- Tables 3.2, 3.3 ----------------------------------------------------------------------------
@pytest.mark.parametrize(("kind", "variant", "table"), [
    ("axial", "pre", AXIAL_PRESTRESS), ("axial", "nopre", AXIAL_NO_PRESTRESS),
    ("torsional", "pre", TORSION_PRESTRESS), ("torsional", "nopre", TORSION_NO_PRESTRESS)])
def test_axial_and_torsional_frequencies_match_tables_3_2_and_3_3(request, kind, variant, table):
    f = request.getfixturevalue(variant).frequencies_of(kind)[:5]
    np.testing.assert_allclose(f, table, rtol=5e-3)   # the brief's 0.5 %
    # The tables print 4 significant digits (rounding up to 4.2e-4 relative for 1.202); we
    # agree to that precision: measured max 2.2e-4 (1.2007 vs 1.201), so 0.05 % holds.
    np.testing.assert_allclose(f, table, rtol=5e-4)


def test_prestress_raises_axial_and_torsional_frequencies_by_about_0_1_percent(pre, nopre):
    # Tables 3.2/3.3 print +0.092 .. +0.095 % (axial) and +0.096 .. +0.140 % (torsional; the
    # 0.140 % is 0.2144/0.2141 of the rounded values); measured +0.084 .. +0.100 %
    for kind in ("axial", "torsional"):
        d = pre.frequencies_of(kind)[:5] / nopre.frequencies_of(kind)[:5] - 1
        assert np.all((d > 7e-4) & (d < 1.2e-3)), kind


# --- lateral pairs ------------------------------------------------------------------------------
def test_lateral_modes_come_in_degenerate_pairs_one_per_plane(pre):
    fam = family_of_dofs(pre.x.size)
    lat = pre.of_type("lateral")
    assert lat.size % 2 == 0
    for i, j in lat[:40].reshape(-1, 2):
        # axisymmetric string: the two planes have identical matrices -> equal to round-off
        # (measured 3e-13)
        assert abs(pre.eigenvalues[j] / pre.eigenvalues[i] - 1) < 1e-8
        assert pre.pair[i] == pre.pair[j] >= 0
        a, b = pre.shapes[:, i], pre.shapes[:, j]
        # first in x-y (v, theta_z), second in x-z (w, theta_y): the planes decouple exactly,
        # so the other plane holds round-off only (1e-8 of the mode's norm; measured 2e-15)
        assert np.linalg.norm(a[fam["lateral_z"]]) < 1e-8 * np.linalg.norm(a)
        assert np.linalg.norm(b[fam["lateral_y"]]) < 1e-8 * np.linalg.norm(b)


# --- fluid --------------------------------------------------------------------------------------
def test_fluid_matrices_leave_axial_and_torsional_dofs_untouched(ds):
    mats = ds.matrices(fluid_terms=True, prestress=False)
    fam = family_of_dofs(ds.mesh.n_nodes)
    at = np.concatenate([fam["axial"], fam["torsional"]])
    for name in ("fluid_mass", "fluid_stiffness", "fluid_damping"):
        a = getattr(mats, name).toarray()
        assert np.abs(a).max() > 0, name                     # the term is on
        assert np.all(a[at] == 0) and np.all(a[:, at] == 0), name   # (3-41)-(3-43): exact zero


def test_fluid_does_not_change_axial_and_torsional_frequencies(ds, pre, fluid):
    # Same prestress (the no-fluid u_S) with and without the fluid matrices: the families are
    # decoupled and M_f, K_f have no axial/torsional entries, so only solver round-off (1e-9).
    ps = ds.prestress(NO_FLUID)
    mats = ds.matrices(fluid_terms=True, prestress=ps)
    with_fluid = solve_modes(mats.total_stiffness, mats.total_mass, mats.free,
                             family_of_dofs(ds.mesh.n_nodes), ds.mesh.x)
    for kind in ("axial", "torsional"):
        np.testing.assert_allclose(with_fluid.frequencies_of(kind)[:5],
                                   pre.frequencies_of(kind)[:5], rtol=1e-9)
        # With the full model the axial fluid load (3-44) also changes u_S and so K_g: the
        # frequencies move by ~6e-7 (measured), invisible in the 4 digits of the tables.
        d = fluid.frequencies_of(kind)[:5] / pre.frequencies_of(kind)[:5] - 1
        assert np.all(np.abs(d) < 1e-5) and np.any(np.abs(d) > 1e-9), kind


def test_fluid_changes_lateral_frequencies(pre, fluid):
    # the added mass (~50 %) and the pressure stiffness (-p_i A_i + p_o A_o) move every one of
    # the first pairs (compared rank by rank) by more than 0.5 % (measured 1.3 % .. 60 %)
    d = fluid.frequencies_of("lateral")[:5] / pre.frequencies_of("lateral")[:5] - 1
    assert np.all(np.abs(d) > 5e-3)


def test_bore_flow_alone_makes_first_lateral_pair_unstable(ds):
    m = ds.modes(count=20, fluid_terms=FluidTerms(outer=False), prestress=True)
    first = m.of_type("lateral")[:2]
    assert m.pair[first[0]] == m.pair[first[1]] >= 0
    assert not m.stable[first].any() and np.all(m.eigenvalues[first] < 0)  # omega^2 < 0
    assert m.stable[m.of_type("lateral")[2:]].all()      # only the first pair


# --- rigid mode and MAC -------------------------------------------------------------------------
def test_exactly_one_rigid_mode_the_axial_translation(pre, nopre, fluid):
    for m in (pre, nopre, fluid):
        assert m.types.count("rigid") == 1
        shape = m.shapes[:, m.of_type("rigid")[0]].reshape(-1, 6)
        # uniform u, nothing else: eigensolver round-off (1e-8 of the amplitude)
        np.testing.assert_allclose(shape[:, 0], shape[0, 0], rtol=1e-8)
        assert np.max(np.abs(shape[:, 1:])) < 1e-8 * abs(shape[0, 0])
        assert np.count_nonzero(m.frequency_hz == 0.0) == 1


def test_mac_of_modes_with_themselves_is_identity_on_the_diagonal(pre):
    m = pre.mac(pre)
    np.testing.assert_allclose(np.diag(m), 1.0, rtol=1e-12)            # round-off
    assert np.all(m <= 1.0 + 1e-12)                                    # Cauchy-Schwarz
    # distinct axial modes are M-orthogonal but not orthogonal in the plain inner product of
    # (3-52); still they stay well apart (measured max 0.058)
    ax = pre.of_type("axial")[:3]
    off = m[np.ix_(ax, ax)] - np.eye(3)
    assert np.max(np.abs(off)) < 0.2


def test_mac_pairs_prestressed_with_unprestressed_axial_modes(pre, nopre):
    # Section 3.7.1: "The analyzed modes are always well related ([MAC]_ij ~ 1)"
    a, b = pre.of_type("axial")[:3], nopre.of_type("axial")[:3]
    m = mac(pre.shapes[:, a], nopre.shapes[:, b])
    assert np.all(np.diag(m) > 0.99)        # measured > 0.9999998
    assert np.all(m[~np.eye(3, dtype=bool)] < 0.2)   # measured max 0.058


# --- prestress (3-45) ---------------------------------------------------------------------------
def test_hook_load_is_weight_minus_bit_force(ds):
    cfg = ds.config
    ps = ds.prestress(NO_FLUID)
    weight = cfg.material.density * cfg.gravity * sum(
        np.pi / 4 * (s.outer_diameter**2 - s.inner_diameter**2) * s.length for s in cfg.sections)
    fc = cfg.operation.static_bit_force
    assert fc == 100e3
    assert ps.hook_load == pytest.approx(weight - fc, rel=1e-12)           # round-off
    # independent: the reaction at the clamped top, (K u_S - f)_top, balances the hook load
    reaction = (ds.stiffness_matrix @ ps.displacement - ds.static_load(NO_FLUID))[dof(0, "u")]
    assert -reaction == pytest.approx(weight - fc, rel=1e-9)              # solve round-off


def test_axial_force_follows_statics_and_neutral_point_lies_in_collar(ds):
    cfg, mesh = ds.config, ds.mesh
    ps = ds.prestress(NO_FLUID)
    rg = cfg.material.density * cfg.gravity
    fc = cfg.operation.static_bit_force
    # statics, from the bit up: N(x) = rho g int_x^L A dx - f_c
    x_mid = mesh.mid_x
    below = np.array([rg * np.sum(mesh.area * np.clip(mesh.x[1:] - np.maximum(mesh.x[:-1], xm),
                                                      0.0, None)) for xm in x_mid])
    # linear elements with consistent loads are nodally exact, so the element force equals the
    # exact force at the mid-point (the force is linear in each element): round-off
    np.testing.assert_allclose(ps.axial_force, below - fc, rtol=1e-9,
                               atol=1e-9 * ps.hook_load)
    L = cfg.length
    a_collar = np.pi / 4 * (cfg.sections[1].outer_diameter**2 - cfg.sections[1].inner_diameter**2)
    x_np = L - fc / (rg * a_collar)                 # 1564.41 m, 35.6 m above the bit
    assert x_np > cfg.sections[0].length
    assert ps.neutral_point == pytest.approx(x_np, abs=0.1)     # brief: 0.1 m
    assert ps.neutral_point == pytest.approx(x_np, abs=1e-6)    # exact linear interpolation
    assert np.all(ps.in_tension == (x_mid < x_np))
    assert np.all(ps.axial_strain[x_mid > x_np] < 0)
