"""An exact active-set solver for the prioritised (lexicographic) allocation, in Numba code.

The prioritised allocation (:mod:`auvctl.allocation.prioritized`, method
``prioritized-qp``) is a sequence of stages, each, in the scaled variables ``x = T / S`` of
that module,

.. math::

    \\min_x \\; \\tfrac12 \\|A x - b\\|^2 \\quad \\text{s.t.} \\quad x_l \\le x \\le x_u,
    \\quad E x = E x^{(0)},

where ``A, b`` are the weighted rows of one priority level (or, for the last stage, the
thrust weights ``diag(sqrt(w) S / T_ref)`` and ``b = 0``), ``E`` the rows of every level
above it and ``x^(0)`` the previous stage's solution: the higher levels keep their achieved
force exactly. Failed thrusters are not variables (held at 0).

Why a primal active set on the bounds with the equalities through a null-space basis: the
equality rows are few (at most the five DOFs above the last level) and dense, the bounds
many and simple. With a working set ``W`` of thrusters held at a bound and the free set
``F``, every iterate keeps ``E x`` fixed by moving only in ``null(E_F)`` (an orthonormal
basis by SVD, so rows that become dependent once thrusters are held -- a DOF only the held
ones make -- are dropped by rank, never divided by). A level's Hessian ``A^T A`` is only
semi-definite (the other levels' directions are free), so the step on a face is the
*minimum-norm* minimiser of the face's least-squares problem (SVD, rank-truncated), which
exists because the objective is bounded below. Each iteration (Nocedal & Wright,
*Numerical Optimization*, 2nd ed., Algorithm 16.3, with these two changes):

1. step from the current (feasible) point to the face's minimiser; if a free thrust
   leaves its box by more than :data:`PRIMAL_TOL`, stop at the first bound met and hold
   that thrust there;
2. at the face's minimiser, test optimality on the whole feasible set: the steepest
   feasible descent direction ``r`` -- the projection of ``-g`` (``g = A^T (A x - b)``) on
   the tangent cone ``{d : E d = 0, d_k`` into the box for held ``k}`` -- is found by
   non-negative least squares on the held thrusts' multipliers (Lawson & Hanson, *Solving
   Least Squares Problems*, 1974, ch. 23; the equality multipliers are eliminated by
   projecting on ``null(E)``). ``r = 0`` (to :data:`OPT_TOL`) is the KKT certificate of the
   optimum whether or not the equality multipliers are unique, which is why this and not a
   multiplier sign test (a held thrust whose multiplier depends on the choice of a
   dependent equality multiplier would be released and re-held forever);
3. otherwise release the held thrusts ``r`` moves into the box. If the new face's
   minimiser is blocked at once by one of them (possible with a semi-definite Hessian),
   step along ``r`` itself, projected on the face, with an exact line search: a feasible
   direction of strict descent, so the objective decreases at every release and no face
   is visited twice at its minimiser (finite termination; :data:`MAX_ITER` guards
   round-off ties).

The first level is warm started from the previous call's working set (as
:mod:`auvctl.allocation.box_qp`), each later one from the level before. When the weighted
pseudo-inverse meets the demand within the bounds it is the lexicographic solution and is
returned without a solve (the shortcut of :mod:`auvctl.allocation.prioritized`).

:func:`prioritized_thrusts` is the allocation (demand to bounded thrusts) the compiled
closed loop runs (:mod:`auvctl.simulation.kernel`), :func:`prioritized_thrusts_batch` the
same over many demands, and :func:`priority_data` packs one health state's data for them.
DAQP, level by level in :class:`~auvctl.allocation.prioritized.PrioritizedAllocator`, is
the independent Python reference (``tests/test_priority_qp.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .._jit import jit

__all__ = ["prioritized_thrusts", "prioritized_thrusts_batch", "priority_data",
           "solve_stage", "PRIMAL_TOL", "OPT_TOL", "RANK_TOL", "MAX_ITER", "PRIORITY_FAILED",
           "SHORTCUT_TOL"]

#: How far a free variable may pass its bound, in scaled units, before it blocks a step
#: (as :data:`auvctl.allocation.box_qp.PRIMAL_TOL` and DAQP's ``primal_tol`` in the
#: prioritised allocator's settings).
PRIMAL_TOL = 1e-12

#: Optimality: the steepest feasible descent direction's norm, relative to ``1 + |g|``,
#: below which a face's minimiser is the stage's optimum. The face minimiser's own
#: projected gradient is round-off (~1e-15 relative, measured); 1e-11 is four decades above
#: that and, times the 79 N thrust scale, 1e-9 N: below the 1e-8 N the allocation is
#: checked to.
OPT_TOL = 1e-11

#: Singular values below ``RANK_TOL * max(1, largest)`` are zero in the null-space bases
#: and the minimum-norm steps: the rank tolerance of the exact reference
#: (``tests/lexicographic.py``) and of :data:`auvctl._linalg.RANK_RTOL`. Over every level's
#: rows with up to two thrusters failed the kept singular values are >= 0.1 and the dropped
#: ones <= 1e-16.
RANK_TOL = 1e-10

#: Iterations (face solves) of one stage before the solver gives up: each adds or releases
#: thrusts, and a stage from a cold start needs about ``2 m``.
MAX_ITER = 200

#: Returned by :func:`solve_stage` and :func:`prioritized_thrusts` when they give up
#: (iteration limit, a non-finite demand or solution).
PRIORITY_FAILED = -1

#: The pseudo-inverse is the lexicographic solution when it meets the demand to
#: ``SHORTCUT_TOL * (1 + max|tau|)`` [N, N m] within the bounds (1e-3 of
#: :data:`auvctl.allocation.setup.MET_TOL`, as in the allocator's Python path).
SHORTCUT_TOL = 1e-9

#: Header of :func:`priority_data`'s vector: ``m``, ``n``, number of active levels.
_HEADER = 3


@jit
def _offsets(m: int, n: int) -> tuple[int, int, int, int, int, int, int, int, int, int, int,
                                      int]:
    """Start of each block of :func:`priority_data`'s vector (see there)."""
    o_P = _HEADER
    o_B = o_P + m * n
    o_A = o_B + n * m
    o_dw = o_A + n * m
    o_lev = o_dw + n
    o_S = o_lev + n
    o_xl = o_S + m
    o_xu = o_xl + m
    o_work = o_xu + m
    o_wf = o_work + m
    o_state = o_wf + m
    o_end = o_state + m
    return o_P, o_B, o_A, o_dw, o_lev, o_S, o_xl, o_xu, o_work, o_wf, o_state, o_end


