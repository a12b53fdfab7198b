"""Figures of the fault-tolerant strategies: heading profile, the Case 2 sweep, the map."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..envelopes import PaperEnvelope
from ..kinematics import wrap_angle
from ..simulation.result import SimulationResult
from ..success import CROSS_TRACK_M, OUTCOMES, row_outcome
from ._style import THRUSTER_COLORS, style

__all__ = ["heading_profile_plot", "sweep_tradeoff_plot", "sweep_grid_plot",
           "fault_map_plot"]


#: The heading band of the fault-aware strategy's robustness check [rad]
#: (auvctl.studies.fault_tolerance: "settled within 0.08 rad").
_SETTLED_BAND_RAD = 0.08


def heading_profile_plot(runs: Mapping[str, SimulationResult], fault_time: float | None = None,
                         fig: plt.Figure | None = None,
                         commands: Mapping[str, np.ndarray] | None = None) -> plt.Figure:
    """Heading against its command, and the cross-track error, for one or more runs.

    Parameters
    ----------
    runs : mapping of str to SimulationResult
        Label -> run; every run's heading solid, its command dashed.
    fault_time : float, optional
        Time from which the horizontal plane is under-actuated [s] (a vertical line).
    fig : matplotlib.figure.Figure, optional
    commands : mapping of str to (K,) ndarray, optional
        Label -> the strategy's heading command at each sample of that run [rad]
        (:func:`auvctl.success.heading_command`); the run's recorded heading reference
        for a label not in it.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style():
        if fig is None:
            fig = plt.figure(figsize=(8.0, 6.2), layout="constrained")
        ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
        for i, (label, r) in enumerate(runs.items()):
            color = THRUSTER_COLORS[i % len(THRUSTER_COLORS)]
            cmd = (commands or {}).get(label)
            cmd = r.eta_ref[:, 5] if cmd is None else np.asarray(cmd, dtype=float)
            ax1.plot(r.t, np.unwrap(r.eta[:, 5]), color=color, label=f"{label}: heading")
            ax1.plot(r.t, np.unwrap(cmd), color=color, ls="--", lw=1.0,
                     label=f"{label}: command")
            ax2.plot(r.t, wrap_angle(r.eta[:, 5] - cmd), color=color, label=label)
            ax3.plot(r.t, r.cross_track_error(), color=color, label=label)
        for ax in (ax1, ax2, ax3):
            if fault_time is not None:
                ax.axvline(fault_time, color="0.5", lw=0.8, ls=":",
                           label=f"under-actuated from {fault_time:g} s")
        ax1.set_ylabel("heading [rad]")
        ax1.legend(fontsize=7, ncol=2, loc="upper left")
        ax2.set_ylabel("heading - command [rad]")
        ax2.axhspan(-_SETTLED_BAND_RAD, _SETTLED_BAND_RAD, color="#009E73", alpha=0.12, lw=0,
                    label=f"±{_SETTLED_BAND_RAD:g} rad (target once settled)")
        ax2.legend(*[h[-1:] for h in ax2.get_legend_handles_labels()], fontsize=7,
                   loc="lower right")
        ax3.set_ylabel("cross-track [m]")
        ax3.axhline(CROSS_TRACK_M, color="#D55E00", lw=0.8, ls="--",
                    label=f"{CROSS_TRACK_M:g} m (the path criterion)")
        ax3.legend(*[h[-1:] for h in ax3.get_legend_handles_labels()], fontsize=7,
                   loc="upper left")
        ax3.set_xlabel("time [s]")
        fig.align_ylabels()
    return fig


