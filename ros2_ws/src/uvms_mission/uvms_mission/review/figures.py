"""What every figure of the review shares: style, margins, resolution and saving."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

FLAT_SPAN = 1e-6              # a y range under this fraction of its centre value is "constant"
FLAT_FLOOR = 1e-9             # ... or under this absolute span (m, rad, s)
PLOT_STYLE = {"axes.formatter.useoffset": False}   # tick labels show values, never "1e-15+2e-3"
FIGURE_DPI = 110
PNG_COMPRESSION = 1           # zlib level: fast to write; the files stay well under a megabyte
LEGEND_LOCATION = "upper right"   # fixed: "best" costs seconds on 4500-sample lines
ROW_LEGEND_WIDTH = 1.9        # inches right of a time-series figure for each row's legend


def set_margins(figure: Figure, top: float = 0.7, bottom: float = 0.55, left: float = 1.0,
                right: float = 0.25) -> None:
    """Fixed margins in inches (top room for the state legend); cheaper than tight_layout."""
    width, height = figure.get_size_inches()
    figure.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height, top=1 - top / height,
                           hspace=0.3, wspace=0.3)


def _readable_limits(ax: Axes) -> None:
    """Widen a linear y axis whose data is constant to rounding (else ticks read 0.0019999999999998)."""
    if ax.name != "rectilinear" or ax.get_yscale() != "linear":
        return
    low, high = ax.get_ylim()
    centre = 0.5 * (low + high)
    if high - low < FLAT_SPAN * max(abs(centre), FLAT_FLOOR):
        half = max(0.05 * abs(centre), FLAT_FLOOR)
        ax.set_ylim(centre - half, centre + half)


def save_figure(figure: Figure, path: Path) -> Path:
    """Save ``figure`` as a PNG at ``path`` (constant y ranges widened first) and close it."""
    for ax in figure.axes:
        _readable_limits(ax)
    figure.savefig(path, dpi=FIGURE_DPI, pil_kwargs={"compress_level": PNG_COMPRESSION})
    plt.close(figure)
    return path
