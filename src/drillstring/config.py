"""Validated configuration of a drill-string model, loaded from and saved to TOML.

Every default is the thesis data: Appendix F for the full model (Chapters 3 and 4.4).
All quantities are SI (m, kg, s, N, Pa, rad); the unit of each field is in its description.
The x axis points down the well from the top (x = 0) to the bit (x = L).
"""

from __future__ import annotations

import itertools
import math
import re
import tomllib
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import tomli_w
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

__all__ = [
    "MATERIAL_PRESETS",
    "Config",
    "ConfigError",
    "Finding",
    "ImplausibleError",
    "ImplausibleWarning",
    "axial_torsional_config",
    "check_plausible",
    "enforce",
    "implausible_values",
    "load_config",
    "plausible_range",
    "read_config",
    "split_unit",
    "thesis_config",
    "with_overrides",
]


class ConfigError(ValueError):
    """Invalid input: a configuration key or an argument of a library function.

    The message is one line naming the parameter and the reason, e.g. ``level = 1.5 is
    outside (0, 1)`` or ``config: simulation.time_step: Input should be greater than 0``.

    Attributes
    ----------
    parameter : the name of what is wrong, as a Python caller wrote it: a function's
        argument (``"level"``, ``"samples"``), an attribute (``"uncertainty.bitrock"``) or a
        configuration key (``"simulation.time_step"``); None when no single parameter is at
        fault.  The message starts with it (after ``config:`` for a configuration key).  The
        command line uses it to name its flag.
    """

    def __init__(self, message: str, parameter: str | None = None) -> None:
        super().__init__(message)
        self.parameter = parameter

    def __reduce__(self):   # keeps the parameter across processes (Dask workers)
        return type(self), (str(self), self.parameter)


class ImplausibleError(ConfigError):
    """A valid but physically implausible input: a value outside its plausible range (the
    configuration reference lists them) or a time step that cannot resolve the model.  The
    message names the key, the value and the range; ``allow_implausible=True`` runs it anyway
    (the command line: ``--allow-implausible``), with an :class:`ImplausibleWarning`."""


class ImplausibleWarning(UserWarning):
    """An implausible input run anyway (``allow_implausible=True``), or a time step that
    resolves the model poorly; the run's provenance (``run.json``) records it."""


#: the end of an ImplausibleError's message (the command line names its flag instead)
ALLOW_HINT = "allow_implausible=True runs it anyway"


def _plausible(lo: float, hi: float, note: str = "") -> dict[str, Any]:
    """The ``json_schema_extra`` of a field: its plausible range [lo, hi] in the field's unit
    (each entry's, for a list), with a short note in physical terms."""
    return {"plausible": (lo, hi), **({"plausible_note": note} if note else {})}


Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class _Model(BaseModel):
    # strict: no silent "1400" -> 1400.0; forbid: a typo in a key is an error, not a default.
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False,
                              validate_assignment=True)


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


#: the bit-rock laws (drillstring.interactions.bit; docs/bit-rock-laws.md)
BIT_LAWS = ("thesis", "friction-3-33", "detournay", "stribeck", "rgd")


class Friction333(_Model):
    """Constants of the friction-type torque (3-33), paired with the axial law (3-31)."""

    mu_bit: Positive = Field(0.04, description="bit factor mu_bit, - (3-33; Fig. 3.9: 0.04)",
                             json_schema_extra=_plausible(1e-3, 1.0))
    alpha1: NonNegative = Field(1.0, description="alpha1 of the velocity-weakening term, s/rad",
                                json_schema_extra=_plausible(0.0, 100.0))
    alpha2: NonNegative = Field(1.0, description="alpha2, s^2/rad^2",
                                json_schema_extra=_plausible(0.0, 100.0))


