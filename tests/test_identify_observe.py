"""Observing several quantities in the identification (issue 6): the default stays the thesis'
bit-speed spectrum (4-20) unscaled; several quantities are concatenated blocks, each divided by
the root of its mean ensemble variance; measured files need a column per quantity; a small CLI
run observing bit speed, ROP, WOB and TOB."""

import json

import numpy as np
import pytest

from drillstring.config import ConfigError
from drillstring.identification import ensembles as idn
from drillstring.identification.observation import (
    block_scales,
    observations,
    parse_quantities,
    stacked_observations,
)
from drillstring.identification.records import read_observed
from helpers import run_identify

ALL = "bit_speed,rop,weight_on_bit,torque_on_bit"


def test_default_observation_is_the_bit_speed_alone_unscaled():
    assert parse_quantities("bit_speed") == idn.DEFAULT_QUANTITIES == ("bit_speed",)
    t = np.arange(0.0, 20.0 + 1e-9, 0.01)
    x = np.vstack([np.sin(2 * np.pi * 0.4 * t), np.cos(2 * np.pi * 0.7 * t)])
    f = np.linspace(0.0, 1.5, 30)
    W = stacked_observations(t, {"bit_speed": x}, ("bit_speed",), (5.0, 20.0), f)
    np.testing.assert_array_equal(W, observations(t, x, (5.0, 20.0), f))
    np.testing.assert_array_equal(block_scales([W, 2 * W], 1), [1.0])


def test_parse_quantities_keeps_order_and_refuses_unknown_or_repeated():
    assert parse_quantities("rop, weight-on-bit,bit_speed") == ("rop", "weight_on_bit",
                                                                "bit_speed")
    for bad, msg in (("bit_speed,depth", "unknown quantity depth"), ("rop,rop", "repeated"),
                     (" , ", "at least one")):
        with pytest.raises(ConfigError, match=msg):
            parse_quantities(bad)


def test_stacked_blocks_scaled_to_equal_mean_variance_whatever_their_units():
    # speed ~ 1 rad/s and force ~ 1e5 N: unscaled, the force block would hold all the variance
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    f = np.linspace(0.0, 1.5, 16)
    ens = []
    for spread in (0.5, 1.0, 2.0):
        a = 1.0 + spread * rng.standard_normal((40, 1))
        series = {"bit_speed": a * np.sin(2 * np.pi * 0.5 * t),
                  "weight_on_bit": 1e5 * (1.0 + spread * rng.standard_normal((40, 1)))
                  * np.sin(2 * np.pi * 0.8 * t)}
        ens.append(stacked_observations(t, series, ("bit_speed", "weight_on_bit"), (0.0, 10.0),
                                        f))
    assert ens[-1].shape == (40, 2 * f.size)  # blocks in the order of the quantities
    np.testing.assert_array_equal(ens[-1][:, f.size:],
                                  observations(t, series["weight_on_bit"], (0.0, 10.0), f))
    s = block_scales(ens, 2)
    assert s[1] / s[0] > 1e4
    scaled = [W / np.repeat(s, f.size) for W in ens]
    traces = np.mean([W.reshape(40, 2, -1).var(axis=0, ddof=1).sum(axis=1) for W in scaled],
                     axis=0)
    np.testing.assert_allclose(traces, [1.0, 1.0], rtol=1e-12)  # definition, to rounding
    with pytest.raises(ConfigError, match="does not vary"):
        block_scales([np.hstack([W[:, :f.size], np.ones((40, f.size))]) for W in ens], 2)


