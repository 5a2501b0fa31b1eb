"""One self-contained HTML page from a run folder (``drillstring report RUN_DIR``).

The page has four sections: provenance (``run.json``), results (the run's JSON tables),
figures (every PNG of the folder, embedded as base64) and the configuration
(``config.toml``, the values that differ from the run's default case highlighted).  It
needs no network and no JavaScript.  Known kinds of run (``modes``, ``simulate``,
``optimize``, ``montecarlo``, ``stats``, ``identify``, and beyond the thesis ``analyze``,
``calibrate``, ``torque-drag``, ``top-drive-map``: :mod:`drillstring.output.report_analyses`)
get a headline table, a ``simulate`` run with a top drive or another bit-rock law a section
for each; any other kind
(a new command) is shown generically: every JSON file as tables, every figure.  A Monte
Carlo Zarr store can be given directly: its statistics and figures are computed on the fly.
See :mod:`drillstring.output.runfolder` for the convention.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

from drillstring.config import ConfigError
from drillstring.output.html_tables import _e, _generic, _page
from drillstring.output.report_analyses import HEADLINES as ANALYSIS_HEADLINES
from drillstring.output.report_analyses import RESULT_FILES as ANALYSIS_RESULT_FILES
from drillstring.output.report_analyses import simulate_sections
from drillstring.output.report_sections import (
    HEADLINES,
    _config_section,
    _figures,
    _pngs,
    _provenance,
    _stats,
)
from drillstring.output.runfolder import CONFIG_FILE, RUN_FILE, read_run

__all__ = ["build_report", "default_output", "render"]

# main JSON result of each known command, and the kind guessed from it when run.json is absent
RESULT_FILES = {"simulate": "summary.json", "optimize": "grid.json", "stats": "statistics.json",
                "identify": "identification.json", "modes": "modes.json",
                **ANALYSIS_RESULT_FILES}
HEADLINE_OF = {**HEADLINES, **ANALYSIS_HEADLINES}


def _load_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _is_store(path: Path) -> bool:
    return (path / "zarr.json").is_file() or (path / ".zgroup").is_file()


def _store_sections(store: Path) -> tuple[dict, str | None, str, tuple[int, str], Any]:
    """A Monte Carlo store: its run info, configuration, statistics and figures (count,
    HTML)."""
    from drillstring.output import plots
    from drillstring.stochastic.statistics import summary_statistics
    from drillstring.stochastic.store import open_store

    ds = open_store(store)
    run = json.loads(ds.attrs.get("run", "{}")) or {
        "command": "montecarlo", "model": "axial-torsional", "defaults": "axial-torsional",
        "seed": ds.attrs.get("seed"), "drillstring_version": ds.attrs.get("drillstring_version")}
    stats = summary_statistics(ds)
    with tempfile.TemporaryDirectory(prefix="drillstring-report-") as tmp:
        if stats["n_done"] > 0:
            plots.plot_montecarlo(ds, tmp)
        pngs = _pngs(Path(tmp))
        figures = (len(pngs), _figures(pngs))
    return run, ds.attrs.get("config"), _stats(stats), figures, stats


def render(run_dir: str | Path) -> str:
    """The HTML page of a run folder (or of a Monte Carlo Zarr store)."""
    root = Path(run_dir)
    if not root.is_dir():
        raise ConfigError(f"report: no such run folder: {root}")
    results: list[tuple[str, str, str]] = []
    if _is_store(root):
        run, config_text, headline, figures, stats = _store_sections(root)
        kind = "montecarlo"
        results.append(("results", "Results", headline + "<details><summary>all statistics"
                         "</summary>" + _generic(stats) + "</details>"))
    else:
        run = read_run(root)
        jsons = {p.name: _load_json(p) for p in sorted(root.glob("*.json")) if p.name != RUN_FILE}
        kind = run.get("command") or next(
            (k for k, f in RESULT_FILES.items() if f in jsons), "unknown")
        main_file = RESULT_FILES.get(kind)
        cfg = root / CONFIG_FILE
        config_text = cfg.read_text() if cfg.is_file() else None
        parts = []
        if main_file in jsons and isinstance(jsons[main_file], dict):
            parts.append(HEADLINE_OF[kind](jsons[main_file]))
            if kind == "simulate":       # a top drive, another bit-rock law
                parts.append(simulate_sections(jsons[main_file], config_text))
        for name, obj in jsons.items():
            if obj is None:
                continue
            if name == main_file and kind in HEADLINE_OF:
                parts.append(f"<details><summary>all values of {_e(name)}</summary>"
                             f"{_generic(obj)}</details>")
            else:
                parts.append(f"<h3>{_e(name)}</h3>{_generic(obj)}")
        if not parts:
            parts.append("<p class='muted'>no JSON results in this folder</p>")
        results.append(("results", "Results", "".join(parts)))
        pngs = _pngs(root)
        figures = (len(pngs), _figures(pngs))
    title = f"drillstring {kind} — {root.name}"
    subtitle = f"{run.get('model') or 'model not recorded'}; run of {run.get('date_utc', '?')}"
    return _page(title, subtitle, [
        ("provenance", "Provenance", _provenance(run, root)), *results,
        ("figures", f"Figures ({figures[0]})", figures[1]),
        ("configuration", "Configuration", _config_section(config_text, run))])


def default_output(run_dir: str | Path) -> Path:
    """``RUN_DIR/report.html``; beside a Zarr store, ``STORE-report.html``."""
    root = Path(run_dir)
    if _is_store(root):
        return root.parent / f"{root.name.removesuffix('.zarr')}-report.html"
    return root / "report.html"


def build_report(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Write the report of ``run_dir`` to ``out`` (default :func:`default_output`)."""
    page = render(run_dir)
    path = Path(out) if out is not None else default_output(run_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return path
