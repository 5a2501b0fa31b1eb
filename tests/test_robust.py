"""Robust optimisation (4-49 to 4-60): chance constraints, reduction to the deterministic
problem at zero dispersion, common random numbers, and a small end-to-end run."""

import json
import subprocess
import sys

import numpy as np
import pytest

from drillstring.config import axial_torsional_config, with_overrides
from drillstring.stochastic.store import open_store, per_sample
from drillstring.stochastic.uncertainty import Uncertainty
from drillstring.studies.optimize import (
    chance_constraint,
    evaluate_point,
    is_feasible,
    run_robust_grid,
    wilson_interval,
)

SHORT = ["simulation.t_end=15.0", "simulation.window=[8.0, 15.0]"]


def test_chance_constraint_on_known_distributions():
    rng = np.random.default_rng(1)
    x = rng.uniform(0.0, 1.0, 4000)
    # Prob{U <= 0.85} = 0.85 < 0.9: violated; its 90 % quantile is ~0.9 > 0.85
    c = chance_constraint(x, 0.85, x.size, 0.1)
    assert not c["satisfied"] and c["probability"] == pytest.approx(0.85, abs=0.02)
    assert c["quantile"] == pytest.approx(0.9, abs=0.02)
    lo, hi = c["probability_ci95"]
    assert lo < 0.85 < hi and hi - lo < 0.03      # ~ +-1.96 sqrt(p(1-p)/n) = +-0.011
    # Prob{U <= 0.95} = 0.95 >= 0.9: satisfied; quantile <= limit exactly when satisfied
    c = chance_constraint(x, 0.95, x.size, 0.1)
    assert c["satisfied"] and c["quantile"] <= 0.95
    for limit in np.linspace(0.8, 0.99, 40):
        c = chance_constraint(x, limit, x.size, 0.1)
        assert c["satisfied"] == (c["quantile"] <= limit)
    # failed realisations count as violations: 10 % failures push the probability below 0.9
    c = chance_constraint(x[:3600], 0.95, 4000, 0.1)
    assert c["probability"] == pytest.approx(0.95 * 0.9, abs=0.02) and not c["satisfied"]


def test_wilson_interval_textbook_values():
    # Wilson (1927) score interval, z = 1.95996
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)   # no realisation: nothing known


