"""Command line: outputs, JSON schema, figures, and one-line errors with exit status 2."""

import json
import subprocess
import sys

import pytest


def run(*args, check_rc=None):
    p = subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True,
                       text=True, timeout=300)
    if check_rc is not None:
        assert p.returncode == check_rc, p.stderr
    return p


def test_config_prints_the_thesis_case_as_valid_toml(tmp_path):
    p = run("config", check_rc=0)
    f = tmp_path / "c.toml"
    f.write_text(p.stdout)
    again = run("config", "--config", str(f), check_rc=0)
    assert again.stdout == p.stdout
    assert "drill collar" in p.stdout


def test_modes_json_schema_and_thesis_frequencies():
    out = json.loads(run("modes", "--count", "90", "--json", check_rc=0).stdout)
    modes = out["modes"]
    assert [m["rank"] for m in modes] == list(range(1, 91))
    assert {m["type"] for m in modes} <= {"rigid", "axial", "torsional", "lateral"}
    assert modes[0] == {"rank": 1, "frequency_hz": 0.0, "type": "rigid", "stable": True}
    tors = [m["frequency_hz"] for m in modes if m["type"] == "torsional"]
    axial = [m["frequency_hz"] for m in modes if m["type"] == "axial"]
    # Table 3.3 / 3.2 (the fluid leaves them unchanged); 0.05 %: they agree to 4 digits.
    assert tors[:2] == pytest.approx([0.2144, 1.1105], rel=5e-4)
    assert axial[0] == pytest.approx(1.202, rel=5e-4)
    assert out["prestress"]["neutral_point_m"] > 1400.0  # in the collar (NOTES.md)


def test_modes_table_compare_and_figures(tmp_path):
    p = run("modes", "--no-fluid", "--compare", "no-prestress", "--count", "12",
            "--plot", str(tmp_path), "--save", str(tmp_path / "m.nc"), check_rc=0)
    assert "rank" in p.stdout and "comparison" in p.stdout and "MAC" in p.stdout
    for name in ("modes_axial.png", "modes_torsional.png", "modes_lateral.png", "mac.png",
                 "prestress.png"):
        assert (tmp_path / name).stat().st_size > 5000
    import xarray as xr

    ds = xr.load_dataset(tmp_path / "m.nc")
    assert ds.sizes["mode"] == 12 and ds["frequency"].attrs["units"] == "Hz"
    assert "drill collar" in ds.attrs["config"]


def test_compare_with_an_override_runs():
    out = json.loads(run("modes", "--count", "6", "--json", "--compare",
                         "fluid.inlet_flow_velocity=10.0", check_rc=0).stdout)
    assert len(out["compare"]["association"]) == 6


BAD_ARGS = [
    ("modes", "--set", "sections.0.length=-1.0"),
    ("modes", "--set", "sections.0.length=0.0"),
    ("modes", "--set", "sections.1.inner_diameter=0.3"),
    ("modes", "--set", "borehole_diameter=0.1"),
    ("modes", "--set", "stabilizers.0.position=5000.0"),
    ("modes", "--set", "nosuchkey=1"),
    ("modes", "--set", 'material.young_modulus="stiff"'),
    ("modes", "--set", "material.density=nan"),
    ("modes", "--config", "/definitely/not/here.toml"),
    ("modes", "--count", "0"),
    ("modes", "--count", "many"),
    ("modes", "--compare", "no-such-variant"),
    ("modes", "--frobnicate"),
    ("config", "--set", "fluid"),
    ("simulate", "--set", "simulation.modes.axial=500"),
]


@pytest.mark.parametrize("args", BAD_ARGS, ids=[" ".join(a) for a in BAD_ARGS])
def test_bad_input_gives_one_line_and_exit_2(args):
    p = run(*args)
    assert p.returncode == 2
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in p.stderr


def test_bad_config_file_names_the_field(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[[sections]]\nname = "pipe"\nlength = 100.0\nouter_diameter = 0.1\n'
                 'inner_diameter = 0.12\nelements = 4\n')
    p = run("modes", "--config", str(f))
    assert p.returncode == 2 and "sections.0" in p.stderr and "inner_diameter" in p.stderr
