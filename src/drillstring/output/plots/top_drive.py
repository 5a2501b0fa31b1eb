"""Figures of the top of the string (issue 15): top and bit speed, surface and motor torque,
the stick-slip map of the controllers and their reflection coefficients."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import _save, plt

__all__ = ["plot_reflection", "plot_stick_slip_map", "plot_top_of_string"]

RPM = 60 / (2 * np.pi)


def _window(ax, window):
    if window is not None:
        ax.axvspan(*window, color="0.92", zorder=-1, label="steady window")
    ax.grid(alpha=0.3)
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=8, loc="upper right")


def plot_top_of_string(ds, window, out_dir: str | Path) -> list[Path]:
    """``top_and_bit_speed.png`` (the top drive's and the bit's speed, RPM) and
    ``surface_torque.png`` (torque at the top of the string and motor torque, kN m) of a run
    with a top drive."""
    out_dir = Path(out_dir)
    t = ds["time"].values
    controller = ds.attrs.get("top_drive_controller", "top drive")
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, ds["bit_speed"].values * RPM, lw=0.7, label="bit")
    ax.plot(t, ds["top_drive_speed"].values * RPM, lw=0.9, label="top drive")
    ax.axhline(ds.attrs["top_speed_rad_s"] * RPM, color="C3", ls="--", lw=1, label="set point")
    ax.set_ylabel("speed (RPM)")
    ax.set_title(f"top and bit speed ({controller})", fontsize=10)
    _window(ax, window)
    paths = [_save(fig, out_dir / "top_and_bit_speed.png")]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, ds["surface_torque"].values / 1e3, lw=0.8, label="top of the string")
    ax.plot(t, ds["motor_torque"].values / 1e3, lw=0.6, alpha=0.8, label="motor")
    ax.set_ylabel("torque (kN m)")
    ax.set_title(f"surface torque ({controller})", fontsize=10)
    _window(ax, window)
    paths.append(_save(fig, out_dir / "surface_torque.png"))
    return paths


def plot_stick_slip_map(rpm: np.ndarray, stick_slip: dict[str, np.ndarray],
                        out_path: str | Path, limit: float | None = None) -> Path:
    """The stick-slip factor against the top speed, one line per controller."""
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for name, ss in stick_slip.items():
        ax.plot(rpm, ss, "o-", ms=4, label=name)
    if limit is not None:
        ax.axhline(limit, color="k", ls="--", lw=1, label="limit")
    ax.set_xlabel("top speed (RPM)")
    ax.set_ylabel("stick-slip factor")
    ax.set_title("stick-slip map of the top-drive controllers", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, Path(out_path))


def plot_reflection(frequency_hz: np.ndarray, reflection: dict[str, np.ndarray],
                    out_path: str | Path, marks: dict[str, float] | None = None) -> Path:
    """|R(f)| of the top per controller, with vertical marks (e.g. f_c)."""
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for name, r in reflection.items():
        ax.plot(frequency_hz, r, label=name)
    for label, f in (marks or {}).items():
        ax.axvline(f, color="0.5", ls=":", lw=1)
        ax.text(f, 0.02, f" {label}", fontsize=7, color="0.3")
    ax.set_xscale("log")
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("reflection coefficient |R|")
    ax.set_title("reflection of torsional waves at the top", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _save(fig, Path(out_path))
