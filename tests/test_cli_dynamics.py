"""Command line of the dynamics: simulate and the deterministic optimisation (small runs)."""

import json
import subprocess
import sys

import pytest
import xarray as xr

from drillstring.config import axial_torsional_config
from drillstring.studies.optimize import best_point, is_feasible, parse_grid

SHORT = ["--set", "simulation.t_end=20.0", "--set", "simulation.window=[10.0, 20.0]"]


def run(*args):
    return subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True,
                          text=True, timeout=600)


def test_simulate_writes_response_summary_and_figures(tmp_path):
    p = run("simulate", "--t-end", "20", "--rpm", "90", "--fc", "95e3", "--out", str(tmp_path),
            "--quiet")
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    for key in ("mean_rop_m_s", "stick_slip_factor", "max_von_mises_pa", "fatigue_damage",
                "fundamental_frequency_hz", "bit_lift_off", "n_steps", "wall_time_s"):
        assert key in s
    assert s["rpm"] == pytest.approx(90.0) and s["fc_n"] == 95e3
    assert s["n_steps"] == 20000 and s["mean_rop_m_s"] > 0
    ds = xr.load_dataset(tmp_path / "response.nc")
    assert ds["bit_speed"].attrs["units"] == "rad/s" and ds["von_mises"].attrs["units"] == "Pa"
    assert "drill collar" in ds.attrs["config"]
    for name in ("bit_axial.png", "bit_speed.png", "weight_on_bit.png", "von_mises.png",
                 "bit_speed_spectrum.png"):
        assert (tmp_path / name).stat().st_size > 5000


@pytest.mark.parametrize("args", [("--dt", "0"), ("--t-end", "-3"), ("--scheme", "euler"),
                                  ("--set", "simulation.window=[50.0, 500.0]"),
                                  ("--set", "simulation.time_step=0.5")])
def test_simulate_bad_input_is_one_line_exit_2(args):
    p = run("simulate", *args)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "Traceback" not in p.stderr


def test_simulate_non_convergence_names_the_time():
    # dt = 0.5 s is implausible (0.3 steps per period of the highest mode): allowed here to
    # reach the integrator's own failure
    p = run("simulate", "--t-end", "2", "--dt", "0.5", "--scheme", "fixed-point", "--set",
            "simulation.max_iterations=1", "--quiet", "--allow-implausible")
    assert p.returncode == 1 and "t = " in p.stderr and "Traceback" not in p.stderr


def test_optimize_small_grid_json(tmp_path):
    p = run("optimize", "--deterministic", "--rpm", "90:110:10", "--fc", "95e3,105e3", "--json",
            "--workers", "2", "--out", str(tmp_path), *SHORT)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert len(out["grid"]) == 6
    g = out["grid"][0]
    for key in ("rpm", "fc_n", "J_m_s", "stick_slip", "damage", "max_stress_pa", "feasible"):
        assert key in g
    feasible = [x for x in out["grid"] if x["feasible"]]
    if feasible:
        best = max(feasible, key=lambda x: x["J_m_s"])
        assert out["optimum"] == {"rpm": best["rpm"], "fc_n": best["fc_n"],
                                  "J_m_s": best["J_m_s"]}
    else:
        assert out["optimum"] is None
    assert len(out["optimum_by_choice"]) == 6
    for name in ("objective_vs_rpm.png", "stick_slip_vs_rpm.png", "damage_vs_rpm.png",
                 "feasibility.png"):
        assert (tmp_path / name).is_file()
    # J grows with f_c at fixed top speed (Fig. 4.21)
    by = {(x["rpm"], x["fc_n"]): x["J_m_s"] for x in out["grid"]}
    assert all(by[(r, 105e3)] > by[(r, 95e3)] for r in (90.0, 100.0, 110.0))


def test_grid_parsing_and_errors():
    assert parse_grid("80:120:10", "rpm") == [80, 90, 100, 110, 120]
    assert parse_grid("90e3,110e3", "fc") == [90e3, 110e3]
    from drillstring.config import ConfigError

    for bad in ("80:120:0", "120:80:10", "a,b", "-5,10"):
        with pytest.raises(ConfigError):
            parse_grid(bad, "rpm")


def test_feasibility_and_optimum_logic():
    limits = axial_torsional_config().integrity
    base = {"max_stress_pa": 300e6, "damage_by_cycles": {"rainflow": 0.5, "revolutions": 3.0,
                                                         "oscillations": 0.6},
            "stick_slip_by_definition": {"field": 1.0, "thesis": 0.9}}
    recs = [{**base, "rpm": 80.0, "fc_n": 90e3, "J_m_s": 1e-3},
            {**base, "rpm": 90.0, "fc_n": 90e3, "J_m_s": 2e-3, "max_stress_pa": 700e6},
            {**base, "rpm": 100.0, "fc_n": 90e3, "J_m_s": 3e-3,
             "stick_slip_by_definition": {"field": 1.3, "thesis": 0.9}},
            {"rpm": 110.0, "fc_n": 90e3, "error": "failed"}]
    assert [is_feasible(r, limits) for r in recs] == [True, False, False, False]
    assert best_point(recs, limits) == {"rpm": 80.0, "fc_n": 90e3, "J_m_s": 1e-3}
    # with the thesis' stick-slip definition the third point becomes feasible and best
    assert best_point(recs, limits, definition="thesis")["rpm"] == 100.0
    # counting revolutions makes every damage exceed d_max = 1
    assert best_point(recs, limits, cycles="revolutions") is None
