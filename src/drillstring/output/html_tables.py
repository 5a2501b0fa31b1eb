"""The HTML of the report (:mod:`drillstring.output.report`): the page, its style sheet, and
any JSON value as tables (keys with a unit suffix, ``_m_s``, ``_hz``..., get the unit)."""

from __future__ import annotations

import html
import json
from typing import Any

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


def _page(title: str, subtitle: str, sections: list[tuple[str, str, str]]) -> str:
    nav = "".join(f"<a href='#{sid}'>{_e(name)}</a>" for sid, name, _ in sections)
    body = "".join(f"<section id='{sid}'><h2>{_e(name)}</h2>{content}</section>"
                   for sid, name, content in sections)
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{_e(title)}</title><link rel='icon' href='data:,'>"
            f"<style>{_CSS}</style></head><body><header><h1>{_e(title)}</h1>"
            f"<p>{_e(subtitle)}</p><nav>{nav}</nav></header><main>{body}</main></body></html>")
