"""Constrained allocation as a convex QP, solved with cvxpy (the reference solver).

The QP (docs/model.rst, 'Allocation'): for working thrusters, in delivered thrust ``T``
[N],

.. math::

    \\min_T \\; \\|D (B T - \\tau)\\|^2 + \\varepsilon \\|L T\\|^2
    \\quad \\text{s.t.} \\quad -e_i T_{max,i} \\le T_i \\le e_i T_{max,i}, \\qquad
    T_i = 0 \\text{ for failed } i,

with ``D = diag(w_tau)`` the DOF priority weights, ``T_max,i`` the steady-state thrust at the
voltage limit (+-24 V for the paper's vehicle, or a partly failed drive's ``V_limit``) and
``e_i`` the effectiveness (:mod:`auvctl.health`).

Regularisation, and why the QP equals the pseudo-inverse exactly. The residual term alone
does not fix ``T`` when the working columns of ``B`` have a null space (the paper vehicle's
six thrusters produce five DOFs, so there is always one internal-force direction), so a small
term ``eps ||L T||^2`` makes the QP strictly convex and its solution unique. With the default
``regularization="null"``, ``L = P_N W^{1/2}`` where ``P_N`` is the orthogonal projector onto
the null space of ``D B_J W^{-1/2}`` (``W`` the Eq. 18 thrust weights): it penalises only the
internal-force component, which does not change ``B T``. Split ``y = W^{1/2} T`` into a range
and a null-space part: the residual depends only on the first, the penalty only on the second,
so the unconstrained minimiser is ``y_n = 0`` and ``y_r = (D B W^{-1/2})^+ D tau`` -- exactly
the weighted pseudo-inverse of :mod:`auvctl.allocation.pinv`. Hence, **whenever the
pseudo-inverse is within the bounds, the QP's solution is the pseudo-inverse**, to solver
accuracy (tested to 1e-6 N), with no bias that shrinks with ``eps``. ``regularization="full"``
(``L = W^{1/2}``, the textbook damped least squares ``eps T^T W T``) is offered for comparison;
it is only O(eps) close to the pseudo-inverse.

When a bound is active the QP trades residual against internal force, by at most
``eps ||L T||^2`` in the objective. The default ``eps = 1e-6`` (dimensionless: both terms are
in N^2) keeps that trade small: on demands inside the attainable set the QP's residual stays
below 1.4e-4 N (measured over 1200 demands and 24 fault sets per vehicle; it scales with
``eps``: 1.4e-3 N at 1e-5, 0.015 N at 1e-4). The price is a Hessian condition number near
2e6, harmless for an active-set solver (DAQP) but enough to leave an interior-point solver's
thrusts about 2e-6 N off at tolerances of 1e-14; hence the polishing step below.

Numerics. The problem is solved in scaled variables ``x_i = T_i / (e_i T_max,i)`` so that the
bounds are the constant box ``-1 <= x <= 1`` for every health state: a failed thruster's
column is scaled to zero (and ``x_i`` pinned by a unit penalty), so no interior-point solver
meets a zero-width bound, and the objective is divided by ``T_ref^2`` (``T_ref`` the largest
healthy bound) so that its data are O(1). The cvxpy problem is built once per allocator with
``cp.Parameter`` for the scaled ``B``, the regulariser and the demand (DPP, checked with
``problem.is_dcp(dpp=True)``); a new health state or demand only sets parameter values, and
each solve is ``solve(warm_start=True)`` with Clarabel at tight tolerances (1e-14; at
cvxpy's default tolerances, or with OSQP, thrusts are off by 0.04 N to over 1 N), retried
once at 1e-13 if Clarabel stops at "almost solved". The solution is then *polished*: the
variables at a bound are fixed, the KKT system of the rest is solved exactly, and the result
is kept only if it is feasible with multipliers of the right sign (the exact optimum); else
Clarabel's own point is used. The solver status says which (``"optimal (polished)"``;
``"optimal_inaccurate (polished)"`` when Clarabel stopped short but its active set verified).

The solver status is always checked: ``optimal`` is used as is; ``optimal_inaccurate`` gives
status ``"inaccurate"``; anything else, an exception or a non-finite solution gives status
``"fallback"`` with the clipped pseudo-inverse's thrusts, and the message says so. Nothing here
raises for a solver failure.

References
----------
Diamond & Boyd, "CVXPY", JMLR 2016; Agrawal et al., "Differentiable convex optimization
layers" (DPP), NeurIPS 2019; Goulart & Chen, "Clarabel", 2024; Johansen & Fossen, "Control
allocation -- a survey", Automatica 49 (2013), section 2.2 (least-squares QP allocation).
"""

