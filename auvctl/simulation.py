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
mid-interval changes the plant exactly when it happens. The vehicle right-hand side is
written out in scalar arithmetic (:func:`_vehicle_rhs_scalar`) because a 12-state numpy
right-hand side spends its time in call overhead; a test checks it against
:meth:`~auvctl.vehicle.VehicleModel.rhs`.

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

from .allocation import Allocator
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
    rotor_speed_zoh,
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
# Vehicle right-hand side in scalar arithmetic
# ---------------------------------------------------------------------------------------
def _vehicle_rhs_scalar(
    model: VehicleModel, ocean_current: ArrayLike
) -> Callable[[list[float], list[float]], list[float]]:
    """``f(x, tau) -> x_dot`` for the 12 vehicle states, as plain-float lists.

    The same equations as :meth:`VehicleModel.rhs` (Fossen 2021: Eq. 2.18 / 2.41 for J,
    Thm. 3.2 for C, Eq. 4.6 for g; constant irrotational current as in section 10.3),
    written out term by term; about 15 times faster than the numpy version for one state.
    """
    v = model.vehicle
    Mr = [[float(x) for x in row] for row in model.M]
    Mir = [[float(x) for x in row] for row in model.M_inv]
    lin = [float(-x) for x in v.linear_damping]
    quad = [float(-x) for x in v.quadratic_damping]
    W, Bf = float(v.weight), float(v.buoyancy)
    xg, yg, zg = (float(x) for x in v.r_G)
    xb, yb, zb = (float(x) for x in v.r_B)
    WB = W - Bf
    gy = yg * W - yb * Bf
    gz = zg * W - zb * Bf
    gx = xg * W - xb * Bf
    vcn, vce, vcd = (float(x) for x in np.asarray(ocean_current, dtype=float))
    has_current = (vcn, vce, vcd) != (0.0, 0.0, 0.0)
    cos, sin = math.cos, math.sin

    def f(x: list[float], tau: list[float]) -> list[float]:
        _, _, _, phi, th, psi, u, vv, w, p, q, r = x
        cf, sf, ct, st, cp, sp = cos(phi), sin(phi), cos(th), sin(th), cos(psi), sin(psi)
        R00, R01, R02 = cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st
        R10, R11, R12 = sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf
        R20, R21, R22 = -st, ct * sf, ct * cf
        t1 = sf * q + cf * r
        if has_current:
            cu = R00 * vcn + R10 * vce + R20 * vcd  # v_c in body = J1^T v_c
            cv = R01 * vcn + R11 * vce + R21 * vcd
            cw = R02 * vcn + R12 * vce + R22 * vcd
        else:
            cu = cv = cw = 0.0
        ur, vr, wr = u - cu, vv - cv, w - cw
        a0, a1, a2, b0, b1, b2 = (
            row[0] * ur + row[1] * vr + row[2] * wr + row[3] * p + row[4] * q + row[5] * r
            for row in Mr
        )
        f0 = tau[0] - (q * a2 - r * a1) - (lin[0] + quad[0] * abs(ur)) * ur - WB * st
        f1 = tau[1] - (r * a0 - p * a2) - (lin[1] + quad[1] * abs(vr)) * vr + WB * ct * sf
        f2 = tau[2] - (p * a1 - q * a0) - (lin[2] + quad[2] * abs(wr)) * wr + WB * ct * cf
        f3 = (tau[3] - (vr * a2 - wr * a1 + q * b2 - r * b1) - (lin[3] + quad[3] * abs(p)) * p
              - (-gy * ct * cf + gz * ct * sf))
        f4 = (tau[4] - (wr * a0 - ur * a2 + r * b0 - p * b2) - (lin[4] + quad[4] * abs(q)) * q
              - (gz * st + gx * ct * cf))
        f5 = (tau[5] - (ur * a1 - vr * a0 + p * b1 - q * b0) - (lin[5] + quad[5] * abs(r)) * r
              - (-gx * ct * sf - gy * st))
        d0, d1, d2, d3, d4, d5 = (
            row[0] * f0 + row[1] * f1 + row[2] * f2 + row[3] * f3 + row[4] * f4 + row[5] * f5
            for row in Mir
        )
        if has_current:  # d/dt (J1^T v_c) = -omega x (J1^T v_c)
            d0 -= q * cw - r * cv
            d1 -= r * cu - p * cw
            d2 -= p * cv - q * cu
        return [
            R00 * u + R01 * vv + R02 * w,
            R10 * u + R11 * vv + R12 * w,
            R20 * u + R21 * vv + R22 * w,
            p + t1 * st / ct,
            cf * q - sf * r,
            t1 / ct,
            d0, d1, d2, d3, d4, d5,
        ]

    return f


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


