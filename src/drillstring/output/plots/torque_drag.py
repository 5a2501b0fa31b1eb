"""Figures of the soft-string torque and drag (``drillstring torque-drag``): tension and
torque against depth, the broomstick plot of a run into the hole, the well path."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import _save, plt

__all__ = ["plot_torque_drag"]

_CASES = (("pickup", "pick-up"), ("slackoff", "slack-off"), ("rotating", "rotating off bottom"),
          ("drilling", "drilling"))


def plot_torque_drag(result: dict, out_dir: str | Path) -> list[Path]:
    """``torque_drag_tension.png``, ``torque_drag_torque.png``, ``torque_drag_broomstick.png``
    and ``torque_drag_well.png`` of a :class:`~drillstring.api.torque_drag.TorqueDragResult`
    (its ``to_dict()``) in ``out_dir``."""
    out = Path(out_dir)
    p = {k: np.asarray(v, dtype=float) for k, v in result["profile"].items()}
    md = p["md_m"]
    paths = []

    fig, (ax, axn) = plt.subplots(1, 2, figsize=(9, 5.5), sharey=True)
    for key, label in _CASES:
        ax.plot(p[f"tension_{key}_n"] / 1e3, md, label=label)
        axn.plot(p[f"normal_force_{key}_n_per_m"], md, label=label)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xlabel("effective tension (kN, + tension)")
    ax.set_ylabel("measured depth (m)")
    ax.set_title("tension along the string", fontsize=9)
    axn.set_xlabel("normal force per length (N/m)")
    axn.set_title("wall contact force", fontsize=9)
    for a in (ax, axn):
        a.grid(alpha=0.3)
    ax.invert_yaxis()
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "torque_drag_tension.png"))

    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    ax.plot(p["torque_rotating_n_m"] / 1e3, md, label="rotating off bottom")
    ax.plot(p["torque_drilling_n_m"] / 1e3, md, label=f"drilling (TOB "
            f"{result['tob_n_m'] / 1e3:.3g} kN m)")
    ax.set_xlabel("torque (kN m)")
    ax.set_ylabel("measured depth (m)")
    ax.set_title("torque along the string", fontsize=9)
    ax.grid(alpha=0.3)
    ax.invert_yaxis()
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "torque_drag_torque.png"))

    b = result["broomstick"]
    depth = np.asarray(b["bit_depth_m"], dtype=float)
    fig, ax = plt.subplots(figsize=(6.5, 6))
    for j, mu in enumerate(b["friction_coefficients"]):
        c = f"C{j}"
        ax.plot(np.asarray(b["pickup_hookload_n"][j]) / 1e3, depth, "-", color=c,
                label=f"µ = {mu:g}")
        ax.plot(np.asarray(b["slackoff_hookload_n"][j]) / 1e3, depth, "--", color=c)
    ax.plot(np.asarray(b["rotating_hookload_n"]) / 1e3, depth, "k:", label="rotating")
    ax.set_xlabel("hook load (kN; solid pick-up, dashed slack-off)")
    ax.set_ylabel("bit measured depth (m)")
    ax.set_title("broomstick plot: running into the hole", fontsize=9)
    ax.grid(alpha=0.3)
    ax.invert_yaxis()
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "torque_drag_broomstick.png"))

    fig, (ax, axp) = plt.subplots(1, 2, figsize=(9, 4.5))
    horizontal = np.hypot(p["north_m"], p["east_m"])
    ax.plot(horizontal, p["tvd_m"])
    ax.set_xlabel("horizontal displacement (m)")
    ax.set_ylabel("true vertical depth (m)")
    ax.invert_yaxis()
    ax.set_title("vertical section", fontsize=9)
    axp.plot(p["east_m"], p["north_m"])
    axp.set_xlabel("east (m)")
    axp.set_ylabel("north (m)")
    axp.set_aspect("equal", adjustable="datalim")
    axp.set_title("plan view", fontsize=9)
    for a in (ax, axp):
        a.grid(alpha=0.3)
    paths.append(_save(fig, out / "torque_drag_well.png"))
    return paths