from __future__ import annotations

import difflib
import math
import warnings
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError
from ..health import ThrusterHealth
from ..params import Vehicle
from .base import Allocator
from .pinv import weighted_pinv
from .problem import AllocationProblem
from .setup import AllocationSetup

__all__ = ["QPFormulation", "QPAllocator", "DEFAULT_EPSILON", "CLARABEL_OPTIONS",
           "CLARABEL_RETRY"]

#: Default weight of the regulariser, dimensionless (both objective terms are in N^2).
DEFAULT_EPSILON = 1e-6

#: Clarabel settings of the reference solve. Measured against DAQP at eps = 1e-4 on 200
#: random demands and fault sets per vehicle: 1e-10 gives thrusts up to 4e-3 N off, 1e-12
#: up to 3e-5 N, 1e-13 up to 4e-7 N, 1e-14 up to 5e-8 N (paper AUV) but "almost solved" on
#: 6 % of the BlueROV2's demands, hence one retry at 1e-13. At the default eps = 1e-6 the
#: unpolished thrusts are up to 2e-6 N off; polished, 2e-8 N.
CLARABEL_OPTIONS: dict[str, Any] = {
    "tol_gap_abs": 1e-14,
    "tol_gap_rel": 1e-14,
    "tol_feas": 1e-14,
    "tol_ktratio": 1e-12,
    "max_iter": 400,
}
#: Settings of the one retry when the first solve is not ``optimal`` (1e-13: about 4e-7 N).
CLARABEL_RETRY: dict[str, Any] = {
    "tol_gap_abs": 1e-13,
    "tol_gap_rel": 1e-13,
    "tol_feas": 1e-13,
    "tol_ktratio": 1e-11,
    "max_iter": 400,
}


def _check_clarabel_options(options: dict[str, Any], name: str) -> None:
    """Refuse Clarabel settings the solver would reject or misread mid-run.

    Each name must be a Clarabel setting, of the type of its default: true/false, a string,
    a whole number >= 0 or a number >= 0 (``time_limit`` may be infinite).

    Raises
    ------
    InputError
        For an unknown setting or a value of the wrong type or sign.
    """
    import clarabel

    defaults = clarabel.DefaultSettings()
    known = sorted(k for k in dir(defaults) if not k.startswith("_") and k != "default")
    for key, value in options.items():
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise InputError(f"{name}: unknown Clarabel setting {key!r}{hint}")
        default = getattr(defaults, key)
        where = f"{name}.{key}"
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise InputError(f"{where}: expected true or false, got {value!r}")
        elif isinstance(default, str):
            if not isinstance(value, str):
                raise InputError(f"{where}: expected a string, got {value!r}")
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise InputError(f"{where}: expected a whole number >= 0, got {value!r}")
        elif isinstance(default, float):
            if (isinstance(value, bool) or not isinstance(value, int | float) or value < 0
                    or (math.isnan(value) or (math.isinf(value) and key != "time_limit"))):
                raise InputError(f"{where}: expected a number >= 0, got {value!r}")


