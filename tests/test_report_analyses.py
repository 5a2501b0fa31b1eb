"""The HTML report of the analyses beyond the thesis (drillstring.output.report_analyses):
simulate with a top drive and with another bit-rock law, analyze, calibrate, torque-drag and
top-drive-map each get their key tables and captioned figures; a thesis run gets none of the
new sections (tests/test_report.py covers the thesis kinds)."""

import json
import re

import pytest

from drillstring.cli import main
from drillstring.output.report import render

SHORT = ("--t-end", "4")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One tiny run folder of each analysis."""
    d = tmp_path_factory.mktemp("analyses")
    out = {k: d / k for k in ("thesis", "top-drive", "law", "analyze", "calibrate",
                              "torque-drag", "top-drive-map")}
    assert main(["-q", "simulate", *SHORT, "--out", str(out["thesis"])]) == 0
    assert main(["-q", "simulate", *SHORT, "--top-drive", "soft-torque",
                 "--out", str(out["top-drive"])]) == 0
    assert main(["-q", "simulate", *SHORT, "--bit-law", "detournay",
                 "--out", str(out["law"])]) == 0
    assert main(["-q", "analyze", str(out["top-drive"] / "response.nc"),
                 "--out", str(out["analyze"])]) == 0
    assert main(["-q", "calibrate", str(out["law"] / "response.nc"), "--law", "detournay",
                 "--out", str(out["calibrate"])]) == 0
    assert main(["-q", "torque-drag", "--out", str(out["torque-drag"])]) == 0
    assert main(["-q", "top-drive-map", "--rpm", "100", "--controllers", "imposed,soft-torque",
                 *SHORT, "--out", str(out["top-drive-map"])]) == 0
    return out


def _results(text: str) -> str:
    """The headline part of the results section (before its "all values" details)."""
    part = text[text.index("<section id='results'>"):text.index("<section id='figures'>")]
    return part.split("<details>")[0]


def _cell(text: str, key: str) -> str:
    """The value next to ``key`` in a key / value table."""
    m = re.search(rf"<td>{re.escape(key)}</td><td[^>]*>([^<]*)</td>", text)
    assert m, key
    return m.group(1)


def _captions(text: str) -> list[str]:
    return re.findall(r"<figcaption>([^<]*)<span", text)


def test_a_thesis_run_gets_none_of_the_new_sections(runs):
    text = render(runs["thesis"])
    assert "top drive:" not in text and "bit-rock law:" not in text
    assert len(re.findall(r"<img src='data:image/png;base64,", text)) == 5


def test_simulate_with_a_top_drive_shows_its_surface_torque_and_top_speed(runs):
    text = render(runs["top-drive"])
    summary = json.loads((runs["top-drive"] / "summary.json").read_text())
    head = _results(text)
    top = head[head.index("<h3>top drive: soft-torque</h3>"):]
    for key in ("surface_torque_mean_n_m", "surface_torque_max_n_m", "top_speed_min_rad_s",
                "top_speed_max_rad_s", "motor_saturated_fraction"):
        assert _cell(top, key) == f"{summary[key]:.6g}", key
    caps = _captions(text)
    assert "Surface torque of the top drive and its motor torque " in caps
    assert any(c.startswith("Top-drive speed and bit speed") for c in caps)


def test_simulate_with_another_law_shows_the_law_and_its_constants(runs):
    head = _results(render(runs["law"]))
    law = head[head.index("<h3>bit-rock law: detournay</h3>"):]
    assert _cell(law, "bitrock.detournay.specific_energy") == "2.46e+08"
    assert "bitrock.stribeck." not in law and "top drive:" not in head


def test_analyze_shows_the_measures_of_the_record(runs):
    a = json.loads((runs["analyze"] / "analysis.json").read_text())
    text = render(runs["analyze"])
    head = _results(text)
    assert "drillstring analyze" in text
    for key in ("mean_bit_speed_rad_s", "stick_slip_field_index", "stick_slip_factor",
                "stick_fraction", "fundamental_frequency_hz"):
        assert _cell(head, key) == f"{a[key]:.6g}", key
    tob = head[head.index("<h3>torque on bit</h3>"):]
    assert _cell(tob, "mean_n_m") == f"{a['torque_on_bit']['mean_n_m']:.6g}"
    assert "<h3>rainflow of the torque on bit</h3>" in head
    assert {"Torque on bit against bit speed (measured record) ",
            "Weight on bit against bit speed (measured record) "} <= set(_captions(text))


def test_calibrate_shows_each_parameter_with_its_standard_error(runs):
    c = json.loads((runs["calibrate"] / "calibration.json").read_text())
    text = render(runs["calibrate"])
    head = _results(text)
    assert _cell(head, "law") == "detournay" and _cell(head, "r_squared") == \
        f"{c['r_squared']:.6g}"
    rows = re.findall(r"<tr><td>(bitrock\.detournay\.\w+)</td><td[^>]*>([^<]*)</td>"
                      r"<td[^>]*>([^<]*)</td>", head)
    assert [r[0] for r in rows] == list(c["parameters"])
    for name, value, se in rows:
        assert (value, se) == (f"{c['parameters'][name]:.6g}",
                               f"{c['standard_errors'][name]:.6g}")
    assert "Measured and fitted torque on bit against bit speed " in _captions(text)


def test_torque_drag_shows_hookloads_and_torques(runs):
    t = json.loads((runs["torque-drag"] / "torque_drag.json").read_text())
    text = render(runs["torque-drag"])
    head = _results(text)
    for key in ("pickup_hookload_n", "slackoff_hookload_n", "drilling_surface_torque_n_m"):
        assert _cell(head, key) == f"{t[key]:.6g}", key
    assert "md_m" not in head        # the profile is under "all values"
    caps = _captions(text)
    assert len(caps) == 4 and all(not c.startswith("torque drag") for c in caps)


def test_top_drive_map_shows_each_controller_at_the_operating_point(runs):
    m = json.loads((runs["top-drive-map"] / "top_drive_map.json").read_text())
    text = render(runs["top-drive-map"])
    head = _results(text)
    point = head[head.index("<h3>operating point (100 RPM)</h3>"):
                 head.index("<h3>stick-slip map</h3>")]
    for name in ("imposed", "soft-torque"):
        ss = f"{m['operating_point'][name]['stick_slip_factor']:.6g}"
        assert re.search(rf"<td>{name}</td><td[^>]*>100</td><td>ok</td><td[^>]*>{ss}</td>",
                         point), name
    assert "<h3>controller constants</h3>" in head
    assert {"Stick-slip factor against top speed per top-drive controller ",
            "Reflection coefficient |R(f)| of each controller's top "} <= \
        {c.replace("&#x27;", "'") for c in _captions(text)}
