"""Convergence analysis (Appendix E): the H1 measures, common points across meshes, parsing,
and the behaviour of a small study."""

import json

import numpy as np
import pytest

from drillstring.cli import main
from drillstring.config import Config, ConfigError, with_overrides
from drillstring.fem.geometry import Mesh
from drillstring.studies import convergence as cv

# A small full model: 7 elements, few modes, no fluid; a run of 1 s takes ~0.1 s.
SMALL = ["sections.0.elements=4", "sections.1.elements=3", "full_model.fluid=false",
         "simulation.modes.lateral=6", "simulation.modes.torsional=2",
         "simulation.modes.axial=2"]


def small() -> Config:
    return with_overrides(Config(), SMALL)


def test_h1_error_matches_a_hand_computation_on_an_analytic_field():
    # f_ref = a(t) x^2 and f = a(t) x^2 + c on [0, L]: ||f_ref - f||^2 = c^2 L and
    # ||f_ref||_{1,2}^2 = a^2 (L^5/5 + 4 L^3/3) (E-2), so error(t) = |c| sqrt(L) / (|a| sqrt(...)).
    L, c = 2.0, 0.1
    mesh = Mesh.from_config(with_overrides(small(), []))
    x, w = cv.common_grid([mesh])
    x, w = x * L / mesh.x[-1], w * L / mesh.x[-1]          # the same points on [0, L]
    a = np.array([0.0, 1.0, 2.0, 4.0])                     # a = 0: undefined, left out
    f_ref, d_ref = a[:, None] * x**2, a[:, None] * 2 * x
    err = cv.relative_h1_error(f_ref, d_ref, f_ref + c, d_ref, w)
    expect = c * np.sqrt(L) / (a[1:] * np.sqrt(L**5 / 5 + 4 * L**3 / 3))
    assert np.isnan(err[0])
    # Gauss quadrature of a polynomial of degree 4: exact to round-off.
    np.testing.assert_allclose(err[1:], expect, rtol=1e-12)
    assert cv.mean_error(err) == pytest.approx(expect.mean(), rel=1e-12)   # (E-4)
    assert cv.h1_norm(f_ref[1:2], d_ref[1:2], w)[0] == pytest.approx(
        np.sqrt(L**5 / 5 + 4 * L**3 / 3), rel=1e-12)


def test_fields_of_different_meshes_meet_at_the_same_physical_points():
    # u = 3x + 1 and theta_x = -x (linear: exact on any mesh) give zero error between meshes.
    m1 = Mesh.from_config(with_overrides(small(), []))
    m2 = Mesh.from_config(with_overrides(small(), ["sections.0.elements=7",
                                                   "sections.1.elements=5"]))
    x, w = cv.common_grid([m1, m2])
    assert w.sum() == pytest.approx(m1.x[-1], rel=1e-12)
    fields = []
    for m in (m1, m2):
        q = np.zeros(6 * m.n_nodes)
        q[0::6], q[5::6] = 3 * m.x + 1, -m.x
        ops = cv.field_operators(m, np.eye(q.size), x)
        fields.append({r: (ops[r][0] @ q, ops[r][1] @ q) for r in ("u", "theta_x")})
        np.testing.assert_allclose(fields[-1]["u"][0], 3 * x + 1, rtol=1e-12)
        np.testing.assert_allclose(fields[-1]["u"][1], 3.0, rtol=1e-12)
    for r in ("u", "theta_x"):
        e = cv.relative_h1_error(*(a[None] for a in fields[1][r]),
                                 *(a[None] for a in fields[0][r]), w)
        assert e[0] < 1e-13


def test_h1_error_is_zero_for_identical_runs():
    cfg = small()
    same = cv.Variant(label="a", overrides=(), elements=(4, 3))
    study = cv.run_study(cfg, [same, cv.Variant(label="b", overrides=(), elements=(4, 3))],
                         "elements", t_end=1.0)
    for rec in study.records:
        assert all(v == 0.0 for v in rec["reference"].values())
    assert all(v == 0.0 for v in study.records[1]["previous"].values())
    assert study.records[1]["converged"]


def test_error_decreases_with_mesh_refinement_on_a_small_case():
    # Same basis (2 axial, 2 torsional, 6 lateral modes) on 7, 28 and 56 elements, 2 s.
    cfg = small()
    meshes = cv.parse_elements("4+3,16+12,32+24", cfg)
    study = cv.run_study(cfg, cv.mesh_variants(cfg, meshes, None), "elements", t_end=2.0)
    er = [r["reference"] for r in study.records]
    for f in ("u", "v", "theta_x", "theta_z"):
        assert er[0][f] > er[1][f] > 0.0, f
    assert study.records[2]["previous"]["u"] == pytest.approx(er[1]["u"], rel=0.2)
    assert all(v == 0.0 for v in er[2].values())


def test_a_lateral_field_far_below_its_partner_is_negligible():
    norms = {"u": 1.0, "v": 0.16, "w": 2.9e-6, "theta_x": 149.0, "theta_y": 3.5e-8,
             "theta_z": 3.6e-4}                       # the thesis case, 20 s, 80 elements
    assert cv.negligible_fields(norms) == ["w", "theta_y"]
    assert cv.negligible_fields({**norms, "w": 0.1, "theta_y": 2e-4}) == []


def test_element_and_mode_specifications():
    cfg = Config()
    assert cv.parse_elements("28,56", cfg) == [(16, 12), (32, 24)]       # 4:3 as 32 + 24
    assert cv.parse_elements("20:28:4", cfg)[0] == (11, 9)
    assert cv.parse_elements("16+12,7", cfg) == [(4, 3), (16, 12)]
    assert cv.parse_modes("167,50,100") == [50, 100, 167]
    assert cv.parse_modes("50,all") == [50, "all"]
    v = cv.mode_variants(cfg, [167])[0]
    assert "simulation.modes.lateral=158" in v.overrides                 # 158 + 4 + 3 + 2
    for bad in ("56", "20:10:4", "a,b", "16+12+3,56"):
        with pytest.raises(ConfigError):
            cv.parse_elements(bad, cfg)
    with pytest.raises(ConfigError):
        cv.mode_variants(cfg, [5])


def test_convergence_command_writes_json_and_figure(tmp_path, capsys):
    out = tmp_path / "cv"
    set_args = [a for s in SMALL[2:] for a in ("--set", s)]
    rc = main(["-q", "convergence", "--modes", "11,13", "--t-end", "0.5", "--workers", "1",
               "--out", str(out), "--json", *set_args,
               "--set", "sections.0.elements=4", "--set", "sections.1.elements=3"])
    assert rc == 0
    data = json.loads((out / "convergence.json").read_text())
    assert data == json.loads(capsys.readouterr().out)
    assert [r["n_modes"] for r in data["records"]] == [11, 13]
    assert data["criterion"] == 1e-3 and (out / "convergence.png").stat().st_size > 1000


@pytest.mark.parametrize("argv, needle", [
    (["convergence", "--elements", "56"], "--elements: '56' gives a single mesh"),
    (["convergence", "--modes", "5,167"], "--modes: 5 modes is fewer than"),
    (["convergence", "--elements", "28,56", "--set", "nope=1"], "unknown key"),
])
def test_convergence_bad_input_is_one_line(argv, needle, capsys, tmp_path):
    rc = main([*argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and needle in err and "\n" not in err and "Traceback" not in err