class QPFormulation:
    """The allocation QP of one health state in scaled variables (shared by both QP solvers).

    ``x = T / S`` with ``S_i = max(ub_i, -lb_i)`` (``e_i T_max,i`` for symmetric bounds; 0
    for a failed thruster, whose ``x_i`` is pinned at 0 in ``[-1, 1]``); the problem is
    ``min 1/2 x^T H x + (G tau)^T x`` subject to ``xl <= x <= xu`` with ``xl = lb / S``,
    ``xu = ub / S`` (``-1`` and ``1`` when the bounds are symmetric), which is the physical
    objective divided by ``T_ref^2 / 2``.

    Parameters
    ----------
    B : (n, m) ndarray
        Configuration matrix.
    s : AllocationSetup
        Health-state data (bounds, working thrusters).
    weights : (m,) ndarray
        Thrust weights ``w > 0``.
    dof_weights : (n,) ndarray
        DOF weights ``w_tau >= 0``.
    epsilon : float
        Regulariser weight [-].
    regularization : {"null", "full"}
        See the module docstring.
    T_ref : float
        Reference thrust for scaling [N].

    Attributes
    ----------
    M : (n, m) ndarray
        ``D B diag(S) / T_ref``.
    R : (m, m) ndarray
        ``sqrt(eps) L diag(S) / T_ref`` plus a unit pin on failed thrusters.
    H : (m, m) ndarray
        ``2 (M^T M + R^T R)``, symmetric positive definite.
    G : (m, n) ndarray
        ``-2 M^T D / T_ref``; the linear term is ``G @ tau``.
    S : (m,) ndarray
        Scale: ``T = S * x`` (0 for failed thrusters).
    xl, xu : (m,) ndarray
        Bounds of ``x`` (``-1`` and ``1`` for a failed thruster, pinned at 0 by ``R``).
    L : (m, m) ndarray
        The regulariser matrix in physical units.
    """

    def __init__(
        self, B: NDArray[np.float64], s: AllocationSetup, weights: NDArray[np.float64],
        dof_weights: NDArray[np.float64], epsilon: float,
        regularization: Literal["null", "full"], T_ref: float,
        preferred: NDArray[np.float64] | None = None,
    ) -> None:
        m = B.shape[1]
        J = s.idx
        self.epsilon = epsilon
        self.T_ref = T_ref
        self.S = np.where(s.working, np.maximum(s.ub, -s.lb), 0.0)
        S1 = np.where(s.working, self.S, 1.0)
        # lb / S and ub / S: exactly -1 and 1 when the bounds are symmetric.
        self.xl = np.where(s.working, s.lb / S1, -1.0)
        self.xu = np.where(s.working, s.ub / S1, 1.0)
        w_sqrt = np.sqrt(weights[J])
        L = np.zeros((m, m))
        if regularization == "null":
            Bt = (dof_weights[:, None] * B[:, J]) / w_sqrt[None, :]
            P_N = np.eye(J.size) - np.linalg.pinv(Bt, rcond=1e-10) @ Bt
            L[np.ix_(J, J)] = P_N * w_sqrt[None, :]
        else:
            L[J, J] = w_sqrt
        self.L = L
        self.D = dof_weights
        self.M = (dof_weights[:, None] * B) * self.S[None, :] / T_ref
        pin = np.diag((~s.working).astype(float))
        self.R = np.sqrt(epsilon) * L * self.S[None, :] / T_ref + pin
        self.H = 2.0 * (self.M.T @ self.M + self.R.T @ self.R)
        self.H = 0.5 * (self.H + self.H.T)
        self.G = -2.0 * self.M.T * (dof_weights[None, :] / T_ref)
        # A preferred value u_p (AllocationProblem.preferred) moves the regulariser's
        # centre: eps ||L (T - T_p)||^2 adds f0 = -2 R^T R x_p to the linear term.
        self.T_p = np.zeros(m) if preferred is None else np.asarray(preferred, dtype=float)
        self.x_p = np.where(s.working, self.T_p / S1, 0.0)
        self.f0 = (np.zeros(m) if preferred is None
                   else -2.0 * self.R.T @ (self.R @ self.x_p))

    def objective(self, T: NDArray[np.float64], tau: NDArray[np.float64], B: NDArray[np.float64]
                  ) -> float:
        """Physical objective ``||D (B T - tau)||^2 + eps ||L T||^2`` [N^2].

        Parameters
        ----------
        T : (m,) ndarray
            Thrusts [N].
        tau : (n,) ndarray
            Demand [N, N m].
        B : (n, m) ndarray
            Configuration matrix.
        """
        r = self.D * (B @ T - tau)
        return float(r @ r + self.epsilon * np.sum((self.L @ (T - self.T_p)) ** 2))

    def kkt_violation(self, T: NDArray[np.float64], tau: NDArray[np.float64],
                      tol: float = 1e-9) -> float:
        """Largest violation of the KKT conditions at thrusts ``T`` [N], in scaled units.

        For ``min 1/2 x^T H x + f^T x`` on the box ``[xl, xu]`` the conditions are: gradient
        ``g = H x + f`` zero at free variables, ``g <= 0`` at the upper bound, ``g >= 0`` at
        the lower one, and ``xl <= x <= xu`` (a variable within ``tol`` of a bound counts as
        on it).

        Parameters
        ----------
        T : (m,) ndarray
            Thrusts to check [N].
        tau : (n,) ndarray
            Demand [N, N m].
        tol : float, default 1e-9
            Distance from a bound, in scaled units, within which a variable is active.

        Returns
        -------
        float
            0 at the exact optimum; the stationarity violation is in units of the scaled
            gradient (O(1) for a badly wrong point).
        """
        S = np.where(self.S > 0, self.S, 1.0)
        x = np.where(self.S > 0, T / S, 0.0)
        g = self.H @ x + self.G @ tau + self.f0
        upper = x >= self.xu - tol
        lower = x <= self.xl + tol
        free = ~(upper | lower)
        viol = [float(np.max(np.maximum(x - self.xu, self.xl - x))), 0.0]
        if free.any():
            viol.append(float(np.max(np.abs(g[free]))))
        if upper.any():
            viol.append(float(np.max(g[upper])))
        if lower.any():
            viol.append(float(np.max(-g[lower])))
        return float(max(viol))


    def polish(self, T: NDArray[np.float64], tau: NDArray[np.float64],
               active_tol: float = 1e-6) -> NDArray[np.float64] | None:
        """Refine an approximate solution by solving the KKT system of its active set.

        The variables within ``active_tol`` (scaled units) of a bound are fixed there and
        the others solved from ``H_ff x_f = -(f_f + H_fa x_a)``. The refined point is
        returned only if it is feasible and every multiplier has the right sign (so it is
        the exact optimum of the convex QP); otherwise ``None``. Interior-point solvers end
        near, not on, the optimum; this is the "polishing" step of OSQP (Stellato et al.,
        Math. Prog. Comp. 2020, section 4.3).

        Parameters
        ----------
        T : (m,) ndarray
            Approximate thrusts [N].
        tau : (n,) ndarray
            Demand [N, N m].
        active_tol : float, default 1e-6
            Distance from a bound, in scaled units, that counts as active.

        Returns
        -------
        (m,) ndarray or None
            Polished thrusts [N].
        """
        S = np.where(self.S > 0, self.S, 1.0)
        x = np.where(self.S > 0, T / S, 0.0)
        f = self.G @ tau + self.f0
        upper = x >= self.xu - active_tol
        lower = x <= self.xl + active_tol
        free = ~(upper | lower)
        xp = np.where(upper, self.xu, np.where(lower, self.xl, x))
        if free.any():
            Hff = self.H[np.ix_(free, free)]
            rhs = -(f[free] + self.H[np.ix_(free, ~free)] @ xp[~free])
            try:
                xp[free] = np.linalg.solve(Hff, rhs)
            except np.linalg.LinAlgError:  # a singular active set: keep the solver's point
                return None
        g = self.H @ xp + f
        tol = 1e-10 * (1.0 + float(np.max(np.abs(f))))
        if (np.any(xp > self.xu + 1e-12) or np.any(xp < self.xl - 1e-12)
                or np.any(g[upper] > tol) or np.any(g[lower] < -tol)):
            return None
        return np.clip(xp, self.xl, self.xu) * self.S