def sweep_tradeoff_plot(rows: Sequence[Mapping], envelope: PaperEnvelope,
                        extra: Sequence[tuple[str, Mapping[str, float], float]] = (),
                        fig: plt.Figure | None = None) -> plt.Figure:
    """Heading error against position error, each relative to the paper's axis ranges.

    One point per setting. The position coordinate is ``max over x, y, z of
    max|e_a| / bound_a`` and the heading one ``max|e_psi| / bound_psi``, with the bounds the
    axis ranges of ``envelope`` (:meth:`~auvctl.envelopes.PaperEnvelope.bound`), so a point
    is inside every panel of the paper's figure exactly when it is inside the unit square.

    Parameters
    ----------
    rows : sequence of mapping
        Campaign rows with ``setting``, ``max_abs_heading_error_rad`` and
        ``max_abs_error_{x,y,z}_m``.
    envelope : PaperEnvelope
        The paper's figure (Fig. 12 for Case 2).
    extra : sequence of (label, mapping, float)
        More points (e.g. the fault-aware strategy), drawn as stars: a label, ``{"x", "y",
        "z"} -> max |error|`` [m] and ``max |heading error|`` [rad].
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    def pos_ratio(err: Mapping[str, float]) -> float:
        return max(err[a] / envelope.bound(a) for a in "xyz")

    psi_b = envelope.bound("psi")
    with style():
        if fig is None:
            fig = plt.figure(figsize=(8.0, 6.6))
        ax = fig.subplots()
        ax.add_patch(plt.Rectangle((1e-2, 1e-3), 1 - 1e-2, 1 - 1e-3, color="#009E73",
                                   alpha=0.12, lw=0))
        ax.plot([1, 1, 1e-2], [1e-3, 1, 1], color="#009E73", lw=1,
                label=f"inside {envelope.figure}'s axis ranges (heading ±{psi_b:g} rad; "
                      + ", ".join(f"{a} ±{envelope.bound(a):g}" for a in "xyz") + " m)")
        for i, r in enumerate(rows):
            err = {a: r[f"max_abs_error_{a}_m"] for a in "xyz"}
            # Colour and marker shape both change from one setting to the next, and the
            # markers are hollow and shrink with the index, so settings on one point stay
            # visible inside each other.
            ax.plot(pos_ratio(err), max(r["max_abs_heading_error_rad"] / psi_b, 1e-3),
                    "osD^v<>P"[(i // 7) % 8], ms=max(14 - 0.6 * i, 4), mfc="none", mew=1.6,
                    color=THRUSTER_COLORS[i % 7], label=r["setting"] or "base")
        for label, err, psi in extra:
            ax.plot(pos_ratio(err), max(psi / psi_b, 1e-3), "*", ms=14, color="k",
                    label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"max |position error| / {envelope.figure} axis range (worst of x, y, z;"
                      " log scale)")
        ax.set_ylabel(f"max |heading error| / {psi_b:g} rad (log scale: ratios over decades)")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
        fig.tight_layout()
    return fig


#: Colour of each outcome of :data:`auvctl.success.OUTCOMES` in the map's last panel
#: (Okabe-Ito: blue pass, orange and sky for the heading, vermillion for the path), and
#: the text colour that reads on it.
_COLOURS = {"pass": "#0072B2", "heading not controlled": "#E69F00",
            "fail: heading": "#56B4E9", "fail: path": "#D55E00",
            "not applicable": "#F0F0F0", "error": "#999999"}
_TEXT_ON = {"pass": "white", "heading not controlled": "black", "fail: heading": "black",
            "fail: path": "white", "not applicable": "black", "error": "black"}
_SHORT = {"pass": "pass", "heading not controlled": "n.c.",
          "fail: heading": "heading", "fail: path": "path", "not applicable": "n.a.",
          "error": "error"}
#: Colour of an outcome the criterion adds later (light grey, black text), until it gets one.
_OTHER = "#DDDDDD"


def fault_map_plot(rows: Sequence[Mapping], strategies: Sequence[str],
                   fig: plt.Figure | None = None, title: str = "") -> plt.Figure:
    """Heat map per fault set and strategy: cross-track, final error, heading, outcome.

    Parameters
    ----------
    rows : sequence of mapping
        Campaign rows with ``fault_set``, ``strategy``, ``max_cross_track_m``,
        ``final_position_error_m``, ``max_heading_deviation_rad``, ``heading_verdict``,
        ``path_kept``, ``success`` (:mod:`auvctl.success`).
    strategies : sequence of str
        Column order.
    fig : matplotlib.figure.Figure, optional
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import ListedColormap

    sets = []
    for r in rows:
        if r["fault_set"] not in sets:
            sets.append(r["fault_set"])
    index = {(r["fault_set"], r["strategy"]): r for r in rows}
    metrics = [("max_cross_track_m", "max cross-track [m]"),
               ("final_position_error_m", "final error [m]"),
               ("max_heading_deviation_rad", "max |heading - its command|\n"
                                             "from 60 s after the fault [rad]")]
    with style():
        if fig is None:
            fig = plt.figure(figsize=(14.0, 0.42 * len(sets) + 3.2))
        axes = fig.subplots(1, 4, sharey=True)
        for ax, (key, label) in zip(axes[:3], metrics, strict=True):
            data = np.full((len(sets), len(strategies)), np.nan)
            uncontrolled = np.zeros(data.shape, bool)
            refused = np.zeros(data.shape, bool)
            for i, fs in enumerate(sets):
                for j, s in enumerate(strategies):
                    r = index.get((fs, s))
                    refused[i, j] = r is not None and r.get("status") == "not applicable"
                    if r is not None and r.get("status") == "ok" and r.get(key) is not None:
                        data[i, j] = r[key]
                        uncontrolled[i, j] = (key == "max_heading_deviation_rad" and
                                              r.get("heading_verdict") == "not controlled")
            shown = np.log10(np.clip(data, 1e-4, None))
            im = ax.imshow(shown, aspect="auto", cmap="viridis", vmin=-4, vmax=1)
            ax.set_title(label + "\n(colour: log scale, 1e-4 to 10)", fontsize=8)
            for (i, j), v in np.ndenumerate(data):
                if (sets[i], strategies[j]) not in index:
                    text = "not run"  # the campaign does not fly this strategy
                else:
                    # Below 0.01 (m or rad) every threshold of the criterion is met: the
                    # digits would only crowd the cell.
                    text = "--" if np.isnan(v) else (f"{v:.2g}" if v >= 0.01 else "<0.01")
                if uncontrolled[i, j]:
                    text = "n.c."
                if refused[i, j]:
                    text = "n.a."
                # dark text on viridis' light end and on the blank of a missing value
                ax.text(j, i, text, ha="center", va="center", fontsize=8, in_layout=False,
                        color="w" if shown[i, j] <= -1.0 else "k")  # black on light cells, blank
        # One colour scale for the three metric panels (same map and limits).
        bar = fig.colorbar(im, ax=axes[2], fraction=0.08, pad=0.03)
        bar.set_ticks(range(-4, 2), labels=["1e-4", "1e-3", "0.01", "0.1", "1", "10"])
        bar.set_label("value of the three metric panels (m or rad; log scale)", fontsize=8)
        bar.ax.tick_params(labelsize=8)
        labels = list(OUTCOMES)
        code = np.full((len(sets), len(strategies)), np.nan)
        for i, fs in enumerate(sets):
            for j, s in enumerate(strategies):
                r = index.get((fs, s))
                if r is not None:
                    code[i, j] = labels.index(row_outcome(r))
        axes[3].imshow(code, aspect="auto", vmin=-0.5, vmax=len(labels) - 0.5,
                       cmap=ListedColormap([_COLOURS.get(k, _OTHER) for k in labels]))
        axes[3].set_title("outcome (auvctl.success)\nn.c.: heading not controlled\n"
                          "n.a.: strategy not applicable", fontsize=8)
        for (i, j), v in np.ndenumerate(code):
            if np.isnan(v):
                axes[3].text(j, i, "not run", ha="center", va="center", fontsize=8,
                             in_layout=False)
                continue
            k = labels[int(v)]
            axes[3].text(j, i, _SHORT.get(k, k), ha="center", va="center", fontsize=8,
                         color=_TEXT_ON.get(k, "black"), in_layout=False)
        for ax in axes:
            ax.set_xticks(range(len(strategies)))
            ax.set_xticklabels(strategies, rotation=40, ha="right", fontsize=8)
            ax.grid(False)
        axes[0].set_yticks(range(len(sets)))
        axes[0].set_yticklabels(sets, fontsize=8)
        top = 1.0
        if title:
            # tight_layout leaves the title a strip a fixed fraction of the figure high, which
            # on a tall map is thinner than the title: the title then sat on the three-line
            # panel titles. A strip of 0.12 in more keeps them apart at every height.
            top = 1.0 - 0.12 / fig.get_figheight()
            fig.suptitle(title, fontsize=10)
        fig.tight_layout(rect=(0.0, 0.0, 1.0, top))
    return fig


