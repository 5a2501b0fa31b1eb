"""The stress at the critical section in a deviated well (issue 17; docs/deviated-dynamics.md,
"Stress at the critical section") against an independent computation: the soft string's
tension and torque at that depth through the von Mises stress of Appendix I, written out here.

Off bottom with static = kinetic friction and the ``"steady"`` start, the string turns in its
steady state from the first step, so the section forces of the response must be those of torque
and drag: the tension of the rotating case (dT/ds = -w cos theta) and its torque
(dM/ds = -mu N r), at the element's mid-point.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import drillstring as dst
from drillstring.config import load_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.fem.torque_drag import FrictionProfile, LoadCase, StringSections, soft_string
from drillstring.fem.trajectory import WellPath
from drillstring.post.measures import critical_stress, static_failure, summarize

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
S_WELL = load_config(EXAMPLES / "s_shaped_well.toml")
# one friction coefficient, static = kinetic, in the open and the cased hole
CONSTANT = ["trajectory.static_friction_coefficient=0.3",
            "trajectory.friction_intervals.0.static_friction_coefficient=0.2"]


@pytest.fixture(scope="module")
def steady_off_bottom():
    cfg = with_overrides(S_WELL, [*CONSTANT, "operation.off_bottom=true",
                                  'operation.initial_rotation="steady"'])
    model = AxialTorsionalString(cfg)
    td = soft_string(WellPath.of_config(cfg), StringSections.of_config(cfg),
                     FrictionProfile.of_config(cfg), [LoadCase("rotating", 0.0, True)])
    return cfg, model, model.simulate(t_end=0.5), td


def _von_mises(tension, torque, outer, inner, k_f):
    """(I-4) at the outer fibre, y = z = r_o cos(pi/4): sigma = T/A, tau = M r_o / I_p."""
    area = np.pi / 4 * (outer**2 - inner**2)
    polar = np.pi / 32 * (outer**4 - inner**4)
    return k_f * np.sqrt((tension / area) ** 2 + 3 * (torque * outer / 2 / polar) ** 2)


@pytest.mark.parametrize("x, side", [(0.0, "pipe"), (1400.0, "pipe"), (2800.0, "pipe"),
                                     (2800.0, "collar")])
def test_stress_at_the_critical_section_is_that_of_torque_and_drag(steady_off_bottom, x, side):
    cfg, model, response, td = steady_off_bottom
    assert response.status == "ok"
    limits = cfg.integrity.model_copy(update={"critical_point_x": x, "critical_side": side})
    sigma, axial, torque, e = critical_stress(model, response, limits)
    mesh = model.mesh
    mid = mesh.mid_x[e]
    tension = np.interp(mid, td.md, td.tension[0])
    moment = np.interp(mid, td.md, td.torque[0])
    # the axial force is the prestress of the same loads (the linear element's force is the
    # exact one at its mid-point up to the variation of w cos(theta) along it): 1e-5
    np.testing.assert_allclose(axial, tension, rtol=1e-5)
    # the torque: the friction is lumped on the nodes, so the element carries the friction
    # of the nodes below it, not of the string below its mid-point; they differ by half an
    # element's friction torque at most, plus the 0.2 % of the lumping of N
    # (test_along_string.py).  The sign: G I_p theta_x' < 0 for a string wound up from the top
    s = np.linspace(mesh.x[e], mesh.x[e + 1], 33)
    sections = StringSections.of_config(cfg)
    half_element = 0.5 * np.trapezoid(np.interp(s, td.md, td.normal_force[0])
                                      * FrictionProfile.of_config(cfg).at(s)
                                      * sections.radius[sections.at(s)], s)
    np.testing.assert_allclose(-torque, moment, atol=half_element + 2e-3 * moment)
    expected = _von_mises(tension, moment, mesh.outer_diameter[e], mesh.inner_diameter[e],
                          cfg.integrity.stress_concentration)
    # measured: 4e-4 at most (the torque's share of sigma at 1400 m)
    np.testing.assert_allclose(sigma, expected, rtol=2e-3)


def test_the_example_has_its_critical_section_above_the_collars():
    """Section 4.8 takes the drill pipe close to the drill collar (x = 1400 m of Table 4.1):
    the example sets it at its own junction, 2800 m."""
    model = AxialTorsionalString(S_WELL)
    e = model.mesh.locate(S_WELL.integrity.critical_point_x - 1.0)[0]
    assert S_WELL.integrity.critical_point_x == pytest.approx(S_WELL.sections[0].length)
    assert model.mesh.outer_diameter[e] == S_WELL.sections[0].outer_diameter


def test_an_infinite_damage_comes_with_its_reason():
    cfg = with_overrides(S_WELL, ['operation.initial_rotation="steady"',
                                  "integrity.critical_point_x=1400.0",
                                  "simulation.window=[0.5, 1.0]"])
    model = AxialTorsionalString(cfg)
    response = model.simulate(t_end=1.0)
    s = summarize(model, response, cfg.integrity, (0.5, 1.0))
    # the static stress at 1400 m, ~170 MPa, times k_f = 5 lies above the ultimate 650 MPa
    assert s["max_von_mises_pa"] > cfg.integrity.ultimate_stress
    assert s["fatigue_damage"] == np.inf
    assert s["fatigue_damage_reason"].startswith("static failure (Goodman, J-1)")
    assert "integrity.ultimate_stress = 650 MPa" in s["fatigue_damage_reason"]
    assert s["critical_point_x_m"] == 1400.0
    # where the damage is finite there is no reason
    r = dst.simulate(with_overrides(cfg, ["integrity.critical_point_x=2800.0"]), t_end=1.0)
    assert np.isfinite(r.summary["fatigue_damage"])
    assert r.summary["fatigue_damage_reason"] is None


def test_static_failure_names_the_stress_range():
    reason = static_failure(np.array([7e8, 9e8]), 6.5e8, 5.0)
    assert "700 to 900 MPa" in reason and "k_f = 5" in reason


def test_with_a_top_drive_the_rigid_rotation_twists_nothing(steady_off_bottom):
    """With a speed controller the response basis is [Phi r] (docs/top-drive.md): the
    rigid rotation's coordinate must not enter the element's twist."""
    cfg, model, response, td = steady_off_bottom
    cfg = with_overrides(cfg, ['top_drive.controller="stiff-pi"'])
    driven = AxialTorsionalString(cfg)
    assert driven.response_basis.shape[1] == model.response_basis.shape[1] + 1
    sigma, axial, torque, e = critical_stress(driven, driven.simulate(t_end=0.5),
                                              cfg.integrity.model_copy(
                                                  update={"critical_point_x": 1400.0}))
    ref = critical_stress(model, response, cfg.integrity.model_copy(
        update={"critical_point_x": 1400.0}))
    assert e == ref[3]
    mid = model.mesh.mid_x[e]
    np.testing.assert_allclose(axial, np.interp(mid, td.md, td.tension[0]), rtol=1e-5)
    # the motor holds the set point: the same steady twist as with the imposed speed
    np.testing.assert_allclose(torque, ref[2], rtol=1e-5)
    np.testing.assert_allclose(sigma, ref[0], rtol=1e-5)
