"""The plant and the run: what both closed loops step.

:func:`auvctl.simulation.simulate` checks its inputs and builds a :class:`Run` (the models,
the time grid, a :class:`Plant` for each epoch of constant true condition of the thrusters)
and hands it to one of the two loops: :func:`~auvctl.simulation.compiled.loop_compiled`
(``integrator="zoh-exact"``, the default) or :func:`~auvctl.simulation.reference.loop_reference`
(``integrator="solve_ivp"``). Both stop a run that diverges with a
:class:`~auvctl.exceptions.SimulationError` naming the time and the state
(:func:`check_state`), and keep a run up to the last control instant before every thruster
is lost.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._jit import python
from ..allocation import Allocator
from ..controller import Controller
from ..exceptions import AllocationError, InputError, SimulationError
from ..faults import ThrusterCondition
from ..guidance import Guidance
from ..health import HealthEstimator
from ..params import Vehicle
from ..rotor import directional_law
from ..thruster import (
    TWO_PI,
    armature_current,
    current_limited_voltage,
    electrical_power,
    friction_torque,
    motor_torque,
    per_thruster,
    propeller_torque,
    thrust,
)
from ..vehicle import VehicleModel
from .options import SimulationOptions

__all__ = ["Plant", "Run", "check_state", "six_floats", "state_text", "stop_reason"]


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
    k_emf, Ra : (m,) ndarray
        ``2 pi Km`` [V/rps] and this condition's armature resistance [ohm].
    I_max : (m,) ndarray
        The driver's current limit [A] (``ThrusterParams.I_max``), ``inf`` where none.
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
        self.k_emf = TWO_PI * np.array(per_thruster(p.Km, m))
        self.Ra = np.array(per_thruster(self.params_R.Ra, m))
        self.I_max = p.current_limit(m)
        self._limited = p.I_max is not None
        # A propeller with coefficients per direction (an identified thruster): the reverse
        # and cubic coefficients; for the paper's symmetric one they repeat the forward ones.
        Tnn_rev, Qnn_rev, Tn3, Tn3_rev, _ = p.reverse_coefficients(m)
        self.directional = p.directional
        if self.directional:
            self.c_neg = self.c * Qnn_rev / per_thruster(p.Qnn, m)
            self.thrust_gain_neg = condition.thrust_scale * Tnn_rev
            self.thrust3 = condition.thrust_scale * Tn3
            self.thrust3_neg = condition.thrust_scale * Tn3_rev
        else:
            self.c_neg, self.thrust_gain_neg = self.c, self.thrust_gain
            self.thrust3 = self.thrust3_neg = np.zeros(m)

    def applied_voltage(self, n: NDArray, V: NDArray) -> NDArray:
        """Voltage the driver applies [V] for the demand ``V`` [V] at speeds ``n`` [rps]:
        ``V`` itself, or current-limited (:func:`~auvctl.thruster.current_limited_voltage`)."""
        if not self._limited:
            return V
        return current_limited_voltage(n, V, self.params_R, self.params.I_max)

    def thrust(self, n: NDArray) -> NDArray:
        """Delivered thrust [N] for speeds ``n`` ((m,) or (m, k))."""
        g = self.thrust_gain if n.ndim == 1 else self.thrust_gain[:, None]
        if self.directional:
            def col(x: NDArray) -> NDArray:
                return x if n.ndim == 1 else x[:, None]
            return python(directional_law)(n, g, col(self.thrust_gain_neg), col(self.thrust3),
                                           col(self.thrust3_neg))
        return g * np.abs(n) * n

    def current(self, n: NDArray, V: NDArray) -> NDArray:
        """Armature current [A] (Eq. 10 with this condition's resistance, behind the driver)
        for speeds ``n`` and demanded voltages ``V``, ``(m,)``; or speeds ``(m, k)`` under
        held ``(m,)`` voltages."""
        if n.ndim == 1:
            return armature_current(n, self.applied_voltage(n, V), self.params_R)
        nT = n.T
        return np.ascontiguousarray(
            armature_current(nT, self.applied_voltage(nT, V), self.params_R).T)

    # -- reference path (solve_ivp): only the model functions of auvctl.thruster ----------
    def rotor_rhs(self, n: NDArray, V: NDArray) -> NDArray:
        """Rotor acceleration ``dn/dt`` [rps/s] (paper Eq. 11, 0 for a jammed rotor) for
        speeds ``n`` [rps] and voltages ``V`` [V], ``(m,)``."""
        Va = self.applied_voltage(n, V)
        load = self.torque_scale * propeller_torque(n, self.params)
        if self.params.B_visc is not None:
            load = load + friction_torque(n, self.params)
        ndot = (motor_torque(n, Va, self.params_R) - load) / self.two_pi_Jp
        return np.where(self.jammed, 0.0, ndot)

    def delivered_thrust(self, n: NDArray) -> NDArray:
        """Delivered thrust ``s_T T(n)`` [N] for speeds ``n`` [rps], ``(m,)``."""
        return self.condition.thrust_scale * thrust(n, self.params)

    def power(self, n: NDArray, V: NDArray) -> float:
        """Electrical power ``sum V i_a`` [W] drawn at speeds ``n`` [rps] under voltages
        ``V`` [V]."""
        return float(np.sum(electrical_power(n, self.applied_voltage(n, V), self.params_R)))



def state_text(y: list[float] | NDArray, n: NDArray) -> str:
    """The state for a message: ``eta`` [m, rad], ``nu`` [m/s, rad/s] and rotor speeds ``n``
    [rps], rounded.

    Parameters
    ----------
    y : list of float or (12,) ndarray
        ``[eta, nu]``.
    n : (m,) ndarray
        Rotor speeds [rps].

    Returns
    -------
    str
    """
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
                              f"state {state_text(y, n)}")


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


def stop_reason(t: float, exc: AllocationError) -> str:
    """Why a run stopped early: the time ``t`` [s] and the allocator's message.

    Parameters
    ----------
    t : float
        The control instant at which no thruster could be allocated [s].
    exc : AllocationError
        The allocator's error.

    Returns
    -------
    str
    """
    return f"stopped at t = {t:g} s: {exc}"