@jit
def _null_basis(E: np.ndarray, q: int, cols: np.ndarray, nc: int, N: np.ndarray) -> int:
    """Orthonormal basis of ``null(E[:q, cols[:nc]])`` into ``N[:nc, :r]``; returns ``r``."""
    if nc == 0:
        return 0
    if q == 0:
        for a in range(nc):
            for b in range(nc):
                N[a, b] = 1.0 if a == b else 0.0
        return nc
    M = np.empty((q, nc))
    for i in range(q):
        for a in range(nc):
            M[i, a] = E[i, cols[a]]
    _, s, Vt = np.linalg.svd(M)
    scale = 1.0
    if s.shape[0] > 0 and s[0] > scale:
        scale = s[0]
    rank = 0
    for i in range(s.shape[0]):
        if s[i] > RANK_TOL * scale:
            rank += 1
    r = nc - rank
    for a in range(nc):
        for b in range(r):
            N[a, b] = Vt[rank + b, a]
    return r


@jit
def _min_norm_lstsq(M: np.ndarray, rhs: np.ndarray, scale: float, z: np.ndarray) -> None:
    """Minimum-norm least-squares solution of ``M z = rhs`` into ``z``, singular values
    below ``RANK_TOL * scale`` taken as zero."""
    p, q = M.shape
    for j in range(q):
        z[j] = 0.0
    if p == 0 or q == 0:
        return
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    for i in range(s.shape[0]):
        if s[i] > RANK_TOL * scale:
            c = 0.0
            for a in range(p):
                c += U[a, i] * rhs[a]
            c /= s[i]
            for j in range(q):
                z[j] += Vt[i, j] * c
    return


