"""The allocation methods compared on the measures of the literature (Bodson 2002).

:func:`compare_methods` runs every method on one vehicle, healthy, under every single fault
and under the paper's double fault (T1 and T4), and tabulates per method and health state:

- **microseconds per call** (wall time of the loop over all demands, divided by their
  number; a shared machine, so a ratio between methods rather than an absolute figure);
- **met share** (Bodson's measure): the share of the attainable set on which the method
  meets the demand exactly (status ``"ok"``, residual below
  :data:`~auvctl.allocation.setup.MET_TOL`), estimated from ``n_inside`` demands drawn
  uniformly by volume from the health state's attainable set, with its binomial standard
  error ``sqrt(p (1 - p) / n)``;
- outside the set (``n_outside`` demands drawn uniformly from ``OUTSIDE_SCALE`` times the
  set and not in it): the **residual** (force [N], moment [N m]) and the **direction error**
  (the angle between the demand and the achieved force in DOF-scaled space [deg], as in
  :func:`~auvctl.allocation.compare.compare_allocators`);
- the **total thrust** ``sum |T_i|`` [N] and the **electrical power** from the thruster
  model [W], means over the demands inside the set.

The demands are independent draws, so methods with memory see a meaningless sequence:
``"sls-rate"`` and ``"dynamic"`` are compared in closed loop only
(:func:`auvctl.allocation_loop.closed_loop_comparison`, which needs the simulation and so
lives after it in the data flow), and ``"fixed-point"`` starts each demand from the previous
demand's thrust (its warm start) -- a harder start than in a control loop.

References
----------
Bodson, M., "Evaluation of optimization methods for control allocation", J. Guidance,
Control, and Dynamics 25(4), 2002, section IV (the measures); Härkegård's QCAT toolbox.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .._validate import make_rng
from ..health import ThrusterHealth
from ..params import Vehicle
from ..tables import Table
from ..vehicle import configuration_matrix
from .attainable import attainable_set
from .compare import compare_allocators

__all__ = ["MethodComparison", "compare_methods", "fault_sets", "STATIC_METHODS",
           "OUTSIDE_SCALE", "PAPER_DOUBLE_FAULT"]

#: Methods compared on independent demands: every method without memory ("closed-form"
#: only on the paper's layout; "qp" is left out: it has the optimum of "fast-qp").
STATIC_METHODS: tuple[str, ...] = ("pinv", "pinv-scaled", "fast-qp", "rpi", "direct",
                                   "lp-error", "lp-thrust", "sls", "mls", "fixed-point", "px4")
#: Outside demands are drawn from this multiple of the attainable set (and not in it).
OUTSIDE_SCALE = 1.6
#: The paper's double fault (Case 2 after 200 s).
PAPER_DOUBLE_FAULT = ("T1", "T4")


def fault_sets(vehicle: Vehicle) -> list[tuple[str, ThrusterHealth]]:
    """Healthy, every single fault, and the paper's double fault (T1 and T4).

    Parameters
    ----------
    vehicle : Vehicle

    Returns
    -------
    list of (label, ThrusterHealth)
    """
    out = [("healthy", ThrusterHealth.healthy(vehicle))]
    for name in vehicle.thruster_names:
        out.append((f"{name} failed", ThrusterHealth.from_failed(vehicle, [name])))
    if all(n in vehicle.thruster_names for n in PAPER_DOUBLE_FAULT):
        out.append((" and ".join(PAPER_DOUBLE_FAULT) + " failed",
                    ThrusterHealth.from_failed(vehicle, list(PAPER_DOUBLE_FAULT))))
    return out


@dataclass(frozen=True)
class MethodComparison:
    """Result of :func:`compare_methods`.

    Attributes
    ----------
    table : Table
        One row per (health state, method); columns as in the module docstring.
    met : dict of (str, str) to float
        Met share per ``(health label, method)`` [-].
    met_se : dict of (str, str) to float
        Its standard error [-].
    us_per_call : dict of (str, str) to float
        Time per call [us].
    direction_error : dict of (str, str) to float
        Mean direction error outside the set [deg].
    power : dict of (str, str) to float
        Mean electrical power inside the set [W].
    n_inside, n_outside : dict of str to int
        Demands actually drawn per health state.
    """

    table: Table
    met: dict[tuple[str, str], float] = field(default_factory=dict)
    met_se: dict[tuple[str, str], float] = field(default_factory=dict)
    us_per_call: dict[tuple[str, str], float] = field(default_factory=dict)
    direction_error: dict[tuple[str, str], float] = field(default_factory=dict)
    power: dict[tuple[str, str], float] = field(default_factory=dict)
    n_inside: dict[str, int] = field(default_factory=dict)
    n_outside: dict[str, int] = field(default_factory=dict)


def _outside_demands(vehicle: Vehicle, health: ThrusterHealth, n: int,
                     rng: np.random.Generator) -> NDArray[np.float64]:
    """Up to ``n`` demands uniform in ``OUTSIDE_SCALE`` times the set, not in the set."""
    from .pinv import PseudoInverseAllocator

    s = PseudoInverseAllocator(vehicle).setup(health)
    A = attainable_set(configuration_matrix(vehicle.thrusters), s.lb, s.ub)
    out: list[NDArray[np.float64]] = []
    got = 0
    for _ in range(50):
        z = OUTSIDE_SCALE * A.sample(4 * n, rng)
        z = z[~A.contains(z, tol=1e-6)]
        out.append(z)
        got += len(z)
        if got >= n:
            break
    return np.concatenate(out)[:n]


def compare_methods(
    vehicle: Vehicle,
    methods: Sequence[str] | None = None,
    healths: Sequence[tuple[str, ThrusterHealth]] | None = None,
    *,
    n_inside: int = 400,
    n_outside: int = 200,
    seed: int = 0,
) -> MethodComparison:
    """Compare allocation methods on one vehicle (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    methods : sequence of str, optional
        Names for :func:`~auvctl.allocation.make_allocator`; :data:`STATIC_METHODS` if
        omitted (plus ``"closed-form"`` on the paper's layout).
    healths : sequence of (label, ThrusterHealth), optional
        Health states; :func:`fault_sets` if omitted.
    n_inside, n_outside : int
        Demands inside and outside the attainable set per health state.
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.

    Returns
    -------
    MethodComparison

    Raises
    ------
    InputError
        For an unknown method or a method with memory (those are compared in closed loop).
    """
    from ..exceptions import InputError, ParameterError
    from . import make_allocator
    from .compare import attainable_demands

    if methods is None:
        methods = list(STATIC_METHODS)
        try:
            make_allocator("closed-form", vehicle)
            methods.insert(2, "closed-form")
        except ParameterError:
            pass
    for name in methods:
        if name in ("sls-rate", "dynamic"):
            raise InputError(f"method {name!r} keeps its previous thrust, so independent "
                             "demands mean nothing to it; compare it in closed loop "
                             "(auvctl.allocation_loop.closed_loop_comparison)")
    if n_inside < 2 or n_outside < 1:
        raise InputError(f"n_inside, n_outside: expected at least 2 and 1 demands, got "
                         f"{n_inside}, {n_outside}")
    healths = list(healths) if healths is not None else fault_sets(vehicle)
    allocators = [make_allocator(name, vehicle) for name in methods]
    for a in allocators:  # warm up: first solver calls import and compile
        a.allocate(np.zeros(6))
    table = Table(columns=[
        "health", "method", "us per call", "met inside [-]", "met SE [-]",
        "thrust inside [N]", "power inside [W]", "force residual outside [N]",
        "moment residual outside [N m]", "direction error outside [deg]", "fallbacks"],
        caption=(f"Allocation methods on {vehicle.name}: met share of the attainable set "
                 f"(Bodson's measure, {n_inside} uniform samples per health state, with its "
                 "standard error), thrust and power inside the set, residual and direction "
                 f"error on {n_outside} demands outside it (up to {OUTSIDE_SCALE}x the set)."),
        name=f"allocation_methods_{vehicle.name}",
        notes=("met SE is the binomial standard error sqrt(p (1 - p) / n); at p = 1 it is 0, "
               f"and no miss in n = {n_inside} samples bounds the missed share below "
               f"3 / n = {3 / n_inside:.2g} at 95 % confidence (rule of three)",
               "fixed-point never meets a demand exactly: its effort term (epsilon = 1e-3) "
               "leaves a residual of about 1e-3 of the demand, above the 1e-6 tolerance; "
               "its status is then 'saturated', with a message saying that no thruster is "
               "at a bound where none is",
               "us per call: wall time on a shared 2-core machine; ratios between methods "
               "are meaningful, absolute values vary by about 2x between runs"))
    result = MethodComparison(table=table)
    rng = make_rng(seed)
    for k, (label, h) in enumerate(healths):
        inside = attainable_demands(vehicle, n_inside, seed=seed + 1 + k, health=h)
        outside = _outside_demands(vehicle, h, n_outside, rng)
        for a in allocators:
            a.reset()
        c_in = compare_allocators(allocators, inside, h)
        for a in allocators:
            a.reset()
        c_out = compare_allocators(allocators, outside, h)
        rows_in = {r["method"]: r for r in c_in.table.records()}
        rows_out = {r["method"]: r for r in c_out.table.records()}
        result.n_inside[label] = len(inside)
        result.n_outside[label] = len(outside)
        for a in allocators:
            name = a.method
            ri, ro = rows_in[name], rows_out[name]
            p = float(ri["met [-]"])
            se = float(np.sqrt(p * (1 - p) / len(inside)))
            n_all = len(inside) + len(outside)
            us = (c_in.us_per_call[name] * len(inside)
                  + c_out.us_per_call[name] * len(outside)) / n_all
            thrust = float(np.mean(np.sum(np.abs(c_in.thrust[name]), axis=1)))
            table.add_row([label, name, us, p, se, thrust, ri["power mean [W]"],
                           ro["force residual mean [N]"], ro["moment residual mean [N m]"],
                           ro["direction error mean [deg]"],
                           int(ri["fallbacks"]) + int(ro["fallbacks"])])
            key = (label, name)
            result.met[key], result.met_se[key], result.us_per_call[key] = p, se, us
            result.direction_error[key] = float(ro["direction error mean [deg]"])
            result.power[key] = float(ri["power mean [W]"])
    return result
