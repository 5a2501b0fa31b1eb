"""The sections of the report (:mod:`drillstring.output.report`): the headline table of each
known kind of run, the provenance, the figures (embedded PNGs, captioned) and the
configuration compared with its default case."""

from __future__ import annotations

import base64
import shlex
import tomllib
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from drillstring import __version__
from drillstring.output.config_reference import unit_of
from drillstring.output.html_tables import _e, _generic, _kv, _table
from drillstring.output.report_analyses import CAPTIONS as ANALYSIS_CAPTIONS
from drillstring.output.runfolder import default_config_for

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
    **ANALYSIS_CAPTIONS,        # the analyses beyond the thesis (top drive, records...)
}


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
