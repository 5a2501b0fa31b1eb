"""Soft-string torque and drag (Johancsik, Friesen & Dawson 1984): the vertical well, the
closed forms of a straight inclined hole and of a constant-curvature arc, an independent
integration of a smooth 3D well (convergence with the survey spacing and the step), the
minimum-curvature geometry, and bad input in one line with exit status 2."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import drillstring as dst
from drillstring.cli import main
from drillstring.config import Config, ConfigError, Section, with_overrides
from drillstring.fem.torque_drag import (
    FrictionProfile,
    LoadCase,
    StringSections,
    load_cases,
    run_in_hole,
    soft_string,
)
from drillstring.fem.trajectory import WellPath

THESIS = dst.thesis_config()
S_WELL = ("trajectory.survey=[[0, 0, 0], [300, 0, 0], [900, 60, 45], [1100, 60, 45], "
          "[1600, 20, 60]]")


def _one_section(length: float, weight: float, radius: float = 0.1) -> StringSections:
    return StringSections(top=np.zeros(1), length=length, weight=np.array([weight]),
                          radius=np.array([radius]))


def test_buoyed_weight_is_steel_minus_mud_times_the_area():
    # by hand: (rho_s - rho_f) g pi/4 (Do^2 - Di^2) L per section of Appendix F
    expected = sum((7850.0 - 1200.0) * 9.81 * math.pi / 4 * (do**2 - di**2) * length
                   for length, do, di in ((1400.0, 0.127, 0.095), (200.0, 0.2286, 0.0762)))
    assert StringSections.of_config(THESIS).buoyed_weight == pytest.approx(expected, rel=1e-14)


def test_vertical_well_hook_loads_are_the_buoyed_weight_less_the_wob_and_torque_the_tob():
    r = dst.torque_drag(THESIS, wob=80e3, tob=4e3, depths=4)
    weight = r.buoyed_weight_n
    for hook in (r.pickup_hookload_n, r.slackoff_hookload_n, r.rotating_hookload_n):
        assert hook == pytest.approx(weight, rel=1e-12)
    assert r.drilling_hookload_n == pytest.approx(weight - 80e3, rel=1e-12)
    assert r.rotating_surface_torque_n_m == 0.0
    assert r.drilling_surface_torque_n_m == pytest.approx(4e3, rel=1e-12)
    assert r.vertical and r.bit_tvd_m == pytest.approx(1600.0)
    # running in: the hook load is the weight of the string in the hole, any friction
    b = r.broomstick
    assert np.allclose(b.pickup_hookload_n, b.slackoff_hookload_n, rtol=1e-12)
    assert b.pickup_hookload_n[-1][-1] == pytest.approx(weight, rel=1e-12)


@pytest.mark.parametrize("inclination_deg", [30.0, 60.0, 90.0])
def test_straight_inclined_hole_matches_the_closed_forms(inclination_deg):
    # T(top) = w L (cos theta +- mu sin theta), torque = mu w L sin theta r
    L, w, r, mu = 2000.0, 300.0, 0.08, 0.3
    th = math.radians(inclination_deg)
    well = WellPath.from_survey([[0.0, inclination_deg, 40.0], [L, inclination_deg, 40.0]],
                                  L)
    sol = soft_string(well, _one_section(L, w, r), FrictionProfile.uniform(mu),
                      load_cases(0.0, 0.0), step=50.0)
    top = sol.tension[:, 0]
    assert top[0] == pytest.approx(w * L * (math.cos(th) + mu * math.sin(th)), rel=1e-12)
    assert top[1] == pytest.approx(w * L * (math.cos(th) - mu * math.sin(th)), abs=1e-6)
    assert top[2] == pytest.approx(w * L * math.cos(th), abs=1e-6)
    assert sol.torque[2, 0] == pytest.approx(mu * w * L * math.sin(th) * r, rel=1e-12)
    assert np.allclose(sol.normal_force, w * math.sin(th), rtol=1e-12)


def _arc_tension(theta, theta_b, t_b, w, q, mu, sigma_eff):
    """The soft-string ODE on an arc theta(s) = theta_0 + q s in a vertical plane with
    N = eps (T q - w sin theta) of one sign: dT/dtheta + s' mu T = w (-cos + s' mu sin)/q
    with s' = sigma eps; T = T_p + (T_b - T_p(theta_b)) exp(s' mu (theta_b - theta)),
    T_p = -w (2 s' mu cos theta + (1 - mu^2) sin theta) / (q (1 + mu^2))."""
    def tp(t):
        return -w * (2 * sigma_eff * mu * np.cos(t) + (1 - mu**2) * np.sin(t)) / (
            q * (1 + mu**2))
    return tp(theta) + (t_b - tp(theta_b)) * np.exp(sigma_eff * mu * (theta_b - theta))


# (top and bottom inclination, deg; tension at the bit, N; which side of the hole N is on)
ARCS = [((30.0, 80.0), 300e3, 1.0),     # build, tension-dominated: on the high side
        ((80.0, 30.0), 50e3, -1.0),     # drop: tension and weight both to the low side
        ((30.0, 45.0), 0.0, -1.0)]      # slow build, weight-dominated: the low side


@pytest.mark.parametrize("angles, t_bit, side", ARCS)
@pytest.mark.parametrize("sigma", [1.0, -1.0])
def test_constant_curvature_arc_matches_the_analytic_soft_string_solution(angles, t_bit, side,
                                                                          sigma):
    L, w, mu = 600.0, 400.0, 0.25
    well = WellPath.from_survey([[0.0, angles[0], 0.0], [L, angles[1], 0.0]], L)
    case = LoadCase("x", sigma, False, t_bit)
    sol = soft_string(well, _one_section(L, w), FrictionProfile.uniform(mu), [case], step=2.0)
    q = math.radians(angles[1] - angles[0]) / L
    theta = np.radians(angles[0]) + q * sol.md
    # the branch of the closed form holds where N keeps one sign along the arc
    assert np.all(side * (sol.tension[0] * q - w * np.sin(theta)) > 0)
    exact = _arc_tension(theta, theta[-1], t_bit, w, q, mu, sigma * side)
    assert np.max(np.abs(sol.tension[0] - exact)) < 1e-8 * np.max(np.abs(exact))


def test_capstan_without_weight():
    # w = 0: T_top = T_bit exp(mu beta) pulling, T_bit exp(-mu beta) lowering (any plane)
    L, mu, t_bit = 500.0, 0.3, 1e5
    well = WellPath.from_survey([[0.0, 20.0, 10.0], [L, 75.0, 130.0]], L)
    beta = float(well.dogleg[0])
    sol = soft_string(well, _one_section(L, 0.0), FrictionProfile.uniform(mu),
                      [LoadCase("p", 1.0, False, t_bit), LoadCase("s", -1.0, False, t_bit)],
                      step=5.0)
    assert sol.tension[0, 0] == pytest.approx(t_bit * math.exp(mu * beta), rel=1e-10)
    assert sol.tension[1, 0] == pytest.approx(t_bit * math.exp(-mu * beta), rel=1e-10)


def test_minimum_curvature_puts_the_hole_on_a_circular_arc():
    R = 400.0
    L = math.pi / 2 * R
    well = WellPath.from_survey([[0.0, 0.0, 0.0], [L, 90.0, 90.0]], L)
    md = np.linspace(0.0, L, 7)
    angle = md / R
    # a quarter circle turning east: east = R (1 - cos), TVD = R sin
    expected = np.column_stack([np.zeros(7), R * (1 - np.cos(angle)), R * np.sin(angle)])
    assert np.allclose(well.position(md), expected, atol=1e-9)
    assert np.allclose(well.curvature, 1.0 / R, rtol=1e-12)
    assert well.dogleg_severity()[0] == pytest.approx(np.degrees(30.0 / R))
    # the tangent is the derivative of the position, its derivative the curvature vector
    h, m = 1e-4, np.array([123.0])
    t, dt = well.tangent(m)
    assert np.allclose((well.position(m + h) - well.position(m - h)) / (2 * h), t, atol=1e-8)
    assert np.allclose((well.tangent(m + h)[0] - well.tangent(m - h)[0]) / (2 * h), dt,
                       atol=1e-8)


# a smooth 3D well: inclination 0 -> 70 deg along a cosine, azimuth turning 90 deg
S_TOTAL, INC_MAX = 2400.0, math.radians(70.0)


def _inc(s):
    return INC_MAX * (1 - np.cos(np.pi * s / S_TOTAL)) / 2


def _azi(s):
    return np.radians(20.0) + np.radians(90.0) * s / S_TOTAL


def _survey(spacing: float) -> list[list[float]]:
    md = np.linspace(0.0, S_TOTAL, round(S_TOTAL / spacing) + 1)
    return [[m, float(np.degrees(_inc(m))), float(np.degrees(_azi(m)))] for m in md]


def _independent_hook_loads(w: float, mu: float) -> np.ndarray:
    """Johancsik's ODE in the angles, dT/ds = -w cos - sigma mu N with N = sqrt((T sin
    dphi/ds)^2 + (T dtheta/ds - w sin)^2), integrated by scipy (LSODA) on the exact path."""
    def rhs(s, y, sigma):
        th, dth = _inc(s), INC_MAX * np.pi / S_TOTAL * np.sin(np.pi * s / S_TOTAL) / 2
        dph = np.radians(90.0) / S_TOTAL
        n = math.hypot(y[0] * math.sin(th) * dph, y[0] * dth - w * math.sin(th))
        return [-w * math.cos(th) - sigma * mu * n]
    return np.array([solve_ivp(rhs, (S_TOTAL, 0.0), [0.0], args=(sigma,), rtol=1e-11,
                               atol=1e-6).y[0, -1] for sigma in (1.0, -1.0)])


def test_hook_loads_converge_with_the_survey_spacing_to_the_exact_path():
    w, mu = 350.0, 0.3
    exact = _independent_hook_loads(w, mu)
    cases = load_cases(0.0, 0.0)[:2]
    errors = []
    for spacing in (240.0, 120.0, 60.0, 30.0):
        well = WellPath.from_survey(_survey(spacing), S_TOTAL)
        sol = soft_string(well, _one_section(S_TOTAL, w), FrictionProfile.uniform(mu), cases,
                          step=10.0)
        errors.append(np.abs(sol.tension[:, 0] - exact))
    errors = np.array(errors)
    # minimum curvature is second order in the spacing: 4x smaller per halving (measured
    # 3.98 to 4.00); 30 m between stations is within 5e-5 of the exact path
    assert np.all(errors[:-1] / errors[1:] > 3.8), errors
    assert np.all(errors[-1] < 6e-5 * exact), errors


def test_hook_loads_and_torque_converge_with_the_integration_step():
    cfg = with_overrides(THESIS, [S_WELL])
    well, sections = WellPath.of_config(cfg), StringSections.of_config(cfg)
    friction = FrictionProfile.of_config(cfg)
    cases = load_cases(100e3, 5e3)
    reference = soft_string(well, sections, friction, cases, step=1.0)
    ref = np.concatenate([reference.tension[:, 0], reference.torque[2:, 0]])
    errors = []
    for step in (40.0, 20.0, 10.0):
        sol = soft_string(well, sections, friction, cases, step=step)
        errors.append(np.abs(np.concatenate([sol.tension[:, 0], sol.torque[2:, 0]]) - ref))
    errors = np.array(errors)
    # RK4 on a grid through every station and section end: fourth order (16x per halving)
    # here, since N keeps its sign within each step (where it changes sign, |.| has a kink)
    assert np.all(errors[:-1] / errors[1:] > 10.0), errors
    assert np.all(errors[-1] < 1e-5 * np.abs(ref)), errors


def test_friction_intervals_set_mu_by_depth_of_the_hole():
    # an inclined straight hole, mu 0.1 over the top 1000 m and 0.4 below
    cfg = with_overrides(Config(sections=[Section(name="pipe", length=2000.0,
                                                  outer_diameter=0.127, inner_diameter=0.1,
                                                  elements=10)], stabilizers=[]),
                         ["trajectory.survey=[[0, 50, 0], [2000, 50, 0]]",
                          "trajectory.friction_coefficient=0.4",
                          "trajectory.static_friction_coefficient=0.5",
                          "trajectory.friction_intervals=[{top=0.0, bottom=1000.0, "
                          "friction_coefficient=0.1, static_friction_coefficient=0.1}]"])
    r = dst.torque_drag(cfg, tob=0.0, depths=2)
    w = StringSections.of_config(cfg).weight[0]
    th = math.radians(50.0)
    pickup = w * 1000 * (math.cos(th) + 0.1 * math.sin(th)) + w * 1000 * (
        math.cos(th) + 0.4 * math.sin(th))
    assert r.pickup_hookload_n == pytest.approx(pickup, rel=1e-12)


def test_running_in_reaches_the_solution_with_the_bit_at_the_bottom():
    cfg = with_overrides(THESIS, [S_WELL])
    well, sections = WellPath.of_config(cfg), StringSections.of_config(cfg)
    cases = load_cases(0.0, 0.0)[:3]
    full = soft_string(well, sections, FrictionProfile.uniform(0.2), cases, step=5.0)
    hook, torque = run_in_hole(well, sections, np.array([150.0, 800.0, 1600.0]),
                               np.array([0.2]), cases, step=5.0)
    assert np.allclose(hook[-1, 0], full.tension[:, 0], rtol=1e-6)
    assert torque[-1, 0, 2] == pytest.approx(full.torque[2, 0], rel=1e-6)
    # 150 m in the hole: collar only, still vertical there
    w_collar = sections.weight[1]
    assert hook[0, 0] == pytest.approx(np.full(3, 150.0 * w_collar), rel=1e-12)


def test_the_command_prints_the_hook_loads_and_writes_the_figures(tmp_path, capsys):
    rc = main(["-q", "torque-drag", "--set", S_WELL, "--wob", "50e3", "--tob", "3000",
               "--depths", "5", "--json", "--out", str(tmp_path)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("pickup_hookload_n", "slackoff_hookload_n", "rotating_hookload_n",
                "rotating_surface_torque_n_m", "drilling_hookload_n",
                "drilling_surface_torque_n_m"):
        assert isinstance(out[key], float)
    assert out["pickup_hookload_n"] > out["rotating_hookload_n"] > out["slackoff_hookload_n"]
    assert out["drilling_hookload_n"] == pytest.approx(out["rotating_hookload_n"] - 50e3)
    assert out["drilling_surface_torque_n_m"] > out["rotating_surface_torque_n_m"] > 3000
    assert len(out["profile"]["md_m"]) == len(out["profile"]["tension_pickup_n"])
    assert len(out["broomstick"]["pickup_hookload_n"]) == 5      # friction coefficients
    assert json.loads((tmp_path / "torque_drag.json").read_text()) == out
    for name in ("tension", "torque", "broomstick", "well"):
        assert (tmp_path / f"torque_drag_{name}.png").stat().st_size > 1000


BAD = [
    (["--set", "trajectory.survey=[[10, 0, 0], [2000, 0, 0]]"],
     "config: trajectory.survey: station 0 must be at md 0 m"),
    (["--set", "trajectory.survey=[[0, 0, 0], [900, 10, 0], [900, 20, 0], [2000, 20, 0]]"],
     "config: trajectory.survey: station 2: md 900 m must be greater"),
    (["--set", "trajectory.survey=[[0, 0, 0], [2000, 181, 0]]"],
     "config: trajectory.survey: station 1: inclination 181 deg is outside [0, 180]"),
    (["--set", "trajectory.survey=[[0, 0, 0], [1500, 30, 0]]"],
     "config: trajectory.survey ends at md 1500 m, above the bit (string length 1600 m)"),
    (["--set", "trajectory.survey=[[0, 0, 0], [100, 180, 0], [2000, 180, 0]]"],
     "config: trajectory.survey: stations 0 and 1 point in opposite directions"),
    (["--set", "trajectory.friction_coefficient=-0.2"],
     "config: trajectory.friction_coefficient: Input should be greater than or equal to 0"),
    (["--friction", "0.1,-0.2"], "--friction: [0.1, -0.2] holds [-0.2]"),
    (["--wob=-5"], "--wob: -5.0 must be a finite number >= 0"),
]


@pytest.mark.parametrize("argv, start", BAD, ids=[a[-1] for a, _ in BAD])
def test_bad_input_is_one_line_with_exit_status_2(argv, start, tmp_path, capsys):
    rc = main(["-q", "torque-drag", *argv, "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"drillstring: error: {start}"), err
    assert not (tmp_path / "out").exists()


def test_a_short_radius_bend_is_implausible_unless_allowed(tmp_path, capsys):
    sharp = ["--set", "trajectory.survey=[[0, 0, 0], [500, 0, 0], [530, 45, 0], [1600, 45, 0]]"]
    rc = main(["-q", "torque-drag", *sharp, "--depths", "2", "--out", str(tmp_path / "a")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert err.startswith("drillstring: error: config: trajectory.survey: dogleg severity 45 "
                          "deg/30 m between stations 1 and 2 is outside the plausible range")
    assert "--allow-implausible runs it anyway" in err
    rc = main(["-q", "torque-drag", *sharp, "--depths", "2", "--allow-implausible", "--out",
               str(tmp_path / "b")])
    assert rc == 0
    run = json.loads((tmp_path / "b" / "run.json").read_text())
    assert run["warnings"][0].startswith("config: trajectory.survey: dogleg severity 45")


@pytest.mark.parametrize("model", ["full"])
def test_the_dynamics_refuse_a_deviated_well_in_one_line(model, tmp_path, capsys):
    rc = main(["-q", "simulate", "--model", model, "--set", S_WELL, "--out",
               str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert err.startswith("drillstring: error: config: trajectory.survey: the ")
    assert "model a vertical well only" in err


def test_a_vertical_survey_is_the_thesis_case():
    vertical = with_overrides(THESIS, ["trajectory.survey=[[0, 0, 0], [1600, 0, 0]]"])
    assert vertical.trajectory.is_vertical
    assert dst.DrillString(vertical).mesh.n_elements == 56      # no refusal
    with pytest.raises(ConfigError, match="tool_joint_diameters has 1 values for 2"):
        with_overrides(THESIS, ["trajectory.tool_joint_diameters=[0.17]"])


def test_the_worked_example_gives_the_table_of_the_docs_page():
    # docs/torque-drag.md, "A worked example": hook loads and torques in kN, 2 decimals
    from pathlib import Path

    toml = Path(__file__).resolve().parent.parent / "examples" / "s_shaped_well.toml"
    r = dst.torque_drag(dst.load_config(toml), depths=2)
    shown = [r.pickup_hookload_n, r.slackoff_hookload_n, r.rotating_hookload_n,
             r.rotating_surface_torque_n_m, r.drilling_hookload_n,
             r.drilling_surface_torque_n_m, r.buoyed_weight_n, r.tob_n_m]
    assert [round(v / 1e3, 2) for v in shown] == [1013.40, 602.39, 777.37, 16.99, 677.37,
                                                  19.85, 849.00, 5.35]
    assert round(r.bit_tvd_m) == 2690 and round(r.max_inclination_deg, 6) == 40.0
