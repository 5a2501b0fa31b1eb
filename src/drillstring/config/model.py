"""The whole configuration (``Config``), its TOML form, loading and ``KEY=VALUE`` overrides."""

from __future__ import annotations

import math
import tomllib
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import Field, ValidationError, model_validator

from drillstring.config.base import NonNegative, Positive, _Model, _plausible
from drillstring.config.bitrock import BitRock
from drillstring.config.errors import ConfigError, ImplausibleWarning
from drillstring.config.integrity import Integrity
from drillstring.config.plausible import check_plausible
from drillstring.config.simulation import (
    Damping,
    FullModelOptions,
    Operation,
    Simulation,
    _full_simulation,
)
from drillstring.config.string import (
    MATERIAL_PRESETS,
    Contact,
    Fluid,
    Material,
    Section,
    Stabilizer,
)
from drillstring.config.top_drive import TopDrive
from drillstring.config.trajectory import Trajectory, _trajectory_fits_the_string

__all__ = ["Config", "load_config", "read_config", "with_overrides"]


def _thesis_sections() -> list[Section]:
    # 32 + 24 elements: the split of the thesis' 56 elements that reproduces Tables 3.2/3.3
    # (element lengths 43.75 m and 8.33 m); see docs/interpretation.md.
    return [
        Section(name="drill pipe", length=1400.0, outer_diameter=0.127, inner_diameter=0.095,
                elements=32),
        Section(name="drill collar", length=200.0, outer_diameter=0.2286,
                inner_diameter=0.0762, elements=24),
    ]


class Config(_Model):
    """The whole drill-string model. Defaults: Appendix F of the thesis."""

    sections: list[Section] = Field(default_factory=_thesis_sections, min_length=1,
                                    description="sections from the top down to the bit")
    material: Material = Field(default_factory=Material)
    borehole_diameter: Positive = Field(0.3, description="borehole (channel) diameter D_ch, m",
                                        json_schema_extra=_plausible(0.05, 1.0, "2 to 39 in"))
    stabilizers: list[Stabilizer] = Field(
        default_factory=lambda: [Stabilizer(position=1400.0, stiffness=17.5e6)])
    fluid: Fluid = Field(default_factory=Fluid)
    contact: Contact = Field(default_factory=Contact)
    bitrock: BitRock = Field(default_factory=BitRock)
    damping: Damping = Field(default_factory=Damping)
    operation: Operation = Field(default_factory=Operation)
    top_drive: TopDrive = Field(default_factory=TopDrive)
    simulation: Simulation = Field(default_factory=_full_simulation)
    full_model: FullModelOptions = Field(default_factory=FullModelOptions)
    integrity: Integrity = Field(default_factory=Integrity)
    trajectory: Trajectory = Field(default_factory=Trajectory)
    gravity: NonNegative = Field(9.81, description="gravity acceleration g, m/s^2",
                                 json_schema_extra=_plausible(0.0, 25.0))

    @property
    def length(self) -> float:
        """Total length of the string L, m."""
        return math.fsum(s.length for s in self.sections)

    @model_validator(mode="after")
    def _fits_the_hole(self) -> Config:
        for i, s in enumerate(self.sections):
            if s.outer_diameter >= self.borehole_diameter:
                raise ValueError(
                    f"sections.{i}.outer_diameter ({s.outer_diameter} m) must be smaller than "
                    f"borehole_diameter ({self.borehole_diameter} m)")
        for i, st in enumerate(self.stabilizers):
            if st.position > self.length:
                raise ValueError(f"stabilizers.{i}.position ({st.position} m) lies outside the "
                                 f"string (length {self.length} m)")
        _trajectory_fits_the_string(self)
        if self.bitrock.law == "rgd" and self.top_drive.controller != "imposed":
            # the top-drive step does not carry the regenerative law's hole-bottom history
            raise ValueError("bitrock.law = 'rgd' (regenerative) runs with the imposed top "
                             "speed only (top_drive.controller = 'imposed')")
        return self

    # --- TOML -------------------------------------------------------------------------
    def to_toml(self) -> str:
        return tomli_w.dumps(self.model_dump())

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_toml())

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        try:
            return cls.model_validate(data)
        except ValidationError as err:
            loc = ".".join(str(p) for p in err.errors()[0]["loc"])
            raise ConfigError(_one_line(err), parameter=loc or None) from None

    @classmethod
    def from_toml(cls, text: str) -> Config:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ConfigError(f"config: not valid TOML: {err}") from None
        return cls.from_dict(data)


