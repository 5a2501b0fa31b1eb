"""The top drive and its speed controllers (issue 15; docs/top-drive.md).

References: the analytic reflection coefficient of a PI top drive (SoftTorque tuning: zero at
f_c); the imposed-speed run of the thesis (a very stiff controller must reproduce it); the
energy balance of the extended model (motor work = bit work + dissipation + change of stored
energy, computed here from the stored response and the reduced matrices); a motor torque limit
below the bit's torque; the exactness of Newton's Jacobian through its iteration count.
"""

import math

import numpy as np
import pytest

import drillstring
from drillstring.cli import main
from drillstring.config import ConfigError, TopDrive, axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.interactions.top.reflection import reflection_coefficient, top_impedance
from drillstring.interactions.top.tuning import controller_gains, torsional_impedance
from drillstring.post.measures import fundamental_frequency
from drillstring.post.top_drive import top_drive_status

ZETA = 312.0       # about the impedance of the Table 4.1 drill pipe, N m s
F_C = 0.4          # Hz


def _config(controller: str, *more: str):
    return with_overrides(axial_torsional_config(), [f'top_drive.controller="{controller}"',
                                                     *more])


# ------------------------------------------------------------------ tuning and reflection

def test_impedance_of_the_table_4_1_drill_pipe():
    # J sqrt(G rho) of the 120/95 mm pipe, written out: pi/32 (D^4 - d^4) sqrt(G rho)
    j = math.pi / 32 * (0.12**4 - 0.095**4)
    m = AxialTorsionalString(axial_torsional_config()).mesh
    zeta = torsional_impedance(float(m.polar_inertia[0]), m.shear_modulus, m.density)
    assert zeta == pytest.approx(j * math.sqrt(m.shear_modulus * m.density), rel=1e-12)


def test_soft_torque_reflects_nothing_at_the_tuning_frequency():
    g = controller_gains(TopDrive(controller="soft-torque"), ZETA, F_C)
    assert g.proportional == ZETA and g.integral == pytest.approx((2 * math.pi * F_C)**2 * 2900)
    # analytic: I s + K_i / s = 0 at s = i 2 pi f_c, so C = K_p = zeta and R = 0
    assert top_impedance(g, np.array([F_C]))[0] == pytest.approx(ZETA, rel=1e-12)
    assert reflection_coefficient(g, np.array([F_C]))[0] < 1e-12
    # away from f_c the top reflects again
    assert reflection_coefficient(g, np.array([0.1 * F_C, 10 * F_C])).min() > 0.5


def test_a_stiff_controller_reflects_nearly_everything():
    g = controller_gains(TopDrive(controller="stiff-pi"), ZETA, F_C)
    assert g.proportional == pytest.approx(100 * ZETA) and g.integral == pytest.approx(5 * 2900)
    f = np.linspace(0.05, 5.0, 200)
    assert reflection_coefficient(g, f).min() > 0.97     # |C| >= 100 zeta: R >= 99/101


def test_z_torque_matches_the_string_in_its_band():
    g = controller_gains(TopDrive(controller="z-torque"), ZETA, F_C)
    assert g.torque_feedback == pytest.approx(1 / ZETA)
    # (P + I s) / (1 + P Z H) -> zeta where P >> I |s|, |H| ~ 1 (0.1 to 1 Hz): R small
    assert reflection_coefficient(g, np.array([0.2, 0.4])).max() < 0.1


def test_configured_gains_replace_the_rules():
    top = TopDrive(controller="soft-torque", proportional_gain=500.0, integral_gain=7e3,
                   tuning_frequency_hz=0.3)
    g = controller_gains(top, ZETA, F_C)
    assert (g.proportional, g.integral, g.tuning_frequency_hz) == (500.0, 7e3, 0.3)


# ------------------------------------------------------------------ dynamics

def test_a_very_stiff_controller_reproduces_the_imposed_speed():
    imposed = drillstring.simulate(t_end=30.0)
    stiff = drillstring.simulate(_config("stiff-pi", "top_drive.proportional_gain=1e8",
                                         "top_drive.integral_gain=1e9",
                                         "top_drive.max_torque=1e7"),
                                 t_end=30.0, allow_implausible=True)
    a, b = imposed.summary, stiff.summary
    for key in ("mean_rop_m_s", "stick_slip_factor", "fundamental_frequency_hz"):
        assert b[key] == pytest.approx(a[key], rel=0.01), key
    speed = stiff.dataset["top_drive_speed"].values
    assert np.abs(speed / (2 * math.pi * 100 / 60) - 1).max() < 0.01


