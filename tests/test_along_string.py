"""Friction along the string in a deviated well (issue 17, items 3-4): the wall-friction law
and its Jacobian against finite differences, the static state against the soft string, and
off-bottom rotation against torque and drag and the estimates of Aarsnes & Shor (2018)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import drillstring as dst
from drillstring.cli import main
from drillstring.config import load_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.interactions.wall.along_string import wall_friction

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"



S_WELL = load_config(EXAMPLES / "s_shaped_well.toml")
# one friction coefficient, static = kinetic, in the open and the cased hole
CONSTANT = ["trajectory.static_friction_coefficient=0.3",
            "trajectory.friction_intervals.0.static_friction_coefficient=0.2"]


@pytest.mark.parametrize("u_dot, w_dot", [(0.0, 0.0), (1e-4, -3e-4), (0.02, 0.5),
                                          (-0.3, 0.04), (2e-3, 1e-3)])
def test_wall_friction_jacobian_is_the_finite_difference_one(u_dot, w_dot):
    args = (8e3, 0.25, 0.35, 1e-3, 0.05)
    f = np.array(wall_friction(u_dot, w_dot, *args))
    jac = f[2:].reshape(2, 2)
    h = 1e-8
    num = np.empty((2, 2))
    for k, (du, dw) in enumerate([(h, 0.0), (0.0, h)]):
        plus = np.array(wall_friction(u_dot + du, w_dot + dw, *args)[:2])
        minus = np.array(wall_friction(u_dot - du, w_dot - dw, *args)[:2])
        num[:, k] = (plus - minus) / (2 * h)
    np.testing.assert_allclose(jac, num, rtol=1e-5, atol=1e-6 * np.abs(num).max())


def test_wall_friction_is_coulomb_against_the_sliding_direction():
    n, mu_k, mu_s = 5e3, 0.25, 0.35
    fu, fw = wall_friction(0.3, 0.4, n, mu_k, mu_s, 1e-4, 0.01)[:2]
    # fast sliding: mu_k N against (0.3, 0.4) / 0.5
    np.testing.assert_allclose([fu, fw], [-mu_k * n * 0.6, -mu_k * n * 0.8], rtol=1e-6)
    # slow sliding (well below v_s, above eps): mu_s N
    fu, fw = wall_friction(0.0, 1e-2, n, mu_k, mu_s, 1e-5, 10.0)[:2]
    assert fu == 0.0 and fw == pytest.approx(-mu_s * n, rel=2e-3)


def test_the_static_state_is_the_soft_strings_rotating_case():
    model = AxialTorsionalString(with_overrides(S_WELL, ["operation.off_bottom=true"]))
    td = dst.torque_drag(S_WELL)
    wall = model.wall_contact
    assert model.prestress().hook_load == pytest.approx(td.rotating_hookload_n,
                                                        rel=1e-6)
    assert wall.surface_torque == pytest.approx(td.rotating_surface_torque_n_m,
                                                rel=1e-9)
    # the lumped friction torques add up to the soft string's torque (trapezoidal rule on
    # the soft string's profile of N)
    assert np.sum(wall.mu_k * wall.normal * wall.radius) == pytest.approx(
        wall.surface_torque, rel=5e-3)


def test_off_bottom_rotation_with_constant_friction_gives_the_torque_and_drag_torque():
    cfg = with_overrides(S_WELL, [*CONSTANT, "operation.off_bottom=true",
                                  'operation.initial_rotation="steady"'])
    r = dst.simulate(cfg, t_end=2.0)
    s = r.summary
    assert r.status == "ok" and s["off_bottom"]
    # the surface torque: the soft string's torque plus the damping of the rigid rotation
    # alpha Omega int rho J ds (3-46), 23 N m
    model = AxialTorsionalString(cfg)
    m = model.mesh
    drag = cfg.damping.alpha * 2 * np.pi * cfg.operation.top_speed_hz * float(
        np.sum(m.density * m.polar_inertia * m.length))
    assert s["surface_torque_mean_n_m"] == pytest.approx(
        s["torque_drag_surface_torque_n_m"] + drag, rel=2e-3)
    assert s["stick_slip_factor"] < 1e-3
    assert "surface_torque" in r.dataset and s["hook_load_n"] == pytest.approx(777.37e3,
                                                                               rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("rpm", [15.0, 30.0])
def test_off_bottom_stick_slip_against_aarsnes_and_shor(rpm):
    """Started from rest, the torque at the top builds to the break-off torque
    tau_max = int mu_s N r ds (Aarsnes & Shor 2018) before the string slips, and the stick-
    slip swing is at most 2 tau_max (1 - mu_k / mu_s) (their estimate: the whole string
    sticking and slipping as one; the distributed friction sticks in parts: 55-60 % here)."""
    cfg = with_overrides(S_WELL, ["operation.off_bottom=true",
                                  'operation.initial_rotation="rest"'])
    r = dst.simulate(cfg, t_end=60.0, rpm=rpm)
    ds, s = r.dataset, r.summary
    t, torque = ds["time"].values, ds["surface_torque"].values
    model = AxialTorsionalString(cfg)
    w = model.wall_contact
    tau_s = float(np.sum(w.mu_s * w.normal * w.radius))
    tau_k = float(np.sum(w.mu_k * w.normal * w.radius))
    assert 0.9 * tau_s < torque[t < 20.0].max() < 1.01 * tau_s
    steady = t > 20.0
    swing = np.ptp(torque[steady])
    assert 0.4 * 2 * (tau_s - tau_k) < swing < 1.05 * 2 * (tau_s - tau_k)
    omega = ds["bit_speed"].values[steady]
    assert s["stick_slip_factor"] > 0.5
    if rpm < 20.0:
        # the bit sticks (at 30 RPM it slows to 20 % of the top speed, the fundamental of its
        # speed a higher harmonic), and the period is about the first torsional period:
        # the slip is a torsional wave, faster than the winding-up of the string at the top
        # speed (Aarsnes & Shor's stick time 2 (tau_max - tau_k) / (k Omega), 13 s here)
        assert omega.min() < 0.05 * rpm * np.pi / 30
        f1 = float(model.reduced_model.modes.frequencies_of("torsional")[0])
        assert 0.7 * f1 < s["fundamental_frequency_hz"] < 1.3 * f1


def test_drilling_in_a_deviated_well_runs_with_the_bit_rock_law():
    cfg = with_overrides(S_WELL, ['operation.initial_rotation="steady"'])
    r = dst.simulate(cfg, t_end=2.0)
    s = r.summary
    assert r.status == "ok", s["status_reason"]
    assert s["mean_rop_m_s"] > 0 and s["mean_weight_on_bit_n"] > 0
    # the bit's torque adds to the friction's at the surface
    assert s["surface_torque_mean_n_m"] > s["torque_drag_surface_torque_n_m"]


def test_the_full_model_still_refuses_a_deviated_well_and_initial_rotation_needs_friction(
        tmp_path, capsys):
    rc = main(["-q", "simulate", "--model", "full", "--config",
               str(EXAMPLES / "s_shaped_well.toml"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "vertical well only" in err
    rc = main(["-q", "simulate", "--set", 'operation.initial_rotation="rest"', "--out",
               str(tmp_path / "p")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "operation.initial_rotation" in err


@pytest.mark.parametrize("controller", ["stiff-pi", "soft-torque"])
def test_a_top_drive_turns_a_deviated_string_at_the_torque_and_drag_torque(controller):
    cfg = with_overrides(S_WELL, [*CONSTANT, "operation.off_bottom=true",
                                  'operation.initial_rotation="steady"'])
    r = dst.simulate(cfg, t_end=2.0, top_drive=controller)
    s = r.summary
    assert r.status == "ok" and s["controller"] == controller
    # the motor holds the set point and gives the friction torque (+ 0.2 %: the damping of
    # the rigid rotation; the top drive's own inertia turns steadily)
    assert s["top_speed_max_rad_s"] - s["top_speed_min_rad_s"] < 1e-6
    assert s["surface_torque_mean_n_m"] == pytest.approx(s["torque_drag_surface_torque_n_m"],
                                                         rel=3e-3)
    assert s["motor_torque_mean_n_m"] == pytest.approx(s["surface_torque_mean_n_m"], rel=3e-3)


@pytest.mark.slow
def test_simulate_off_bottom_from_the_command_line(tmp_path, capsys):
    import json

    import xarray as xr

    out = tmp_path / "off"
    rc = main(["-q", "simulate", "--config", str(EXAMPLES / "s_shaped_well.toml"),
               "--off-bottom", "--set", 'operation.initial_rotation="steady"', "--t-end",
               "1", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["off_bottom"] and s["fc_n"] == 0.0 and s["surface_torque_max_n_m"] > 16e3
    with xr.open_dataset(out / "response.nc") as ds:
        assert ds["surface_torque"].attrs["units"] == "N m"


def test_the_friction_factor_is_gamma_of_mean_one_and_the_given_dispersion():
    from drillstring.stochastic.uncertainty import friction_factor

    rng = np.random.default_rng(3)
    x = np.array([friction_factor(0.2, rng) for _ in range(20000)])
    assert x.min() > 0 and x.mean() == pytest.approx(1.0, abs=5e-3)
    assert x.std() / x.mean() == pytest.approx(0.2, rel=3e-2)
    assert friction_factor(0.0, rng) == 1.0


def test_montecarlo_on_a_deviated_well_with_random_friction(tmp_path):
    import xarray as xr

    cfg = with_overrides(S_WELL, ['operation.initial_rotation="steady"',
                                  "simulation.t_end=0.6", "simulation.window=[0.3, 0.6]"])
    store = tmp_path / "mc.zarr"
    mc = dst.monte_carlo(cfg, samples=2, delta_friction=0.3, out=store, workers=1, seed=4)
    assert mc.done == 2
    with xr.open_zarr(store) as ds:
        tob = ds["torque_on_bit"].values
        det = ds["deterministic_torque_on_bit"].values
    # each realisation its own friction: the bit's torque differs from the deterministic one
    assert np.all(np.isfinite(tob)) and not np.allclose(tob[0], det)
    assert not np.allclose(tob[0], tob[1])
    with pytest.raises(dst.ConfigError, match="delta_friction"):
        dst.monte_carlo(samples=1, delta_friction=0.3, out=tmp_path / "v.zarr", workers=1)


def test_the_steps_friction_jacobian_is_the_finite_difference_one():
    """The projection of the step (kernels/along_string_loads.py: the nodes' speeds column by
    column, the symmetric P^T D P assembled from the rows of P, the nodes without a normal
    force left out) against central differences of the projected loads."""
    from drillstring.dynamics.kernels import along_string, along_string_loads
    from drillstring.interactions.top import controller

    rng = np.random.default_rng(7)
    n, m = 6, 9
    normal = rng.uniform(1e3, 8e3, m)
    normal[[2, 5]] = 0.0
    model = along_string.bundle(
        np.eye(n), np.zeros((n, n)), np.eye(n), np.zeros(n), rng.normal(size=n),
        rng.normal(size=n), rng.normal(size=(m, n)) * 1e-2, rng.normal(size=(m, n)) * 1e-2,
        normal, rng.uniform(0.06, 0.09, m), np.full(m, 0.25), np.full(m, 0.35), 1e-3, 0.05,
        1.0, np.zeros(n), 2.0, 0.0, np.zeros(12), controller.controller_constants(
            0.0, 0.0, 0.0, 1.0, 1.0, 0.0), False)
    assert model.normal.size == m - 2
    v = rng.normal(size=n) * 0.5

    def loads(x):
        rhs = np.zeros(n)
        along_string_loads.loads(model, x, False, rhs, np.zeros((n, n)), 0.0)
        return rhs

    jac = np.zeros((n, n))
    along_string_loads.loads(model, v, False, np.zeros(n), jac, 1.0)
    h = 1e-7
    num = np.column_stack([(loads(v + h * e) - loads(v - h * e)) / (2 * h) for e in np.eye(n)])
    np.testing.assert_allclose(-jac, num, rtol=1e-5, atol=1e-6 * np.abs(num).max())
