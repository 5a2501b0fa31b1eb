"""What every figure module shares: the Agg backend (files only), how a figure is made and
saved, and log-axis labels in plain text.

``pyplot`` is imported only by the modules that use it (``plt`` here is lazy): the figures of
a simulation are :class:`~matplotlib.figure.Figure` objects drawn by the Agg canvas directly,
which spares a ``drillstring simulate`` pyplot's own imports (about 0.15 s)."""

from __future__ import annotations

import logging
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display is needed or assumed
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import TightLayoutEngine
from matplotlib.ticker import LogFormatter

__all__ = ["SERIES_MARGINS", "Margins", "figure", "plain_log_labels"]   # and ``plt``, lazily

log = logging.getLogger(__name__)

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def __getattr__(name: str):
    if name == "plt":          # pyplot on first use only (``from ...common import plt``)
        import matplotlib.pyplot as plt

        return plt
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class Margins:
    """Fixed margins of a figure's grid of axes, inches: ``left``, ``right``, ``bottom``,
    ``top`` (to the figure's edges) and ``gap`` (between rows).  Sized for the labels a
    figure usually has, they stand in for ``tight_layout``'s measuring pass; :func:`_save`
    checks after the draw that every label is inside the figure and clear of the other axes,
    and lays out by ``tight_layout`` otherwise."""

    left: float
    right: float
    bottom: float
    top: float
    gap: float = 0.0

    def apply(self, fig: Figure) -> None:
        width, height = fig.get_size_inches()
        rows = fig.axes[0].get_subplotspec().get_gridspec().nrows
        axes_height = (height - self.bottom - self.top - (rows - 1) * self.gap) / rows
        fig.subplots_adjust(left=self.left / width, right=1.0 - self.right / width,
                            bottom=self.bottom / height, top=1.0 - self.top / height,
                            hspace=self.gap / axes_height)


# the margins of the figures of the simulations and studies, 6 to 8 in wide: room for tick
# labels of up to about six characters and the axis label on the left, the tick labels and
# the axis label below, the title above (what tight_layout gave the simulation's figures, 0.67
# to 0.82 in on the left); a label that does not fit is caught after the draw and the figure
# laid out by tight_layout instead (_save)
SERIES_MARGINS = Margins(left=0.85, right=0.15, bottom=0.6, top=0.35, gap=0.21)


def figure(nrows: int = 1, ncols: int = 1, **kwargs):
    """``(fig, axes)`` as ``plt.subplots`` returns them (``kwargs``: ``figsize`` and those of
    ``Figure.subplots``), without pyplot: a Figure on an Agg canvas."""
    fig = Figure(figsize=kwargs.pop("figsize", None))
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kwargs)


# zlib level 3, not PIL's 6: the same pixels, a third less encoding time (30 -> 20 ms for a
# simulate figure) for files about 10 % larger
_PNG = {"compress_level": 3}


def _save(fig, path: str | Path, dpi: int = 120, margins: Margins | None = None) -> Path:
    """Lay out, write (creating the folder) and close a figure.

    With ``margins``, the figure is laid out by them and drawn once; when a label would be
    cut off or run into other axes (:func:`_labels_clear`), it is laid out by
    ``tight_layout`` and drawn again.  Without, it is laid out by ``tight_layout``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.set_dpi(dpi)  # lay out at the saving resolution: the draw reuses the text measured
    if margins is not None:
        margins.apply(fig)
        fig.savefig(path, dpi=dpi, pil_kwargs=_PNG)
        if _labels_clear(fig):
            _close(fig)
            return path
        log.debug("%s: a label does not fit the fixed margins; laid out by tight_layout",
                  path.name)
    # what fig.tight_layout() does, less the placeholder layout engine it leaves behind, for
    # which savefig would lay the figure out once more (a whole draw, without pixels)
    TightLayoutEngine().execute(fig)
    fig.savefig(path, dpi=dpi, pil_kwargs=_PNG)
    _close(fig)
    return path


def _close(fig) -> None:
    if "matplotlib.pyplot" in sys.modules:    # a pyplot figure: let pyplot forget it
        sys.modules["matplotlib.pyplot"].close(fig)


def _labels_clear(fig) -> bool:
    """Whether every text drawn by the last draw of ``fig`` (titles, axis labels, offset
    texts, tick labels, legends, figure texts) lies inside the figure and clear of the axes
    and the texts of the other axes.  Read from the draw's own positions and text extents
    (no second layout of the ticks)."""
    renderer = fig.canvas.get_renderer()
    inside = fig.bbox.padded(0.5)
    boxes = [(None, t.get_window_extent(renderer)) for t in fig.texts if _shown(t)]
    for ax in fig.axes:
        # the centred title (the figures given margins have no left or right one)
        texts = [ax.title, *ax.texts, *_drawn_labels(ax.xaxis), *_drawn_labels(ax.yaxis)]
        boxes += [(ax, t.get_window_extent(renderer)) for t in texts if _shown(t)]
        legend = ax.get_legend()
        if legend is not None and legend.get_visible():
            boxes.append((ax, legend.get_window_extent(renderer)))
    for i, (owner, box) in enumerate(boxes):
        if not inside.contains(box.x0, box.y0) or not inside.contains(box.x1, box.y1):
            return False
        if any(ax is not owner and box.overlaps(ax.bbox) for ax in fig.axes):
            return False
        if any(other is not owner and box.overlaps(b) for other, b in boxes[i + 1:]):
            return False
    return True


def _shown(text) -> bool:
    return text.get_visible() and text.get_text() != ""


def _drawn_labels(axis) -> list:
    """The axis label, its offset text and the labels of the ticks the last draw drew: those
    at a location inside the view interval (``Axis._update_ticks`` draws no other; a tick
    outside keeps a stale position)."""
    scale = axis.get_transform()
    low, high = sorted(scale.transform(axis.get_view_interval()))
    tolerance = 1e-10 * (high - low)
    texts = [axis.label, axis.offsetText]
    for tick in (*axis.majorTicks, *axis.minorTicks):
        at = scale.transform([tick.get_loc()])[0]
        if low - tolerance <= at <= high + tolerance:
            texts += [tick.label1, tick.label2]
    return texts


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
