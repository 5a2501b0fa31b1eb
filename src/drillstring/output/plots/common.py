"""What every figure module shares: the Agg backend (files only), how a figure is saved, and
log-axis labels in plain text."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display is needed or assumed
import matplotlib.pyplot as plt
from matplotlib.layout_engine import TightLayoutEngine
from matplotlib.ticker import LogFormatter

__all__ = ["plain_log_labels", "plt"]

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _save(fig, path: str | Path, dpi: int = 120) -> Path:
    """Lay out, write (creating the folder) and close a figure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.set_dpi(dpi)  # lay out at the saving resolution: the draw reuses the text measured
    # what fig.tight_layout() does, less the placeholder layout engine it leaves behind, for
    # which savefig would lay the figure out once more (a whole draw, without pixels)
    TightLayoutEngine().execute(fig)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


class _PowerOfTen(LogFormatter):
    """Labels of a base-10 log axis as plain text, 10⁻² and 2×10⁻², where matplotlib's
    default typesets them with mathtext, whose parser costs about 0.1 s the first time it
    meets each label (more than the rest of a figure)."""

    def _num_to_string(self, x, vmin, vmax):
        exponent = math.floor(math.log10(x) + 1e-10)
        mantissa = round(x / 10.0**exponent, 6)
        power = "10" + str(exponent).translate(_SUPERSCRIPT)
        return power if mantissa == 1 else f"{mantissa:g}×{power}"


def plain_log_labels(axis) -> None:
    """Label the log-scaled ``axis`` (``ax.xaxis`` or ``ax.yaxis``) as ``_PowerOfTen`` does,
    the decades on the major ticks and, where matplotlib would, a few minor ticks."""
    axis.set_major_formatter(_PowerOfTen(labelOnlyBase=True))
    axis.set_minor_formatter(_PowerOfTen(labelOnlyBase=False))
