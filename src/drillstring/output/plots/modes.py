"""Figures of the linear string: mode shapes, MAC matrix, prestress."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring.fem.modes import Modes
from drillstring.fem.prestress import Prestress
from drillstring.output.plots.common import _save, plt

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
