"""Prioritised (lexicographic) allocation: DOFs in priority levels, solved level by level.

The DOFs are split into priority levels ``L_1, ..., L_p`` (every DOF in exactly one level;
default :data:`DEFAULT_LEVELS`: depth first, then horizontal position, then heading,
then roll and pitch). With ``r_j = w_tau,j (B T - tau)_j`` the weighted residual, the
allocation solves, for ``i = 1..p`` in turn,

.. math::

    \\rho_i = \\min_T \\sum_{j \\in L_i} r_j^2 \\quad \\text{s.t.} \\quad
    -e_k T_{max,k} \\le T_k \\le e_k T_{max,k}, \\quad T_k = 0 \\text{ for failed } k, \\quad
    \\sum_{j \\in L_l} r_j^2 = \\rho_l \\ (l < i),

and finally, among the thrusts that attain every ``rho_i``, the one of least ``T^T W T``
(``W`` the Eq. 18 thrust weights). A lower level therefore never trades away residual of a
higher one -- exactly, not through large weights (Kerrigan & Maciejowski, "Designing model
predictive controllers with prioritised constraints and objectives", 2002; Johansen & Fossen,
"Control allocation -- a survey", Automatica 49 (2013), section 2.2.4, on prioritised
allocation).

How each level is solved exactly. A level's objective depends on ``T`` only through the
level's rows of ``B T``, and it is strictly convex in them, so the optimal *achieved force*
``(B T)_{L_l}`` of a level is unique even where its thrusts are not. The constraint "level
``l`` keeps its optimum" is therefore the linear equality ``B_{L_l} T = (B T^*_l)_{L_l}``;
the stacked equalities of the levels above are reduced to an orthonormal basis of their row
space (SVD), so dependent rows (a DOF lost to the faults, two levels sharing a thruster)
never reach the solver. Each level is then a small QP -- ``m`` variables, a box, at most
five equalities -- solved by DAQP (Arnström, Bemporad & Axehill, IEEE TAC 67(8), 2022). A
level's Hessian ``2 A^T A`` is only positive semi-definite (the other levels' directions are
free), which DAQP handles with proximal-point outer iterations (``eps_prox > 0``): each is an
exact active-set solve of ``f(x) + eps/2 ||x - x_k||^2``; they converge to a minimiser of
``f`` itself, not of a weighted blend (Arnström et al., section VI). The final minimum-norm
step has a positive definite Hessian and is a single active-set solve.

Two exact shortcuts keep it fast in a control loop. If the weighted pseudo-inverse (Eq. 18,
``dof_weights`` and ``weights`` as here) meets the whole demand within the bounds, it *is* the
lexicographic solution (every ``rho_i = 0``, and it is the least-``T^T W T`` thrust that meets
the demand), so no QP is solved. A level whose rows of ``B`` are zero for the working
thrusters (a lost DOF, such as roll for the paper's vehicle) has nothing to decide and is
skipped.

Variables are scaled (``x_k = T_k / (e_k T_max,k)``, box ``[-1, 1]``, failed thrusters
removed) and the objective divided by ``T_ref^2`` as in :mod:`auvctl.allocation.qp`.

Statuses are those of :mod:`auvctl.allocation.result`; a DAQP failure at any level gives
status ``"fallback"`` with the clipped pseudo-inverse's thrusts, and the message names the
level.

In the compiled closed loop (:mod:`auvctl.simulation.kernel`) and in
:meth:`~auvctl.allocation.Allocator.allocate_batch`, the same stages of each health state
(:meth:`PrioritizedAllocator.priority_form`) are solved by the exact active-set solver of
:mod:`auvctl.allocation.priority_qp`, written for Numba; where it gives up, that demand is
allocated here, with DAQP. DAQP, level by level, is the independent reference it is tested
against (``tests/test_priority_qp.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import range_and_left_null
from ..exceptions import InputError
from ..health import ThrusterHealth
from ..kinematics import DOF_NAMES
from ..params import Vehicle
from .base import Allocator
from .pinv import weighted_pinv
from .priority_qp import PRIORITY_FAILED, prioritized_thrusts_batch, priority_data
from .problem import AllocationProblem
from .setup import MET_TOL, AllocationSetup

__all__ = ["PrioritizedAllocator", "DEFAULT_LEVELS", "PRIORITY_DAQP_SETTINGS",
           "PROX_RETRIES", "parse_levels"]

#: Default priority levels: depth, then horizontal position, then heading, then roll and
#: pitch. Roll and pitch come last because the vehicle holds them by itself (the restoring
#: moment of a centre of gravity below the centre of buoyancy; the paper's controller does
#: not control roll at all) while depth, position and heading have no restoring force. A
#: level that asks for an exact attitude moment can starve the path: on the BlueROV2 Heavy
#: with T5 and T6 lost, T7 and T8 make the pitch moment ``M = 0.12 Z`` with every heave force
#: they give; holding ``M = 0`` at the first level then needs the horizontal thrusters' pitch
#: arm, ``M = 0.06 (T1 + T2 - T3 - T4)``, whose combination is also ``X = 0.707 (T1 + T2 - T3
#: - T4)``: the surge force becomes ``11.8 M = 1.41 Z``, fixed by the depth loop, and the
#: vehicle leaves the path by 7.98 m where the pseudo-inverse (which trades a pitch residual
#: for it) keeps it to 0.155 m. With pitch last, the prioritised allocation keeps it to
#: 0.155 m too (tests/test_allocation_prioritized.py). Putting roll first loses the path the
#: same way through the horizontal thrusters' roll arm.
DEFAULT_LEVELS: tuple[tuple[str, ...], ...] = (("Z",), ("X", "Y"), ("N",), ("K", "M"))

#: DAQP settings of the level QPs. ``primal_tol`` 1e-12 in scaled units (as in
#: :mod:`auvctl.allocation.fast_qp`); ``eps_prox`` 1e-3 turns on the proximal-point outer
#: iterations the semi-definite level Hessians need, ``eta_prox`` 1e-12 is their stopping
#: tolerance on the change of ``x`` (scaled units; 1e-12 x 79 N). Checked against the exact
#: lexicographic solution (KKT conditions on its active set) to 1e-8 N
#: (tests/test_allocation_prioritized.py).
PRIORITY_DAQP_SETTINGS: dict[str, Any] = {
    "primal_tol": 1e-12, "eps_prox": 1e-2, "eta_prox": 1e-12, "iter_limit": 5000,
}
#: Factors on ``eps_prox`` tried in turn when a level's solve fails. After a level that
#: saturates every thruster the rest of the problem sits at a vertex where more constraints
#: are active than there are free variables; DAQP occasionally reports that degenerate point
#: as infeasible at one proximal weight and solves it at another.
PROX_RETRIES: tuple[float, ...] = (1.0, 10.0, 0.1)

def parse_levels(levels: Sequence[Sequence[str | int]] | None,
                 dof_names: Sequence[str] = DOF_NAMES) -> tuple[tuple[int, ...], ...]:
    """Priority levels as tuples of 0-based DOF (row) indices, checked.

    Parameters
    ----------
    levels : sequence of sequences of str or int, or None
        Highest priority first; each DOF given by name (``"X"``, ..., ``"N"``, or the
        problem's row names; case-insensitive) or 0-based index. Every row must appear
        exactly once. ``None`` gives :data:`DEFAULT_LEVELS` for the six DOFs of a vehicle,
        and one level of every row for other rows.
    dof_names : sequence of str, default ``DOF_NAMES``
        The problem's row names.

    Returns
    -------
    tuple of tuple of int

    Raises
    ------
    InputError
        For an empty level, an unknown DOF, a DOF given twice or a DOF left out.

    Examples
    --------
    >>> parse_levels([["Z", "K", "M"], ["X", "Y"], ["N"]])
    ((2, 3, 4), (0, 1), (5,))
    """
    names = tuple(dof_names)
    n = len(names)
    lookup = {name.upper(): j for j, name in enumerate(names)}
    listed = ", ".join(names)
    if levels is None:
        levels = DEFAULT_LEVELS if names == DOF_NAMES else [list(names)]
    if isinstance(levels, str) or not isinstance(levels, Sequence) or len(levels) == 0:
        raise InputError(f"priority levels: expected a list of lists of DOF names "
                         f"({listed}), highest priority first, got {levels!r}")
    out: list[tuple[int, ...]] = []
    seen: dict[int, int] = {}
    for i, level in enumerate(levels, start=1):
        if isinstance(level, str | int):
            level = [level]
        if not isinstance(level, Sequence) or len(level) == 0:
            raise InputError(f"priority level {i}: expected a non-empty list of DOF names, "
                             f"got {level!r}")
        idx = []
        for dof in level:
            if isinstance(dof, str) and dof.upper() in lookup:
                j = lookup[dof.upper()]
            elif isinstance(dof, int | np.integer) and not isinstance(dof, bool) \
                    and 0 <= int(dof) < n:
                j = int(dof)
            else:
                raise InputError(f"priority level {i}: unknown DOF {dof!r}; expected one of "
                                 f"{listed}")
            if j in seen:
                raise InputError(f"priority levels: DOF {names[j]} appears in level "
                                 f"{seen[j]} and again in level {i}; each DOF belongs to "
                                 "exactly one level")
            seen[j] = i
            idx.append(j)
        out.append(tuple(idx))
    missing = [names[j] for j in range(n) if j not in seen]
    if missing:
        raise InputError(f"priority levels: DOF {', '.join(missing)} missing; every one of "
                         f"{listed} must be in exactly one level (put DOFs you "
                         "do not care about in a last level)")
    return tuple(out)


def _null_space(C: NDArray[np.float64]) -> NDArray[np.float64]:
    """Orthonormal basis (columns) of the null space of ``C``: the left null space of
    ``C^T`` (:func:`auvctl._linalg.range_and_left_null`, its rank tolerance)."""
    return np.ascontiguousarray(range_and_left_null(C.T)[1])


class PrioritizedAllocator(Allocator):
    """Lexicographic allocation over DOF priority levels, each level a DAQP solve.

    Parameters
    ----------
    problem : Vehicle or AllocationProblem
    levels : sequence of sequences of str, optional
        DOF priority levels, highest first (:func:`parse_levels`); default
        :data:`DEFAULT_LEVELS`.
    weights : (m,) array_like, optional
        Thrust weights of the final minimum-norm step (Eq. 18's ``W``); ones if omitted.
    dof_weights : (n,) array_like, optional
        Weights on the residual *within* a level (which DOF of a level gives way first);
        ones if omitted. They never trade one level against another.
    settings : dict, optional
        DAQP settings overriding :data:`PRIORITY_DAQP_SETTINGS`.

    Examples
    --------
    After T1 and T4 fail (the paper's Case 2), T2 and T3 cannot make X, Y and N
    independently; position comes first, so the yaw moment is what gives way
    (``N = 0.47 X + 0.8 Y`` is all they can make):

    >>> from auvctl import load_vehicle
    >>> from auvctl.health import ThrusterHealth
    >>> from auvctl.allocation import make_allocator
    >>> v = load_vehicle("paper-auv")
    >>> alloc = make_allocator("prioritized-qp", v)
    >>> health = ThrusterHealth.from_failed(v, ["T1", "T4"])
    >>> r = alloc.allocate([20.0, 10.0, 0, 0, 0, 5.0], health)
    >>> r.status, abs(r.residual).round(6).tolist()
    ('dof_lost', [0.0, 0.0, 0.0, 0.0, 0.0, 12.4])
    """

    method = "prioritized-qp"

    def __init__(
        self,
        problem: Vehicle | AllocationProblem,
        *,
        levels: Sequence[Sequence[str | int]] | None = None,
        weights: ArrayLike | None = None,
        dof_weights: ArrayLike | None = None,
        settings: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(problem, dof_weights=dof_weights)
        self.levels = parse_levels(levels, self.dof_names)
        self.weights = self._check_thrust_weights(weights)
        self.settings = dict(PRIORITY_DAQP_SETTINGS)
        if settings:
            self.settings.update(settings)
        # Largest healthy bound magnitude [N]: the scale of the variables and the objective.
        self.T_ref = self.problem.reach

    @property
    def level_names(self) -> tuple[tuple[str, ...], ...]:
        """The priority levels as DOF names, highest first."""
        return tuple(tuple(self.dof_names[j] for j in lv) for lv in self.levels)

    def _prepare(self, s: AllocationSetup) -> None:
        J = s.idx
        P = np.zeros((self.m, self.n))
        P[J] = weighted_pinv(self.B[:, J], self.weights[J], self.dof_weights)
        s.data["P"] = P
        # x = T / S in [lb / S, ub / S] ([-1, 1] for symmetric bounds).
        S = np.maximum(s.ub[J], -s.lb[J])
        s.data["xl"] = s.lb[J] / S
        s.data["xu"] = s.ub[J] / S
        # Scaled, weighted rows: r = A x - D tau / T_ref with x = T_J / S.
        A = self.dof_weights[:, None] * self.B[:, J] * S[None, :] / self.T_ref
        s.data["A"] = A
        s.data["S"] = S
        active = [lv for lv in self.levels
                  if np.any(np.abs(A[list(lv)]) > 1e-12 * max(1.0, float(np.abs(A).max())))]
        s.data["levels"] = [list(lv) for lv in active]
        # Final step: min x^T diag(w S^2) x / T_ref^2 -> Hessian 2 diag(w S^2) / T_ref^2.
        s.data["H_norm"] = np.diag(2.0 * self.weights[J] * S ** 2 / self.T_ref ** 2)

    def priority_form(self, health: ThrusterHealth | None = None) -> NDArray[np.float64] | None:
        """The stages of one health state for the compiled solver, or None.

        :func:`auvctl.allocation.priority_qp.priority_data` of the health state (kept per
        health state, so its working set carries over between calls). None when DAQP's
        settings were changed from :data:`PRIORITY_DAQP_SETTINGS` (the compiled solver has
        its own, fixed tolerances), so that such a run keeps DAQP.

        Parameters
        ----------
        health : ThrusterHealth, optional
            Health state; healthy if omitted.
        """
        if self.settings != PRIORITY_DAQP_SETTINGS:
            return None
        s = self.setup(health)
        d = s.data
        if "priority_qp" not in d:
            J, m = s.idx, self.m
            S = np.ones(m)
            xl, xu, A, wf = np.zeros(m), np.zeros(m), np.zeros((self.n, m)), np.zeros(m)
            S[J], xl[J], xu[J], A[:, J] = d["S"], d["xl"], d["xu"], d["A"]
            wf[J] = np.sqrt(self.weights[J]) * d["S"] / self.T_ref
            working = np.zeros(m, dtype=bool)
            working[J] = True
            d["priority_qp"] = priority_data(
                P=d["P"], B=self.B, A=A, dof_weights=self.dof_weights, levels=d["levels"],
                S=S, xl=xl, xu=xu, working=working, final_weights=wf, T_ref=self.T_ref)
        return d["priority_qp"]

    def _solve_batch(self, taus: NDArray[np.float64], s: AllocationSetup
                     ) -> tuple[NDArray[np.float64], list[str | None], list[str], list[str]]:
        """Every demand in one compiled call
        (:func:`auvctl.allocation.priority_qp.prioritized_thrusts_batch`, each warm started
        from the one before); a demand the compiled solver gives up on, and every demand when
        DAQP's settings were changed, goes to DAQP (:meth:`_solve`)."""
        data = self.priority_form(s.health)
        if data is None:
            return super()._solve_batch(taus, s)
        N = len(taus)
        thrust = np.empty((N, self.m))
        codes = np.empty(N, dtype=np.int64)
        prioritized_thrusts_batch(np.ascontiguousarray(taus, dtype=float), data, s.lb, s.ub,
                                  thrust, codes)
        statuses: list[str | None] = [None] * N
        messages = [""] * N
        solver = ["pseudo-inverse within bounds" if c == 0 else "optimal (compiled active set)"
                  for c in codes.tolist()]
        for k in np.flatnonzero(codes == PRIORITY_FAILED):
            thrust[k], statuses[k], messages[k], solver[k] = self._solve(taus[k], s)
        return thrust, statuses, messages, solver

    def _fallback(self, tau: NDArray[np.float64], s: AllocationSetup, why: str, raw: str
                  ) -> tuple[NDArray[np.float64], str, str, str]:
        return (s.data["P"] @ tau, "fallback",
                f"{why}; used the clipped pseudo-inverse instead", raw)

    def _solve(self, tau: NDArray[np.float64], s: AllocationSetup
               ) -> tuple[NDArray[np.float64], str | None, str, str]:
        import daqp

        d = s.data
        T_p = d["P"] @ tau
        scale = 1.0 + float(np.max(np.abs(tau)))
        if (np.all(T_p <= s.ub) and np.all(T_p >= s.lb)
                and float(np.max(np.abs(s.B @ T_p - tau))) <= 1e-3 * MET_TOL * scale):
            return T_p, None, "", "pseudo-inverse within bounds"
        A, S, J = d["A"], d["S"], s.idx
        xl, xu = d["xl"], d["xu"]
        k = J.size
        b = self.dof_weights * tau / self.T_ref
        st = self.settings
        levels = d["levels"]
        # The thrusts that keep every level so far at its optimum: x = x0 + N z, with N an
        # orthonormal basis of the null space of the stacked rows of those levels.
        x0 = np.zeros(k)
        N = np.eye(k)
        rows = np.zeros((0, k))
        for i, lv in enumerate(levels):
            Ai, bi = A[lv], b[lv]
            AN = Ai @ N
            z, flag = self._daqp(daqp, 2.0 * AN.T @ AN, 2.0 * AN.T @ (Ai @ x0 - bi), N, x0, st,
                                 xl, xu)
            if flag < 1:
                return self._fallback(tau, s, f"DAQP failed on priority level {i + 1} "
                                      f"({'/'.join(self.dof_names[j] for j in lv)}), exit flag "
                                      f"{flag}", f"exitflag {flag} at level {i + 1}")
            x0 = np.clip(x0 + N @ z, xl, xu)
            rows = np.vstack([rows, Ai])
            N = _null_space(rows)
            if N.shape[1] == 0:
                break
        if N.shape[1] > 0:
            # Least T^T W T among the thrusts that keep every level's optimum.
            Hn = d["H_norm"]
            z, flag = self._daqp(daqp, N.T @ Hn @ N, N.T @ (Hn @ x0), N, x0,
                                 {**st, "eps_prox": 0.0}, xl, xu)
            if flag < 1:
                return self._fallback(tau, s, f"DAQP failed on the minimum-norm step, exit "
                                      f"flag {flag}", f"exitflag {flag} at the norm step")
            x0 = np.clip(x0 + N @ z, xl, xu)
        T = np.zeros(self.m)
        T[J] = x0 * S
        return T, None, "", "optimal"

    @staticmethod
    def _daqp(daqp: Any, H: NDArray, f: NDArray, N: NDArray, x0: NDArray,
              st: dict[str, Any], xl: NDArray, xu: NDArray) -> tuple[NDArray, int]:
        """``min 1/2 z^T H z + f^T z`` s.t. ``xl <= x0 + N z <= xu``, by DAQP: (z, exit flag).

        Rows of ``N`` that are zero (thrusts already fixed by the levels above) are left out:
        a constraint on a fixed value would only make the problem degenerate.
        """
        keep = np.any(np.abs(N) > 1e-12, axis=1)
        G = np.ascontiguousarray(N[keep])
        H = np.ascontiguousarray(0.5 * (H + H.T))
        f = np.ascontiguousarray(f)
        sense = np.zeros(G.shape[0], np.int32)
        flag = 0
        retries = PROX_RETRIES if st.get("eps_prox", 0.0) > 0 else (1.0,)
        for factor in retries:
            opts = {**st, "eps_prox": st.get("eps_prox", 0.0) * factor}
            z, _, flag, _ = daqp.solve(H, f, G, xu[keep] - x0[keep], xl[keep] - x0[keep], sense,
                                       **opts)
            z = np.asarray(z, dtype=float)
            if flag >= 1 and np.all(np.isfinite(z)):
                return z, int(flag)
        return np.zeros(N.shape[1]), int(flag) if flag < 1 else -100

    def level_residuals(self, tau: ArrayLike, thrust: ArrayLike) -> NDArray[np.float64]:
        """Weighted residual norm of each priority level, ``sqrt(rho_i)``, for given thrusts.

        Parameters
        ----------
        tau : (6,) array_like
            Demand [N, N m].
        thrust : (m,) array_like
            Thrusts [N].

        Returns
        -------
        (p,) ndarray
            ``||w_tau (B T - tau)||`` over each level's DOFs [N, N m], highest level first.
        """
        r = self.dof_weights * (self.B @ np.asarray(thrust, float) - np.asarray(tau, float))
        return np.array([float(np.linalg.norm(r[list(lv)])) for lv in self.levels])
