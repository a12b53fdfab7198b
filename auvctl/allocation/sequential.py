"""Sequential least squares: error first, then effort (SLS), by two exact solves.

The problem (Härkegård's sequential least squares), on the working thrusters ``J``:

.. math::

    T^* = \\arg\\min_{T \\in \\mathcal{M}} \\|W^{1/2} (T - T_d)\\|, \\qquad
    \\mathcal{M} = \\arg\\min_{lb \\le T \\le ub} \\|D (B T - \\tau)\\|,

with ``D = diag(w_tau)`` the DOF weights, ``W = diag(w)`` the thrust weights and ``T_d``
the desired thrust (0 here; the previous thrust in dynamic allocation,
:mod:`auvctl.allocation.dynamic`). Solved in two phases, each exactly:

1. bounded least squares ``min ||D (B T - tau)||`` by the BVLS active-set algorithm
   (Stark & Parker 1995; :func:`scipy.optimize.lsq_linear` with ``method="bvls"``), whose
   achieved force ``v* = D B T_1`` is unique even when ``T_1`` is not;
2. ``min ||W^{1/2} (T - T_d)||^2`` subject to ``U^T D B T = U^T v*`` (``U`` an orthonormal
   basis of the range of ``D B_J``, so the rows are independent; held to within
   ``1e-10 (1 + max|tau|)``) and the bounds, a strictly convex QP solved by DAQP.

**Where methods coincide.** SLS and minimal least squares (:mod:`auvctl.allocation.mls`)
solve the *same* problem by different algorithms, so they return the same thrusts (tested
to 1e-6 N); they differ in speed only. Inside the attainable set ``M`` is the set of exact
solutions and, with ``T_d = 0``, SLS returns the weighted pseudo-inverse whenever that is
within bounds -- as the default weighted QP (``"fast-qp"``, ``"qp"``) does. Outside it, the
weighted QP ``||D (B T - tau)||^2 + eps ||L T||^2`` trades up to ``eps``-small amounts of
residual for internal force; it is the weighted least-squares (WLS) approximation of SLS,
equal in the limit ``eps -> 0``.

The problem is solved in scaled variables ``x = T / S`` (``S_i`` the healthy bound of the
working thruster), so both phases see O(1) data.

References
----------
Härkegård, O., "Backstepping and control allocation with applications to flight control",
PhD thesis, Linköping University, 2003, section 5.2 (SLS); QCAT ``sls_alloc``; Stark, P. B. &
Parker, R. L., "Bounded-variable least-squares: an algorithm and applications", Computational
Statistics 10(2), 1995; Arnström, Bemporad & Axehill, IEEE TAC 67(8), 2022 (DAQP).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import range_basis
from ..params import Vehicle
from .base import Allocator
from .problem import AllocationProblem
from .setup import AllocationSetup

__all__ = ["SequentialLSAllocator", "sequential_ls", "SLSInfo"]

#: Band within which phase 2 holds the achieved force of phase 1, relative to
#: ``1 + max|tau|`` in scaled units (far below MET_TOL = 1e-6, far above round-off).
EQ_BAND = 1e-10


@dataclass(frozen=True)
class SLSInfo:
    """How a sequential least-squares solve went.

    Attributes
    ----------
    ok : bool
        Both phases succeeded.
    status : str
        Raw status of both phases.
    """

    ok: bool
    status: str


def sequential_ls(
    A: NDArray[np.float64], b: NDArray[np.float64], lb: NDArray[np.float64],
    ub: NDArray[np.float64], w: NDArray[np.float64], xd: NDArray[np.float64],
    U: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], SLSInfo]:
    """Solve ``min_{x in M} ||W^1/2 (x - xd)||``, ``M = argmin_{lb<=x<=ub} ||A x - b||``.

    Parameters
    ----------
    A : (r, n) ndarray
        Residual matrix (``D B S / T_ref`` in scaled units).
    b : (r,) ndarray
        Target (``D tau / T_ref``).
    lb, ub : (n,) ndarray
        Bounds of ``x``, ``lb <= ub``.
    w : (n,) ndarray
        Positive effort weights.
    xd : (n,) ndarray
        Desired ``x``.
    U : (r, k) ndarray, optional
        Orthonormal basis of the range of ``A`` (:func:`auvctl._linalg.range_basis`), for a
        caller that solves many problems with the same ``A``; computed here if omitted.

    Returns
    -------
    x : (n,) ndarray
        The solution (phase 1's point if phase 2 failed).
    info : SLSInfo
    """
    import daqp
    from scipy.optimize import lsq_linear

    n = A.shape[1]
    fixed = ub - lb <= 0.0
    if fixed.all():
        return lb.copy(), SLSInfo(True, "every thrust fixed")
    # Phase 1 (BVLS cannot take lb == ub: pin such variables and solve the others).
    x1 = lb.copy()
    fr = ~fixed
    r1 = lsq_linear(A[:, fr], b - A[:, fixed] @ lb[fixed], bounds=(lb[fr], ub[fr]),
                    method="bvls", tol=1e-13, max_iter=50 * n)
    if r1.status < 0:
        return np.clip(np.zeros(n), lb, ub), SLSInfo(False, f"BVLS: {r1.message}")
    x1[fr] = r1.x
    v = A @ x1
    if U is None:
        U = range_basis(A)
    if U.shape[1] == 0:
        return x1, SLSInfo(True, "no producible direction")
    C = U.T @ A
    c = U.T @ v
    band = EQ_BAND * (1.0 + float(np.max(np.abs(b))))
    H = np.diag(w)
    f = -w * xd
    bu = np.concatenate([ub, c + band])
    bl = np.concatenate([lb, c - band])
    x2, _, flag, _ = daqp.solve(H, f, np.ascontiguousarray(C), bu, bl,
                                np.zeros(n + C.shape[0], dtype=np.int32), primal_tol=1e-12,
                                eps_prox=0.0, iter_limit=1000)
    if flag < 1 or not np.all(np.isfinite(x2)):
        return x1, SLSInfo(False, f"BVLS optimal; DAQP exit flag {flag}")
    return np.clip(x2, lb, ub), SLSInfo(True, "BVLS optimal; DAQP optimal")


class SequentialLSAllocator(Allocator):
    """Sequential least squares (error first, then effort); see the module docstring.

    Parameters
    ----------
    problem : Vehicle or AllocationProblem
    weights : (m,) array_like, optional
        Thrust weights ``w_i > 0`` of the effort phase; ones if omitted.
    dof_weights : (n,) array_like, optional
        Residual weights of the error phase; ones if omitted.

    Examples
    --------
    >>> from auvctl import load_vehicle
    >>> from auvctl.allocation import make_allocator
    >>> r = make_allocator("sls", load_vehicle("paper-auv")).allocate([20.0, 0, 10.0, 0, 0, 0])
    >>> (r.thrust.round(6) + 0.0).tolist()
    [10.0, 10.0, 0.0, 0.0, 5.0, 5.0]
    """

    method = "sls"

    def __init__(self, problem: Vehicle | AllocationProblem, *, weights: ArrayLike | None = None,
                 dof_weights: ArrayLike | None = None) -> None:
        super().__init__(problem, dof_weights=dof_weights)
        self.weights = self._check_thrust_weights(weights)

    def _prepare(self, s: AllocationSetup) -> None:
        J = s.idx
        # Scale of each thrust: its larger bound magnitude (ub for symmetric bounds).
        S = np.maximum(s.ub[J], -s.lb[J])
        T_ref = float(np.max(S))
        s.data["S"] = S
        s.data["T_ref"] = T_ref
        s.data["A"] = (self.dof_weights[:, None] * self.B[:, J]) * S[None, :] / T_ref
        s.data["w"] = self.weights[J] * S**2 / T_ref**2
        # The range of A, once per health state rather than once per demand (an SVD).
        s.data["U"] = range_basis(s.data["A"])

    def solve_scaled(
        self, tau: NDArray[np.float64], s: AllocationSetup, lb: NDArray[np.float64],
        ub: NDArray[np.float64], Td: NDArray[np.float64], w: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], SLSInfo]:
        """SLS with per-call bounds, desired thrust and weights (for rate limits, dynamics).

        Parameters
        ----------
        tau : (n,) ndarray
            Demand [N, N m].
        s : AllocationSetup
            Health-state data.
        lb, ub : (m,) ndarray
            Thrust bounds for this call [N], within the health state's bounds.
        Td : (m,) ndarray
            Desired thrust [N].
        w : (m,) ndarray, optional
            Effort weights; the allocator's thrust weights if omitted.

        Returns
        -------
        thrust : (m,) ndarray
            [N], 0 for failed thrusters.
        info : SLSInfo
        """
        J = s.idx
        d = s.data
        S, T_ref = d["S"], d["T_ref"]
        wJ = d["w"] if w is None else w[J] * S**2 / T_ref**2
        x, info = sequential_ls(d["A"], self.dof_weights * tau / T_ref, lb[J] / S, ub[J] / S,
                                wJ, Td[J] / S, d["U"])
        T = np.zeros(self.m)
        T[J] = x * S
        return T, info

    def _solve(self, tau: NDArray[np.float64], s: AllocationSetup
               ) -> tuple[NDArray[np.float64], str | None, str, str]:
        pref = self.problem.preferred_within(s.lb, s.ub, s.working)
        T, info = self.solve_scaled(tau, s, s.lb, s.ub, np.zeros(self.m) if pref is None
                                    else pref)
        if not info.ok:
            return T, "inaccurate", f"{info.status}; the error phase's thrust is used", \
                info.status
        return T, None, "", info.status
