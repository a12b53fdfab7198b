"""Figures of thruster identification: measured bench curves against the model, residuals."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..identification.bench import RPM_FLOOR, BenchData
from ..identification.model import BENCH_PWM_US, ThrusterModel, steady_state
from ._style import style

__all__ = ["bench_fit_plot", "VOLTAGE_COLORS"]

#: One colour per supply voltage (Okabe & Ito's colour-blind-safe palette).
VOLTAGE_COLORS = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9",
                  "#F0E442", "#000000"]

_QUANTITIES = (("thrust_N", "thrust [N]", "thrust error [N]"),
               ("current_A", "supply current [A]", "current error [A]"),
               ("rpm", "speed [rpm]", "speed error [rpm]"))


def _measured(d: BenchData, key: str) -> np.ndarray:
    return {"thrust_N": d.thrust_N, "current_A": d.current_A, "rpm": d.rpm}[key]


def bench_fit_plot(data: Sequence[BenchData], models: ThrusterModel | Sequence[ThrusterModel],
                   title: str = "", fig: plt.Figure | None = None) -> plt.Figure:
    """Measured and modelled thrust, supply current and speed against command, per supply
    voltage, with the residuals (model minus measured) below.

    Parameters
    ----------
    data : sequence of BenchData
        The bench files (one supply voltage each).
    models : ThrusterModel or sequence of ThrusterModel
        One model for every file, or one per file (e.g. each fitted without that file, for
        leave-one-voltage-out validation).
    title : str, optional
        Figure title.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on; a new one (12 x 6.5 in) if omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if isinstance(models, ThrusterModel):
        models = [models] * len(data)
    with style():
        if fig is None:
            fig = plt.figure(figsize=(12.0, 6.5), layout="constrained")
        axes = fig.subplots(2, 3, sharex=True, height_ratios=[2, 1])
        for i, (d, model) in enumerate(zip(data, models, strict=True)):
            color = VOLTAGE_COLORS[i % len(VOLTAGE_COLORS)]
            curve = steady_state(model, BENCH_PWM_US, d.supply_V)
            at_data = steady_state(model, d.pwm_us, d.supply_V)
            for j, (key, label, err_label) in enumerate(_QUANTITIES):
                top, bottom = axes[0, j], axes[1, j]
                measured = _measured(d, key)
                top.plot(d.pwm_us, measured, "o", ms=2.2, color=color, alpha=0.55,
                         mec="none", label=f"{d.supply_V:g} V measured")
                top.plot(curve.pwm_us, getattr(curve, key), "-", color=color, lw=1.3,
                         label=f"{d.supply_V:g} V model")
                error = getattr(at_data, key) - measured
                if key == "rpm":  # censored rows: only the excess over the floor
                    error = np.where(d.censored, np.maximum(at_data.rpm - RPM_FLOOR, 0.0),
                                     error)
                bottom.plot(d.pwm_us, error, "-", color=color, lw=1.0)
                top.set_ylabel(label)
                bottom.set_ylabel(err_label)
                bottom.set_xlabel("command [µs]")
                bottom.axhline(0.0, color="0.4", lw=0.7)
        axes[0, 0].legend(fontsize=8, ncols=2, loc="upper left")
        axes[0, 2].axhline(RPM_FLOOR, color="0.5", lw=0.7, ls=":")
        rpm_axis = axes[0, 2]
        top = rpm_axis.get_ylim()[1]
        neutral = models[0].esc.neutral_us
        rpm_axis.annotate(f"bench reports 0\nbelow {RPM_FLOOR:g} rpm", (neutral, RPM_FLOOR),
                          xytext=(neutral, 0.8 * top), ha="center", va="center", fontsize=8,
                          color="0.35",
                          arrowprops={"arrowstyle": "->", "color": "0.6", "lw": 0.6})
        if title:
            fig.suptitle(title)
    return fig
