"""Figures of ``drillstring analyze``: the record's time series, the bit speed's spectrum, the
torque–speed and WOB–speed scatter (drawn from the analysis alone)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import _save, plt

__all__ = ["plot_record_analysis"]

_LABELS = {"bit_speed": ("bit speed", "rad/s", 1.0), "top_speed": ("top speed", "rad/s", 1.0),
           "torque_on_bit": ("torque on bit", "kN m", 1e-3),
           "weight_on_bit": ("weight on bit", "kN", 1e-3), "rop": ("ROP", "m/h", 3600.0)}
_SCATTER_POINTS = 20_000   # at most this many points in a scatter (evenly thinned)


def _thin(n: int) -> slice:
    return slice(None, None, max(1, n // _SCATTER_POINTS))


def plot_record_analysis(t: np.ndarray, series: dict[str, np.ndarray], frequency_hz: np.ndarray,
                         spectrum: np.ndarray, measures: dict, out_dir: str | Path
                         ) -> list[Path]:
    """``record_series.png`` (each quantity against time, the stick threshold on the bit
    speed), ``bit_speed_spectrum.png`` (|ŵ| of (4-20), the fundamental marked),
    ``torque_speed.png`` and ``wob_speed.png`` (where the record has them).  Returns the
    paths written."""
    out = Path(out_dir)
    names = [q for q in _LABELS if q in series]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 1.9 * len(names) + 0.6), sharex=True,
                             squeeze=False)
    for ax, q in zip(axes[:, 0], names, strict=True):
        label, unit, scale = _LABELS[q]
        ax.plot(t, series[q] * scale, lw=0.7)
        ax.set_ylabel(f"{label}\n[{unit}]")
        ax.grid(alpha=0.3)
        if q == "bit_speed":
            th = measures["stick_threshold_rad_s"]
            ax.axhspan(-th, th, color="tab:red", alpha=0.15,
                       label=f"stick: |w| < {th:g} rad/s ({measures['stick_fraction']:.0%})")
            ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(f"{Path(measures['source']).name}, window "
                         f"[{measures['window_s'][0]:g}, {measures['window_s'][1]:g}] s")
    written = [_save(fig, out / "record_series.png")]

    fig, ax = plt.subplots(figsize=(7, 3.6))
    f0 = measures.get("fundamental_frequency_hz")
    hi = min(float(frequency_hz[-1]), 5.0 * f0 if f0 else 5.0)
    band = frequency_hz <= hi
    ax.plot(frequency_hz[band], spectrum[band], lw=0.9)
    if f0:
        ax.axvline(f0, color="tab:red", ls="--", lw=0.8, label=f"fundamental {f0:.4g} Hz")
        ax.legend()
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|FT of bit speed| [rad]")
    ax.grid(alpha=0.3)
    written.append(_save(fig, out / "bit_speed_spectrum.png"))

    omega = series["bit_speed"]
    for q, name in (("torque_on_bit", "torque_speed.png"), ("weight_on_bit", "wob_speed.png")):
        if q not in series:
            continue
        label, unit, scale = _LABELS[q]
        k = _thin(omega.size)
        fig, ax = plt.subplots(figsize=(6, 4.2))
        ax.plot(omega[k], series[q][k] * scale, ".", ms=1.5, alpha=0.4)
        ax.set_xlabel("bit speed [rad/s]")
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(alpha=0.3)
        written.append(_save(fig, out / name))
    return written