class QPBase(Allocator):
    """Options and per-health formulation shared by the cvxpy and DAQP allocators."""

    def __init__(
        self,
        problem: Vehicle | AllocationProblem,
        *,
        weights: ArrayLike | None = None,
        dof_weights: ArrayLike | None = None,
        epsilon: float = DEFAULT_EPSILON,
        regularization: Literal["null", "full"] = "null",
    ) -> None:
        super().__init__(problem, dof_weights=dof_weights)
        w = self._check_thrust_weights(weights)
        if (isinstance(epsilon, bool) or not isinstance(epsilon, int | float | np.floating)
                or not (np.isfinite(epsilon) and 0 < epsilon <= 1e6)):
            raise InputError(f"epsilon: expected a positive regulariser weight <= 1e6, got "
                             f"{epsilon!r}")
        if regularization not in ("null", "full"):
            raise InputError(f"regularization: expected 'null' or 'full', got "
                             f"{regularization!r}")
        self.weights = w
        self.epsilon = float(epsilon)
        self.regularization = regularization
        # Largest healthy bound magnitude [N]: the scale of the QP's variables and objective.
        self.T_ref = self.problem.reach

    def _prepare(self, s: AllocationSetup) -> None:
        # The clipped pseudo-inverse is the fallback when a solver fails.
        P = np.zeros((self.m, self.n))
        P[s.idx] = weighted_pinv(self.B[:, s.idx], self.weights[s.idx], self.dof_weights)
        s.data["P"] = P
        s.data["qp"] = QPFormulation(self.B, s, self.weights, self.dof_weights, self.epsilon,
                                     self.regularization, self.T_ref,
                                     self.problem.preferred_within(s.lb, s.ub, s.working))

    def formulation(self, health: ThrusterHealth | None = None) -> QPFormulation:
        """The :class:`QPFormulation` of a health state (healthy if ``None``).

        Parameters
        ----------
        health : ThrusterHealth, optional
            Health state.
        """
        return self.setup(health).data["qp"]

    def _fallback(self, tau: NDArray[np.float64], s: AllocationSetup, why: str, raw: str
                  ) -> tuple[NDArray[np.float64], str, str, str]:
        T = s.data["P"] @ tau
        return T, "fallback", f"{why}; used the clipped pseudo-inverse instead", raw


