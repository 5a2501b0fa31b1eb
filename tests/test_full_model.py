"""Full 3D nonlinear dynamics (Sections 3.1-3.7, Eq. 3-46): contact law, energy, the
thesis' qualitative claims, stability in the time step.

Most tests run a small reduced basis (24 modes) so that they take seconds; the reference
run of Section 3.7.2 (250 s, 166 modes) is a slow validation test.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillstring.config import Config, with_overrides
from drillstring.dynamics.full import FullString
from drillstring.dynamics.kernels import nonlinear
from drillstring.interactions.wall.contact import wall_contact
from drillstring.post.spectra import dominant_frequency

SMALL = ["simulation.modes.lateral=20", "simulation.modes.torsional=2",
         "simulation.modes.axial=2", "simulation.output_interval=0.05"]


def _model(*overrides: str, small: bool = True) -> FullString:
    return FullString(with_overrides(Config(), (SMALL if small else []) + list(overrides)))


# --- contact law (3-27, 3-28) -------------------------------------------------------------
def test_wall_force_is_the_gradient_of_the_contact_energy():
    # F = -grad (k/2 (r - c)^2): central differences of the energy, relative error < 1e-6
    k, c, mu, ro = 1e8, 0.0357, 5e-4, 0.1143
    energy = lambda v, w: 0.5 * k * max(np.hypot(v, w) - c, 0.0) ** 2  # noqa: E731
    for v, w in [(0.03, 0.02), (-0.04, 0.001), (0.0, -0.05)]:
        fy, fz, tx, *jac = wall_contact(v, w, c, k, mu, ro, 1.0)
        h = 1e-7
        fd_y = -(energy(v + h, w) - energy(v - h, w)) / (2 * h)
        fd_z = -(energy(v, w + h) - energy(v, w - h)) / (2 * h)
        assert fy == pytest.approx(fd_y, rel=1e-6)
        assert fz == pytest.approx(fd_z, rel=1e-6)
        fn = np.hypot(fy, fz)
        assert tx == pytest.approx(-mu * fn * ro)          # (3-28), turning forwards
        assert wall_contact(v, w, c, k, mu, ro, -1.0)[2] == pytest.approx(mu * fn * ro)
        # Jacobian against finite differences of the forces
        num = np.array([[(a - b) / (2 * h) for a, b in zip(
            wall_contact(v + h, w, c, k, mu, ro, 1.0)[:3],
            wall_contact(v - h, w, c, k, mu, ro, 1.0)[:3], strict=True)],
            [(a - b) / (2 * h) for a, b in zip(
                wall_contact(v, w + h, c, k, mu, ro, 1.0)[:3],
                wall_contact(v, w - h, c, k, mu, ro, 1.0)[:3], strict=True)]]).T
        exact = np.array(jac).reshape(3, 2)
        np.testing.assert_allclose(exact, num, rtol=1e-5, atol=1e-3)


def test_no_wall_force_inside_the_clearance():
    assert wall_contact(0.02, 0.02, 0.0357, 1e8, 5e-4, 0.1, 1.0) == (0.0,) * 9


# --- energy -------------------------------------------------------------------------------
def test_free_undamped_rotating_string_conserves_its_jacobi_integral():
    # No damping, no fluid, no bit, no wall; the top turns at 50 RPM, the string starts bent
    # by 5 cm (where the quartic strain energy is 30 % of the quadratic one).  The Jacobi
    # integral T2 + V (T0 is constant) must stay within 1e-4 over 100 s (issue 4).
    fs = _model("damping.alpha=0.0", "damping.beta=0.0", "full_model.fluid=false",
                "full_model.bit_rock=false", "full_model.wall_contact=false",
                "full_model.initial_deflection=0.05", "simulation.output_interval=0.5")
    ds = fs.simulate(t_end=100.0).dataset
    red = fs.reduced_model.reduced
    nl = nonlinear.nonlinear_data(fs.mesh)
    u_s = fs.string.prestress(fs.fluid_terms).displacement
    u0, g_s, h_s = (nonlinear.strain_energy(nl, u_s), nonlinear.strain_gradient(nl, u_s),
                    nonlinear.strain_hessian(nl, u_s))

    def jacobi(q, qd):
        u, ud = red.basis @ q, red.basis @ qd
        quartic = nonlinear.strain_energy(nl, u_s + u) - u0 - g_s @ u - 0.5 * u @ (h_s @ u)
        return (0.5 * qd @ red.mass @ qd + nonlinear.kinetic_cubic_energy(nl, u, ud)
                + 0.5 * q @ red.stiffness @ q + quartic)

    e = np.array([jacobi(q, qd) for q, qd in zip(ds.q.values, ds.q_dot.values, strict=True)])
    assert np.abs(e - e[0]).max() / e[0] < 1e-4
    assert float(ds.radial.max()) > 0.01     # the string really vibrates


# --- the thesis' statements of Section 3.7.2 ------------------------------------------------
def test_no_lateral_vibration_without_initial_deflection():
    # "if there is no bit-rock interaction and no initial displacement in the lateral
    # direction, there is no vibration" -- and with the bit-rock law alone, none either.
    for bit in ("false", "true"):
        ds = _model("full_model.initial_deflection=0.0",
                    f"full_model.bit_rock={bit}").simulate(t_end=5.0).dataset
        assert float(ds.radial.max()) < 1e-12


def test_lateral_vibration_appears_with_deflection_and_bit_rock():
    ds = _model().simulate(t_end=5.0).dataset
    assert float(ds.radial.sel(position=700.0).isel(time=slice(-20, None)).max()) > 1e-3
    assert float(np.ptp(ds.bit_speed.values)) > 0.1                    # torsional vibration


def test_wall_contact_keeps_the_string_in_the_hole():
    # Start bent 3.5 mm beyond the drill pipe's clearance (8.65 cm): the wall pushes the
    # string back.  The stored elastic energy k_ip pen^2 / 2 (~600 J per node) bounds any
    # later penetration to millimetres.
    fs = _model("full_model.initial_deflection=0.09", "simulation.output_interval=0.01")
    ds = fs.simulate(t_end=3.0).dataset
    assert ds.attrs["steps_with_wall_contact"] > 0
    assert int(ds.nodes_on_wall.max()) >= 1
    assert float(ds.wall_force_max.max()) > 1e4                  # N: a real impact
    # the largest penetration over all nodes and all steps, F_n / k_ip, stays millimetric
    k_ip = fs.config.contact.impact_stiffness
    assert float(ds.wall_force_max.max()) / k_ip < 0.01
    assert float((ds.radial - ds.clearance).max()) < 0.01
    assert np.isfinite(ds.bit_speed.values).all()


def test_halving_the_time_step_changes_the_response_by_less_than_one_percent():
    a = _model(small=False).simulate(t_end=8.0).dataset
    b = _model("simulation.time_step=5e-4", small=False).simulate(t_end=8.0).dataset
    for name in ("bit_speed", "rop"):
        x, y = a[name].values, b[name].values
        assert np.abs(x - y).max() < 0.01 * np.ptp(x)
    r_a, r_b = a.radial.sel(position=700.0).values, b.radial.sel(position=700.0).values
    assert np.abs(r_a - r_b).max() < 0.01 * r_a.max()


def test_newton_and_fixed_point_agree_where_both_converge():
    base = ("full_model.wall_contact=false", "simulation.time_step=1e-4",
            "simulation.output_interval=0.01")
    a = _model(*base).simulate(t_end=1.0).dataset
    b = _model(*base, "simulation.scheme=fixed-point").simulate(t_end=1.0).dataset
    np.testing.assert_allclose(a.bit_speed, b.bit_speed, rtol=1e-6)


def test_output_is_sampled_independently_of_the_time_step():
    ds = _model("simulation.output_interval=0.02").simulate(t_end=1.0).dataset
    assert ds.time.size == 51
    assert float(ds.time[1]) == pytest.approx(0.02)
    assert ds.radial.dims == ("time", "position")
    assert ds.radial.attrs["units"] == "m"
    assert "config" in ds.attrs


# --- the reference simulation (slow) ------------------------------------------------------
@pytest.mark.slow
def test_reference_case_self_excited_frequency_and_lateral_response():
    fs = _model(small=False)
    ds = fs.simulate(t_end=250.0).dataset
    t = ds.time.values
    at700 = ds.sel(position=700.0)
    f_axial = dominant_frequency(t, at700.axial_speed.values, 150.0, 250.0, f_max=3.0)
    f_rot = dominant_frequency(t, at700.rotation_speed.values, 150.0, 250.0, f_max=3.0)
    first_torsional = fs.string.modes(fluid_terms=fs.fluid_terms).frequencies_of(
        "torsional")[0]
    # self-excited torsional vibration near the first torsional mode (thesis: 0.220 vs 0.214)
    assert f_axial == pytest.approx(f_rot, rel=1e-3)
    assert abs(f_rot / first_torsional - 1.0) < 0.05
    # bounded: never beyond the clearance by more than the impact penetration
    assert bool((ds.radial <= ds.clearance + 2e-3).all())
    assert np.isfinite(ds.bit_speed).all() and float(ds.bit_speed.max()) < 50.0


# --- command line -------------------------------------------------------------------------
def _cli(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True,
                          text=True, timeout=600)


def test_simulate_full_writes_response_summary_figures_and_comparison(tmp_path):
    import json

    import xarray as xr

    small = [a for o in SMALL for a in ("--set", o)]
    p = _cli("simulate", "--model", "full", "--t-end", "4", *small, "--compare",
             "linear-structure", "--out", str(tmp_path), "--quiet")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["model"] == "full" and s["n_steps"] == 4000 and s["mean_rop_m_s"] > 0
    assert [q["x_m"] for q in s["positions"]] == [700.0, 1520.0, 1560.0]
    assert "compare_linear-structure" in s
    ds = xr.open_dataset(tmp_path / "response.nc")
    for name in ("axial_speed", "rotation_speed", "v", "w", "radial", "theta_z",
                 "wall_contact", "wall_force"):
        assert ds[name].dims == ("time", "position") and "units" in ds[name].attrs
    for name in ("rop", "weight_on_bit", "torque_on_bit", "bit_speed", "nodes_on_wall"):
        assert name in ds
    for png in ("radial_response.png", "axial_speed_700m.png", "rotation_speed_700m.png",
                "theta_z_700m.png", "v_700m.png", "bit.png", "comparison.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_full_only_options_need_the_full_model():
    p = _cli("simulate", "--no-fluid", "--t-end", "1")
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "--model full" in p.stderr


def test_random_matrices_and_germ_enter_the_solver():
    # the stochastic layer's hooks: identity germ and the deterministic matrices reproduce
    # the deterministic run; a perturbed stiffness changes it
    fs = _model()
    red = fs.reduced_model.reduced
    a = fs.simulate(t_end=1.0).dataset
    b = fs.simulate(t_end=1.0, bitrock_germ=np.eye(2),
                    matrices=(red.mass, red.damping, red.stiffness)).dataset
    np.testing.assert_array_equal(a.bit_speed.values, b.bit_speed.values)
    c = fs.simulate(t_end=1.0, matrices=(red.mass, red.damping, 1.05 * red.stiffness)).dataset
    assert np.abs(c.bit_speed.values - a.bit_speed.values).max() > 1e-6


def test_output_positions_outside_the_string_are_refused():
    from drillstring.config import ConfigError

    with pytest.raises(ConfigError, match=r"full_model\.positions\.0"):
        FullString(with_overrides(Config(), ["full_model.positions=[2000.0]"]))


def test_an_initial_deflection_the_basis_cannot_hold_is_a_config_error():
    from drillstring.config import ConfigError

    with pytest.raises(ConfigError, match=r"initial_deflection_mode: 500 asked"):
        _ = _model("full_model.initial_deflection_mode=500").reduced_model
    with pytest.raises(ConfigError, match=r"needs lateral modes"):
        _ = _model("simulation.modes.lateral=0").reduced_model
