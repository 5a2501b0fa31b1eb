"""Plausible ranges (issue 18, item 3): implausible inputs are refused with one line naming
the key, the value and the range unless allowed (then recorded in run.json); the time step is
checked against the highest retained mode and the rotation per step; a run's status is
``ok`` only when its measures mean what they say."""

import json
import math
import warnings
from typing import Annotated, get_args, get_origin

import numpy as np
import pytest
from pydantic import BaseModel, TypeAdapter

import drillstring
from drillstring.cli import build_parser, main
from drillstring.config import (
    Config,
    ConfigError,
    ImplausibleError,
    ImplausibleWarning,
    Simulation,
    axial_torsional_config,
    check_plausible,
    implausible_values,
    load_config,
    plausible_range,
    thesis_config,
    with_overrides,
)
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.resolution import period_error, resolution_findings
from drillstring.output.config_reference import fields
from drillstring.post.status import STATUSES, measures_status

# implausible values named in the configuration reference: key, value, how it is printed
IMPLAUSIBLE = [
    ("operation.top_speed_hz", "1e9", "1e+09 Hz", "0 to 5 Hz"),
    ("sections.0.length", "20000.0", "20000 m", "1 to 15000 m"),
    ("material.young_modulus", "1e13", "1e+13 Pa", "1e+10 to 7e+11 Pa"),
    ("fluid.density", "9000.0", "9000 kg/m^3", "500 to 2600 kg/m^3"),
    ("operation.static_bit_force", "5e7", "5e+07 N", "0 to 1e+06 N"),
    ("simulation.time_step", "0.05", "0.05 s", "1e-06 to 0.01 s"),
    ("sections.1.elements", "5000", "5000 is", "1 to 1000"),
    ("bitrock.torque_multiplier", "50.0", "50 is", "0.1 to 10"),
]


def cli(capsys, *args):
    """``drillstring ARGS`` in-process: (exit status, stdout, stderr lines)."""
    rc = main(list(args))
    out = capsys.readouterr()
    return rc, out.out, out.err.strip().splitlines()


def test_the_thesis_cases_are_plausible():
    for cfg in (thesis_config(), axial_torsional_config()):
        assert implausible_values(cfg) == [] and check_plausible(cfg) == []


def _ranged_fields(model):
    """(name, field info, (lo, hi, note)) of every field of ``model`` and its groups with a
    plausible range."""
    for name, info in model.model_fields.items():
        ann = info.annotation
        inner = get_args(ann)[0] if get_origin(ann) is list else ann
        if isinstance(inner, type) and issubclass(inner, BaseModel):
            yield from _ranged_fields(inner)
        elif plausible_range(info) is not None:
            yield name, info, plausible_range(info)


def test_every_number_has_a_plausible_range_inside_its_valid_range():
    numeric = [f for f in fields() if f.type in ("number", "integer", "list of number")]
    assert all(f.plausible for f in numeric)
    ranged = list(_ranged_fields(Config))
    assert len(ranged) == len(numeric) == 104   # 54 + 9 trajectory + 10 top_drive + 31 bitrock
    for name, info, (lo, hi, _) in ranged:
        assert lo < hi, name
        valid = TypeAdapter(Annotated[info.annotation, *info.metadata] if info.metadata
                            else info.annotation)
        is_list = get_origin(info.annotation) is list
        for x in (lo, hi):              # both ends are valid values
            valid.validate_python([x, x] if is_list else x)
    for key, _, _, rng in IMPLAUSIBLE:    # the reference shows the ranges the errors name
        row = next(f for f in fields() if f.key == key.replace(".0.", "[].")
                   .replace(".1.", "[]."))
        lo, hi = rng.split(" to ")
        assert row.plausible.startswith(f"{lo} to {hi.split()[0]}"), (key, row.plausible)


@pytest.mark.parametrize("key, value, shown, rng", IMPLAUSIBLE, ids=[k for k, *_ in IMPLAUSIBLE])
def test_an_implausible_value_is_one_line_exit_2_naming_key_value_and_range(capsys, key, value,
                                                                          shown, rng):
    # the time step through --dt, which moves the output interval along
    given = ("--dt", value) if key == "simulation.time_step" else ("--set", f"{key}={value}")
    rc, out, err = cli(capsys, "simulate", *given, "--t-end", "1")
    assert rc == 2 and out == "" and len(err) == 1, err
    assert f"config: {key}: {shown}" in err[0] and f"plausible range {rng}" in err[0]
    assert "--allow-implausible runs it anyway" in err[0] and "allow_implausible=" not in err[0]


