"""Torque and drag of a deviated well: ``torque_drag()`` -> ``TorqueDragResult`` (the soft-string
model of Johancsik, Friesen & Dawson 1984; :mod:`drillstring.fem.torque_drag`).

>>> import drillstring as dst
>>> r = dst.torque_drag(wob=100e3, tob=5e3)      # the thesis' vertical well
>>> round(abs(r.pickup_hookload_n - r.buoyed_weight_n), 6), round(r.drilling_surface_torque_n_m)
(0.0, 5000)
>>> round(r.pickup_hookload_n - r.drilling_hookload_n)                     # the WOB, N
100000
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np

from drillstring.api.records import Record, call_text, write_folder
from drillstring.api.result import Provenance
from drillstring.config import (
    Config,
    ConfigError,
    Finding,
    ImplausibleWarning,
    check_plausible,
    enforce,
)
from drillstring.fem.torque_drag import (
    FrictionProfile,
    StringSections,
    load_cases,
    run_in_hole,
    soft_string,
)
from drillstring.fem.trajectory import WellPath

__all__ = ["BROOMSTICK_FRICTION", "Broomstick", "TorqueDragProfile", "TorqueDragResult",
           "torque_drag"]

#: the friction coefficients of the broomstick plot unless given
BROOMSTICK_FRICTION = (0.0, 0.1, 0.2, 0.3, 0.4)


class TorqueDragProfile(Record):
    """The soft-string solution along the string, at the integration nodes from the top
    (md 0) to the bit: position, angles, friction, and per load case (pick-up, slack-off,
    rotating off bottom, drilling) the effective tension (N, positive in tension), the
    torque (N m) and the normal force per length (N/m; at a survey station, section end or
    friction-interval end, the value just below it)."""

    md_m: np.ndarray
    tvd_m: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    inclination_deg: np.ndarray
    azimuth_deg: np.ndarray
    friction_coefficient: np.ndarray
    tension_pickup_n: np.ndarray
    tension_slackoff_n: np.ndarray
    tension_rotating_n: np.ndarray
    tension_drilling_n: np.ndarray
    torque_rotating_n_m: np.ndarray
    torque_drilling_n_m: np.ndarray
    normal_force_pickup_n_per_m: np.ndarray
    normal_force_slackoff_n_per_m: np.ndarray
    normal_force_rotating_n_per_m: np.ndarray
    normal_force_drilling_n_per_m: np.ndarray
    _shown = ("md_m",)


TorqueDragProfile._arrays = frozenset(TorqueDragProfile.__annotations__)


class Broomstick(Record):
    """Hook loads of a run into the hole (the broomstick plot): with the bit at each of
    ``bit_depth_m`` (the bottom of the string in the hole), for each uniform friction
    coefficient of ``friction_coefficients``: ``pickup_hookload_n`` and
    ``slackoff_hookload_n`` (n_friction x n_depths, N), ``rotating_hookload_n`` (n_depths;
    the same for every coefficient) and ``rotating_surface_torque_n_m`` (n_friction x
    n_depths, off bottom)."""

    friction_coefficients: np.ndarray
    bit_depth_m: np.ndarray
    pickup_hookload_n: np.ndarray
    slackoff_hookload_n: np.ndarray
    rotating_hookload_n: np.ndarray
    rotating_surface_torque_n_m: np.ndarray
    _arrays = frozenset({"friction_coefficients", "bit_depth_m", "pickup_hookload_n",
                         "slackoff_hookload_n", "rotating_hookload_n",
                         "rotating_surface_torque_n_m"})
    _shown = ("friction_coefficients",)


class TorqueDragResult(Record):
    """Torque and drag of the string in its well (:func:`torque_drag`).

    Attributes
    ----------
    pickup_hookload_n, slackoff_hookload_n : hook load (the effective tension at the top,
        no block weight) pulling out and running in without rotation, N.
    rotating_hookload_n, rotating_surface_torque_n_m : rotating off bottom, N and N m.
    drilling_hookload_n, drilling_surface_torque_n_m : rotating on bottom with ``wob_n``
        and ``tob_n_m`` at the bit.
    wob_n, tob_n_m, tob_source : the bit loads and where the torque came from ('given' or
        'thesis bit-rock law (3-30, 3-31) at the WOB and the top speed').
    buoyed_weight_n : of the whole string, N; ``length_m`` its length (the bit's md).
    vertical : whether the well is vertical (the thesis case).
    bit_tvd_m, max_inclination_deg, max_dogleg_severity_deg_per_30m : of the well.
    friction_coefficient : the sliding coefficient outside the friction intervals, -.
    step_m : the largest integration step, m.
    profile : :class:`TorqueDragProfile` along the string.
    broomstick : :class:`Broomstick`, the run into the hole.
    config : the configuration.

    ``to_json()`` is ``torque_drag.json`` (``drillstring torque-drag --json``), ``plot(dir)``
    writes the figures and ``save(dir)`` the run folder.
    """

    pickup_hookload_n: float
    slackoff_hookload_n: float
    rotating_hookload_n: float
    rotating_surface_torque_n_m: float
    drilling_hookload_n: float
    drilling_surface_torque_n_m: float
    wob_n: float
    tob_n_m: float
    tob_source: str
    buoyed_weight_n: float
    length_m: float
    vertical: bool
    bit_tvd_m: float
    max_inclination_deg: float
    max_dogleg_severity_deg_per_30m: float
    friction_coefficient: float
    step_m: float
    profile: TorqueDragProfile
    broomstick: Broomstick
    config: Config
    _records: ClassVar = {"profile": TorqueDragProfile, "broomstick": Broomstick}
    _extra = frozenset({"config"})
    _shown = ("pickup_hookload_n", "slackoff_hookload_n", "rotating_surface_torque_n_m",
              "drilling_surface_torque_n_m")

    def text(self) -> str:
        """The summary that ``drillstring torque-drag`` prints."""
        rows = [("pick-up", self.pickup_hookload_n, 0.0),
                ("slack-off", self.slackoff_hookload_n, 0.0),
                ("rotating off bottom", self.rotating_hookload_n,
                 self.rotating_surface_torque_n_m),
                (f"drilling (WOB {self.wob_n / 1e3:g} kN, TOB {self.tob_n_m / 1e3:.3g} kN m)",
                 self.drilling_hookload_n, self.drilling_surface_torque_n_m)]
        well = ("vertical well" if self.vertical else
                f"max inclination {self.max_inclination_deg:.1f} deg, max dogleg "
                f"{self.max_dogleg_severity_deg_per_30m:.2f} deg/30 m")
        lines = [f"soft-string torque and drag: string {self.length_m:g} m (bit TVD "
                 f"{self.bit_tvd_m:.1f} m), {well}, mu = {self.friction_coefficient:g}",
                 f"buoyed weight {self.buoyed_weight_n / 1e3:.2f} kN",
                 f"{'load case':<44}{'hook load (kN)':>16}{'surface torque (kN m)':>24}"]
        lines += [f"{name:<44}{hook / 1e3:>16.2f}{torque / 1e3:>24.3f}"
                  for name, hook, torque in rows]
        return "\n".join(lines)

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Tension and torque against depth, the broomstick plot and the well path (PNG)."""
        from drillstring.output.plots.torque_drag import plot_torque_drag

        return plot_torque_drag(self.to_dict(), out_dir)

    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring torque-drag --out DIR``: ``torque_drag.json``,
        the figures, ``run.json`` and ``config.toml`` (and ``report.html`` with ``report``)."""
        return write_folder(self, out_dir, "torque_drag.json", plot=plot, report=report,
                            provenance=provenance, model="soft-string", defaults="thesis",
                            extra={"wob_n": self.wob_n, "tob_n_m": self.tob_n_m})


def _non_negative(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value >= 0.0):
        raise ConfigError(f"{name} = {value!r} must be a finite number >= 0", parameter=name)


#: the largest plausible dogleg severity, deg/30 m: beyond it (short-radius wells) the pipe's
#: bending stiffness, which the soft string leaves out, carries much of the contact force
MAX_DOGLEG_SEVERITY = 30.0


def _dogleg_findings(path: WellPath, length: float) -> list[Finding]:
    """The first interval of the survey above the bit with an implausible dogleg severity."""
    severity = path.dogleg_severity()
    for i, dls in enumerate(severity):
        if path.md[i] < length and dls > MAX_DOGLEG_SEVERITY:
            return [Finding("trajectory.survey",
                            f"config: trajectory.survey: dogleg severity {dls:.3g} deg/30 m "
                            f"between stations {i} and {i + 1} is outside the plausible range "
                            f"0 to {MAX_DOGLEG_SEVERITY:g} deg/30 m (a short-radius bend: the "
                            f"soft string leaves out the bending stiffness)")]
    return []


def _thesis_bit_torque(cfg: Config, wob: float) -> float:
    """The torque on bit of the thesis law (3-30, 3-31) in steady drilling at ``wob`` and
    the top speed (the bit turning with the top): a5 + a4 DOC, 0 without penetration."""
    from drillstring.interactions.bit.thesis import bit_torque, rate_of_penetration

    omega = 2.0 * math.pi * cfg.operation.top_speed_hz
    if omega == 0.0:
        return 0.0
    rop = float(rate_of_penetration(-wob, omega, cfg.bitrock))
    return max(0.0, -float(bit_torque(max(rop, 0.0), omega, cfg.bitrock)))


def torque_drag(config: Config | None = None, *, wob: float | None = None,
                tob: float | None = None, friction: Sequence[float] | None = None,
                step: float = 5.0, depths: int = 40,
                allow_implausible: bool = False) -> TorqueDragResult:
    """Soft-string torque and drag of the string in its well (``config.trajectory``).

    Parameters
    ----------
    config : Config, optional
        The string, fluid and well; default ``thesis_config()`` (vertical).
    wob : float, optional
        Weight on bit of the drilling case, N (default ``operation.static_bit_force``).
    tob : float, optional
        Torque on bit of the drilling case, N m (default: the thesis bit-rock law in steady
        drilling at ``wob`` and ``operation.top_speed_hz``).
    friction : sequence of float, optional
        The uniform friction coefficients of the broomstick plot (default 0 to 0.4); the
        load cases use the configuration's coefficients.
    step : float
        Largest integration step along the string, m.
    depths : int
        Bit depths of the broomstick plot (evenly spaced down to the string's length).
    allow_implausible : bool
        Run a configuration outside the plausible ranges anyway (a warning instead).

    Raises
    ------
    ConfigError
        a negative ``wob``, ``tob`` or friction coefficient, an empty ``friction``, a step
        or ``depths`` that is not positive (the message names the argument).
    """
    import warnings

    from drillstring.config import thesis_config

    started = time.time()
    cfg = config if config is not None else thesis_config()
    _non_negative("wob", wob)
    _non_negative("tob", tob)
    mus = list(BROOMSTICK_FRICTION if friction is None else friction)
    if not mus:
        raise ConfigError("friction = [] holds no coefficient", parameter="friction")
    bad = [m for m in mus if not (isinstance(m, int | float) and math.isfinite(m) and m >= 0)]
    if bad:
        raise ConfigError(f"friction = {mus} holds {bad}: coefficients must be >= 0",
                          parameter="friction")
    if not (math.isfinite(step) and step > 0):
        raise ConfigError(f"step = {step!r} must be a positive length, m", parameter="step")
    if not (isinstance(depths, int) and depths >= 1):
        raise ConfigError(f"depths = {depths!r} must be a positive integer",
                          parameter="depths")
    trajectory = WellPath.of_config(cfg)
    notes = check_plausible(cfg, allow_implausible=allow_implausible)
    notes += enforce(_dogleg_findings(trajectory, cfg.length),
                     allow_implausible=allow_implausible)
    for message in notes:
        warnings.warn(message, ImplausibleWarning, stacklevel=2)

    wob_n = cfg.operation.static_bit_force if wob is None else float(wob)
    tob_n_m = _thesis_bit_torque(cfg, wob_n) if tob is None else float(tob)
    sections = StringSections.of_config(cfg)
    friction_profile = FrictionProfile.of_config(cfg)
    cases = load_cases(wob_n, tob_n_m)
    sol = soft_string(trajectory, sections, friction_profile, cases, step=step)
    bit_depths = np.linspace(cfg.length / depths, cfg.length, depths)
    hook, torque = run_in_hole(trajectory, sections, bit_depths, np.asarray(mus, dtype=float),
                               cases[:3], step=step)
    inc, azi = trajectory.angles(sol.md)
    pos = trajectory.position(sol.md)
    k = {c.name: i for i, c in enumerate(cases)}
    profile = TorqueDragProfile.from_dict({
        "md_m": sol.md, "tvd_m": pos[:, 2], "north_m": pos[:, 0], "east_m": pos[:, 1],
        "inclination_deg": np.degrees(inc), "azimuth_deg": np.degrees(azi),
        "friction_coefficient": friction_profile.at(sol.md),
        **{f"tension_{c}_n": sol.tension[k[c]] for c in k},
        "torque_rotating_n_m": sol.torque[k["rotating"]],
        "torque_drilling_n_m": sol.torque[k["drilling"]],
        **{f"normal_force_{c}_n_per_m": sol.normal_force[k[c]] for c in k}})
    broom = Broomstick.from_dict({
        "friction_coefficients": np.asarray(mus, dtype=float), "bit_depth_m": bit_depths,
        "pickup_hookload_n": hook[:, :, 0].T, "slackoff_hookload_n": hook[:, :, 1].T,
        "rotating_hookload_n": hook[:, 0, 2],
        "rotating_surface_torque_n_m": torque[:, :, 2].T})
    in_string = trajectory.md <= cfg.length
    severity = trajectory.dogleg_severity()[in_string[1:] | in_string[:-1]]
    result = TorqueDragResult.from_dict({
        "pickup_hookload_n": sol.tension[k["pickup"], 0],
        "slackoff_hookload_n": sol.tension[k["slackoff"], 0],
        "rotating_hookload_n": sol.tension[k["rotating"], 0],
        "rotating_surface_torque_n_m": sol.torque[k["rotating"], 0],
        "drilling_hookload_n": sol.tension[k["drilling"], 0],
        "drilling_surface_torque_n_m": sol.torque[k["drilling"], 0],
        "wob_n": wob_n, "tob_n_m": tob_n_m,
        "tob_source": "given" if tob is not None else
        "thesis bit-rock law (3-30, 3-31) at the WOB and the top speed",
        "buoyed_weight_n": sections.buoyed_weight, "length_m": cfg.length,
        "vertical": cfg.trajectory.is_vertical, "bit_tvd_m": float(pos[-1, 2]),
        "max_inclination_deg": float(np.degrees(inc.max())),
        "max_dogleg_severity_deg_per_30m": float(severity.max()) if severity.size else 0.0,
        "friction_coefficient": cfg.trajectory.friction_coefficient, "step_m": float(step),
    }, profile=profile, broomstick=broom, config=cfg)
    for name in ("pickup_hookload_n", "slackoff_hookload_n", "rotating_hookload_n",
                 "rotating_surface_torque_n_m", "drilling_hookload_n",
                 "drilling_surface_torque_n_m"):
        setattr(result, name, float(getattr(result, name)))
    call = call_text(torque_drag, config is not None,
                     {"wob": wob, "tob": tob, "friction": None if friction is None else mus,
                      "step": step, "depths": depths, "allow_implausible": allow_implausible})
    result._provenance = Provenance.of_call("torque-drag", call, started, notes)
    return result
