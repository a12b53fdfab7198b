"""Study: the BlueROV2 Heavy on identified T200 thrusters at 16 V, commanded in PWM."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from ..params import load_vehicle
from ..plotting._style import save_figure
from ..plotting.simulation import pwm_plot, thrust_plot
from ..scenario import load_scenario
from ..tables import Table
from ..thruster import steady_speed, time_constant
from . import FigureOut, StudyResult, TableOut

__all__ = ["TITLE", "run"]

TITLE = "BlueROV2 Heavy on identified T200 thrusters (16 V, PWM)"

#: The two vehicles and their missions: the assumed DC-motor thrusters and the identified
#: T200 (same hull, path, allocator and gains).
_PAIRS = (("bluerov2-heavy", "bluerov2-mission"), ("bluerov2-heavy-t200",
                                                      "bluerov2-t200-mission"))


def run(out: Path, quick: bool = False,
        progress: Callable[[str], None] | None = None) -> StudyResult:
    """Fly the BlueROV2 mission on the assumed and on the identified thrusters.

    Parameters
    ----------
    out : pathlib.Path
        Folder to write into (exists).
    quick : bool, default False
        Fly the first 60 s of each mission instead of all 200 s.
    progress : callable, optional
        Called with the part being run.

    Returns
    -------
    StudyResult
    """
    res = StudyResult(
        key="bluerov2_t200", title=TITLE,
        intro="The BlueROV2 Heavy's hull (von Benzon et al. 2022) on two thruster models: "
              "the assumed T200-like DC motor of bluerov2-heavy (symmetric, voltage-driven) "
              "and the T200 identified from Blue Robotics' bench data at a 16 V supply "
              "(bluerov2-heavy-t200: ESC dead band and duty curve, motor with friction, "
              "forward and reverse propeller coefficients; rotor inertia assumed). The "
              "allocator works in thrust; the T200s are commanded in PWM through the "
              "identified inverse map." + (" Quick: the first 60 s of each mission."
                                           if quick else ""))
    bounds = Table(["vehicle", "lower bound [N]", "upper bound [N]",
                    "rotor time constant at rest [s]", "at full forward [s]"],
                   caption="Per-thruster thrust bounds at the supply voltage and the "
                           "rotor's small-signal time constant (T1).")
    metrics = Table(["scenario", "max position error [m]", "final error [m]",
                     "max cross-track [m]", "energy [J]", "largest thrust [N]",
                     "time at a bound [s]"],
                    caption="The mission (dive 2 m, a 4 m x 2 m rectangle, surface) on each "
                            "vehicle, healthy.")
    t200_run = None
    for vname, sname in _PAIRS:
        vehicle = load_vehicle(vname)
        p = vehicle.thruster_params.take(0)
        lo, hi = vehicle.thrust_bounds()
        n_full = float(steady_speed(float(p.V_max), p))
        bounds.add_row([vname, float(lo[0]), float(hi[0]), float(time_constant(0.0, p)),
                        float(time_constant(n_full, p))])
        if progress is not None:
            progress(f"mission {sname}")
        scenario = load_scenario(sname)
        if quick:
            scenario = replace(scenario, duration=60.0)
        r = scenario.run()
        m = r.metrics()
        metrics.add_row([sname, m["max_position_error_norm_m"], m["final_position_error_m"],
                         m["max_cross_track_m"], m["energy_J"],
                         max(m["max_abs_thrust_N"].values()), m["saturated_time_s"]])
        if vehicle.has_esc:
            t200_run = r
    for stem, table in (("bounds", bounds), ("missions", metrics)):
        table.save(out / stem)
        res.tables.append(TableOut(stem, table))
    if progress is not None:
        progress("figures")
    save_figure(pwm_plot(t200_run), out / "pwm_commands")
    lo_pwm, hi_pwm = float(t200_run.pwm.min()), float(t200_run.pwm.max())
    res.figures.append(FigureOut(
        "pwm_commands",
        f"PWM commands of the eight T200s over the mission ({lo_pwm:.0f} to {hi_pwm:.0f} "
        "us). Zero thrust is 1500 us; any other thrust a command outside the dead band, "
        "so a thrust demand whose sign flips between control instants makes the command "
        "jump between the two dead-band edges (both duty 0: no thrust either way)."))
    save_figure(thrust_plot(t200_run), out / "thrust")
    res.figures.append(FigureOut(
        "thrust", "Delivered and commanded thrust of each T200 over the mission."))
    return res