@pytest.mark.parametrize("level", [0.9, 0.95, 0.99])
def test_wilson_interval_is_scipys_to_the_bit(level):
    # the robust study's confidence intervals in grid.json stay those of scipy's binomtest
    from scipy.stats import binomtest

    for n in (1, 2, 7, 10, 12, 150, 151, 4000):
        for k in range(n + 1) if n <= 151 else (0, 1, n // 3, n - 1, n):
            ci = binomtest(k, n).proportion_ci(confidence_level=level, method="wilson")
            assert wilson_interval(k, n, level) == (float(ci.low), float(ci.high)), (k, n)


@pytest.mark.parametrize("level", [0.9, 0.95, 0.99])
def test_wilson_interval_is_the_closed_form_to_round_off(level):
    # Wilson's closed form (centre +- half width of the score interval, Wilson 1927)
    from scipy.stats import norm

    z = norm.ppf(0.5 + level / 2)
    for n in (1, 2, 7, 10, 150, 4000):
        for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
            p = k / n
            centre = (p + z * z / (2 * n)) / (1 + z * z / n)
            half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
            expected = (max(0.0, centre - half), min(1.0, centre + half))
            assert wilson_interval(k, n, level) == pytest.approx(expected, rel=1e-13, abs=1e-15)


@pytest.fixture(scope="module")
def cfg():
    return with_overrides(axial_torsional_config(), SHORT)


def test_zero_dispersion_reduces_exactly_to_the_deterministic_problem(cfg, tmp_path):
    rpms, fcs = [90.0, 110.0], [95e3]
    rob = run_robust_grid(cfg, Uncertainty(), rpms, fcs, 3, 0, tmp_path, 0.1, workers=1)
    for r in rob:
        det = evaluate_point(cfg.to_toml(), r["rpm"], r["fc_n"])
        # J is the mean of identical samples: equal up to the round-off of the average
        assert r["J_m_s"] == pytest.approx(det["J_m_s"], rel=1e-14)
        assert r["stick_slip"] == det["stick_slip"] and r["damage"] == det["damage"]
        assert r["max_stress_pa"] == det["max_stress_pa"]
        assert r["feasible"] == is_feasible(det, cfg.integrity)
        assert r["prob_stress_ok"] in (0.0, 1.0)


def test_common_random_numbers_same_germs_at_every_point(cfg, tmp_path):
    unc = Uncertainty(bitrock=0.05, mass=0.01, damping=0.01, stiffness=0.01)
    rob = run_robust_grid(cfg, unc, [90.0, 110.0], [95e3, 105e3], 3, 11, tmp_path, 0.1,
                          workers=1)
    stores = [open_store(r["store"]) for r in rob]
    germs = [s["bitrock_germ"].values for s in stores]
    assert {s.attrs["seed"] for s in stores} == {11}
    for g in germs[1:]:
        np.testing.assert_array_equal(g, germs[0])
    assert not np.allclose(germs[0][0], np.eye(2))     # really random
    # the points differ, the germs do not: the differences are not sampling noise
    assert len({r["J_m_s"] for r in rob}) == 4
    # the robust measures read each store's scalars straight from Zarr: the same variables,
    # values and types as the (sample,) variables of open_store
    for r, s in zip(rob, stores, strict=True):
        fast = per_sample(r["store"])
        slow = s[[v for v in s.data_vars if s[v].dims == ("sample",)]].load()
        assert sorted(fast.data_vars) == sorted(slow.data_vars)
        for v in slow.data_vars:
            assert fast[v].dtype == slow[v].dtype, v
            np.testing.assert_array_equal(fast[v].values, slow[v].values)


def test_optimize_robust_end_to_end_3x3(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "drillstring", "optimize", "--robust", "--rpm", "90:110:10",
         "--fc", "95e3:105e3:5e3", "--samples", "3", "--workers", "1", "--json", "--quiet",
         "--out", str(tmp_path), *(a for s in SHORT for a in ("--set", s))],
        capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["mode"] == "robust" and len(out["grid"]) == 9
    g = out["grid"][0]
    for key in ("rpm", "fc_n", "J_m_s", "stick_slip", "damage", "max_stress_pa", "feasible",
                "stick_slip_p90", "damage_p90", "prob_stress_ok"):
        assert key in g
    assert "deterministic_optimum" in out and len(out["deterministic_grid"]) == 9
    assert len(out["optimum_by_choice"]) == 6
    for name in ("objective_vs_rpm.png", "stick_slip_vs_rpm.png", "damage_vs_rpm.png",
                 "feasibility.png", "centre_point/convergence.png"):
        assert (tmp_path / name).is_file(), name
    # rerunning resumes: nothing is recomputed, the same answer comes back
    again = subprocess.run(p.args, capture_output=True, text=True, timeout=600)
    assert json.loads(again.stdout)["grid"] == out["grid"]


@pytest.mark.slow
def test_thesis_size_robust_study(tmp_path):
    """Section 4.8.3: 5 x 5 grid, 150 realisations of 100 s per point (~25 min on 2 cores)."""
    p = subprocess.run([sys.executable, "-m", "drillstring", "optimize", "--robust", "--json",
                        "--quiet", "--samples", "150", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=3 * 3600)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert len(out["grid"]) == 25 and all(g["n_done"] == 150 for g in out["grid"])
    # "For the points simulated, the maximum stress is always below the established limit"
    assert all(g["prob_stress_ok"] >= 0.9 for g in out["grid"])
    ok = [g for g in out["grid"] if g["feasible"]]
    if ok:
        best = max(ok, key=lambda g: g["J_m_s"])
        assert out["optimum"] == {"rpm": best["rpm"], "fc_n": best["fc_n"],
                                  "J_m_s": best["J_m_s"]}
    # J increases with f_c at every top speed, as in the deterministic case (Fig. 4.27)
    by = {(g["rpm"], g["fc_n"]): g["J_m_s"] for g in out["grid"]}
    assert all(by[(r, 110e3)] > by[(r, 90e3)] for r in (80.0, 90.0, 100.0, 110.0, 120.0))


def test_a_dispersion_out_of_range_is_refused_before_any_run(tmp_path):
    """delta_bitrock outside SE+'s range (4-16) stops the robust optimisation before its
    deterministic grid runs (no progress reported, no store), naming the parameter."""
    import drillstring
    from drillstring.config import ConfigError

    calls = []
    with pytest.raises(ConfigError) as err:
        drillstring.optimize(robust=True, rpm=[100.0], fc=[100e3], samples=2,
                             delta_bitrock=1.5, store=tmp_path / "stores",
                             progress=lambda *a: calls.append(a))
    assert err.value.parameter == "uncertainty.bitrock" and calls == []
    assert not (tmp_path / "stores").exists()


def test_robust_study_figures_are_drawn_once_in_fixed_margins_that_cut_no_label(tmp_path,
                                                                                 monkeypatch):
    # the twelve figures of a robust study (the grid's five, the centre point's Monte Carlo
    # seven) are laid out by fixed margins and drawn once, as simulate's are: tight_layout
    # would draw each twice, at the study's end, while the workers are idle
    import drillstring
    from drillstring.output.plots.common import SERIES_MARGINS
    from test_startup import _counting_draws, _inside

    cfg = with_overrides(axial_torsional_config(), SHORT)
    res = drillstring.optimize(cfg, robust=True, rpm=[90, 110], fc=[95e3, 105e3], samples=3,
                               seed=2, store=tmp_path / "stores", workers=1,
                               delta_bitrock=0.05)
    draws = _counting_draws(monkeypatch)
    paths = res.plot(tmp_path / "figures")
    assert {p.name for p in paths} >= {"objective_vs_rpm.png", "damage_vs_rpm.png",
                                        "feasibility.png", "envelope_rop.png",
                                        "spectrum_bit_speed.png", "convergence.png"}
    assert len(draws) == len(paths)                        # no measuring pass, no second draw
    for fig in draws:
        width, _ = fig.get_size_inches()
        assert fig.subplotpars.left * width == pytest.approx(SERIES_MARGINS.left)
        assert _inside(fig)


def test_optimisation_figures_of_a_grid_where_every_point_failed_warn_of_nothing(tmp_path):
    # the four curves' panels have no labelled line then: no legend (matplotlib would warn)
    import warnings

    from drillstring.output.plots.simulation import plot_optimization

    records = [{"rpm": 90.0, "fc_n": 1e5, "error": "lifted off"},
               {"rpm": 110.0, "fc_n": 1e5, "error": "lifted off"}]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paths = plot_optimization(records, axial_torsional_config().integrity, None,
                                  [False, False], tmp_path)
    assert len(paths) == 5 and all(p.stat().st_size > 0 for p in paths)
