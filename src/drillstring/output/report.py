"""One self-contained HTML page from a run folder (``drillstring report RUN_DIR``).

The page has four sections: provenance (``run.json``), results (the run's JSON tables),
figures (every PNG of the folder, embedded as base64) and the configuration
(``config.toml``, the values that differ from the run's default case highlighted).  It
needs no network and no JavaScript.  Known kinds of run (``modes``, ``simulate``,
``optimize``, ``montecarlo``, ``stats``, ``identify``) get a headline table; any other kind
(a new command) is shown generically: every JSON file as tables, every figure.  A Monte
Carlo Zarr store can be given directly: its statistics and figures are computed on the fly.
See :mod:`drillstring.output.runfolder` for the convention.
"""

from __future__ import annotations

import base64
import html
import json
import shlex
import tempfile
import tomllib
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from drillstring import __version__
from drillstring.config import ConfigError
from drillstring.output.config_reference import unit_of
from drillstring.output.runfolder import CONFIG_FILE, RUN_FILE, default_config_for, read_run

__all__ = ["build_report", "default_output", "render"]

# main JSON result of each known command, and the kind guessed from it when run.json is absent
RESULT_FILES = {"simulate": "summary.json", "optimize": "grid.json", "stats": "statistics.json",
                "identify": "identification.json", "modes": "modes.json"}
CAPTIONS = {
    "bit_axial.png": "Axial motion of the bit and rate of penetration (Fig. 4.17)",
    "bit_speed.png": "Rotational speed of the bit (Fig. 4.18)",
    "weight_on_bit.png": "Force at the bit (Fig. 4.19)",
    "von_mises.png": "Von Mises stress at the critical point (Fig. 4.20)",
    "bit_speed_spectrum.png": "Spectrum of the bit speed over the window",
    "feasibility.png": "Feasible and infeasible operating points (Figs 4.24, 4.30)",
    "convergence.png": "Mean-square convergence conv(n_s), Eq. (4-19)",
    "prestress.png": "Static prestressed configuration, Eq. (3-45)",
    "mac.png": "MAC matrix between the two variants, Eq. (3-52)",
    "log_likelihood.png": "Log-likelihood L(δ) and posterior (Fig. 4.14)",
    # full 3D model (simulate --model full; the default first output position is 700 m)
    "radial_response.png": "Radial displacement at the output positions (Fig. 3.17)",
    "axial_speed_700m.png": "Axial speed at 700 m and its spectrum (Fig. 3.18)",
    "rotation_speed_700m.png": "Rotation speed at 700 m and its spectrum (Fig. 3.19)",
    "theta_z_700m.png": "Rotation θz at 700 m and its spectrum (Fig. 3.20)",
    "v_700m.png": "Lateral displacement v at 700 m and its spectrum (Fig. 3.21)",
    "comparison.png": "Model variants: radial response, its spectrum, ROP spectrum "
                      "(Figs 3.22-3.24)",
    "bit.png": "Rate of penetration, bit speed, weight and torque on bit",
    "rop_spectrum.png": "Rate of penetration and its spectrum (Fig. 3.24)",
}
_UNIT_SUFFIXES = (("_m_s", "m/s"), ("_m_h", "m/h"), ("_rad_s", "rad/s"), ("_n_m", "N m"),
                  ("_pa", "Pa"), ("_hz", "Hz"), ("_percent", "%"), ("_s", "s"), ("_n", "N"),
                  ("_m", "m"), ("_rpm", "RPM"))
