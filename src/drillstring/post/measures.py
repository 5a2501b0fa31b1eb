"""Performance and integrity measures of an axial-torsional simulation (Sections 4.7.2-4.7.3).

Combines the response with the model: the internal forces at the critical section, the von
Mises stress there (Appendix I), the fatigue damage (Appendix J, 4-54), the stick-slip factor
(4-57), the mean rate of penetration (4-50) and the fundamental frequency of the bit speed.

A bit that turns steadily (no oscillation in the window: a controller that removed the
stick-slip) is a valid result: its stick-slip factor is ~0 and its fundamental frequency is
None, with the reason in ``fundamental_frequency_reason`` (:func:`fundamental_frequency`).
"""

from __future__ import annotations

import numpy as np

from drillstring.config import ConfigError, Integrity
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import Response
from drillstring.post import integrity, spectra

__all__ = ["CYCLE_CHOICES", "F_MIN_HZ", "STEADY_AMPLITUDE", "critical_element",
           "critical_stress", "fundamental_frequency", "static_failure", "steady_rotation",
           "summarize"]

CYCLE_CHOICES = ("rainflow", "revolutions", "oscillations")

#: lowest frequency searched for the fundamental, Hz (below it: the drift of the window)
F_MIN_HZ = 0.02
#: the bit turns steadily when the amplitude of its speed in the window, (w_max - w_min) / 2,
#: is below this fraction of its mean speed (the field stick-slip factor below 0.01): what
#: oscillates then is a decaying transient of the string, not a self-excited cycle
STEADY_AMPLITUDE = 0.01


def fundamental_frequency(t: np.ndarray, bit_speed: np.ndarray, t0: float, t1: float, *,
                          f_max: float | None = None) -> tuple[float | None, str | None]:
    """(f, None): the fundamental frequency (Hz) of the bit speed (rad/s) over the window
    (t0, t1), s (:func:`drillstring.post.spectra.dominant_frequency`, from ``F_MIN_HZ`` to
    ``f_max``, Hz; default Nyquist);
    ``(None, reason)`` for a steady rotation (amplitude below ``STEADY_AMPLITUDE`` of the mean
    speed).

    Raises
    ------
    ValueError
        when an oscillating bit speed has no clear spectral peak (measures undefined).
    """
    steady = steady_rotation(t, bit_speed, t0, t1)
    if steady is not None:
        return None, steady
    return spectra.dominant_frequency(t, bit_speed, t0, t1, f_min=F_MIN_HZ, f_max=f_max), None


def steady_rotation(t: np.ndarray, bit_speed: np.ndarray, t0: float, t1: float) -> str | None:
    """Why the bit speed (rad/s) over the window (t0, t1), s, is a steady rotation (its
    amplitude below ``STEADY_AMPLITUDE`` of its mean: no fundamental frequency), or None."""
    _, w = spectra.time_window(t, bit_speed, t0, t1, interpolate_ends=False)
    mean, amplitude = float(w.mean()), float(w.max() - w.min()) / 2.0
    if mean > 0.0 and amplitude <= STEADY_AMPLITUDE * mean:
        return (f"steady rotation: the bit speed varies by +-{amplitude / mean:.2g} of "
                f"its mean {mean:.4g} rad/s in the window (below {STEADY_AMPLITUDE:g}): "
                "no oscillation, no fundamental frequency")
    return None


def static_failure(stress: np.ndarray, ultimate_stress: float, stress_concentration: float
                   ) -> str:
    """Why the fatigue damage of the von Mises stress history ``stress`` (Pa, the window's
    samples) is infinite: a cycle whose mean reaches the ultimate stress (Pa) has no
    equivalent alternating stress in Goodman's relation (J-1), a static failure
    (:func:`drillstring.post.fatigue.goodman_equivalent_stress`).  The stress includes k_f =
    ``stress_concentration`` (I-4), which multiplies its static part too."""
    lo, hi = float(stress.min()), float(stress.max())
    return (f"static failure (Goodman, J-1): the von Mises stress at the critical section, "
            f"{lo / 1e6:.4g} to {hi / 1e6:.4g} MPa in the window (k_f = "
            f"{stress_concentration:g} included, Appendix I), has cycles with a mean at or "
            f"above integrity.ultimate_stress = {ultimate_stress / 1e6:.4g} MPa: the damage "
            "is infinite")


def critical_element(model: AxialTorsionalString, x: float, side: str) -> int:
    """Element holding the critical section at depth x (m).  At a node, 'pipe' takes the element
    above it and 'collar' the element below (Section 4.8 names the drill-pipe side).

    Raises
    ------
    ConfigError
        when x lies below the bit (``integrity.critical_point_x``).
    """
    nodes = model.mesh.x
    if x > nodes[-1] * (1 + 1e-12):
        raise ConfigError(f"config: integrity.critical_point_x: {x:g} m lies outside the string "
                          f"(length {nodes[-1]:g} m)", parameter="integrity.critical_point_x")
    k = int(np.argmin(np.abs(nodes - x)))
    if abs(nodes[k] - x) < 1e-9 * nodes[-1]:
        e = k - 1 if side == "pipe" else k
        return int(np.clip(e, 0, model.mesh.n_elements - 1))
    return model.mesh.locate(x)[0]


