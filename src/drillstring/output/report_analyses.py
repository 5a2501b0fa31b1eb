"""The report's sections of the analyses beyond the thesis (:mod:`drillstring.output.report`):
the headline tables of ``analyze`` (a measured record), ``calibrate`` (a bit-rock law fitted to
it), ``torque-drag`` and ``top-drive-map``, read from their JSON results, and the sections a
``simulate`` run gets when it leaves the thesis' setting: its top drive (surface torque, top
speed, motor) and its bit-rock law with the law's constants (from ``config.toml``).  A thesis
run (imposed top speed, law (3-31)) gets none of these: its page is unchanged.
"""

from __future__ import annotations

import tomllib
from typing import Any

from drillstring.output.config_reference import unit_of
from drillstring.output.html_tables import _e, _fmt, _kv, _table

__all__ = ["CAPTIONS", "HEADLINES", "RESULT_FILES", "simulate_sections"]

#: main JSON result of each command of this module (the kind guessed from it without run.json)
RESULT_FILES = {"analyze": "analysis.json", "calibrate": "calibration.json",
                "torque-drag": "torque_drag.json", "top-drive-map": "top_drive_map.json"}

#: captions of these analyses' figures
CAPTIONS = {
    "top_and_bit_speed.png": "Top-drive speed and bit speed (top drive, docs/top-drive.md)",
    "surface_torque.png": "Surface torque of the top drive and its motor torque",
    "record_series.png": "The measured record against time (the stick threshold on the bit "
                         "speed)",
    "torque_speed.png": "Torque on bit against bit speed (measured record)",
    "wob_speed.png": "Weight on bit against bit speed (measured record)",
    "calibration.png": "Measured and fitted torque on bit against bit speed",
    "torque_drag_well.png": "The well path (torque and drag)",
    "torque_drag_tension.png": "Tension along the string (pick-up, slack-off, rotating, "
                               "drilling) and the wall contact force",
    "torque_drag_torque.png": "Torque along the string (rotating, drilling)",
    "torque_drag_broomstick.png": "Broomstick plot: hook load against bit depth running into "
                                  "the hole, per friction coefficient",
    "stick_slip_map.png": "Stick-slip factor against top speed per top-drive controller",
    "reflection.png": "Reflection coefficient |R(f)| of each controller's top",
}

# the measures of a top drive in simulate's summary (drillstring.post.top_drive.top_of_string)
_TOP = ("controller", "surface_torque_mean_n_m", "surface_torque_max_n_m",
        "top_speed_min_rad_s", "top_speed_max_rad_s", "motor_torque_mean_n_m",
        "motor_saturated_fraction", "top_drive_stalled")
_MAP_COLUMNS = ["controller", "rpm", "status", "stick_slip_factor", "mean_rop_m_s",
                "fundamental_frequency_hz", "surface_torque_mean_n_m", "surface_torque_max_n_m",
                "top_speed_min_rad_s", "top_speed_max_rad_s", "motor_saturated_fraction",
                "error"]


def _scalars(d: dict, skip: tuple[str, ...] = ()) -> dict:
    return {k: v for k, v in d.items() if k not in skip and not isinstance(v, dict)}


def _columns(rows: list[dict], wanted: list[str]) -> list[str]:
    return [c for c in wanted if any(c in r for r in rows)]


def _analyze(a: dict) -> str:
    """``analysis.json``: the record's measures, then the torque and WOB statistics and the
    rainflow count of the torque."""
    out = [_kv(_scalars(a))]
    for key, title in (("torque_on_bit", "torque on bit"), ("weight_on_bit", "weight on bit"),
                       ("torque_rainflow", "rainflow of the torque on bit")):
        if isinstance(a.get(key), dict):
            part = {k: v for k, v in a[key].items() if not isinstance(v, list | dict)}
            out.append(f"<h3>{_e(title)}</h3>" + _kv(part))
    return "".join(out)


def _calibrate(c: dict) -> str:
    """``calibration.json``: the fit's quality, then each parameter with its standard error."""
    out = [_kv(_scalars(c))]
    errors = c.get("standard_errors") or {}
    rows = []
    for key, value in (c.get("parameters") or {}).items():
        se = errors.get(key)
        rel = se / abs(value) if isinstance(se, int | float) and isinstance(value, int | float) \
            and value else None
        rows.append({"parameter": key, "value": value, "standard error": se,
                     "relative error": rel, "unit": unit_of(key)})
    if rows:
        out.append("<h3>fitted parameters</h3>" + _table(
            rows, ["parameter", "value", "standard error", "relative error", "unit"]))
    return "".join(out)


def _torque_drag(t: dict) -> str:
    """``torque_drag.json``: hookloads, surface torques and the well (its profile along the
    string is under "all values")."""
    return _kv(_scalars(t))


def _top_drive_map(m: dict) -> str:
    """``top_drive_map.json``: each controller at the operating point, the whole map, and the
    controllers' constants."""
    out = [_kv(_scalars(m, ("operating_point", "records", "gains")))]
    point = list((m.get("operating_point") or {}).values())
    if point:
        out.append(f"<h3>operating point ({_e(_fmt(m.get('rpm')))} RPM)</h3>"
                   + _table(point, _columns(point, _MAP_COLUMNS)))
    records = m.get("records") or []
    if records:
        out.append("<h3>stick-slip map</h3>" + _table(records, _columns(records, _MAP_COLUMNS)))
    gains = [{"controller": k, **v} for k, v in (m.get("gains") or {}).items()]
    if gains:
        out.append("<h3>controller constants</h3>" + _table(gains))
    return "".join(out)


HEADLINES = {"analyze": _analyze, "calibrate": _calibrate, "torque-drag": _torque_drag,
             "top-drive-map": _top_drive_map}


def _bitrock(config_text: str | None) -> dict[str, Any]:
    if not config_text:
        return {}
    try:
        return tomllib.loads(config_text).get("bitrock") or {}
    except tomllib.TOMLDecodeError:
        return {}


def simulate_sections(summary: dict, config_text: str | None) -> str:
    """The sections of a ``simulate`` run beyond the thesis' setting: its top drive (when
    ``summary["controller"]`` is not ``imposed``) and its bit-rock law (when ``bitrock.law``
    of ``config.toml`` is not ``thesis``); "" for a thesis run."""
    out = []
    controller = summary.get("controller")
    if controller not in (None, "imposed"):
        top = {k: summary[k] for k in _TOP if k in summary}
        out.append(f"<h3>top drive: {_e(controller)}</h3>"
                   "<p>the top of the string turned by a speed controller "
                   "(<code>top_drive.controller</code>), its set point the top speed</p>"
                   + _kv(top))
    bitrock = _bitrock(config_text)
    law = bitrock.get("law", "thesis")
    if law != "thesis":
        section = law.replace("-", "_")
        rows = [{"parameter": f"bitrock.{section}.{k}", "value": v,
                 "unit": unit_of(f"bitrock.{section}.{k}")}
                for k, v in (bitrock.get(section) or {}).items()]
        rows += [{"parameter": f"bitrock.{k}", "value": bitrock[k], "unit": unit_of(f"bitrock.{k}")}
                 for k in ("torque_multiplier", "regularization") if k in bitrock]
        out.append(f"<h3>bit-rock law: {_e(law)}</h3>"
                   "<p>not the thesis' (3-31): <code>bitrock.law</code>, its constants below "
                   "(docs/bit-rock-laws.md)</p>" + _table(rows, ["parameter", "value", "unit"]))
    return "".join(out)
