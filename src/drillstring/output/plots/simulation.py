"""Figures of an axial-torsional simulation and of the deterministic optimisation."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import (
    SERIES_MARGINS,
    _save,
    figure,
    plain_log_labels,
)


def _series(ax, t, y, window, ylabel):
    ax.plot(t, y, lw=0.7)
    if window is not None:
        ax.axvspan(*window, color="0.92", zorder=-1, label="steady window")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)


def plot_simulation(ds, stress: np.ndarray | None, window, out_dir: str | Path,
                    limits: dict | None = None) -> list[Path]:
    """Figures of a simulation like Figs 4.17-4.20: bit displacement and rate of penetration,
    bit speed, weight on bit, von Mises stress at the critical point, and the bit-speed
    spectrum over the window."""
    from drillstring.post.spectra import fourier_modulus

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = ds["time"].values
    limits = limits or {}
    figs = []

    fig, (a1, a2) = figure(2, 1, figsize=(8, 5.5), sharex=True)
    _series(a1, t, ds["bit_displacement"].values, window, "bit displacement (m)")
    _series(a2, t, ds["rop"].values * 3600, window, "ROP (m/h)")
    a2.set_xlabel("time (s)")
    a1.set_title("axial motion of the bit (Fig. 4.17)", fontsize=10)
    figs.append((fig, "bit_axial.png"))

    fig, ax = figure(figsize=(8, 3.5))
    _series(ax, t, ds["bit_speed"].values * 60 / (2 * np.pi), window, "bit speed (RPM)")
    top = ds.attrs.get("top_speed_rad_s")
    if top is not None:
        ax.axhline(top * 60 / (2 * np.pi), color="C3", ls="--", lw=1, label="top speed")
    ax.set_xlabel("time (s)")
    ax.set_title("rotational speed of the bit (Fig. 4.18)", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    figs.append((fig, "bit_speed.png"))

    fig, ax = figure(figsize=(8, 3.5))
    _series(ax, t, ds["weight_on_bit"].values / 1e3, window, "weight on bit (kN)")
    f_c = ds.attrs.get("static_bit_force_n")
    if f_c is not None:
        ax.axhline(f_c / 1e3, color="C3", ls="--", lw=1, label="f_c")
        ax.legend(fontsize=8, loc="upper right")
    ax.set_xlabel("time (s)")
    ax.set_title("force at the bit (Fig. 4.19)", fontsize=10)
    figs.append((fig, "weight_on_bit.png"))

    if stress is not None:
        fig, ax = figure(figsize=(8, 3.5))
        _series(ax, t, stress / 1e6, window, "von Mises stress (MPa)")
        if "stress_limit" in limits:
            ax.axhline(limits["stress_limit"] / 1e6, color="C3", ls="--", lw=1,
                       label="sigma_max")
            ax.legend(fontsize=8, loc="upper right")
        ax.set_xlabel("time (s)")
        ax.set_title("von Mises stress at the critical point (Fig. 4.20)", fontsize=10)
        figs.append((fig, "von_mises.png"))

    if window is not None:
        f, mod = fourier_modulus(t, ds["bit_speed"].values, window[0], window[1],
                                 np.linspace(0.0, 3.0, 600), remove_mean=True)
        fig, ax = figure(figsize=(8, 3.5))
        ax.semilogy(f, mod)
        plain_log_labels(ax.yaxis)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("|FT of bit speed| (rad)")
        ax.set_title(f"spectrum of the bit speed over {window[0]:g}-{window[1]:g} s",
                     fontsize=10)
        ax.grid(alpha=0.3)
        figs.append((fig, "bit_speed_spectrum.png"))

    return [_save(fig, out_dir / name, margins=SERIES_MARGINS) for fig, name in figs]


def plot_optimization(records: list[dict], limits, optimum: dict | None, feasible: list[bool],
                      out_dir: str | Path, deterministic_optimum: dict | None = None,
                      robust: bool = False) -> list[Path]:
    """Figures like Figs 4.21-4.24 (deterministic) or 4.27-4.30 (robust: J = E{R} and the 90 %
    quantiles S90%, D90%): J, the stick-slip factor and the damage against the top speed for
    each f_c (with the limits), and the feasibility map with the optimum circled (and, for the
    robust case, the deterministic optimum as a square)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ok = [r for r in records if "error" not in r and r.get("J_m_s") is not None
          and all(r.get(k) is not None for k in ("stick_slip", "damage", "max_stress_pa"))]
    fcs = sorted({r["fc_n"] for r in ok})
    paths = []
    j, ss, d, st = (("J = E{R} (m/h)", "S90% (stick-slip quantile)", "D90% (damage quantile)",
                     "90% quantile of max stress (MPa)") if robust else
                    ("J_det (m/h)", "stick-slip factor ss", "fatigue damage d",
                     "max von Mises stress (MPa)"))
    figs = ("4.27", "4.28", "4.29") if robust else ("4.21", "4.22", "4.23")
    panels = (("J_m_s", j, 3600.0, None, "objective_vs_rpm.png", f"Fig. {figs[0]}"),
              ("stick_slip", ss, 1.0, limits.stick_slip_limit, "stick_slip_vs_rpm.png",
               f"Fig. {figs[1]}"),
              ("damage", d, 1.0, limits.damage_limit, "damage_vs_rpm.png", f"Fig. {figs[2]}"),
              ("max_stress_pa", st, 1e-6, limits.stress_limit, "stress_vs_rpm.png", "stress"))
    for key, label, scale, limit, name, ref in panels:
        fig, ax = figure(figsize=(6, 4))
        for fc in fcs:
            pts = sorted((r["rpm"], r[key]) for r in ok if r["fc_n"] == fc)
            x, y = zip(*pts, strict=True)
            ax.plot(x, np.array(y) * scale, "o-", ms=4, label=f"f_c = {fc / 1e3:g} kN")
        if limit is not None:
            ax.axhline(limit * scale, color="k", ls="--", lw=1, label="limit")
        if key == "damage":
            ax.set_yscale("log")
            plain_log_labels(ax.yaxis)
        ax.set_xlabel("top speed (RPM)")
        ax.set_ylabel(label)
        ax.set_title(f"{label} against top speed ({ref})", fontsize=9)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:   # none where every point failed
            ax.legend(fontsize=7)
        paths.append(_save(fig, out_dir / name, margins=SERIES_MARGINS))

    fig, ax = figure(figsize=(6, 4.5))
    for r, good in zip(records, feasible, strict=True):
        ax.plot(r["rpm"], r["fc_n"] / 1e3, "o" if good else "x", color="C2" if good else "C3",
                ms=7 if good else 8)
    if optimum is not None:
        ax.plot(optimum["rpm"], optimum["fc_n"] / 1e3, "o", mfc="none", mec="k", ms=16, mew=2,
                label=f"{'robust ' if robust else ''}optimum: {optimum['rpm']:g} RPM, "
                      f"{optimum['fc_n'] / 1e3:g} kN")
    if deterministic_optimum is not None:
        ax.plot(deterministic_optimum["rpm"], deterministic_optimum["fc_n"] / 1e3, "s",
                mfc="none", mec="C1", ms=20, mew=1.5,
                label=f"deterministic optimum: {deterministic_optimum['rpm']:g} RPM, "
                      f"{deterministic_optimum['fc_n'] / 1e3:g} kN")
    if optimum is not None or deterministic_optimum is not None:
        ax.legend(fontsize=7)
    ax.set_xlabel("top speed (RPM)")
    ax.set_ylabel("f_c (kN)")
    ax.set_title(f"feasible points (o), infeasible (x) (Fig. {'4.30' if robust else '4.24'})",
                 fontsize=9)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "feasibility.png", margins=SERIES_MARGINS))
    return paths
