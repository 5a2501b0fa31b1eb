"""Plausible ranges: the values a valid configuration may hold but a run should not use
without ``allow_implausible``, and the units of the fields' descriptions."""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel

from drillstring.config.errors import ALLOW_HINT, ImplausibleError

if TYPE_CHECKING:
    from drillstring.config.model import Config

__all__ = ["Finding", "check_plausible", "enforce", "implausible_values", "plausible_range",
           "split_unit"]

# The check runs where a configuration is used for a run (load_config, the analyses of
# drillstring.api, the command line), not in the pydantic validation: a study may build
# Config objects anywhere in the valid ranges.


@dataclass(frozen=True)
class Finding:
    """One implausible input.

    Attributes
    ----------
    parameter : the dotted configuration key, e.g. ``"operation.top_speed_hz"``.
    message : one line, ``config: KEY: what is wrong``.
    refused : True: refused unless ``allow_implausible``; False: a warning only.
    """

    parameter: str
    message: str
    refused: bool = True


# "text, UNIT", "text, UNIT (3-36)", "text, UNIT (a (b))", "text, UNIT: more"
_UNIT = re.compile(r"^(?P<text>.*?), (?P<unit>[-\w^/ ·]{1,14}?)"
                   r"(?P<ref>\s*\((?:[^()]|\([^()]*\))*\)|:\s.*)?$")
_UNIT_INSIDE = re.compile(r", (?P<unit>[-\w^/]{1,8}), ")  # "text, Hz, more text"


def split_unit(description: str | None) -> tuple[str, str]:
    """(unit, the rest) of a numeric field's description: the unit is its last
    comma-separated part (``"section length L, m"`` -> ``("m", "section length L")``)."""
    text = (description or "").strip()
    m = _UNIT.match(text)
    if m is not None:
        unit, ref = m["unit"].strip(), m["ref"] or ""
        if unit.endswith("/") and ref.startswith("("):  # "m/(N s)"
            unit, ref = unit + ref, ""
        return unit, (m["text"] + (ref if ref.lstrip().startswith("(")
                                   else ref.replace(":", ";", 1))).strip()
    m = _UNIT_INSIDE.search(text)
    return (m["unit"], text) if m else ("", text)


def plausible_range(info) -> tuple[float, float, str] | None:
    """(lo, hi, note) of a pydantic field (``Model.model_fields[name]``); None: no range (a
    string, a choice, a flag, a group)."""
    extra = info.json_schema_extra
    if not isinstance(extra, dict) or "plausible" not in extra:
        return None
    lo, hi = extra["plausible"]
    return lo, hi, str(extra.get("plausible_note", ""))


def _leaves(model: BaseModel, prefix: str = "") -> Iterator[tuple[str, Any, Any]]:
    """(dotted key, value, field info) of every leaf value; list entries are numbered."""
    for name, info in type(model).model_fields.items():
        value, key = getattr(model, name), prefix + name
        if isinstance(value, BaseModel):
            yield from _leaves(value, key + ".")
        elif isinstance(value, list):
            for i, v in enumerate(value):
                if isinstance(v, BaseModel):
                    yield from _leaves(v, f"{key}.{i}.")
                else:
                    yield f"{key}.{i}", v, info
        else:
            yield key, value, info


def _number(x: float | str, unit: str = "") -> str:
    return (x if isinstance(x, str) else f"{x:g}") + (f" {unit}" if unit and unit != "-" else "")


def implausible_values(cfg: Config) -> list[Finding]:
    """Every value of ``cfg`` outside its plausible range (the ``plausible`` entry of its
    field; the configuration reference lists them), in the order of the model."""
    out = []
    for key, value, info in _leaves(cfg):
        rng = plausible_range(info)
        if rng is None or isinstance(value, bool) or not isinstance(value, int | float):
            continue
        lo, hi, note = rng
        if lo <= value <= hi:
            continue
        unit = split_unit(info.description)[0]
        if f"{value:g}" in (f"{lo:g}", f"{hi:g}"):      # just outside: all the digits
            value = repr(value)
        out.append(Finding(key, f"config: {key}: {_number(value, unit)} is outside the "
                                f"plausible range {_number(lo)} to {_number(hi, unit)}"
                                + (f" ({note})" if note else "")))
    return out


def enforce(findings: Sequence[Finding], *, allow_implausible: bool = False) -> list[str]:
    """Refuse the first refused finding unless ``allow_implausible``; return the warnings,
    one line each: the findings that are warnings only and, with ``allow_implausible``, the
    refused ones, run anyway.

    Raises
    ------
    ImplausibleError
        for the first refused finding unless ``allow_implausible`` (``parameter``: its key).
    """
    out = []
    for f in findings:
        if f.refused and not allow_implausible:
            raise ImplausibleError(f"{f.message}; {ALLOW_HINT}", parameter=f.parameter)
        out.append(f"{f.message} (run anyway: implausible inputs allowed)" if f.refused
                   else f.message)
    return out


def check_plausible(cfg: Config, *, allow_implausible: bool = False) -> list[str]:
    """Refuse a configuration with a value outside its plausible range
    (:func:`implausible_values`) unless ``allow_implausible``; returns the warnings (one line
    per implausible value run anyway).

    Raises
    ------
    ImplausibleError
        naming the first implausible key, its value and its range.

    Examples
    --------
    >>> from drillstring.config import check_plausible, thesis_config, with_overrides
    >>> check_plausible(thesis_config())
    []
    >>> fast = with_overrides(thesis_config(), ["operation.top_speed_hz=1e9"])
    >>> check_plausible(fast)
    Traceback (most recent call last):
    ...
    drillstring.config.ImplausibleError: config: operation.top_speed_hz: 1e+09 Hz is outside \
the plausible range 0 to 5 Hz (0 to 300 RPM); allow_implausible=True runs it anyway
    >>> check_plausible(fast, allow_implausible=True)  # doctest: +ELLIPSIS
    ['config: operation.top_speed_hz: 1e+09 Hz is outside the plausible range 0 to 5 Hz ...]
    """
    return enforce(implausible_values(cfg), allow_implausible=allow_implausible)