class _Cutting(_Model):
    """The cutting and contact constants of Detournay and Defourny (1992), shared by the
    ``detournay`` and ``rgd`` laws."""

    specific_energy: Positive = Field(
        2.46e8, description="intrinsic specific energy eps, Pa",
        json_schema_extra=_plausible(1e6, 2e9, "soft shale to hard granite"))
    force_ratio: Positive = Field(0.6, description="ratio zeta of the cutting forces, -",
                                  json_schema_extra=_plausible(0.1, 2.0))
    contact_strength: NonNegative = Field(
        6.95e7, description="contact strength sigma, Pa",
        json_schema_extra=_plausible(0.0, 2e9))
    wear_flat_length: NonNegative = Field(
        0.01, description="total wear-flat length l, m (0: a sharp bit, pure cutting)",
        json_schema_extra=_plausible(0.0, 0.1))
    friction: NonNegative = Field(0.6, description="friction coefficient mu, -",
                                  json_schema_extra=_plausible(0.0, 2.0))
    gamma: Positive = Field(1.0, description="bit constant gamma of the contact torque, -",
                            json_schema_extra=_plausible(0.3, 3.0))
    radius: Positive = Field(0.1, description="bit radius a, m",
                             json_schema_extra=_plausible(0.02, 0.5, "1.6 to 39 in bits"))
    contact_regularization: Positive = Field(
        1e-4, description="speed v_e regularising the contact force at u_dot = 0, m/s",
        json_schema_extra=_plausible(1e-7, 1e-2))


class Detournay(_Cutting):
    """Cutting and frictional contact (Detournay and Defourny 1992).  The defaults give the
    thesis' steady point of Table 4.1 (100 RPM, 100 kN): the same rate of penetration and
    bit torque as (3-31), with a = 0.1 m, zeta = 0.6, mu = 0.6, gamma = 1, l = 1 cm."""

    weakening: NonNegative = Field(
        0.0, description="velocity weakening kappa of the friction, -: mu (1 + kappa "
                         "exp(-(omega/omega_w)^2)); 0: none",
        json_schema_extra=_plausible(0.0, 10.0))
    weakening_speed: Positive = Field(1.0, description="speed omega_w of the weakening, rad/s",
                                      json_schema_extra=_plausible(0.01, 100.0))


class Stribeck(_Model):
    """Static/kinetic friction torque with an exponential Stribeck decay and a viscous term.
    The defaults (proportional to the weight on bit) give the thesis' torque at the steady
    point of Table 4.1 (100 RPM, 100 kN) with mu_s = 0.8, r = 0.1 m."""

    proportional_to_wob: bool = Field(
        True, description="torques mu r W (true) or the constant static_torque and "
                          "kinetic_torque (false)")
    static_friction: Positive = Field(0.8, description="static friction coefficient mu_s, -",
                                      json_schema_extra=_plausible(0.01, 3.0))
    kinetic_friction: Positive = Field(0.4675, description="kinetic friction coefficient "
                                                           "mu_k, -",
                                       json_schema_extra=_plausible(0.01, 3.0))
    radius: Positive = Field(0.1, description="effective radius r of the friction torque, m",
                             json_schema_extra=_plausible(0.01, 0.5))
    static_torque: Positive = Field(8000.0, description="static torque T_s (constant "
                                                        "torques), N m",
                                    json_schema_extra=_plausible(1.0, 1e5))
    kinetic_torque: Positive = Field(4600.0, description="kinetic torque T_k (constant "
                                                         "torques), N m",
                                     json_schema_extra=_plausible(1.0, 1e5))
    stribeck_speed: Positive = Field(1.0, description="Stribeck speed omega_s, rad/s",
                                     json_schema_extra=_plausible(0.01, 100.0))
    viscous: NonNegative = Field(0.0, description="viscous coefficient c_v, N m s/rad",
                                 json_schema_extra=_plausible(0.0, 1e4))


class Rgd(_Cutting):
    """The regenerative law of Richard, Germay and Detournay: the cutting and contact of
    ``detournay`` with the depth of cut set by the hole bottom cut one blade earlier.  The
    defaults (those of ``detournay``) give the thesis' steady point of Table 4.1."""

    blades: Annotated[int, Field(ge=1)] = Field(4, description="number of blades N",
                                                json_schema_extra=_plausible(1, 12))
    depth_regularization: Positive = Field(
        1e-5, description="depth d_e switching the wear-flat contact on with the cut, m",
        json_schema_extra=_plausible(1e-8, 1e-3))
    bins_per_blade: Annotated[int, Field(ge=8)] = Field(
        512, description="angular bins of the stored hole-bottom profile per blade sector",
        json_schema_extra=_plausible(32, 100000))


