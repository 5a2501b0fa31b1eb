"""Library errors name the Python parameter (``ConfigError.parameter``, at the start of the
message), never a command-line flag; the command line names its flag instead, in one line with
exit status 2 (:mod:`drillstring.cli.errors`)."""

import math
import pickle
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from drillstring.api.torque_drag import torque_drag
from drillstring.cli import build_parser, main
from drillstring.cli.errors import PARAMETER_DESTS, command_parser, flag_for, message
from drillstring.config import Config, ConfigError, axial_torsional_config, with_overrides
from drillstring.identification import likelihood as lk
from drillstring.identification.ensembles import (
    Ensemble,
    Experiment,
    _missing,
    frequency_grid,
    observed_experiment,
)
from drillstring.identification.estimator import identify
from drillstring.identification.estimator import run as run_identification
from drillstring.identification.observation import block_scales, parse_quantities
from drillstring.identification.records import (
    ObservedRecord,
    check_mean_speed,
    on_model_grid,
    read_observed,
)
from drillstring.stochastic.adapters import make_adapter
from drillstring.stochastic.runner import dask_client, run_montecarlo
from drillstring.stochastic.uncertainty import Uncertainty
from drillstring.studies import convergence as cv
from drillstring.studies import sweep as sw
from drillstring.studies.optimize import parse_grid

AT = axial_torsional_config()
THESIS = Config()
# a 50 s record sampled at 500 Hz (bit speed, rad/s) and a coarse one (1 Hz)
T = np.arange(0.0, 50.0 + 1e-9, 0.002)
RECORD = ObservedRecord(T, {"bit_speed": 10.472 + np.sin(T)}, "rig.csv",
                        {"time": "s", "bit_speed": "rad/s"})
COARSE = ObservedRecord(np.arange(5.0), {"bit_speed": np.full(5, 10.0)}, "coarse.csv",
                        {"time": "s", "bit_speed": "rad/s"})


