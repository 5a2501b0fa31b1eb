"""The configuration reference, generated from the pydantic model of :mod:`drillstring.config`.

Every leaf field with its type, default (thesis case and axial-torsional case), unit, valid
range (what the validation accepts), plausible range (what a run accepts without
``--allow-implausible``: see :func:`drillstring.config.check_plausible`) and description.
The unit is the last comma-separated part of a field's description (the convention of
:mod:`drillstring.config`: "section length L, m"; :func:`drillstring.config.split_unit`).
``python -m drillstring.output.config_reference`` prints the Markdown page that the
documentation build includes (``docs/hooks/config_reference.py``).
"""

from __future__ import annotations

import re
import sys
import typing
from dataclasses import dataclass
from typing import Any, Literal, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel

from drillstring.config import Config, axial_torsional_config, plausible_range, split_unit

__all__ = ["Field", "fields", "markdown", "unit_of"]


@dataclass(frozen=True)
class Field:
    key: str            # dotted path; "[]" marks a list of sections, e.g. "sections[].length"
    group: str          # top-level group ("material", "simulation", "" for top-level scalars)
    type: str
    default: Any        # thesis case (Config()); a list over the entries under "[]"
    default_axial_torsional: Any
    unit: str
    range: str
    plausible: str      # "lo to hi (note)"; "" where any valid value is plausible
    description: str


def _split_unit(description: str | None, numeric: bool) -> tuple[str, str]:
    if not numeric:
        return "", (description or "").strip()
    return split_unit(description)


def _plausible(info, is_list: bool) -> str:
    rng = plausible_range(info)
    if rng is None:
        return ""
    lo, hi, note = rng
    text = f"{lo:g} to {hi:g}" + (f" ({note})" if note else "")
    return f"each {text}" if is_list else text


def _range(annotation: Any, metadata: list) -> str:
    parts = []
    for c in metadata:
        for cls, sym, attr in ((at.Gt, ">", "gt"), (at.Ge, "≥", "ge"), (at.Lt, "<", "lt"),
                               (at.Le, "≤", "le")):
            if isinstance(c, cls):
                parts.append(f"{sym} {getattr(c, attr):g}")
    if get_origin(annotation) is Literal:
        return "one of " + ", ".join(f"`{a}`" for a in get_args(annotation))
    if get_origin(annotation) is list:
        n = [c for c in metadata if isinstance(c, at.MinLen | at.MaxLen)]
        lo = next((c.min_length for c in n if isinstance(c, at.MinLen)), None)
        hi = next((c.max_length for c in n if isinstance(c, at.MaxLen)), None)
        (item,) = get_args(annotation) or (Any,)
        inner = _range(*_unwrap(item))
        count = (f"{lo} values" if lo == hi and lo is not None else
                 f"at least {lo} values" if lo else "values")
        return count + (f", each {inner}" if inner else "")
    return " and ".join(parts) if parts else ("any" if annotation in (float, int) else "")


def _unwrap(annotation: Any) -> tuple[Any, list]:
    """(bare type, constraints) of ``Annotated[float, Field(gt=0)]`` and the like."""
    meta: list = []
    if get_origin(annotation) is typing.Annotated:
        base, *extra = get_args(annotation)
        for e in extra:
            meta.extend(getattr(e, "metadata", [e]))
        annotation = base
    return annotation, meta


def _type_name(annotation: Any) -> str:
    if get_origin(annotation) is Literal:
        return "string"
    if get_origin(annotation) is list:
        (item,) = get_args(annotation)
        return f"list of {_type_name(_unwrap(item)[0])}"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(
        annotation, getattr(annotation, "__name__", str(annotation)))


def _get(obj: Any, parts: list[str]) -> Any:
    """Value at a dotted path; a list of the values over the entries under "[]"."""
    for i, part in enumerate(parts):
        if part.endswith("[]"):
            seq = getattr(obj, part[:-2])
            return [_get(x, parts[i + 1:]) for x in seq]
        obj = getattr(obj, part)
    return obj


def _walk(model: type[BaseModel], prefix: list[str], out: list[tuple[list[str], Any, Any]]):
    for name, info in model.model_fields.items():
        ann, meta = _unwrap(info.annotation)
        meta = [*meta, *info.metadata]
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            _walk(ann, [*prefix, name], out)
        elif get_origin(ann) is list and isinstance(get_args(ann)[0], type) \
                and issubclass(get_args(ann)[0], BaseModel):
            _walk(get_args(ann)[0], [*prefix, name + "[]"], out)
        else:
            out.append(([*prefix, name], ann, (meta, info)))


