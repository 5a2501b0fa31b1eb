"""The HTML report of every kind of run folder (tiny runs), the run-folder convention, and the
page in a real browser (headless Chromium; skipped when none is installed)."""

import base64
import json
import re
from html.parser import HTMLParser

import pytest

from drillstring.cli import main
from drillstring.config import axial_torsional_config
from drillstring.output.report import build_report, render
from drillstring.output.runfolder import RUN_KEYS, SCHEMA, read_run, write_run

SHORT = ["--set", "simulation.t_end=4.0", "--set", "simulation.window=[2.0, 4.0]"]


class _Page(HTMLParser):
    """Section ids, image sources and changed configuration rows of a report."""

    def __init__(self, text: str):
        super().__init__()
        self.sections, self.images, self.changed, self.external = [], [], 0, []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section":
            self.sections.append(a.get("id"))
        if tag == "img":
            self.images.append(a.get("src", ""))
        if tag == "tr" and a.get("class") == "changed":
            self.changed += 1
        for key in ("src", "href"):
            v = a.get(key) or ""
            if v.startswith(("http:", "https:", "//")):
                self.external.append(v)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One tiny run folder of every command (about 40 s in all)."""
    d = tmp_path_factory.mktemp("runs")
    out = {k: d / k for k in ("modes", "simulate", "optimize", "stats", "identify")}
    out["store"] = d / "mc.zarr"
    assert main(["-q", "modes", "--count", "8", "--compare", "no-fluid",
                 "--out", str(out["modes"])]) == 0
    assert main(["-q", "simulate", "--t-end", "4", "--rpm", "90", "--out",
                 str(out["simulate"])]) == 0
    assert main(["-q", "optimize", "--deterministic", "--rpm", "90,110", "--fc", "100e3",
                 "--workers", "1", "--out", str(out["optimize"]), *SHORT]) == 0
    assert main(["-q", "montecarlo", "--samples", "3", "--delta-bitrock", "0.01",
                 "--workers", "1", "--out", str(out["store"]), *SHORT]) == 0
    assert main(["-q", "stats", str(out["store"]), "--plot", str(out["stats"])]) == 0
    assert main(["-q", "identify", "--synthetic-delta", "0.06", "--deltas", "0.03,0.09",
                 "--samples", "13", "--t-end", "6", "--window", "2:6", "--workers", "1",
                 "--bootstrap", "3", "--out", str(out["identify"])]) == 0
    return out


@pytest.mark.parametrize("kind", ["modes", "simulate", "optimize", "stats", "identify"])
def test_every_command_writes_the_run_folder_convention(runs, kind):
    run = read_run(runs[kind])
    assert tuple(run) == RUN_KEYS and run["schema"] == SCHEMA
    assert run["command"] == kind and run["argv"][0] == "drillstring"
    assert run["wall_time_s"] >= 0 and run["date_utc"].endswith("+00:00")
    assert (runs[kind] / "config.toml").read_text().startswith("gravity") or \
        "[material]" in (runs[kind] / "config.toml").read_text()
    for name in run["results"]:
        assert (runs[kind] / name).exists()


@pytest.mark.parametrize("kind, headline", [
    ("modes", "natural frequencies"), ("simulate", "mean_rop_m_s"), ("optimize", "grid"),
    ("stats", "summary measures"), ("identify", "experiments")])
def test_report_of_each_kind_has_its_sections_figures_and_configuration(runs, kind, headline):
    path = build_report(runs[kind])
    assert path == runs[kind] / "report.html"
    text = path.read_text()
    page = _Page(text)
    assert page.sections == ["provenance", "results", "figures", "configuration"]
    assert headline in text and f"drillstring {kind}" in text
    assert page.images and all(s.startswith("data:image/png;base64,") for s in page.images)
    for src in page.images:  # every embedded figure is a real PNG
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert not page.external  # self-contained: nothing to fetch
    assert re.search(r"wall time \(s\)</td><td[^>]*>\d", text)


def test_values_that_differ_from_the_default_case_are_highlighted(runs):
    sim = _Page(render(runs["simulate"]))  # --t-end 4, --rpm 90: t_end, window, top speed
    assert sim.changed == 3
    modes = _Page(render(runs["modes"]))   # the thesis case itself
    assert modes.changed == 0


def test_a_monte_carlo_store_is_reported_directly_with_its_provenance(runs):
    path = build_report(runs["store"])
    assert path.name == "mc-report.html" and path.parent == runs["store"].parent
    text = path.read_text()
    page = _Page(text)
    assert "summary measures" in text and "montecarlo" in text and len(page.images) >= 3
    assert "--delta-bitrock" in text  # the command line recorded in the store


def test_unknown_kind_is_shown_generically(tmp_path, runs):
    """A command the report does not know (e.g. a new one) gets its JSON and figures."""
    (tmp_path / "sweep.json").write_text(json.dumps({
        "points": [{"rpm": 80.0, "rop_m_s": 0.003}, {"rpm": 90.0, "rop_m_s": 0.004}],
        "best": {"rpm": 90.0}, "note": "coarse"}))
    (tmp_path / "sweep.png").write_bytes((runs["simulate"] / "bit_speed.png").read_bytes())
    cfg = axial_torsional_config()
    write_run(tmp_path, command="sweep", argv=["drillstring", "sweep"], model="full",
              defaults="thesis", config=cfg, started=0.0, seed=7, results=["sweep.json"])
    text = render(tmp_path)
    page = _Page(text)
    assert "drillstring sweep" in text and "rop_m_s" in text and "coarse" in text
    assert len(page.images) == 1 and page.changed > 0  # Table 4.1 differs from Appendix F


def test_report_command_and_bad_folder(runs, tmp_path, capsys):
    out = tmp_path / "r.html"
    assert main(["report", str(runs["simulate"]), "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert main(["report", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such run folder" in err[0] and "hint" in err[0]


def test_report_opens_in_headless_chromium_with_every_figure_and_no_console_error(runs,
                                                                                 tmp_path):
    from browser import check_page, find_chromium

    if find_chromium() is None:
        pytest.skip("Chromium not installed (Debian: apt-get install chromium "
                    "chromium-driver); .ci/run installs it where it can")
    page = build_report(runs["simulate"])
    shot = tmp_path / "report.png"
    result = check_page(page, screenshot=shot)
    assert result.image_widths and all(w > 0 for w in result.image_widths), result
    assert len(result.image_widths) == len(_Page(page.read_text()).images)
    assert result.console_errors == []
    assert "drillstring simulate" in result.title
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