def test_the_issue_example_is_refused_in_one_line(capsys):
    rc, out, err = cli(capsys, "simulate", "--set", "operation.top_speed_hz=1e9", "--t-end", "1")
    assert rc == 2 and out == "" and len(err) == 1
    assert err[0].startswith("drillstring: error: config: operation.top_speed_hz: 1e+09 Hz is "
                             "outside the plausible range 0 to 5 Hz (0 to 300 RPM)")


COMMANDS = [("config",), ("modes",), ("simulate",), ("convergence", "--modes", "4,8"),
            ("optimize", "--deterministic"), ("montecarlo", "--samples", "2"),
            ("identify", "--synthetic-delta", "0.06"), ("torque-drag",)]


@pytest.mark.parametrize("command", COMMANDS, ids=[c[0] for c in COMMANDS])
def test_every_command_that_takes_a_configuration_refuses_and_can_allow(capsys, tmp_path,
                                                                        command):
    sub = build_parser()._subparsers._group_actions[0].choices[command[0]]
    assert any("--allow-implausible" in a.option_strings for a in sub._actions)
    out = () if command[0] == "config" else ("--out", str(tmp_path))
    rc, _, err = cli(capsys, *command, "--set", "gravity=30.0", *out)
    assert rc == 2 and len(err) == 1 and "config: gravity: 30 m/s^2 is outside" in err[0], err


def test_the_operating_point_flags_are_checked_too(capsys, tmp_path):
    rc, _, err = cli(capsys, "montecarlo", "--rpm", "1000", "--samples", "2", "--out",
                     str(tmp_path / "mc.zarr"))
    assert rc == 2 and len(err) == 1 and "operation.top_speed_hz: 16.6667 Hz" in err[0]
    rc, _, err = cli(capsys, "simulate", "--rpm", "1000", "--t-end", "1")
    assert rc == 2 and len(err) == 1 and "operation.top_speed_hz" in err[0]


def test_allow_implausible_runs_and_records_the_warning_in_run_json(capsys, tmp_path):
    rc, _, err = cli(capsys, "simulate", "--set", "operation.top_speed_hz=1e9", "--t-end", "1",
                     "--allow-implausible", "--out", str(tmp_path))
    assert rc == 0
    warned = [line for line in err if line.startswith("drillstring: warning: ")]
    run = json.loads((tmp_path / "run.json").read_text())
    assert [w.removeprefix("drillstring: warning: ") for w in warned] == run["warnings"]
    assert run["warnings"][0].startswith("config: operation.top_speed_hz: 1e+09 Hz is outside")
    assert any("rad per step" in w for w in run["warnings"])      # the rotation check
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "under-resolved"                       # not "ok" any more
    assert "lifted-off-at-start" in summary["status_reason"]


def test_modes_allow_implausible_warns_and_records_the_warning(capsys, tmp_path):
    rc, out, err = cli(capsys, "modes", "--set", "fluid.density=3000.0", "--count", "4",
                       "--allow-implausible")
    assert rc == 0 and "lateral" in out and len(err) == 1
    assert err[0].startswith("drillstring: warning: config: fluid.density: 3000 kg/m^3 is "
                             "outside the plausible range 500 to 2600 kg/m^3")
    heavy = with_overrides(thesis_config(), ["fluid.density=3000.0"])
    with pytest.warns(ImplausibleWarning, match="fluid.density"):
        r = drillstring.modes(heavy, count=4, allow_implausible=True)
    r.save(tmp_path, plot=False)
    assert json.loads((tmp_path / "run.json").read_text())["warnings"] == r.warnings
    drillstring.modes(count=4).save(tmp_path / "plain", plot=False)
    assert json.loads((tmp_path / "plain" / "run.json").read_text())["warnings"] == []


