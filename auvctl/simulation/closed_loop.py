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

This loop runs as compiled code (:mod:`auvctl.simulation.kernel`, Numba, on the compiled
model functions of :mod:`auvctl.rotor`, :mod:`auvctl.vehicle` and :mod:`auvctl.controller`,
the same ones the Python API calls): the rotor solution, the vehicle right-hand
side, the RK4 steps, thrust, current and energy, the paper's controller and the logging;
on the precomputed path with the oracle's health estimate also the reconfigurable LQR and
any state-space controller (:class:`~auvctl.linear.adapters.LTIController`), and the
allocation when the allocator is a fixed linear map per health state (pseudo-inverse,
closed forms), the fast QP or the prioritised QP (:mod:`auvctl.simulation.compiled`). Any
other guidance, controller, allocator or estimator is called from Python once per control
instant between compiled intervals. The tests check the model functions against
independent forms of each equation and the whole loop against ``solve_ivp``.

A thruster whose driver limits its current (``ThrusterParams.I_max``; none by default, as
in the paper) has its voltage lowered so that ``|i_a| <= I_max``
(:func:`auvctl.thruster.current_limited_voltage`), continuously within each interval, in
both loops: the exact rotor solution continues through the limit in closed form
(:func:`auvctl.rotor.rotor_speed_limited`), and ``solve_ivp`` integrates the limited
right-hand side.

``integrator="solve_ivp"`` integrates the full state ``[eta, nu, n]`` (plus the energy) with
:func:`scipy.integrate.solve_ivp` (DOP853, ``rtol``/``atol`` from the options) over each
piece of each control interval, with the held input, using only the model functions of
:mod:`auvctl.vehicle` and :mod:`auvctl.thruster`. It is the independent reference the tests
compare against; it is about two orders of magnitude slower.

A run that diverges (a non-finite state, a speed or rate beyond the limits of
:class:`SimulationOptions`, pitch near +-90 deg) stops with a
:class:`~auvctl.exceptions.SimulationError` that names the time and the state.

This module holds :func:`simulate`, the entry point: it checks the inputs and sets up the
run. Both loops are in :mod:`auvctl.simulation.plant`; :class:`SimulationOptions`,
:func:`check_run_size` and the constants they use are defined in
:mod:`auvctl.simulation.options` and importable from here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..allocation import Allocator
from ..controller import Controller, ControllerGains, PaperController
from ..exceptions import InputError, ParameterError
from ..faults import FaultRecord, FaultSchedule
from ..guidance import Guidance, WaypointPath
from ..health import HealthEstimator, OracleHealthEstimator, ThrusterHealth
from ..params import Vehicle
from ..vehicle import VehicleModel
from .compiled import loop_compiled
from .diagnostics import run_warnings
from .options import SimulationOptions, check_run_size
from .plant import Plant, Run, check_state, six_floats
from .reference import loop_reference
from .result import SimulationResult

__all__ = ["simulate"]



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
    elif not isinstance(controller, Controller):
        raise InputError(
            f"simulate: controller: expected an object with reset(vehicle, t0) and "
            f"force(t, eta, nu, eta_ref) (auvctl.controller.Controller), got "
            f"{type(controller).__module__}.{type(controller).__name__}; wrap a "
            "python-control system as auvctl.linear.adapters.LTIController(sys) (input: "
            "the body-axes tracking error, and nu with 12 inputs; output: tau_d) and a "
            "function f(t, eta, nu, eta_ref) -> tau_d as FunctionController(f)")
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
        eta_ref_all[0] = six_floats(path.reference(t0, np.zeros(6), np.zeros(6),
                                                   ThrusterHealth.healthy(vehicle)),
                                    "guidance", t0)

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

    # Epochs of constant true condition, and the plant for each.
    change_times = [tc for tc in faults.change_times() if t0 < tc < t_end]
    epoch_starts = [t0] + change_times
    plants = [Plant(vehicle, faults.condition_at(ts, m)) for ts in epoch_starts]

    def plant_at(t: float) -> Plant:
        return plants[int(np.searchsorted(epoch_starts, t, side="right")) - 1]

    y = [*eta.tolist(), *nu.tolist()]
    check_state(y, n, t0, options)
    plant = plant_at(t0)
    if plant.any_jammed:
        n = np.where(plant.jammed, 0.0, n)
    estimator.reset(vehicle, t0)
    allocator.reset()
    controller.reset(vehicle, t0)
    if not time_only:
        path.reset(vehicle, t0)  # again: the default initial pose asked it once already
    run = Run(vehicle=vehicle, model=model, allocator=allocator, estimator=estimator,
               controller=controller, guidance=path, time_only=time_only, options=options,
               t_grid=t_grid, eta_ref=eta_ref_all, h=h, epoch_starts=epoch_starts,
               plants=plants, current=current, progress=progress)
    if options.integrator == "zoh-exact":
        rec, statuses, stopped = loop_compiled(run, y, n)
    else:
        rec, statuses, stopped = loop_reference(run, y, n)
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
    # The bounds the allocator used; an allocator of the user's own that does not say them
    # (the protocol asks only for allocate/reset) gets the vehicle's healthy bounds.
    problem = getattr(allocator, "problem", None)
    lower, upper = ((problem.lower, problem.upper) if problem is not None
                    else vehicle.thrust_bounds())
    result = SimulationResult(
        t=t_grid, eta_ref=eta_ref_all, allocation_status=statuses, **rec,
        vehicle=vehicle.name, thruster_names=tuple(names),
        thrust_min=lower, thrust_max=upper,
        V_max=np.array(vehicle.V_max),
        allocator=allocator.method, faults=records,
        waypoints=getattr(path, "waypoints", np.zeros((0, 3))),
        health_estimator=type(estimator).__name__, wall_time_s=wall,
        completed=stopped is None, stop_reason="" if stopped is None else stopped[1],
        metadata=meta,
        pwm=vehicle.pwm_commands(rec["voltage"]) if vehicle.has_esc else np.zeros((0, m)))
    return replace(result, warnings=tuple(run_warnings(result)))