class BitRock(_Model):
    """The bit-rock law: the thesis' (3-30) with the constants of Appendix F by default, or
    another law of ``drillstring.interactions.bit`` (``law``) with its section."""

    law: Literal["thesis", "friction-3-33", "detournay", "stribeck", "rgd"] = Field(
        "thesis", description="'thesis' (3-31), 'friction-3-33' ((3-33) with the axial law "
                              "(3-31)), 'detournay' (cutting and contact), 'stribeck' "
                              "(friction with Stribeck decay), 'rgd' (regenerative cutting, "
                              "axial-torsional model); docs/bit-rock-laws.md")
    a1: Positive = Field(3.429e-3, description="a1, m/s",
                         json_schema_extra=_plausible(1e-5, 0.05, "0.04 to 180 m/h"))
    a2: Positive = Field(5.672e-8, description="a2, m/(N s)",
                         json_schema_extra=_plausible(5e-10, 5e-6, "thesis / 100 to x 100"))
    a3: Positive = Field(1.374e-4, description="a3, m/rad",
                         json_schema_extra=_plausible(1e-6, 1e-2, "1 um to 1 cm per radian"))
    a4: Positive = Field(9.537e6, description="a4, N rad",
                         json_schema_extra=_plausible(1e5, 1e9, "thesis / 100 to x 100"))
    a5: Positive = Field(1.475e3, description="a5, N m",
                         json_schema_extra=_plausible(10.0, 150e3, "thesis / 100 to x 100"))
    regularization: Positive = Field(2.0, description="regularisation parameter e, rad/s (3-32)",
                                     json_schema_extra=_plausible(0.01, 100.0))
    torque_multiplier: Positive = Field(
        1.0, description="factor on the bit torque t_bit of (3-31) (a4 and a5 scaled) or of "
                         "the selected law, -: the parameter study of Section 3.7.3 "
                         "(Fig. 3.27) uses 4 and 8",
        json_schema_extra=_plausible(0.1, 10.0))
    friction_3_33: Friction333 = Field(default_factory=Friction333)
    detournay: Detournay = Field(default_factory=Detournay)
    stribeck: Stribeck = Field(default_factory=Stribeck)
    rgd: Rgd = Field(default_factory=Rgd)


class Damping(_Model):
    alpha: NonNegative = Field(0.01, description="mass-proportional coefficient alpha, 1/s",
                               json_schema_extra=_plausible(0.0, 2.0))
    beta: NonNegative = Field(3e-4, description="stiffness-proportional coefficient beta, s",
                              json_schema_extra=_plausible(0.0, 1e-2))
    model: Literal["rayleigh", "modal"] = Field(
        "rayleigh", description="'rayleigh': C = alpha M + beta K (3-46); 'modal': "
                                "[C_r]_jj = 2 omega_j xi (3-51)")
    modal_ratio: NonNegative = Field(0.1, description="damping ratio xi of every mode when "
                                                      "model = 'modal', -",
                                     json_schema_extra=_plausible(0.0, 0.5))


class ReducedBasis(_Model):
    """Normal modes kept in the reduced model (3-48), by type.  The axial rigid-body mode is
    always kept; the imposed top rotation is carried by a lifting mode (Section 3.4)."""

    axial: Annotated[int, Field(ge=0)] = Field(3, description="elastic axial modes",
                                               json_schema_extra=_plausible(0, 100))
    torsional: Annotated[int, Field(ge=0)] = Field(4, description="elastic torsional modes",
                                                   json_schema_extra=_plausible(0, 100))
    lateral: Annotated[int, Field(ge=0)] = Field(
        158, description="lateral modes (full model only)",
        json_schema_extra=_plausible(0, 1000))
    max_frequency_hz: NonNegative = Field(
        0.0, description="if > 0: keep every mode below this frequency, Hz, instead of the "
                         "counts above (Appendix E: about 3 x the excitation frequency)",
        json_schema_extra=_plausible(0.0, 200.0))


