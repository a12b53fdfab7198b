"""An exact active-set solver for the small box-constrained QPs of allocation, in Numba code.

The bounded weighted least-squares allocation (:mod:`auvctl.allocation.qp`, method
``fast-qp``) is, in the scaled variables of :class:`~auvctl.allocation.qp.QPFormulation`,

.. math::

    \\min_x \\; \\tfrac12 x^T H x + f^T x \\quad \\text{s.t.} \\quad x_l \\le x \\le x_u,

with ``H`` symmetric positive definite (``m <= 12`` thrusters) and ``f = G tau``. Its
solution is unique and is the solution of the KKT system of its optimal active set; this
module finds that set by the primal active-set method for bound constraints (Nocedal &
Wright, *Numerical Optimization*, 2nd ed., Algorithm 16.3; with only bounds, the working
set is a set of variables held at one of their bounds and each iterate solves the
Cholesky-factored subsystem of the free ones):

1. with the working variables at their bounds, solve ``H_FF x_F = -(f_F + H_FW x_W)``;
2. if that point leaves the box by more than :data:`PRIMAL_TOL`, step from the current
   (feasible) point towards it up to the first bound it meets, and hold that variable
   there;
3. otherwise the point is the optimum of the working set: if every held variable's
   multiplier (the gradient ``g = H x + f``, ``g_i >= 0`` at a lower bound, ``g_i <= 0`` at
   an upper one) has the right sign, up to :data:`DUAL_TOL`, it is the optimum of the QP;
   else release the variable of the most wrong multiplier and go to 1.

The working set of the previous call is the starting guess (``state``), so a slowly
varying demand in a control loop is solved in one subsystem solve most of the time; the
iterates stay feasible, and each step lowers the objective, so no working set repeats
except in degenerate ties, which the iteration limit catches.

The tolerances are DAQP's as :mod:`auvctl.allocation.fast_qp` sets it (primal 1e-12,
dual 1e-12, in the scaled units where the bounds are O(1) and ``H``, ``f`` are O(1)), so
both solvers stop on the same working set and their thrusts agree to round-off
(``tests/test_box_qp.py``: 1e-9 N).

:func:`solve_box_qp` is the solver, :func:`qp_thrusts` the allocation (demand to bounded
thrusts) the compiled closed loop runs (:mod:`auvctl.simulation.kernel`),
:func:`qp_thrusts_batch` the same over many demands (studies), and :func:`qp_data` packs
one health state's data for them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import jit

__all__ = ["solve_box_qp", "qp_thrusts", "qp_thrusts_batch", "qp_data", "PRIMAL_TOL",
           "DUAL_TOL", "MAX_ITER", "QP_FAILED"]

#: How far a variable may pass its bound, in scaled units, before it blocks a step (DAQP's
#: ``primal_tol`` in :data:`auvctl.allocation.fast_qp.DAQP_SETTINGS`).
PRIMAL_TOL = 1e-12

#: How wrong a multiplier's sign may be, in scaled units, before its variable is released
#: (DAQP's default ``dual_tol``).
DUAL_TOL = 1e-12

#: Iterations (subsystem solves) before :func:`solve_box_qp` gives up: each iteration adds
#: or releases one variable, and a solve from a cold start needs at most about ``2 m``.
MAX_ITER = 200

#: Returned by :func:`solve_box_qp` and :func:`qp_thrusts` when they give up (iteration
#: limit, a non-finite demand or a subsystem that is not positive definite).
QP_FAILED = -1


@jit
def _solve_free(H: np.ndarray, f: np.ndarray, state: np.ndarray, x: np.ndarray,
                idx: np.ndarray, A: np.ndarray, rhs: np.ndarray, out: np.ndarray) -> bool:
    """Solve the free variables' subsystem into ``out`` (the held ones copied from ``x``);
    False if its matrix is not numerically positive definite."""
    m = H.shape[0]
    k = 0
    for i in range(m):
        out[i] = x[i]
        if state[i] == 0.0:
            idx[k] = i
            k += 1
    for a in range(k):
        i = idx[a]
        s = -f[i]
        for j in range(m):
            if state[j] != 0.0:
                s -= H[i, j] * x[j]
        rhs[a] = s
        for b in range(k):
            A[a, b] = H[i, idx[b]]
    # Cholesky A = L L^T in place (lower triangle), then two triangular solves.
    for a in range(k):
        d = A[a, a]
        for c in range(a):
            d -= A[a, c] * A[a, c]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        A[a, a] = d
        for b in range(a + 1, k):
            s = A[b, a]
            for c in range(a):
                s -= A[b, c] * A[a, c]
            A[b, a] = s / d
    for a in range(k):
        s = rhs[a]
        for c in range(a):
            s -= A[a, c] * rhs[c]
        rhs[a] = s / A[a, a]
    for a in range(k - 1, -1, -1):
        s = rhs[a]
        for c in range(a + 1, k):
            s -= A[c, a] * rhs[c]
        rhs[a] = s / A[a, a]
    for a in range(k):
        out[idx[a]] = rhs[a]
    return True


@jit
def solve_box_qp(H: np.ndarray, f: np.ndarray, xl: np.ndarray, xu: np.ndarray,
                 state: np.ndarray, x: np.ndarray) -> int:
    """Minimise ``1/2 x^T H x + f^T x`` subject to ``xl <= x <= xu`` (exactly).

    Parameters
    ----------
    H : (m, m) ndarray
        Symmetric positive definite Hessian.
    f : (m,) ndarray
        Linear term.
    xl, xu : (m,) ndarray
        Bounds, ``xl <= xu``.
    state : (m,) ndarray
        Working set, in and out: ``-1.0`` held at ``xl``, ``1.0`` held at ``xu``, ``0.0``
        free. In: the starting guess (the previous call's answer, or zeros); out: the
        optimal active set.
    x : (m,) ndarray
        Filled with the solution (within :data:`PRIMAL_TOL` of the box; clip it).

    Returns
    -------
    int
        The number of subsystem solves (>= 1), or :data:`QP_FAILED`.
    """
    m = H.shape[0]
    for i in range(m):
        if not (math.isfinite(f[i])):
            return QP_FAILED
    idx = np.empty(m, dtype=np.int64)
    A = np.empty((m, m))
    rhs = np.empty(m)
    xs = np.empty(m)
    # A feasible start: the held variables at their bounds, the free ones at 0 clipped.
    for i in range(m):
        if state[i] < 0.0:
            x[i] = xl[i]
        elif state[i] > 0.0:
            x[i] = xu[i]
        else:
            x[i] = min(max(0.0, xl[i]), xu[i])
    for it in range(1, MAX_ITER + 1):
        if not _solve_free(H, f, state, x, idx, A, rhs, xs):
            return QP_FAILED
        # The longest feasible step towards the subsystem's solution.
        alpha = 1.0
        block = -1
        for i in range(m):
            if state[i] != 0.0:
                continue
            p = xs[i] - x[i]
            if xs[i] > xu[i] + PRIMAL_TOL and p > 0.0:
                a = (xu[i] - x[i]) / p
                if a < alpha:
                    alpha, block = a, i
            elif xs[i] < xl[i] - PRIMAL_TOL and p < 0.0:
                a = (xl[i] - x[i]) / p
                if a < alpha:
                    alpha, block = a, i
        if block >= 0:
            alpha = max(alpha, 0.0)
            for i in range(m):
                if state[i] == 0.0:
                    x[i] = x[i] + alpha * (xs[i] - x[i])
            if xs[block] > xu[block]:
                state[block] = 1.0
                x[block] = xu[block]
            else:
                state[block] = -1.0
                x[block] = xl[block]
            continue
        for i in range(m):
            x[i] = xs[i]
        # Multipliers of the held variables: release the most wrong one, if any.
        worst = -DUAL_TOL
        release = -1
        for i in range(m):
            if state[i] == 0.0:
                continue
            g = f[i]
            for j in range(m):
                g += H[i, j] * x[j]
            lam = g if state[i] < 0.0 else -g
            if lam < worst:
                worst, release = lam, i
        if release < 0:
            return it
        state[release] = 0.0
    return QP_FAILED


@jit
def qp_thrusts(tau: np.ndarray, G: np.ndarray, qp: np.ndarray, lb: np.ndarray,
               ub: np.ndarray, thrust: np.ndarray) -> int:
    """Thrusts of the bounded weighted least-squares allocation of one demand.

    ``x = argmin 1/2 x^T H x + (G tau)^T x`` on ``[xl, xu]`` (:func:`solve_box_qp`, warm
    started from the working set stored in ``qp``), ``T = clip(S x, lb, ub)`` -- what
    :meth:`auvctl.allocation.FastQPAllocator.allocate` computes with DAQP.

    Parameters
    ----------
    tau : (n,) ndarray
        Demand [N, N m].
    G : (m, n) ndarray
        Linear-term gain of :class:`~auvctl.allocation.qp.QPFormulation`.
    qp : (m + 4, m) ndarray
        :func:`qp_data` of the health state; its last row (the working set) is updated.
    lb, ub : (m,) ndarray
        Thrust bounds [N].
    thrust : (m,) ndarray
        Filled with the thrusts [N].

    Returns
    -------
    int
        Subsystem solves, or :data:`QP_FAILED` (``thrust`` is then left undefined).
    """
    m = G.shape[0]
    f = np.empty(m)
    for i in range(m):
        s = 0.0
        for j in range(tau.shape[0]):
            s += G[i, j] * tau[j]
        f[i] = s
    x = np.empty(m)
    code = solve_box_qp(qp[:m], f, qp[m + 1], qp[m + 2], qp[m + 3], x)
    if code == QP_FAILED:
        return code
    for i in range(m):
        thrust[i] = min(max(x[i] * qp[m, i], lb[i]), ub[i])
    return code


@jit
def qp_thrusts_batch(taus: np.ndarray, G: np.ndarray, qp: np.ndarray, lb: np.ndarray,
                     ub: np.ndarray, thrust: np.ndarray, codes: np.ndarray) -> None:
    """:func:`qp_thrusts` for each row of ``taus`` (``(N, n)``), in order, each warm
    started from the previous one's working set; thrusts into ``thrust`` ``(N, m)``, the
    return codes into ``codes`` ``(N,)``."""
    for k in range(taus.shape[0]):
        codes[k] = qp_thrusts(taus[k], G, qp, lb, ub, thrust[k])


def qp_data(H: NDArray, S: NDArray, xl: NDArray, xu: NDArray) -> NDArray:
    """One health state's QP for :func:`qp_thrusts`: rows ``H`` (``m``), ``S``, ``xl``,
    ``xu`` and the working set (zeros: all free).

    Parameters
    ----------
    H : (m, m) ndarray
        Hessian of :class:`~auvctl.allocation.qp.QPFormulation`.
    S : (m,) ndarray
        Scale ``T = S x`` [N].
    xl, xu : (m,) ndarray
        Bounds of the scaled thrusts.

    Returns
    -------
    (m + 4, m) ndarray
    """
    m = np.shape(S)[0]
    out = np.zeros((m + 4, m))
    out[:m] = H
    out[m], out[m + 1], out[m + 2] = S, xl, xu
    return np.ascontiguousarray(out)
