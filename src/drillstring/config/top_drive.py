"""The top drive and its speed controller (``top_drive``; issue 15, docs/top-drive.md)."""

from __future__ import annotations

from typing import Annotated, Literal, get_args

from pydantic import Field

from drillstring.config.base import NonNegative, Positive, _Model, _plausible

__all__ = ["TOP_DRIVE_CONTROLLERS", "TopDrive"]


Controller = Literal["imposed", "stiff-pi", "soft-torque", "z-torque"]
TOP_DRIVE_CONTROLLERS = get_args(Controller)


class TopDrive(_Model):
    """The top drive and its speed controller (docs/top-drive.md).  ``imposed`` is the
    thesis' Dirichlet condition (Section 3.4); the others add the top drive's rotation as a
    degree of freedom, I_td theta_td'' = tau_m - tau_top, turned by a PI speed loop.  A gain
    or filter setting of 0 takes the controller's tuning rule (defaults documented there)."""

    controller: Controller = Field(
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