def _family(n: int, deltas, seed: int = 3):
    """Ensembles W = M + delta Z A of a linear Gaussian model of rank 20."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((20, 40)) * np.linspace(1.0, 0.3, 20)[:, None]
    m = 50.0 + rng.standard_normal(40)
    return [Ensemble(d, Path("-"), m + d * rng.standard_normal((n, 20)) @ A, m, np.zeros(2),
                     np.zeros(n), n, 0) for d in deltas], m


ENS, M = _family(40, [0.04, 0.08])
RED = lk.reduce(ENS[0].observations)


def _identification(tmp, deltas=(0.02, 0.05), samples=20, **kw):
    kw.setdefault("synthetic_delta", 0.05)
    return run_identification(AT, list(deltas), samples, 0, tmp / "ensembles", **kw)


# (the command whose flag sets the parameter, that flag, the parameter, the failing call)
CASES = [
    # stochastic: uncertainty, runner, adapters
    ("montecarlo", "--delta-bitrock", "uncertainty.bitrock",
     lambda tmp: Uncertainty(bitrock=0.9).check(8)),
    ("montecarlo", "--delta-mass", "uncertainty.mass",
     lambda tmp: Uncertainty(mass=-0.1).check(8)),
    ("optimize", "--delta-damping", "uncertainty.damping",
     lambda tmp: Uncertainty(damping=0.95).check(8)),
    ("optimize", "--delta-stiffness", "uncertainty.stiffness",
     lambda tmp: Uncertainty(stiffness=0.9).check(8)),
    ("montecarlo", "--samples", "samples",
     lambda tmp: run_montecarlo(AT, Uncertainty(), 0, 0, tmp / "s.zarr")),
    ("montecarlo", "--flush-interval", "flush_interval",
     lambda tmp: run_montecarlo(AT, Uncertainty(), 1, 0, tmp / "s.zarr", flush_interval=-1.0)),
    ("montecarlo", "--model", "model",
     lambda tmp: run_montecarlo(AT, Uncertainty(), 1, 0, tmp / "s.zarr", model="3d")),
    ("montecarlo", "--model", "model", lambda tmp: make_adapter("3d", AT)),
    # identification: records, ensembles, likelihood, estimator, observation
    ("identify", "--observed", "observed", lambda tmp: read_observed(tmp / "none.csv")),
    ("identify", "--observed-window", "observed_window",
     lambda tmp: on_model_grid(RECORD, np.arange(40.0, 60.0, 0.01), 1.5)),
    ("identify", "--observed", "observed",
     lambda tmp: on_model_grid(COARSE, np.arange(0.0, 4.0, 0.01), 1.5)),
    ("identify", "--observed", "observed",
     lambda tmp: check_mean_speed(np.full(10, 100.0), 10.472)),
    ("identify", "--band", "band", lambda tmp: frequency_grid((1.0, 0.5))),
    ("identify", "--n-omega", "n_omega", lambda tmp: frequency_grid((0.0, 1.5), 1)),
    ("identify", "--observe", "observe",
     lambda tmp: _missing(xr.Dataset(), tmp / "s.zarr", ("rop",))),
    ("identify", "--observed-window", "observed_window",
     lambda tmp: observed_experiment(RECORD, AT, np.arange(0.0, 10.0 + 1e-9, 0.01),
                                     np.linspace(0.0, 1.5, 8), window=(0.0, 5.0))),
    ("identify", "--epsilon", "epsilon", lambda tmp: lk.n_red_for_accuracy(RED, 1.5)),
    ("identify", "--likelihood", "kind",
     lambda tmp: lk.component_terms(RED, ENS[0].observations, M, kind="gauss")),
    ("identify", "--level", "level",
     lambda tmp: lk.credible_interval([0.1, 0.2], [0.5, 0.5], 1.5)),
    ("identify", "--deltas", "deltas", lambda tmp: _identification(tmp, deltas=[0.05])),
    ("identify", "--deltas", "deltas", lambda tmp: _identification(tmp, deltas=[0.02, 0.9])),
    ("identify", "--synthetic-delta", "synthetic_delta",
     lambda tmp: _identification(tmp, synthetic_delta=0.7)),
    ("identify", "--samples", "samples", lambda tmp: _identification(tmp, samples=8)),
    ("identify", "--experiment-seed", "experiment_seed",
     lambda tmp: _identification(tmp, experiment_seed=0)),
    ("identify", "--observe", "observe", lambda tmp: parse_quantities(" , ")),
    ("identify", "--observe", "observe", lambda tmp: parse_quantities("bit_speed,depth")),
    ("identify", "--observe", "observe", lambda tmp: parse_quantities("rop,rop")),
    ("identify", "--observe", "observe",
     lambda tmp: block_scales([np.column_stack([np.arange(6.0), np.ones(6)])], 2)),
    ("identify", "--deltas", "deltas", lambda tmp: parse_grid("0.01:0.1", "deltas")),
    # studies: convergence, optimize, sweep
    ("convergence", "--elements", "elements", lambda tmp: cv.parse_elements("1", THESIS)),
    ("convergence", "--elements", "elements", lambda tmp: cv.parse_elements(" , ", THESIS)),
    ("convergence", "--elements", "elements",
     lambda tmp: cv.parse_elements("28,x", THESIS)),
    ("convergence", "--elements", "elements",
     lambda tmp: cv.parse_elements("20:10:4", THESIS)),
    ("convergence", "--elements", "elements",
     lambda tmp: cv.parse_elements("16+x,28", THESIS)),
    ("convergence", "--elements", "elements",
     lambda tmp: cv.parse_elements("16+12+3,56", THESIS)),
    ("convergence", "--elements", "elements", lambda tmp: cv.parse_elements("56", THESIS)),
    ("convergence", "--modes", "modes", lambda tmp: cv.parse_modes("50")),
    ("convergence", "--modes", "modes", lambda tmp: cv.parse_modes("50:10:5")),
    ("convergence", "--elements", "meshes",
     lambda tmp: cv.mesh_variants(THESIS, [(8, 8, 8), (9, 9, 9)], 2.5)),
    ("convergence", "--modes", "counts", lambda tmp: cv.mode_variants(THESIS, [5])),
    ("optimize", "--rpm", "rpm", lambda tmp: parse_grid("80:x", "rpm")),
    ("optimize", "--fc", "fc", lambda tmp: parse_grid("-1,2", "fc")),
    ("sweep", "--set", "sets", lambda tmp: sw.parse_set("simulation.t_end")),
    ("sweep", "--set", "sets", lambda tmp: sw.split_values("1,,2")),
    ("sweep", "--set", "sets", lambda tmp: sw.build_variants([("a", ["1"]), ("a", ["2"])])),
    ("sweep", "--set", "sets", lambda tmp: sw.build_variants([])),
    ("sweep", "--combine", "combine",
     lambda tmp: sw.build_variants([("a", ["1"])], "cartesian")),
    ("sweep", "--combine", "combine",
     lambda tmp: sw.build_variants([("a", ["1", "2"]), ("b", ["1", "2", "3"])], "zip")),
    ("sweep", "--model", "model", lambda tmp: sw.run_sweep(AT, [], model="3d")),
    ("sweep", "--window", "window",
     lambda tmp: sw.run_sweep(AT, [], model="axial-torsional", t_end=60.0,
                              window=(10.0, 100.0))),
    # torque and drag
    ("torque-drag", "--wob", "wob", lambda tmp: torque_drag(wob=-1.0)),
    ("torque-drag", "--tob", "tob", lambda tmp: torque_drag(tob=math.nan)),
    ("torque-drag", "--friction", "friction", lambda tmp: torque_drag(friction=[0.2, -0.1])),
    ("torque-drag", "--friction", "friction", lambda tmp: torque_drag(friction=[])),
    ("torque-drag", "--step", "step", lambda tmp: torque_drag(step=0.0)),
    ("torque-drag", "--depths", "depths", lambda tmp: torque_drag(depths=0)),
]
IDS = [f"{c[2]}-{k}" for k, c in enumerate(CASES)]


@pytest.mark.parametrize("command, flag, parameter, call", CASES, ids=IDS)
def test_library_errors_name_the_parameter_and_no_flag(command, flag, parameter, call,
                                                       tmp_path):
    with pytest.raises(ConfigError) as info:
        call(tmp_path)
    err = info.value
    text = str(err)
    assert err.parameter == parameter
    assert text.startswith((f"{parameter} = ", f"{parameter}: ")), text
    assert "--" not in text and "\n" not in text
    assert not (tmp_path / "ensembles").exists()   # input errors come before any work


@pytest.mark.parametrize("command, flag, parameter, call", CASES, ids=IDS)
def test_the_command_line_names_the_flag_of_the_parameter(command, flag, parameter, call,
                                                          tmp_path):
    with pytest.raises(ConfigError) as info:
        call(tmp_path)
    text = str(info.value)
    rest = text.removeprefix(f"{parameter} = ").removeprefix(f"{parameter}: ")
    assert message(info.value, build_parser(), command) == f"{flag}: {rest}"


def test_the_parameter_survives_pickling_across_processes():
    err = pickle.loads(pickle.dumps(ConfigError("level = 2 is outside (0, 1)", "level")))
    assert isinstance(err, ConfigError) and err.parameter == "level"
    assert str(err) == "level = 2 is outside (0, 1)"
    assert ConfigError("anything").parameter is None


def test_an_unreachable_scheduler_is_named_by_its_parameter():
    with pytest.raises(ConfigError) as info, dask_client(scheduler="tcp://127.0.0.1:9"):
        pass
    assert info.value.parameter == "scheduler"
    assert str(info.value).startswith("scheduler = 'tcp://127.0.0.1:9' cannot be reached")
    assert message(info.value, build_parser(), "montecarlo").startswith(
        "--scheduler: 'tcp://127.0.0.1:9' cannot be reached")


def test_errors_without_one_parameter_name_no_flag(tmp_path):
    """Messages that are not about one parameter name the Python arguments or none."""
    with pytest.raises(ConfigError) as info:
        _identification(tmp_path, synthetic_delta=None)   # neither synthetic nor observed
    assert info.value.parameter is None and "--" not in str(info.value)
    assert "synthetic_delta" in str(info.value) and "observed" in str(info.value)
    few, m = _family(12, [0.04, 0.08])
    with pytest.raises(ConfigError, match="at least 13 per δ") as info:
        identify(few, [Experiment("x", m, 0.06)])
    assert "--" not in str(info.value)
    with pytest.raises(ConfigError, match="need at least 10 per δ") as info:
        lk.reduce(few[0].observations[:6])
    assert "--" not in str(info.value)
    # a fold (12 of 15 realisations) of rank 11 cannot hold 13 components
    ens, m = _family(15, [0.04, 0.08])
    with pytest.raises(ConfigError, match="fold's ensemble has rank 11") as info:
        identify(ens, [Experiment("x", m, 0.06)], n_red=13, bootstrap=0)
    assert "--" not in str(info.value) and info.value.parameter is None


def test_a_store_of_another_model_or_settings_is_refused_without_flags(tmp_path):
    cfg = with_overrides(AT, ["simulation.t_end=20.0", "simulation.window=[10.0, 20.0]"])
    store = tmp_path / "s.zarr"
    run_montecarlo(cfg, Uncertainty(), 1, 0, store, workers=1)
    for kw in ({"model": "full"}, {"seed": 1}):
        args = {"seed": 0, "model": "axial-torsional", **kw}
        with pytest.raises(ConfigError, match="refusing to mix") as info:
            run_montecarlo(cfg, Uncertainty(), 1, args["seed"], store, workers=1,
                           model=args["model"])
        assert "--" not in str(info.value)


def test_the_first_stored_instant_is_named_by_its_parameter():
    small = with_overrides(THESIS, ["sections.0.elements=4", "sections.1.elements=3",
                                    "full_model.fluid=false", "simulation.modes.lateral=6",
                                    "simulation.modes.torsional=2", "simulation.modes.axial=2"])
    variants = cv.mode_variants(small, [11, 13])
    with pytest.raises(ConfigError) as info:
        cv.run_study(small, variants, "modes", t_end=0.2, t_from=5.0)
    assert info.value.parameter == "t_from"
    assert str(info.value).startswith("t_from = 5.0 s is after the last stored instant")
    assert message(info.value, build_parser(), "convergence").startswith(
        "--from: 5.0 s is after the last stored instant")


def test_configuration_keys_keep_their_name():
    """An error about a configuration key names the key (and sets it as the parameter), on
    the command line too, even where a flag sets the same value (simulate --dt)."""
    for override, key in (("simulation.time_step=-1.0", "simulation.time_step"),
                          ("simulation.nope=1", "simulation.nope"),
                          ("sections.5.elements=3", "sections.5"),
                          ("material=unobtainium", "material")):
        with pytest.raises(ConfigError) as info:
            with_overrides(AT, [override])
        assert info.value.parameter == key
        assert str(info.value).startswith(f"config: {key}: ")
        assert message(info.value, build_parser(), "simulate") == str(info.value)


def test_parameters_without_a_flag_in_the_running_command_keep_their_name():
    parser = build_parser()
    err = ConfigError("samples = 0 is below 1 (at least one realisation)", "samples")
    assert message(err, parser, "montecarlo").startswith("--samples: 0 is below 1")
    assert message(err, parser, "simulate") == str(err)   # simulate has no --samples
    assert message(ValueError("samples = 0"), parser, "montecarlo") == "samples = 0"
    assert message(ConfigError("no parameter"), parser, "montecarlo") == "no parameter"
    assert flag_for(command_parser(parser, "stats"), "store") is None   # a positional
    assert command_parser(parser, "nope") is None


def test_every_table_entry_names_a_flag_of_some_command():
    parser = build_parser()
    commands = [c for c in ("montecarlo", "optimize", "identify", "convergence")
                if command_parser(parser, c) is not None]
    for parameter in PARAMETER_DESTS:
        flags = {flag_for(command_parser(parser, c), parameter) for c in commands} - {None}
        assert flags, parameter


CLI_CASES = [
    (["montecarlo", "--samples", "2", "--delta-bitrock", "0.9"], "--delta-bitrock: 0.9 is"),
    (["montecarlo", "--samples", "2", "--delta-stiffness", "0.9"], "--delta-stiffness: 0.9 is"),
    (["montecarlo", "--config", str(Path(__file__).resolve().parent.parent / "examples"
                                    / "s_shaped_well.toml"), "--samples", "2",
      "--delta-friction", "-0.5"], "--delta-friction: -0.5 must be"),
    (["montecarlo", "--samples", "2", "--flush-interval", "-1"], "--flush-interval: -1.0 is"),
    (["identify", "--synthetic-delta", "0.7"], "--synthetic-delta: 0.7 lies outside"),
    (["identify", "--synthetic-delta", "0.06", "--deltas", "0.02,0.9"], "--deltas: [0.9] lie"),
    (["identify", "--synthetic-delta", "0.06", "--deltas", "0.05"], "--deltas: [0.05] holds"),
    (["identify", "--synthetic-delta", "0.06", "--deltas", "0.05:"], "--deltas: '0.05:' is"),
    (["identify", "--synthetic-delta", "0.06", "--samples", "8"], "--samples: 8 realisations"),
    (["identify", "--synthetic-delta", "0.06", "--experiment-seed", "0"],
     "--experiment-seed: 0 is the ensembles' seed"),
    (["identify", "--observed", "none.csv"], "--observed: file not found: none.csv"),
    (["identify", "--synthetic-delta", "0.06", "--observe", "depth"],
     "--observe: unknown quantity depth"),
    (["identify", "--synthetic-delta", "0.06", "--band=-1:1"], "--band: (-1.0, 1.0) Hz"),
    (["convergence", "--elements", "56"], "--elements: '56' gives a single mesh"),
    (["convergence", "--elements", "28,x"], "--elements: 'x' is none of"),
    (["convergence", "--modes", "5,167"], "--modes: 5 modes is fewer than"),
    (["optimize", "--deterministic", "--rpm", "80:x"], "--rpm: '80:x' is neither"),
    (["optimize", "--deterministic", "--fc=-1,2"], "--fc: '-1,2' holds"),
    (["sweep", "--set", "simulation.t_end"], "--set: 'simulation.t_end' is not of the form"),
    (["sweep", "--set", "a=1", "--set", "a=2"], "--set: a given twice"),
    (["sweep", "--set", "a=1,2", "--set", "b=1,2,3", "--combine", "zip"],
     "--combine: 'zip' pairs lists of one length"),
    (["sweep", "--set", "operation.static_bit_force=1e5,2e5", "--window", "10:100"],
     "--window: (10.0, 100.0) s does not satisfy"),
    (["simulate", "--set", "simulation.time_step=-1.0"], "config: simulation.time_step: "),
]


@pytest.mark.parametrize("argv, start", CLI_CASES, ids=[" ".join(a) for a, _ in CLI_CASES])
def test_the_command_line_prints_one_line_naming_the_flag(argv, start, tmp_path, capsys,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc = main(["-q", *argv, "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"drillstring: error: {start}"), err
    assert " (hint: " in err
    assert not (tmp_path / "out" / "ensembles").exists()