@jit
def _face_project(E: np.ndarray, q: int, A: np.ndarray, b: np.ndarray, x: np.ndarray,
                  state: np.ndarray, work: np.ndarray, d_in: np.ndarray, use_d: bool,
                  p: np.ndarray) -> None:
    """On the face of ``state`` (free: working thrusters with ``state == 0``), into ``p``
    (zero on held ones): the minimum-norm step to the face's least-squares minimiser, or,
    with ``use_d``, the projection of ``d_in`` on the face (``N N^T d``)."""
    m = x.shape[0]
    cols = np.empty(m, dtype=np.int64)
    nc = 0
    for i in range(m):
        p[i] = 0.0
        if work[i] != 0.0 and state[i] == 0.0:
            cols[nc] = i
            nc += 1
    N = np.empty((m, m))
    r = _null_basis(E, q, cols, nc, N)
    if r == 0:
        return
    z = np.empty(r)
    if use_d:
        for j in range(r):
            s = 0.0
            for a in range(nc):
                s += N[a, j] * d_in[cols[a]]
            z[j] = s
    else:
        rows = A.shape[0]
        AN = np.zeros((rows, r))
        res = np.empty(rows)
        amax = 1.0
        for i in range(rows):
            s = b[i]
            for k in range(m):
                s -= A[i, k] * x[k]
                amax = max(amax, abs(A[i, k]))
            res[i] = s
            for j in range(r):
                t = 0.0
                for a in range(nc):
                    t += A[i, cols[a]] * N[a, j]
                AN[i, j] = t
        _min_norm_lstsq(AN, res, amax, z)
    for a in range(nc):
        s = 0.0
        for j in range(r):
            s += N[a, j] * z[j]
        p[cols[a]] = s


@jit
def _nnls(M: np.ndarray, d: np.ndarray, v: np.ndarray) -> None:
    """``min ||M v - d||`` subject to ``v >= 0``, into ``v`` (Lawson & Hanson's NNLS,
    *Solving Least Squares Problems*, 1974, Algorithm 23.10)."""
    p, q = M.shape
    passive = np.zeros(q, dtype=np.bool_)
    for j in range(q):
        v[j] = 0.0
    dn = 0.0
    for a in range(p):
        dn += d[a] * d[a]
    tol = 1e-14 * (1.0 + math.sqrt(dn))
    w = np.empty(q)
    sol = np.empty(q)
    for _outer in range(3 * q + 3):
        # Dual vector w = M^T (d - M v).
        res = d.copy()
        for a in range(p):
            for j in range(q):
                res[a] -= M[a, j] * v[j]
        best, jmax = tol, -1
        for j in range(q):
            s = 0.0
            for a in range(p):
                s += M[a, j] * res[a]
            w[j] = s
            if not passive[j] and s > best:
                best, jmax = s, j
        if jmax < 0:
            return
        passive[jmax] = True
        for _inner in range(3 * q + 3):
            # Unconstrained least squares on the passive columns.
            idx = np.empty(q, dtype=np.int64)
            k = 0
            for j in range(q):
                if passive[j]:
                    idx[k] = j
                    k += 1
            Mp = np.empty((p, k))
            for a in range(p):
                for c in range(k):
                    Mp[a, c] = M[a, idx[c]]
            zc = np.empty(k)
            _min_norm_lstsq(Mp, d, 1.0, zc)
            for j in range(q):
                sol[j] = 0.0
            for c in range(k):
                sol[idx[c]] = zc[c]
            ok = True
            for c in range(k):
                if zc[c] <= 0.0:
                    ok = False
            if ok:
                for j in range(q):
                    v[j] = sol[j]
                break
            alpha = 1.0
            for c in range(k):
                j = idx[c]
                if sol[j] <= 0.0:
                    den = v[j] - sol[j]
                    a = v[j] / den if den > 0.0 else 0.0
                    if a < alpha:
                        alpha = a
            for j in range(q):
                v[j] = v[j] + alpha * (sol[j] - v[j])
                if passive[j] and v[j] <= 1e-15:
                    passive[j] = False
                    v[j] = 0.0
    return


@jit
def _descent(E: np.ndarray, q: int, g: np.ndarray, state: np.ndarray, work: np.ndarray,
             r: np.ndarray) -> float:
    """The steepest feasible descent direction into ``r``: the projection of ``-g`` on the
    cone ``{d : E d = 0, d = 0 for failed, d_k <= 0 at an upper and >= 0 at a lower
    bound}``, by NNLS on the held thrusts' multipliers in ``null(E)``; returns ``|r|``."""
    m = g.shape[0]
    cols = np.empty(m, dtype=np.int64)
    nc = 0
    for i in range(m):
        r[i] = 0.0
        if work[i] != 0.0:
            cols[nc] = i
            nc += 1
    N = np.empty((m, m))
    k = _null_basis(E, q, cols, nc, N)
    if k == 0:
        return 0.0
    held = np.empty(m, dtype=np.int64)
    nh = 0
    for a in range(nc):
        if state[cols[a]] != 0.0:
            held[nh] = a
            nh += 1
    # rho = N^T (g + S_W nu): M = N^T S_W, d = -N^T g.
    M = np.empty((k, nh))
    d = np.empty(k)
    for j in range(k):
        s = 0.0
        for a in range(nc):
            s += N[a, j] * g[cols[a]]
        d[j] = -s
        for c in range(nh):
            a = held[c]
            M[j, c] = state[cols[a]] * N[a, j]
    nu = np.empty(nh)
    if nh > 0:
        _nnls(M, d, nu)
    rho = np.empty(k)
    for j in range(k):
        s = -d[j]
        for c in range(nh):
            s += M[j, c] * nu[c]
        rho[j] = s
    norm = 0.0
    for a in range(nc):
        s = 0.0
        for j in range(k):
            s -= N[a, j] * rho[j]
        r[cols[a]] = s
        norm += s * s
    return math.sqrt(norm)


