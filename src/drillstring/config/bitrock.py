"""The bit-rock law (``bitrock``): the thesis' law (3-30) with the constants of Appendix F,
and the sections of the other laws of ``drillstring.interactions.bit``."""

from __future__ import annotations

from typing import Annotated, Literal, get_args

from pydantic import Field

from drillstring.config.base import NonNegative, Positive, _Model, _plausible

__all__ = ["BIT_LAWS", "BitRock", "Detournay", "Friction333", "Rgd", "Stribeck"]


#: the bit-rock laws (drillstring.interactions.bit; docs/bit-rock-laws.md)
BitLaw = Literal["thesis", "friction-3-33", "detournay", "stribeck", "rgd"]
BIT_LAWS = get_args(BitLaw)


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

    law: BitLaw = Field(
        "thesis", description="'thesis' (3-31), 'friction-3-33' ((3-33) with the axial law "
                              "(3-31)), 'detournay' (cutting and contact), 'stribeck' "
                              "(friction with Stribeck decay), 'rgd' (regenerative cutting); "
                              "docs/bit-rock-laws.md")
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
