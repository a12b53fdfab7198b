"""Figures of the linear analysis (:mod:`auvctl.linear`): time constants, step overlays,
Bode diagrams, pole maps and margin sweeps.

Every function draws on the figure or axes it is given (or a new one) inside the auvctl
style and returns it; none calls ``plt.show()``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import control as ct
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

from ..linear.thruster import StepComparison
from ..tables import Table
from ._style import THRUSTER_COLORS, style

__all__ = [
    "thruster_time_constant_plot",
    "step_comparison_plot",
    "step_panels_plot",
    "bode_magnitude_phase_plot",
    "pole_map_plot",
    "margin_sweep_plot",
]

_COLORS = THRUSTER_COLORS


def thruster_time_constant_plot(table: Table, fig: plt.Figure | None = None) -> plt.Figure:
    """Thruster time constant and small-signal gains against the operating voltage.

    Top: the time constant from the analytic formula (line), the eigenvalue (circles) and
    ``control.step_info`` (crosses, rise-time and settling-time estimates). Bottom: the
    steady-state gains dn/dV and dT/dV.

    Parameters
    ----------
    table : Table
        From :func:`auvctl.linear.thruster.thruster_time_constant_table`.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on; a new 7 x 5.5 in figure if omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    V = np.array(table.column("V0_V"))
    with style():
        if fig is None:
            fig = plt.figure(figsize=(7.0, 5.5), layout="constrained")
        ax_t, ax_g = fig.subplots(2, 1, sharex=True)
        ax_t.plot(V, 1e3 * np.array(table.column("tau_formula_s")), color="k",
                  label="formula 2πJp / (2πKm²/Ra + 2Qnn|n0|)")
        ax_t.plot(V, 1e3 * np.array(table.column("tau_eig_s")), "o", mfc="none",
                  color="#0072B2", label="-1 / eigenvalue (control.linearize)")
        ax_t.plot(V, 1e3 * np.array(table.column("tau_rise_s")), "x", color="#D55E00",
                  label="step_info rise time / ln 9")
        ax_t.plot(V, 1e3 * np.array(table.column("tau_settle_s")), "+", color="#009E73",
                  ms=9, label="step_info settling time / ln 50")
        ax_t.set_ylabel("time constant τ [ms]")
        ax_t.legend(fontsize=8, loc="lower center")
        ax_t.set_title("Linearised thruster V → n about the operating voltage")
        ax_g.plot(V, table.column("dn_dV_rps_per_V"), color="#0072B2",
                  label="dn/dV [rps/V]")
        ax_g.set_ylabel("dn/dV [rps/V]", color="#0072B2")
        ax_g.set_ylim(0, 1.1 * max(table.column("dn_dV_rps_per_V")) or 1.0)
        ax2 = ax_g.twinx()
        ax2.plot(V, table.column("dT_dV_N_per_V"), color="#D55E00", label="dT/dV [N/V]")
        ax2.set_ylabel("dT/dV [N/V]", color="#D55E00")
        ax2.set_ylim(0, 1.1 * max(table.column("dT_dV_N_per_V")) or 1.0)
        ax2.grid(False)
        ax2.spines["right"].set_visible(True)
        ax_g.annotate("dT/dV = 0 at V0 = 0\n(T = Tnn|n|n)", xy=(0, 0), xytext=(0.2, 0.15),
                      textcoords="axes fraction", fontsize=8,
                      arrowprops={"arrowstyle": "->", "color": "0.4"})
        ax_g.set_xlabel("operating voltage V0 [V]")
    return fig


def step_comparison_plot(
    comparisons: Sequence[StepComparison], outputs: Sequence[int] | None = None,
    normalize: bool = True, fig: plt.Figure | None = None, title: str | None = None,
    labels: Sequence[str] | None = None,
) -> plt.Figure:
    """Overlay nonlinear (solid) and linear (dashed) small-step responses, one panel per
    output, every comparison in every panel.

    Parameters
    ----------
    comparisons : sequence of StepComparison
        One per operating point (or step); all must share the output names.
    outputs : sequence of int, optional
        Indices of the outputs to show, one panel each; default all.
    normalize : bool, default True
        Divide each response by the peak of its nonlinear response, so that curves from
        different operating points share an axis and the 2 % band is readable.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on.
    title : str, optional
        Figure title.
    labels : sequence of str, optional
        Legend label per comparison; default their ``label``.

    Returns
    -------
    matplotlib.figure.Figure
        Each panel has a strip below it with the difference linear - nonlinear (in % of
        the peak when normalised, with the +-2 % band shaded).
    """
    outputs = list(range(len(comparisons[0].outputs))) if outputs is None else list(outputs)
    labels = [c.label for c in comparisons] if labels is None else list(labels)
    panels = [(comparisons[0].outputs[k], [(c, k, lab) for c, lab in
                                           zip(comparisons, labels, strict=True)])
              for k in outputs]
    return step_panels_plot(panels, normalize=normalize, fig=fig, title=title)


