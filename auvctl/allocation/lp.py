"""Small dense linear programs, solved by HiGHS through its own Python interface.

The LP-based allocators (direct allocation, the two ℓ1 methods) solve one or two linear
programs of at most a few dozen variables per call, in a control loop. HiGHS (Huangfu &
Hall, "Parallelizing the dual revised simplex method", Math. Prog. Comp. 10, 2018) solves
one of them in about 0.1 ms. :func:`scipy.optimize.linprog` runs the same solver, but checks
and converts its inputs for about 1.3 ms per call, which made these allocators ten times
slower than their solves; :func:`solve_lp` passes the arrays to HiGHS directly
(``highspy``) and reads back only the solution.

The problem is HiGHS's own form::

    min  c^T x   s.t.   row_lower <= A x <= row_upper,   col_lower <= x <= col_upper

with ``±inf`` for a missing bound (``row_lower = row_upper`` is an equality).

Each thread keeps one solver instance and passes it a new model per call, so nothing of one
call carries over to the next: the same LP gives the same answer whatever was solved
before. The instance is silent (``output_flag`` off before any other call: the wrapper
class ``highspy.Highs`` enables its callbacks in its constructor, which prints HiGHS's
banner on standard output first, so the core class it wraps is used), runs without
presolve (nothing to reduce on problems this small) and with one thread (no worker threads,
so a process that forks after an LP is safe).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["LPSolution", "solve_lp", "HIGHS_OPTIONS"]

#: Options of every solver instance (see the module docstring).
HIGHS_OPTIONS: dict[str, object] = {"output_flag": False, "presolve": "off", "threads": 1}

_local = threading.local()


@dataclass(frozen=True)
class LPSolution:
    """Outcome of :func:`solve_lp`.

    Attributes
    ----------
    x : (n,) ndarray or None
        The optimal point; None unless ``ok``.
    fun : float
        The optimal objective ``c^T x`` (NaN unless ``ok``).
    ok : bool
        True if HiGHS reports the model optimal.
    status : str
        HiGHS's model status (``"Optimal"``, ``"Infeasible"``, ...).
    """

    x: NDArray[np.float64] | None
    fun: float
    ok: bool
    status: str


def _solver():
    """This thread's silent HiGHS instance (made on first use)."""
    h = getattr(_local, "highs", None)
    if h is None:
        import highspy

        h = highspy._Highs()
        for name, value in HIGHS_OPTIONS.items():
            h.setOptionValue(name, value)
        _local.highs = h
    return h


def solve_lp(
    c: NDArray[np.float64], A: NDArray[np.float64],
    row_lower: NDArray[np.float64], row_upper: NDArray[np.float64],
    col_lower: NDArray[np.float64], col_upper: NDArray[np.float64],
) -> LPSolution:
    """Solve ``min c^T x`` s.t. ``row_lower <= A x <= row_upper``, ``col_lower <= x <= col_upper``.

    Parameters
    ----------
    c : (n,) ndarray
        Costs.
    A : (k, n) ndarray
        Constraint matrix (dense; its zeros are not passed).
    row_lower, row_upper : (k,) ndarray
        Row bounds, ``-inf`` / ``inf`` where there is none.
    col_lower, col_upper : (n,) ndarray
        Variable bounds, ``-inf`` / ``inf`` where there is none.

    Returns
    -------
    LPSolution
    """
    import highspy

    k, n = A.shape
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, k
    lp.col_cost_ = np.asarray(c, dtype=float)
    lp.col_lower_ = np.asarray(col_lower, dtype=float)
    lp.col_upper_ = np.asarray(col_upper, dtype=float)
    lp.row_lower_ = np.asarray(row_lower, dtype=float)
    lp.row_upper_ = np.asarray(row_upper, dtype=float)
    nonzero = A.T != 0.0  # column-wise storage: column j's rows, then column j + 1's
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = np.concatenate([[0], np.cumsum(nonzero.sum(axis=1))]).astype(np.int32)
    lp.a_matrix_.index_ = np.nonzero(nonzero)[1].astype(np.int32)
    lp.a_matrix_.value_ = A.T[nonzero]
    h = _solver()
    h.passModel(lp)
    run = h.run()
    status = h.getModelStatus()
    if run == highspy.HighsStatus.kError or status != highspy.HighsModelStatus.kOptimal:
        return LPSolution(None, float("nan"), False, h.modelStatusToString(status))
    x = np.array(h.getSolution().col_value)
    return LPSolution(x, float(c @ x), True, h.modelStatusToString(status))
