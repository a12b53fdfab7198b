"""Minimal least squares (MLS): the sequential least-squares problem in one active-set phase.

The same problem as :mod:`auvctl.allocation.sequential` (error first, then effort), solved
by a single primal active-set method whose every iteration is a *minimal* least-squares
solve: with the working set ``A`` (thrusters held at a bound) and the free set ``F``, the
candidate is

.. math::

    x_F = x_{d,F} + W_F^{-1/2} (A_F W_F^{-1/2})^+ (b - A_A x_A - A_F x_{d,F}),

the smallest-effort point among the free least-squares minimisers. If the step to it leaves
the box, the method moves to the first bound it meets and adds that thruster to ``A``;
otherwise it checks the multipliers in priority order: first the error gradient
``g = A^T (A x - b)`` (a thruster at its upper bound with ``g_i > 0``, or at its lower bound
with ``g_i < 0``, could lower the error and is released), then, for thrusters whose ``g_i``
is zero, the effort's reduced gradient ``rho = W (x - x_d) - A^T nu`` with ``nu`` from the
free rows. No release left: optimal. Starts from the clipped desired thrust; at most
``max_iter`` iterations (default ``10 m``; ``solver_status`` gives the count).

It agrees with SLS to 1e-6 N (tested against the exact sequential solution with its KKT
certificate as the reference for both: MLS to 1e-9 N). Like QCAT's ``mls_alloc`` it needs
no QP solver at all; a call costs a few small pseudo-inverses.

References
----------
Härkegård, O., "Efficient active set algorithms for solving constrained least squares
problems in aircraft control allocation", Proc. 41st IEEE CDC, 2002; Härkegård 2003 thesis,
section 5.3; Björck, Å., *Numerical Methods for Least Squares Problems*, SIAM 1996, ch. 5
(active-set methods for bounded least squares).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import Vehicle
from .problem import AllocationProblem
from .sequential import SequentialLSAllocator
from .setup import AllocationSetup

__all__ = ["MinimalLSAllocator", "minimal_ls"]


def minimal_ls(
    A: NDArray[np.float64], b: NDArray[np.float64], lb: NDArray[np.float64],
    ub: NDArray[np.float64], w: NDArray[np.float64], xd: NDArray[np.float64],
    max_iter: int = 100, tol: float = 1e-10,
) -> tuple[NDArray[np.float64], int, bool]:
    """The MLS active-set method (see the module docstring), in scaled units.

    Parameters
    ----------
    A : (r, n) ndarray
        Residual matrix.
    b : (r,) ndarray
        Target.
    lb, ub : (n,) ndarray
        Bounds, ``lb <= ub``.
    w : (n,) ndarray
        Positive effort weights.
    xd : (n,) ndarray
        Desired point.
    max_iter : int, default 100
        Iteration limit.
    tol : float, default 1e-10
        Multiplier and step tolerance, relative to ``1 + max|b|``.

    Returns
    -------
    x : (n,) ndarray
        The solution (the last iterate if the limit was reached).
    iterations : int
    converged : bool
    """
    x = np.clip(xd, lb, ub)
    upper = x >= ub
    lower = (x <= lb) & ~upper
    w_isqrt = 1.0 / np.sqrt(w)
    scale = tol * (1.0 + float(np.max(np.abs(b))))
    for it in range(1, max_iter + 1):
        free = ~(upper | lower)
        if free.any():
            r = b - A[:, ~free] @ x[~free] - A[:, free] @ xd[free]
            AF = A[:, free] * w_isqrt[free][None, :]
            target = xd[free] + w_isqrt[free] * (np.linalg.pinv(AF, rcond=1e-10) @ r)
            p = target - x[free]
        else:
            p = np.zeros(0)
        if p.size and np.max(np.abs(p)) > scale:
            xf = x[free]
            with np.errstate(divide="ignore", invalid="ignore"):
                room = np.where(p > 0, (ub[free] - xf) / p,
                                np.where(p < 0, (lb[free] - xf) / p, np.inf))
            alpha = float(np.min(room))
            if alpha >= 1.0:
                x[free] = target
                continue
            k = int(np.argmin(room))
            x[free] = xf + alpha * p
            idx = np.flatnonzero(free)[k]
            if p[k] > 0:
                x[idx] = ub[idx]
                upper[idx] = True
            else:
                x[idx] = lb[idx]
                lower[idx] = True
            continue
        if free.any():
            x[free] = target
        # Optimality, error first.
        act = upper | lower
        if not act.any():
            return x, it, True
        sgn = np.where(upper, 1.0, -1.0)
        g = A.T @ (A @ x - b)
        v1 = np.where(act, sgn * g, -np.inf)
        if np.max(v1) > scale:
            i = int(np.argmax(v1))
            upper[i] = lower[i] = False
            continue
        weak = act & (np.abs(g) <= scale)
        if weak.any():
            free = ~act
            if free.any():
                nu = np.linalg.lstsq(A[:, free].T, w[free] * (x[free] - xd[free]),
                                     rcond=1e-10)[0]
            else:
                nu = np.zeros(A.shape[0])
            rho = w * (x - xd) - A.T @ nu
            v2 = np.where(weak, sgn * rho, -np.inf)
            if np.max(v2) > scale:
                i = int(np.argmax(v2))
                upper[i] = lower[i] = False
                continue
        return x, it, True
    return x, max_iter, False


class MinimalLSAllocator(SequentialLSAllocator):
    """Minimal least squares (one active-set phase); see the module docstring.

    Parameters
    ----------
    problem : Vehicle or AllocationProblem
    weights : (m,) array_like, optional
        Thrust weights of the effort objective; ones if omitted.
    dof_weights : (n,) array_like, optional
        Residual weights; ones if omitted.
    max_iter : int, optional
        Iteration limit; ``10 m`` if omitted.
    """

    method = "mls"

    def __init__(self, problem: Vehicle | AllocationProblem, *, weights: ArrayLike | None = None,
                 dof_weights: ArrayLike | None = None, max_iter: int | None = None) -> None:
        from ..exceptions import InputError

        super().__init__(problem, weights=weights, dof_weights=dof_weights)
        if max_iter is None:
            max_iter = 10 * self.m
        if int(max_iter) != max_iter or max_iter < 1:
            raise InputError(f"max_iter: expected a positive integer, got {max_iter!r}")
        self.max_iter = int(max_iter)

    def _solve(self, tau: NDArray[np.float64], s: AllocationSetup
               ) -> tuple[NDArray[np.float64], str | None, str, str]:
        J = s.idx
        d = s.data
        S, T_ref = d["S"], d["T_ref"]
        # Scaled bounds lb / S and ub / S: exactly -1 and 1 when the bounds are symmetric.
        pref = self.problem.preferred_within(s.lb, s.ub, s.working)
        xd = np.zeros(J.size) if pref is None else pref[J] / S  # u_p: the effort's target
        x, it, ok = minimal_ls(d["A"], self.dof_weights * tau / T_ref, s.lb[J] / S,
                               s.ub[J] / S, d["w"], xd, self.max_iter)
        T = np.zeros(self.m)
        T[J] = x * S
        raw = f"{it} iteration{'s' if it != 1 else ''}"
        if not ok:
            return T, "inaccurate", (f"MLS reached its iteration limit ({self.max_iter}); "
                                     "the last iterate is used"), raw + " (limit)"
        return T, None, "", raw