def fields() -> list[Field]:
    """Every leaf field of :class:`Config`, in the order of the model."""
    leaves: list = []
    _walk(Config, [], leaves)
    thesis, at_case = Config(), axial_torsional_config()
    rows = []
    for parts, ann, (meta, info) in leaves:
        numeric = ann in (float, int) or get_origin(ann) is list
        unit, text = _split_unit(info.description, numeric)
        rows.append(Field(key=".".join(parts), group=parts[0].removesuffix("[]")
                          if len(parts) > 1 else "", type=_type_name(ann),
                          default=_get(thesis, parts),
                          default_axial_torsional=_get(at_case, parts), unit=unit,
                          range=_range(ann, meta),
                          plausible=_plausible(info, get_origin(ann) is list),
                          description=text))
    return rows


def unit_of(key: str) -> str:
    """Unit of a dotted key of a dumped configuration, e.g. ``sections.1.length`` -> "m"."""
    pattern = re.sub(r"\.(\d+)(?=\.|$)", "[]", key)
    return _units().get(pattern, "")


_UNITS: dict[str, str] | None = None


def _units() -> dict[str, str]:
    global _UNITS
    if _UNITS is None:
        _UNITS = {f.key: f.unit for f in fields()}
    return _UNITS


def _group_doc(info) -> str:
    """The description of a group: its field's description and its model's own docstring."""
    ann = info.annotation
    if get_origin(ann) is list:
        ann = get_args(ann)[0]
    own = ann.__dict__.get("__doc__") if isinstance(ann, type) else None
    parts = [info.description, own]
    return " ".join(p.strip().rstrip(".") + "." for p in parts if p)


def _fmt(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, str):
        return f'"{v}"'
    return str(v).lower() if isinstance(v, bool) else str(v)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown() -> str:
    """The configuration reference page (Markdown)."""
    groups: dict[str, list[Field]] = {"": []}
    for f in fields():
        groups.setdefault(f.group, []).append(f)
    doc = {name: _group_doc(info) for name, info in Config.model_fields.items()}
    lines = [
        "# Configuration reference",
        "",
        "<!-- generated from drillstring.config by drillstring.output.config_reference; "
        "do not edit -->",
        "",
        "Every setting of a configuration file (`drillstring config > my_well.toml` writes "
        "the thesis case) and of `--set KEY=VALUE`. All quantities are SI. *Default* is the "
        "thesis case of Chapter 3 (Appendix F, `Config()`, used by `modes`); *axial-torsional* "
        "is the case of Sections 4.7-4.8 (Table 4.1, `axial_torsional_config()`, used by "
        "`simulate`, `montecarlo`, `identify` and `optimize`) where it differs. Keys written "
        "`sections[]` are per list entry: `--set sections.1.elements=48` sets the second "
        "section; the default column lists the entries' values.",
        "",
        "*Valid range* is what a configuration must satisfy to be read at all. *Plausible "
        "range* is what a drill string and its simulation physically are (lengths, "
        "diameters, moduli, speeds up to 300 RPM...): a run (`modes`, `simulate`, "
        "`montecarlo`, ... and the Python analyses) refuses a value outside it with one line "
        "naming the key, the value and the range, unless `--allow-implausible` "
        "(`allow_implausible=True`) is given; the run then records the warning in its "
        "`run.json`. Before a simulation the time step is also checked against the highest "
        "retained mode and the top rotation per step (see the Reliability page).",
        "",
    ]
    for group, rows in groups.items():
        title = group or "top level"
        lines += [f"## `{title}`" if group else "## Top level", ""]
        d = " ".join(doc.get(group, "").split()) if group else ""
        if d:
            lines += [d, ""]
        lines += ["| key | type | default | axial-torsional | unit | valid range | "
                  "plausible range | description |", "|---|---|---|---|---|---|---|---|"]
        for f in rows:
            other = "" if f.default_axial_torsional == f.default \
                else _fmt(f.default_axial_torsional)
            lines.append(f"| `{f.key}` | {f.type} | {_cell(_fmt(f.default))} | "
                         f"{_cell(other)} | {_cell(f.unit)} | {_cell(f.range)} | "
                         f"{_cell(f.plausible)} | {_cell(f.description)} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.stdout.write(markdown())
