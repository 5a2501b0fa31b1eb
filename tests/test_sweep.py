"""Parameter studies (Section 3.7.3): parsing, variants, Table 3.9 presets, the bit-torque
multiplier, and the sweep command."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from drillstring.cli import main
from drillstring.config import (
    MATERIAL_PRESETS,
    BitRock,
    Config,
    ConfigError,
    axial_torsional_config,
    with_overrides,
)
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import integrate
from drillstring.interactions.bit import thesis as bitrock
from drillstring.studies import sweep as sw

DATA = tomllib.loads((Path(__file__).parent / "data" / "thesis_data.toml").read_text())


def test_set_parses_key_and_values():
    assert sw.parse_set("borehole_diameter=0.25,0.3,0.35") == ("borehole_diameter",
                                                               ["0.25", "0.3", "0.35"])
    assert sw.parse_set("simulation.window=[0, 10],[5, 10]")[1] == ["[0, 10]", "[5, 10]"]
    assert sw.parse_set('damping.model="modal","rayleigh"')[1] == ['"modal"', '"rayleigh"']
    for bad in ("borehole_diameter", "=1,2", "x=1,,2", "x=[1,2"):
        with pytest.raises(ConfigError):
            sw.parse_set(bad)


def test_variants_are_the_cartesian_product_or_the_zip():
    sets = [("a", ["1", "2"]), ("b", ["3", "4"]), ("c", ["5"])]
    prod = sw.build_variants(sets)
    assert [v.values for v in prod][1] == {"a": "1", "b": "4", "c": "5"} and len(prod) == 4
    assert prod[0].label == "a=1, b=3"                                   # fixed c not in label
    z = sw.build_variants(sets, "zip")
    assert [v.overrides for v in z] == [("a=1", "b=3", "c=5"), ("a=2", "b=4", "c=5")]
    with pytest.raises(ConfigError, match="different lengths"):
        sw.build_variants([("a", ["1", "2"]), ("b", ["1", "2", "3"])], "zip")
    with pytest.raises(ConfigError, match="twice"):
        sw.build_variants([("a", ["1"]), ("a", ["2"])])


def test_material_presets_equal_table_3_9():
    assert MATERIAL_PRESETS == DATA["table_3_9"]
    for name, values in DATA["table_3_9"].items():
        m = with_overrides(Config(), [f"material={name}"]).material
        assert m.model_dump() == {**values, "shear_factor": Config().material.shear_factor}
    with pytest.raises(ConfigError, match="unknown preset"):
        with_overrides(Config(), ["material=wood"])


def test_torque_multiplier_multiplies_the_bit_torque_only():
    rop, omega = np.array([1e-3, 4e-3, 8e-3]), np.array([2.0, 8.0, 12.0])
    base, times4 = BitRock(), BitRock(torque_multiplier=4.0)
    np.testing.assert_allclose(bitrock.bit_torque(rop, omega, times4),
                               4.0 * bitrock.bit_torque(rop, omega, base), rtol=1e-14)
    np.testing.assert_array_equal(bitrock.bit_force(rop, omega, times4),
                                  bitrock.bit_force(rop, omega, base))
    p = bitrock.law_parameters(times4)
    assert p[3] == 4 * base.a4 and p[4] == 4 * base.a5 and list(p[6:]) == [1.0, 0.0, 1.0]
    with pytest.raises(ConfigError):
        with_overrides(Config(), ["bitrock.torque_multiplier=0"])


def test_simulated_bit_torque_is_the_multiplied_law():
    # The integrator's stored torque at each instant equals m x the printed law (3-31) at the
    # stored bit speeds, to round-off: the multiplier reaches the compiled kernel.
    cfg = with_overrides(axial_torsional_config(), ["bitrock.torque_multiplier=4"])
    ds = integrate(AxialTorsionalString(cfg).reduced(), cfg.simulation, cfg.bitrock,
                   t_end=3.0).dataset
    on = ds.in_contact.values == 1
    law = 4.0 * bitrock.bit_torque(ds.rop.values[on], ds.bit_speed.values[on], BitRock())
    np.testing.assert_allclose(-ds.torque_on_bit.values[on], law, rtol=1e-9)


def test_sweep_runs_two_variants_and_writes_json_and_figures(tmp_path, capsys):
    out = tmp_path / "sw"
    rc = main(["-q", "sweep", "--model", "axial-torsional", "--set",
               "bitrock.torque_multiplier=1,4", "--t-end", "6", "--workers", "2",
               "--out", str(out), "--json"])
    assert rc == 0
    data = json.loads((out / "sweep.json").read_text())
    assert data == json.loads(capsys.readouterr().out)
    r1, r4 = data["records"]
    assert r1["status"] == r4["status"] == "ok" and r1["torque_ratio"] == 1.0
    assert r1["dimensionless_rop"] == pytest.approx(r1["mean_rop_m_s"] * 3600 / 10.0)
    assert r4["torque_ratio"] > 2.0                  # mean torque grows with the multiplier
    assert data["abscissa"]["key"] == "torque_ratio" and data["window"] == [3.0, 6.0]
    for name in ("sweep_rop.png", "sweep_spectrum.png", "sweep.nc", "run.json"):
        assert (out / name).stat().st_size > 500, name


def test_sweep_abscissae_of_the_thesis_studies():
    assert sw.abscissa([("sections.0.length", ["500", "1400"])])[0] == \
        "pipe_diameter_over_length"
    assert sw.abscissa([("material", ["steel", "kevlar"])])[0] == "density_ratio"
    assert sw.abscissa([("borehole_diameter", ["0.25", "0.3"])])[0] == "diameter_ratio"
    d = sw._dimensionless(with_overrides(Config(), ["borehole_diameter=0.312"]))
    assert d["diameter_ratio"] == pytest.approx(0.2286 / 0.312)          # 0.73 (Fig. 3.28)


@pytest.mark.parametrize("argv, needle", [
    (["sweep", "--set", "nope=1,2"], "unknown key"),
    (["sweep", "--set", "material=steel,wood"], "unknown preset"),
    (["sweep", "--set", "borehole_diameter=0.25,,0.3"], "cannot split"),
    (["sweep", "--set", "borehole_diameter=0.1,0.3"], "must be smaller"),
    (["sweep", "--set", "borehole_diameter=0.3", "--window", "5:1"], "need A < B"),
])
def test_sweep_bad_input_is_one_line(argv, needle, capsys, tmp_path):
    rc = main([*argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and needle in err and "\n" not in err and "Traceback" not in err
