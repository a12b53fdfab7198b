"""Figures of closed-loop runs in the paper's style (Figs. 7-12).

- :func:`path_plot`: the 3-D path against the reference (paper Figs. 7 and 10);
- :func:`plan_plot`: the same path seen from above, with the vehicle's heading marked;
- :func:`thrust_plot`: each thruster's force against time (Figs. 8 and 11);
- :func:`error_plot`: the tracking error of each degree of freedom (Figs. 9 and 12);
- :func:`error_comparison_plot`: the same errors for several runs on shared axes.

Fault times are marked on every time axis (and as points on the path). Depth is drawn
downwards (NED ``z`` positive down), angles in radians as in the paper's figures.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np

from ..faults import FaultRecord
from ..simulation.result import SimulationResult
from ._style import THRUSTER_COLORS, style

__all__ = ["path_plot", "plan_plot", "thrust_plot", "pwm_plot", "error_plot",
           "error_comparison_plot"]

_DOF_LABELS = (
    ("x error [m]", "m"), ("y error [m]", "m"), ("z error [m]", "m"),
    (r"roll $\phi$ [rad]", "rad"), (r"pitch error $\theta - \theta_r$ [rad]", "rad"),
    (r"heading error $\psi - \psi_r$ [rad]", "rad"),
)


def _plotted_error(result: SimulationResult) -> np.ndarray:
    """``result.error()`` with the heading error unwrapped (no jumps of 2 pi in plots)."""
    e = result.error()
    e[:, 5] = np.unwrap(e[:, 5])
    return e


def _title(result: SimulationResult) -> str:
    name = result.metadata.get("scenario") or "simulation"
    return f"{name} ({result.allocator or '?'} allocation)"


def _fault_label(fault: FaultRecord) -> str:
    return f"{fault.thruster} {fault.kind} at {fault.time:g} s"


def _mark_faults(ax: plt.Axes, result: SimulationResult, label: bool = False) -> None:
    for i, fault in enumerate(result.faults):
        # Darker and wider than the grid, which a fault time often falls on.
        ax.axvline(fault.time, color="0.15", lw=1.2, ls=(0, (2, 2)), zorder=2.5, gid="fault",
                   label=("fault" if i == 0 else None) if label else None)
        delay = fault.detection_delay
        if delay:
            ax.axvline(fault.time + delay, color="0.55", lw=0.9, ls="-.",
                       label=("detected" if i == 0 else None) if label else None)


def _annotate_faults(ax: plt.Axes, result: SimulationResult) -> None:
    """Name each fault at the top of ``ax`` next to its line."""
    for fault in result.faults:
        ax.annotate(_fault_label(fault), xy=(fault.time, 1.0),
                    xycoords=("data", "axes fraction"), xytext=(3, -2),
                    textcoords="offset points", ha="left", va="top", fontsize=7.5,
                    color="0.25", rotation=90)


def path_plot(result: SimulationResult, ax: plt.Axes | None = None) -> plt.Axes:
    """The vehicle's 3-D path against the reference (paper Figs. 7 and 10).

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    ax : matplotlib 3-D axes, optional
        Axes to draw on (``projection="3d"``); a new 6.5 x 5.5 in figure if omitted.

    Returns
    -------
    matplotlib 3-D axes
    """
    with style():
        if ax is None:
            fig = plt.figure(figsize=(6.5, 5.5), layout="constrained")
            ax = fig.add_subplot(projection="3d")
        ref = result.eta_ref[:, :3]
        pos = result.eta[:, :3]
        ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], color="0.35", ls="--", lw=1.2,
                label="reference")
        ax.plot(pos[:, 0], pos[:, 1], pos[:, 2], color="#0072B2", lw=1.6, label="vehicle")
        wp = result.waypoints
        if wp.size:
            ax.scatter(wp[:, 0], wp[:, 1], wp[:, 2], color="0.35", s=14, depthshade=False,
                       label="waypoints")
        ax.scatter(*pos[0], color="#009E73", s=36, marker="o", depthshade=False,
                   label="start")
        ax.scatter(*pos[-1], color="#D55E00", s=36, marker="s", depthshade=False, label="end")
        for i, fault in enumerate(result.faults):
            k = int(np.searchsorted(result.t, fault.time))
            k = min(k, len(result.t) - 1)
            ax.scatter(*pos[k], color="black", marker="x", s=50, depthshade=False,
                       label="faults" if i == 0 else None)
            ax.text(*pos[k], f"  {fault.thruster} ({fault.time:g} s)", fontsize=8)
        ax.set_xlabel("x (north) [m]")
        ax.set_ylabel("y (east) [m]")
        ax.set_zlabel("z (down) [m]")
        zlo, zhi = min(pos[:, 2].min(), ref[:, 2].min()), max(pos[:, 2].max(), ref[:, 2].max())
        pad = 0.05 * max(zhi - zlo, 1e-3)
        ax.set_zlim(zhi + pad, zlo - pad)   # depth increases downwards
        ax.view_init(elev=22, azim=-125)
        ax.legend(loc="upper left", fontsize=8, ncols=2)
        ax.set_title("Path: vehicle against reference\n" + _title(result), fontsize=10)
    return ax


def plan_plot(result: SimulationResult, ax: plt.Axes | None = None,
              n_marks: int = 24) -> plt.Axes:
    """The path seen from above (north up, east right) with heading marks.

    A 3-D view cannot show where the vehicle points; this one can. Arrows along the
    vehicle's track show its heading ``psi`` (the direction of the body x axis) at
    ``n_marks`` evenly spaced times, each coloured by time, so a turn after a fault is seen
    where it happens. Fault points are marked as in :func:`path_plot`.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new 6.5 x 5.5 in figure if omitted.
    n_marks : int, default 24
        Number of heading arrows.

    Returns
    -------
    matplotlib.axes.Axes
    """
    with style():
        if ax is None:
            _, ax = plt.subplots(figsize=(6.5, 5.5), layout="constrained")
        ref, pos = result.eta_ref[:, :2], result.eta[:, :2]
        # North (x) up and east (y) right: plot (y, x).
        ax.plot(ref[:, 1], ref[:, 0], color="0.35", ls="--", lw=1.2, label="reference")
        ax.plot(pos[:, 1], pos[:, 0], color="#0072B2", lw=1.6, label="vehicle")
        wp = result.waypoints
        if wp.size:
            ax.plot(wp[:, 1], wp[:, 0], "o", color="0.35", ms=4, label="waypoints")
        span = max(float(np.ptp(pos[:, 0])), float(np.ptp(pos[:, 1])),
                   float(np.ptp(ref[:, 0])), float(np.ptp(ref[:, 1])), 1.0)
        k = np.linspace(0, len(result.t) - 1, n_marks).round().astype(int)
        psi = result.eta[k, 5]
        arrows = ax.quiver(pos[k, 1], pos[k, 0], np.sin(psi), np.cos(psi), result.t[k],
                           cmap="viridis", angles="xy", scale_units="xy",
                           scale=1.0 / (0.07 * span), width=0.005, zorder=3)
        plt.colorbar(arrows, ax=ax, label="time t [s] (arrow: heading)", shrink=0.8)
        for i, fault in enumerate(result.faults):
            j = min(int(np.searchsorted(result.t, fault.time)), len(result.t) - 1)
            ax.plot(pos[j, 1], pos[j, 0], "x", color="black", ms=8, mew=1.8,
                    label="faults" if i == 0 else None)
            ax.annotate(f"{fault.thruster} ({fault.time:g} s)", (pos[j, 1], pos[j, 0]),
                        xytext=(6, 4), textcoords="offset points", fontsize=8)
        ax.plot(*pos[0, ::-1], "o", color="#009E73", ms=6, label="start")
        ax.plot(*pos[-1, ::-1], "s", color="#D55E00", ms=6, label="end")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("y (east) [m]")
        ax.set_ylabel("x (north) [m]")
        ax.legend(loc="best", fontsize=8)
        ax.set_title("Plan view with heading: " + _title(result), fontsize=10)
    return ax


def thrust_plot(result: SimulationResult, fig: plt.Figure | None = None) -> plt.Figure:
    """Each thruster's delivered force against time (paper Figs. 8 and 11).

    One panel per thruster, all on one thrust scale; the commanded thrust is drawn as a thin
    black line over the (wide, coloured) delivered one, the allocator's healthy bounds (the
    voltage limit's, within a capped thruster's ``thrust_min_N``/``thrust_max_N``: both
    sides, so asymmetric where capped) dashed grey, intervals where the allocator put the
    thruster at a bound shaded, and fault times dotted. A failed thruster's panel is hatched
    from its fault on and its title says so, so a fault stays visible where the thrust was
    already zero.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on; a new one (7.5 x 7 in) if omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = result.thruster_names
    m = len(names)
    t_max = result.thrust_max if result.thrust_max.size else None
    t_min = result.thrust_min if t_max is not None else None
    symmetric = t_max is None or bool(np.array_equal(t_min, -t_max))
    with style():
        if fig is None:
            fig = plt.figure(figsize=(7.5, 1.2 + 1.9 * ((m + 1) // 2)), layout="constrained")
        axes = np.atleast_1d(fig.subplots((m + 1) // 2, 2, sharex=True)).ravel()
        # One thrust scale for every panel, so that a quiet (or failed) thruster's panel
        # is not blown up to the same height as a busy one.
        lim = max(float(np.max(np.abs(result.thrust))) if result.thrust.size else 0.0,
                  float(np.max(np.abs(result.thrust_command))) if result.thrust.size else 0.0,
                  1.0)
        near_bound = (t_max is not None
                      and lim >= 0.87 * float(np.min(np.minimum(t_max, -t_min))))
        if near_bound:  # show the bounds (otherwise the title gives them)
            lim = float(max(np.max(t_max), np.max(-t_min)))
        for i, name in enumerate(names):
            ax = axes[i]
            color = THRUSTER_COLORS[i % len(THRUSTER_COLORS)]
            ax.plot(result.t, result.thrust[:, i], color=color, lw=2.2, alpha=0.75,
                    label="delivered")
            # A thin black core on top: visible where it lies on the delivered thrust.
            ax.plot(result.t, result.thrust_command[:, i], color="black", lw=0.7,
                    zorder=3, label="commanded")
            sat = result.saturated[:, i]
            if np.any(sat):
                ax.fill_between(result.t, 0, 1, where=sat, step="post", color="#D55E00",
                                alpha=0.15, transform=ax.get_xaxis_transform(),
                                label="at a bound")
            _mark_faults(ax, result, label=True)
            own = [f for f in result.faults if f.thruster == name]
            for f in own:
                ax.axvspan(f.time, result.t[-1] if f.end_time is None else f.end_time,
                           facecolor="none", edgecolor="0.75", hatch="//", lw=0,
                           label="faulty thruster")
            ax.set_title(name + "".join(f": {f.kind} fault at {f.time:g} s" for f in own),
                         fontsize=10, loc="left", color="black" if not own else "#D55E00")
            ax.set_ylabel(f"T{i + 1} thrust [N]" if name == f"T{i + 1}" else f"{name} [N]")
            if near_bound:
                for k, bound in enumerate((t_max[i], t_min[i])):
                    ax.axhline(bound, color="0.5", ls="--", lw=0.8,
                               label=None if k else "bound at V_max" if symmetric
                               else "bound (V_max within caps)")
            ax.set_ylim(-1.15 * lim, 1.15 * lim)
        for ax in axes[m:]:
            ax.set_visible(False)
        for ax in axes[max(m - 2, 0):m]:
            ax.set_xlabel("time t [s]")
        handles, labels = axes[0].get_legend_handles_labels()
        extra = [(h, lab) for ax in axes[1:m] for h, lab in zip(
            *ax.get_legend_handles_labels(), strict=True) if lab not in labels]
        for h, lab in extra:
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 5),
                   fontsize=8)
        outside = (t_max is not None and np.max(result.thrust) < 0.87 * t_max[0]
                   and np.min(result.thrust) > 0.87 * t_min[0])
        bounds = (f"±{t_max[0]:.1f} N" if t_min[0] == -t_max[0] else
                  f"{t_min[0]:.1f} to {t_max[0]:.1f} N") if t_max is not None else ""
        bound = f"; bounds {bounds} outside the axes" if outside else ""
        faults = ", ".join(_fault_label(f) for f in result.faults)
        fig.suptitle("Thruster forces: " + _title(result) + bound
                     + (f"\nfaults (dotted lines): {faults}" if faults else ""), fontsize=10)
    return fig


#: Largest error drawn as round-off [m or rad]: errors of a DOF the run never moves are sums
#: of rounding errors of the 1e2 m coordinates (1e-14 m each, 1e4 steps); 1e-9 is far above
#: them and far below any error a controller leaves.
_ROUND_OFF = 1e-9


def error_plot(result: SimulationResult, fig: plt.Figure | None = None) -> plt.Figure:
    """Tracking error of each degree of freedom against time (paper Figs. 9 and 12).

    Position errors ``x - x_r`` etc. [m]; roll (not controlled, no reference) and the pitch
    and heading errors [rad], the heading error unwrapped (continuous through +-pi; the
    annotated maximum is of the wrapped error, as in the metrics). Fault times dotted.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on; a new one (7.5 x 7 in) if omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    e = _plotted_error(result)
    wrapped = result.error()
    with style():
        if fig is None:
            fig = plt.figure(figsize=(7.5, 7.0), layout="constrained")
        axes = fig.subplots(3, 2, sharex=True)
        for j in range(6):
            ax = axes[j % 3, j // 3]
            ax.plot(result.t, e[:, j], color="#0072B2" if j < 3 else "#CC79A7", lw=1.2)
            ax.axhline(0.0, color="0.6", lw=0.6)
            _mark_faults(ax, result, label=(j == 0))
            ax.set_ylabel(_DOF_LABELS[j][0], parse_math=True)
            peak = float(np.max(np.abs(wrapped[:, j])))
            note = ""
            if peak < _ROUND_OFF:
                # Round-off, not an error: drawn on a fixed +-_ROUND_OFF axis (flat at 0)
                # rather than autoscaled to 1e-19 with 20-digit tick labels.
                ax.set_ylim(-_ROUND_OFF, _ROUND_OFF)
                note = " (exactly)" if peak == 0.0 else " (round-off)"
            if peak >= 1e-3 and j < 3:
                ax.ticklabel_format(axis="y", style="plain")
            else:  # small numbers: a power of ten above the axis, short tick labels
                ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
            ax.annotate(f"max |.| = {peak:.3g} {_DOF_LABELS[j][1]}{note}", xy=(0.99, 0.04),
                        xycoords="axes fraction", ha="right", va="bottom", fontsize=8,
                        bbox={"boxstyle": "round", "fc": "white", "ec": "0.8", "alpha": 0.9})
        _annotate_faults(axes[0, 1], result)
        for ax in axes[2]:
            ax.set_xlabel("time t [s]")
        if result.faults:
            axes[0, 0].legend(loc="upper left", fontsize=8, frameon=True, facecolor="white",
                              edgecolor="none", framealpha=0.9)  # over the fault lines
        fig.suptitle("Tracking error per degree of freedom: " + _title(result), fontsize=10)
    return fig


def error_comparison_plot(results: Mapping[str, SimulationResult],
                          fig: plt.Figure | None = None) -> plt.Figure:
    """Position and heading errors of several runs on shared axes.

    Parameters
    ----------
    results : mapping of str to SimulationResult
        Runs keyed by the label to show (e.g. ``{"pinv": r1, "fast-qp": r2}``).
    fig : matplotlib.figure.Figure, optional
        Figure to draw on; a new one (7.5 x 6 in) if omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style():
        if fig is None:
            fig = plt.figure(figsize=(7.5, 6.0), layout="constrained")
        axes = fig.subplots(4, 1, sharex=True)
        styles = ["-", "--", ":", "-."]
        first = next(iter(results.values()))
        for n, (label, res) in enumerate(results.items()):
            e = _plotted_error(res)
            for j, ax in zip((0, 1, 2, 5), axes, strict=True):
                ax.plot(res.t, e[:, j], ls=styles[n % 4], lw=1.3, label=label)
        for j, ax in zip((0, 1, 2, 5), axes, strict=True):
            ax.set_ylabel(_DOF_LABELS[j][0].replace(r" $\psi - \psi_r$", ""), parse_math=True)
            _mark_faults(ax, first)
        axes[0].legend(loc="upper left", fontsize=8, ncols=len(results))
        axes[-1].set_xlabel("time t [s]")
        fig.suptitle(f"Tracking errors compared: {first.metadata.get('scenario', '')}",
                     fontsize=10)
    return fig


def pwm_plot(result: SimulationResult, fig: plt.Figure | None = None) -> plt.Figure:
    """The PWM command sent to each ESC against time (a vehicle with identified thrusters).

    Two panels, the horizontal and the vertical thrusters of an eight-thruster vehicle (or
    the first and second half of the thrusters), each command a line in its thruster's
    colour; the neutral command 1500 us dotted. Full command is 1100 and 1900 us; the
    axis is zoomed to the commands used (with the neutral line inside).

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run with :attr:`~SimulationResult.pwm` commands.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on; a new one (7.5 x 4.5 in) if omitted.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If the run has no PWM commands (voltage-driven thrusters).
    """
    from ..exceptions import InputError

    if not result.pwm.size:
        raise InputError(f"pwm plot: the run of {result.vehicle or 'this vehicle'} has no PWM "
                         "commands (its thrusters are voltage-driven, not ESC-driven)")
    names = result.thruster_names
    m = len(names)
    half = (m + 1) // 2
    groups = [range(0, half), range(half, m)] if m > 1 else [range(0, m)]
    with style():
        if fig is None:
            fig = plt.figure(figsize=(7.5, 4.5), layout="constrained")
        axes = np.atleast_1d(fig.subplots(len(groups), 1, sharex=True))
        lo = min(float(result.pwm.min()), 1500.0)
        hi = max(float(result.pwm.max()), 1500.0)
        pad = max(0.08 * (hi - lo), 5.0)
        for ax, group in zip(axes, groups, strict=True):
            for i in group:
                ax.plot(result.t, result.pwm[:, i], color=THRUSTER_COLORS[i % len(
                    THRUSTER_COLORS)], lw=1.2, label=names[i])
            ax.axhline(1500.0, color="0.4", ls=":", lw=0.9, label="neutral 1500 µs")
            ax.set_ylim(lo - pad, hi + pad)
            ax.set_ylabel("PWM command [µs]")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        axes[0].set_title(f"ESC commands, {result.vehicle}", fontsize=10, loc="left")
        axes[-1].set_xlabel("time t [s]")
    return fig
