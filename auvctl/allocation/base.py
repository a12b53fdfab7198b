"""The allocator interface shared by every allocation method.

An :class:`Allocator` turns a demanded generalised force ``tau = [X, Y, Z, K, M, N]``
(body frame, [N, N m]) and a :class:`~auvctl.health.ThrusterHealth` into the thrust each
thruster delivers, ``T`` [N], with ``tau_achieved = B T`` (paper Eq. 14). Each method
implements only :meth:`Allocator._solve`; the base class

- checks the demand (finite, 6 elements) and the health state (one entry per thruster),
- prepares, once per health state and cached, everything that does not change per call:
  the thrust bounds implied by the voltage limit through the steady-state thruster map
  (paper Eq. 13 with dn/dt = 0), the configuration matrix of the working thrusters, its range, and
  the coefficients of the thrust-to-voltage map,
- and turns the method's thrusts into an :class:`AllocationResult`: thrusts clipped to the
  bounds (so bounds are never exceeded and failed thrusters are exactly zero), voltages,
  achieved force, residual, which thrusters sit at a bound, and a status.

Thrust conventions. ``thrust`` is the force each thruster **delivers**; with effectiveness
``e_i`` its bounds are ``|T_i| <= e_i T_max,i`` with ``T_max,i`` the steady-state thrust at
``min(V_limit_i, V_max_i)``. The voltage that delivers it is the steady-state voltage of the
*nominal* model for the thrust ``T_i / e_i`` (paper section IV-B, Fig. 6), 0 for a failed
thruster.

Statuses (:data:`STATUSES`), in the order they are decided:

``"fallback"``
    The method's solver failed; the result holds the thrust of a simpler method (named in
    ``message``), which is valid (within bounds) but not the method's optimum.
``"inaccurate"``
    The solver stopped at reduced accuracy (e.g. cvxpy ``optimal_inaccurate``); thrusts are
    clipped to the bounds and the message says so.
``"dof_lost"``
    The demand has a component the working thrusters cannot produce at any thrust (outside
    the range of their columns of ``B``: a lost DOF such as surge after T1 and T2 fail, or a
    coupling such as yaw tied to surge and sway); the message names the DOFs. The rest is
    allocated as well as the method can.
``"saturated"``
    Every direction of the demand is producible, but the thrust bounds keep the method from
    meeting it: ``|residual| > tolerance``.
``"ok"``
    The demand is met (to :data:`MET_TOL`). Thrusters may still sit at a bound; see
    ``saturated``.

Inside a simulation loop nothing here raises for a solver failure; it raises
:class:`~auvctl.exceptions.InputError` for a bad demand or health state and
:class:`~auvctl.exceptions.AllocationError` when every thruster has failed.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import range_and_left_null
from ..exceptions import AllocationError, InputError
from ..health import ThrusterHealth
from ..params import Vehicle
from ..thruster import TWO_PI, per_thruster, thrust_bounds
from ..vehicle import DOF_NAMES, configuration_matrix

__all__ = [
    "Allocator",
    "AllocationResult",
    "BatchAllocationResult",
    "AllocationSetup",
    "STATUSES",
    "MET_TOL",
    "RANGE_TOL",
    "NEGLIGIBLE_BOUND",
    "WEIGHT_RANGE",
    "Status",
]

Status = Literal["ok", "saturated", "dof_lost", "inaccurate", "fallback"]
#: Every status an allocation can report (see the module docstring).
STATUSES: tuple[str, ...] = ("ok", "saturated", "dof_lost", "inaccurate", "fallback")

#: A demand counts as met when every residual component is below
#: ``MET_TOL * (1 + max|tau|)`` [N, N m]: 1e-6 relative, well above the round-off of a 6x6
#: solve (~1e-13 relative) and the reference QP's accuracy (~1e-8 N), below any physical
#: effect.
MET_TOL = 1e-6
#: A demand component outside the range of the working thrusters' columns counts as lost
#: when it exceeds ``RANGE_TOL * (1 + max|tau|)``; 1e-9 relative sits far above round-off.
RANGE_TOL = 1e-9
#: A thruster counts as saturated when within this share of its bound [-].
SAT_TOL = 1e-7
#: A working thruster whose thrust bound is at most this share of the strongest thruster's
#: healthy bound is allocated nothing (it counts as not working): at 1e-6 it could add less
#: than a micronewton per newton of the others, and a smaller scale makes the QP singular.
NEGLIGIBLE_BOUND = 1e-6
#: Range of a thrust or DOF weight [-]. Weights are relative, so only their ratios
#: matter; nine orders of magnitude either side of 1 give any priority, while squares of
#: larger ratios overflow the QP's matrices or drown the other terms in round-off.
WEIGHT_RANGE: tuple[float, float] = (1e-9, 1e9)
#: Above this demand magnitude [N, N m] the solve runs with floating-point overflow
#: silenced and its thrusts are checked; 1e150 keeps every square below the float range.
_TAU_SAFE = 1e150



class AllocationResult:
    """The outcome of one allocation.

    The thrusts are computed by the call; everything derived from them (voltages, achieved
    force, residual, saturation flags, status) is computed on first access and cached, so a
    control loop that reads only ``thrust`` pays only for the solve. The values do not
    depend on when they are read.

    Attributes
    ----------
    thrust : (m,) ndarray
        Thrust each thruster delivers to the vehicle [N], within its bounds; exactly 0 for a
        failed thruster.
    voltage : (m,) ndarray
        Steady-state voltage that delivers it, ``thrust_to_voltage(thrust / e)`` [V];
        0 for a failed thruster.
    tau_achieved : (6,) ndarray
        ``B @ thrust``, body frame [N, N m].
    residual : (6,) ndarray
        ``tau_achieved - tau`` [N, N m].
    saturated : (m,) bool ndarray
        Working thrusters at (within ``1e-7`` relative of) a thrust bound.
    status : str
        One of :data:`STATUSES`.
    message : str
        What happened, in words (empty when ``status == "ok"``).
    solve_time_s : float
        Wall time of the :meth:`Allocator.allocate` call [s].
    method : str
        Name of the allocator (``"pinv"``, ``"qp"``, ...).
    tau : (6,) ndarray
        The demand [N, N m].
    solver_status : str
        Raw status of the underlying solver, where there is one (cvxpy's
        ``problem.status``, DAQP's exit flag); ``""`` for closed forms.
    setup : AllocationSetup
        The health-state data the allocation used (bounds, rank, ...).
    """

    __slots__ = ("thrust", "tau", "method", "solve_time_s", "solver_status", "setup",
                 "_status", "_preset", "_message", "_voltage", "_tau_achieved", "_residual",
                 "_saturated")

    def __init__(
        self, thrust: NDArray[np.float64], tau: NDArray[np.float64], method: str,
        solve_time_s: float, setup: AllocationSetup, status: str | None = None,
        message: str = "", solver_status: str = "",
    ) -> None:
        self.thrust = thrust
        self.tau = tau
        self.method = method
        self.solve_time_s = solve_time_s
        self.solver_status = solver_status
        self.setup = setup
        self._status = status
        self._preset = status
        self._message = message
        self._voltage: NDArray[np.float64] | None = None
        self._tau_achieved: NDArray[np.float64] | None = None
        self._residual: NDArray[np.float64] | None = None
        self._saturated: NDArray[np.bool_] | None = None

    @property
    def voltage(self) -> NDArray[np.float64]:
        """(m,) steady-state voltages [V] (see the class docstring)."""
        if self._voltage is None:
            self._voltage = self.setup.voltage(self.thrust)
        return self._voltage

    @property
    def tau_achieved(self) -> NDArray[np.float64]:
        """(6,) ``B @ thrust`` [N, N m]."""
        if self._tau_achieved is None:
            self._tau_achieved = self.setup.B @ self.thrust
        return self._tau_achieved

    @property
    def residual(self) -> NDArray[np.float64]:
        """(6,) ``tau_achieved - tau`` [N, N m]."""
        if self._residual is None:
            self._residual = self.tau_achieved - self.tau
        return self._residual

    @property
    def saturated(self) -> NDArray[np.bool_]:
        """(m,) bool: working thrusters at a thrust bound."""
        if self._saturated is None:
            self._saturated = self.setup.at_bound(self.thrust)
        return self._saturated

    @property
    def preset_status(self) -> str | None:
        """The status the method itself set (``"fallback"``, ``"inaccurate"``), or None when
        it is left to the classification of the residual (:meth:`AllocationSetup.statuses`).
        """
        return self._preset

    @property
    def status(self) -> str:
        """One of :data:`STATUSES`."""
        if self._status is None:
            self._status, self._message = self.setup.classify(
                self.tau, self.residual, self.saturated)
        return self._status

    @property
    def message(self) -> str:
        """What happened, in words (``""`` when the status is ``"ok"``)."""
        self.status  # noqa: B018 - computes the message with the status
        return self._message

    @property
    def ok(self) -> bool:
        """True if the demand was met without a fallback."""
        return self.status == "ok"

    def to_dict(self) -> dict[str, Any]:
        """The result as a dict of lists and scalars (for JSON)."""
        return {
            "method": self.method,
            "status": self.status,
            "message": self.message,
            "thrust_N": self.thrust.tolist(),
            "voltage_V": self.voltage.tolist(),
            "tau_N_Nm": self.tau.tolist(),
            "tau_achieved_N_Nm": self.tau_achieved.tolist(),
            "residual_N_Nm": self.residual.tolist(),
            "saturated": self.saturated.tolist(),
            "solve_time_s": self.solve_time_s,
            "solver_status": self.solver_status,
        }

    def __repr__(self) -> str:
        return (f"AllocationResult(method={self.method!r}, status={self.status!r}, "
                f"thrust={np.round(self.thrust, 4).tolist()}, "
                f"residual={np.round(self.residual, 4).tolist()})")


@dataclass(frozen=True)
class BatchAllocationResult:
    """The outcome of allocating ``N`` demands for one health state (computed eagerly).

    Attributes
    ----------
    thrust, voltage : (N, m) ndarray
        As in :class:`AllocationResult`, one row per demand [N], [V].
    tau, tau_achieved, residual : (N, 6) ndarray
        Demands, achieved forces and residuals [N, N m].
    saturated : (N, m) bool ndarray
        Working thrusters at a bound.
    status : (N,) ndarray of str
        One of :data:`STATUSES` per demand.
    message : list of str
        One message per demand.
    solve_time_s : float
        Wall time of the whole batch [s].
    method : str
        Name of the allocator.
    solver_status : list of str
        Raw solver status per demand.
    setup : AllocationSetup
        The health-state data used.
    """

    thrust: NDArray[np.float64]
    voltage: NDArray[np.float64]
    tau_achieved: NDArray[np.float64]
    residual: NDArray[np.float64]
    saturated: NDArray[np.bool_]
    status: NDArray[np.str_]
    message: list[str]
    solve_time_s: float
    method: str
    tau: NDArray[np.float64]
    solver_status: list[str]
    setup: AllocationSetup

    def __len__(self) -> int:
        return int(self.thrust.shape[0])

    def __getitem__(self, i: int) -> AllocationResult:
        """The ``i``-th demand's result (its ``solve_time_s`` is the batch mean)."""
        return AllocationResult(
            thrust=self.thrust[i], tau=self.tau[i], method=self.method,
            solve_time_s=self.solve_time_s / max(len(self), 1), setup=self.setup,
            status=str(self.status[i]), message=self.message[i],
            solver_status=self.solver_status[i],
        )


class AllocationSetup:
    """Everything an allocator needs for one health state, computed once and cached.

    Parameters
    ----------
    allocator : Allocator
        The allocator (for its vehicle, ``B`` and thruster names).
    health : ThrusterHealth
        The health state.

    Attributes
    ----------
    health : ThrusterHealth
        The health state.
    working : (m,) bool ndarray
        Thrusters that can deliver thrust.
    idx : (k,) int ndarray
        Their 0-based indices.
    lb, ub : (m,) ndarray
        Bounds on the delivered thrust [N]; both 0 for a failed thruster.
    B : (6, m) ndarray
        Configuration matrix with the failed thrusters' columns set to zero.
    rank : int
        Rank of ``B`` (of the working columns).
    left_null : (6, 6 - rank) ndarray
        Orthonormal basis of the directions of ``tau`` the working thrusters cannot produce.
    lost_dofs, coupled_dofs : tuple of str
        DOFs whose row of ``B`` is zero (lost), and DOFs that are produced but not
        independently of the others (their unit vector is outside the range of ``B``).
    names : tuple of str
        Thruster names.
    data : dict
        Method-specific precomputed data (filled by :meth:`Allocator._prepare`).
    """

    def __init__(self, allocator: Allocator, health: ThrusterHealth) -> None:
        vehicle = allocator.vehicle
        p = vehicle.thruster_params
        m = vehicle.n_thrusters
        self.health = health
        self.names = allocator.names
        self.working = health.working.copy()
        self.idx = np.flatnonzero(self.working)
        V_max = per_thruster(p.V_max, m)
        V_limit = np.minimum(health.V_limit, V_max)
        _, T_max_nominal = thrust_bounds(p, V_limit)
        ub = np.where(self.working, health.effectiveness * T_max_nominal, 0.0)
        if not np.all(np.isfinite(ub)):
            raise AllocationError(
                f"thrust bounds of {allocator.vehicle.name!r} are not finite "
                f"({np.asarray(ub).tolist()} N); expected finite thruster parameters")
        # A thruster whose bound is a negligible share of the strongest thruster's healthy
        # bound (a voltage limit or effectiveness near 0) cannot contribute; treating it as
        # working would leave its column of the scaled QP at zero and its Hessian singular.
        T_strongest = float(np.max(thrust_bounds(p)[1]))
        negligible = self.working & (ub <= NEGLIGIBLE_BOUND * T_strongest)
        if np.any(negligible):
            self.working = self.working & ~negligible
            self.idx = np.flatnonzero(self.working)
            ub = np.where(self.working, ub, 0.0)
        if not np.any(self.working):
            raise AllocationError(
                f"no thruster of {allocator.vehicle.name!r} can deliver thrust "
                f"({health.describe(self.names)}; every bound is below "
                f"{NEGLIGIBLE_BOUND:g} of the strongest thruster's); no thrust can be allocated")
        self.negligible = negligible
        self.ub = ub
        self.lb = -ub
        self.B = allocator.B * self.working
        span, self.left_null = range_and_left_null(self.B)
        self.rank = span.shape[1]
        self._left_null_T = np.ascontiguousarray(self.left_null.T)
        row_zero = np.all(np.abs(self.B) < 1e-12, axis=1)
        outside = np.abs(np.diag(self.left_null @ self.left_null.T)) > 1e-9
        self.lost_dofs = tuple(DOF_NAMES[j] for j in range(6) if row_zero[j])
        self.coupled_dofs = tuple(DOF_NAMES[j] for j in range(6)
                                  if outside[j] and not row_zero[j])
        # Steady-state thrust -> voltage map (paper Eq. 13 with dn/dt = 0):
        # n = sign(T) sqrt(|T| / Tnn), V = 2 pi Km n + (Ra / Km) Qnn |n| n, for T = T_i / e_i.
        e = np.where(self.working, health.effectiveness, 1.0)
        Tnn = per_thruster(p.Tnn, m)
        self._inv_e_Tnn = np.where(self.working, 1.0 / (e * Tnn), 0.0)
        self._k1 = TWO_PI * per_thruster(p.Km, m)
        self._k2 = per_thruster(p.Ra * p.Qnn / p.Km, m)
        self._V_limit = np.where(self.working, V_limit, 0.0)
        self._sat_band = SAT_TOL * ub
        self._sat_threshold = np.where(self.working, ub - self._sat_band, np.inf)
        self.data: dict[str, Any] = {}

    def voltage(self, thrust: NDArray[np.float64]) -> NDArray[np.float64]:
        """Steady-state voltage [V] that delivers ``thrust`` [N] ((m,) or (N, m))."""
        x = thrust * self._inv_e_Tnn
        a = np.sqrt(abs(x))  # |n| [rps]
        V = np.copysign(a * (self._k1 + self._k2 * a), x)
        return np.minimum(np.maximum(V, -self._V_limit), self._V_limit)

    def voltage_map(self) -> tuple[NDArray[np.float64], ...]:
        """Coefficients of :meth:`voltage`, for code that evaluates it elsewhere (the compiled
        closed loop of :mod:`auvctl.simulation_kernel`).

        Returns
        -------
        inv_e_Tnn, k1, k2, V_limit : (m,) ndarray
            ``V = clip(sign(x) sqrt|x| (k1 + k2 sqrt|x|), +-V_limit)`` with ``x = T inv_e_Tnn``:
            ``1 / (e Tnn)`` (0 for a failed thruster), ``2 pi Km`` [V/rps],
            ``Ra Qnn / Km`` [V/rps^2] and the drive's voltage limit [V] (0 if failed).
        """
        return self._inv_e_Tnn, self._k1, self._k2, self._V_limit

    def statuses(self, taus: NDArray[np.float64],
                 residuals: NDArray[np.float64]) -> NDArray[np.str_]:
        """The status :meth:`classify` gives, for ``N`` allocations at once (no messages).

        Parameters
        ----------
        taus, residuals : (N, 6) ndarray
            Demands and ``B T - tau`` [N, N m].

        Returns
        -------
        (N,) ndarray of str
            ``"dof_lost"``, ``"saturated"`` or ``"ok"``, decided as in :meth:`classify`.
        """
        scale = 1.0 + np.max(np.abs(taus), axis=1)
        out = np.where(np.max(np.abs(residuals), axis=1) > MET_TOL * scale, "saturated", "ok")
        if self.rank < 6:
            away = taus @ self.left_null
            lost = np.sum(away * away, axis=1) > (RANGE_TOL * scale) ** 2
            out = np.where(lost, "dof_lost", out)
        return out.astype("<U9")

    def at_bound(self, thrust: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Working thrusters whose ``thrust`` [N] ((m,) or (N, m)) is at a bound."""
        # |T| >= ub - band (bounds are symmetric); failed thrusters have ub = 0 but a
        # negative threshold, so they never count.
        return abs(thrust) >= self._sat_threshold

    def describe_failed(self) -> str:
        """Names of the failed thrusters, e.g. ``"T1, T2 failed"``."""
        bad = [self.names[i] for i in np.flatnonzero(~self.working & ~self.negligible)]
        weak = [self.names[i] for i in np.flatnonzero(self.negligible)]
        parts = [", ".join(bad) + " failed"] if bad else []
        if weak:
            parts.append(", ".join(weak) + " without usable thrust (bound near 0)")
        return "; ".join(parts) if parts else "no thruster failed"

    def classify(
        self, tau: NDArray[np.float64], residual: NDArray[np.float64],
        saturated: NDArray[np.bool_],
    ) -> tuple[str, str]:
        """Status and message of an allocation (see :data:`STATUSES`).

        Parameters
        ----------
        tau : (6,) ndarray
            Demand [N, N m].
        residual : (6,) ndarray
            ``B T - tau`` [N, N m].
        saturated : (m,) bool ndarray
            Thrusters at a bound.

        Returns
        -------
        status, message : str
        """
        # Hot path (every simulation step reads the status): few, cheap numpy calls.
        # Everything is compared relative to ``scale`` so that no square can overflow, even
        # for a demand near the largest float.
        scale = 1.0 + float(abs(tau).max())
        if self.rank < 6:
            out = self._left_null_T @ (tau / scale)
            if float(out @ out) > RANGE_TOL * RANGE_TOL:
                u = self.left_null @ out
                # Shown with the sign of the residual B T - tau (what is missing: -u), the
                # convention of AllocationResult.residual; u is relative to ``scale``.
                dofs = [f"{DOF_NAMES[j]} ({-float(u[j]) * scale:+.4g})" for j in range(6)
                        if abs(u[j]) > RANGE_TOL]
                why = []
                if self.lost_dofs:
                    why.append("lost: " + ", ".join(self.lost_dofs))
                if self.coupled_dofs:
                    why.append("coupled: " + ", ".join(self.coupled_dofs))
                return "dof_lost", (
                    "the demand has a component the working thrusters cannot produce, "
                    "outside their range, as residual (achieved - demand): " + ", ".join(dofs)
                    + f" [N, N m] ({self.describe_failed()}; "
                    + "; ".join(why) + "); the rest is allocated"
                )
        worst = float(abs(residual).max())
        if worst > MET_TOL * scale:
            at = [self.names[i] for i in np.flatnonzero(saturated)]
            return "saturated", (
                "thrust bounds prevent meeting the demand"
                + (f" ({', '.join(at)} at their bounds)" if at else "")
                + f"; max |residual| = {worst:.4g} [N, N m]"
            )
        return "ok", ""


class Allocator(ABC):
    """Base class of the allocation methods.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle; its configuration matrix ``B`` (6, m) is built from the thruster
        geometry (:func:`auvctl.vehicle.configuration_matrix`).
    dof_weights : (6,) array_like, optional
        Weights ``w_tau >= 0`` on the residual of each DOF, ``sum (w_tau,j r_j)^2``
        [1/N, 1/(N m) up to a common scale]; default all ones. Used by the least-squares
        methods where the demand cannot be met (e.g. position before heading:
        ``[1, 1, 1, 1, 1, 0.1]``).

    Notes
    -----
    Subclasses set :attr:`method` and implement :meth:`_solve` (and optionally
    :meth:`_prepare`, :meth:`_solve_batch`).
    """

    #: Name of the method, as given to :func:`auvctl.allocation.make_allocator`.
    method: str = "base"
    #: How many health states to keep prepared (2^6 = 64 covers every fault subset of the
    #: paper's vehicle).
    cache_size: ClassVar[int] = 300

    def __init__(self, vehicle: Vehicle, *, dof_weights: ArrayLike | None = None) -> None:
        self.vehicle = vehicle
        self.m = vehicle.n_thrusters
        self.B = configuration_matrix(vehicle.thrusters)
        self.names = vehicle.thruster_names
        if dof_weights is None:
            w = np.ones(6)
        else:
            w = _as_weights(dof_weights, "dof_weights")
            if (w.shape != (6,) or not np.all(np.isfinite(w)) or np.any(w < 0)
                    or np.any(w > WEIGHT_RANGE[1]) or np.any((w > 0) & (w < WEIGHT_RANGE[0]))
                    or not np.any(w > 0)):
                raise InputError(
                    f"dof_weights: expected 6 finite non-negative weights for X, Y, Z, K, M, "
                    f"N, each 0 or in [{WEIGHT_RANGE[0]:g}, {WEIGHT_RANGE[1]:g}] and not all "
                    f"0, got {np.asarray(dof_weights).tolist()}"
                )
        self.dof_weights = w
        self.healthy_state = ThrusterHealth.healthy(vehicle)
        self._cache: OrderedDict[bytes, AllocationSetup] = OrderedDict()
        self._last_health: ThrusterHealth | None = None
        self._last_setup: AllocationSetup | None = None

    def _check_thrust_weights(self, weights: ArrayLike | None) -> NDArray[np.float64]:
        """The Eq. 18 thrust weights ``w``, checked: one positive finite value per thruster.

        Parameters
        ----------
        weights : (m,) array_like or None
            Thrust weights; ``None`` means all ones (the paper's ``W = I``).
        """
        if weights is None:
            return np.ones(self.m)
        w = _as_weights(weights, "weights")
        if (w.shape != (self.m,) or not np.all(np.isfinite(w))
                or np.any(w < WEIGHT_RANGE[0]) or np.any(w > WEIGHT_RANGE[1])):
            raise InputError(
                f"weights: expected {self.m} finite positive thrust weights (one per "
                f"thruster, Eq. 18) in [{WEIGHT_RANGE[0]:g}, {WEIGHT_RANGE[1]:g}], got "
                f"{np.asarray(weights).tolist()}"
            )
        return w

    # -- per-health preparation ------------------------------------------------------------
    def setup(self, health: ThrusterHealth | None = None) -> AllocationSetup:
        """The prepared data for ``health`` (healthy if ``None``), cached.

        Parameters
        ----------
        health : ThrusterHealth, optional
            Health state; all healthy if omitted.

        Returns
        -------
        AllocationSetup

        Raises
        ------
        InputError
            If ``health`` does not have one entry per thruster.
        AllocationError
            If every thruster has failed.
        """
        if health is None:
            health = self.healthy_state
        if health is self._last_health:
            return self._last_setup  # type: ignore[return-value]
        if not isinstance(health, ThrusterHealth):
            raise InputError(f"health: expected a ThrusterHealth or None, got "
                             f"{type(health).__name__}")
        if health.n_thrusters != self.m:
            raise InputError(
                f"health: expected {self.m} thrusters for vehicle {self.vehicle.name!r}, got "
                f"{health.n_thrusters}"
            )
        key = health.key()
        s = self._cache.get(key)
        if s is None:
            if not np.any(health.working):
                raise AllocationError(
                    f"every thruster of {self.vehicle.name!r} has failed "
                    f"({health.describe(self.names)}); no thrust can be allocated"
                )
            s = AllocationSetup(self, health)
            self._prepare(s)
            self._cache[key] = s
            if len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        self._last_health, self._last_setup = health, s
        return s

    def linear_form(self, health: ThrusterHealth | None = None
                    ) -> tuple[NDArray[np.float64], bool] | None:
        """The allocation as a gain, where the method is one: ``T = G tau`` before the bounds.

        A method whose thrusts are a fixed linear map of the demand for each health state
        (the pseudo-inverse and the closed forms) returns ``(G, scale)``: the ``(m, 6)`` gain
        and whether the thrusts are scaled uniformly to the bounds (else each is clipped);
        :meth:`allocate` is then ``clip(G tau)`` (or the scaled form) to ``[lb, ub]``. The
        closed-loop simulator runs such methods in compiled code. Others return None.

        Parameters
        ----------
        health : ThrusterHealth, optional
            Health state; healthy if omitted.
        """
        return None

    def _prepare(self, s: AllocationSetup) -> None:  # noqa: B027 - optional hook
        """Fill ``s.data`` with method-specific data for this health state."""

    # -- the method --------------------------------------------------------------------------
    @abstractmethod
    def _solve(
        self, tau: NDArray[np.float64], s: AllocationSetup
    ) -> tuple[NDArray[np.float64], str | None, str, str]:
        """Allocate one demand.

        Returns
        -------
        thrust : (m,) ndarray
            Delivered thrusts [N] (clipped to the bounds by the caller).
        status : str or None
            ``"fallback"`` or ``"inaccurate"``, or None to let the result decide.
        message : str
            Text for such a status (``""`` otherwise).
        solver_status : str
            Raw solver status (``""`` for none).
        """

    def _solve_batch(
        self, taus: NDArray[np.float64], s: AllocationSetup
    ) -> tuple[NDArray[np.float64], list[str | None], list[str], list[str]]:
        """Allocate ``N`` demands; by default one :meth:`_solve` call each."""
        out = [self._solve(t, s) for t in taus]
        thrust = np.array([o[0] for o in out]).reshape(len(taus), self.m)
        return thrust, [o[1] for o in out], [o[2] for o in out], [o[3] for o in out]

    # -- public API ---------------------------------------------------------------------------
    def reset(self) -> None:  # noqa: B027 -- a hook: most methods have no memory to clear
        """Forget what earlier calls left behind, before a new run.

        The closed loop (:func:`auvctl.simulation.simulate`) calls it once at the start of
        every run. The methods here are memoryless, so it does nothing; an allocator that
        remembers its previous allocation (rate limits, dynamic allocation) clears it here.
        The prepared per-health set-ups are not memory of this kind and are kept.
        """

    def check(self) -> None:
        """Try the allocator once on easy demands, so that bad options fail now, not mid-run.

        Allocates zero and a small demand along every DOF (1 % of the smallest healthy
        thrust bound) for the healthy vehicle. Solver settings that the constructor cannot
        judge (a solver option the solver rejects, an iteration limit too small to solve
        anything) show up as a fallback or an error on these trivial problems.

        Raises
        ------
        InputError
            If a trial allocation falls back, is not finite or raises; the message names
            the method and what the solver said.
        """
        small = 0.01 * float(np.min(self.setup(None).ub[self.setup(None).working]))
        for tau in (np.zeros(6), *(small * row for row in np.eye(6))):
            try:
                r = self.allocate(tau)
            except AllocationError as exc:
                raise InputError(f"{self.method}: its options fail on an easy demand "
                                 f"{tau.tolist()} [N, N m]: {exc}") from exc
            if r.status in ("fallback", "inaccurate"):
                raise InputError(f"{self.method}: its options fail on an easy demand "
                                 f"{tau.tolist()} [N, N m]: {r.message}")

    def allocate(
        self, tau: ArrayLike, health: ThrusterHealth | None = None
    ) -> AllocationResult:
        """Allocate a demanded generalised force to the thrusters.

        Parameters
        ----------
        tau : (6,) array_like
            Demanded ``[X, Y, Z, K, M, N]``, body frame [N, N m].
        health : ThrusterHealth, optional
            Health of each thruster; all healthy if omitted.

        Returns
        -------
        AllocationResult

        Raises
        ------
        InputError
            If ``tau`` is not 6 finite numbers, or ``health`` has the wrong length.
        AllocationError
            If every thruster has failed.
        """
        t0 = time.perf_counter()
        tau, size = checked_tau(tau)
        s = self.setup(health)
        if size > _TAU_SAFE:  # some |tau_j| may be; overflow is silenced for those
            with np.errstate(over="ignore", invalid="ignore"):
                thrust, status, message, solver_status = self._solve(tau, s)
        else:
            thrust, status, message, solver_status = self._solve(tau, s)
        thrust = np.minimum(np.maximum(thrust, s.lb), s.ub)
        # The bounds are finite, so after the clip only a NaN is left to catch, and a NaN
        # anywhere makes the sum NaN (cheaper than np.isfinite(...).all() on a few numbers).
        if math.isnan(sum(thrust.tolist())):
            thrust, status, message = self._finite_fallback(tau, s, thrust, message)
        return AllocationResult(thrust, tau, self.method, time.perf_counter() - t0, s,
                                status, message, solver_status)

    def _finite_fallback(
        self, tau: NDArray[np.float64], s: AllocationSetup, bad: NDArray[np.float64],
        message: str,
    ) -> tuple[NDArray[np.float64], str, str]:
        """Thrusts of the clipped pseudo-inverse when the method returned non-finite ones.

        Computed without overflow for any finite demand: ``T = clip(c (P tau / c))`` with
        ``c = max|tau|``, the product saturating at the bounds.

        Raises
        ------
        AllocationError
            If even those are not finite (the configuration matrix is not finite).
        """
        P = s.data.get("_fallback_P")
        if P is None:  # (D B_J)^+ D: the unweighted Eq. 18 of the working thrusters
            d = self.dof_weights
            P = np.zeros((self.m, 6))
            with np.errstate(all="ignore"):
                P[s.idx] = np.linalg.pinv(d[:, None] * self.B[:, s.idx], rcond=1e-10) * d
            s.data["_fallback_P"] = P
        c = float(abs(tau).max()) or 1.0
        with np.errstate(over="ignore", invalid="ignore"):
            T = np.minimum(np.maximum((P @ (tau / c)) * c, s.lb), s.ub)
        if not np.isfinite(T).all():
            raise AllocationError(
                f"{self.method}: no finite thrust for tau = {tau.tolist()} [N, N m]; the "
                "configuration matrix or the thrust bounds are not finite")
        why = (f"{self.method} returned non-finite thrusts "
               f"({np.asarray(bad).tolist()} N); used the clipped pseudo-inverse instead")
        return T, "fallback", (f"{message}; {why}" if message else why)

    def allocate_batch(
        self, taus: ArrayLike, health: ThrusterHealth | None = None
    ) -> BatchAllocationResult:
        """Allocate ``N`` demands for one health state.

        Vectorised for the pseudo-inverse and closed-form methods; a loop over warm-started
        solves for the QPs.

        Parameters
        ----------
        taus : (N, 6) array_like
            Demands, one per row, body frame [N, N m].
        health : ThrusterHealth, optional
            Health state, shared by every demand.

        Returns
        -------
        BatchAllocationResult
        """
        t0 = time.perf_counter()
        taus = check_taus(taus)
        s = self.setup(health)
        with np.errstate(over="ignore", invalid="ignore"):
            thrust, statuses, messages, solver = self._solve_batch(taus, s)
        thrust = np.clip(thrust, s.lb, s.ub)
        statuses, messages = list(statuses), list(messages)
        for k in np.flatnonzero(~np.isfinite(thrust).all(axis=1)):
            thrust[k], statuses[k], messages[k] = self._finite_fallback(
                taus[k], s, thrust[k].copy(), messages[k])
        elapsed = time.perf_counter() - t0
        tau_achieved = thrust @ s.B.T
        residual = tau_achieved - taus
        saturated = s.at_bound(thrust)
        out_status = []
        out_msg = list(messages)
        for k in range(len(taus)):
            if statuses[k] is None:
                st, out_msg[k] = s.classify(taus[k], residual[k], saturated[k])
                out_status.append(st)
            else:
                out_status.append(statuses[k])
        return BatchAllocationResult(
            thrust=thrust, voltage=s.voltage(thrust), tau_achieved=tau_achieved,
            residual=residual, saturated=saturated, status=np.array(out_status, dtype=str),
            message=out_msg, solve_time_s=elapsed, method=self.method,
            tau=taus, solver_status=list(solver), setup=s,
        )


def _as_weights(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """``value`` as a float array, else :class:`InputError` (the caller checks values)."""
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a list of numbers, got {value!r}") from exc


def check_tau(tau: ArrayLike) -> NDArray[np.float64]:
    """``tau`` as a fresh finite (6,) float array, else :class:`InputError`."""
    return checked_tau(tau)[0]


def checked_tau(tau: ArrayLike) -> tuple[NDArray[np.float64], float]:
    """``tau`` as a fresh finite (6,) float array and ``sum_j |tau_j|``, else InputError.

    The sum (in plain Python floats, which overflow to ``inf`` without a numpy warning)
    bounds every ``|tau_j|``; it is NaN or infinite only for a NaN, an infinity or an
    overflow, and only then are the values checked one by one. One pass over six numbers
    instead of three numpy reductions: :meth:`Allocator.allocate` runs it on every call.
    """
    try:
        arr = np.array(tau, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"tau [N, N m]: expected 6 numbers X, Y, Z, K, M, N, got "
                         f"{tau!r}") from exc
    if arr.shape != (6,):
        raise InputError(
            f"tau [N, N m]: expected 6 numbers X, Y, Z, K, M, N (shape (6,)), got shape "
            f"{arr.shape}"
        )
    size = sum(map(abs, arr.tolist()))
    if not math.isfinite(size) and not np.isfinite(arr).all():
        raise InputError(f"tau [N, N m]: expected finite values, got {arr.tolist()}")
    return arr, size


def check_taus(taus: ArrayLike) -> NDArray[np.float64]:
    """``taus`` as a fresh finite (N, 6) float array, else :class:`InputError`."""
    try:
        arr = np.array(taus, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"taus [N, N m]: expected an (N, 6) array of numbers, got "
                         f"{taus!r}") from exc
    if arr.ndim != 2 or arr.shape[1] != 6:
        raise InputError(f"taus [N, N m]: expected an array of shape (N, 6), got shape "
                         f"{arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise InputError(f"taus [N, N m]: expected finite values; row {bad} is "
                         f"{arr[bad].tolist()}")
    return arr