class QPAllocator(QPBase):
    """The allocation QP solved by cvxpy (DPP, built once) with Clarabel.

    Parameters
    ----------
    problem : Vehicle or AllocationProblem
    weights : (m,) array_like, optional
        Thrust weights of the regulariser (as in Eq. 18); the problem's, or ones, if
        omitted.
    dof_weights : (n,) array_like, optional
        DOF priority weights ``w_tau`` on the residual; ones if omitted.
    epsilon : float, default 1e-6
        Regulariser weight [-] (see the module docstring).
    regularization : {"null", "full"}, default "null"
        ``"null"`` penalises only internal forces (the QP then equals the pseudo-inverse
        exactly where that is within bounds); ``"full"`` penalises ``T^T W T``.
    solver : str, default "CLARABEL"
        cvxpy solver name.
    solver_options : dict, optional
        Options for ``problem.solve``; :data:`CLARABEL_OPTIONS` for Clarabel if omitted.
    retry_options : dict, optional
        Options for one more solve when the first is not ``optimal`` (Clarabel at 1e-14
        occasionally stops at "almost solved" on the BlueROV2); :data:`CLARABEL_RETRY` for
        Clarabel if omitted.
    polish : bool, default True
        Refine the solver's point by solving the KKT system of its active set
        (:meth:`QPFormulation.polish`), kept only if it verifies as the exact optimum; the
        solver status then reads ``"optimal (polished)"``. With ``polish=False`` the thrusts
        are Clarabel's, accurate to about 2e-6 N at the default ``epsilon``.

    Notes
    -----
    About 1 ms per call on the paper's vehicle (2-core test machine); the reference against
    which :class:`~auvctl.allocation.fast_qp.FastQPAllocator` is checked, not a control-loop
    solver.
    """

    method = "qp"

    def __init__(
        self,
        problem: Vehicle | AllocationProblem,
        *,
        weights: ArrayLike | None = None,
        dof_weights: ArrayLike | None = None,
        epsilon: float = DEFAULT_EPSILON,
        regularization: Literal["null", "full"] = "null",
        solver: str = "CLARABEL",
        solver_options: dict[str, Any] | None = None,
        retry_options: dict[str, Any] | None = None,
        polish: bool = True,
    ) -> None:
        import cvxpy as cp

        super().__init__(problem, weights=weights, dof_weights=dof_weights, epsilon=epsilon,
                         regularization=regularization)
        m, n = self.m, self.n
        self._x = cp.Variable(m, name="x")
        self._M = cp.Parameter((n, m), name="M")
        self._R = cp.Parameter((m, m), name="R")
        self._t = cp.Parameter(n, name="tau_scaled")
        if self.problem.preferred is None:
            self._rp = None
            reg = cp.sum_squares(self._R @ self._x)
        else:  # the regulariser centred on u_p: ||R x - R x_p||
            self._rp = cp.Parameter(m, name="R_x_preferred")
            reg = cp.sum_squares(self._R @ self._x - self._rp)
        objective = cp.sum_squares(self._M @ self._x - self._t) + reg
        if self.problem.symmetric:
            box = [self._x >= -1.0, self._x <= 1.0]
            self._xl = self._xu = None
        else:  # asymmetric bounds: the box of each health state, as parameters
            self._xl = cp.Parameter(m, name="x_lower")
            self._xu = cp.Parameter(m, name="x_upper")
            box = [self._x >= self._xl, self._x <= self._xu]
        self.qp = cp.Problem(cp.Minimize(objective), box)
        if not self.qp.is_dcp(dpp=True):  # pragma: no cover - a programming error
            raise RuntimeError("the allocation QP is not DPP; it would be rebuilt every call")
        installed = cp.installed_solvers()
        if not isinstance(solver, str) or solver.upper() not in installed:
            raise InputError(f"solver: expected a cvxpy solver installed here "
                             f"({', '.join(installed)}), got {solver!r}")
        for name, opts in (("solver_options", solver_options), ("retry_options", retry_options)):
            if opts is not None and (not isinstance(opts, dict)
                                     or not all(isinstance(k, str) for k in opts)):
                raise InputError(f"{name}: expected a table of {solver} options, got {opts!r}")
            if opts is not None and solver.upper() == "CLARABEL":
                _check_clarabel_options(opts, name)
        if not isinstance(polish, bool):
            raise InputError(f"polish: expected true or false, got {polish!r}")
        self.solver = solver
        clarabel = solver.upper() == "CLARABEL"
        if solver_options is None:
            solver_options = dict(CLARABEL_OPTIONS) if clarabel else {}
        if retry_options is None:
            retry_options = dict(CLARABEL_RETRY) if clarabel else {}
        self.solver_options = solver_options
        self.retry_options = retry_options
        self.polish = polish
        self._loaded: AllocationSetup | None = None
        self._cp = cp

    def _run(self, options: dict[str, Any]) -> tuple[str, NDArray[np.float64] | None, str]:
        """One solve: (status, x or None, error text)."""
        cp = self._cp
        try:
            with warnings.catch_warnings():
                # cvxpy warns "Solution may be inaccurate"; the status says it, and the
                # test suite turns warnings into errors.
                warnings.simplefilter("ignore")
                self.qp.solve(solver=self.solver, warm_start=True, **options)
        except (cp.error.SolverError, ArithmeticError, ValueError, TypeError) as exc:
            # TypeError: the solver rejects an option (e.g. an unknown Clarabel setting).
            text = str(exc).splitlines()[0] if str(exc) else ""
            return "error", None, f"{type(exc).__name__}: {text}"
        x = self._x.value
        if x is None or not np.all(np.isfinite(x)):
            return str(self.qp.status), None, ""
        return str(self.qp.status), np.array(x), ""

    def _solve(self, tau: NDArray[np.float64], s: AllocationSetup
               ) -> tuple[NDArray[np.float64], str | None, str, str]:
        cp = self._cp
        q: QPFormulation = s.data["qp"]
        if self._loaded is not s:
            self._M.value = q.M
            self._R.value = q.R
            if self._rp is not None:
                self._rp.value = q.R @ q.x_p
            if self._xl is not None:
                self._xl.value = q.xl
                self._xu.value = q.xu
            self._loaded = s
        self._t.value = q.D * tau / q.T_ref
        status, x, err = self._run(self.solver_options)
        if status != cp.OPTIMAL and self.retry_options:
            status2, x2, err2 = self._run(self.retry_options)
            if x2 is not None and (status2 == cp.OPTIMAL or x is None):
                status, x, err = status2, x2, err2
        where = f"cvxpy/{self.solver}"
        if x is None:
            why = f"{where} raised {err}" if err else f"{where} returned status {status!r}"
            return self._fallback(tau, s, why, status)
        T = q.S * x
        if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and self.polish:
            # A polished point that passes the KKT check is the exact optimum, whatever
            # accuracy the solver claimed for its own point.
            Tp = q.polish(T, tau)
            if Tp is not None:
                return Tp, None, "", f"{status} (polished)"
        if status == cp.OPTIMAL:
            return T, None, "", status
        if status == cp.OPTIMAL_INACCURATE:
            return T, "inaccurate", (f"{where} returned {status!r}; thrusts clipped to the "
                                     "bounds but may be off the optimum"), status
        return self._fallback(tau, s, f"{where} returned status {status!r}", status)
