"""How a run is made: the operating point, damping, the reduced basis, the time integration
and its window, the options of the full model."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from drillstring.config.base import NonNegative, Positive, _Model, _plausible

__all__ = ["Damping", "FullModelOptions", "Operation", "ReducedBasis", "Simulation"]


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
    off_bottom: bool = Field(
        False, description="rotation off bottom (axial-torsional model): no bit-rock law, "
                           "the bit hangs free (static_bit_force and initial_axial_speed "
                           "taken as 0); for the friction along a deviated well")
    initial_rotation: Literal["turning", "steady", "rest"] = Field(
        "turning", description="initial state of a run with friction along the string "
                               "(deviated or off bottom): 'turning' every point at the top "
                               "speed, untwisted (the thesis' start, 3.7.2); 'steady' turning "
                               "and wound up by the sliding friction; 'rest' the string at "
                               "rest, the top turning at the top speed (a start of rotation)")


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
