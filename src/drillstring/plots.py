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
    few realisations of the bit speed, and the envelope of the bit-speed spectrum; for a
    full-model store also the radial displacement at each position
    (:func:`drillstring.plots_full.plot_radial_envelopes`)."""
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
    if "radial" in ds:   # a full-model store: the radial displacement at each position
        from drillstring.plots_full import plot_radial_envelopes

        paths += plot_radial_envelopes(ds, out_dir, level)
    return paths


def plot_identification(ident, out_dir: str | Path, level: float = 0.95) -> list[Path]:
    """Figures of an identification (Section 4.6, Figs 4.13-4.15) from an
    :class:`drillstring.identify.Identification`: convergence and PCA spectrum per δ, effect
    of N_red on held-out pseudo-experiments, L(δ) with its bootstrap band and the posterior,
    δ_opt and credible interval per experiment, realisations and CoV at δ_opt, and the
    envelope of the spectrum at δ_opt with the observed, deterministic and mean spectra."""
    from drillstring.montecarlo import open_store

    out_dir = Path(out_dir)
    s = ident.summary
    grid = np.array(s["delta_grid"])
    n_red, n_eps = s["n_red"], s["n_red_epsilon"]
    paths = []
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    colours = plt.cm.viridis(np.linspace(0, 0.9, grid.size))
    for e, red, c in zip(ident.ensembles, ident.reductions, colours, strict=True):
        a1.plot(np.arange(1, e.conv.size + 1), e.conv, color=c, lw=0.9, label=f"δ = {e.delta:g}")
        err = red.error()
        a2.semilogy(np.arange(1, err.size + 1), np.maximum(err, 1e-16), color=c, lw=0.9)
    a1.set_xlabel("number of realisations n_s")
    a1.set_ylabel("conv(n_s) (rad²/s)")
    a1.set_title("mean-square convergence (4-19, Fig. 4.13a)", fontsize=9)
    a1.legend(fontsize=6, ncol=2)
    a2.axhline(s["epsilon"], color="k", ls=":", lw=0.8, label=f"ε = {s['epsilon']:g}")
    a2.axvline(n_red, color="C3", lw=0.9, label=f"N_red = {n_red} (cap)")
    a2.axvline(n_eps, color="C1", ls="--", lw=0.9, label=f"N_ε = {n_eps}")
    a2.set_ylim(1e-8, 1.0)
    a2.set_xlabel("number of components N")
    a2.set_ylabel("1 − Σλ_k / tr C (4-30)")
    a2.set_title("PCA reconstruction error per δ", fontsize=9)
    a2.legend(fontsize=7)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "convergence.png"))

    t = s["calibration"]["by_n_red"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    a1.plot(t["n_red"], t["coverage_untempered"], "o-", ms=3, label="untempered (τ = 1)")
    a1.axhline(s["level"], color="k", ls=":", lw=0.8, label=f"level {s['level']:g}")
    a1.set_ylabel("coverage of the HPD interval")
    a1b = a1.twinx()
    a1b.plot(t["n_red"], t["temperature"], "s-", color="C2", ms=3)
    a1b.set_ylabel("calibrated τ", color="C2")
    a2.plot(t["n_red"], t["log_score"], "o-", ms=3, label="calibrated posterior")
    a2.axhline(-np.log10(grid.size), color="k", ls=":", lw=0.8, label="uniform prior")
    a2.set_ylabel("mean log10 posterior of the true δ")
    for a in (a1, a2):
        a.axvline(n_red, color="C3", lw=0.9)
        a.axvline(n_eps, color="C1", ls="--", lw=0.9)
        a.set_xlabel("N_red")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(f"effect of N_red on {s['calibration']['pseudo_experiments']} held-out "
                 "pseudo-experiments (red: cap, orange: N_ε)", fontsize=9)
    paths.append(_save(fig, out_dir / "cap_effect.png"))

    e0 = s["experiments"][0]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    L = np.array(e0["log_likelihood"])
    a1.fill_between(grid, e0["log_likelihood_p05"], e0["log_likelihood_p95"], color="C0",
                    alpha=0.25, label="bootstrap 5-95 %")
    a1.plot(grid, L, "o-", color="C0", label=f"L_red, N_red = {n_red} ({s['likelihood']})")
    a1.set_ylabel("L_red(δ) (log10)")
    a1b = a1.twinx()
    for key, style, lab in (("log_likelihood_uncapped", "C1--", f"uncapped, N = "
                             f"{s['n_red_uncapped']}"), ("log_likelihood_thesis", "C2:",
                                                         "(4-33) as printed")):
        v = np.array(e0[key])
        a1b.plot(grid, v - v.max(), style, lw=1, label=lab + " (− max, right)")
    a1b.set_ylabel("L − max L (log10)")
    a1b.legend(fontsize=7, loc="lower right")
    a2.bar(grid, e0["posterior"], width=0.6 * np.min(np.diff(grid)), color="C0",
           label=f"posterior (τ = {s['temperature']:g})")
    lo, hi = e0["credible_interval"]
    a2.axvspan(lo - 0.005, hi + 0.005, color="C0", alpha=0.12,
               label=f"{s['level']:.0%} HPD [{lo:g}, {hi:g}]")
    if "germ_oracle" in e0:
        g = np.array(e0["germ_oracle"]["offdiagonal_log_likelihood"])
        p = 10 ** (g - g.max())
        a2.step(grid, p / p.sum(), "k-", where="mid", lw=0.8, label="from G_12 itself (bound)")
    for a in (a1, a2):
        a.axvline(e0["delta_opt"], color="C3", lw=0.9, label=f"δ_opt = {e0['delta_opt']:g}")
        if e0["delta_true"] is not None:
            a.axvline(e0["delta_true"], color="k", ls="--", lw=0.9,
                      label=f"δ_true = {e0['delta_true']:g}")
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="upper left")
    a2.set_xlabel("δ")
    a2.set_ylabel("posterior")
    a1.set_title(f"log-likelihood (4-33, Fig. 4.13b): {e0['label']}", fontsize=9)
    paths.append(_save(fig, out_dir / "log_likelihood.png"))

    if len(s["experiments"]) > 1:
        fig, ax = plt.subplots(figsize=(8, 4))
        for k, e in enumerate(s["experiments"]):
            lo, hi = e["credible_interval"]
            ax.plot([k, k], [lo, hi], color="C0", lw=3, alpha=0.5)
            ax.plot(k, e["delta_opt"], "o", color="C0")
            if "germ_oracle" in e:
                glo, ghi = e["germ_oracle"]["offdiagonal_credible_interval"]
                ax.plot([k + 0.25, k + 0.25], [glo, ghi], color="k", lw=1.5)
        if e0["delta_true"] is not None:
            ax.axhline(e0["delta_true"], color="k", ls="--", lw=0.9, label="δ_true")
        ax.plot([], [], color="C0", lw=3, alpha=0.5, label=f"{s['level']:.0%} HPD and δ_opt")
        ax.plot([], [], color="k", lw=1.5, label="HPD from G_12 itself (bound)")
        ax.set_xlabel("experiment")
        ax.set_ylabel("δ")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        ax.set_title("identification per synthetic experiment", fontsize=9)
        paths.append(_save(fig, out_dir / "experiments.png"))

    j = int(np.argmin(np.abs(grid - e0["delta_opt"])))
    ens = ident.ensembles[j]
    ds = open_store(ens.store)
    tt = ds["time"].values
    w = (tt >= ens.time[0] - 1e-9) & (tt <= ens.time[-1] + 1e-9)
    x = ds["bit_speed"].values[:, w]
    x = x[np.all(np.isfinite(x), axis=1)]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for r in x[:4]:
        a1.plot(tt[w], r * 60 / (2 * np.pi), lw=0.6)
    a1.set_ylabel("bit speed (RPM)")
    a1.set_title(f"realisations at δ = {ens.delta:g} (Fig. 4.14)", fontsize=9)
    a2.plot(tt[w], x.std(axis=0, ddof=1) / np.abs(x.mean(axis=0)), lw=0.8)
    a2.set_ylabel("CoV δ_W(t)")
    a2.set_xlabel("time (s)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "realisations.png"))

    f = ident.frequencies
    names = s.get("observation", {}).get("quantities", ["bit_speed"])
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 4 + 2.2 * (len(names) - 1)),
                             sharex=True, squeeze=False)
    for k, (ax, q) in enumerate(zip(axes[:, 0], names, strict=True)):
        part = slice(k * f.size, (k + 1) * f.size)   # block of quantity q (4-20)
        W = ens.observations[:, part]
        lo, hi = np.quantile(W, [(1 - level) / 2, (1 + level) / 2], axis=0)
        floor = 1e-6 if len(names) == 1 else 1e-6 * hi.max()  # one: Ŵ in rad, as before
        ax.fill_between(f, np.maximum(lo, floor), hi, color="C0", alpha=0.25,
                        label=f"{level:.0%} envelope, δ = {ens.delta:g}")
        ax.plot(f, W.mean(axis=0), "C0", lw=1, label="mean")
        ax.plot(f, ens.deterministic[part], "k--", lw=0.8, label="deterministic")
        ax.plot(f, ident.experiments[0].observation[part], "C3", lw=0.9, label=e0["label"])
        ax.set_yscale("log")
        ax.set_ylim(bottom=max(1e3 * floor, float(np.min(hi)) / 10))
        ax.set_ylabel("Ŵ_bit (rad) (4-20)" if len(names) == 1 else f"Ŵ {q} / s_q")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("frequency (Hz)")
    axes[0, 0].set_title("spectrum of the bit speed at δ_opt (Fig. 4.15)" if len(names) == 1
                         else "observed spectra at δ_opt, each divided by its scale",
                         fontsize=9)
    axes[0, 0].legend(fontsize=7)
    paths.append(_save(fig, out_dir / "spectrum_envelope.png"))
    return paths