def test_the_python_api_refuses_names_the_key_and_allows_with_a_warning(tmp_path):
    fast = with_overrides(axial_torsional_config(), ["operation.top_speed_hz=6.0"])
    with pytest.raises(ImplausibleError, match=r"operation\.top_speed_hz: 6 Hz") as info:
        drillstring.simulate(fast, t_end=1.0)
    assert info.value.parameter == "operation.top_speed_hz"
    assert "allow_implausible=True runs it anyway" in str(info.value)
    assert isinstance(info.value, ConfigError)     # the command line: exit 2
    with pytest.warns(ImplausibleWarning, match="top_speed_hz"):
        r = drillstring.simulate(fast, t_end=1.0, allow_implausible=True)
    assert len(r.warnings) == 1 and "top_speed_hz" in r.warnings[0]
    r.save(tmp_path, plot=False)
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["warnings"] == r.warnings
    assert run["argv"] == ["drillstring.simulate(config, t_end=1.0, allow_implausible=True)"]
    with pytest.raises(ImplausibleError, match=r"material\.density"):
        drillstring.modes(with_overrides(thesis_config(), ["material.density=50.0"]), count=4)


def test_load_config_checks_the_file_and_its_overrides(tmp_path):
    path = tmp_path / "well.toml"
    cfg = thesis_config()
    cfg.gravity = 40.0                                  # valid (>= 0), implausible
    cfg.save(path)
    with pytest.raises(ImplausibleError, match="gravity: 40 m/s"):
        load_config(path)
    assert load_config(path, ["gravity=9.81"]).gravity == 9.81
    with pytest.warns(ImplausibleWarning, match="gravity"):
        assert load_config(path, allow_implausible=True).gravity == 40.0
    # a study may still build any valid Config: no check in the validation
    assert Config.from_toml(path.read_text()).gravity == 40.0


# --- resolution checks -------------------------------------------------------------------

def test_the_thesis_cases_pass_the_resolution_checks_with_margin():
    # axial-torsional (Table 4.1): 12 modes up to 6.74 Hz; dt = 1e-3 s: 148 steps per period
    # of the highest, 0.0105 rad per step at 100 RPM (the full model: 166 modes up to
    # 4.68 Hz, 214 steps per period, 0.0052 rad per step at 50 RPM; computed in the report)
    cfg = axial_torsional_config()
    red = AxialTorsionalString(cfg).reduced_model
    f = red.modes.frequency_hz
    assert f.size == 12 and f.max() == pytest.approx(6.735, abs=1e-3)
    assert 1 / (f.max() * cfg.simulation.time_step) == pytest.approx(148.5, abs=0.1)
    assert red.top_speed * cfg.simulation.time_step == pytest.approx(0.01047, abs=1e-5)
    assert resolution_findings(cfg.simulation, red.top_speed, f, values_per_sample=32) == []
    for dt in (1e-4, 5e-4, 1e-3, 2e-3, 5e-3):          # the steps the tests and docs use
        sim = Simulation(t_end=100.0, time_step=dt, output_interval=0.01, window=[60.0, 100.0])
        assert resolution_findings(sim, red.top_speed, f) == [], dt


def test_the_thresholds_of_steps_per_period_and_rotation_per_step():
    # average acceleration: a period resolved by 10 steps is 3.2 % long, by 2 steps 57 %
    assert period_error(10) == pytest.approx(0.0320, abs=1e-4)
    assert period_error(2) == pytest.approx(0.5650, abs=1e-3)
    sim = Simulation(t_end=10.0, time_step=1e-3, output_interval=0.01, window=[5.0, 10.0])
    (f,) = resolution_findings(sim, 1.0, np.array([0.0, 200.0]))     # 5 steps per period
    assert not f.refused and f.parameter == "simulation.time_step" and "5 steps" in f.message
    (f,) = resolution_findings(sim, 1.0, np.array([0.0, 700.0]))     # 1.43 steps per period
    assert f.refused and "1.43 steps per period" in f.message and "at least 2" in f.message
    (f,) = resolution_findings(sim, 300.0, [1.0])                      # 0.3 rad per step
    assert not f.refused and "0.3 rad per step" in f.message
    (f,) = resolution_findings(sim, 1500.0, [1.0])                     # 1.5 rad per step
    assert f.refused and "1.5 rad per step" in f.message and "at most 1 rad" in f.message
    long = Simulation(t_end=1e5, time_step=1e-5, output_interval=1e-5, window=[0.0, 1.0])
    refused = [g.parameter for g in resolution_findings(long, 1.0, [1.0], values_per_sample=8)]
    assert refused == ["simulation.t_end", "simulation.output_interval"]   # 1e10 steps, 60 GiB
    with pytest.raises(ConfigError, match="shorter than one time step"):
        resolution_findings(sim, 1.0, [1.0], t_end=1e-4)


