"""The checks before a study runs (issue 18, item 3; drillstring.api.preflight): montecarlo,
identify, optimize (deterministic and robust), sweep and top-drive-map refuse an implausible
value or a time step that cannot resolve the model in one line (exit 2) before anything runs,
and with --allow-implausible run and record the warning (run.json, the stores); an ensemble's
realisation is done only when its bit drills (post.status)."""

import json

import pytest
import zarr

import drillstring
from drillstring.cli import main
from drillstring.config import ImplausibleError, ImplausibleWarning, axial_torsional_config
from drillstring.config import with_overrides as over
from drillstring.stochastic.store import DONE, FAILED, NOT_DRILLING, open_store

# every mode below 150 Hz with dt = 1e-2 s (both plausible): 0.7 steps per period of the highest
UNDER_RESOLVED = ("--set", "simulation.time_step=0.01", "--set", "simulation.output_interval=0.01",
                  "--set", "simulation.modes.max_frequency_hz=150.0")
SHORT = ("--set", "simulation.t_end=1.0", "--set", "simulation.window=[0.5, 1.0]")
# one store, one grid point, one variant, one run: tiny
COMMANDS = {
    "montecarlo": ("montecarlo", "--samples", "1", "--workers", "1", *SHORT),
    "identify": ("identify", "--synthetic-delta", "0.06", "--deltas", "0.03,0.09",
                 "--samples", "13", "--t-end", "2", "--window", "1:2", "--bootstrap", "0",
                 "--n-omega", "20", "--workers", "1"),
    "optimize-deterministic": ("optimize", "--deterministic", "--rpm", "100", "--fc", "100e3",
                               "--workers", "1", *SHORT),
    "optimize-robust": ("optimize", "--robust", "--rpm", "100", "--fc", "100e3", "--samples",
                        "1", "--workers", "1", *SHORT),
    "sweep": ("sweep", "--model", "axial-torsional", "--set", "bitrock.torque_multiplier=1",
              "--t-end", "1", "--workers", "1"),
    "top-drive-map": ("top-drive-map", "--rpm", "100", "--controllers", "imposed", "--t-end",
                      "1"),
}


def cli(capsys, *args):
    rc = main(list(args))
    out = capsys.readouterr()
    return rc, out.out, out.err.strip().splitlines()


def _out(name, tmp_path):
    return str(tmp_path / ("mc.zarr" if name == "montecarlo" else "run"))


@pytest.mark.parametrize("name", COMMANDS)
def test_an_under_resolved_time_step_is_refused_in_one_line_before_anything_runs(
        capsys, tmp_path, name):
    rc, out, err = cli(capsys, *COMMANDS[name], *UNDER_RESOLVED, "--out", _out(name, tmp_path))
    assert rc == 2 and out == "" and len(err) == 1, err
    assert "config: simulation.time_step: 0.01 s gives 0." in err[0]
    assert "steps per period of the highest retained mode" in err[0]
    assert "--allow-implausible runs it anyway" in err[0]
    assert not (tmp_path / "mc.zarr").exists() and not (tmp_path / "run").exists()


@pytest.mark.parametrize("name", COMMANDS)
def test_an_implausible_value_is_refused_in_one_line(capsys, tmp_path, name):
    # (optimize's grid sets the top speed: its points are checked, see the API test below)
    given = ("--set", "material.young_modulus=1e13")
    rc, out, err = cli(capsys, *COMMANDS[name], *given, "--out", _out(name, tmp_path))
    assert rc == 2 and out == "" and len(err) == 1, err
    assert "config: material.young_modulus: 1e+13 Pa is outside the plausible range" in err[0]


def _store_warnings(path):
    return json.loads(zarr.open_group(str(path), mode="r").attrs["warnings"])


# a limit of the constraints only (the dynamics unchanged): cheap to run anyway
LAX_LIMIT = ("--set", "integrity.stick_slip_limit=20.0")


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "identify"
                                  else n for n in COMMANDS])      # identify: ~20 s