def step_panels_plot(
    panels: Sequence[tuple[str, Sequence[tuple[StepComparison, int, str]]]],
    normalize: bool = True, fig: plt.Figure | None = None, title: str | None = None,
    ncols: int = 1,
) -> plt.Figure:
    """Nonlinear (solid) against linear (dashed) step responses, panels chosen freely.

    Parameters
    ----------
    panels : sequence of (str, sequence of (StepComparison, int, str))
        Per panel: its title and the curves, each a comparison, the index of the output
        to draw and a legend label.
    normalize : bool, default True
        Divide each curve by the peak of its nonlinear response.
    fig : matplotlib.figure.Figure, optional
    title : str, optional
        Figure title.
    ncols : int, default 1
        Panel columns.

    Returns
    -------
    matplotlib.figure.Figure
    """
    nrows = int(np.ceil(len(panels) / ncols))
    with style():
        if fig is None:
            fig = plt.figure(figsize=(7.0 if ncols == 1 else 10.0, 1.2 + 2.6 * nrows),
                             layout="constrained")
        grid = fig.add_gridspec(2 * nrows, ncols, height_ratios=[3, 1.3] * nrows)
        for p, (panel_title, curves) in enumerate(panels):
            r, c0 = divmod(p, ncols)
            ax = fig.add_subplot(grid[2 * r, c0])
            ax_e = fig.add_subplot(grid[2 * r + 1, c0], sharex=ax)
            ax.tick_params(labelbottom=False)
            worst = 0.0
            name = curves[0][0].outputs[curves[0][1]]
            for c, (cmp, k, lab) in enumerate(curves):
                peak = float(np.max(np.abs(cmp.nonlinear[k]))) if normalize else 1.0
                peak = peak if peak > 0 else 1.0
                color = _COLORS[c % len(_COLORS)]
                ax.plot(cmp.t, cmp.nonlinear[k] / peak, color=color, label=lab)
                ax.plot(cmp.t, cmp.linear[k] / peak, "--", color="k", lw=0.9,
                        label="linear (dashed)" if c == 0 else None)
                err = (cmp.linear[k] - cmp.nonlinear[k]) / peak
                err = 100 * err if normalize else err
                worst = max(worst, float(np.max(np.abs(err))))
                ax_e.plot(cmp.t, err, color=color)
            sym = name.split(" [")[0]
            unit = name.split("[")[-1].rstrip("]") if "[" in name else ""
            ax.set_ylabel(f"Δ{sym} / peak [-]" if normalize else f"Δ{sym} [{unit}]")
            ax.set_title(panel_title, fontsize=9)
            if normalize:
                ax_e.axhspan(-2, 2, color="0.88", zorder=0, label="±2 %")
                ax_e.set_ylabel("lin − nonlin\n[% of peak]", fontsize=8)
                lim = max(2.5, 1.15 * worst)
                ax_e.set_ylim(-lim, lim)
            else:
                ax_e.set_ylabel(f"lin − nonlin\n[{unit}]", fontsize=8)
            if r == nrows - 1 or p + ncols >= len(panels):
                ax_e.set_xlabel("time t [s]")
            labels_here = [lab for _, _, lab in curves]
            if p == 0 or labels_here != [lab for _, _, lab in panels[p - 1][1]]:
                if len(curves) > 4:  # many curves: legend beside the panel
                    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
                else:
                    ax.legend(fontsize=7, loc="best")
        if title:
            fig.suptitle(title)
    return fig


#: Line styles of successive Bode curves, so curves on top of each other stay apart.
_BODE_LINES = ("-", "--", "-.", ":")


