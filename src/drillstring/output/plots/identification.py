"""Figures of an identification of the bit-rock dispersion."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import _save, plt


def plot_identification(result, out_dir: str | Path, level: float = 0.95) -> list[Path]:
    """Figures of an identification (Section 4.6, Figs 4.13-4.15) from an
    :class:`drillstring.api.identification.IdentificationResult` (its attributes, and the
    arrays of its ``data``): convergence and PCA spectrum per δ, effect of N_red on held-out
    pseudo-experiments, L(δ) with its bootstrap band and the posterior, δ_opt and credible
    interval per experiment, realisations and CoV at δ_opt, and the envelope of the spectrum
    at δ_opt with the observed, deterministic and mean spectra."""
    out_dir = Path(out_dir)
    s, data = result, result.data
    grid = np.asarray(s.delta_grid)
    n_red, n_eps = s.n_red, s.n_red_epsilon
    paths = []
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    colours = plt.cm.viridis(np.linspace(0, 0.9, grid.size))
    for e, red, c in zip(data.ensembles, data.reductions, colours, strict=True):
        a1.plot(np.arange(1, e.conv.size + 1), e.conv, color=c, lw=0.9, label=f"δ = {e.delta:g}")
        err = red.error()
        a2.semilogy(np.arange(1, err.size + 1), np.maximum(err, 1e-16), color=c, lw=0.9)
    a1.set_xlabel("number of realisations n_s")
    a1.set_ylabel("conv(n_s) (rad²/s)")
    a1.set_title("mean-square convergence (4-19, Fig. 4.13a)", fontsize=9)
    a1.legend(fontsize=6, ncol=2)
    a2.axhline(s.epsilon, color="k", ls=":", lw=0.8, label=f"ε = {s.epsilon:g}")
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

    t = s.calibration.by_n_red
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    a1.plot(t.n_red, t.coverage_untempered, "o-", ms=3, label="untempered (τ = 1)")
    a1.axhline(s.level, color="k", ls=":", lw=0.8, label=f"level {s.level:g}")
    a1.set_ylabel("coverage of the HPD interval")
    a1b = a1.twinx()
    a1b.plot(t.n_red, t.temperature, "s-", color="C2", ms=3)
    a1b.set_ylabel("calibrated τ", color="C2")
    a2.plot(t.n_red, t.log_score, "o-", ms=3, label="calibrated posterior")
    a2.axhline(-np.log10(grid.size), color="k", ls=":", lw=0.8, label="uniform prior")
    a2.set_ylabel("mean log10 posterior of the true δ")
    for a in (a1, a2):
        a.axvline(n_red, color="C3", lw=0.9)
        a.axvline(n_eps, color="C1", ls="--", lw=0.9)
        a.set_xlabel("N_red")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(f"effect of N_red on {s.calibration.pseudo_experiments} held-out "
                 "pseudo-experiments (red: cap, orange: N_ε)", fontsize=9)
    paths.append(_save(fig, out_dir / "cap_effect.png"))

    e0 = s.experiments[0]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    L = np.asarray(e0.log_likelihood)
    a1.fill_between(grid, e0.log_likelihood_p05, e0.log_likelihood_p95, color="C0",
                    alpha=0.25, label="bootstrap 5-95 %")
    a1.plot(grid, L, "o-", color="C0", label=f"L_red, N_red = {n_red} ({s.likelihood})")
    a1.set_ylabel("L_red(δ) (log10)")
    a1b = a1.twinx()
    for v, style, lab in ((e0.log_likelihood_uncapped, "C1--",
                           f"uncapped, N = {s.n_red_uncapped}"),
                          (e0.log_likelihood_thesis, "C2:", "(4-33) as printed")):
        v = np.asarray(v)
        a1b.plot(grid, v - v.max(), style, lw=1, label=lab + " (− max, right)")
    a1b.set_ylabel("L − max L (log10)")
    a1b.legend(fontsize=7, loc="lower right")
    a2.bar(grid, e0.posterior, width=0.6 * np.min(np.diff(grid)), color="C0",
           label=f"posterior (τ = {s.temperature:g})")
    lo, hi = e0.credible_interval
    a2.axvspan(lo - 0.005, hi + 0.005, color="C0", alpha=0.12,
               label=f"{s.level:.0%} HPD [{lo:g}, {hi:g}]")
    if e0.germ_oracle is not None:
        g = np.asarray(e0.germ_oracle.offdiagonal_log_likelihood)
        p = 10 ** (g - g.max())
        a2.step(grid, p / p.sum(), "k-", where="mid", lw=0.8, label="from G_12 itself (bound)")
    for a in (a1, a2):
        a.axvline(e0.delta_opt, color="C3", lw=0.9, label=f"δ_opt = {e0.delta_opt:g}")
        if e0.delta_true is not None:
            a.axvline(e0.delta_true, color="k", ls="--", lw=0.9,
                      label=f"δ_true = {e0.delta_true:g}")
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="upper left")
    a2.set_xlabel("δ")
    a2.set_ylabel("posterior")
    a1.set_title(f"log-likelihood (4-33, Fig. 4.13b): {e0.label}", fontsize=9)
    paths.append(_save(fig, out_dir / "log_likelihood.png"))

    if len(s.experiments) > 1:
        fig, ax = plt.subplots(figsize=(8, 4))
        for k, e in enumerate(s.experiments):
            lo, hi = e.credible_interval
            ax.plot([k, k], [lo, hi], color="C0", lw=3, alpha=0.5)
            ax.plot(k, e.delta_opt, "o", color="C0")
            if e.germ_oracle is not None:
                glo, ghi = e.germ_oracle.offdiagonal_credible_interval
                ax.plot([k + 0.25, k + 0.25], [glo, ghi], color="k", lw=1.5)
        if getattr(s, "joint", None) is not None:   # several records: their one estimate
            k, (lo, hi) = len(s.experiments) + 0.5, s.joint.credible_interval
            ax.plot([k, k], [lo, hi], color="C3", lw=4, alpha=0.7)
            ax.plot(k, s.joint.delta_opt, "s", color="C3",
                    label=f"joint, {s.joint.records} records (τ_K = {s.joint.temperature:g})")
        if e0.delta_true is not None:
            ax.axhline(e0.delta_true, color="k", ls="--", lw=0.9, label="δ_true")
        ax.plot([], [], color="C0", lw=3, alpha=0.5, label=f"{s.level:.0%} HPD and δ_opt")
        ax.plot([], [], color="k", lw=1.5, label="HPD from G_12 itself (bound)")
        ax.set_xlabel("experiment")
        ax.set_ylabel("δ")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        ax.set_title("identification per synthetic experiment", fontsize=9)
        paths.append(_save(fig, out_dir / "experiments.png"))

    j = int(np.argmin(np.abs(grid - e0.delta_opt)))
    ens = data.ensembles[j]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for r in ens.bit_speed_examples:
        a1.plot(ens.time, r * 60 / (2 * np.pi), lw=0.6)
    a1.set_ylabel("bit speed (RPM)")
    a1.set_title(f"realisations at δ = {ens.delta:g} (Fig. 4.14)", fontsize=9)
    if ens.bit_speed_cov.size:
        a2.plot(ens.time, ens.bit_speed_cov, lw=0.8)
    a2.set_ylabel("CoV δ_W(t)")
    a2.set_xlabel("time (s)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    paths.append(_save(fig, out_dir / "realisations.png"))

    f = data.frequencies
    names = s.observation.quantities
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
        ax.plot(f, data.experiments[0].observation[part], "C3", lw=0.9, label=e0.label)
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
