"""The public Python API as a user scripts against it: only ``import drillstring``.

Modes of the thesis case (Tables 3.2, 3.3), both models through one ``simulate`` and one
result class, and the run folder of ``save()`` against the one the command line writes
(same files, same content).
"""

import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import drillstring

# the full model on a small basis (24 modes), as in test_full_model.py: seconds, not minutes
SMALL = ["simulation.modes.lateral=20", "simulation.modes.torsional=2",
         "simulation.modes.axial=2", "simulation.output_interval=0.05"]


def cli(*args: str) -> None:
    p = subprocess.run([sys.executable, "-m", "drillstring", "-q", *args], capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr


def assert_close(a, b, rel: float = 1e-10) -> None:
    """JSON values equal, floats to ``rel`` or 1e-9 absolute: round-off of another process's
    BLAS (a MAC entry of ~6e-5 between the members of a degenerate lateral pair moves by
    ~2e-10 between processes; frequencies are of order 0.01-10 Hz)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys()
        for k in a:
            assert_close(a[k], b[k], rel)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_close(x, y, rel)
    elif isinstance(a, float) and isinstance(b, float):
        assert a == pytest.approx(b, rel=rel, abs=1e-9)
    else:
        assert a == b


def files(folder) -> set[str]:
    return {p.name for p in folder.iterdir()}


def without_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "wall_time_s"}


def assert_same_data(a: xr.Dataset, b: xr.Dataset) -> None:
    assert set(a.variables) == set(b.variables)
    for name in a.variables:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
        assert a[name].attrs == b[name].attrs, name
    assert a.attrs["config"] == b.attrs["config"]


# --- modes ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def thesis_modes():
    return drillstring.modes(count=90, compare="no-fluid")


def test_modes_of_the_thesis_case_match_tables_3_2_and_3_3(thesis_modes):
    r = thesis_modes
    assert isinstance(r, drillstring.ModalResult)
    assert r.config == drillstring.thesis_config()
    assert len(r) == r.frequency_hz.size == len(r.types) == 90
    assert set(r.types) == {"rigid", "axial", "torsional", "lateral"}
    assert r.types[0] == "rigid" and r.frequency_hz[0] == 0.0
    assert np.all(np.diff(r.frequency_hz) >= -1e-12) and r.stable.all()
    # Table 3.3 / 3.2 (the fluid leaves them unchanged); 0.05 %: they agree to 4 digits
    assert r.frequencies_of("torsional")[:2] == pytest.approx([0.2144, 1.1105], rel=5e-4)
    assert r.frequencies_of("axial")[0] == pytest.approx(1.202, rel=5e-4)
    assert r.shapes.shape == (6 * r.x.size, 90)
    assert r.neutral_point_m > 1400.0                 # in the collar
    assert r.bit_force_n == 100e3


def test_mac_of_the_modes_with_themselves_is_the_identity(thesis_modes):
    m = thesis_modes.mac(thesis_modes)
    # mass-normalised, not orthonormal: off-diagonal entries are small, not zero
    np.testing.assert_allclose(np.diag(m), 1.0, atol=1e-12)
    assert m.shape == (90, 90) and np.max(m - np.diag(np.diag(m))) < 1.0


def test_the_fluid_leaves_the_torsional_modes_and_lowers_the_lateral_ones(thesis_modes):
    c = thesis_modes.comparison
    assert isinstance(c.other, drillstring.ModalResult)
    assert c.variant == "prestress, no fluid" and c.mac.shape == (90, 90)
    for a in c.association:
        if a["type"] == "torsional":
            assert abs(a["difference_percent"]) < 0.01 and a["mac"] > 0.9999
    first_lateral = c.association[1]
    assert first_lateral["type"] == "lateral" and first_lateral["difference_percent"] < -20


def test_a_comparison_by_override_or_by_configuration_is_the_same():
    base = drillstring.modes(count=12)
    by_key = base.compare("fluid.inlet_flow_velocity=10.0")
    cfg = drillstring.with_overrides(drillstring.thesis_config(),
                                     ["fluid.inlet_flow_velocity=10.0"])
    by_config = base.compare(cfg)
    np.testing.assert_array_equal(by_key.other.frequency_hz, by_config.other.frequency_hz)
    assert by_key.association == by_config.association
    assert by_key.other.config.fluid.inlet_flow_velocity == 10.0


def test_modes_json_and_save_are_what_the_command_prints_and_writes(thesis_modes, tmp_path):
    api, cmd = tmp_path / "api", tmp_path / "cli"
    out = json.loads(thesis_modes.to_json())
    assert set(out) == {"variant", "modes", "prestress", "compare"}
    assert out["modes"][0] == {"rank": 1, "frequency_hz": 0.0, "type": "rigid", "stable": True}
    assert len(out["compare"]["association"]) == 90
    p = subprocess.run([sys.executable, "-m", "drillstring", "-q", "modes", "--count", "90",
                        "--compare", "no-fluid", "--json", "--out", str(cmd)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    # the eigen-solution depends on the BLAS thread count at round-off (another process)
    assert_close(json.loads(p.stdout), out)

    written = thesis_modes.save(api)
    assert files(api) == files(cmd) == {p.name for p in written} == {
        "modes.json", "modes_axial.png", "modes_torsional.png", "modes_lateral.png",
        "prestress.png", "mac.png", "run.json", "config.toml"}
    assert_close(json.loads((api / "modes.json").read_text()),
                 json.loads((cmd / "modes.json").read_text()))
    assert (api / "config.toml").read_text() == (cmd / "config.toml").read_text()
    run_api, run_cli = (json.loads((d / "run.json").read_text()) for d in (api, cmd))
    assert run_api.keys() == run_cli.keys()
    for key in ("command", "model", "defaults", "results", "extra", "seed"):
        assert run_api[key] == run_cli[key], key
    assert run_api["argv"] == ["drillstring.modes(count=90, compare='no-fluid')"]
    assert drillstring.load_config(api / "config.toml") == thesis_modes.config


def test_bad_modes_options_name_the_parameter():
    with pytest.raises(drillstring.ConfigError, match=r"^compare: unknown variant 'sideways'"):
        drillstring.modes(count=4, compare="sideways")
    with pytest.raises(drillstring.ConfigError, match=r"^count"):
        drillstring.modes(count=0)


# --- the axial-torsional model ------------------------------------------------------------
@pytest.fixture(scope="module")
def axial_torsional(tmp_path_factory):
    """The Table 4.1 case at 90 RPM for 4 s, from Python and from the command line."""
    cmd = tmp_path_factory.mktemp("cli")
    cli("simulate", "--t-end", "4", "--rpm", "90", "--out", str(cmd))
    return drillstring.simulate(t_end=4.0, rpm=90.0), cmd


def test_the_axial_torsional_simulation_of_table_4_1(axial_torsional):
    r, _ = axial_torsional
    assert isinstance(r, drillstring.SimulationResult)
    assert r.model == "axial-torsional" and r.status == "ok" and r.n_steps == 4000
    assert r.config.sections == drillstring.axial_torsional_config().sections
    assert r.window == (2.4, 4.0) and r.config.simulation.window == [2.4, 4.0]
    assert isinstance(r.dataset, xr.Dataset)
    for name in ("rop", "bit_speed", "bit_displacement", "weight_on_bit", "torque_on_bit",
                 "von_mises", "critical_axial_force", "critical_torque", "q"):
        assert name in r.dataset and "units" in r.dataset[name].attrs, name
    assert r.dataset.time.values[-1] == pytest.approx(4.0)
    s = r.summary
    assert s["rpm"] == pytest.approx(90.0) and s["fc_n"] == 100e3
    assert s["mean_rop_m_s"] > 0 and s["max_von_mises_pa"] > 0 and s["n_steps"] == 4000
    assert json.loads(r.to_json()) == json.loads(json.dumps(s))


def test_the_summary_and_response_are_those_of_the_command(axial_torsional):
    r, cmd = axial_torsional
    summary = json.loads((cmd / "summary.json").read_text())
    assert list(r.summary) == list(summary)
    assert without_timing(r.summary) == without_timing(summary)
    assert_same_data(r.dataset, xr.load_dataset(cmd / "response.nc"))


def test_simulation_save_writes_the_run_folder_of_the_command(axial_torsional, tmp_path):
    r, cmd = axial_torsional
    written = r.save(tmp_path)
    assert files(tmp_path) == files(cmd) == {p.name for p in written}
    assert {"response.nc", "summary.json", "run.json", "config.toml",
            "bit_speed.png"} <= files(tmp_path)
    assert (tmp_path / "config.toml").read_text() == (cmd / "config.toml").read_text()
    assert_same_data(xr.load_dataset(tmp_path / "response.nc"),
                     xr.load_dataset(cmd / "response.nc"))
    run_api, run_cli = (json.loads((d / "run.json").read_text()) for d in (tmp_path, cmd))
    assert run_api.keys() == run_cli.keys()
    for key in ("command", "model", "defaults", "results", "extra"):
        assert run_api[key] == run_cli[key], key
    assert run_api["argv"] == ["drillstring.simulate(t_end=4.0, rpm=90.0)"]


def test_bad_simulation_options_name_the_parameter():
    with pytest.raises(drillstring.ConfigError, match=r"^model: unknown model '3d'"):
        drillstring.simulate(model="3d")
    with pytest.raises(drillstring.ConfigError, match=r"^fluid"):
        drillstring.simulate(fluid=False)
    with pytest.raises(drillstring.ConfigError, match=r"^compare"):
        drillstring.simulate(compare="no-fluid")
    with pytest.raises(drillstring.ConfigError, match=r"simulation\.t_end"):
        drillstring.simulate(t_end=-1.0)
    with pytest.raises(drillstring.ConfigError, match=r"simulation\.scheme"):
        drillstring.simulate(scheme="euler")


# --- the full model -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The full model on a small basis for 1 s, with the linear-structure variant."""
    cmd = tmp_path_factory.mktemp("cli-full")
    cli("simulate", "--model", "full", "--t-end", "1", "--compare", "linear-structure",
        *[a for o in SMALL for a in ("--set", o)], "--out", str(cmd))
    cfg = drillstring.with_overrides(drillstring.thesis_config(), SMALL)
    return drillstring.simulate(cfg, model="full", t_end=1.0, compare="linear-structure"), cmd


def test_the_full_model_gives_the_same_result_object(full):
    r, _ = full
    assert type(r) is drillstring.SimulationResult
    assert r.model == "full" and r.status == "ok" and r.n_steps == 1000
    for name in ("radial", "v", "w", "axial_speed", "rotation_speed", "wall_force"):
        assert r.dataset[name].dims == ("time", "position"), name
    assert r.dataset.position.values.tolist() == [700.0, 1520.0, 1560.0]
    s = r.summary
    assert s["model"] == "full" and s["n_modes"] == 25 and s["fluid"] is True
    # the first torsional frequency of the basis, 0.2144 Hz (Table 3.3)
    assert s["first_torsional_frequency_hz"] == pytest.approx(0.2144, rel=5e-4)
    assert [p["x_m"] for p in s["positions"]] == [700.0, 1520.0, 1560.0]
    assert set(r.comparisons) == {"linear-structure"} and "compare_linear-structure" in s
    assert r.comparisons["linear-structure"].attrs["full_model_geometric_nonlinearity"] \
        == "False"


def test_the_full_model_writes_the_run_folder_of_the_command(full, tmp_path):
    r, cmd = full
    summary = json.loads((cmd / "summary.json").read_text())
    assert list(r.summary) == list(summary)
    assert without_timing(r.summary) == without_timing(summary)
    r.save(tmp_path)
    assert files(tmp_path) == files(cmd)
    assert {"response.nc", "response_linear-structure.nc", "comparison.png",
            "radial_response.png"} <= files(tmp_path)
    for name in ("response.nc", "response_linear-structure.nc"):
        assert_same_data(xr.load_dataset(tmp_path / name), xr.load_dataset(cmd / name))
    assert (tmp_path / "config.toml").read_text() == (cmd / "config.toml").read_text()