def bode_magnitude_phase_plot(
    systems: Mapping[str, ct.LTI], omega: ArrayLike | None = None,
    units: str = "", fig: plt.Figure | None = None, title: str | None = None,
    styles: Mapping[str, str] | None = None,
) -> plt.Figure:
    """Bode diagram (magnitude in dB of the given unit, phase in degrees) of SISO systems.

    Parameters
    ----------
    systems : mapping of str to control.LTI
        Legend label -> SISO system (continuous or discrete).
    omega : array_like, optional
        Frequencies [rad/s]; default 1e-3 .. 1e3 rad/s.
    units : str
        Unit of the magnitude (e.g. ``"rps/V"``), shown in the axis label.
    fig : matplotlib.figure.Figure, optional
    title : str, optional
    styles : mapping of str to str, optional
        Matplotlib format string per label. Curves without one get solid, dashed,
        dash-dotted and dotted lines in turn, each drawn narrower than the one before, so a
        curve that lies on another (e.g. phases that differ by a degree) stays visible.

    Returns
    -------
    matplotlib.figure.Figure
    """
    omega = np.logspace(-3, 3, 800) if omega is None else np.asarray(omega, dtype=float)
    styles = styles or {}
    with style():
        if fig is None:
            fig = plt.figure(figsize=(7.0, 5.0), layout="constrained")
        ax_m, ax_p = fig.subplots(2, 1, sharex=True)
        for c, (label, sys) in enumerate(systems.items()):
            w = omega if not sys.isdtime(strict=True) else omega[omega <= np.pi / sys.dt]
            H = np.asarray(ct.frequency_response(sys, w).complex).ravel()
            fmt = styles.get(label, _BODE_LINES[c % len(_BODE_LINES)])
            color = _COLORS[c % len(_COLORS)]
            lw = max(2.8 - 0.5 * c, 1.0)
            mag = 20 * np.log10(np.maximum(np.abs(H), 1e-300))
            ax_m.semilogx(w, mag, fmt, color=color, lw=lw, label=label)
            ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(H))), fmt, color=color, lw=lw)
        ax_m.set_ylabel(f"magnitude [dB{' re 1 ' + units if units else ''}]")
        ax_p.set_ylabel("phase [deg]")
        ax_p.set_xlabel("frequency ω [rad/s] (log scale, as a Bode plot)")
        ax_m.legend(fontsize=8)
        if title:
            ax_m.set_title(title)
    return fig


def pole_map_plot(
    poles: Mapping[str, ArrayLike], ax: plt.Axes | None = None, title: str | None = None,
    xlim: tuple[float, float] | None = None, ylim: tuple[float, float] | None = None,
    markers: Sequence[str] = ("o", "x", "s", "^", "+", "D", "v", "*"),
) -> plt.Axes:
    """Poles in the complex s-plane, one marker per set.

    Parameters
    ----------
    poles : mapping of str to array_like
        Legend label -> poles [1/s].
    ax : matplotlib.axes.Axes, optional
    title : str, optional
    xlim, ylim : tuple of float, optional
        Axis limits [1/s].
    markers : sequence of str
        Marker per set.

    Returns
    -------
    matplotlib.axes.Axes
    """
    with style():
        if ax is None:
            _, ax = plt.subplots(figsize=(7.0, 4.5), layout="constrained")
        for c, (label, p) in enumerate(poles.items()):
            p = np.asarray(p, dtype=complex)
            filled = markers[c % len(markers)] not in ("x", "+")
            ax.plot(p.real, p.imag, markers[c % len(markers)], ls="none",
                    color=_COLORS[c % len(_COLORS)], mfc="none" if filled else None,
                    ms=7, label=label)
        ax.axvline(0, color="0.3", lw=0.8)
        ax.axhline(0, color="0.3", lw=0.8)
        ax.set_xlabel("real part [1/s]")
        ax.set_ylabel("imaginary part [rad/s]")
        if xlim:
            ax.set_xlim(*xlim)
        if ylim:
            ax.set_ylim(*ylim)
        ax.legend(fontsize=8)
        if title:
            ax.set_title(title)
    return ax