class Simulation(_Model):
    """Time integration (Appendix D) and the analysis window."""

    t_end: Positive = Field(100.0, description="simulated time, s",
                            json_schema_extra=_plausible(1e-3, 1e5, "up to about a day"))
    time_step: Positive = Field(1e-3, description="time step Delta t, s",
                                json_schema_extra=_plausible(1e-6, 1e-2))
    scheme: Literal["newton", "fixed-point"] = Field(
        "newton", description="'newton' (exact Jacobian of the bit-rock law) or 'fixed-point' "
                              "(Appendix D)")
    tolerance: Positive = Field(1e-9, description="relative convergence tolerance, -",
                                json_schema_extra=_plausible(1e-14, 1e-3))
    max_iterations: Annotated[int, Field(gt=0)] = Field(
        30, description="iterations per step before the step is halved",
        json_schema_extra=_plausible(1, 1000))
    output_interval: Positive = Field(0.01, description="interval of the stored response, s",
                                      json_schema_extra=_plausible(1e-5, 10.0))
    window: Annotated[list[NonNegative], Field(min_length=2, max_length=2)] = Field(
        default_factory=lambda: [60.0, 100.0],
        description="steady window [t0, t1] of the measures, s",
        json_schema_extra=_plausible(0.0, 1e5))
    lift_off: Literal["bounce", "stop"] = Field(
        "bounce", description="when the bit leaves the rock: 'bounce' (unilateral contact, zero "
                              "force and torque until it returns) or 'stop' the run (thesis)")
    modes: ReducedBasis = Field(default_factory=ReducedBasis)

    @model_validator(mode="after")
    def _consistent(self) -> Simulation:
        t0, t1 = self.window
        if not t0 < t1 <= self.t_end:
            raise ValueError(f"window ({t0}, {t1}) s must satisfy t0 < t1 <= t_end "
                             f"({self.t_end} s)")
        if self.time_step > self.output_interval:
            raise ValueError(f"time_step ({self.time_step} s) must not exceed output_interval "
                             f"({self.output_interval} s)")
        return self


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


class Operation(_Model):
    top_speed_hz: float = Field(
        0.83, ge=0.0,
        description="rotational speed imposed at the top Omega_x, Hz (0.83 Hz = 50 RPM)",
        json_schema_extra=_plausible(0.0, 5.0, "0 to 300 RPM"))
    static_bit_force: NonNegative = Field(
        100e3, description="static reaction force of the rock on the bit f_c, N (3-45)",
        json_schema_extra=_plausible(0.0, 1e6, "0 to 1000 kN"))
    initial_axial_speed: float = Field(
        4.2e-3, description="initial axial speed of every point, m/s (3.7.2)",
        json_schema_extra=_plausible(-0.05, 0.05, "within 180 m/h"))


# --- top drive (issue 15) ------------------------------------------------------------------
TOP_DRIVE_CONTROLLERS = ("imposed", "stiff-pi", "soft-torque", "z-torque")


class TopDrive(_Model):
    """The top drive and its speed controller (docs/top-drive.md).  ``imposed`` is the
    thesis' Dirichlet condition (Section 3.4); the others add the top drive's rotation as a
    degree of freedom, I_td theta_td'' = tau_m - tau_top, turned by a PI speed loop.  A gain
    or filter setting of 0 takes the controller's tuning rule (defaults documented there)."""

    controller: Literal["imposed", "stiff-pi", "soft-torque", "z-torque"] = Field(
        "imposed", description="'imposed': the top speed is imposed (thesis); 'stiff-pi': a "
                               "stiff PI speed loop; 'soft-torque': a PI tuned to the string's "
                               "torsional impedance (SoftTorque/SoftSpeed); 'z-torque': the "
                               "stiff PI with torque feedback (Aarsnes et al. 2018)")
    inertia: Positive = Field(2900.0, description="top-drive inertia I_td (motor, gear, "
                                                  "quill), kg m^2",
                              json_schema_extra=_plausible(100.0, 20e3, "small to large rigs"))
    max_torque: Positive = Field(60e3, description="largest motor torque tau_max, N m",
                                 json_schema_extra=_plausible(1e3, 200e3))
    min_torque: Annotated[float, Field(le=0.0)] = Field(
        0.0, description="lowest motor torque tau_min, N m: 0 for a drive that only drives, "
                         "negative for one that brakes (four-quadrant drive)",
        json_schema_extra=_plausible(-200e3, 0.0))
    proportional_gain: NonNegative = Field(
        0.0, description="K_p, N m s/rad: 0 takes the rule (100 zeta stiff and z-torque, "
                         "zeta soft-torque)", json_schema_extra=_plausible(0.0, 1e8))
    integral_gain: NonNegative = Field(
        0.0, description="K_i, N m/rad: 0 takes the rule (5 I_td s^-2 stiff and z-torque, "
                         "(2 pi f_c)^2 I_td soft-torque)", json_schema_extra=_plausible(0.0, 1e9))
    tuning_frequency_hz: NonNegative = Field(
        0.0, description="SoftTorque tuning frequency f_c, Hz: 0 takes the first torsional "
                         "frequency of the model", json_schema_extra=_plausible(0.0, 10.0))
    soft_proportional_factor: Positive = Field(
        1.0, description="SoftTorque K_p / zeta, -", json_schema_extra=_plausible(0.1, 10.0))
    torque_feedback_gain: NonNegative = Field(
        0.0, description="Z-Torque feedback gain Z (0 takes 1/zeta), rad/(N m s)",
        json_schema_extra=_plausible(0.0, 1.0))
    highpass_time_constant: Positive = Field(
        10.0, description="Z-Torque high-pass time constant t_hp, s",
        json_schema_extra=_plausible(0.1, 1000.0))
    lowpass_time_constant: Positive = Field(
        1e-3, description="Z-Torque low-pass time constant of the torque signal t_lp, s",
        json_schema_extra=_plausible(1e-5, 1.0))