def critical_stress(model: AxialTorsionalString, response: Response, limits: Integrity
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Von Mises stress (Pa) at y = z = r_o cos(pi/4) of the critical section, the axial force
    (N) and torque (N m) there, and the element used."""
    e = critical_element(model, limits.critical_point_x, limits.critical_side)
    dofs = [model.dof(e, "u"), model.dof(e, "theta_x"), model.dof(e + 1, "u"),
            model.dof(e + 1, "theta_x")]
    # only the element's four nodal histories: u1, theta1, u2, theta2
    u = response.dataset.variables["q"].values @ model.response_basis[dofs].T
    axial, torque = model.element_forces(u[:, 2] - u[:, 0], u[:, 3] - u[:, 1], e)
    do, di = model.mesh.outer_diameter[e], model.mesh.inner_diameter[e]
    y = z = do / 2 * np.cos(np.pi / 4)
    sigma = integrity.von_mises_stress(axial, torque, y, z, do, di,
                                       stress_concentration=limits.stress_concentration)
    return sigma, axial, torque, e


def summarize(model: AxialTorsionalString, response: Response, limits: Integrity,
              window: tuple[float, float]) -> dict:
    """All the measures of one run over the steady window (t0, t1), s.

    The damage is given for every cycle-counting choice (``fatigue_damage_by_cycles``) and for
    the configured one (``fatigue_damage``); the stick-slip factor likewise for both
    definitions.  An infinite damage (a static failure: :func:`static_failure`) comes with its
    reason in ``fatigue_damage_reason`` (None otherwise): JSON writes the damage as null.
    The stress, the axial force and the torque are those of the critical section at
    ``critical_point_x_m`` (:func:`critical_stress`).
    """
    # the arrays read from the Variables: a DataArray each would cost ~25 us (a realisation)
    v = response.dataset.variables
    t = v["time"].values
    t0, t1 = window
    if response.status != "ok" or t[-1] < t1:
        raise ValueError(f"the run ended at t = {t[-1]:.3f} s ({response.status}), before the "
                         f"end of the window ({t0}, {t1}) s")
    rop = integrity.mean_rate_of_penetration(t, v["rop"].values, t0, t1)
    omega = v["bit_speed"].values
    ss = {d: integrity.stick_slip_factor(t, omega, t0, t1, definition=d)
          for d in ("thesis", "field")}
    sigma, _, _, e = critical_stress(model, response, limits)
    red = model.reduced_model
    node_speed = red.top_speed + v["q_dot"].values @ model.response_basis[model.dof(e + 1,
                                                                         "theta_x")]
    damage = {}
    for c in CYCLE_CHOICES:
        d_window = integrity.fatigue_damage(
            t, sigma, t0, t1, cycles=c, rotation_speed=node_speed,
            ultimate_stress=limits.ultimate_stress, wohler_c=limits.wohler_c,
            wohler_b=limits.wohler_b)
        damage[c] = integrity.damage_for_penetration(d_window, limits.penetration_for_damage,
                                                     rop, t1 - t0)
    w = (t >= t0) & (t <= t1)
    failure = (static_failure(sigma[w], limits.ultimate_stress, limits.stress_concentration)
               if np.isinf(damage[limits.cycles]) else None)
    fundamental, why = fundamental_frequency(t, omega, t0, t1)
    return {
        "mean_rop_m_s": rop,
        "stick_slip_factor": ss[limits.stick_slip_definition],
        "stick_slip_definition": limits.stick_slip_definition,
        "stick_slip_by_definition": ss,
        "max_von_mises_pa": float(sigma[w].max()),
        "fatigue_damage": damage[limits.cycles],
        "fatigue_damage_reason": failure,
        "fatigue_cycles": limits.cycles,
        "fatigue_damage_by_cycles": damage,
        "critical_element": e,
        "critical_point_x_m": limits.critical_point_x,
        "fundamental_frequency_hz": fundamental,
        "fundamental_frequency_reason": why,
        "mean_weight_on_bit_n": float(v["weight_on_bit"].values[w].mean()),
        "mean_bit_speed_rad_s": float(omega[w].mean()),
        "bit_lift_off": response.lift_off_time is not None,
        "lift_off_time_s": response.lift_off_time,
        "lift_off_count": response.lift_off_count,
        "n_steps": response.n_steps,
        "wall_time_s": response.wall_time_s,
    }
