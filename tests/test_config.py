"""Configuration: thesis defaults, TOML round trip, and refusal of bad input."""

import math
import tomllib

import pytest

from drillstring.config import Config, ConfigError, load_config, with_overrides


def test_defaults_are_appendix_f():
    cfg = Config()
    data = tomllib.loads(open_thesis_data())["appendix_f"]
    pipe, collar = cfg.sections
    assert (pipe.length, collar.length) == (data["drill_pipe_length"], data["drill_collar_length"])
    assert pipe.outer_diameter == data["drill_pipe_outer_diameter"]
    assert collar.outer_diameter == data["drill_collar_outer_diameter"]
    assert pipe.inner_diameter == data["drill_pipe_inner_diameter"]
    assert collar.inner_diameter == data["drill_collar_inner_diameter"]
    assert pipe.elements + collar.elements == data["n_elements"]
    assert cfg.borehole_diameter == data["borehole_diameter"]
    assert cfg.stabilizers[0].position == data["stabilizer_position"]
    assert cfg.stabilizers[0].stiffness == data["stabilizer_stiffness"]
    m = cfg.material
    assert (m.young_modulus, m.density, m.poisson_ratio) == (
        data["young_modulus"], data["density"], data["poisson_ratio"])
    assert math.isclose(m.shear_factor, data["shear_factor"], rel_tol=1e-12)
    assert cfg.contact.impact_stiffness == data["impact_stiffness"]
    assert cfg.contact.rubbing_friction == data["rubbing_friction"]
    f = cfg.fluid
    assert (f.inlet_flow_velocity, f.density, f.friction_coefficient, f.viscous_damping) == (
        data["inlet_flow_velocity"], data["fluid_density"], data["fluid_damping_cf"],
        data["fluid_damping_k"])
    b = cfg.bitrock
    assert (b.a1, b.a2, b.a3, b.a4, b.a5, b.regularization) == tuple(
        data[k] for k in ("bitrock_a1", "bitrock_a2", "bitrock_a3", "bitrock_a4", "bitrock_a5",
                          "regularization_e"))
    assert (cfg.damping.alpha, cfg.damping.beta) == (data["damping_alpha"],
                                                     data["damping_beta"])
    assert cfg.gravity == data["gravity"]
    assert cfg.operation.top_speed_hz == data["top_speed_hz"]
    assert cfg.operation.initial_axial_speed == data["initial_axial_speed"]
    assert cfg.operation.static_bit_force == 100e3  # f_c of Chapter 3 (NOTES.md)


def open_thesis_data() -> str:
    """The thesis data file, read from a copy shipped in tests/data."""
    from pathlib import Path

    return (Path(__file__).parent / "data" / "thesis_data.toml").read_text()


def test_toml_round_trip(tmp_path):
    cfg = with_overrides(Config(), ["sections.1.elements=48", "fluid.inlet_flow_velocity=10.0"])
    p = tmp_path / "c.toml"
    cfg.save(p)
    assert load_config(p) == cfg


def test_partial_file_keeps_defaults(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[fluid]\ndensity = 1000.0\n")
    cfg = load_config(p)
    assert cfg.fluid.density == 1000.0
    assert cfg.sections == Config().sections


BAD = {
    "zero length": (["sections.0.length=0.0"], "sections.0.length"),
    "negative length": (["sections.1.length=-3.0"], "sections.1.length"),
    "inner >= outer": (["sections.0.inner_diameter=0.127"], "inner_diameter"),
    "borehole too small": (["borehole_diameter=0.2"], "borehole_diameter"),
    "stabilizer outside": (["stabilizers.0.position=1700.0"], "stabilizers.0.position"),
    "unknown key": (["material.colour=1.0"], "material.colour"),
    "wrong type": (['material.density="heavy"'], "material.density"),
    "string number": (['material.density="7850"'], "material.density"),
    "nan": (["material.density=nan"], "material.density"),
    "inf": (["gravity=inf"], "gravity"),
    "zero elements": (["sections.0.elements=0"], "sections.0.elements"),
    "poisson out of range": (["material.poisson_ratio=0.6"], "material.poisson_ratio"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_names_the_field_in_one_line(case):
    overrides, field = BAD[case]
    with pytest.raises(ConfigError) as err:
        with_overrides(Config(), overrides)
    msg = str(err.value)
    assert field in msg and "\n" not in msg


def test_unknown_key_in_file_is_refused(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[fluid]\ndensty = 1000.0\n")
    with pytest.raises(ConfigError, match=r"fluid\.densty"):
        load_config(p)


def test_not_toml_and_missing_file(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("this is = = not toml")
    with pytest.raises(ConfigError, match="TOML"):
        load_config(p)
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "missing.toml")