def test_a_time_step_that_cannot_resolve_the_retained_modes_is_refused(capsys, tmp_path):
    # every mode below 150 Hz with dt = 1e-2 s (both plausible): 0.7 steps per period
    args = ("simulate", "--t-end", "1", "--dt", "0.01", "--set",
            "simulation.modes.max_frequency_hz=150.0")
    rc, _, err = cli(capsys, *args)
    assert rc == 2 and len(err) == 1
    assert "config: simulation.time_step: 0.01 s gives 0." in err[0]
    assert "steps per period of the highest retained mode" in err[0]
    rc, _, err = cli(capsys, *args, "--allow-implausible", "-q", "--out", str(tmp_path))
    assert rc == 0 and any("steps per period" in line for line in err)
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "under-resolved"


def test_a_coarse_rotation_warns_and_the_run_stays_ok(capsys, tmp_path):
    # 300 RPM with dt = 1e-2 s: 0.31 rad per step, above the 0.1 rad of the warning
    rc, _, err = cli(capsys, "simulate", "--t-end", "2", "--dt", "0.01", "--rpm", "300", "-q",
                     "--out", str(tmp_path))
    assert rc == 0 and len(err) == 1 and "0.314 rad per step" in err[0], err
    assert err[0].startswith("drillstring: warning: config: simulation.time_step:")
    assert json.loads((tmp_path / "run.json").read_text())["warnings"] == [
        err[0].removeprefix("drillstring: warning: ")]
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "ok"


# --- true status ----------------------------------------------------------------------------

def _status(*overrides, t_end=4.0, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImplausibleWarning)
        r = drillstring.simulate(with_overrides(axial_torsional_config(), list(overrides)),
                                 t_end=t_end, allow_implausible=True, **kw)
    assert r.status == r.summary["status"] in STATUSES
    assert (r.summary["status_reason"] is None) == (r.status == "ok")
    return r


def test_a_run_that_lifts_off_at_the_first_step_is_not_ok():
    # 6 RPM: the initial axial speed 4.2e-3 m/s pulls the bit off the rock at once
    r = _status("operation.top_speed_hz=0.1")
    assert r.lift_off_time == pytest.approx(1e-3) and r.status == "lifted-off-at-start"
    assert _status("operation.top_speed_hz=0.1", lift_off="stop").status == "lifted-off"


def test_a_bit_that_leaves_the_rock_for_good_is_off_bottom():
    r = _status("operation.static_bit_force=0.0")
    assert r.status == "off-bottom" and "did not come back" in r.summary["status_reason"]
    r = _status("operation.top_speed_hz=0.05")           # bouncing, never on the rock
    assert r.status == "off-bottom" and "throughout the steady window" in \
        r.summary["status_reason"]


def test_undefined_measures_are_not_ok_and_not_an_error():
    # 1 kN on the bit: the bit does not advance on average, so no damage per metre (4-54)
    r = _status("operation.static_bit_force=1000.0")
    assert r.status == "measures-undefined" and "advance" in r.summary["status_reason"]


def test_the_default_runs_are_ok_with_finite_measures():
    r = _status(t_end=4.0)
    assert r.status == "ok" and measures_status(r.summary) == ("ok", None)
    assert all(math.isfinite(v) for v in r.summary.values()
               if isinstance(v, float) and not isinstance(v, bool))


def test_nan_in_the_measures_is_non_finite_but_a_static_failure_is_not():
    assert measures_status({"mean_rop_m_s": float("nan")})[0] == "non-finite"
    assert measures_status({"x": {"y": [1.0, float("-inf")]}}) == (
        "non-finite", "NaN or infinite measures: x.y.1")
    assert measures_status({"fatigue_damage": math.inf,
                            "fatigue_damage_by_cycles": {"rainflow": math.inf}})[0] == "ok"