@jit
def solve_stage(A: np.ndarray, b: np.ndarray, E: np.ndarray, q: int, xl: np.ndarray,
                xu: np.ndarray, work: np.ndarray, state: np.ndarray, x: np.ndarray) -> int:
    """Minimise ``1/2 |A x - b|^2`` s.t. ``xl <= x <= xu``, ``E[:q] x`` kept (exactly).

    Parameters
    ----------
    A : (p, m) ndarray
        Stage rows (scaled).
    b : (p,) ndarray
        Stage target.
    E : (>= q, m) ndarray
        Rows whose values ``E x`` stay as at the start; the first ``q`` are used.
    q : int
        Number of equality rows.
    xl, xu : (m,) ndarray
        Bounds (scaled), ``xl <= xu``; 0 for failed thrusters.
    work : (m,) ndarray
        1.0 for a working thruster, 0.0 for a failed one (not a variable).
    state : (m,) ndarray
        Working set, in and out: ``-1.0`` held at ``xl``, ``1.0`` held at ``xu``, ``0.0``
        free; it must match ``x`` on entry.
    x : (m,) ndarray
        In: a feasible point (within the box, ``E x`` the values to keep); out: the
        solution.

    Returns
    -------
    int
        Face solves (>= 1), or :data:`PRIORITY_FAILED`.
    """
    m = x.shape[0]
    rows = A.shape[0]
    p = np.empty(m)
    r = np.zeros(m)
    g = np.empty(m)
    fresh = np.zeros(m, dtype=np.bool_)
    released = False
    for it in range(1, MAX_ITER + 1):
        _face_project(E, q, A, b, x, state, work, r, False, p)
        alpha = 1.0
        block = -1
        for i in range(m):
            if work[i] == 0.0 or state[i] != 0.0:
                continue
            xs = x[i] + p[i]
            if xs > xu[i] + PRIMAL_TOL and p[i] > 0.0:
                a = (xu[i] - x[i]) / p[i]
                if a < alpha:
                    alpha, block = a, i
            elif xs < xl[i] - PRIMAL_TOL and p[i] < 0.0:
                a = (xl[i] - x[i]) / p[i]
                if a < alpha:
                    alpha, block = a, i
        if block >= 0 and released and fresh[block] and alpha <= 1e-14:
            # The face's minimiser leaves through a thrust just released: step along the
            # descent direction r (projected on the face) with an exact line search.
            _face_project(E, q, A, b, x, state, work, r, True, p)
            gp = 0.0
            for i in range(m):
                gp += g[i] * p[i]
            curv = 0.0
            for j in range(rows):
                s = 0.0
                for i in range(m):
                    s += A[j, i] * p[i]
                curv += s * s
            if not (gp < 0.0 and curv > 0.0):
                return PRIORITY_FAILED
            alpha = -gp / curv
            block = -1
            for i in range(m):
                if work[i] == 0.0 or state[i] != 0.0:
                    continue
                if p[i] > 0.0 and x[i] + alpha * p[i] > xu[i]:
                    alpha, block = (xu[i] - x[i]) / p[i], i
                elif p[i] < 0.0 and x[i] + alpha * p[i] < xl[i]:
                    alpha, block = (xl[i] - x[i]) / p[i], i
            alpha = max(alpha, 0.0)
            for i in range(m):
                x[i] = x[i] + alpha * p[i]
            if block >= 0:
                if p[block] > 0.0:
                    state[block], x[block] = 1.0, xu[block]
                else:
                    state[block], x[block] = -1.0, xl[block]
            released = False
            continue
        released = False
        if block >= 0:
            alpha = max(alpha, 0.0)
            for i in range(m):
                x[i] = x[i] + alpha * p[i]
            if p[block] > 0.0:
                state[block], x[block] = 1.0, xu[block]
            else:
                state[block], x[block] = -1.0, xl[block]
            continue
        for i in range(m):
            x[i] = x[i] + p[i]
        # Optimal on the whole feasible set? The steepest feasible descent direction.
        gn = 0.0
        for i in range(m):
            s = 0.0
            for j in range(rows):
                t = -b[j]
                for k in range(m):
                    t += A[j, k] * x[k]
                s += A[j, i] * t
            g[i] = s if work[i] != 0.0 else 0.0
            gn += g[i] * g[i]
        tol = OPT_TOL * (1.0 + math.sqrt(gn))
        if _descent(E, q, g, state, work, r) <= tol:
            return it
        any_release = False
        for i in range(m):
            fresh[i] = False
            if work[i] != 0.0 and state[i] * r[i] < -tol:
                state[i] = 0.0
                fresh[i] = True
                any_release = True
        if not any_release:
            return it  # r lies in the face: the face solve's round-off, not a descent
        released = True
    return PRIORITY_FAILED