def sweep_grid_plot(axes: Sequence[Sequence[str]], ratios: Mapping[tuple[str, str], float],
                    fig: plt.Figure | None = None, title: str = "") -> plt.Figure:
    """The grid sweep against an envelope: one heat map per reference motion and error
    measure, rows the combinations of the second and third axes, columns the fourth.

    Parameters
    ----------
    axes : sequence of sequence of str
        Labels of the four axes of the grid (reference motion, v_max, w_max, yaw weight);
        a run's setting label is one of each, joined by ``", "``.
    ratios : mapping
        ``{(setting label, measure): worst ratio of max |error| to the axis range}`` [-]
        with measure ``"point"`` or ``"path"``; a missing key is drawn blank.
    fig : matplotlib.figure.Figure, optional
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import TwoSlopeNorm

    refs, vms, wms, yws = (list(a) for a in axes)
    measures = ("point", "path")
    rows = [(v, w) for v in vms for w in wms]

    def value(label: str) -> str:  # "v_max 0.1" -> "0.1": the axis label names the setting
        return label.rsplit(" ", 1)[-1]

    found = [v for v in ratios.values() if np.isfinite(v) and v > 0]
    # Diverging and colour-blind-safe (blue inside the range, red outside), white at a
    # ratio of 1; the scale spans the ratios found (at least 0.1 to 10), log10.
    lo = min(-1.0, np.floor(np.log10(min(found)))) if found else -1.0
    hi = max(1.0, np.ceil(np.log10(max(found)) * 2) / 2) if found else 1.0
    norm = TwoSlopeNorm(vmin=lo, vcenter=0.0, vmax=hi)
    cmap = plt.get_cmap("RdBu_r")
    with style():
        if fig is None:
            fig = plt.figure(figsize=(10.0, 0.36 * len(rows) * len(refs) + 2.4),
                             layout="constrained")
        grid = fig.subplots(len(refs), len(measures), squeeze=False, sharex=True,
                            sharey=True)
        im = None
        for a, ref in enumerate(refs):
            for b, measure in enumerate(measures):
                ax = grid[a][b]
                data = np.full((len(rows), len(yws)), np.nan)
                for i, (v, w) in enumerate(rows):
                    for j, y in enumerate(yws):
                        data[i, j] = ratios.get((", ".join((ref, v, w, y)), measure), np.nan)
                shown = np.log10(np.clip(data, 10.0**lo, 10.0**hi))
                im = ax.imshow(shown, aspect="auto", cmap=cmap, norm=norm)
                for (i, j), val in np.ndenumerate(data):
                    if np.isnan(val):
                        continue
                    dark = abs(float(norm(shown[i, j])) - 0.5) > 0.3  # deep blue or red
                    inside = val <= 1.0
                    ax.text(j, i, f"{val:.2g}" + (" inside" if inside else ""), ha="center",
                            va="center", fontsize=8, color="white" if dark else "black",
                            fontweight="bold" if inside else "normal")
                ax.set_title(f"{ref}; error from the "
                             f"{'reference point' if measure == 'point' else 'path'}",
                             fontsize=9)
                ax.set_xticks(range(len(yws)))
                ax.set_xticklabels([value(y) for y in yws], fontsize=8)
                if a == len(refs) - 1:
                    ax.set_xlabel("allocation weight of the yaw residual [-]", fontsize=8)
                ax.set_yticks(range(len(rows)))
                ax.set_yticklabels([f"{value(v)}, {value(w)}" for v, w in rows], fontsize=8)
                ax.grid(False)
        if im is not None:
            cb = fig.colorbar(im, ax=grid, shrink=0.6)
            cb.set_label("max |error| / axis range [-]\nworst of x, y, z, heading "
                         "(log scale; <= 1: inside)", fontsize=9)
            ticks = [t for t in (-2, -1, 0, 1, 2, 3) if lo <= t <= hi]
            cb.set_ticks(ticks)
            cb.set_ticklabels([f"{10.0**t:g}" for t in ticks])
        fig.supylabel("v_max [m/s], w_max [rad/s]", fontsize=9)
        if title:
            fig.suptitle(title, fontsize=10)
    return fig
