"""What an allocator prepares once per health state: bounds, range, voltage map, statuses.

:class:`AllocationSetup` is built by :meth:`auvctl.allocation.base.Allocator.setup` from the
:class:`~auvctl.allocation.problem.AllocationProblem` and a health state, and cached per
health state: the bounds (for a vehicle, the thrust implied by the voltage limit through
the steady-state thruster map, paper Eq. 13 with dn/dt = 0, within the file's caps; for a
raw problem, its own), each scaled by the effectiveness, the effectiveness matrix of the
working actuators and its range, the coefficients of the thrust-to-voltage map (vehicles
only), and the
classification of a result's residual into a status (see :mod:`auvctl.allocation.result`)
with the tolerances below.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._linalg import range_and_left_null
from ..exceptions import AllocationError, InputError
from ..health import ThrusterHealth
from ..rotor import thrust_voltages, thrust_voltages_dir
from ..thruster import per_thruster, voltage_coefficient_rev, voltage_coefficients
from .problem import AllocationProblem

__all__ = ["AllocationSetup", "MET_TOL", "RANGE_TOL", "SAT_TOL", "NEGLIGIBLE_BOUND"]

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


class AllocationSetup:
    """Everything an allocator needs for one health state, computed once and cached.

    Parameters
    ----------
    problem : AllocationProblem
        The problem (a vehicle's, whose thruster model gives the bounds under a voltage
        limit and the voltage map, or a raw one).
    health : ThrusterHealth
        The health state. Its effectiveness ``e_i`` scales both bounds of actuator ``i``;
        for a vehicle's problem its ``V_limit`` sets the thruster model's bounds, for a raw
        problem (which has no voltage) it must be 0 (failed) or 1 (working).

    Attributes
    ----------
    problem : AllocationProblem
        The problem.
    health : ThrusterHealth
        The health state.
    working : (m,) bool ndarray
        Actuators that can deliver something.
    idx : (k,) int ndarray
        Their 0-based indices.
    lb, ub : (m,) ndarray
        Bounds on the delivered value [problem's unit, N for thrusters], ``lb <= 0 <= ub``;
        both 0 for a failed actuator.
    B : (n, m) ndarray
        Effectiveness matrix with the failed actuators' columns set to zero.
    rank : int
        Rank of ``B`` (of the working columns).
    left_null : (n, n - rank) ndarray
        Orthonormal basis of the directions of ``tau`` the working actuators cannot produce.
    lost_dofs, coupled_dofs : tuple of str
        Rows of ``B`` that are zero (lost), and rows that are produced but not
        independently of the others (their unit vector is outside the range of ``B``).
    names, dof_names : tuple of str
        Actuator and row names, for messages.
    data : dict
        Method-specific precomputed data (filled by the allocator's ``_prepare``).
    """

    def __init__(self, problem: AllocationProblem, health: ThrusterHealth) -> None:
        m = problem.n_actuators
        n = problem.n_rows
        self.problem = problem
        self.health = health
        self.names = problem.names
        self.dof_names = problem.dof_names
        self.working = health.working.copy()
        self.idx = np.flatnonzero(self.working)
        vehicle = problem.vehicle
        if vehicle is not None:
            V_limit = np.minimum(health.V_limit, vehicle.V_max)
            lo_nominal, hi_nominal = problem.bounds(V_limit)
        else:
            odd = np.flatnonzero((health.V_limit != 0.0) & (health.V_limit != 1.0))
            if odd.size:
                raise InputError(
                    f"health: {problem.name!r} is a raw allocation problem without a thruster "
                    f"model, so a V_limit can only mark a failure; expected 0 (failed) or 1 "
                    f"(working) per actuator, got {health.V_limit.tolist()} (give a partial "
                    "failure as effectiveness)")
            V_limit = health.V_limit
            lo_nominal, hi_nominal = problem.lower, problem.upper
        e = health.effectiveness
        ub = np.where(self.working, e * hi_nominal, 0.0)
        # -lb is formed like ub, so that symmetric bounds give lb = -ub bit for bit.
        neg_lb = np.where(self.working, e * -lo_nominal, 0.0)
        if not (np.all(np.isfinite(ub)) and np.all(np.isfinite(neg_lb))):
            raise AllocationError(
                f"bounds of {problem.name!r} are not finite "
                f"({(-neg_lb).tolist()} .. {ub.tolist()} {problem.unit}); expected finite "
                "thruster parameters")
        # An actuator whose bounds are a negligible share of the strongest actuator's healthy
        # bound (a voltage limit or effectiveness near 0) cannot contribute; treating it as
        # working would leave its column of the scaled QP at zero and its Hessian singular.
        reach = np.maximum(ub, neg_lb)
        negligible = self.working & (reach <= NEGLIGIBLE_BOUND * problem.reach)
        if np.any(negligible):
            self.working = self.working & ~negligible
            self.idx = np.flatnonzero(self.working)
            ub = np.where(self.working, ub, 0.0)
            neg_lb = np.where(self.working, neg_lb, 0.0)
            reach = np.where(self.working, reach, 0.0)
        if not np.any(self.working):
            raise AllocationError(
                f"no actuator of {problem.name!r} can deliver anything "
                f"({health.describe(self.names)}; every bound is below "
                f"{NEGLIGIBLE_BOUND:g} of the strongest actuator's); nothing can be allocated")
        self.negligible = negligible
        self.ub = ub
        self.lb = -neg_lb
        self.B = np.asarray(problem.B, dtype=float) * self.working
        span, self.left_null = range_and_left_null(self.B)
        self.rank = span.shape[1]
        self.n_rows = n
        self._left_null_T = np.ascontiguousarray(self.left_null.T)
        row_zero = np.all(np.abs(self.B) < 1e-12, axis=1)
        outside = np.abs(np.diag(self.left_null @ self.left_null.T)) > 1e-9
        self.lost_dofs = tuple(self.dof_names[j] for j in range(n) if row_zero[j])
        self.coupled_dofs = tuple(self.dof_names[j] for j in range(n)
                                  if outside[j] and not row_zero[j])
        self.has_voltage = vehicle is not None
        if vehicle is not None:
            p = vehicle.thruster_params
            # Steady-state thrust -> voltage map (paper Eq. 13 with dn/dt = 0) of the nominal
            # thruster for T_i / e_i, capped at the drive's limit
            # (auvctl.rotor.thrust_voltage_coef).
            e1 = np.where(self.working, health.effectiveness, 1.0)
            Tnn = per_thruster(p.Tnn, m)
            k1, k2 = voltage_coefficients(p)
            self._inv_e_Tnn = np.where(self.working, 1.0 / (e1 * Tnn), 0.0)
            self._k1 = np.array(per_thruster(k1, m))
            self._k2 = np.array(per_thruster(k2, m))
            self._V_cap = np.where(self.working, V_limit, 0.0)
            self._directional = p.directional  # coefficients per direction: the cubic map
            Tnn_rev, Qnn_rev, Tn3, Tn3_rev, _ = p.reverse_coefficients(m)
            self._inv_e_Tnn_rev = np.where(self.working, 1.0 / (e1 * Tnn_rev), 0.0)
            self._r = (Tn3 / Tnn, Tn3_rev / Tnn_rev)
            self._k2_rev = np.array(per_thruster(voltage_coefficient_rev(p), m))
        # A working actuator within SAT_TOL of its range magnitude from a bound is at it.
        band = SAT_TOL * reach
        self._sat_band = band
        self._sat_hi = np.where(self.working, ub - band, np.inf)
        self._sat_lo = np.where(self.working, self.lb + band, -np.inf)
        self.data: dict[str, Any] = {}

    def _no_voltage(self) -> AllocationError:
        return AllocationError(
            f"{self.problem.name!r} is a raw allocation problem without a thruster model: "
            f"results give the actuator values [{self.problem.unit}] only, no voltage; build "
            "the allocator from a vehicle for voltages")

    def voltage(self, thrust: NDArray[np.float64]) -> NDArray[np.float64]:
        """Steady-state voltage [V] that delivers ``thrust`` [N] ((m,) or (N, m)), within
        ``+-min(V_limit, V_max)`` (:func:`auvctl.rotor.thrust_voltage_coef`).

        Raises
        ------
        AllocationError
            For a raw problem, which has no thruster model.
        """
        if not self.has_voltage:
            raise self._no_voltage()
        T = np.asarray(thrust, dtype=float)
        rows = np.ascontiguousarray(T.reshape(-1, T.shape[-1]))
        out = np.empty_like(rows)
        if self._directional:
            thrust_voltages_dir(rows, *self.voltage_map_directional(), out)
            return out.reshape(T.shape)
        thrust_voltages(rows, self._inv_e_Tnn, self._k1, self._k2, self._V_cap, out)
        return out.reshape(T.shape)

    def voltage_map(self) -> tuple[NDArray[np.float64], ...]:
        """Coefficients of :meth:`voltage`, for code that evaluates it elsewhere (the compiled
        closed loop of :mod:`auvctl.simulation.kernel`).

        Returns
        -------
        inv_e_Tnn, k1, k2, V_cap : (m,) ndarray
            The arguments of :func:`auvctl.rotor.thrust_voltage_coef`: ``1 / (e Tnn)`` (0
            for a failed thruster), ``2 pi Km`` [V/rps], ``Ra Qnn / Km`` [V/rps^2] and the
            voltage limit ``min(V_limit, V_max)`` [V] (0 if failed).

        Raises
        ------
        AllocationError
            For a raw problem, which has no thruster model.
        """
        if not self.has_voltage:
            raise self._no_voltage()
        return self._inv_e_Tnn, self._k1, self._k2, self._V_cap

    def voltage_map_directional(self) -> tuple[NDArray[np.float64], ...]:
        """The voltage map with its coefficients per direction (a thruster whose propeller
        is not symmetric), for the compiled closed loop.

        Returns
        -------
        inv_pos, inv_neg, r_pos, r_neg, k1, k2_pos, k2_neg, V_cap : (m,) ndarray
            The arguments of :func:`auvctl.rotor.thrust_voltage_dir_coef`: ``1 / (e Tnn)``
            forward and reverse (0 if failed), ``Tn3 / Tnn`` forward and reverse [1/rps],
            ``k1`` [V/rps], ``Ra Qnn / Km`` forward and reverse [V/rps^2], ``V_cap`` [V].
            For a symmetric thruster they reduce to :meth:`voltage_map`.

        Raises
        ------
        AllocationError
            For a raw problem, which has no thruster model.
        """
        if not self.has_voltage:
            raise self._no_voltage()
        return (self._inv_e_Tnn, self._inv_e_Tnn_rev, self._r[0], self._r[1], self._k1,
                self._k2, self._k2_rev, self._V_cap)

    def statuses(self, taus: NDArray[np.float64],
                 residuals: NDArray[np.float64]) -> NDArray[np.str_]:
        """The status :meth:`classify` gives, for ``N`` allocations at once (no messages).

        Parameters
        ----------
        taus, residuals : (N, n) ndarray
            Demands and ``B T - tau`` [N, N m].

        Returns
        -------
        (N,) ndarray of str
            ``"dof_lost"``, ``"saturated"`` or ``"ok"``, decided as in :meth:`classify`.
        """
        scale = 1.0 + np.max(np.abs(taus), axis=1)
        out = np.where(np.max(np.abs(residuals), axis=1) > MET_TOL * scale, "saturated", "ok")
        if self.rank < self.n_rows:
            away = taus @ self.left_null
            lost = np.sum(away * away, axis=1) > (RANGE_TOL * scale) ** 2
            out = np.where(lost, "dof_lost", out)
        return out.astype("<U9")

    def at_bound(self, thrust: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Working actuators whose value ((m,) or (N, m)) is at a bound."""
        # T >= ub - band or T <= lb + band; failed actuators have infinite thresholds, so
        # they never count.
        return (thrust >= self._sat_hi) | (thrust <= self._sat_lo)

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
        tau : (n,) ndarray
            Demand [N, N m].
        residual : (n,) ndarray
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
        if self.rank < self.n_rows:
            out = self._left_null_T @ (tau / scale)
            if float(out @ out) > RANGE_TOL * RANGE_TOL:
                # The DOFs the demand leaves the range in (u, relative to ``scale``), and
                # this allocation's own residual B T - tau: how a method trades the
                # unreachable part against the rest differs (least squares spreads it,
                # an error-priority method leaves it in one DOF), so the numbers are the
                # result's, never the least-squares projection's.
                u = self.left_null @ out
                away = [self.dof_names[j] for j in range(self.n_rows) if abs(u[j]) > RANGE_TOL]
                shown = [f"{self.dof_names[j]} {float(residual[j]):+.4g}"
                         for j in range(self.n_rows) if abs(residual[j]) > MET_TOL * scale]
                why = []
                if self.lost_dofs:
                    why.append("lost: " + ", ".join(self.lost_dofs))
                if self.coupled_dofs:
                    why.append("coupled: " + ", ".join(self.coupled_dofs))
                return "dof_lost", (
                    "the demand has a component the working thrusters cannot produce (in "
                    + ", ".join(away) + f"; {self.describe_failed()}; " + "; ".join(why)
                    + "); residual (achieved - demand): "
                    + (", ".join(shown) if shown else "none above the tolerance")
                    + " [N, N m]"
                )
        worst = float(abs(residual).max())
        if worst > MET_TOL * scale:
            at = [self.names[i] for i in np.flatnonzero(saturated)]
            if not at:  # no bound is active: the method's own trade-off, not the bounds
                return "saturated", (
                    "the demand is not met although no thruster is at a bound (the "
                    "method's own trade-off, e.g. an effort term or an iteration limit); "
                    f"max |residual| = {worst:.4g} [N, N m]")
            return "saturated", (
                f"thrust bounds prevent meeting the demand ({', '.join(at)} at their "
                f"bounds); max |residual| = {worst:.4g} [N, N m]")
        return "ok", ""
