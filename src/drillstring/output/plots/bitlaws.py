"""Figures of the bit-rock laws: Fig. 3.9 and a calibration's torque-speed fit."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import _save, plt


def plot_figure_3_9(path: str | Path, omega_max: float = 30.0) -> Path:
    """Fig. 3.9: the bit torques of (3-31) and (3-33) against the bit speed at
    f_bit = -100 kN, alpha1 = alpha2 = 1, mu_bit = 0.04, written to ``path`` (PNG)."""
    from drillstring.interactions.bit.laws import figure_3_9_torques
    w = np.linspace(0.05, omega_max, 600)   # (3-31) is singular at omega = 0 (1/Z^2)
    t31, t33 = figure_3_9_torques(w)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(w, t31 / 1e3, label="(3-31), u̇_bit from (3-30) at f_bit = −100 kN")
    ax.plot(w, t33 / 1e3, "--", label="(3-33), µ_bit = 0.04, α1 = α2 = 1")
    ax.set_xlabel("ω_bit (rad/s)")
    ax.set_ylabel("t_bit (kN m)")
    ax.set_title("Torque at the bit against ω_bit (Fig. 3.9)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, path)


def plot_calibration(result, out_dir: str | Path) -> list[Path]:
    """Measured against fitted torque on bit as a function of the bit speed
    (``calibration.png``) for a :class:`drillstring.api.calibration.CalibrationResult`; the
    samples excluded from the fit (stick, off bottom) are grey."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    d = result._data
    fig, ax = plt.subplots(figsize=(7, 4.2))
    if d["excluded_omega"].size:
        ax.plot(d["excluded_omega"], d["excluded_torque"] / 1e3, ".", color="0.7", ms=2,
                label=f"excluded ({d['excluded_omega'].size}: stick, off bottom)")
    ax.plot(d["omega"], d["torque"] / 1e3, ".", ms=2, alpha=0.5, label="measured")
    order = np.argsort(d["omega"])
    ax.plot(d["omega"][order], d["predicted"][order] / 1e3, ".", color="C3", ms=2,
            label=f"fitted {result.law} (R² = {result.r_squared:.3f})")
    ax.set_xlabel("bit speed ω_bit (rad/s)")
    ax.set_ylabel("torque on bit (kN m)")
    ax.set_title(f"calibration of the {result.law} law: RMS residual "
                 f"{result.rms_residual_n_m:.4g} N m, {result.n_samples} samples", fontsize=9)
    ax.legend(fontsize=7, markerscale=4)
    ax.grid(alpha=0.3)
    return [_save(fig, out_dir / "calibration.png")]
