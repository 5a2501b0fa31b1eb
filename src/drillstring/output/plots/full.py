"""Figures of the full 3D response, like Figs 3.17-3.24 of the thesis (PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from drillstring.output.plots.common import _save, plain_log_labels, plt
from drillstring.post.spectra import fourier_modulus

__all__ = ["plot_full_comparison", "plot_full_simulation", "plot_radial_envelopes"]

BAND_HZ = 2.0


def _spectrum(ds: xr.Dataset, values: np.ndarray, window) -> tuple[np.ndarray, np.ndarray]:
    f = np.linspace(0.0, BAND_HZ, 801)
    return fourier_modulus(ds.time.values, values, *window, f, remove_mean=True)


def _time_and_spectrum(ds, values, window, ylabel, unit, title, path, log=False) -> Path:
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6))
    t = ds.time.values
    a.plot(t, values, lw=0.6)
    a.axvspan(*window, color="0.9", zorder=0)
    a.set(xlabel="time (s)", ylabel=f"{ylabel} ({unit})", title=title)
    f, m = _spectrum(ds, values, window)
    (b.semilogy if log else b.plot)(f, m, lw=0.8)
    if log:    # the removed mean leaves a meaningless dip at 0 Hz
        b.set_ylim(m.max() * 1e-5, m.max() * 2.0)
        plain_log_labels(b.yaxis)
    b.set(xlabel="frequency (Hz)", ylabel=f"|FT| ({unit} s)",
          title=f"spectrum over [{window[0]:g}, {window[1]:g}] s")
    return _save(fig, path)


def plot_full_simulation(ds: xr.Dataset, window, out_dir: str | Path) -> list[Path]:
    """Radial response at every output position (Fig. 3.17), axial speed, rotation speed,
    theta_z and v with their spectra at the first position (Figs 3.18-3.21), and the bit
    (ROP with its spectrum, weight and torque on bit, bit speed; Fig. 3.24)."""
    out = Path(out_dir)
    written = []
    t = ds.time.values
    n = ds.position.size
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.4 * n), sharex=True, squeeze=False)
    for ax, x in zip(axes[:, 0], ds.position.values, strict=True):
        p = ds.sel(position=x)
        ax.plot(t, p.radial.values, lw=0.6)
        ax.axhline(float(p.clearance), color="C3", ls="--", lw=0.8, label="clearance")
        ax.set(ylabel="r (m)", title=f"radial displacement at x = {x:g} m")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    written.append(_save(fig, out / "radial_response.png"))
    x0 = float(ds.position.values[0])
    p = ds.sel(position=x0)
    for name, label, unit, log in (("axial_speed", "axial speed", "m/s", False),
                                   ("rotation_speed", "rotation speed", "rad/s", False),
                                   ("theta_z", "rotation θz", "rad", True),
                                   ("v", "lateral displacement v", "m", True)):
        written.append(_time_and_spectrum(ds, p[name].values, window, label, unit,
                                          f"{label} at x = {x0:g} m",
                                          out / f"{name}_{x0:g}m.png", log=log))
    fig, axes = plt.subplots(2, 2, figsize=(11, 6))
    for ax, (name, label, unit) in zip(axes.ravel(), (
            ("rop", "rate of penetration", "m/s"), ("bit_speed", "bit speed", "rad/s"),
            ("weight_on_bit", "weight on bit", "N"), ("torque_on_bit", "torque on bit", "N m")),
            strict=True):
        ax.plot(t, ds[name].values, lw=0.6)
        ax.axvspan(*window, color="0.9", zorder=0)
        ax.set(xlabel="time (s)", ylabel=f"{label} ({unit})")
    written.append(_save(fig, out / "bit.png"))
    written.append(_time_and_spectrum(ds, ds.rop.values, window, "rate of penetration", "m/s",
                                      "rate of penetration", out / "rop_spectrum.png"))
    return written


def plot_full_comparison(runs: dict[str, xr.Dataset], window, out_dir: str | Path,
                         x_radial: float | None = None) -> list[Path]:
    """Overlay model variants (e.g. with and without fluid, linear structure): radial
    response at one depth (Fig. 3.22), radial spectrum at the first position in log scale
    (Fig. 3.23) and the ROP spectrum (Fig. 3.24)."""
    out = Path(out_dir)
    first = next(iter(runs.values()))
    xr_ = float(first.position.values[-1]) if x_radial is None else x_radial
    x0 = float(first.position.values[0])
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
    top = 0.0
    for (label, ds), ls in zip(runs.items(), ("-", "--", ":", "-."), strict=False):
        kw = {"lw": 0.8, "ls": ls, "label": label}   # dashed: overlapping variants stay visible
        axes[0].plot(ds.time.values, ds.radial.sel(position=xr_).values, **kw)
        f, m = _spectrum(ds, ds.radial.sel(position=x0).values, window)
        axes[1].semilogy(f, m, **kw)
        top = max(top, m.max())
        f, m = _spectrum(ds, ds.rop.values, window)
        axes[2].plot(f, m, **kw)
    axes[1].set_ylim(top * 1e-6, top * 2.0)
    plain_log_labels(axes[1].yaxis)
    axes[0].set(xlabel="time (s)", ylabel="r (m)", title=f"radial displacement at {xr_:g} m")
    axes[1].set(xlabel="frequency (Hz)", ylabel="|FT| (m s)",
                title=f"radial displacement at {x0:g} m")
    axes[2].set(xlabel="frequency (Hz)", ylabel="|FT| (m/s s)", title="rate of penetration")
    for ax in axes:
        ax.legend(fontsize=8)
    return [_save(fig, out / "comparison.png")]


def plot_radial_envelopes(ds: xr.Dataset, out_dir: str | Path, level: float = 0.95,
                          n_realisations: int = 3) -> list[Path]:
    """Figures of a full-model Monte Carlo store (Section 4.4, like Figs 4.10-4.11): at each
    output position, the ``level`` envelope, mean and deterministic radial displacement
    r = sqrt(v^2 + w^2) (mm) over the window with a few realisations, against the clearance."""
    import json

    from drillstring.stochastic.statistics import envelopes
    from drillstring.stochastic.store import DONE

    out_dir = Path(out_dir)
    t0, t1 = json.loads(ds.attrs["window"])
    t = ds["time"].values
    w = (t >= t0) & (t <= t1)
    env = envelopes(ds, "radial", level)
    done = np.flatnonzero(ds["status"].values == DONE)[:n_realisations]
    clearance = ds["clearance"].values if "clearance" in ds.coords else None
    paths = []
    for j, x in enumerate(ds["position"].values):
        fig, ax = plt.subplots(figsize=(8, 3.8))
        e = env.isel(position=j)
        ax.fill_between(t[w], e["lower"].values[w] * 1e3, e["upper"].values[w] * 1e3,
                        color="C0", alpha=0.25, label=f"{level:.0%} envelope")
        ax.plot(t[w], e["mean"].values[w] * 1e3, "C0", lw=1, label="mean")
        ax.plot(t[w], e["deterministic"].values[w] * 1e3, "k--", lw=0.8, label="deterministic")
        for i in done:
            ax.plot(t[w], ds["radial"].values[i, w, j] * 1e3, lw=0.4, alpha=0.7)
        if clearance is not None:
            ax.axhline(clearance[j] * 1e3, color="C3", lw=0.8, label="clearance")
        ax.set(xlabel="time (s)", ylabel="radial displacement r (mm)")
        ax.set_title(f"stochastic radial displacement at x = {x:g} m "
                     f"({env.attrs['n_realisations']} realisations)", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
        paths.append(_save(fig, out_dir / f"envelope_radial_{x:g}m.png"))
    return paths