@pytest.mark.parametrize("controller", ["soft-torque", "z-torque"])
def test_energy_balance_over_a_window(controller):
    """d/dt (1/2 w^T M_B w + 1/2 q^T K_B q) = tau_m omega_td + t_bit omega_bit
    + (f_bit + f_c) u_dot_bit - w^T C_B w, w = q' + omega_sp e_r (dynamics/top_drive.py):
    integrated by the trapezoidal rule over every step of a window with the motor at work."""
    cfg = _config(controller, "simulation.output_interval=1e-3")
    model = AxialTorsionalString(cfg)
    ds = model.simulate(t_end=4.0).dataset
    red = model._top_drive(model.reduced_model).reduced
    t = ds["time"].values
    w = (t >= 1.0) & (t <= 4.0)
    q, v = ds["q"].values[w], ds["q_dot"].values[w].copy()
    v[:, -1] += red.top_speed
    stored = 0.5 * np.einsum("ti,ij,tj->t", v, red.mass, v) \
        + 0.5 * np.einsum("ti,ij,tj->t", q, red.stiffness, q)
    motor = ds["motor_torque"].values[w] * ds["top_drive_speed"].values[w]
    bit = (-ds["torque_on_bit"].values[w] * ds["bit_speed"].values[w]
           + (-ds["weight_on_bit"].values[w] + red.static_bit_force) * ds["rop"].values[w])
    dissipation = np.einsum("ti,ij,tj->t", v, red.damping, v)
    tw = t[w]
    motor_work = np.trapezoid(motor, tw)
    balance = motor_work + np.trapezoid(bit - dissipation, tw) - (stored[-1] - stored[0])
    assert motor_work > 1e4                       # the motor does work in the window
    # the trapezoidal rule against the scheme's own balance: second order in dt = 1e-3 s
    # over oscillations of ~0.4 Hz, measured 1e-7 of the motor work
    assert abs(balance) < 1e-5 * motor_work


def test_a_torque_limit_below_the_bit_torque_stalls_the_top_drive_cleanly():
    r = drillstring.simulate(_config("stiff-pi", "top_drive.max_torque=1000.0"), t_end=20.0)
    ds = r.dataset
    for name in ("top_drive_speed", "motor_torque", "surface_torque", "bit_speed"):
        assert np.isfinite(ds[name].values).all(), name
    assert ds["motor_torque"].values.max() <= 1000.0
    s = r.summary
    assert s["top_drive_stalled"] is True
    assert r.status == "top-drive-stalled" and "below 10 % of the set point" in s["status_reason"]
    assert s["motor_saturated_fraction"] == pytest.approx(1.0)
    assert s["top_speed_max_rad_s"] < 0.1 * 2 * math.pi * 100 / 60


@pytest.mark.parametrize("controller", ["soft-torque", "z-torque"])
def test_newton_keeps_two_iterations_a_step(controller):
    # an exact Jacobian of the condensed 3x3 system: as few iterations as the imposed case
    imposed = drillstring.simulate(t_end=10.0).dataset.attrs["iterations"]
    r = drillstring.simulate(_config(controller), t_end=10.0)
    assert r.dataset.attrs["step_halvings"] == 0
    assert r.dataset.attrs["iterations"] <= 1.05 * imposed


def test_a_four_quadrant_z_torque_drive_removes_the_stick_slip():
    # the Table 4.1 case sticks and slips under the imposed speed (factor > 1)
    r = drillstring.simulate(_config("z-torque", "top_drive.min_torque=-60e3"), t_end=60.0)
    assert r.summary["stick_slip_factor"] < 0.05
    assert r.summary["top_speed_min_rad_s"] > 0.8 * 2 * math.pi * 100 / 60
    # a steady rotation is a good result: status ok, no fundamental frequency, and why
    assert r.status == "ok" and r.summary["fundamental_frequency_hz"] is None
    assert r.summary["fundamental_frequency_reason"].startswith("steady rotation")


def test_the_fundamental_of_a_steady_rotation_is_none_with_its_reason():
    t = np.arange(40001) * 1e-3
    # a decaying ripple of 0.1 % on a constant speed (the transient of a settled string)
    ripple = 10.0 + 0.01 * np.exp(-0.05 * t) * np.sin(2 * np.pi * 0.9 * t)
    f, why = fundamental_frequency(t, ripple, 20.0, 40.0)
    assert f is None and "steady rotation" in why and "no fundamental" in why
    f, why = fundamental_frequency(t, np.full(t.size, 10.0), 20.0, 40.0)
    assert f is None and why is not None
    # an oscillation of 5 %: its frequency (analytic), no reason
    f, why = fundamental_frequency(t, 10.0 + 0.5 * np.sin(2 * np.pi * 0.25 * t), 20.0, 40.0)
    assert why is None and f == pytest.approx(0.25, rel=1e-3)
    # an oscillating speed without a clear peak (here at Nyquist, the band's edge) stays
    # undefined (measures-undefined)
    with pytest.raises(ValueError, match="edge of the band"):
        fundamental_frequency(t, 10.0 + (-1.0) ** np.arange(t.size), 20.0, 40.0)


