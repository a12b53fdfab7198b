"""Closed-loop comparison of the allocation methods: the paper's Case 2, without and with an
ocean current, once per method.

The open-loop measures (Bodson's met share, residual and direction error, thrust, power, time
per call) are in :mod:`auvctl.allocation.method_comparison`; this module runs the full
closed loop (:meth:`auvctl.scenario.Scenario.run`) and so comes after the simulation in the
data flow. Per run it tabulates the path-tracking error, the energy, the time with a thruster
at a bound, how much the commanded thrust jumps between control instants, the time per
allocation and the allocation statuses. A run that diverges is a row that says so.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .allocation import make_allocator
from .allocation.method_comparison import STATIC_METHODS
from .exceptions import SimulationError
from .scenario import load_scenario
from .tables import Table

__all__ = ["closed_loop_comparison", "CLOSED_LOOP_METHODS", "OCEAN_CURRENT"]

#: Methods compared in closed loop (the static ones plus those with memory).
CLOSED_LOOP_METHODS: tuple[str, ...] = (*STATIC_METHODS, "sls-rate", "dynamic")
#: Ocean current of the closed-loop current scenario, NED [m/s]: 0.58 m/s towards a
#: bearing of 31 deg, strong enough that the thrusters saturate for most of the run (a
#: current of 0.2 m/s saturates none of them in Case 2, so every method tracks alike).
OCEAN_CURRENT = (0.5, 0.3, 0.0)


def closed_loop_comparison(
    methods: Sequence[str] = CLOSED_LOOP_METHODS,
    *,
    duration: float | None = None,
    current: Sequence[float] = OCEAN_CURRENT,
    without_current: bool = True,
) -> Table:
    """Case 2, and Case 2 in an ocean current, once per method (see the module docstring).

    Parameters
    ----------
    methods : sequence of str
        Allocation methods; the rate-limited ones get the scenario's control period.
    duration : float, optional
        Run length [s]; the scenario's 500 s if omitted (at least 210 s keeps both faults).
    current : (3,) sequence of float
        Ocean current of the second scenario, NED [m/s].
    without_current : bool, default True
        Also run Case 2 without a current.

    Returns
    -------
    Table
        One row per (scenario, method).
    """

    base = [] if duration is None else [f"duration={float(duration)!r}"]
    cur = "[" + ", ".join(f"{float(c)!r}" for c in current) + "]"
    scenarios = [("Case 2", base)] if without_current else []
    scenarios.append((f"Case 2, current {list(map(float, current))} m/s NED",
                      [*base, f"environment.current={cur}"]))
    table = Table(columns=[
        "scenario", "method", "max position error [m]", "rms position error [m]",
        "final position error [m]", "energy [kJ]", "saturated time [s]",
        "thrust jump mean [N]", "us per call", "statuses"],
        caption=("Closed loop, the paper's Case 2 (T4 fails at 100 s, T1 at 200 s) without and "
                 "with an ocean current, per allocation method. Thrust jump: mean over "
                 "control instants of sum_i abs(T_cmd,i(k+1) - T_cmd,i(k))."),
        name="allocation_methods_closed_loop")
    for label, overrides in scenarios:
        sc = load_scenario("paper-case2", overrides)
        period = 1.0 / sc.options.control_rate
        for name in methods:
            opts = {"period": period} if name in ("sls-rate", "dynamic") else {}
            try:
                res = sc.run(allocator=make_allocator(name, sc.vehicle, **opts))
            except SimulationError as exc:  # a run that diverges is a result too
                table.add_row([label, name, None, None, None, None, None, None, None,
                               f"diverged: {str(exc).split(';')[0]}"])
                continue
            m = res.metrics()
            rms = float(np.linalg.norm(list(m["rms_error_m"].values())))
            jump = float(np.mean(np.sum(np.abs(np.diff(res.thrust_command, axis=0)), axis=1)))
            counts = ", ".join(f"{k} {v}" for k, v in
                               sorted(m["allocation_status_counts"].items()))
            table.add_row([label, name, m["max_position_error_norm_m"], rms,
                           m["final_position_error_m"], m["energy_J"] / 1e3,
                           m["saturated_time_s"], jump, float(np.mean(res.solve_time)) * 1e6,
                           counts])
    return table