def test_allow_implausible_runs_and_records_the_warning(capsys, tmp_path, name):
    out = _out(name, tmp_path)
    rc, _, err = cli(capsys, *COMMANDS[name], *LAX_LIMIT, "--allow-implausible", "-q",
                     "--out", out)
    assert rc == 0, err
    warned = [line.removeprefix("drillstring: warning: ") for line in err
              if line.startswith("drillstring: warning: ")]
    assert warned == ["config: integrity.stick_slip_limit: 20 is outside the plausible range "
                      "0.05 to 10 (run anyway: implausible inputs allowed)"], err
    if name == "montecarlo":
        run = json.loads(zarr.open_group(out, mode="r").attrs["run"])
        assert run["warnings"] == warned and _store_warnings(out) == warned
        return
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["warnings"] == warned
    stores = [*(tmp_path / "run").glob("*/*.zarr")]
    if name in ("identify", "optimize-robust"):       # the study's stores record it too
        assert stores and all(_store_warnings(s) == warned for s in stores)


def test_an_under_resolved_ensemble_runs_anyway_and_its_store_says_so(capsys, tmp_path):
    out = str(tmp_path / "mc.zarr")
    rc, _, err = cli(capsys, *COMMANDS["montecarlo"], *UNDER_RESOLVED, "--allow-implausible",
                     "-q", "--out", out)
    assert rc == 0, err
    warned = [line.removeprefix("drillstring: warning: ") for line in err
              if line.startswith("drillstring: warning: ")]
    assert any("steps per period of the highest retained mode" in w
               and "(run anyway: implausible inputs allowed)" in w for w in warned), err
    run = json.loads(zarr.open_group(out, mode="r").attrs["run"])
    assert run["warnings"] == warned == _store_warnings(out)


def test_the_api_functions_check_before_they_run(tmp_path):
    bad = over(axial_torsional_config(), ["simulation.time_step=0.01",
                                          "simulation.output_interval=0.01",
                                          "simulation.modes.max_frequency_hz=150.0"])
    for call in (lambda: drillstring.monte_carlo(bad, samples=1, out=tmp_path / "s.zarr"),
                 lambda: drillstring.optimize(bad, rpm=[100], fc=[100e3]),
                 lambda: drillstring.sweep(bad, sets={"bitrock.torque_multiplier": [1]},
                                           model="axial-torsional", t_end=1.0),
                 lambda: drillstring.identify(bad, synthetic_delta=0.06, ensembles=tmp_path),
                 lambda: drillstring.top_drive_map(bad, rpm=[100.0], t_end=1.0)):
        with pytest.raises(ImplausibleError, match=r"simulation\.time_step") as err:
            call()
        assert err.value.parameter == "simulation.time_step"
    assert not any(tmp_path.iterdir())
    # a grid point beyond the plausible top speed is found before the grid runs
    with pytest.raises(ImplausibleError, match=r"operation\.top_speed_hz"):
        drillstring.optimize(rpm=[100, 400], fc=[100e3])


def test_a_realisation_whose_bit_lifts_off_at_the_first_step_is_not_done(tmp_path):
    # 6 RPM: the initial axial speed pulls the bit off the rock at the first step, it bounces
    # and comes back (tests/test_plausible.py: simulate's status "lifted-off-at-start")
    cfg = over(axial_torsional_config(), ["simulation.t_end=4.0", "simulation.window=[2.0, 4.0]",
                                          "operation.top_speed_hz=0.1"])
    mc = drillstring.monte_carlo(cfg, samples=1, delta_bitrock=0.01, out=tmp_path / "s.zarr",
                                 workers=1)
    assert (mc.done, mc.failed) == (0, 1)
    ds = open_store(tmp_path / "s.zarr")
    assert ds["status"].values[0] == FAILED and ds["failure"].values[0] == NOT_DRILLING
    stats = drillstring.statistics(tmp_path / "s.zarr")
    (reason,) = stats.excluded
    assert "lifted off at the first step" in reason
    # the default case drills: done
    ok = drillstring.monte_carlo(over(cfg, ["operation.top_speed_hz=1.6667"]), samples=1,
                                 delta_bitrock=0.01, out=tmp_path / "ok.zarr", workers=1)
    assert ok.done == 1 and open_store(tmp_path / "ok.zarr")["status"].values[0] == DONE


def test_the_api_warnings_reach_the_result_provenance():
    bad = over(axial_torsional_config(), ["simulation.time_step=0.01",
                                          "simulation.output_interval=0.01",
                                          "simulation.modes.max_frequency_hz=150.0",
                                          "simulation.t_end=1.0", "simulation.window=[0.5, 1.0]"])
    with pytest.warns(ImplausibleWarning):
        r = drillstring.optimize(bad, rpm=[100], fc=[100e3], workers=1,
                                 allow_implausible=True)
    assert any("steps per period" in w for w in r._provenance.warnings)
