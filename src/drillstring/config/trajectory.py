"""The well path and the friction along the string (``trajectory``; deviated wells, torque and
drag)."""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Annotated

from pydantic import Field, field_validator, model_validator

from drillstring.config.base import NonNegative, Positive, _Model, _plausible

if TYPE_CHECKING:
    from drillstring.config.model import Config

__all__ = ["FrictionInterval", "SurveyStation", "Trajectory"]


# at a time, each message names the station); that it reaches the bit is checked by Config.

SurveyStation = Annotated[list[float], Field(min_length=3, max_length=3)]


class FrictionInterval(_Model):
    """Friction between string and wall over one interval of measured depth of the hole
    (e.g. the cased hole); outside every interval the trajectory's own coefficients hold."""

    top: NonNegative = Field(description="measured depth of the interval's top, m",
                             json_schema_extra=_plausible(0.0, 15e3))
    bottom: NonNegative = Field(description="measured depth of the interval's bottom, m",
                             json_schema_extra=_plausible(0.0, 15e3))
    friction_coefficient: NonNegative = Field(
        description="sliding (kinetic) friction coefficient mu over the interval, -",
        json_schema_extra=_plausible(0.0, 0.8, "lubricated casing to sticky open hole"))
    static_friction_coefficient: NonNegative = Field(
        description="static friction coefficient mu_s over the interval (for the dynamics; "
                    "usually at least the sliding one), -",
        json_schema_extra=_plausible(0.0, 1.0))

    @model_validator(mode="after")
    def _ordered(self) -> FrictionInterval:
        if not self.top < self.bottom:
            raise ValueError(f"top ({self.top} m) must be above bottom ({self.bottom} m)")
        return self


class Trajectory(_Model):
    """The well path and the friction between string and wall (torque and drag; docs page
    "Torque and drag").  Stations are interpolated by minimum curvature; the bit is at the
    measured depth of the string's length.  An empty (or vertical) survey is the thesis'
    vertical well; the axial-torsional dynamics also run a deviated well, with friction
    along the string (docs page "Deviated-well dynamics")."""

    survey: list[SurveyStation] = Field(
        default_factory=list,
        description="survey stations [md, inclination, azimuth]: measured depth from the "
                    "top (first station 0, strictly increasing), inclination from the "
                    "vertical in [0, 180], azimuth from north towards east in [0, 360]; empty: "
                    "vertical, m and deg")
    friction_coefficient: NonNegative = Field(
        0.25, description="sliding (kinetic) friction coefficient mu between string and wall "
                          "outside the friction intervals, -",
        json_schema_extra=_plausible(0.0, 0.8, "lubricated casing to sticky open hole"))
    static_friction_coefficient: NonNegative = Field(
        0.3, description="static friction coefficient mu_s outside the friction intervals "
                         "(for the dynamics; usually at least the sliding one), -",
        json_schema_extra=_plausible(0.0, 1.0))
    friction_regularisation_speed: Positive = Field(
        1e-3, description="sliding speed eps that regularises the direction of the friction "
                          "along the string at rest (dynamics; well below stribeck_speed), "
                          "m/s", json_schema_extra=_plausible(1e-6, 0.05))
    stribeck_speed: Positive = Field(
        0.05, description="sliding speed v_s of the decay from the static to the sliding "
                          "friction coefficient along the string (dynamics), m/s",
        json_schema_extra=_plausible(1e-4, 1.0))
    friction_intervals: list[FrictionInterval] = Field(
        default_factory=list, description="friction coefficients over intervals of measured "
                                          "depth (e.g. cased and open hole)")
    tool_joint_diameters: list[Positive] = Field(
        default_factory=list,
        description="contact diameter of each section with the wall (its tool joints), one "
                    "per section; empty: the sections' outer diameters, m",
        json_schema_extra=_plausible(0.03, 0.7))

    @field_validator("survey")
    @classmethod
    def _stations(cls, survey: list[list[float]]) -> list[list[float]]:
        for i, (md, inc, azi) in enumerate(survey):
            if i == 0 and md != 0.0:
                raise ValueError(f"station 0 must be at md 0 m, not {md:g} m")
            if i > 0 and not md > survey[i - 1][0]:
                raise ValueError(f"station {i}: md {md:g} m must be greater than the "
                                 f"previous station's {survey[i - 1][0]:g} m")
            if not 0.0 <= inc <= 180.0:
                raise ValueError(f"station {i}: inclination {inc:g} deg is outside [0, 180]")
            if not 0.0 <= azi <= 360.0:
                raise ValueError(f"station {i}: azimuth {azi:g} deg is outside [0, 360]")
            if i > 0 and _turns_back(survey[i - 1], survey[i]):
                raise ValueError(f"stations {i - 1} and {i} point in opposite directions: no "
                                 f"minimum-curvature arc joins them (add a station between)")
        return survey

    @model_validator(mode="after")
    def _intervals_apart(self) -> Trajectory:
        spans = sorted((f.top, f.bottom) for f in self.friction_intervals)
        for (_, b0), (t1, _) in itertools.pairwise(spans):
            if t1 < b0:
                raise ValueError(f"friction_intervals overlap: one starts at {t1:g} m above "
                                 f"the end of another at {b0:g} m")
        return self

    @property
    def is_vertical(self) -> bool:
        """True for the thesis' vertical well: no survey, or every inclination 0."""
        return all(inc == 0.0 for _, inc, _ in self.survey)


def _turns_back(a: list[float], b: list[float]) -> bool:
    """Whether the tangents of two survey stations are (nearly) opposite."""
    def tangent(row):
        inc, azi = math.radians(row[1]), math.radians(row[2])
        return (math.sin(inc) * math.cos(azi), math.sin(inc) * math.sin(azi), math.cos(inc))
    return sum(x * y for x, y in zip(tangent(a), tangent(b), strict=True)) < -1.0 + 1e-9


def _trajectory_fits_the_string(cfg: Config) -> None:
    """The survey reaches the bit and the contact diameters fit the sections and the hole
    (ValueError naming the key)."""
    t = cfg.trajectory
    if t.survey and t.survey[-1][0] < cfg.length * (1.0 - 1e-12):
        raise ValueError(f"trajectory.survey ends at md {t.survey[-1][0]:g} m, above the bit "
                         f"(string length {cfg.length:g} m): add stations down to the bit")
    d = t.tool_joint_diameters
    if d and len(d) != len(cfg.sections):
        raise ValueError(f"trajectory.tool_joint_diameters has {len(d)} values for "
                         f"{len(cfg.sections)} sections (one per section, or none)")
    for i, (dj, s) in enumerate(zip(d, cfg.sections, strict=False)):
        if not s.outer_diameter <= dj < cfg.borehole_diameter:
            raise ValueError(f"trajectory.tool_joint_diameters.{i} ({dj} m) must lie between "
                             f"the section's outer diameter ({s.outer_diameter} m) and the "
                             f"borehole diameter ({cfg.borehole_diameter} m)")