def test_the_top_drive_status_names_a_runaway_and_a_stall():
    t = np.linspace(0.0, 10.0, 101)
    w, sp = (5.0, 10.0), 10.0
    assert top_drive_status(t, None, w, sp) == ("ok", None)
    assert top_drive_status(t, np.full(t.size, 1.45 * sp), w, sp) == ("ok", None)
    for factor in (1.55, 0.45):
        status, why = top_drive_status(t, np.full(t.size, factor * sp), w, sp)
        assert status == "top-drive-runaway" and "outside the band" in why
    early = np.where(t < 4.0, 10 * sp, sp)       # before the window: not counted
    assert top_drive_status(t, early, w, sp) == ("ok", None)
    assert top_drive_status(t, np.full(t.size, 0.05 * sp), w, sp)[0] == "top-drive-stalled"


def test_a_z_torque_drive_that_cannot_brake_runs_away_in_the_status():
    # tau_min = 0: the Table 4.1 case at 100 RPM runs away to ~5 times the set point
    r = drillstring.simulate(_config("z-torque"), t_end=20.0)
    assert r.status == "top-drive-runaway"
    assert "outside the band +-50 % of the set point 100 RPM" in r.summary["status_reason"]
    assert r.summary["top_speed_max_rad_s"] > 3 * 2 * math.pi * 100 / 60
    # the map names it alike, and a steady rotation there is ok without a fundamental
    from drillstring.studies.top_drive_map import map_point
    base = axial_torsional_config()
    runaway = map_point(base, "z-torque", 100.0, 20.0, (12.0, 20.0))
    assert runaway["status"] == "top-drive-runaway" and "outside the band" in runaway["error"]
    steady = map_point(with_overrides(base, ["top_drive.min_torque=-60e3"]), "z-torque", 120.0,
                       60.0, (40.0, 60.0))
    assert steady["status"] == "ok" and steady["fundamental_frequency_hz"] is None
    assert steady["fundamental_frequency_reason"].startswith("steady rotation")


# ------------------------------------------------------------------ inputs

@pytest.mark.parametrize("setting", ["top_drive.inertia=-1.0", "top_drive.integral_gain=-3.0",
                                     "top_drive.proportional_gain=-1.0",
                                     'top_drive.controller="pid"'])
