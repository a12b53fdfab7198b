"""A readable house style for auvctl's figures, applied per figure (no global rc changes)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import matplotlib.pyplot as plt
from cycler import cycler

from .._files import atomic_path

__all__ = ["style", "STYLE", "OKABE_ITO", "THRUSTER_COLORS", "SEQUENTIAL", "DPI", "PAD_IN",
           "save_figure", "plain_log_ticks"]

#: Resolution of every saved raster figure [dots per inch]: sharp at page scale and zoomed.
DPI = 200

#: Margin around what a saved figure draws [in] (10 px at :data:`DPI`).
PAD_IN = 0.05

#: Okabe & Ito's colour-blind-safe palette (Okabe & Ito 2008, "Color Universal Design"),
#: by name. Yellow is light on white: only for fills and markers with an edge.
OKABE_ITO = {
    "blue": "#0072B2",
    "orange": "#E69F00",
    "green": "#009E73",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
    "sky": "#56B4E9",
    "black": "#000000",
    "yellow": "#F0E442",
}

#: Colour map for a colour that encodes a number (perceptually uniform, colour-blind-safe).
SEQUENTIAL = "viridis"

#: rc settings used by every auvctl figure.
STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": DPI,
    "savefig.bbox": "tight",
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "lines.linewidth": 1.4,
    "axes.prop_cycle": cycler(color=list(OKABE_ITO.values())[:7]),
    # Text is shown as written: a scenario or thruster name such as "$5 and $10" is not
    # mathtext (it would render garbled, or fail when the figure is saved). The few labels
    # of ours that are mathematics ask for it (parse_math=True).
    "text.parse_math": False,
}

#: One colour per thruster T1..T10: the Okabe-Ito colours (yellow last, it is light on
#: white), then two greys.
THRUSTER_COLORS = [OKABE_ITO[k] for k in ("blue", "orange", "green", "vermillion", "purple",
                                          "sky", "black", "yellow")] + ["#777777", "#BBBBBB"]


@contextmanager
def style() -> Iterator[None]:
    """Context in which figures get the auvctl style."""
    with plt.rc_context(STYLE):
        yield


def save_figure(fig: plt.Figure | plt.Axes, path_stem: str | Path,
                formats: tuple[str, ...] = ("png", "svg"), dpi: float | None = None) -> list[Path]:
    """Save a figure as ``path_stem.<fmt>`` for each format and close it; return the paths.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or matplotlib.axes.Axes
        The figure, or an axes of it (what the ``*_plot`` functions that take ``ax=`` return).
    path_stem : str or pathlib.Path
        Output path without extension.
    formats : tuple of str, default ("png", "svg")
        File formats.
    dpi : float, optional
        Resolution of raster formats [dots per inch]; default :data:`DPI` (200).
    """
    if not isinstance(fig, plt.Figure):
        fig = fig.get_figure()
    _math_tick_labels(fig)
    paths = []
    for fmt in formats:
        path = Path(f"{path_stem}.{fmt}")
        with atomic_path(path) as tmp:
            # Cropped to what is drawn whether or not the style is active when saving.
            fig.savefig(tmp, format=fmt, dpi=DPI if dpi is None else dpi, bbox_inches="tight",
                        pad_inches=PAD_IN)
        paths.append(path)
    plt.close(fig)
    return paths


def _math_tick_labels(fig: plt.Figure) -> None:
    """Let the tick labels of log axes be mathtext (``10^{-2}``), which the style's
    ``text.parse_math = False`` would show as its source; only the labels matplotlib's
    log formatter writes, on axes drawn with a log scale."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() != "log":
                continue
            with plt.rc_context({"text.parse_math": True}):
                ticks = axis.get_major_ticks() + axis.get_minor_ticks()
            for tick in ticks:
                tick.label1.set_parse_math(True)
                tick.label2.set_parse_math(True)


def plain_log_ticks(axis, lim: tuple[float, float]) -> None:
    """Ticks 1, 2, 5, 10, ... written as plain numbers on a log axis.

    Parameters
    ----------
    axis : matplotlib.axis.Axis
        ``ax.xaxis`` or ``ax.yaxis`` of a log-scaled axes.
    lim : (float, float)
        The axis limits; only ticks inside them are set.
    """
    from matplotlib.ticker import FuncFormatter, NullFormatter

    ticks = [m * 10.0**e for e in range(-3, 4) for m in (1, 2, 5)]
    axis.set_ticks([t for t in ticks if lim[0] <= t <= lim[1]])
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())