def test_observed_file_with_several_quantities_in_field_units(tmp_path):
    t = np.arange(0.0, 4.0, 0.01)
    csv = tmp_path / "rig.csv"
    csv.write_text("time [s],bit_speed [rpm],rop [m/h],weight_on_bit [kN],"
                   "torque_on_bit [kft.lbf]\n" + "".join(
                       f"{a:.2f},100,36,50,2\n" for a in t))
    rec = read_observed(csv, parse_quantities(ALL))
    assert rec.bit_speed[0] == pytest.approx(100 * 2 * np.pi / 60)
    assert rec.series["rop"][0] == pytest.approx(0.01)
    assert rec.series["weight_on_bit"][0] == pytest.approx(5e4)
    assert rec.series["torque_on_bit"][0] == pytest.approx(2 * 1355.8179483314)
    assert rec.units["torque_on_bit"] == "kft.lbf"
    with pytest.raises(ConfigError, match=r"missing column\(s\) weight_on_bit; the header"):
        read_observed(_without(csv, "weight_on_bit"), ("bit_speed", "weight_on_bit"))


def _without(csv, column):
    lines = csv.read_text().splitlines()
    cols = lines[0].split(",")
    k = next(i for i, c in enumerate(cols) if c.startswith(column))
    out = csv.with_name("without.csv")
    out.write_text("\n".join(",".join(c for i, c in enumerate(r.split(",")) if i != k)
                             for r in lines) + "\n")
    return out


def test_identify_cli_observing_four_quantities(tmp_path):
    ens = tmp_path / "ens"
    common = ["--deltas", "0.02,0.06,0.1", "--samples", "20", "--t-end", "30", "--window",
              "10:30", "--ensembles", str(ens), "--workers", "1", "--bootstrap", "10"]
    r = run_identify("--synthetic-delta", "0.06", "--experiments", "2", "--observe", ALL, "--json",
                     "--out", str(tmp_path / "syn"), *common)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    obs = out["observation"]
    assert obs["quantities"] == ALL.split(",") and obs["units"] == "1"
    assert set(obs["scales"]) == set(ALL.split(",")) and all(v > 0 for v in
                                                             obs["scales"].values())
    assert out["delta_opt"] in out["delta_grid"] and sum(out["posterior"]) == pytest.approx(1)
    assert (tmp_path / "syn" / "spectrum_envelope.png").is_file()
    # the scales are the definition's: each block's mean ensemble variance is 1 after scaling
    f = idn.frequency_grid(n_omega=250)
    q = parse_quantities(ALL)
    W = [idn.load_ensemble(idn.ensemble_store(ens, d, 20, 0), d, f, q).observations
         for d in out["delta_grid"]]
    np.testing.assert_allclose(block_scales(W, 4), [obs["scales"][k] for k in q], rtol=1e-10)
    assert W[0].shape == (20, 4 * f.size)
    # the default on the same stores: the bit speed alone, unscaled, as before
    bit = idn.load_ensemble(idn.ensemble_store(ens, 0.02, 20, 0), 0.02, f)
    np.testing.assert_array_equal(bit.observations, W[0][:, : f.size])
    # a measured record of the four quantities: the same likelihood as synthetic experiment 0
    from drillstring.stochastic.store import open_store

    ds = open_store(next(ens.glob("experiment_*.zarr")))
    cols = [ds["time"].values + 100.0] + [ds[k].values[0] for k in q]
    csv = tmp_path / "rig.csv"
    csv.write_text("time [s],bit_speed [rad/s],rop [m/s],weight_on_bit [N],"
                   "torque_on_bit [N m]\n" + "".join(",".join(f"{v:.12g}" for v in row) + "\n"
                                                     for row in zip(*cols, strict=True)))
    r = run_identify("--observed", str(csv), "--observed-window", "110:130", "--observe", ALL,
                     "--out", str(tmp_path / "obs"), *common)
    assert r.returncode == 0, r.stderr
    got = json.loads((tmp_path / "obs" / "identification.json").read_text())
    np.testing.assert_allclose(got["log_likelihood"], out["experiments"][0]["log_likelihood"],
                               atol=1e-6)
    r = run_identify("--observed", str(_without(csv, "rop")), "--observed-window", "110:130",
                     "--observe", ALL, "--out", str(tmp_path / "x"), *common)
    assert r.returncode == 2 and "missing column(s) rop" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = run_identify("--synthetic-delta", "0.06", "--observe", "bit_speed,depth", "--out",
                     str(tmp_path / "x"), *common)
    assert r.returncode == 2 and "unknown quantity depth" in r.stderr