@jit
def prioritized_thrusts(tau: np.ndarray, data: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                        thrust: np.ndarray) -> int:
    """Thrusts of the prioritised allocation of one demand.

    The pseudo-inverse if it meets the demand within the bounds, else every active level
    in turn, then the least ``T^T W T`` step (:func:`solve_stage`); ``T = clip(S x, lb,
    ub)`` -- what :meth:`auvctl.allocation.PrioritizedAllocator.allocate` computes with
    DAQP.

    Parameters
    ----------
    tau : (n,) ndarray
        Demand [N, N m].
    data : (1, L) ndarray
        :func:`priority_data` of the health state; its first level's working set is
        updated (the next call's warm start).
    lb, ub : (m,) ndarray
        Thrust bounds [N].
    thrust : (m,) ndarray
        Filled with the thrusts [N].

    Returns
    -------
    int
        Face solves over all stages (0: the pseudo-inverse), or :data:`PRIORITY_FAILED`
        (``thrust`` is then left undefined).
    """
    v = data[0]
    m = int(v[0])
    n = int(v[1])
    n_lev = int(v[2])
    o_P, o_B, o_A, o_dw, o_lev, o_S, o_xl, o_xu, o_work, o_wf, o_state, o_end = _offsets(m, n)
    peak = 0.0
    for j in range(n):
        if not math.isfinite(tau[j]):
            return PRIORITY_FAILED
        peak = max(peak, abs(tau[j]))
    P = v[o_P:o_P + m * n].reshape((m, n))
    Bm = v[o_B:o_B + n * m].reshape((n, m))
    A = v[o_A:o_A + n * m].reshape((n, m))
    dw = v[o_dw:o_dw + n]
    level = v[o_lev:o_lev + n]
    S = v[o_S:o_S + m]
    xl = v[o_xl:o_xl + m]
    xu = v[o_xu:o_xu + m]
    work = v[o_work:o_work + m]
    wf = v[o_wf:o_wf + m]
    warm = v[o_state:o_state + m]
    # The weighted pseudo-inverse, when it meets the demand within the bounds.
    inside = True
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += P[i, j] * tau[j]
        thrust[i] = s
        if s > ub[i] or s < lb[i]:
            inside = False
    if inside:
        worst = 0.0
        for j in range(n):
            s = -tau[j]
            for i in range(m):
                s += Bm[j, i] * thrust[i]
            worst = max(worst, abs(s))
        if worst <= SHORTCUT_TOL * (1.0 + peak):
            return 0
    T_ref = v[o_end]
    x = np.empty(m)
    state = np.empty(m)
    for i in range(m):
        state[i] = warm[i] if work[i] != 0.0 else 0.0
        if state[i] < 0.0:
            x[i] = xl[i]
        elif state[i] > 0.0:
            x[i] = xu[i]
        else:
            x[i] = min(max(0.0, xl[i]), xu[i])
    E = np.empty((n, m))
    q = 0
    total = 0
    cols = np.empty(m, dtype=np.int64)
    nc = 0
    for i in range(m):
        if work[i] != 0.0:
            cols[nc] = i
            nc += 1
    Nb = np.empty((m, m))
    free_dims = nc
    for lev in range(n_lev):
        cnt = 0
        for j in range(n):
            if level[j] == lev:
                cnt += 1
        Ai = np.empty((cnt, m))
        bi = np.empty(cnt)
        c = 0
        for j in range(n):
            if level[j] == lev:
                for i in range(m):
                    Ai[c, i] = A[j, i]
                bi[c] = dw[j] * tau[j] / T_ref
                c += 1
        code = solve_stage(Ai, bi, E, q, xl, xu, work, state, x)
        if code == PRIORITY_FAILED:
            return code
        total += code
        if lev == 0:
            for i in range(m):
                warm[i] = state[i]
        for c in range(cnt):
            for i in range(m):
                E[q, i] = Ai[c, i]
            q += 1
        free_dims = _null_basis(E, q, cols, nc, Nb)
        if free_dims == 0:
            break
    if free_dims > 0:
        # Least T^T W T among the thrusts that keep every level's force.
        Af = np.zeros((m, m))
        bf = np.zeros(m)
        for i in range(m):
            Af[i, i] = wf[i]
        code = solve_stage(Af, bf, E, q, xl, xu, work, state, x)
        if code == PRIORITY_FAILED:
            return code
        total += code
    for i in range(m):
        if not math.isfinite(x[i]):  # overflow of a huge demand: give up, not a NaN
            return PRIORITY_FAILED
    for i in range(m):
        if work[i] == 0.0:
            thrust[i] = 0.0
        else:
            thrust[i] = min(max(min(max(x[i], xl[i]), xu[i]) * S[i], lb[i]), ub[i])
    return total


