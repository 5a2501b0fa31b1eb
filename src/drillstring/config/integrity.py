"""The integrity limits and measures (``integrity``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from drillstring.config.base import NonNegative, Positive, _Model, _plausible

__all__ = ["Integrity"]


class Integrity(_Model):
    """Integrity limits and measures (Sections 4.7.3, 4.8; Appendices I, J)."""

    stress_limit: Positive = Field(650e6, description="von Mises stress limit sigma_max, Pa",
                                   json_schema_extra=_plausible(50e6, 3e9, "50 MPa to 3 GPa"))
    ultimate_stress: Positive = Field(
        650e6, description="ultimate stress in Goodman's relation (Appendix J), Pa",
        json_schema_extra=_plausible(50e6, 3e9, "50 MPa to 3 GPa"))
    damage_limit: Positive = Field(1.0, description="fatigue damage limit d_max, -",
                                   json_schema_extra=_plausible(1e-3, 10.0))
    stick_slip_limit: Positive = Field(1.20, description="stick-slip factor limit ss_max, -",
                                       json_schema_extra=_plausible(0.05, 10.0))
    penetration_for_damage: Positive = Field(
        2000.0, description="penetration p_r the damage is extrapolated to (4-54), m",
        json_schema_extra=_plausible(1.0, 1e5))
    critical_point_x: NonNegative = Field(
        1400.0, description="depth of the critical section, m (y = z = r_o cos(pi/4))",
        json_schema_extra=_plausible(0.0, 15e3))
    critical_side: Literal["pipe", "collar"] = Field(
        "pipe", description="side of a section change at critical_point_x where the stress "
                            "is evaluated: the element above ('pipe') or below ('collar')")
    stress_concentration: Positive = Field(5.0, description="k_f (Appendix I), -",
                                           json_schema_extra=_plausible(1.0, 20.0))
    wohler_c: Positive = Field(4.16e11, description="c of N sigma^b = c (sigma in MPa), MPa^b",
                               json_schema_extra=_plausible(1e6, 1e40, "wide: c grows like "
                                                            "sigma^b"))
    wohler_b: Positive = Field(3.0, description="b of N sigma^b = c, -",
                               json_schema_extra=_plausible(1.0, 20.0))
    cycles: Literal["rainflow", "revolutions", "oscillations"] = Field(
        "rainflow", description="how the fatigue cycles n are counted (Appendix J is silent)")
    stick_slip_definition: Literal["thesis", "field"] = Field(
        "field", description="'thesis': (w_max - w_min)/(w_max + w_min) (4-57); 'field': "
                             "(w_max - w_min)/(2 w_mean)")
