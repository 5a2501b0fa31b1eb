"""Figures of the convergence analysis (Appendix E) and the parameter studies (Section 3.7.3,
Figs 3.25-3.28), written with the shared helper of :mod:`drillstring.output.plots`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.output.plots.common import _save, plt

__all__ = ["plot_convergence", "plot_sweep"]

_FIELD_LABEL = {"u": "u", "v": "v", "w": "w", "theta_x": "θx", "theta_y": "θy",
                "theta_z": "θz"}


def plot_convergence(study: dict, path: str | Path) -> Path:
    """ER_r (E-4 / E-7) of each field against the size of the mesh or basis, log scale, with
    the criterion 1e-3 (E-5 / E-8): against the finest case (solid) and, for meshes, between
    consecutive meshes (E-3, dashed)."""
    recs = study["records"]
    kind = study["kind"]
    size = [r["total_elements"] if kind == "elements" else r["n_modes"] for r in recs]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, f in enumerate(study["fields"]):
        c = f"C{k}"
        xs = [s for s, r in zip(size[:-1], recs[:-1], strict=True) if r["reference"][f] > 0]
        ys = [r["reference"][f] for r in recs[:-1] if r["reference"][f] > 0]
        faint = f in study.get("negligible", [])
        ax.semilogy(xs, ys, "o-", color=c, alpha=0.35 if faint else 1.0,
                    label=f"{_FIELD_LABEL[f]} vs {study['reference']}"
                          + (" (negligible field)" if faint else ""))
        if kind == "elements":
            prev = [(s, r["previous"][f]) for s, r in zip(size, recs, strict=True)
                    if "previous" in r and r["previous"][f] > 0]
            if prev:
                ax.semilogy(*zip(*prev, strict=True), "s--", color=c, ms=3, lw=0.8, alpha=0.7)
    ax.axhline(study["criterion"], color="k", ls=":", lw=1, label="ER = 1e-3 (E-5, E-8)")
    ax.set_xlabel("number of elements" if kind == "elements" else
                  "number of modes (rigid-body modes included)")
    ax.set_ylabel(f"ER of the {study['quantity']} (H1 norm)")
    what = "mesh (E-3, E-4)" if kind == "elements" else "reduced basis (E-6, E-7)"
    ax.set_title(f"convergence with the {what}, {study.get('t_from', 0):g}-{study['t_end']:g} s"
                 + ("; dashed: vs the next coarser mesh" if kind == "elements" else ""),
                 fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, path)


def plot_sweep(result: dict, x_key: str, x_label: str, out_dir: str | Path) -> list[Path]:
    """(a) dimensionless ROP against the study's abscissa and (b) the spectrum of the
    dimensionless bit speed of each variant, like Figs 3.25-3.28."""
    out_dir = Path(out_dir)
    recs, series = result["records"], result["series"]
    ok = [i for i, r in enumerate(recs) if r.get("status") == "ok"]
    fig, ax = plt.subplots(figsize=(6, 4))
    xs = [_x(recs[i], x_key) for i in ok]
    if all(x is not None for x in xs) and ok:
        order = np.argsort(xs)
        ax.plot(np.asarray(xs)[order], [recs[ok[j]]["dimensionless_rop"] for j in order],
                "o-")
        ax.set_xlabel(x_label)
    else:
        ax.plot(range(len(ok)), [recs[i]["dimensionless_rop"] for i in ok], "o")
        ax.set_xticks(range(len(ok)), [recs[i]["label"] for i in ok], rotation=20, fontsize=7)
    ax.set_ylabel("mean(ROP) / ROP_ref  (ROP_ref = 10 m/h)")
    t0, t1 = result["window"]
    ax.set_title(f"(a) dimensionless ROP, window {t0:g}-{t1:g} s ({result['model']})",
                 fontsize=9)
    ax.grid(alpha=0.3)
    paths = [_save(fig, out_dir / "sweep_rop.png")]
    fig, ax = plt.subplots(figsize=(7, 4))
    for i in ok:
        ax.plot(series[i]["frequency"], series[i]["spectrum"], lw=0.9, label=recs[i]["label"])
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|FT of ω_bit / mean(ω_bit)| (s)")
    ax.set_title("(b) spectrum of the dimensionless bit speed (mean removed)", fontsize=9)
    ax.grid(alpha=0.3)
    if ok:
        ax.legend(fontsize=7)
    paths.append(_save(fig, out_dir / "sweep_spectrum.png"))
    return paths


def _x(rec: dict, key: str):
    if not key.startswith("value:"):
        return rec.get(key)
    try:
        return float(rec["values"][key.removeprefix("value:")])
    except (KeyError, TypeError, ValueError):
        return None
