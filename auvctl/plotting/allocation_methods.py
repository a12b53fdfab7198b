"""Figures of the allocation-method comparison (drawing only; the numbers come from
:mod:`auvctl.allocation_analysis.comparison`)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..allocation import ALLOCATOR_NAMES
from ..allocation_analysis.comparison import MethodComparison
from ._style import THRUSTER_COLORS, style

__all__ = ["met_share_plot", "cost_accuracy_plot"]


def _methods_and_healths(c: MethodComparison) -> tuple[list[str], list[str]]:
    methods: list[str] = []
    healths: list[str] = []
    for h, m in c.met:
        if m not in methods:
            methods.append(m)
        if h not in healths:
            healths.append(h)
    return methods, healths


def met_share_plot(c: MethodComparison, ax: Axes | None = None, title: str = "") -> Axes:
    """Heat map of the met share (Bodson's measure) per method and health state.

    Parameters
    ----------
    c : MethodComparison
        Output of :func:`~auvctl.allocation_analysis.comparison.compare_methods`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure if omitted.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    methods, healths = _methods_and_healths(c)
    M = np.array([[c.met[(h, m)] for h in healths] for m in methods])
    with style():
        if ax is None:
            _, ax = plt.subplots(figsize=(max(5.5, 1.0 + 0.62 * len(healths)),
                                          0.9 + 0.33 * len(methods)),
                                 layout="constrained")
        im = ax.imshow(100 * M, cmap="viridis", vmin=0, vmax=100, aspect="auto")
        for i in range(len(methods)):
            for j in range(len(healths)):
                ax.text(j, i, f"{100 * M[i, j]:.0f}", ha="center", va="center", fontsize=7,
                        color="white" if M[i, j] < 0.6 else "black")
        ax.set_xticks(range(len(healths)), [h.replace(" failed", "") for h in healths],
                      rotation=45, ha="right", fontsize=8)
        ax.set_yticks(range(len(methods)), methods, fontsize=8)
        ax.set_xlabel("failed thrusters")
        ax.figure.colorbar(im, ax=ax, label="demands met exactly [% of attainable set]")
        ax.set_title(title or "Share of the attainable set met exactly", fontsize=10)
    return ax


def cost_accuracy_plot(comparisons: dict[str, MethodComparison], fig: Figure | None = None
                       ) -> Figure:
    """Time per call against met share, one panel per vehicle, one marker per method (means
    over the health states); each label gives the mean direction error outside the set.

    Parameters
    ----------
    comparisons : dict of str to MethodComparison
        One comparison per vehicle name.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on (one axes per vehicle is added); a new figure if omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style():
        if fig is None:
            fig = plt.figure(figsize=(5.2 * len(comparisons), 4.6), layout="constrained")
        axes = fig.subplots(1, len(comparisons), squeeze=False)[0]
        for ax, (vehicle, c) in zip(axes, comparisons.items(), strict=True):
            methods, healths = _methods_and_healths(c)
            pts = []
            for m in methods:
                us = float(np.mean([c.us_per_call[(h, m)] for h in healths]))
                met = 100 * float(np.mean([c.met[(h, m)] for h in healths]))
                ang = float(np.mean([c.direction_error[(h, m)] for h in healths]))
                colour = THRUSTER_COLORS[ALLOCATOR_NAMES.index(m) % len(THRUSTER_COLORS)]
                ax.scatter(us, met, color=colour, s=40, edgecolor="k", linewidth=0.4, zorder=3)
                pts.append((met, us, m, ang))
            # Methods with the same met share sit on one line (every sample met, or the
            # pseudo-inverse family on the same misses): their labels go in a column just
            # right of the panel, above the 100 % line or below a lower one, each with a
            # straight leader to its marker. The cheapest method's label is the farthest
            # from its line: two leaders from one line to one column then never cross
            # (the one from further left ends further out), and no leader crosses a label
            # (all labels start where the leaders end). A method alone on its line is
            # labelled beside it.
            rows: list[list[tuple[float, float, str, float]]] = []
            for p in sorted(pts):
                if rows and p[0] - rows[-1][0][0] < 1.0:
                    rows[-1].append(p)
                else:
                    rows.append([p])
            ax.set_xscale("log")
            n_top = sum(len(row) for row in rows if len(row) > 1 and row[0][0] >= 99.5)
            for row in rows:
                row.sort(key=lambda p: p[1])
                up = row[0][0] >= 99.5
                n = len(row)
                for k, (met, us, m, ang) in enumerate(row):
                    text = f"{m} ({ang:.0f} deg)"
                    if n == 1:
                        ax.annotate(text, (us, met), fontsize=7, xytext=(6, -3),
                                    textcoords="offset points")
                        continue
                    y = 106 + 6 * (n - 1 - k) if up else met - 8 - 6 * (n - 1 - k)
                    ax.annotate(text, (us, met), xytext=(1.02, y),
                                textcoords=("axes fraction", "data"), fontsize=7,
                                ha="left", va="center", annotation_clip=False,
                                arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.55",
                                            "shrinkA": 1, "shrinkB": 3})
            ax.set_xlabel("time per call [µs] (log scale)")
            ax.set_ylabel("demands met exactly [% of attainable set]")
            ax.set_ylim(-5, 112 + 6 * n_top)
            ax.set_yticks(range(0, 101, 20))
            ax.axhline(100, color="0.8", lw=0.6, zorder=1)
            ax.set_title(f"{vehicle}: mean over {len(healths)} health states", fontsize=10)
        fig.suptitle("Cost against accuracy; in brackets the mean direction error outside "
                     "the set", fontsize=10)
    return fig
