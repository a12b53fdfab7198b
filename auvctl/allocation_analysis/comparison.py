"""Allocation methods compared: on a set of demands, on the literature's measures, in closed loop.

Three levels of comparison, from cheapest to most faithful:

1. :func:`compare_allocators` runs allocators on a set of demands (a grid, random samples,
   or a recorded simulation's ``tau`` history) for one health state, one call per demand,
   as a control loop would, and returns an :class:`AllocatorComparison` (residual, direction
   error, met share, saturation, fallbacks, electrical power, time per call).
2. :func:`compare_methods` tabulates every method on Bodson's measures, healthy, under every
   single fault and under the paper's double fault (:class:`MethodComparison`).
3. :func:`closed_loop_comparison` runs the paper's Case 2, without and with an ocean
   current, once per method, in the full closed loop.

The details of each follow.

On a set of demands
-------------------
:func:`compare_allocators` runs each allocator on every demand (a grid, random samples, or a
recorded simulation's ``tau`` history) for one health state, one call per demand, as a control
loop would, and returns a :class:`AllocatorComparison`: a table with, per allocator,

- residual ``||B T - tau||`` mean and max, split into force [N] and moment [N m] parts;
- direction error: the angle between the demand and the achieved force [deg], measured after
  dividing each DOF by the healthy vehicle's largest force/moment along it (so N and N m are
  commensurate; see :mod:`auvctl.allocation_analysis.attainable`), over demands with a non-zero
  reachable part;
- the share of demands met (status ``ok``), the share with a thruster at its bound, and the
  number of fallbacks;
- mean electrical power of all thrusters from the thruster model, ``sum V_i i_a,i`` at the
  steady-state speed [W] (paper Eqs. 10 and 13);
- microseconds per call (wall time of the loop over demands divided by their number).

On the literature's measures
----------------------------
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
  :func:`~auvctl.allocation_analysis.comparison.compare_allocators`);
- the **total thrust** ``sum |T_i|`` [N] and the **electrical power** from the thruster
  model [W], means over the demands inside the set.

The demands are independent draws, so methods with memory see a meaningless sequence:
``"sls-rate"`` and ``"dynamic"`` are compared in closed loop only
(:func:`closed_loop_comparison` below), and ``"fixed-point"`` starts each demand from the previous
demand's thrust (its warm start) -- a harder start than in a control loop.

References
----------
Bodson, M., "Evaluation of optimization methods for control allocation", J. Guidance,
Control, and Dynamics 25(4), 2002, section IV (the measures); Härkegård's QCAT toolbox.

In closed loop
--------------
ocean current, once per method.

The open-loop measures (Bodson's met share, residual and direction error, thrust, power, time
per call) are in :mod:`auvctl.allocation_analysis.comparison`; this module runs the full
closed loop (:meth:`auvctl.scenario.Scenario.run`) and so comes after the simulation in the
data flow. Per run it tabulates the path-tracking error, the energy, the time with a thruster
at a bound, how much the commanded thrust jumps between control instants, the time per
allocation and the allocation statuses. A run that diverges is a row that says so.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import range_basis
from .._validate import make_rng
from ..allocation import AllocationProblem, Allocator, make_allocator
from ..exceptions import SimulationError
from ..health import ThrusterHealth
from ..params import Vehicle
from ..scenario import load_scenario
from ..tables import Table
from ..thruster import electrical_power, thrust_to_speed
from .attainable import attainable_set

__all__ = [
    "AllocatorComparison",
    "compare_allocators",
    "random_demands",
    "attainable_demands",
    "demand_grid",
    "MethodComparison",
    "compare_methods",
    "fault_sets",
    "STATIC_METHODS",
    "OUTSIDE_SCALE",
    "PAPER_DOUBLE_FAULT",
    "closed_loop_comparison",
    "CLOSED_LOOP_METHODS",
    "OCEAN_CURRENT",
]


@dataclass(frozen=True)
class AllocatorComparison:
    """Result of :func:`compare_allocators`.

    Attributes
    ----------
    table : Table
        One row per allocator (see the module docstring for the columns).
    thrust : dict of str to (N, m) ndarray
        Thrusts per allocator [N].
    residual : dict of str to (N, 6) ndarray
        Residuals per allocator [N, N m].
    status : dict of str to (N,) ndarray of str
        Statuses per allocator.
    us_per_call : dict of str to float
        Mean wall time per call [us].
    """

    table: Table
    thrust: dict[str, NDArray[np.float64]]
    residual: dict[str, NDArray[np.float64]]
    status: dict[str, NDArray[np.str_]]
    us_per_call: dict[str, float]


def random_demands(n: int, amplitude: ArrayLike, seed: int = 0) -> NDArray[np.float64]:
    """``n`` demands (n, r) uniform in the box ``|tau_j| <= amplitude_j`` [N, N m].

    Parameters
    ----------
    n : int
        Number of demands.
    amplitude : (r,) array_like
        Half-widths of the box [N, N m] (0 for DOFs to leave at zero, e.g. K), one per row
        (6 for a vehicle).
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.
    """
    from .._validate import as_count, make_rng

    rng = make_rng(seed)
    amp = np.asarray(amplitude, dtype=float)
    return rng.uniform(-1.0, 1.0, (as_count(n, "n (number of demands)"), amp.size)) * amp


def attainable_demands(vehicle: Vehicle | AllocationProblem, n: int, seed: int = 0,
                       scale: float = 1.0, health: ThrusterHealth | None = None
                       ) -> NDArray[np.float64]:
    """``n`` demands (n, r) uniform in ``scale`` times the attainable set of ``health``.

    Parameters
    ----------
    vehicle : Vehicle or AllocationProblem
        A vehicle (``r = 6``) or a raw problem (its ``r`` rows; the set is centred off 0
        for asymmetric bounds).
    n : int
        Number of demands.
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.
    scale : float, default 1.0
        Factor on the set (above 1 some demands are out of reach).
    health : ThrusterHealth, optional
        Health state; healthy if omitted.
    """
    from .._validate import as_count, make_rng
    from ..allocation.pinv import PseudoInverseAllocator

    n = as_count(n, "n (number of demands)")
    rng = make_rng(seed)
    pinv = PseudoInverseAllocator(vehicle)
    s = pinv.setup(health)
    A = attainable_set(pinv.B, s.lb, s.ub)
    return scale * A.sample(n, rng)


def demand_grid(amplitude: ArrayLike, n_per_axis: int = 5) -> NDArray[np.float64]:
    """A regular grid of demands over the box ``|tau_j| <= amplitude_j`` (DOFs with amplitude 0
    are held at 0) [N, N m].

    Parameters
    ----------
    amplitude : (6,) array_like
        Half-widths [N, N m].
    n_per_axis : int, default 5
        Points per varied DOF.
    """
    amp = np.asarray(amplitude, dtype=float)
    axes = [np.linspace(-a, a, n_per_axis) if a > 0 else np.zeros(1) for a in amp]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in mesh], axis=1)


def compare_allocators(
    allocators: Sequence[Allocator],
    taus: ArrayLike,
    health: ThrusterHealth | None = None,
) -> AllocatorComparison:
    """Run each allocator on every demand and tabulate how they do.

    Parameters
    ----------
    allocators : sequence of Allocator
        Allocators for the same vehicle or raw problem (build them with
        :func:`~auvctl.allocation.make_allocator`). For a raw problem the table has one
        residual (the norm over every row, in the rows' units) and no power.
    taus : (N, r) array_like
        Demands, body frame [N, N m] for a vehicle.
    health : ThrusterHealth, optional
        Health state shared by all demands; healthy if omitted.

    Returns
    -------
    AllocatorComparison
    """
    taus = np.asarray(taus, dtype=float)
    if not allocators:
        raise ValueError("compare_allocators: expected at least one allocator")
    first = allocators[0]
    problem = first.problem
    vehicle = first.vehicle
    B = first.B
    n_rows = first.n
    healthy_setup = first.setup(None)
    Ah = attainable_set(B, healthy_setup.lb, healthy_setup.ub, basis=range_basis(B))
    eye = np.eye(n_rows)
    hmax = np.array([Ah.max_along(eye[j]) for j in range(n_rows)])
    dof_scale = np.where(hmax > 0, hmax, 1.0)
    state = health.describe(problem.names) if health else "healthy"
    if vehicle is not None:
        columns = [
            "method", "us per call", "force residual mean [N]", "force residual max [N]",
            "moment residual mean [N m]", "moment residual max [N m]",
            "direction error mean [deg]", "direction error max [deg]", "met [-]",
            "saturating [-]", "fallbacks", "power mean [W]"]
        caption = (f"{len(taus)} demands on {vehicle.name}, {state}; direction error in "
                   "DOF-scaled space (each DOF over the healthy maximum along it); power "
                   "from the thruster model at steady state.")
    else:
        columns = ["method", "us per call", "residual mean [-]", "residual max [-]",
                   "direction error mean [deg]", "direction error max [deg]", "met [-]",
                   "saturating [-]", "fallbacks"]
        caption = (f"{len(taus)} demands on {problem.name} ({problem.n_rows} rows, "
                   f"{problem.n_actuators} actuators), {state}; residual: the norm of "
                   "achieved - demand over every row, in the rows' own units; direction "
                   "error in row-scaled space (each row over the healthy maximum along it).")
    table = Table(columns=columns, caption=caption)
    out_T, out_r, out_s, out_us = {}, {}, {}, {}
    for alloc in allocators:
        alloc.setup(health)  # prepare outside the timed loop, as a control loop would
        # One batch call per method (Allocator.allocate_batch: the demands in order, as
        # many allocate calls would take them; the compiled fast-qp solves them in one
        # call to compiled code), timed as a whole.
        t0 = time.perf_counter()
        batch = alloc.allocate_batch(taus, health)
        us = (time.perf_counter() - t0) / max(len(taus), 1) * 1e6
        T, res, ach = batch.thrust, batch.residual, batch.tau_achieved
        status = np.asarray(batch.status)
        sat = batch.saturated.any(axis=1)
        # Direction error in DOF-scaled space, for the reachable part of each demand.
        d_scaled = taus / dof_scale
        a_scaled = ach / dof_scale
        nd = np.linalg.norm(d_scaled, axis=1)
        na = np.linalg.norm(a_scaled, axis=1)
        ok = (nd > 1e-9) & (na > 1e-9)
        cosang = np.sum(d_scaled[ok] * a_scaled[ok], axis=1) / (nd[ok] * na[ok])
        ang = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0))) if ok.any() else np.zeros(1)
        name = alloc.method
        common = [float(ang.mean()), float(ang.max()), float(np.mean(status == "ok")),
                  float(np.mean(sat)), int(np.sum(status == "fallback"))]
        if vehicle is not None:
            p = vehicle.thruster_params
            volt = batch.voltage
            e = np.where(batch.setup.working, batch.setup.health.effectiveness, 1.0)
            power = np.sum(electrical_power(thrust_to_speed(T / e, p), volt, p), axis=1)
            f_res = np.linalg.norm(res[:, :3], axis=1)
            m_res = np.linalg.norm(res[:, 3:], axis=1)
            table.add_row([name, us, float(f_res.mean()), float(f_res.max()),
                           float(m_res.mean()), float(m_res.max()), *common,
                           float(power.mean())])
        else:
            r_all = np.linalg.norm(res, axis=1)
            table.add_row([name, us, float(r_all.mean()), float(r_all.max()), *common])
        out_T[name], out_r[name], out_s[name], out_us[name] = T, res, status, us
    return AllocatorComparison(table=table, thrust=out_T, residual=out_r, status=out_s,
                      us_per_call=out_us)


#: Methods compared on independent demands: every method without memory ("closed-form"
#: only on the paper's layout; "qp" is left out: it has the optimum of "fast-qp").
STATIC_METHODS: tuple[str, ...] = ("pinv", "pinv-scaled", "fast-qp", "rpi", "direct",
                                   "lp-error", "lp-thrust", "sls", "mls", "fixed-point", "px4",
                                   "px4-2019")
#: Outside demands are drawn from this multiple of the attainable set (and not in it).
OUTSIDE_SCALE = 1.6
#: The paper's double fault (Case 2 after 200 s).
PAPER_DOUBLE_FAULT = ("T1", "T4")


def fault_sets(vehicle: Vehicle | AllocationProblem) -> list[tuple[str, ThrusterHealth]]:
    """Healthy, every single fault, and the paper's double fault (T1 and T4).

    Parameters
    ----------
    vehicle : Vehicle or AllocationProblem

    Returns
    -------
    list of (label, ThrusterHealth)
    """
    if isinstance(vehicle, AllocationProblem):
        m = vehicle.n_actuators
        healthy = ThrusterHealth(np.ones(m), np.ones(m))  # a raw problem: V_limit 1 = working
        return [("healthy", healthy), *((f"{name} failed", healthy.with_failed([i]))
                                        for i, name in enumerate(vehicle.names))]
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


def _outside_demands(vehicle: Vehicle | AllocationProblem, health: ThrusterHealth, n: int,
                     rng: np.random.Generator) -> NDArray[np.float64]:
    """Up to ``n`` demands uniform in ``OUTSIDE_SCALE`` times the set, not in the set."""
    from ..allocation.pinv import PseudoInverseAllocator

    pinv = PseudoInverseAllocator(vehicle)
    s = pinv.setup(health)
    A = attainable_set(pinv.B, s.lb, s.ub)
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
    vehicle: Vehicle | AllocationProblem,
    methods: Sequence[str] | None = None,
    healths: Sequence[tuple[str, ThrusterHealth]] | None = None,
    *,
    n_inside: int = 400,
    n_outside: int = 200,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> MethodComparison:
    """Compare allocation methods on one vehicle (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle or AllocationProblem
        A vehicle, or a raw allocation problem (then without power, and with one
        residual over every row instead of force and moment).
    methods : sequence of str, optional
        Names for :func:`~auvctl.allocation.make_allocator`; :data:`STATIC_METHODS` if
        omitted (plus ``"closed-form"`` on the paper's layout).
    healths : sequence of (label, ThrusterHealth), optional
        Health states; :func:`fault_sets` if omitted.
    n_inside, n_outside : int
        Demands inside and outside the attainable set per health state.
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.
    progress : callable, optional
        Called with ``"health state k/n: LABEL"`` before each health state (the results do
        not depend on it).

    Returns
    -------
    MethodComparison

    Raises
    ------
    InputError
        For an unknown method or a method with memory (those are compared in closed loop).
    """
    from ..allocation import make_allocator
    from ..exceptions import InputError, ParameterError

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
                             "(auvctl.allocation_analysis.comparison.closed_loop_comparison)")
    if n_inside < 2 or n_outside < 1:
        raise InputError(f"n_inside, n_outside: expected at least 2 and 1 demands, got "
                         f"{n_inside}, {n_outside}")
    healths = list(healths) if healths is not None else fault_sets(vehicle)
    allocators = [make_allocator(name, vehicle) for name in methods]
    raw = isinstance(vehicle, AllocationProblem)
    for a in allocators:  # warm up: first solver calls import and compile
        a.allocate(np.zeros(a.n))
    columns = ["health", "method", "us per call", "met inside [-]", "met SE [-]",
               "thrust inside [N]", "power inside [W]", "force residual outside [N]",
               "moment residual outside [N m]", "direction error outside [deg]", "fallbacks"]
    if raw:
        columns = ["health", "method", "us per call", "met inside [-]", "met SE [-]",
                   f"effort inside sum|u| [{vehicle.unit}]", "residual outside [-]",
                   "direction error outside [deg]", "fallbacks"]
    table = Table(columns=columns,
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
        if progress is not None:
            progress(f"health state {k + 1}/{len(healths)}: {label}")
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
            fallbacks = int(ri["fallbacks"]) + int(ro["fallbacks"])
            if raw:
                table.add_row([label, name, us, p, se, thrust, ro["residual mean [-]"],
                               ro["direction error mean [deg]"], fallbacks])
            else:
                table.add_row([label, name, us, p, se, thrust, ri["power mean [W]"],
                               ro["force residual mean [N]"], ro["moment residual mean [N m]"],
                               ro["direction error mean [deg]"], fallbacks])
            key = (label, name)
            result.met[key], result.met_se[key], result.us_per_call[key] = p, se, us
            result.direction_error[key] = float(ro["direction error mean [deg]"])
            result.power[key] = float("nan") if raw else float(ri["power mean [W]"])
    return result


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
    progress: Callable[[str], None] | None = None,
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
    progress : callable, optional
        Called with ``"run k/n: SCENARIO, METHOD"`` before each run.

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
    n_runs, k_run = len(scenarios) * len(methods), 0
    for label, overrides in scenarios:
        sc = load_scenario("paper-case2", overrides)
        period = 1.0 / sc.options.control_rate
        for name in methods:
            k_run += 1
            if progress is not None:
                progress(f"run {k_run}/{n_runs}: {label}, {name}")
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
