"""Closed-loop nonlinear simulation, as in the paper's Fig. 6.

At each control instant ``t_k = t_0 + k h`` (control rate ``1/h``):

1. the health estimator (:mod:`auvctl.faults`) gives the allocator's belief;
2. guidance (:mod:`auvctl.guidance`) gives the pose reference;
3. the controller (:mod:`auvctl.controller`) computes the force demand ``tau_d``;
4. the allocator (:mod:`auvctl.allocation`) turns it into thrusts and, through the inverse
   steady-state thruster map, voltages; these are saturated at ``+-V_max`` and held
   (zero-order hold) until ``t_k+1``.

Between control instants the plant evolves: each thruster's rotor speed ``n`` follows the DC
motor + propeller dynamics (:func:`auvctl.thruster.thruster_rhs`) under its held voltage and
its *true* condition (:class:`~auvctl.faults.ThrusterCondition`), the delivered thrusts
``T_i = s_T,i Tnn |n_i| n_i`` act on the vehicle through ``tau = B T``, and the vehicle moves
by :meth:`auvctl.vehicle.VehicleModel.rhs`. The state is ``[eta (6), nu (6), n (m)]``.

Integration (``integrator="zoh-exact"``, the default)
-----------------------------------------------------
The rotor time constant is about 0.05 s, the vehicle's are seconds (and its lightly damped
roll oscillation has a period of 1.1 s). Two facts make the stiff part cheap and exact:

- with the water's advance speed neglected (paper Eqs. 7-8), the rotor dynamics do not
  depend on the vehicle state at all, and
- under a held voltage each rotor obeys a scalar Riccati equation,
  ``dn/dt = a V - b n - c |n| n``, whose solution is known in closed form
  (:func:`auvctl.thruster.rotor_speed_zoh`; exponential form when the discriminant is
  positive, tangent form otherwise, split where ``n`` crosses zero).

So the rotor speeds -- hence the thrust ``tau(t)`` over the interval -- are evaluated
exactly, and only the non-stiff vehicle equations are integrated, by the classical 4th-order
Runge-Kutta method with ``substeps`` steps per control interval, the thrust taken at each
stage time from the exact rotor solution. The step is limited by accuracy only (RK4 is
stable to ``|lambda h| < 2.8``; the fastest vehicle mode, roll at 5.7 rad/s, gives
``lambda h = 0.29`` at the default 0.05 s). Intervals are split at fault times, so a fault in
mid-interval changes the plant exactly when it happens.

This loop runs as compiled code (:mod:`auvctl.simulation_kernel`, Numba): the rotor
solution, the vehicle right-hand side, the RK4 steps, thrust, current and energy, the
paper's controller and the logging; also the allocation when the allocator is a fixed
linear map per health state (pseudo-inverse, closed forms) and the health estimate is the
oracle's. Any other allocator or estimator is called from Python once per control instant
between compiled intervals. Tests check each compiled piece against the model functions to
1e-12 and the whole loop against ``solve_ivp``.

``integrator="solve_ivp"`` integrates the full state ``[eta, nu, n]`` (plus the energy) with
:func:`scipy.integrate.solve_ivp` (DOP853, ``rtol``/``atol`` from the options) over each
piece of each control interval, with the held input, using only the model functions of
:mod:`auvctl.vehicle` and :mod:`auvctl.thruster`. It is the independent reference the tests
compare against; it is about two orders of magnitude slower.

A run that diverges (a non-finite state, a speed or rate beyond the limits of
:class:`SimulationOptions`, pitch near +-90 deg) stops with a
:class:`~auvctl.exceptions.SimulationError` that names the time and the state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import simulation_kernel as kernel
from .allocation import AllocationSetup, Allocator
from .controller import Controller, ControllerGains, PaperController
from .exceptions import AllocationError, InputError, ParameterError, SimulationError
from .faults import (
    FaultSchedule,
    HealthEstimator,
    OracleHealthEstimator,
    ThrusterCondition,
    ThrusterMeasurement,
)
from .guidance import Guidance, WaypointPath
from .health import ThrusterHealth
from .params import Vehicle
from .results import FaultRecord, SimulationResult
from .thruster import (
    TWO_PI,
    armature_current,
    electrical_power,
    motor_torque,
    per_thruster,
    propeller_torque,
    thrust,
    thrust_bounds,
)
from .vehicle import VehicleModel

__all__ = [
    "SimulationOptions",
    "simulate",
    "INTEGRATORS",
    "DEFAULT_CONTROL_RATE",
    "DEFAULT_MAX_STEPS",
    "MAX_RK4_STEP",
    "check_run_size",
]

#: Integration methods of :func:`simulate`.
INTEGRATORS: tuple[str, ...] = ("zoh-exact", "solve_ivp")

#: Default control rate [Hz]. The paper gives none. The controller's fastest loops (velocity
#: and rate, ``k_v / M`` = 1000 / 439 ... 1000 / 701 1/s and ``k_w / I`` = 1000 / 393 1/s)
#: close at about 1.4-2.5 rad/s; sampling at 10 Hz puts ``omega_c h`` at 0.14-0.25, inside
#: the 0.15-0.5 that Astrom & Wittenmark (Computer-Controlled Systems, sec. 3.4/8.2)
#: recommend for a sampled controller designed in continuous time, and it is a common rate
#: for AUV autopilots (and DVL updates). The ZOH then adds about h/2 = 0.05 s of delay,
#: comparable to the thruster's own lag.
DEFAULT_CONTROL_RATE = 10.0

#: Default largest run, in integration steps (control steps x substeps). One control step
#: stores about 100 numbers (0.8 kB for six thrusters) and takes about 0.1 ms, so 1e6 steps
#: -- 500,000 control steps, 14 h of vehicle time at the default 10 Hz with 2 substeps --
#: is about 0.4 GB and a minute or two; a larger request is almost always a typo.
DEFAULT_MAX_STEPS = 1_000_000
#: Longest RK4 step of the vehicle equations accepted by ``zoh-exact`` [s]. RK4 is stable
#: to ``|lambda h| < 2.8``; the paper vehicle's fastest mode (roll, 5.7 rad/s) puts that
#: limit at 0.49 s, and accuracy is lost well before. The default step is 0.05 s.
MAX_RK4_STEP = 0.25


@dataclass(frozen=True)
class SimulationOptions:
    """How the closed loop is sampled and integrated.

    Attributes
    ----------
    control_rate : float, default 10
        Controller sampling rate [Hz] (see :data:`DEFAULT_CONTROL_RATE`).
    substeps : int, default 2
        RK4 steps of the vehicle equations per control interval (``zoh-exact`` only); 2 at
        10 Hz is a 0.05 s step. Halving the step changes the paper's 500 s missions by
        well under 1 mm (docs/simulation.rst, tests/test_simulation.py).
    integrator : {"zoh-exact", "solve_ivp"}, default "zoh-exact"
        See the module docstring.
    rtol, atol : float, default 1e-10
        Tolerances of ``solve_ivp``.
    max_speed : float, default 20
        Divergence guard on ``|u|, |v|, |w|`` [m/s]: ten times anything the thrusters can
        sustain (2 m/s in surge).
    max_rate : float, default 20
        Divergence guard on ``|p|, |q|, |r|`` [rad/s].
    max_pitch : float, default 1.4
        Divergence guard on ``|theta|`` [rad] (80 deg; the Euler angles are singular at 90).
    max_steps : int, default 1_000_000
        Largest run accepted, in integration steps (control steps times ``substeps``),
        checked before anything is allocated (:data:`DEFAULT_MAX_STEPS`). Raise it for a
        longer run.

    Raises
    ------
    ParameterError
        For a value of the wrong type or out of range (tolerances in [1e-13, 0.1]).
    """

    control_rate: float = DEFAULT_CONTROL_RATE
    substeps: int = 2
    integrator: Literal["zoh-exact", "solve_ivp"] = "zoh-exact"
    rtol: float = 1e-10
    atol: float = 1e-10
    max_speed: float = 20.0
    max_rate: float = 20.0
    max_pitch: float = 1.4
    max_steps: int = DEFAULT_MAX_STEPS

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "integrator":
                if value not in INTEGRATORS:
                    raise ParameterError(f"integrator: expected one of "
                                         f"{', '.join(INTEGRATORS)}, got {value!r}")
            elif f.name in ("substeps", "max_steps"):
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise ParameterError(f"{f.name}: expected an integer >= 1, got {value!r}")
            elif f.name in ("rtol", "atol"):
                if (isinstance(value, bool) or not isinstance(value, int | float)
                        or not 1e-13 <= value <= 0.1):
                    raise ParameterError(f"{f.name}: expected a tolerance in [1e-13, 0.1], "
                                         f"got {value!r}")
            elif (isinstance(value, bool) or not isinstance(value, int | float)
                  or not math.isfinite(value) or value <= 0):
                raise ParameterError(f"{f.name}: expected a positive finite number, got "
                                     f"{value!r}")


# ---------------------------------------------------------------------------------------
# The plant over one piece of a control interval
# ---------------------------------------------------------------------------------------
class _Plant:
    """Thrusters in one true condition: coefficients used by both integrators."""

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
        ndot = (motor_torque(n, V, self.params_R)
                - self.torque_scale * propeller_torque(n, self.params)) / self.two_pi_Jp
        return np.where(self.jammed, 0.0, ndot)

    def delivered_thrust(self, n: NDArray) -> NDArray:
        return self.condition.thrust_scale * thrust(n, self.params)

    def power(self, n: NDArray, V: NDArray) -> float:
        return float(np.sum(electrical_power(n, V, self.params_R)))


def _piece_solve_ivp(
    model: VehicleModel, current: NDArray, plant: _Plant, B: NDArray, y: list[float],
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


def _six(value: ArrayLike, who: str, t: float) -> NDArray[np.float64]:
    """A controller's or guidance's output as 6 finite floats, or a clear error."""
    try:
        out = np.asarray(value, dtype=float).reshape(6)
    except (TypeError, ValueError):
        raise InputError(f"{who} at t = {t:.4f} s: expected 6 numbers, got {value!r}") from None
    if not np.all(np.isfinite(out)):
        raise InputError(f"{who} at t = {t:.4f} s: expected finite values, got {out.tolist()}")
    return out


def _check_state(y: list[float], n: NDArray, t: float, options: SimulationOptions) -> None:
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


def check_run_size(duration: float, options: SimulationOptions) -> int:
    """Check that a run of ``duration`` [s] fits :attr:`SimulationOptions.max_steps` and
    that its RK4 step is at most :data:`MAX_RK4_STEP`; return its integration steps.

    Parameters
    ----------
    duration : float
        Length of the run [s].
    options : SimulationOptions
        Control rate, substeps, integrator and ``max_steps``.

    Returns
    -------
    int
        Control steps times substeps.

    Raises
    ------
    ParameterError
        If the run is too large (the message gives the sizes and what to change) or its
        integration step too long.
    """
    control_steps = max(1.0, math.ceil(duration * options.control_rate - 1e-9))
    steps = control_steps * options.substeps
    if not math.isfinite(steps) or steps > options.max_steps:
        raise ParameterError(
            f"the run is too large: {duration:g} s at {options.control_rate:g} Hz with "
            f"{options.substeps} substeps is {steps:.3g} integration steps, more than "
            f"max_steps = {options.max_steps} (a limit checked before any memory is "
            "allocated); shorten the duration, lower control_rate or substeps, or raise "
            "simulation.max_steps")
    rk4_step = 1.0 / (options.control_rate * options.substeps)
    if options.integrator == "zoh-exact" and min(rk4_step, duration) > MAX_RK4_STEP:
        raise ParameterError(
            f"the RK4 step 1 / (control_rate x substeps) = {rk4_step:.3g} s is longer than "
            f"{MAX_RK4_STEP:g} s, where the integration is no longer accurate or stable; "
            "raise control_rate or substeps")
    return int(steps)


@dataclass(frozen=True, eq=False)
class _Run:
    """What both loops need: the models, the time grid and the plant in each epoch."""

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
    plants: list[_Plant]
    current: NDArray
    V_max: NDArray
    progress: Callable[[float], None] | None

    def plant_at(self, t: float) -> _Plant:
        return self.plants[int(np.searchsorted(self.epoch_starts, t, side="right")) - 1]

    def empty_record(self) -> dict[str, NDArray]:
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


def _loop_reference(run: _Run, y: list[float], n: NDArray
                    ) -> tuple[dict, NDArray, tuple[int, str] | None]:
    """The closed loop in Python with ``solve_ivp`` on every piece (the reference)."""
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
            run.eta_ref[k] = _six(run.guidance.reference(t, eta, nu, health), "guidance", t)
        tau_d = _six(run.controller.force(t, eta, nu, run.eta_ref[k]), "controller", t)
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
        _check_state(y, n, t_next, options)
        T_cmd_prev = alloc.thrust
        V_prev = V
        if run.progress is not None and (k + 1) % report_every == 0:
            run.progress(t_next - last_reported)
            last_reported = t_next
    if run.progress is not None and t_grid[-1] > last_reported:
        run.progress(float(t_grid[-1]) - last_reported)
    return rec, np.array(statuses), None


def _plant_row(plant: _Plant) -> NDArray:
    m = plant.condition.n_thrusters
    return kernel.plant_row(a=plant.a, b=plant.b, c=plant.c, jammed=plant.jammed,
                            thrust_gain=plant.thrust_gain,
                            Km2pi=TWO_PI * per_thruster(plant.params.Km, m),
                            Ra=per_thruster(plant.params_R.Ra, m),
                            thrust_scale=plant.condition.thrust_scale)


def _allocation_data(setup: AllocationSetup, V_max: NDArray) -> NDArray:
    inv_e_Tnn, k1, k2, V_limit = setup.voltage_map()
    return kernel.allocation_data(lb=setup.lb, ub=setup.ub, inv_e_Tnn=inv_e_Tnn, k1=k1, k2=k2,
                                  V_limit=V_limit, V_max=V_max)


def _loop_compiled(run: _Run, y: list[float], n: NDArray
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
    """
    vehicle, model, t_grid, options = run.vehicle, run.model, run.t_grid, run.options
    m = vehicle.n_thrusters
    K = len(t_grid) - 1
    v = vehicle
    vp = kernel.vehicle_vector(model.M, model.M_inv, v.linear_damping, v.quadratic_damping,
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
    no_gain, no_data, zeros = np.zeros((m, 6)), np.zeros((kernel.ALLOC_FIELDS, m)), np.zeros(m)
    flags = kernel.FLAG_PAPER_CONTROLLER if paper else 0

    def advance(k0: int, k1: int, fl: int, V: NDArray, T: NDArray, G: NDArray,
                data: NDArray) -> None:
        code = kernel.run_intervals(k0, k1, fl, state, V, T, G, data, t_grid, eta_ref, gains,
                                    run.h, options.substeps, starts, plant, Bm, vp, limits,
                                    log)
        if code:
            t_bad = float(state[-1])
            _check_state(state[:12].tolist(), state[12:12 + m], t_bad, options)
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
                    eta_ref[k] = _six(run.guidance.reference(t, eta, nu, health), "guidance", t)
                log[k, c_tau] = _six(run.controller.force(t, eta, nu, eta_ref[k]),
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


def simulate(
    vehicle: Vehicle,
    path: Guidance,
    allocator: Allocator,
    *,
    duration: float,
    gains: ControllerGains | None = None,
    controller: Controller | None = None,
    faults: FaultSchedule | None = None,
    ocean_current: ArrayLike = (0.0, 0.0, 0.0),
    options: SimulationOptions | None = None,
    health_estimator: HealthEstimator | None = None,
    eta0: ArrayLike | None = None,
    nu0: ArrayLike | None = None,
    n0: ArrayLike | None = None,
    t0: float = 0.0,
    metadata: dict[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Run the closed loop of the paper's Fig. 6 and record it.

    Parameters
    ----------
    vehicle : Vehicle
        The plant (rigid body, hydrodynamics, thrusters).
    path : Guidance
        Guidance: the pose reference. A :class:`~auvctl.guidance.WaypointPath` (the paper's
        time-parameterised reference, evaluated for the whole run at once) or any object
        with the :class:`~auvctl.guidance.Guidance` methods, asked once per control instant.
    allocator : Allocator
        Any allocator of :mod:`auvctl.allocation`, built for ``vehicle``; its
        :meth:`~auvctl.allocation.Allocator.reset` is called before the run.
    duration : float
        Length of the run [s], > 0.
    gains : ControllerGains, optional
        Gains and limits of the paper's controller (:class:`~auvctl.controller.PaperController`);
        the paper's by default. Not together with ``controller``.
    controller : Controller, optional
        Any object with the :class:`~auvctl.controller.Controller` methods; default
        ``PaperController(gains)``.
    faults : FaultSchedule, optional
        Thruster faults; none by default.
    ocean_current : (3,) array_like, default (0, 0, 0)
        Constant, irrotational ocean current in NED [m/s].
    options : SimulationOptions, optional
        Control rate and integration.
    health_estimator : HealthEstimator, optional
        The allocator's source of thruster health; by default an
        :class:`~auvctl.faults.OracleHealthEstimator` on ``faults`` (instant, perfect
        detection unless a fault has a ``detection_delay``).
    eta0, nu0 : (6,) array_like, optional
        Initial pose [m, rad] and body velocity [m/s, rad/s]; default the reference at
        ``t0`` (for a guidance other than a ``WaypointPath``: its reference for a vehicle at
        the origin, at rest, healthy), at rest.
    n0 : (m,) array_like, optional
        Initial propeller speeds [rps]; default 0.
    t0 : float, default 0
        Start time [s].
    metadata : dict, optional
        Extra JSON-able entries for the result's metadata (scenario name, ...).
    progress : callable, optional
        Called as ``progress(dt)`` with the simulated time advanced since the last call [s],
        about 200 times per run.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ParameterError
        For a fault on a thruster the vehicle lacks, a fault outside the run, a non-positive
        duration, or initial values of the wrong shape.
    InputError
        For ``gains`` and ``controller`` given together, or a controller or guidance that
        returns something other than 6 finite numbers.
    SimulationError
        If the run diverges; the message names the time and the state.
    AllocationError
        If no thruster can be allocated at the start of the run. When every thruster is
        lost later (or declared lost by the health estimator), the run is not an error: it
        ends at the last control instant before, and the result's metadata say so
        (``completed`` false, ``stop_reason`` naming the time and the thrusters).
    """
    wall0 = time.perf_counter()
    if controller is None:
        controller = PaperController(gains or ControllerGains())
    elif gains is not None:
        raise InputError("simulate: give gains (for the paper's controller) or a controller, "
                         "not both")
    faults = faults or FaultSchedule()
    options = options or SimulationOptions()
    m = vehicle.n_thrusters
    if allocator.m != m:
        raise ParameterError(f"the allocator is built for {allocator.m} thrusters, the vehicle "
                             f"{vehicle.name!r} has {m}")
    if not math.isfinite(duration) or duration <= 0:
        raise ParameterError(f"duration: expected a positive number of seconds, got "
                             f"{duration!r}")
    t_end = t0 + duration
    faults.validate(vehicle, t0, t_end)
    try:
        current = np.array(ocean_current, dtype=float).reshape(3)
    except ValueError as exc:
        raise ParameterError(f"ocean current: expected [north, east, down] in m/s, got "
                             f"{ocean_current!r}") from exc
    if not np.all(np.isfinite(current)):
        raise ParameterError(f"ocean current: expected finite values, got {current.tolist()}")
    estimator = health_estimator or OracleHealthEstimator(faults)

    # Time grid: control instants every h, the last one at t_end. The size of the run is
    # checked before anything is allocated.
    h = 1.0 / options.control_rate
    check_run_size(duration, options)
    K = max(1, math.ceil(duration / h - 1e-9))
    t_grid = t0 + h * np.arange(K + 1)
    t_grid[-1] = t_end
    # The paper's time-only reference is evaluated for the whole run at once; any other
    # guidance is asked at each control instant, with the state and the health estimate.
    time_only = (isinstance(path, WaypointPath)
                 and type(path).reference is WaypointPath.reference)
    if time_only:
        eta_ref_all = np.ascontiguousarray(path.eta_ref(t_grid), dtype=float)
    else:
        eta_ref_all = np.empty((K + 1, 6))
        path.reset(vehicle, t0)
        eta_ref_all[0] = _six(path.reference(t0, np.zeros(6), np.zeros(6),
                                             ThrusterHealth.healthy(vehicle)), "guidance", t0)

    def initial(value: ArrayLike | None, default: NDArray, size: int, what: str) -> NDArray:
        if value is None:
            return default
        arr = np.asarray(value, dtype=float)
        if arr.shape != (size,) or not np.all(np.isfinite(arr)):
            raise ParameterError(f"initial {what}: expected {size} finite numbers, got "
                                 f"{np.asarray(value).tolist()}")
        return arr

    eta = initial(eta0, eta_ref_all[0].copy(), 6, "eta [m, rad]")
    nu = initial(nu0, np.zeros(6), 6, "nu [m/s, rad/s]")
    n = initial(n0, np.zeros(m), m, "n [rps]")

    model = VehicleModel(vehicle)
    V_max = per_thruster(vehicle.thruster_params.V_max, m)

    # Epochs of constant true condition, and the plant for each.
    change_times = [tc for tc in faults.change_times() if t0 < tc < t_end]
    epoch_starts = [t0] + change_times
    plants = [_Plant(vehicle, faults.condition_at(ts, m)) for ts in epoch_starts]

    def plant_at(t: float) -> _Plant:
        return plants[int(np.searchsorted(epoch_starts, t, side="right")) - 1]

    y = [*eta.tolist(), *nu.tolist()]
    _check_state(y, n, t0, options)
    plant = plant_at(t0)
    if plant.any_jammed:
        n = np.where(plant.jammed, 0.0, n)
    estimator.reset(vehicle, t0)
    allocator.reset()
    controller.reset(vehicle, t0)
    if not time_only:
        path.reset(vehicle, t0)  # again: the default initial pose asked it once already
    run = _Run(vehicle=vehicle, model=model, allocator=allocator, estimator=estimator,
               controller=controller, guidance=path, time_only=time_only, options=options,
               t_grid=t_grid, eta_ref=eta_ref_all, h=h, epoch_starts=epoch_starts,
               plants=plants, current=current, V_max=V_max, progress=progress)
    if options.integrator == "zoh-exact":
        rec, statuses, stopped = _loop_compiled(run, y, n)
    else:
        rec, statuses, stopped = _loop_reference(run, y, n)
    if stopped is not None:  # every thruster lost: the run ends at the last instant before
        k_stop = stopped[0]
        rec = {name: values[:k_stop] for name, values in rec.items()}
        statuses = statuses[:k_stop]
        t_grid, eta_ref_all = t_grid[:k_stop], eta_ref_all[:k_stop]

    wall = time.perf_counter() - wall0
    meta: dict[str, Any] = {
        "integrator": options.integrator,
        "substeps": options.substeps,
        "control_rate_hz": options.control_rate,
        "duration_s": duration,
        "t0_s": t0,
        "ocean_current_ned_m_s": current.tolist(),
        "controller": type(controller).__name__,
        "guidance": type(path).__name__,
    }
    if isinstance(controller, PaperController):
        meta["gains"] = {fl.name: getattr(controller.gains, fl.name)
                         for fl in fields(controller.gains)}
    if isinstance(path, WaypointPath):
        meta["path"] = {"speed_m_s": path.speed, "holds_s": path.holds.tolist(),
                        "heading_rad": path.heading, "start_time_s": path.start_time}
    meta.update(metadata or {})
    names = vehicle.thruster_names
    records = tuple(
        FaultRecord(thruster=names[fl.thruster], time=fl.time, kind=fl.kind,
                    options=dict(fl.options), detection_delay=fl.detection_delay,
                    end_time=fl.end_time, description=fl.describe(names))
        for fl in faults.faults)
    return SimulationResult(
        t=t_grid, eta_ref=eta_ref_all, allocation_status=statuses, **rec,
        vehicle=vehicle.name, thruster_names=tuple(names),
        thrust_max=thrust_bounds(vehicle.thruster_params)[1], V_max=V_max.copy(),
        allocator=allocator.method, faults=records,
        waypoints=getattr(path, "waypoints", np.zeros((0, 3))),
        health_estimator=type(estimator).__name__, wall_time_s=wall,
        completed=stopped is None, stop_reason="" if stopped is None else stopped[1],
        metadata=meta)