def margin_sweep_plot(table: Table, fig: plt.Figure | None = None,
                      title: str | None = None) -> plt.Figure:
    """Phase and gain margins against the control period: one column per DOF, one line per
    thruster-lag scale.

    Parameters
    ----------
    table : Table
        From :func:`auvctl.linear.loop_tables.margin_sweep_table`. Continuous control
        (``period_s = 0``) is drawn as a triangle at the left edge of the phase panel; its
        gain margin is infinite.
    fig : matplotlib.figure.Figure, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    rec = table.records()
    dofs = list(dict.fromkeys(r["dof"] for r in rec))
    lags = sorted(set(r["lag_scale"] for r in rec))
    with style():
        if fig is None:
            fig = plt.figure(figsize=(11.0, 5.2), layout="constrained")
        axes = fig.subplots(2, len(dofs), sharex=True, sharey="row", squeeze=False)
        for i, dof in enumerate(dofs):
            ax_p, ax_g = axes[0, i], axes[1, i]
            for j, s in enumerate(lags):
                rows = [r for r in rec if r["dof"] == dof and r["lag_scale"] == s]
                sampled = [r for r in rows if r["period_s"] > 0]
                h = np.array([r["period_s"] for r in sampled])
                pm = np.array([r["phase_margin_deg"] for r in sampled], dtype=float)
                gm = np.array([np.nan if r["gain_margin_dB"] is None else r["gain_margin_dB"]
                               for r in sampled], dtype=float)
                color = _COLORS[j % len(_COLORS)]
                label = "no thruster lag" if s == 0 else f"thruster lag × {s:g}"
                ax_p.semilogx(h, pm, "o-", ms=3, color=color, label=label)
                ax_g.semilogx(h, gm, "o-", ms=3, color=color)
                cont = [r for r in rows if r["period_s"] == 0]
                if cont and h.size:
                    ax_p.plot([h.min() * 0.6], [cont[0]["phase_margin_deg"]], marker="<",
                              color=color, ls="none")
            ax_p.set_title(dof)
        # One label under the row (five panel-wide labels run into each other).
        fig.supxlabel("control period h [s] (log scale)", fontsize=10)
        axes[0, 0].set_ylabel("phase margin [deg]")
        axes[1, 0].set_ylabel("gain margin [dB]")
        axes[0, -1].legend(fontsize=7, loc="lower left")
        fig.suptitle((title or "Margins at the plant input against the control period "
                               "(zero-order hold)") + "; ◀ continuous control")
    return fig


def curves_plot(
    t: ArrayLike, curves: Mapping[str, tuple[ArrayLike, str]], xlabel: str, ylabel: str,
    ax: plt.Axes | None = None, title: str | None = None,
) -> plt.Axes:
    """A few labelled curves against time on one axes (for small explanatory figures).

    Parameters
    ----------
    t : array_like
        Abscissa, usually time [s].
    curves : mapping of str to (array_like, str)
        Legend label -> (values, matplotlib format string).
    xlabel, ylabel : str
        Axis labels with units.
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    with style():
        if ax is None:
            _, ax = plt.subplots(figsize=(7.0, 3.8), layout="constrained")
        for c, (label, (y, fmt)) in enumerate(curves.items()):
            ax.plot(t, y, fmt, color=_COLORS[c % len(_COLORS)], label=label)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
        if title:
            ax.set_title(title, fontsize=10)
    return ax


__all__ += ["curves_plot"]


def pole_map_zoom_plot(
    poles: Mapping[str, ArrayLike], zoom: tuple[tuple[float, float], tuple[float, float]],
    title: str | None = None, fig: plt.Figure | None = None,
) -> plt.Figure:
    """Two pole maps side by side: all poles, and a zoom on the slow ones.

    Parameters
    ----------
    poles : mapping of str to array_like
        Legend label -> poles [1/s].
    zoom : ((float, float), (float, float))
        ``(xlim, ylim)`` of the right-hand panel [1/s].
    title : str, optional
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style():
        if fig is None:
            fig = plt.figure(figsize=(10.0, 4.2), layout="constrained")
        ax_all, ax_zoom = fig.subplots(1, 2)
        pole_map_plot(poles, ax=ax_all, title="all poles")
        pole_map_plot(poles, ax=ax_zoom, title="zoom on the slow poles", xlim=zoom[0],
                      ylim=zoom[1])
        ax_zoom.get_legend().remove()
        if title:
            fig.suptitle(title)
    return fig


__all__ += ["pole_map_zoom_plot"]
