"""Figures of a Monte Carlo store: convergence, envelopes, realisations, spectra."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import (
    SERIES_MARGINS,
    _save,
    figure,
    plain_log_labels,
)

_LABELS = {"rop": ("ROP (m/h)", 3600.0), "bit_speed": ("bit speed (RPM)", 60 / (2 * np.pi)),
           "weight_on_bit": ("weight on bit (kN)", 1e-3),
           "torque_on_bit": ("torque on bit (kN m)", 1e-3),
           "surface_torque": ("surface torque (kN m)", 1e-3)}


def plot_montecarlo(ds, out_dir: str | Path, level: float = 0.95,
                    n_realisations: int = 5) -> list[Path]:
    """Figures of a Monte Carlo store like Figs 4.2-4.11: convergence of conv(n_s) (4-19),
    the envelope, mean and deterministic response of every stored quantity over the window, a
    few realisations of the bit speed, and the envelope of the bit-speed spectrum; for a
    full-model store also the radial displacement at each position
    (:func:`drillstring.output.plots.full.plot_radial_envelopes`).  The quantities are the
    store's series (an off-bottom store: bit speed and surface torque, no ROP)."""
    import json

    from drillstring.stochastic.adapters import spec_of
    from drillstring.stochastic.statistics import convergence, envelopes, spectrum_envelopes
    from drillstring.stochastic.store import DONE

    out_dir = Path(out_dir)
    t0, t1 = json.loads(ds.attrs["window"])
    paths = []
    conv = convergence(ds)
    fig, ax = figure(figsize=(6, 4))
    ax.plot(np.arange(1, conv.size + 1), conv, "-")
    ax.set_xlabel("number of realisations n_s")
    ax.set_ylabel("conv(n_s) (rad²/s)")
    ax.set_title("mean-square convergence (Eq. 4-19, Fig. 4.2)", fontsize=9)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "convergence.png", margins=SERIES_MARGINS))
    t = ds["time"].values
    w = (t >= t0) & (t <= t1)
    for q in spec_of(ds).series:
        label, scale = _LABELS[q]
        env = envelopes(ds, q, level)
        fig, ax = figure(figsize=(8, 3.8))
        ax.fill_between(t[w], env["lower"].values[w] * scale, env["upper"].values[w] * scale,
                        color="C0", alpha=0.25, label=f"{level:.0%} envelope")
        ax.plot(t[w], env["mean"].values[w] * scale, "C0", lw=1, label="mean")
        ax.plot(t[w], env["deterministic"].values[w] * scale, "k--", lw=0.8,
                label="deterministic")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(label)
        ax.set_title(f"stochastic {label.split(' (')[0]} ({env.attrs['n_realisations']} "
                     "realisations)", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
        paths.append(_save(fig, out_dir / f"envelope_{q}.png", margins=SERIES_MARGINS))
    done = np.flatnonzero(ds["status"].values == DONE)[:n_realisations]
    fig, ax = figure(figsize=(8, 3.8))
    for i in done:
        ax.plot(t[w], ds["bit_speed"].values[i][w] * 60 / (2 * np.pi), lw=0.7,
                label=f"realisation {i}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("bit speed (RPM)")
    ax.set_title("realisations of the bit speed (Fig. 4.14a)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "realisations_bit_speed.png", margins=SERIES_MARGINS))
    sp = spectrum_envelopes(ds, "bit_speed", level)
    fig, ax = figure(figsize=(8, 3.8))
    f = sp["frequency"].values
    ax.fill_between(f, sp["lower"].values, sp["upper"].values, color="C0", alpha=0.25,
                    label=f"{level:.0%} envelope")
    ax.plot(f, sp["mean"].values, "C0", lw=1, label="mean")
    ax.plot(f, sp["deterministic"].values, "k--", lw=0.8, label="deterministic")
    ax.set_yscale("log")
    plain_log_labels(ax.yaxis)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|FT of bit speed| (rad)")
    ax.set_title("spectrum of the bit speed", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "spectrum_bit_speed.png", margins=SERIES_MARGINS))
    if "radial" in ds:   # a full-model store: the radial displacement at each position
        from drillstring.output.plots.full import plot_radial_envelopes

        paths += plot_radial_envelopes(ds, out_dir, level)
    return paths
