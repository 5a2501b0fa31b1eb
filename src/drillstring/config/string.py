"""The string in its hole: its tubular sections, their material (and the presets of
Table 3.9), the stabilizers, the drilling fluid and the contact with the borehole wall."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from drillstring.config.base import NonNegative, Positive, _Model, _plausible

__all__ = ["MATERIAL_PRESETS", "Contact", "Fluid", "Material", "Section", "Stabilizer"]


class Section(_Model):
    """One tubular section of the string (drill pipe, heavy-weight pipe, drill collar...)."""

    name: str = Field(description="label, e.g. 'drill pipe'")
    length: Positive = Field(description="section length L, m",
                             json_schema_extra=_plausible(1.0, 15e3, "a 1 m sub to a 15 km "
                                                          "string"))
    outer_diameter: Positive = Field(description="outer diameter D_o, m",
                                     json_schema_extra=_plausible(0.03, 0.7, "1.2 to 28 in"))
    inner_diameter: Positive = Field(description="inner (bore) diameter D_i, m",
                                     json_schema_extra=_plausible(0.01, 0.6))
    elements: Annotated[int, Field(gt=0)] = Field(description="number of finite elements",
                                                  json_schema_extra=_plausible(1, 1000))

    @model_validator(mode="after")
    def _bore_inside_tube(self) -> Section:
        if self.inner_diameter >= self.outer_diameter:
            raise ValueError(f"inner_diameter ({self.inner_diameter} m) must be smaller than "
                             f"outer_diameter ({self.outer_diameter} m)")
        return self


class Material(_Model):
    young_modulus: Positive = Field(
        210e9, description="elasticity modulus E, Pa",
        json_schema_extra=_plausible(10e9, 700e9, "composites to tungsten carbide"))
    density: Positive = Field(7850.0, description="mass density rho, kg/m^3",
                              json_schema_extra=_plausible(1000.0, 20e3, "composites to "
                                                           "tungsten"))
    poisson_ratio: Annotated[float, Field(gt=-1.0, lt=0.5)] = Field(
        0.29, description="Poisson coefficient nu, -", json_schema_extra=_plausible(0.1, 0.45))
    shear_factor: Annotated[float, Field(gt=0.0, le=1.0)] = Field(
        6.0 / 7.0, description="shearing correction factor k_s, -",
        json_schema_extra=_plausible(0.3, 1.0, "thin tube to solid bar"))

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)), Pa (Eq. 3-14)."""
        return self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))


# Table 3.9 (Section 3.7.3): E in Pa, rho in kg/m^3, nu; the shear factor k_s is kept.
# Steel here is Table 3.9's 7805 kg/m^3, not Appendix F's 7850 (the Material default).
MATERIAL_PRESETS: dict[str, dict[str, float]] = {
    "steel": {"young_modulus": 210e9, "density": 7805.0, "poisson_ratio": 0.29},
    "aluminium": {"young_modulus": 70e9, "density": 2700.0, "poisson_ratio": 0.35},
    "kevlar": {"young_modulus": 112e9, "density": 1440.0, "poisson_ratio": 0.36},
}


class Stabilizer(_Model):
    position: NonNegative = Field(description="distance x_stab from the top, m",
                                  json_schema_extra=_plausible(0.0, 15e3))
    stiffness: Positive = Field(description="lateral spring stiffness k_stab, N/m (Eq. 3-29)",
                                json_schema_extra=_plausible(1e4, 1e10))


class Fluid(_Model):
    density: Positive = Field(1200.0, description="drilling-mud density rho_f, kg/m^3",
                              json_schema_extra=_plausible(500.0, 2600.0, "foam to the "
                                                           "heaviest weighted muds"))
    inlet_flow_velocity: NonNegative = Field(
        4.0, description="flow speed U_i0 in the bore of the first (top) section, m/s",
        json_schema_extra=_plausible(0.0, 20.0))
    friction_coefficient: NonNegative = Field(
        0.0125, description="viscous friction coefficient C_f of the annular flow, - (3-36)",
        json_schema_extra=_plausible(0.0, 0.1))
    viscous_damping: NonNegative = Field(
        0.0, description="viscous damping coefficient k, N s/m^2 (3-37)",
        json_schema_extra=_plausible(0.0, 1e4))
    pump_pressure: NonNegative = Field(
        0.0, description="pump pressure p_cte at the top of the bore, Pa (3-38)",
        json_schema_extra=_plausible(0.0, 100e6, "0 to 100 MPa"))


class Contact(_Model):
    impact_stiffness: Positive = Field(1e8, description="impact stiffness k_ip, N/m (3-27)",
                                       json_schema_extra=_plausible(1e5, 1e11))
    rubbing_friction: NonNegative = Field(
        5e-4, description="string-borehole friction coefficient mu_ip, - (3-28)",
        json_schema_extra=_plausible(0.0, 1.0))
