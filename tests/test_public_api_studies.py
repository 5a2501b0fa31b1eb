"""The public Python API of the ensembles and studies, through ``import drillstring`` alone: a
tiny Monte Carlo and its statistics, a tiny identification, deterministic and robust
optimisations on small grids, a convergence study and a sweep; the results are typed records
whose JSON is what the command line prints."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import drillstring as dst

SHORT = ["simulation.t_end=4.0", "simulation.window=[2.0, 4.0]"]


@pytest.fixture(scope="module")
def cfg():
    return dst.with_overrides(dst.axial_torsional_config(), SHORT)


def cli(*args, timeout=300):
    p = subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True,
                       text=True, timeout=timeout)
    assert p.returncode == 0, p.stderr
    return p.stdout


@pytest.fixture(scope="module")
def mc(cfg, tmp_path_factory):
    store = tmp_path_factory.mktemp("mc") / "mc.zarr"
    return dst.monte_carlo(cfg, samples=3, delta_bitrock=0.02, delta_stiffness=0.01, seed=3,
                           out=store, workers=1)


def test_monte_carlo_counts_and_resume(mc, cfg):
    assert isinstance(mc, dst.MonteCarloResult)
    assert (mc.requested, mc.done + mc.failed, mc.computed_now) == (3, 3, 3)
    assert json.loads(mc.to_json()) == {"requested": 3, "done": mc.done, "failed": mc.failed,
                                        "computed_now": 3}
    assert "\n" not in mc.to_json() and repr(mc).startswith("MonteCarloResult(requested=3")
    assert mc.uncertainty == dst.Uncertainty(bitrock=0.02, stiffness=0.01) and mc.seed == 3
    again = dst.monte_carlo(cfg, samples=3, delta_bitrock=0.02, delta_stiffness=0.01, seed=3,
                            out=mc.store, workers=1)
    assert again.computed_now == 0 and again.done == mc.done      # resumed, nothing to do
    assert mc.dataset.sizes["sample"] == 3
    run = json.loads(mc.dataset.attrs["run"])          # the store records the last call
    assert run["command"] == "montecarlo" and run["argv"] == [
        "drillstring.monte_carlo(config, samples=3, out='" + str(mc.store) + "', "
        "delta_bitrock=0.02, delta_stiffness=0.01, seed=3, workers=1)"]


def test_statistics_are_those_of_the_store_and_of_the_stats_command(mc, tmp_path):
    stats = dst.statistics(mc)
    assert isinstance(stats, dst.StatisticsResult)
    assert (stats.n_requested, stats.n_done, stats.n_failed) == (3, mc.done, mc.failed)
    assert stats.uncertainty == mc.uncertainty and stats.model == "axial-torsional"
    assert stats.conv.shape == (mc.done,)
    # the measures, recomputed from the store's rows that are done
    ds = mc.dataset
    done = ds["status"].values == 1
    rop = ds["mean_rop_m_s"].values[done]
    m = stats.measures["mean_rop_m_s"]
    assert m.mean == pytest.approx(rop.mean(), rel=1e-12) and m.units == "m/s"
    assert m.std == pytest.approx(rop.std(ddof=1), rel=1e-12)
    assert m.cov == pytest.approx(m.std / abs(m.mean), rel=1e-12)
    # to_json is what `drillstring stats --json` prints
    assert json.loads(cli("stats", str(mc.store), "--json")) == json.loads(stats.to_json())
    assert stats.envelopes("bit_speed")["mean"].shape == ds["time"].shape
    written = stats.plot(tmp_path)
    assert {p.name for p in written} >= {"convergence.png", "envelope_bit_speed.png",
                                         "spectrum_bit_speed.png"}
    with pytest.raises(dst.ConfigError, match="level"):
        dst.statistics(mc, level=1.5)


def test_identification_result_is_typed_and_plots_without_the_stores(tmp_path):
    ens = tmp_path / "ensembles"
    ident = dst.identify(synthetic_delta=0.06, deltas=[0.03, 0.09], samples=13, t_end=6.0,
                         window=(2.0, 6.0), bootstrap=3, workers=1, ensembles=ens)
    assert isinstance(ident, dst.IdentificationResult)
    assert ident.delta_grid.tolist() == [0.03, 0.09] and ident.delta_opt in ident.delta_grid
    assert ident.posterior.sum() == pytest.approx(1.0)
    e = ident.experiments[0]
    assert e.delta_true == 0.06 and e.label == "synthetic 0" and e.germ_oracle is not None
    assert e.delta_opt == ident.delta_opt and e.delta_opt_refined is None
    np.testing.assert_array_equal(e.log_likelihood, ident.log_likelihood)
    assert [x.delta for x in ident.ensembles] == [0.03, 0.09]
    assert all(x.n_requested == 13 for x in ident.ensembles)
    assert ident.observation.window_s == [2.0, 6.0] and ident.prior == "uniform"
    table = ident.calibration.by_n_red
    assert table.n_red[0] == 1 and table.n_red.shape == table.temperature.shape
    # the JSON holds the same values under the same keys
    data = json.loads(ident.to_json())
    assert data["calibration"]["by_n_red"]["temperature"] == \
        ident.calibration.by_n_red.temperature.tolist()
    assert data["experiments"][0]["germ_oracle"]["offdiagonal_delta_opt"] == \
        e.germ_oracle.offdiagonal_delta_opt
    assert "config" not in data and "data" not in data and "over_experiments" not in data
    # the figures need the result only: the stores may be gone
    shutil.rmtree(ens)
    written = {p.name for p in ident.plot(tmp_path / "figures")}
    assert written == {"convergence.png", "cap_effect.png", "log_likelihood.png",
                       "realisations.png", "spectrum_envelope.png"}
    with pytest.raises(dst.ConfigError, match="experiments"):
        dst.identify(observed=tmp_path / "rig.csv", experiments=2, ensembles=ens)


def test_deterministic_optimisation_2x2_matches_the_command(cfg, tmp_path):
    res = dst.optimize(cfg, rpm=[90, 110], fc=[95e3, 105e3], workers=1)
    assert isinstance(res, dst.OptimizationResult) and res.mode == "deterministic"
    assert [(g.rpm, g.fc_n) for g in res.grid] == [(90, 95e3), (90, 105e3), (110, 95e3),
                                                  (110, 105e3)]
    lim = res.limits
    for g in res.grid:
        ok = (g.max_stress_pa <= lim.stress_pa and g.damage_by_cycles[res.cycles] <= lim.damage
              and g.stick_slip_by_definition[res.stick_slip_definition] <= lim.stick_slip)
        assert g.feasible == ok
    feasible = [g for g in res.grid if g.feasible]
    if feasible:
        best = max(feasible, key=lambda g: g.J_m_s)
        assert (res.optimum.rpm, res.optimum.fc_n, res.optimum.J_m_s) == \
            (best.rpm, best.fc_n, best.J_m_s)
    else:
        assert res.optimum is None
    assert len(res.optimum_by_choice) == 6 and res.deterministic_grid is None
    out = cli("optimize", "--deterministic", "--rpm", "90,110", "--fc", "95e3,105e3",
              "--workers", "1", "--json", "-q", "--out", str(tmp_path),
              *(a for s in SHORT for a in ("--set", s)))
    assert json.loads(out) == json.loads(res.to_json())
    # save() writes the command's run folder, run.json recording the Python call
    written = {p.name for p in res.save(tmp_path / "api")}
    assert written >= {"grid.json", "feasibility.png", "objective_vs_rpm.png", "run.json",
                       "config.toml"}
    assert (tmp_path / "api" / "grid.json").read_text() == \
        (tmp_path / "grid.json").read_text()
    run = json.loads((tmp_path / "api" / "run.json").read_text())
    cli_run = json.loads((tmp_path / "run.json").read_text())
    assert run["argv"] == ["drillstring.optimize(config, rpm=[90, 110], fc=[95000.0, "
                           "105000.0], workers=1)"]
    assert run["extra"] == cli_run["extra"] and run["seed"] is None is cli_run["seed"]
    assert dst.load_config(tmp_path / "api" / "config.toml") == cfg


def test_robust_optimisation_on_two_points(cfg, tmp_path):
    res = dst.optimize(cfg, robust=True, rpm=[90, 110], fc=[100e3], samples=2, seed=1,
                       store=tmp_path, workers=1)
    assert res.mode == "robust" and res.samples == 2 and res.p_risk == 0.1
    assert res.uncertainty == dst.Uncertainty(0.005, 0.001, 0.001, 0.001)
    assert len(res.grid) == len(res.deterministic_grid) == 2
    for g in res.grid:
        assert g.n_done + g.n_failed == 2 and Path(g.store).parent == tmp_path
        assert len(g.confidence_95.stress) == 2 and len(g.by_choice) == 6
    data = json.loads(res.to_json())
    assert data["uncertainty"] == {"bitrock": 0.005, "mass": 0.001, "damping": 0.001,
                                   "stiffness": 0.001, "friction": 0.0}
    assert list(data)[:5] == ["mode", "p_risk", "samples", "seed", "uncertainty"]
    with pytest.raises(dst.ConfigError, match="store"):
        dst.optimize(cfg, robust=True)
    with pytest.raises(dst.ConfigError, match="p_risk"):
        dst.optimize(cfg, robust=True, p_risk=1.0, store=tmp_path)


def test_convergence_of_a_small_full_model():
    small = dst.with_overrides(dst.thesis_config(), [
        "sections.0.elements=4", "sections.1.elements=3", "full_model.fluid=false",
        "simulation.modes.lateral=6", "simulation.modes.torsional=2",
        "simulation.modes.axial=2"])
    study = dst.convergence(small, modes=[11, 13], t_end=0.5, workers=1)
    assert isinstance(study, dst.ConvergenceResult) and study.kind == "modes"
    assert [r.n_modes for r in study.records] == [11, 13] and study.reference == "13"
    last = study.records[-1]
    assert last.max_reference == 0.0 and last.converged and last.reference.u == 0.0
    assert study.records[0].previous is None and study.records[1].previous is not None
    data = json.loads(study.to_json())
    assert data["records"][1]["previous"]["theta_x"] == study.records[1].previous.theta_x
    assert data["criterion"] == 1e-3 and data["fields"][0] == "u"


def test_sweep_of_the_torque_multiplier(cfg):
    res = dst.sweep(cfg, sets={"bitrock.torque_multiplier": [1, 4]}, model="axial-torsional",
                    t_end=4.0, workers=1)
    assert isinstance(res, dst.SweepResult) and res.window == [2.0, 4.0]
    r1, r4 = res.records
    assert r1.status == r4.status == "ok" and r1.torque_ratio == 1.0 and r4.torque_ratio > 2.0
    assert r1.values == {"bitrock.torque_multiplier": "1"}
    assert res.abscissa.key == "torque_ratio"
    ds = res.dataset
    assert list(ds["variant"].values) == [r1.label, r4.label]
    assert ds["spectrum"].shape == (2, res.series[0].frequency.size)
    assert json.loads(res.to_json())["records"][1]["torque_ratio"] == r4.torque_ratio