def _piece_zoh_exact(
    f: Callable, plant: _Plant, B: NDArray, y: list[float], n0: NDArray, V: NDArray,
    dt: float, steps: int,
) -> tuple[list[float], NDArray, float]:
    """Advance over ``dt`` with held ``V``: exact rotors, RK4 vehicle. Returns (y, n, energy)."""
    h = dt / steps
    nodes = np.arange(2 * steps + 1) * (0.5 * h)
    n_nodes = rotor_speed_zoh(n0, V, nodes, plant.a, plant.b, plant.c)
    if plant.any_jammed:
        n_nodes[plant.jammed] = 0.0
    taus = (B @ plant.thrust(n_nodes)).T.tolist()
    # Electrical power at the nodes; RK4 on a pure quadrature is Simpson's rule.
    P = np.sum(V[:, None] * plant.current(n_nodes, V), axis=0)
    energy = float(h / 6.0 * np.sum(P[0:-1:2] + 4.0 * P[1::2] + P[2::2]))
    hh, h6 = 0.5 * h, h / 6.0
    for j in range(steps):
        t0, tm, t1 = taus[2 * j], taus[2 * j + 1], taus[2 * j + 2]
        k1 = f(y, t0)
        k2 = f([a + hh * b for a, b in zip(y, k1, strict=True)], tm)
        k3 = f([a + hh * b for a, b in zip(y, k2, strict=True)], tm)
        k4 = f([a + h * b for a, b in zip(y, k3, strict=True)], t1)
        y = [a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
             for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)]
    return y, n_nodes[:, -1].copy(), energy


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
        eta_ref_all = path.eta_ref(t_grid)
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
    B = model.B
    f = _vehicle_rhs_scalar(model, current)
    V_max = per_thruster(vehicle.thruster_params.V_max, m)

    # Epochs of constant true condition, and the plant for each.
    change_times = [tc for tc in faults.change_times() if t0 < tc < t_end]
    epoch_starts = [t0] + change_times
    plants = [_Plant(vehicle, faults.condition_at(ts, m)) for ts in epoch_starts]

    def plant_at(t: float) -> _Plant:
        return plants[int(np.searchsorted(epoch_starts, t, side="right")) - 1]

    # Storage.
    rec = {
        "eta": np.empty((K + 1, 6)), "nu": np.empty((K + 1, 6)), "n": np.empty((K + 1, m)),
        "voltage": np.empty((K + 1, m)), "armature_current": np.empty((K + 1, m)),
        "thrust": np.empty((K + 1, m)), "thrust_command": np.empty((K + 1, m)),
        "tau_demand": np.empty((K + 1, 6)), "tau_allocated": np.empty((K + 1, 6)),
        "tau_delivered": np.empty((K + 1, 6)), "allocation_residual": np.empty((K + 1, 6)),
        "saturated": np.empty((K + 1, m), dtype=bool),
        "effectiveness_estimate": np.empty((K + 1, m)), "thrust_scale": np.empty((K + 1, m)),
        "energy": np.empty(K + 1), "solve_time": np.empty(K + 1),
    }
    statuses: list[str] = []
    stopped: tuple[float, str] | None = None

    y = [*eta.tolist(), *nu.tolist()]
    _check_state(y, n, t0, options)
    plant = plant_at(t0)
    if plant.any_jammed:
        n = np.where(plant.jammed, 0.0, n)
    V_prev = np.zeros(m)
    T_cmd_prev = np.zeros(m)
    health = estimator.reset(vehicle, t0)
    allocator.reset()
    controller.reset(vehicle, t0)
    if not time_only:
        path.reset(vehicle, t0)  # again: the default initial pose asked it once already
    energy = 0.0
    report_every = max(1, K // 200)
    last_reported = t0

    for k in range(K + 1):
        t = float(t_grid[k])
        plant = plant_at(t)
        # 1. health estimate from what the electronics measure
        meas = ThrusterMeasurement(t=t, n=n.copy(), V=V_prev, current=plant.current(n, V_prev),
                                   thrust_command=T_cmd_prev)
        health = estimator.update(t, meas)
        # 2-4. guidance, control, allocation, saturation
        eta = np.array(y[:6])
        nu = np.array(y[6:])
        if not time_only:
            eta_ref_all[k] = _six(path.reference(t, eta, nu, health), "guidance", t)
        tau_d = _six(controller.force(t, eta, nu, eta_ref_all[k]), "controller", t)
        try:
            alloc = allocator.allocate(tau_d, health)
        except AllocationError as exc:
            # Every thruster lost (or declared lost by the estimator): nothing can be
            # allocated from here on. The run ends at the last control instant recorded,
            # and the result says when and why.
            if k == 0:
                raise
            stopped = (t_grid[k - 1], f"stopped at t = {t:.4g} s: {exc}")
            break
        V = np.clip(alloc.voltage, -V_max, V_max)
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
                pl = plant_at(t_a)
                if pl.any_jammed:
                    n = np.where(pl.jammed, 0.0, n)  # a jam stops the rotor at once
                if options.integrator == "zoh-exact":
                    steps = max(1, math.ceil(options.substeps * (t_b - t_a) / h - 1e-9))
                    y, n, de = _piece_zoh_exact(f, pl, B, y, n, V, t_b - t_a, steps)
                else:
                    y, n, de = _piece_solve_ivp(model, current, pl, B, y, n, V, t_a, t_b,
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
        if progress is not None and (k + 1) % report_every == 0:
            progress(t_next - last_reported)
            last_reported = t_next
    if progress is not None and t_end > last_reported:
        progress(t_end - last_reported)
    if stopped is not None:
        kept = len(statuses)
        t_grid, eta_ref_all = t_grid[:kept], eta_ref_all[:kept]
        rec = {name: values[:kept] for name, values in rec.items()}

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
        t=t_grid, eta_ref=eta_ref_all, allocation_status=np.array(statuses), **rec,
        vehicle=vehicle.name, thruster_names=tuple(names),
        thrust_max=thrust_bounds(vehicle.thruster_params)[1], V_max=V_max.copy(),
        allocator=allocator.method, faults=records,
        waypoints=getattr(path, "waypoints", np.zeros((0, 3))),
        health_estimator=type(estimator).__name__, wall_time_s=wall,
        completed=stopped is None, stop_reason="" if stopped is None else stopped[1],
        metadata=meta)
