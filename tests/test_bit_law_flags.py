"""``--bit-law NAME`` on every command that simulates (issue 16; docs/bit-rock-laws.md):
optimize (deterministic and robust), sweep, identify, convergence and top-drive-map set
``bitrock.law`` of every run, as simulate and montecarlo do (one rule,
drillstring.api.preflight.with_run_options); rgd stays axial-torsional and imposed-speed only."""

import json

import pytest
import zarr

import drillstring
from drillstring.cli import build_parser, main
from drillstring.config import Config, ConfigError, axial_torsional_config
from drillstring.config import with_overrides as over


def cli(capsys, *args):
    rc = main(list(args))
    out = capsys.readouterr()
    return rc, out.out, out.err.strip().splitlines()


def _law(folder):
    return Config.from_toml((folder / "config.toml").read_text()).bitrock.law


@pytest.mark.parametrize("command", ["simulate", "montecarlo", "identify", "optimize", "sweep",
                                     "convergence", "top-drive-map"])
def test_every_command_that_simulates_has_the_flag(command):
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    (flag,) = [a for a in sub._actions if "--bit-law" in a.option_strings]
    assert set(flag.choices) == {"thesis", "friction-3-33", "detournay", "stribeck", "rgd"}


def test_optimize_runs_the_law(tmp_path):
    cfg = over(axial_torsional_config(), ["simulation.t_end=4.0", "simulation.window=[2.0, 4.0]"])
    point = {"rpm": [100], "fc": [100e3], "workers": 1}
    law = drillstring.optimize(cfg, bit_law="stribeck", **point)
    thesis = drillstring.optimize(cfg, **point)
    assert law.config.bitrock.law == "stribeck" and thesis.config.bitrock.law == "thesis"
    # another law, another rate of penetration at the same point
    assert law.grid[0].J_m_s != pytest.approx(thesis.grid[0].J_m_s, rel=1e-3)
    robust = drillstring.optimize(cfg, robust=True, samples=1, store=tmp_path, bit_law="stribeck",
                                  **point)
    (store,) = tmp_path.glob("*.zarr")
    stored = Config.from_toml(zarr.open_group(str(store), mode="r").attrs["config"])
    assert stored.bitrock.law == "stribeck" and robust.grid[0].n_done == 1


class _Reached(Exception):
    """Raised in place of a long study: the configuration it was given."""


def _capture(monkeypatch, target, name):
    def stop(cfg, *args, **kwargs):
        raise _Reached(cfg.bitrock.law)
    monkeypatch.setattr(target, name, stop)


@pytest.mark.parametrize("mode", ["--deterministic", "--robust"])
def test_optimize_passes_the_flag(monkeypatch, tmp_path, mode):
    from drillstring.studies import optimize as opt
    _capture(monkeypatch, opt, "deterministic_study")      # the first thing both run
    with pytest.raises(_Reached, match=r"^detournay$"):
        main(["optimize", mode, "--bit-law", "detournay", "--out", str(tmp_path)])


def test_sweep_runs_the_law_in_every_variant(capsys, tmp_path):
    sweep = ("sweep", "--model", "axial-torsional", "--set", "bitrock.torque_multiplier=1,2",
             "--t-end", "1", "--workers", "1", "--json")
    rc, out, _ = cli(capsys, *sweep, "--bit-law", "stribeck", "--out", str(tmp_path / "f"))
    assert rc == 0 and _law(tmp_path / "f") == "stribeck"
    rc, thesis, _ = cli(capsys, *sweep, "--out", str(tmp_path / "t"))
    torque = [[r["mean_torque_on_bit_n_m"] for r in json.loads(x)["records"]]
              for x in (out, thesis)]
    for law, base in zip(*torque, strict=True):      # every variant runs the other law
        assert law != pytest.approx(base, rel=1e-3)


def test_top_drive_map_runs_the_law(capsys, tmp_path):
    rc, _, err = cli(capsys, "top-drive-map", "--rpm", "100", "--controllers", "imposed",
                     "--t-end", "1", "--bit-law", "stribeck", "-q", "--out", str(tmp_path))
    assert rc == 0, err
    assert _law(tmp_path) == "stribeck"


def test_identify_runs_the_law(monkeypatch, tmp_path):
    from drillstring.identification import estimator
    _capture(monkeypatch, estimator, "run")
    with pytest.raises(_Reached, match=r"^detournay$"):
        drillstring.identify(synthetic_delta=0.06, ensembles=tmp_path, bit_law="detournay")
    with pytest.raises(_Reached, match=r"^stribeck$"):
        main(["identify", "--synthetic-delta", "0.06", "--bit-law", "stribeck", "--out",
              str(tmp_path)])


def test_convergence_runs_the_law(monkeypatch, tmp_path):
    from drillstring.studies import convergence as cv
    monkeypatch.setattr(cv, "mode_variants", lambda cfg, modes: [])
    _capture(monkeypatch, cv, "run_study")
    with pytest.raises(_Reached, match=r"^stribeck$"):
        drillstring.convergence(modes=[4, 8], bit_law="stribeck")
    with pytest.raises(_Reached, match=r"^detournay$"):
        main(["convergence", "--modes", "4,8", "--bit-law", "detournay", "--out",
              str(tmp_path)])


# the regenerative law runs in both models, with the imposed top speed only
@pytest.mark.parametrize("argv", [
    ("simulate", "--model", "full", "--top-drive", "stiff-pi"),
    ("sweep", "--set", "bitrock.torque_multiplier=1", "--top-drive", "z-torque"),  # full model
    ("top-drive-map", "--controllers", "imposed,stiff-pi"),            # a top drive
    ("optimize", "--deterministic", "--top-drive", "soft-torque"),
], ids=["simulate-full", "sweep-full", "top-drive-map", "optimize"])
def test_rgd_is_refused_where_it_cannot_run_in_one_line(capsys, tmp_path, argv):
    rc, out, err = cli(capsys, *argv, "--bit-law", "rgd", "--out", str(tmp_path / "x"))
    assert rc == 2 and out == "" and len(err) == 1, err
    assert "rgd" in err[0] and not (tmp_path / "x").exists()


def test_an_unknown_law_is_refused_by_the_api():
    with pytest.raises(ConfigError, match="unknown law 'nope'") as err:
        drillstring.optimize(rpm=[100], fc=[100e3], bit_law="nope")
    assert err.value.parameter == "bit_law"