def _one_line(err: ValidationError) -> str:
    """First error of a pydantic ValidationError as 'config: field.path: reason'."""
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"])
    msg = e["msg"].removeprefix("Value error, ")
    where = f"{loc}: " if loc else ""
    got = ""
    if e["type"] not in ("missing", "value_error") and "input" in e and not isinstance(
            e["input"], dict | list):
        got = f" (got {e['input']!r})"
    more = f" [and {err.error_count() - 1} more]" if err.error_count() > 1 else ""
    return f"config: {where}{msg}{got}{more}"


def read_config(path: str | Path | None = None) -> Config:
    """A TOML configuration file, validated but not checked for plausibility (see
    :func:`load_config`); ``None`` gives the thesis case (Appendix F)."""
    if path is None:
        return Config()
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config: file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"config: {p} is not a UTF-8 text file ({err.reason} at byte "
                          f"{err.start})") from None
    return Config.from_toml(text)


def load_config(path: str | Path | None = None, overrides: Sequence[str] = (), *,
                allow_implausible: bool = False) -> Config:
    """Load a TOML configuration file (``None``: the thesis case, Appendix F), apply the
    ``KEY=VALUE`` ``overrides`` (see :func:`with_overrides`) and check that every value is
    plausible (:func:`check_plausible`).

    Keys absent from the file keep their default value.

    Raises
    ------
    ConfigError
        a missing file, invalid TOML, an invalid value (the message names the key).
    ImplausibleError
        a value outside its plausible range, unless ``allow_implausible``: then an
        :class:`ImplausibleWarning` is issued instead.
    """
    cfg = with_overrides(read_config(path), list(overrides)) if overrides else read_config(path)
    for message in check_plausible(cfg, allow_implausible=allow_implausible):
        warnings.warn(message, ImplausibleWarning, stacklevel=2)
    return cfg


def with_overrides(cfg: Config, assignments: list[str]) -> Config:
    """Apply ``KEY=VALUE`` assignments (dotted keys, list indices as numbers; VALUE in TOML
    syntax, bare words taken as strings), e.g. ``fluid.inlet_flow_velocity=10.0`` or
    ``sections.1.elements=48``, and validate the result.  ``material=NAME`` sets E, rho and
    nu to a preset of Table 3.9 (``MATERIAL_PRESETS``: steel, aluminium, kevlar)."""
    data: dict[str, Any] = cfg.model_dump()
    for item in assignments:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"config: override {item!r} is not of the form KEY=VALUE")
        try:
            value = tomllib.loads(f"v = {raw.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw.strip()
        parts = key.strip().split(".")
        node: Any = data
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise ConfigError(f"config: {where}: no such list entry", parameter=where)
                part = int(part)  # type: ignore[assignment]
            elif not isinstance(node, dict) or part not in node:
                raise ConfigError(f"config: {where}: unknown key", parameter=where)
            if last:
                if parts == ["material"] and isinstance(value, str):
                    value = _material_preset(value, node[part])
                node[part] = value
            else:
                node = node[part]
    return Config.from_dict(data)


def _material_preset(name: str, current: dict[str, Any]) -> dict[str, Any]:
    """The material ``current`` with E, rho, nu of the Table 3.9 preset ``name``."""
    key = name.strip().lower()
    if key not in MATERIAL_PRESETS:
        raise ConfigError(f"config: material: unknown preset {name!r} (choose from "
                          f"{', '.join(MATERIAL_PRESETS)})", parameter="material")
    return {**current, **MATERIAL_PRESETS[key]}