# --- end of top drive ----------------------------------------------------------------------


class FullModelOptions(_Model):
    """Options of the full 3D nonlinear dynamics (Sections 3.5, 3.7.2)."""

    initial_deflection: NonNegative = Field(
        0.01, description="largest radial displacement of the initial lateral deflection, m: "
                          "a lateral mode in the x-y plane scaled to this amplitude "
                          "(3.7.2 does not give the deflection)",
        json_schema_extra=_plausible(0.0, 0.5))
    initial_deflection_mode: Annotated[int, Field(ge=1)] = Field(
        1, description="which lateral pair (1 = the lowest) gives the shape of the initial "
                       "deflection", json_schema_extra=_plausible(1, 100))
    geometric_nonlinearity: bool = Field(
        True, description="include the nonlinear forces f_se and f_ke (3-11, 3-26); false: "
                          "linear structure with the nonlinear bit-rock law and contact")
    fluid: bool = Field(
        True, description="drilling fluid in the dynamics: M_f, C_f, K_f (3-41 to 3-43) and "
                          "the axial fluid force in the prestress (3-44)")
    wall_contact: bool = Field(
        True, description="impact (3-27) and rubbing (3-28) against the borehole wall")
    bit_rock: bool = Field(
        True, description="bit-rock interaction (3-31); false: no law, the bit keeps the "
                          "static reaction f_c of the prestress")
    positions: Annotated[list[NonNegative], Field(min_length=1)] = Field(
        default_factory=lambda: [700.0, 1520.0, 1560.0],
        description="depths where the response is written, m",
        json_schema_extra=_plausible(0.0, 15e3))


def _full_simulation() -> Simulation:
    # Section 3.7.2 runs 250 s; the steady window [150, 250] s is the one of Section 4.6.
    # 50 Hz output resolves the 0-5 Hz band and keeps a 250 s run small.
    return Simulation(t_end=250.0, window=[150.0, 250.0], output_interval=0.02)


# --- deviated wells: trajectory and friction along the string (torque and drag) -----------
# An empty survey is the thesis' vertical well.  The survey is checked here (one station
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
    vertical well; the dynamics (``simulate``) model that case only."""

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


# --- plausible ranges -----------------------------------------------------------------------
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


def thesis_config() -> Config:
    """The thesis case of Chapter 3 (Appendix F): the full 3D model's reference case of
    Section 3.7.2 (1400 m of drill pipe, 200 m of drill collar, mud, stabilizer, 100 kN on the
    bit, 50 RPM at the top)."""
    return Config()


def axial_torsional_config() -> Config:
    """The simplified axial-torsional case of Sections 4.7-4.8 (Table 4.1).

    Table 4.1 gives one inner diameter for pipe and collar; the 120 elements are uniform
    (13.33 m: 105 in the pipe, 15 in the collar); alpha = 0.1, beta = 8e-5; 7 torsional +
    4 axial modes; window (60, 100) s; operating point 100 RPM, f_c = 100 kN.  The bit-rock
    constants are those of Appendix F.  No fluid in this model (4-44).
    """
    return Config(
        sections=[Section(name="drill pipe", length=1400.0, outer_diameter=0.12,
                          inner_diameter=0.095, elements=105),
                  Section(name="drill collar", length=200.0, outer_diameter=0.15,
                          inner_diameter=0.095, elements=15)],
        stabilizers=[],
        damping=Damping(alpha=0.1, beta=8e-5),
        operation=Operation(top_speed_hz=100.0 / 60.0, static_bit_force=100e3),
        simulation=Simulation(t_end=100.0, window=[60.0, 100.0], output_interval=0.01,
                              modes=ReducedBasis(axial=4, torsional=7, lateral=0)))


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
