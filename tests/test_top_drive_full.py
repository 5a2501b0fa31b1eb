"""The top drive and its speed controllers in the full 3D model (issue 15; docs/top-drive.md).

References: the imposed-speed run of the full model (a very stiff controller must reproduce
it); the energy balance of the reduced model on [Phi r] (motor work = bit work + dissipation +
change of stored energy, computed here from the stored response and the reduced matrices, for
the linear structure without wall contact, where the stored energy is the quadratic form of
the matrices); a motor torque limit below the bit's torque (a clean stall).  A small basis
(20 lateral, 2 torsional, 2 axial modes) and a few seconds keep the runs short.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr

import drillstring
from drillstring.cli import main
from drillstring.config import Config, with_overrides
from drillstring.dynamics.full import FullString

SMALL = ["simulation.modes.lateral=20", "simulation.modes.torsional=2",
         "simulation.modes.axial=2"]
TINY = [*SMALL, "simulation.t_end=4.0", "simulation.window=[2.0, 4.0]"]
SET_POINT = 2 * math.pi * Config().operation.top_speed_hz     # the thesis case: ~50 RPM
VERY_STIFF = ['top_drive.controller="stiff-pi"', "top_drive.proportional_gain=1e8",
              "top_drive.integral_gain=1e9", "top_drive.max_torque=1e7"]


def _stiff_against_imposed(overrides, t_end=None):
    imposed = drillstring.simulate(with_overrides(Config(), overrides), model="full",
                                   t_end=t_end)
    with pytest.warns(drillstring.ImplausibleWarning):      # the gains are beyond any rig's
        stiff = drillstring.simulate(with_overrides(Config(), [*overrides, *VERY_STIFF]),
                                     model="full", t_end=t_end, allow_implausible=True)
    return imposed, stiff


def _assert_same_measures(imposed, stiff):
    a, b = imposed.summary, stiff.summary
    assert a["status"] == b["status"] == "ok"
    for key in ("mean_rop_m_s", "stick_slip_field_index", "fundamental_frequency_hz",
                "surface_torque_mean_n_m"):
        assert b[key] == pytest.approx(a[key], rel=0.01), key
    assert (a["controller"], b["controller"]) == ("imposed", "stiff-pi")
    speed = stiff.dataset["top_drive_speed"].values
    assert np.abs(speed / SET_POINT - 1).max() < 0.01


def test_a_very_stiff_controller_reproduces_the_imposed_full_model():
    # measured: the measures agree to 1e-4, the top speed within 0.2 % of the set point
    _assert_same_measures(*_stiff_against_imposed(TINY))


@pytest.mark.slow
def test_a_very_stiff_controller_reproduces_the_imposed_reference_case():
    # the full model's reference basis (166 modes), 20 s, window 12-20 s
    _assert_same_measures(*_stiff_against_imposed([], t_end=20.0))


@pytest.mark.parametrize("controller", ["soft-torque", "z-torque"])
def test_energy_balance_of_the_full_model_with_a_top_drive(controller):
    """d/dt (1/2 w^T M_B w + 1/2 q^T K_B q) = tau_m omega_td + t_bit omega_bit
    + (f_bit + f_c) u_dot_bit - w^T C_B w, w = q' + omega_sp e_r, for the linear structure
    without wall contact (the interface forces are then the bit's and the motor's alone),
    integrated by the trapezoidal rule over every step of a window with the motor at work."""
    cfg = with_overrides(Config(), [*SMALL, f'top_drive.controller="{controller}"',
                                    "top_drive.min_torque=-60e3",
                                    "full_model.geometric_nonlinearity=false",
                                    "full_model.wall_contact=false",
                                    "simulation.output_interval=1e-3"])
    model = FullString(cfg)
    ds = model.simulate(t_end=2.0).dataset
    red = model.reduced_model.integrated
    t = ds["time"].values
    w = t >= 0.5
    q, v = ds["q"].values[w], ds["q_dot"].values[w].copy()
    v[:, -1] += red.top_speed
    stored = 0.5 * np.einsum("ti,ij,tj->t", v, red.mass, v) \
        + 0.5 * np.einsum("ti,ij,tj->t", q, red.stiffness, q)
    motor = ds["motor_torque"].values[w] * ds["top_drive_speed"].values[w]
    bit = (-ds["torque_on_bit"].values[w] * ds["bit_speed"].values[w]
           + (-ds["weight_on_bit"].values[w] + red.static_bit_force) * ds["rop"].values[w])
    dissipation = np.einsum("ti,ij,tj->t", v, red.damping, v)
    tw = t[w]
    motor_work = np.trapezoid(np.abs(motor), tw)
    balance = (np.trapezoid(motor + bit - dissipation, tw) - (stored[-1] - stored[0]))
    assert motor_work > 1e3                       # the motor does work in the window
    # the trapezoidal rule against the scheme's own balance at dt = 1e-3 s: measured 1e-7
    # (SoftTorque) and 1e-6 (Z-Torque) of the motor work
    assert abs(balance) < 1e-5 * motor_work


def test_a_torque_limit_below_the_bit_torque_stalls_the_top_drive():
    # the bit needs ~8 kN m at ~50 RPM: a 1 kN m motor cannot turn the string, whose twist
    # then turns the drive (tau_min = 0: it cannot brake) slowly backwards
    cfg = with_overrides(Config(), [*SMALL, 'top_drive.controller="stiff-pi"',
                                    "top_drive.max_torque=1000.0"])
    r = drillstring.simulate(cfg, model="full", t_end=6.0)
    ds, s = r.dataset, r.summary
    for name in ("top_drive_speed", "motor_torque", "surface_torque", "bit_speed", "q"):
        assert np.isfinite(ds[name].values).all(), name
    assert ds["motor_torque"].values.max() <= 1000.0
    assert r.status == "top-drive-stalled" and "below 10 % of the set point" in \
        s["status_reason"]
    assert s["controller"] == "stiff-pi" and s["top_drive_stalled"] is True
    assert s["motor_saturated_fraction"] == pytest.approx(1.0)
    assert abs(ds["top_drive_speed"].values[-1]) < 0.1 * SET_POINT


def test_sweep_runs_the_full_model_with_a_top_drive(tmp_path, capsys):
    sets = [a for o in [*SMALL, "simulation.window=[1.0, 2.0]"] for a in ("--set", o)]
    assert main(["-q", "sweep", "--model", "full", "--top-drive", "stiff-pi", *sets,
                 "--t-end", "2", "--workers", "1", "--json", "--out", str(tmp_path)]) == 0
    rec = json.loads(capsys.readouterr().out)["records"][0]
    assert rec["status"] == "ok" and rec["mean_rop_m_s"] > 0
    assert 'controller = "stiff-pi"' in (tmp_path / "config.toml").read_text()


@pytest.mark.slow
def test_simulate_full_writes_the_top_of_the_string(tmp_path, capsys):
    sets = [a for o in SMALL for a in ("--set", o)]
    assert main(["simulate", "--model", "full", "--top-drive", "soft-torque", "--t-end", "2",
                 *sets, "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["controller"] == "soft-torque"
    for key in ("surface_torque_mean_n_m", "surface_torque_max_n_m", "top_speed_min_rad_s",
                "top_speed_max_rad_s", "motor_torque_mean_n_m"):
        assert math.isfinite(s[key]), key
    with xr.open_dataset(tmp_path / "response.nc") as ds:
        assert {"top_drive_speed", "motor_torque", "surface_torque"} <= set(ds.data_vars)
        assert ds.attrs["top_drive_controller"] == "soft-torque"
    assert (tmp_path / "top_and_bit_speed.png").is_file()
    assert (tmp_path / "surface_torque.png").is_file()


def test_monte_carlo_of_the_full_model_runs_a_top_drive(tmp_path):
    # the random matrices are the string's (on [Phi]); the top drive is added to each
    cfg = with_overrides(Config(), [*SMALL, "simulation.t_end=2.0",
                                    "simulation.window=[1.0, 2.0]"])
    mc = drillstring.monte_carlo(cfg, model="full", top_drive="soft-torque", samples=2,
                                 delta_bitrock=0.02, delta_stiffness=0.01, delta_mass=0.01,
                                 seed=1, out=tmp_path / "mc.zarr", workers=1)
    assert (mc.done, mc.failed) == (2, 0)
    rop = mc.dataset["mean_rop_m_s"].values
    assert np.isfinite(rop).all() and rop[0] != rop[1]