@jit
def prioritized_thrusts_batch(taus: np.ndarray, data: np.ndarray, lb: np.ndarray,
                              ub: np.ndarray, thrust: np.ndarray, codes: np.ndarray) -> None:
    """:func:`prioritized_thrusts` for each row of ``taus`` (``(N, n)``), in order, each warm
    started from the one before; thrusts into ``thrust`` ``(N, m)``, the return codes into
    ``codes`` ``(N,)``."""
    for k in range(taus.shape[0]):
        codes[k] = prioritized_thrusts(taus[k], data, lb, ub, thrust[k])


def priority_data(*, P: NDArray, B: NDArray, A: NDArray, dof_weights: NDArray,
                  levels: Sequence[Sequence[int]], S: NDArray, xl: NDArray, xu: NDArray,
                  working: NDArray, final_weights: NDArray, T_ref: float) -> NDArray:
    """One health state's prioritised allocation for :func:`prioritized_thrusts`.

    Parameters
    ----------
    P : (m, n) ndarray
        Weighted pseudo-inverse (Eq. 18; zero rows for failed thrusters) [N per N, N m].
    B : (n, m) ndarray
        Configuration matrix [m, -].
    A : (n, m) ndarray
        Scaled weighted rows ``w_tau,j B_jk S_k / T_ref`` (zero columns for failed
        thrusters) [-].
    dof_weights : (n,) ndarray
        ``w_tau`` [-].
    levels : sequence of sequences of int
        The active priority levels' DOFs (0-based), highest first; a DOF in none is in no
        stage.
    S : (m,) ndarray
        Scale ``T = S x`` [N] (any positive value for a failed thruster).
    xl, xu : (m,) ndarray
        Bounds of the scaled thrusts (0 for a failed thruster) [-].
    working : (m,) bool ndarray
        Working thrusters.
    final_weights : (m,) ndarray
        Rows of the last stage, ``sqrt(w_k) S_k / T_ref`` [-].
    T_ref : float
        Objective scale [N].

    Returns
    -------
    (1, L) ndarray
        ``[m, n, p, P, B, A, dof_weights, level of each DOF (-1: none), S, xl, xu,
        working, final_weights, working set (zeros), T_ref]``.
    """
    P, B, A = (np.asarray(a, dtype=float) for a in (P, B, A))
    m, n = P.shape
    level = np.full(n, -1.0)
    for i, lv in enumerate(levels):
        level[list(lv)] = float(i)
    parts = [np.array([m, n, len(levels)], dtype=float), P.ravel(), B.ravel(), A.ravel(),
             np.asarray(dof_weights, dtype=float), level, np.asarray(S, dtype=float),
             np.asarray(xl, dtype=float), np.asarray(xu, dtype=float),
             np.asarray(working, dtype=bool).astype(float),
             np.asarray(final_weights, dtype=float), np.zeros(m), np.array([float(T_ref)])]
    return np.ascontiguousarray(np.concatenate(parts)[None, :])