def test_bad_top_drive_input_is_one_line_exit_2(setting, capsys, tmp_path):
    assert main(["simulate", "--set", setting, "--t-end", "1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "top_drive." in err


def test_simulate_writes_the_top_of_the_string(tmp_path, capsys):
    assert main(["simulate", "--top-drive", "soft-torque", "--t-end", "10", "--out",
                 str(tmp_path)]) == 0
    import json

    import xarray as xr
    s = json.loads((tmp_path / "summary.json").read_text())
    for key in ("surface_torque_mean_n_m", "surface_torque_max_n_m", "top_speed_min_rad_s",
                "top_speed_max_rad_s"):
        assert math.isfinite(s[key]), key
    assert s["controller"] == "soft-torque"
    with xr.open_dataset(tmp_path / "response.nc") as ds:
        assert {"top_drive_speed", "motor_torque", "surface_torque"} <= set(ds.data_vars)
    assert (tmp_path / "top_and_bit_speed.png").is_file()
    assert (tmp_path / "surface_torque.png").is_file()


# ------------------------------------------------------------------ the analyses accept it

SHORT = ["simulation.t_end=12.0", "simulation.window=[6.0, 12.0]"]


def test_monte_carlo_runs_a_top_drive_with_random_matrices(tmp_path):
    # the stochastic layer randomises the string's reduced matrices; the top drive is added
    # on top of each realisation (dynamics/top_drive.py)
    cfg = _config("soft-torque", *SHORT)
    mc = drillstring.monte_carlo(cfg, samples=2, delta_bitrock=0.02, delta_stiffness=0.01,
                                 delta_mass=0.01, seed=1, out=tmp_path / "mc.zarr", workers=1)
    assert (mc.done, mc.failed) == (2, 0)
    rop = mc.dataset["mean_rop_m_s"].values
    assert np.isfinite(rop).all() and rop[0] != rop[1]


def test_the_deterministic_optimisation_runs_a_top_drive():
    res = drillstring.optimize(_config("stiff-pi", *SHORT), rpm=[90, 110], fc=[100e3],
                               workers=1)
    assert [g.rpm for g in res.grid] == [90, 110]
    assert all(np.isfinite(g.J_m_s) and np.isfinite(g.stick_slip) for g in res.grid)


def test_the_map_compares_the_controllers(tmp_path):
    r = drillstring.top_drive_map(_config("imposed", *SHORT), rpm=[80.0],
                                  controllers=["imposed", "soft-torque"])
    assert sorted(r.operating_point) == ["imposed", "soft-torque"]
    assert {x["rpm"] for x in r.records} == {80.0, 100.0}      # the map and the point
    imposed = r.operating_point["imposed"]
    assert imposed["top_speed_min_rad_s"] == imposed["top_speed_max_rad_s"]
    assert r.reflection["imposed"].max() == 1.0 and r.reflection["soft-torque"].min() < 0.01
    names = {p.name for p in r.save(tmp_path)}
    assert {"top_drive_map.json", "stick_slip_map.png", "reflection.png"} <= names
    with pytest.raises(ConfigError, match="controllers"):
        drillstring.top_drive_map(controllers=["pid"])


# ------------------------------------------------------------------ --top-drive on the analyses

SHORT_SET = ["--set", "simulation.t_end=12.0", "--set", "simulation.window=[6.0, 12.0]"]


@pytest.mark.parametrize("command", [["montecarlo", "--samples", "2"],
                                     ["optimize", "--deterministic"],
                                     ["sweep", "--set", "operation.static_bit_force=1e5"]])
def test_an_unknown_top_drive_is_one_line_exit_2(command, capsys, tmp_path):
    with pytest.raises(SystemExit) as exit_:        # argparse's choices
        main(["-q", *command, "--top-drive", "pid", "--out", str(tmp_path / "o")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--top-drive" in err and "'pid'" in err


def test_montecarlo_takes_the_top_drive(tmp_path, capsys):
    from drillstring.config import Config
    from drillstring.stochastic.store import FAILURES, TOP_DRIVE_OFF, open_store
    store = tmp_path / "mc.zarr"
    assert main(["-q", "montecarlo", "--samples", "2", "--top-drive", "soft-torque",
                 "--delta-bitrock", "0.02", "--workers", "1", *SHORT_SET,
                 "--out", str(store)]) == 0
    with open_store(store) as ds:
        assert Config.from_toml(ds.attrs["config"]).top_drive.controller == "soft-torque"
        assert np.isfinite(ds["mean_rop_m_s"].values).all()
    # a realisation whose top drive runs away is no drilling: failed, with its reason
    cfg = _config("z-torque", "simulation.t_end=20.0", "simulation.window=[12.0, 20.0]")
    mc = drillstring.monte_carlo(cfg, samples=1, out=tmp_path / "runaway.zarr", workers=1)
    assert (mc.done, mc.failed) == (0, 1)
    assert mc.statistics().excluded == {FAILURES[TOP_DRIVE_OFF]: 1}


def test_optimize_takes_the_top_drive_and_rejects_a_runaway(tmp_path, capsys):
    import json
    assert main(["-q", "optimize", "--deterministic", "--top-drive", "z-torque", "--rpm", "100",
                 "--fc", "100e3", "--workers", "1", "--set", "simulation.t_end=20.0",
                 "--set", "simulation.window=[12.0, 20.0]", "--json",
                 "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    point = out["grid"][0]
    assert point["error"].startswith("top-drive-runaway") and not point["feasible"]
    assert out["optimum"] is None


def test_sweep_takes_the_top_drive(tmp_path, capsys):
    import json
    assert main(["-q", "sweep", "--model", "axial-torsional", "--top-drive", "stiff-pi",
                 "--set", "operation.static_bit_force=1e5", "--t-end", "12", "--workers", "1",
                 "--json", "--out", str(tmp_path)]) == 0
    rec = json.loads(capsys.readouterr().out)["records"][0]
    assert rec["status"] == "ok" and rec["mean_rop_m_s"] > 0
    assert 'controller = "stiff-pi"' in (tmp_path / "config.toml").read_text()


def test_the_map_table_shows_no_rate_of_penetration_off_bottom():
    """Off bottom the bit's axial creep is not a rate of penetration: the operating-point
    table shows '-' there, and the ROP in m/h on bottom."""
    from drillstring.api.top_drive import TopDriveMapResult

    record = {"controller": "imposed", "rpm": 60.0, "status": "ok", "stick_slip_factor": 0.5,
              "mean_rop_m_s": -1e-6, "surface_torque_mean_n_m": 17e3,
              "surface_torque_max_n_m": 18e3, "top_speed_min_rad_s": 2 * math.pi,
              "top_speed_max_rad_s": 2 * math.pi}
    lines = {}
    for off in (False, True):
        cfg = with_overrides(axial_torsional_config(), [f"operation.off_bottom={str(off).lower()}"])
        result = TopDriveMapResult(cfg, [record], 60.0, (60.0, 100.0), np.zeros(1), {}, {})
        lines[off] = result.text().splitlines()[-1].split()
    assert lines[False][2] == "-0.00" and lines[True][2] == "-"
