"""Matplotlib figures (PNG) for the results: mode shapes, MAC, prestress."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display is needed or assumed
import matplotlib.pyplot as plt
import numpy as np

from drillstring.modes import Modes
from drillstring.prestress import Prestress

__all__ = ["plot_mac", "plot_mode_shapes", "plot_prestress"]

def _save(fig, path: str | Path, dpi: int = 120) -> Path:
    """Lay out, write (creating the folder) and close a figure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


# (DOF offset in the node vector, label) of the displacement drawn for each mode type
_DRAWN = {"axial": (0, "axial displacement u"), "rigid": (0, "axial displacement u"),
          "torsional": (5, "rotation θx"), "lateral": (1, "lateral displacement v")}


def plot_mode_shapes(modes: Modes, out_dir: str | Path, per_type: int = 4) -> list[Path]:
    """One figure per mode type with its first ``per_type`` shapes against depth.

    Lateral pairs are drawn once (the x-y plane member, displacement v; the x-z member has the
    same shape in w).  Shapes are scaled to a unit maximum.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    shapes = modes.shapes.reshape(modes.x.size, 6, -1)
    paths = []
    for kind in ("axial", "torsional", "lateral"):
        idx = [i for i in modes.of_type(kind)
               if kind != "lateral" or modes.pair[i] < 0 or i == 0
               or modes.pair[i - 1] != modes.pair[i]][:per_type]
        if not idx:
            continue
        k, what = _DRAWN[kind]
        fig, ax = plt.subplots(figsize=(2.2 + 1.6 * len(idx), 5.5))
        for i in idx:
            s = shapes[:, k, i] if kind != "lateral" else _lateral(shapes, i)
            s = s / (np.max(np.abs(s)) or 1.0)
            ax.plot(s, modes.x, label=f"#{i + 1}: {modes.frequency_hz[i]:.4f} Hz")
        ax.invert_yaxis()
        ax.axvline(0.0, color="0.7", lw=0.8)
        ax.set_xlabel(f"{what} (normalised)")
        ax.set_ylabel("depth x (m)")
        ax.set_title(f"{kind} modes — {modes.label}", fontsize=9)
        ax.legend(fontsize=8, loc="best")
        paths.append(_save(fig, out_dir / f"modes_{kind}.png"))
    return paths


def _lateral(shapes: np.ndarray, i: int) -> np.ndarray:
    v, w = shapes[:, 1, i], shapes[:, 3, i]
    return v if np.abs(v).max() >= np.abs(w).max() else w


def plot_mac(matrix: np.ndarray, label_rows: str, label_cols: str, path: str | Path) -> Path:
    """Heat map of a MAC matrix (3-52)."""
    fig, ax = plt.subplots(figsize=(6, 5))
    n_r, n_c = matrix.shape
    im = ax.imshow(matrix, vmin=0, vmax=1, cmap="viridis", origin="upper",
                   extent=(0.5, n_c + 0.5, n_r + 0.5, 0.5))
    fig.colorbar(im, ax=ax, label="MAC")
    ax.set_xlabel(f"mode rank — {label_cols}")
    ax.set_ylabel(f"mode rank — {label_rows}")
    ax.set_title("MAC (Eq. 3-52)", fontsize=10)
    return _save(fig, path)


def plot_prestress(ps: Prestress, path: str | Path) -> Path:
    """Axial force of the prestressed configuration against depth, with the neutral point."""
    fig, ax = plt.subplots(figsize=(4.5, 5.5))
    x = np.concatenate([[0.0], ps.element_x, [ps.length]])
    f = np.concatenate([[ps.hook_load], ps.axial_force, [-ps.bit_force]]) / 1e3
    ax.plot(f, x, color="C0")
    ax.axvline(0.0, color="0.6", lw=0.8)
    xn = ps.neutral_point
    if xn is not None:
        ax.axhline(xn, color="C3", ls="--", lw=1.0, label=f"neutral point {xn:.1f} m")
        ax.legend(fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("axial force (kN, tension > 0)")
    ax.set_ylabel("depth x (m)")
    ax.set_title(f"prestress (3-45): hook load {ps.hook_load / 1e3:.1f} kN", fontsize=9)
    return _save(fig, path)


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

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    _series(a1, t, ds["bit_displacement"].values, window, "bit displacement (m)")
    _series(a2, t, ds["rop"].values * 3600, window, "ROP (m/h)")
    a2.set_xlabel("time (s)")
    a1.set_title("axial motion of the bit (Fig. 4.17)", fontsize=10)
    figs.append((fig, "bit_axial.png"))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    _series(ax, t, ds["bit_speed"].values * 60 / (2 * np.pi), window, "bit speed (RPM)")
    top = ds.attrs.get("top_speed_rad_s")
    if top is not None:
        ax.axhline(top * 60 / (2 * np.pi), color="C3", ls="--", lw=1, label="top speed")
    ax.set_xlabel("time (s)")
    ax.set_title("rotational speed of the bit (Fig. 4.18)", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    figs.append((fig, "bit_speed.png"))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    _series(ax, t, ds["weight_on_bit"].values / 1e3, window, "weight on bit (kN)")
    f_c = ds.attrs.get("static_bit_force_n")
    if f_c is not None:
        ax.axhline(f_c / 1e3, color="C3", ls="--", lw=1, label="f_c")
        ax.legend(fontsize=8, loc="upper right")
    ax.set_xlabel("time (s)")
    ax.set_title("force at the bit (Fig. 4.19)", fontsize=10)
    figs.append((fig, "weight_on_bit.png"))

    if stress is not None:
        fig, ax = plt.subplots(figsize=(8, 3.5))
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
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.semilogy(f, mod)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("|FT of bit speed| (rad)")
        ax.set_title(f"spectrum of the bit speed over {window[0]:g}-{window[1]:g} s",
                     fontsize=10)
        ax.grid(alpha=0.3)
        figs.append((fig, "bit_speed_spectrum.png"))

    return [_save(fig, out_dir / name) for fig, name in figs]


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
        fig, ax = plt.subplots(figsize=(6, 4))
        for fc in fcs:
            pts = sorted((r["rpm"], r[key]) for r in ok if r["fc_n"] == fc)
            x, y = zip(*pts, strict=True)
            ax.plot(x, np.array(y) * scale, "o-", ms=4, label=f"f_c = {fc / 1e3:g} kN")
        if limit is not None:
            ax.axhline(limit * scale, color="k", ls="--", lw=1, label="limit")
        if key == "damage":
            ax.set_yscale("log")
        ax.set_xlabel("top speed (RPM)")
        ax.set_ylabel(label)
        ax.set_title(f"{label} against top speed ({ref})", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        paths.append(_save(fig, out_dir / name))

    fig, ax = plt.subplots(figsize=(6, 4.5))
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
    paths.append(_save(fig, out_dir / "feasibility.png"))
    return paths


_LABELS = {"rop": ("ROP (m/h)", 3600.0), "bit_speed": ("bit speed (RPM)", 60 / (2 * np.pi)),
           "weight_on_bit": ("weight on bit (kN)", 1e-3),
           "torque_on_bit": ("torque on bit (kN m)", 1e-3)}


def plot_montecarlo(ds, out_dir: str | Path, level: float = 0.95,
                    n_realisations: int = 5) -> list[Path]:
    """Figures of a Monte Carlo store like Figs 4.2-4.11: convergence of conv(n_s) (4-19),
    the envelope, mean and deterministic response of every stored quantity over the window, a
    few realisations of the bit speed, and the envelope of the bit-speed spectrum."""
    import json

    from drillstring.statistics import convergence, envelopes, spectrum_envelopes

    out_dir = Path(out_dir)
    t0, t1 = json.loads(ds.attrs["window"])
    paths = []
    conv = convergence(ds)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.arange(1, conv.size + 1), conv, "-")
    ax.set_xlabel("number of realisations n_s")
    ax.set_ylabel("conv(n_s) (rad²/s)")
    ax.set_title("mean-square convergence (Eq. 4-19, Fig. 4.2)", fontsize=9)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "convergence.png"))
    t = ds["time"].values
    w = (t >= t0) & (t <= t1)
    for q, (label, scale) in _LABELS.items():
        env = envelopes(ds, q, level)
        fig, ax = plt.subplots(figsize=(8, 3.8))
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
        paths.append(_save(fig, out_dir / f"envelope_{q}.png"))
    done = np.flatnonzero(ds["status"].values == 1)[:n_realisations]
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for i in done:
        ax.plot(t[w], ds["bit_speed"].values[i][w] * 60 / (2 * np.pi), lw=0.7,
                label=f"realisation {i}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("bit speed (RPM)")
    ax.set_title("realisations of the bit speed (Fig. 4.14a)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "realisations_bit_speed.png"))
    sp = spectrum_envelopes(ds, "bit_speed", level)
    fig, ax = plt.subplots(figsize=(8, 3.8))
    f = sp["frequency"].values
    ax.fill_between(f, sp["lower"].values, sp["upper"].values, color="C0", alpha=0.25,
                    label=f"{level:.0%} envelope")
    ax.plot(f, sp["mean"].values, "C0", lw=1, label="mean")
    ax.plot(f, sp["deterministic"].values, "k--", lw=0.8, label="deterministic")
    ax.set_yscale("log")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|FT of bit speed| (rad)")
    ax.set_title("spectrum of the bit speed", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "spectrum_bit_speed.png"))
    return paths
