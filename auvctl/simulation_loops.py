"""The two loops of the closed-loop simulation: compiled and the ``solve_ivp`` reference.

:func:`auvctl.simulation.simulate` checks its inputs, builds a :class:`Run` (the models,
the time grid, a :class:`Plant` for each epoch of constant true condition) and hands it to
one of the two loops here, which step the closed loop over the control instants and return
its record:

- :func:`loop_compiled` (``integrator="zoh-exact"``) runs the plant, the log and, where
  they are compiled, the controller and the allocation in :mod:`auvctl.simulation_kernel`,
  calling any Python estimator, guidance, controller and allocator between compiled
  control intervals;
- :func:`loop_reference` (``integrator="solve_ivp"``) integrates the full state with
  :func:`scipy.integrate.solve_ivp` over each piece of each control interval, using only
  the model functions of :mod:`auvctl.vehicle` and :mod:`auvctl.thruster`.

Both stop a run that diverges with a :class:`~auvctl.exceptions.SimulationError` naming the
time and the state (:func:`check_state`), and keep a run up to the last control instant
before every thruster is lost.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import simulation_kernel as kernel
from . import simulation_primitives as primitives
from .allocation import AllocationSetup, Allocator
from .controller import Controller, ControllerGains, PaperController
from .exceptions import AllocationError, InputError, ParameterError, SimulationError
from .faults import (
    HealthEstimator,
    OracleHealthEstimator,
    ThrusterCondition,
    ThrusterMeasurement,
)
from .guidance import Guidance
from .params import Vehicle
from .simulation_options import SimulationOptions
from .thruster import (
    TWO_PI,
    armature_current,
    electrical_power,
    motor_torque,
    per_thruster,
    propeller_torque,
    thrust,
)
from .vehicle import VehicleModel

__all__ = [
    "Plant",
    "Run",
    "loop_compiled",
    "loop_reference",
    "check_state",
    "six_floats",
]

# ---------------------------------------------------------------------------------------
# The plant over one piece of a control interval
# ---------------------------------------------------------------------------------------
class Plant:
    """Thrusters in one true condition: coefficients used by both integrators.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose thrusters these are.
    condition : ThrusterCondition
        Their true condition in this epoch (faults applied).

    Attributes
    ----------
    a, b, c : (m,) ndarray
        Rotor coefficients ``dn/dt = a V - b n - c |n| n`` in this condition
        [rps/(V s)], [1/s], [1/rps].
    jammed : (m,) bool ndarray
        Rotors held at rest.
    thrust_gain : (m,) ndarray
        ``s_T Tnn``: delivered thrust per ``|n| n`` [N/rps^2].
    params_R : ThrusterParams
        The thruster parameters with this condition's armature resistance.
    """

    def __init__(self, vehicle: Vehicle, condition: ThrusterCondition) -> None:
        p = vehicle.thruster_params
        m = vehicle.n_thrusters
        self.condition = condition
        self.params = p
        self.params_R = condition.resistance_params(p)
        self.a, self.b, self.c = condition.rotor_coefficients(p)
        self.jammed = condition.jammed
        self.any_jammed = bool(np.any(condition.jammed))
        self.thrust_gain = condition.thrust_scale * per_thruster(p.Tnn, m)
        self.torque_scale = condition.torque_scale
        self.two_pi_Jp = TWO_PI * per_thruster(p.Jp, m)

    def thrust(self, n: NDArray) -> NDArray:
        """Delivered thrust [N] for speeds ``n`` ((m,) or (m, k))."""
        g = self.thrust_gain if n.ndim == 1 else self.thrust_gain[:, None]
        return g * np.abs(n) * n

    def current(self, n: NDArray, V: NDArray) -> NDArray:
        """Armature current [A] (Eq. 10 with this condition's resistance) for speeds ``n``
        and voltages ``V``, ``(m,)``; or speeds ``(m, k)`` under held ``(m,)`` voltages."""
        if n.ndim == 1:
            return armature_current(n, V, self.params_R)
        return np.ascontiguousarray(armature_current(n.T, V, self.params_R).T)

    # -- reference path (solve_ivp): only the model functions of auvctl.thruster ----------
    def rotor_rhs(self, n: NDArray, V: NDArray) -> NDArray:
        """Rotor acceleration ``dn/dt`` [rps/s] (paper Eq. 11, 0 for a jammed rotor) for
        speeds ``n`` [rps] and voltages ``V`` [V], ``(m,)``."""
        ndot = (motor_torque(n, V, self.params_R)
                - self.torque_scale * propeller_torque(n, self.params)) / self.two_pi_Jp
        return np.where(self.jammed, 0.0, ndot)

    def delivered_thrust(self, n: NDArray) -> NDArray:
        """Delivered thrust ``s_T T(n)`` [N] for speeds ``n`` [rps], ``(m,)``."""
        return self.condition.thrust_scale * thrust(n, self.params)

    def power(self, n: NDArray, V: NDArray) -> float:
        """Electrical power ``sum V i_a`` [W] drawn at speeds ``n`` [rps] under voltages
        ``V`` [V]."""
        return float(np.sum(electrical_power(n, V, self.params_R)))


def _piece_solve_ivp(
    model: VehicleModel, current: NDArray, plant: Plant, B: NDArray, y: list[float],
    n0: NDArray, V: NDArray, t_a: float, t_b: float, options: SimulationOptions,
) -> tuple[list[float], NDArray, float]:
    """Advance over ``[t_a, t_b]`` with held ``V``: full state with ``solve_ivp`` (DOP853)."""
    from scipy.integrate import solve_ivp

    m = len(n0)
    cur = current if np.any(current) else None

    def rhs(t: float, x: NDArray) -> NDArray:
        n = x[12:12 + m]
        tau = B @ plant.delivered_thrust(n)
        return np.concatenate([model.rhs(t, x[:12], tau, cur), plant.rotor_rhs(n, V),
                               [plant.power(n, V)]])

    x0 = np.concatenate([y, n0, [0.0]])
    sol = solve_ivp(rhs, (t_a, t_b), x0, method="DOP853", rtol=options.rtol,
                    atol=options.atol)
    if not sol.success:
        raise SimulationError(f"solve_ivp failed on [{t_a:.6g}, {t_b:.6g}] s: {sol.message}")
    x = sol.y[:, -1]
    return x[:12].tolist(), x[12:12 + m].copy(), float(x[-1])


# ---------------------------------------------------------------------------------------
# The closed loop
# ---------------------------------------------------------------------------------------
def _state_text(y: list[float] | NDArray, n: NDArray) -> str:
    y = np.asarray(y, dtype=float)
    return (f"eta = {np.array2string(y[:6], precision=4)} [m, rad], "
            f"nu = {np.array2string(y[6:12], precision=4)} [m/s, rad/s], "
            f"n = {np.array2string(np.asarray(n), precision=3)} [rps]")


def six_floats(value: ArrayLike, who: str, t: float) -> NDArray[np.float64]:
    """A controller's or guidance's output as 6 finite floats, or a clear error.

    Parameters
    ----------
    value : array_like
        What the controller (a force [N, N m]) or guidance (a pose [m, rad]) returned.
    who : str
        Its name in the message (``"controller"``, ``"guidance"``).
    t : float
        The control instant it was asked at [s].

    Returns
    -------
    (6,) ndarray

    Raises
    ------
    InputError
        If ``value`` is not 6 finite numbers.
    """
    try:
        out = np.asarray(value, dtype=float).reshape(6)
    except (TypeError, ValueError):
        raise InputError(f"{who} at t = {t:.4f} s: expected 6 numbers, got {value!r}") from None
    if not np.all(np.isfinite(out)):
        raise InputError(f"{who} at t = {t:.4f} s: expected finite values, got {out.tolist()}")
    return out


def check_state(y: list[float], n: NDArray, t: float, options: SimulationOptions) -> None:
    """Stop a diverged run: raise if the state fails a guard of ``options``.

    Parameters
    ----------
    y : list of float or (12,) ndarray
        ``[eta, nu]``: pose in NED [m, rad] and body velocity [m/s, rad/s].
    n : (m,) ndarray
        Rotor speeds [rps].
    t : float
        Time of the state [s], named in the message.
    options : SimulationOptions
        The divergence guards ``max_speed``, ``max_rate`` and ``max_pitch``.

    Raises
    ------
    SimulationError
        For a non-finite state, a body speed or rate beyond its guard, or ``|pitch|``
        beyond ``max_pitch``; the message names the time, the guard and the state.
    """
    problem = None
    if not all(map(math.isfinite, y)) or not np.all(np.isfinite(n)):
        problem = "the state is no longer finite"
    elif max(abs(y[6]), abs(y[7]), abs(y[8])) > options.max_speed:
        problem = f"a body speed exceeds max_speed = {options.max_speed:g} m/s"
    elif max(abs(y[9]), abs(y[10]), abs(y[11])) > options.max_rate:
        problem = f"a body rate exceeds max_rate = {options.max_rate:g} rad/s"
    elif abs(y[4]) > options.max_pitch:
        problem = (f"|pitch| exceeds max_pitch = {options.max_pitch:g} rad (the Euler angles "
                   "are singular at 90 deg)")
    if problem:
        raise SimulationError(f"simulation diverged at t = {t:.4f} s: {problem}; "
                              f"state {_state_text(y, n)}")


@dataclass(frozen=True, eq=False)
class Run:
    """What both loops need: the models, the time grid and the plant in each epoch.

    Attributes
    ----------
    vehicle : Vehicle
        The plant.
    model : VehicleModel
        Its 6-DOF model (mass matrix, configuration matrix ``B``).
    allocator, estimator, controller, guidance
        The loop's allocator, health estimator, controller and guidance, reset for the run.
    time_only : bool
        The guidance is a :class:`~auvctl.guidance.WaypointPath`: ``eta_ref`` is
        precomputed; otherwise the loops fill it from the guidance at each instant.
    options : SimulationOptions
        Integration and divergence guards.
    t_grid : (K + 1,) ndarray
        Control instants [s].
    eta_ref : (K + 1, 6) ndarray
        Pose reference at each instant [m, rad].
    h : float
        Control period [s].
    epoch_starts : list of float
        Start times of the epochs of constant true condition [s], increasing, the first
        ``t_grid[0]``.
    plants : list of Plant
        The plant in each epoch.
    current : (3,) ndarray
        Constant ocean current in NED [m/s].
    V_max : (m,) ndarray
        Supply voltage limit of each thruster [V].
    progress : callable or None
        Called as ``progress(dt)`` with the simulated time advanced since the last call [s].
    """

    vehicle: Vehicle
    model: VehicleModel
    allocator: Allocator
    estimator: HealthEstimator
    controller: Controller
    guidance: Guidance
    time_only: bool  # the guidance is a WaypointPath: eta_ref is precomputed
    options: SimulationOptions
    t_grid: NDArray
    eta_ref: NDArray
    h: float
    epoch_starts: list[float]
    plants: list[Plant]
    current: NDArray
    V_max: NDArray
    progress: Callable[[float], None] | None

    def plant_at(self, t: float) -> Plant:
        """The plant of the epoch that holds time ``t`` [s]."""
        return self.plants[int(np.searchsorted(self.epoch_starts, t, side="right")) - 1]

    def empty_record(self) -> dict[str, NDArray]:
        """Uninitialised arrays, one row per control instant, for every recorded signal."""
        K, m = len(self.t_grid) - 1, self.vehicle.n_thrusters
        shapes = {"eta": 6, "nu": 6, "n": m, "voltage": m, "armature_current": m,
                  "thrust": m, "thrust_command": m, "tau_demand": 6, "tau_allocated": 6,
                  "tau_delivered": 6, "allocation_residual": 6, "effectiveness_estimate": m,
                  "thrust_scale": m}
        rec = {k: np.empty((K + 1, w)) for k, w in shapes.items()}
        rec["saturated"] = np.empty((K + 1, m), dtype=bool)
        rec["energy"] = np.empty(K + 1)
        rec["solve_time"] = np.empty(K + 1)
        return rec


def _stop_reason(t: float, exc: AllocationError) -> str:
    return f"stopped at t = {t:g} s: {exc}"


def loop_reference(run: Run, y: list[float], n: NDArray
                   ) -> tuple[dict, NDArray, tuple[int, str] | None]:
    """The closed loop in Python with ``solve_ivp`` on every piece (the reference).

    Parameters
    ----------
    run : Run
        Models, time grid and plants.
    y : list of float
        Initial ``[eta, nu]`` [m, rad, m/s, rad/s].
    n : (m,) ndarray
        Initial rotor speeds [rps].

    Returns
    -------
    record : dict of str to ndarray
        The signals of :class:`~auvctl.results.SimulationResult` but the time, reference
        and statuses, one row per control instant.
    statuses : (K + 1,) ndarray of str
        Allocation status at each instant.
    stopped : (int, str) or None
        When every thruster was lost: the first instant not run and why (the rows from
        it on are not filled); ``None`` for a complete run.

    Raises
    ------
    SimulationError
        If the run diverges.
    AllocationError
        If no thruster can be allocated at the first instant.
    """
    t_grid, options, m = run.t_grid, run.options, run.vehicle.n_thrusters
    K = len(t_grid) - 1
    B = run.model.B
    change_times = run.epoch_starts[1:]
    rec = run.empty_record()
    statuses: list[str] = []
    V_prev = np.zeros(m)
    T_cmd_prev = np.zeros(m)
    energy = 0.0
    report_every = max(1, K // 200)
    last_reported = float(t_grid[0])
    for k in range(K + 1):
        t = float(t_grid[k])
        plant = run.plant_at(t)
        # 1. health estimate from what the electronics measure
        meas = ThrusterMeasurement(t=t, n=n.copy(), V=V_prev, current=plant.current(n, V_prev),
                                   thrust_command=T_cmd_prev)
        health = run.estimator.update(t, meas)
        # 2-4. guidance, control, allocation, saturation
        eta = np.array(y[:6])
        nu = np.array(y[6:])
        if not run.time_only:
            run.eta_ref[k] = six_floats(run.guidance.reference(t, eta, nu, health), "guidance", t)
        tau_d = six_floats(run.controller.force(t, eta, nu, run.eta_ref[k]), "controller", t)
        try:
            alloc = run.allocator.allocate(tau_d, health)
        except AllocationError as exc:  # every thruster lost: keep the run up to here
            if k == 0:
                raise
            return rec, np.array(statuses), (k, _stop_reason(t, exc))
        V = np.clip(alloc.voltage, -run.V_max, run.V_max)
        T_now = plant.thrust(n)
        rec["eta"][k] = eta
        rec["nu"][k] = nu
        rec["n"][k] = n
        rec["voltage"][k] = V
        rec["armature_current"][k] = plant.current(n, V)
        rec["thrust"][k] = T_now
        rec["thrust_command"][k] = alloc.thrust
        rec["tau_demand"][k] = tau_d
        rec["tau_allocated"][k] = alloc.tau_achieved
        rec["tau_delivered"][k] = B @ T_now
        rec["allocation_residual"][k] = alloc.residual
        rec["saturated"][k] = alloc.saturated
        rec["effectiveness_estimate"][k] = health.effectiveness
        rec["thrust_scale"][k] = plant.condition.thrust_scale
        rec["energy"][k] = energy
        rec["solve_time"][k] = alloc.solve_time_s
        statuses.append(alloc.status)
        if k == K:
            break
        # Plant over [t_k, t_k+1], split at fault times.
        t_next = float(t_grid[k + 1])
        cuts = [t] + [tc for tc in change_times if t < tc < t_next] + [t_next]
        y_start, n_start = y, n
        try:
            for t_a, t_b in zip(cuts[:-1], cuts[1:], strict=True):
                pl = run.plant_at(t_a)
                if pl.any_jammed:
                    n = np.where(pl.jammed, 0.0, n)  # a jam stops the rotor at once
                y, n, de = _piece_solve_ivp(run.model, run.current, pl, B, y, n, V, t_a, t_b,
                                            options)
                energy += de
        except (ValueError, OverflowError, ZeroDivisionError, FloatingPointError) as exc:
            if isinstance(exc, ParameterError | InputError):
                raise
            raise SimulationError(
                f"simulation diverged between t = {t:.4f} s and {t_next:.4f} s "
                f"({type(exc).__name__}: {exc}); state at {t:.4f} s: "
                f"{_state_text(y_start, n_start)}") from exc
        check_state(y, n, t_next, options)
        T_cmd_prev = alloc.thrust
        V_prev = V
        if run.progress is not None and (k + 1) % report_every == 0:
            run.progress(t_next - last_reported)
            last_reported = t_next
    if run.progress is not None and t_grid[-1] > last_reported:
        run.progress(float(t_grid[-1]) - last_reported)
    return rec, np.array(statuses), None


def _plant_row(plant: Plant) -> NDArray:
    m = plant.condition.n_thrusters
    return kernel.plant_row(a=plant.a, b=plant.b, c=plant.c, jammed=plant.jammed,
                            thrust_gain=plant.thrust_gain,
                            Km2pi=TWO_PI * per_thruster(plant.params.Km, m),
                            Ra=per_thruster(plant.params_R.Ra, m),
                            thrust_scale=plant.condition.thrust_scale)


def _allocation_data(setup: AllocationSetup, V_max: NDArray) -> NDArray:
    inv_e_Tnn, k1, k2, V_limit = setup.voltage_map()
    return primitives.allocation_data(lb=setup.lb, ub=setup.ub, inv_e_Tnn=inv_e_Tnn, k1=k1, k2=k2,
                                  V_limit=V_limit, V_max=V_max)


def loop_compiled(run: Run, y: list[float], n: NDArray
                  ) -> tuple[dict, NDArray, tuple[int, str] | None]:
    """The closed loop in compiled code (:mod:`auvctl.simulation_kernel`).

    The plant and the log always run compiled; so does the paper's controller
    (:class:`~auvctl.controller.PaperController`) on a precomputed
    :class:`~auvctl.guidance.WaypointPath` reference. With both, a linear allocator
    (:meth:`~auvctl.allocation.Allocator.linear_form`) and the oracle's health estimate,
    the allocation runs compiled too, one call per stretch of constant estimate (cut about
    200 times for the progress report). Otherwise the estimator, guidance, controller and
    allocator that are Python objects are called from Python once per control instant,
    between compiled control intervals. Only the thrusts and voltages are
    taken from the allocation in the loop; the achieved force, residual, saturation flags
    and status are computed afterwards, per health state, for the whole run at once.

    Parameters
    ----------
    run : Run
        Models, time grid and plants.
    y : list of float
        Initial ``[eta, nu]`` [m, rad, m/s, rad/s].
    n : (m,) ndarray
        Initial rotor speeds [rps].

    Returns
    -------
    record, statuses, stopped
        As :func:`loop_reference`.

    Raises
    ------
    SimulationError
        If the run diverges (the compiled guards, then :func:`check_state` for the message).
    AllocationError
        If no thruster can be allocated at the first instant.
    """
    vehicle, model, t_grid, options = run.vehicle, run.model, run.t_grid, run.options
    m = vehicle.n_thrusters
    K = len(t_grid) - 1
    v = vehicle
    vp = primitives.vehicle_vector(model.M, model.M_inv, v.linear_damping, v.quadratic_damping,
                               v.weight, v.buoyancy, v.r_G, v.r_B, run.current)
    Bm = np.ascontiguousarray(model.B, dtype=float)
    plant = np.ascontiguousarray(np.stack([_plant_row(p) for p in run.plants]))
    starts = np.asarray(run.epoch_starts, dtype=float)
    # The paper's controller on the precomputed reference runs compiled; any other controller
    # or guidance is asked from Python at each instant (then so is the allocator).
    paper = run.time_only and type(run.controller) is PaperController
    g = run.controller.gains if paper else ControllerGains()
    gains = np.array([g.k_rho, g.k_theta, g.k_v, g.k_w, g.v_max, g.w_max])
    limits = np.array([options.max_speed, options.max_rate, options.max_pitch])
    eta_ref = run.eta_ref  # (K + 1, 6) float, C order; filled here for a Python guidance
    t_grid = np.ascontiguousarray(t_grid, dtype=float)
    cols = kernel.log_columns(m)
    log = np.zeros((K + 1, max(c.stop for c in cols.values())))
    state = np.zeros(12 + m + 2)
    state[:12] = y
    state[12:12 + m] = n
    V_max = np.ascontiguousarray(run.V_max, dtype=float)
    no_gain, no_data, zeros = np.zeros((m, 6)), np.zeros((primitives.ALLOC_FIELDS, m)), np.zeros(m)
    flags = kernel.FLAG_PAPER_CONTROLLER if paper else 0

    def advance(k0: int, k1: int, fl: int, V: NDArray, T: NDArray, G: NDArray,
                data: NDArray) -> None:
        code = kernel.run_intervals(k0, k1, fl, state, V, T, G, data, t_grid, eta_ref, gains,
                                    run.h, options.substeps, starts, plant, Bm, vp, limits,
                                    log)
        if code:
            t_bad = float(state[-1])
            check_state(state[:12].tolist(), state[12:12 + m], t_bad, options)
            raise SimulationError(f"simulation diverged at t = {t_bad:.4f} s; state "
                                  f"{_state_text(state[:12], state[12:12 + m])}")

    advance(0, 0, flags | kernel.FLAG_START, zeros, zeros, no_gain, no_data)
    report_every = max(1, K // 200)
    reported = [float(t_grid[0])]

    def report(k_next: int) -> None:
        if run.progress is not None:
            t = float(t_grid[min(k_next, K)])
            run.progress(t - reported[0])
            reported[0] = t

    solve_time = np.full(K + 1, np.nan)
    stopped: tuple[int, str] | None = None  # (first instant not run, why)
    preset: dict[int, str] = {}
    spans: list[tuple[int, int, AllocationSetup]] = []  # rows [a, b) allocated with a setup
    linear_form = getattr(run.allocator, "linear_form", None)  # duck-typed allocators lack it
    form = (linear_form() if linear_form is not None and paper
            and isinstance(run.estimator, OracleHealthEstimator) else None)
    if form is not None:
        fl = flags | (kernel.FLAG_ALLOCATE_SCALE if form[1] else kernel.FLAG_ALLOCATE_CLIP)
        cuts = {0, K + 1} | set(range(report_every, K + 1, report_every))
        cuts |= {int(np.searchsorted(t_grid, tc, side="left"))
                 for tc in run.estimator.change_times() if t_grid[0] < tc <= t_grid[-1]}
        edges = sorted(cuts)
        for k0, k1 in zip(edges[:-1], edges[1:], strict=True):
            health = run.estimator.update(float(t_grid[k0]), None)
            try:
                setup = run.allocator.setup(health)
            except AllocationError as exc:  # every thruster lost: keep the run up to here
                if k0 == 0:
                    raise
                stopped = (k0, _stop_reason(float(t_grid[k0]), exc))
                break
            G, _ = linear_form(health)
            advance(k0, k1, fl, zeros, zeros, np.ascontiguousarray(G, dtype=float),
                    _allocation_data(setup, V_max))
            spans.append((k0, k1, setup))
            if k1 % report_every == 0 or k1 == K + 1:
                report(k1)
    else:
        c_n, c_meas, c_V = cols["n"], cols["measured_current"], cols["voltage"]
        c_tau = cols["tau_demand"]
        oracle = isinstance(run.estimator, OracleHealthEstimator)
        T_prev = zeros
        setups: list[AllocationSetup] = []
        data_of: dict[int, NDArray] = {}  # voltage map per setup (id -> alloc rows)
        fl = flags | kernel.FLAG_VOLTAGE_FROM_THRUST
        for k in range(K + 1):
            t = float(t_grid[k])
            meas = None if oracle else ThrusterMeasurement(
                t=t, n=log[k, c_n].copy(), V=log[k - 1, c_V].copy() if k else zeros,
                current=log[k, c_meas].copy(), thrust_command=T_prev)
            health = run.estimator.update(t, meas)
            if not paper:
                eta, nu = log[k, cols["eta"]].copy(), log[k, cols["nu"]].copy()
                if not run.time_only:
                    eta_ref[k] = six_floats(run.guidance.reference(t, eta, nu, health),
                                            "guidance", t)
                log[k, c_tau] = six_floats(run.controller.force(t, eta, nu, eta_ref[k]),
                                           "controller", t)
            try:
                alloc = run.allocator.allocate(log[k, c_tau], health)
            except AllocationError as exc:  # every thruster lost: keep the run up to here
                if k == 0:
                    raise
                stopped = (k, _stop_reason(t, exc))
                break
            setup = alloc.setup
            data = data_of.get(id(setup))
            if data is None:
                data = data_of[id(setup)] = _allocation_data(setup, V_max)
            solve_time[k] = alloc.solve_time_s
            if alloc.preset_status is not None:
                preset[k] = alloc.preset_status
            setups.append(setup)
            T_prev = alloc.thrust
            advance(k, k + 1, fl, zeros, T_prev, no_gain, data)
            if (k + 1) % report_every == 0:
                report(k + 1)
        start = 0
        for k in range(1, len(setups) + 1):
            if k == len(setups) or setups[k] is not setups[start]:
                spans.append((start, k, setups[start]))
                start = k
    if run.progress is not None and reported[0] < t_grid[-1]:
        report(K)

    if stopped is not None:  # only the instants before the stop were logged
        K = stopped[0] - 1
        log, solve_time = log[:K + 1], solve_time[:K + 1]
    rec = {name: np.ascontiguousarray(log[:, cols[name]]) for name in (
        "eta", "nu", "n", "voltage", "armature_current", "thrust", "thrust_command",
        "tau_demand", "tau_delivered", "thrust_scale")}
    rec["energy"] = np.ascontiguousarray(log[:, cols["energy"]][:, 0])
    rec["solve_time"] = solve_time
    rec["tau_allocated"] = rec["thrust_command"] @ Bm.T
    rec["allocation_residual"] = rec["tau_allocated"] - rec["tau_demand"]
    rec["saturated"] = np.empty((K + 1, m), dtype=bool)
    rec["effectiveness_estimate"] = np.empty((K + 1, m))
    statuses = np.empty(K + 1, dtype="<U10")
    for k0, k1, setup in spans:
        rows = slice(k0, k1)
        rec["saturated"][rows] = setup.at_bound(rec["thrust_command"][rows])
        rec["effectiveness_estimate"][rows] = setup.health.effectiveness
        statuses[rows] = setup.statuses(rec["tau_demand"][rows],
                                        rec["allocation_residual"][rows])
    for k, st in preset.items():
        if k <= K:
            statuses[k] = st
    return rec, statuses, stopped
