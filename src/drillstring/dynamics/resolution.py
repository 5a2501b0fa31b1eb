"""Resolution checks of a simulation before it runs: can the time step follow the model?

The implicit Newmark scheme of Appendix D (average acceleration) is unconditionally stable,
so a time step too long for the model does not blow up: it silently gives a wrong answer.
Two criteria, each with a warning threshold (an accuracy loss worth knowing) and a refusal
threshold (the answer is meaningless; ``allow_implausible`` runs it anyway):

* **the highest retained mode**, frequency f_max of the reduced basis (3-48): N = 1 / (f_max
  dt) steps per period.  The average-acceleration rule lengthens a period T by
  ``T_num / T = (omega dt / 2) / arctan(omega dt / 2)``, omega = 2 pi f_max: 3.2 % at N = 10
  (warning below), 57 % at N = 2, where the mode is no longer represented at all (Nyquist:
  refused below).
* **the rotation per step** Omega dt of the imposed top speed: the bit-rock law (3-31) and
  the wall friction (3-28) follow the rotation, and during a slip phase the bit turns about
  2-3 times faster than the top.  Above 0.1 rad per step (fewer than 63 steps per
  revolution) a warning; above 1 rad (fewer than 6.3 steps per revolution, so under 3 in a
  slip phase: below the Nyquist limit) refused.

Two size checks keep a run from hanging or exhausting the memory: more than 1e8 steps warns
and more than 1e9 is refused; a stored response (``t_end / output_interval`` samples of
every output) above 1 GiB warns and above 16 GiB is refused.

For the thesis cases with their default time step 1e-3 s: the axial-torsional model (Table
4.1) keeps 12 modes up to 6.74 Hz, 148 steps per period, and turns 0.0105 rad per step at
100 RPM; the full model (Appendix F) keeps 166 modes up to 4.68 Hz, 214 steps per period,
and turns 0.0052 rad per step at 50 RPM.
"""

from __future__ import annotations

import math

import numpy as np

from drillstring.config import ConfigError, Finding, Simulation

__all__ = ["MAX_STEPS", "MAX_STORED_BYTES", "ROTATION_PER_STEP", "STEPS_PER_PERIOD",
           "WARN_ROTATION_PER_STEP", "WARN_STEPS", "WARN_STEPS_PER_PERIOD", "WARN_STORED_BYTES",
           "period_error", "resolution_findings"]

STEPS_PER_PERIOD = 2.0          # refused below: the highest mode is not represented (Nyquist)
WARN_STEPS_PER_PERIOD = 10.0    # warned below: its period is more than 3.2 % too long
ROTATION_PER_STEP = 1.0         # rad; refused above
WARN_ROTATION_PER_STEP = 0.1    # rad; warned above
MAX_STEPS = 1e9                 # refused above (hours to days of computing)
WARN_STEPS = 1e8
MAX_STORED_BYTES = 16 * 2**30   # the stored response, refused above
WARN_STORED_BYTES = 2**30


def period_error(steps_per_period: float) -> float:
    """Relative lengthening of a period resolved by N steps with the average-acceleration
    Newmark rule, ``(omega dt / 2) / arctan(omega dt / 2) - 1``, omega dt = 2 pi / N."""
    h = math.pi / steps_per_period
    return h / math.atan(h) - 1.0


def resolution_findings(sim: Simulation, top_speed: float, frequency_hz: np.ndarray,
                        types: list[str] | None = None, t_end: float | None = None,
                        values_per_sample: int = 0) -> list[Finding]:
    """The resolution and size findings of a run with the time integration ``sim``.

    Parameters
    ----------
    sim : Simulation
        The time step, output interval and simulated time (``t_end`` overrides the latter).
    top_speed : float
        The imposed top speed Omega, rad/s.
    frequency_hz : ndarray
        Frequencies of the retained modes (the reduced basis), Hz.
    types : list of str, optional
        Their types (``"axial"``, ``"torsional"``, ``"lateral"``...), named in the message.
    values_per_sample : int
        Floats stored per output sample (for the size of the stored response).

    Raises
    ------
    ConfigError
        when ``t_end`` is shorter than one time step (``simulation.t_end``).
    """
    dt, t_end = sim.time_step, sim.t_end if t_end is None else t_end
    if round(t_end / dt) < 1:
        raise ConfigError(f"config: simulation.t_end: {t_end:g} s is shorter than one time "
                          f"step ({dt:g} s)", parameter="simulation.t_end")
    out = []
    f = np.asarray(frequency_hz, dtype=float)
    if f.size and np.isfinite(f).all() and f.max() > 0:
        k = int(np.argmax(f))
        n = 1.0 / (f[k] * dt)
        kind = f", {types[k]}" if types is not None else ""
        what = (f"config: simulation.time_step: {dt:g} s gives {n:.3g} steps per period of the "
                f"highest retained mode ({f[k]:.4g} Hz{kind}; simulation.modes)")
        if n < STEPS_PER_PERIOD:
            out.append(Finding("simulation.time_step", f"{what}: at least "
                               f"{STEPS_PER_PERIOD:g} are needed to represent it"))
        elif n < WARN_STEPS_PER_PERIOD:
            out.append(Finding("simulation.time_step", f"{what}: its period comes out "
                               f"{100 * period_error(n):.2g} % too long (below 3.2 % from "
                               f"{WARN_STEPS_PER_PERIOD:g} steps per period)", refused=False))
    turn = abs(top_speed) * dt
    what = (f"config: simulation.time_step: the top turns {turn:.3g} rad per step ({dt:g} s at "
            f"{abs(top_speed):.4g} rad/s, operation.top_speed_hz)")
    if turn > ROTATION_PER_STEP:
        out.append(Finding("simulation.time_step", f"{what}: at most {ROTATION_PER_STEP:g} rad "
                           "per step resolves the rotation and the slip phases"))
    elif turn > WARN_ROTATION_PER_STEP:
        out.append(Finding("simulation.time_step", f"{what}: the slip phases are coarsely "
                           f"resolved above {WARN_ROTATION_PER_STEP:g} rad per step",
                           refused=False))
    steps = t_end / dt
    what = f"config: simulation.t_end: {t_end:g} s in steps of {dt:g} s is {steps:.3g} steps"
    if steps > MAX_STEPS:
        out.append(Finding("simulation.t_end", f"{what}: more than {MAX_STEPS:.0e} (days of "
                           "computing)"))
    elif steps > WARN_STEPS:
        out.append(Finding("simulation.t_end", f"{what}: more than {WARN_STEPS:.0e} (hours of "
                           "computing)", refused=False))
    size = (t_end / sim.output_interval + 1) * values_per_sample * 8
    what = (f"config: simulation.output_interval: the stored response of {t_end:g} s sampled "
            f"every {sim.output_interval:g} s takes {size / 2**30:.3g} GiB")
    if size > MAX_STORED_BYTES:
        out.append(Finding("simulation.output_interval",
                           f"{what}: more than {MAX_STORED_BYTES // 2**30} GiB"))
    elif size > WARN_STORED_BYTES:
        out.append(Finding("simulation.output_interval", f"{what}: more than 1 GiB",
                           refused=False))
    return out