_MAX_ROWS = 300

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0;color:#1d2330;
background:#f6f7f9}
header{background:#1f3b57;color:#fff;padding:18px 32px}header h1{margin:0;font-size:1.5em}
header p{margin:4px 0 0;opacity:.85}main{padding:8px 32px 40px;max-width:1200px}
section{background:#fff;border:1px solid #dde1e7;border-radius:6px;margin:18px 0;
padding:8px 20px 16px}h2{color:#1f3b57;border-bottom:1px solid #dde1e7;padding-bottom:4px}
table{border-collapse:collapse;margin:8px 0 14px;font-size:.9em}
th,td{border:1px solid #dde1e7;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#eef1f5}td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.changed td{background:#fff3c4;font-weight:600}.legend{background:#fff3c4;padding:0 6px}
figure{display:inline-block;margin:8px 12px 12px 0;vertical-align:top;width:560px;max-width:100%}
.scroll{overflow-x:auto}
img{max-width:100%;border:1px solid #dde1e7}figcaption{font-size:.85em;color:#4a5568}
code{background:#eef1f5;padding:0 3px;border-radius:3px}details{margin:6px 0}
nav a{color:#fff;margin-right:16px}.muted{color:#6b7280}
"""


def _e(x: Any) -> str:
    return html.escape(str(x))


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        if len(v) > 8 and all(isinstance(x, int | float) and not isinstance(x, bool)
                              for x in v):
            return f"{len(v)} values, {min(v):.4g} … {max(v):.4g}"
        return "[" + ", ".join(_fmt(x) for x in v[:20]) + (", …" if len(v) > 20 else "") + "]"
    if isinstance(v, dict):
        text = json.dumps(v, default=str)
        return text if len(text) < 200 else text[:200] + " …"
    return str(v)


def _num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _unit(key: str) -> str:
    return next((u for s, u in _UNIT_SUFFIXES if key.endswith(s)), "")


def _table(rows: list[dict], columns: list[str] | None = None, caption: str = "") -> str:
    if not rows:
        return "<p class='muted'>(empty)</p>"
    if columns is None:
        columns = []
        for r in rows:
            columns += [k for k in r if k not in columns and not isinstance(r[k], dict | list)]
    head = "".join(f"<th>{_e(c)}</th>" for c in columns)
    body = []
    for r in rows[:_MAX_ROWS]:
        cls = " class='changed'" if r.get("_changed") else ""
        cells = "".join(f"<td{' class=num' if _num(r.get(c)) else ''}>{_e(_fmt(r.get(c)))}</td>"
                        for c in columns)
        body.append(f"<tr{cls}>{cells}</tr>")
    more = (f"<p class='muted'>{len(rows) - _MAX_ROWS} more rows not shown</p>"
            if len(rows) > _MAX_ROWS else "")
    cap = f"<caption>{_e(caption)}</caption>" if caption else ""
    return (f"<div class='scroll'><table>{cap}<tr>{head}</tr>{''.join(body)}</table></div>"
            f"{more}")


def _kv(d: dict, keys: list[str] | None = None) -> str:
    """Key / value / unit table of the scalar (and short list) entries of ``d``."""
    keys = [k for k in (keys or list(d)) if k in d and not isinstance(d[k], dict)
            and not (isinstance(d[k], list) and d[k] and isinstance(d[k][0], dict))]
    return _table([{"quantity": k, "value": d[k], "unit": _unit(k)} for k in keys],
                  ["quantity", "value", "unit"])


def _generic(obj: Any, depth: int = 0) -> str:
    """Any JSON value as nested tables."""
    if isinstance(obj, list):
        if obj and all(isinstance(x, dict) for x in obj):
            return _table(obj)
        return f"<p>{_e(_fmt(obj))}</p>"
    if not isinstance(obj, dict):
        return f"<p>{_e(_fmt(obj))}</p>"
    parts = [_kv(obj)] if any(not isinstance(v, dict | list) or
                              (isinstance(v, list) and not (v and isinstance(v[0], dict)))
                              for v in obj.values()) else []
    for k, v in obj.items():
        nested = isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict))
        if nested and depth < 3:
            parts.append(f"<h4>{_e(k)}</h4>{_generic(v, depth + 1)}")
        elif nested:
            parts.append(f"<h4>{_e(k)}</h4><p>{_e(_fmt(v))}</p>")
    return "".join(parts)


def _load_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


# --- headline tables of the known kinds ---------------------------------------------------
def _simulate(s: dict) -> str:
    return _kv(s)


def _optimize(g: dict) -> str:
    out = [_kv({k: v for k, v in g.items() if not isinstance(v, list | dict)})]
    for key in ("optimum", "deterministic_optimum"):
        if key in g:
            best = g[key]
            out.append(f"<h3>{_e(key.replace('_', ' '))}</h3>" + (
                "<p>no feasible point on this grid</p>" if best is None else _kv(best)))
    if isinstance(g.get("limits"), dict):
        out.append("<h3>limits</h3>" + _kv(g["limits"]))
    cols = ["rpm", "fc_n", "J_m_s", "stick_slip", "damage", "max_stress_pa", "feasible"]
    grid = g.get("grid") or []
    cols = [c for c in cols if any(c in r for r in grid)] or None
    out.append("<h3>grid</h3>" + _table(grid, cols))
    return "".join(out)


def _identify(s: dict) -> str:
    summary = s.get("summary", s)
    out = [_kv({k: v for k, v in summary.items() if not isinstance(v, dict)
                and not (isinstance(v, list) and v and isinstance(v[0], dict))})]
    exps = summary.get("experiments") or []
    if exps:
        cols = [c for c in ("label", "delta_true", "delta_opt", "delta_opt_refined",
                            "credible_interval") if any(c in e for e in exps)]
        out.append("<h3>experiments</h3>" + _table(exps, cols))
    return "".join(out)


def _stats(s: dict) -> str:
    out = [_kv({k: v for k, v in s.items() if k not in ("measures", "conv", "failure_reasons")})]
    rows = [{"measure": k, **m} for k, m in (s.get("measures") or {}).items()]
    if rows:
        out.append("<h3>summary measures</h3>" + _table(
            rows, ["measure", "mean", "std", "cov", "p05", "p95", "units", "n_infinite"]))
    return "".join(out)


def _modes(m: dict) -> str:
    out = []
    if isinstance(m.get("prestress"), dict):
        out.append("<h3>prestress (Eq. 3-45)</h3>" + _kv(m["prestress"]))
    out.append(f"<h3>natural frequencies — {_e(m.get('variant', ''))}</h3>"
               + _table(m.get("modes") or [], ["rank", "frequency_hz", "type", "stable"]))
    if isinstance(m.get("compare"), dict):
        out.append(f"<h3>comparison with {_e(m['compare'].get('variant', ''))} (MAC)</h3>"
                   + _table(m["compare"].get("association") or []))
    return "".join(out)


HEADLINES = {"simulate": _simulate, "optimize": _optimize, "identify": _identify,
             "stats": _stats, "montecarlo": _stats, "modes": _modes}


# --- the sections ---------------------------------------------------------------------------
def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out |= _flatten(v, f"{prefix}{k}.")
    elif isinstance(d, list) and d and all(isinstance(x, dict) for x in d):
        for i, v in enumerate(d):
            out |= _flatten(v, f"{prefix}{i}.")
    else:
        out[prefix[:-1]] = d
    return out


def _config_section(text: str | None, run: dict) -> str:
    if text is None:
        return "<p class='muted'>no configuration recorded (config.toml)</p>"
    try:
        values = _flatten(tomllib.loads(text))
    except tomllib.TOMLDecodeError as err:
        return f"<p>config.toml is not valid TOML: {_e(err)}</p>"
    default = default_config_for(run.get("defaults"), run.get("model"))
    ref = _flatten(default.model_dump())
    name = run.get("defaults") or ("axial-torsional" if run.get("model") == "axial-torsional"
                                   else "thesis")
    rows = []
    for key in list(values) + [k for k in ref if k not in values]:
        v, d = values.get(key), ref.get(key)
        rows.append({"key": key, "value": v, "default": d, "unit": unit_of(key),
                     "_changed": v != d})
    changed = [r["key"] for r in rows if r["_changed"]]
    intro = (f"<p>Compared with the <b>{_e(name)}</b> case "
             f"({'Table 4.1' if name == 'axial-torsional' else 'Appendix F'}): "
             f"<span class='legend'>{len(changed)} value(s) differ</span>"
             + (": " + ", ".join(f"<code>{_e(k)}</code>" for k in changed) if changed else "")
             + ".</p>")
    return intro + _table(rows, ["key", "value", "default", "unit"])


def _provenance(run: dict, run_dir: Path) -> str:
    argv = run.get("argv")
    # a run saved from Python records its call as the one string of argv
    line = (argv[0] if len(argv) == 1 else shlex.join(argv)) if isinstance(argv, list) else None
    d = {"command line": line,
         "command": run.get("command"), "model": run.get("model"),
         "drillstring version": run.get("drillstring_version"),
         "python version": run.get("python_version"), "date (UTC)": run.get("date_utc"),
         "wall time (s)": run.get("wall_time_s"), "seed": run.get("seed"),
         "default case": run.get("defaults"), "run folder": str(run_dir),
         "report written": datetime.now(UTC).isoformat(timespec="seconds")
         + f" by drillstring {__version__}"}
    out = _table([{"item": k, "value": v} for k, v in d.items()], ["item", "value"])
    if run.get("warnings"):
        out += ("<h3>warnings</h3><ul>"
                + "".join(f"<li>{_e(str(w))}</li>" for w in run["warnings"]) + "</ul>")
    if run.get("extra"):
        out += "<h3>recorded by the command</h3>" + _generic(run["extra"], 1)
    if not run:
        out = ("<p class='muted'>no run.json in this folder: provenance unknown</p>" + out)
    return out


def _figures(paths: list[tuple[str, Path]]) -> str:
    if not paths:
        return "<p class='muted'>no figures in this run folder</p>"
    out = []
    for rel, p in paths:
        data = base64.b64encode(p.read_bytes()).decode("ascii")
        cap = CAPTIONS.get(p.name, p.stem.replace("_", " "))
        out.append(f"<figure><img src='data:image/png;base64,{data}' alt='{_e(rel)}'>"
                   f"<figcaption>{_e(cap)} <span class='muted'>({_e(rel)})</span>"
                   "</figcaption></figure>")
    return "".join(out)


def _pngs(root: Path) -> list[tuple[str, Path]]:
    found = []
    for p in sorted(root.rglob("*.png")):
        rel = p.relative_to(root)
        if any(part.endswith(".zarr") for part in rel.parts) or len(rel.parts) > 4:
            continue
        found.append((rel.as_posix(), p))
    order = list(CAPTIONS)  # this folder's figures first, the known ones in the thesis' order
    found.sort(key=lambda x: (len(Path(x[0]).parts), order.index(x[1].name)
                              if x[1].name in order else len(order), x[0]))
    return found


def _is_store(path: Path) -> bool:
    return (path / "zarr.json").is_file() or (path / ".zgroup").is_file()


def _page(title: str, subtitle: str, sections: list[tuple[str, str, str]]) -> str:
    nav = "".join(f"<a href='#{sid}'>{_e(name)}</a>" for sid, name, _ in sections)
    body = "".join(f"<section id='{sid}'><h2>{_e(name)}</h2>{content}</section>"
                   for sid, name, content in sections)
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{_e(title)}</title><link rel='icon' href='data:,'>"
            f"<style>{_CSS}</style></head><body><header><h1>{_e(title)}</h1>"
            f"<p>{_e(subtitle)}</p><nav>{nav}</nav></header><main>{body}</main></body></html>")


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
        parts = []
        if main_file in jsons and isinstance(jsons[main_file], dict):
            parts.append(HEADLINES[kind](jsons[main_file]))
        for name, obj in jsons.items():
            if obj is None:
                continue
            if name == main_file and kind in HEADLINES:
                parts.append(f"<details><summary>all values of {_e(name)}</summary>"
                             f"{_generic(obj)}</details>")
            else:
                parts.append(f"<h3>{_e(name)}</h3>{_generic(obj)}")
        if not parts:
            parts.append("<p class='muted'>no JSON results in this folder</p>")
        results.append(("results", "Results", "".join(parts)))
        cfg = root / CONFIG_FILE
        config_text = cfg.read_text() if cfg.is_file() else None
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
