"""The LP solver of the LP-based allocators (auvctl.allocation.lp) against scipy's linprog."""

from __future__ import annotations

import subprocess
import sys
import threading

import numpy as np
import pytest
from scipy.optimize import linprog

from auvctl.allocation.lp import solve_lp


def _random_lp(rng: np.random.Generator, k: int, n: int):
    """A feasible LP of direct allocation's shape: max a with B T = a d, |T| <= 1."""
    B = rng.normal(size=(k, n))
    d = rng.normal(size=k)
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A = np.hstack([B, -d[:, None]])
    lo = np.append(-np.ones(n), 0.0)
    hi = np.append(np.ones(n), np.inf)
    return c, A, lo, hi


@pytest.mark.parametrize("seed", range(20))
def test_same_optimum_as_scipy_linprog(seed):
    # scipy's linprog (HiGHS behind its input checks) is the independent code path; both
    # stop at HiGHS's default feasibility and optimality tolerances of 1e-7, so the optima
    # agree to about that, far below the 1e-6 N met-share tolerance of the allocators.
    rng = np.random.default_rng(seed)
    k, n = 6, int(rng.integers(6, 12))
    c, A, lo, hi = _random_lp(rng, k, n)
    ref = linprog(c, A_eq=A, b_eq=np.zeros(k), bounds=list(zip(lo, [*hi[:-1], None], strict=True)),
                  method="highs")
    assert ref.status == 0
    sol = solve_lp(c, A, np.zeros(k), np.zeros(k), lo, hi)
    assert sol.ok and sol.status == "Optimal"
    assert sol.fun == pytest.approx(ref.fun, rel=1e-7, abs=1e-9)
    # the point itself is feasible to HiGHS's primal tolerance (not necessarily scipy's
    # point: an LP's optimum need not be unique)
    assert np.max(np.abs(A @ sol.x)) <= 1e-7
    assert np.all(sol.x >= lo - 1e-9) and np.all(sol.x <= hi + 1e-9)


def test_inequality_rows_and_the_objective():
    # min -x1 - x2 - x3 s.t. x1 + x2 + x3 <= 2, 0 <= x <= 1: optimum -2 (by hand)
    sol = solve_lp(-np.ones(3), np.ones((1, 3)), np.array([-np.inf]), np.array([2.0]),
                   np.zeros(3), np.ones(3))
    assert sol.ok and sol.fun == pytest.approx(-2.0, abs=1e-12)
    assert sol.x.sum() == pytest.approx(2.0, abs=1e-12)


def test_infeasible_and_unbounded_say_so():
    infeasible = solve_lp(np.ones(3), np.ones((1, 3)), np.array([5.0]), np.array([5.0]),
                          np.zeros(3), np.ones(3))  # x1 + x2 + x3 = 5 with x <= 1
    assert not infeasible.ok and infeasible.x is None and np.isnan(infeasible.fun)
    assert infeasible.status == "Infeasible"
    unbounded = solve_lp(-np.ones(2), np.zeros((0, 2)), np.zeros(0), np.zeros(0),
                         np.zeros(2), np.full(2, np.inf))
    assert not unbounded.ok and "nbounded" in unbounded.status


def test_the_answer_does_not_depend_on_what_was_solved_before():
    rng = np.random.default_rng(5)
    lp = _random_lp(rng, 6, 8)
    k = lp[1].shape[0]
    first = solve_lp(lp[0], lp[1], np.zeros(k), np.zeros(k), lp[2], lp[3])
    for _ in range(5):  # other problems in between, one of them infeasible
        other = _random_lp(rng, 6, 10)
        solve_lp(other[0], other[1], np.zeros(6), np.zeros(6), other[2], other[3])
        solve_lp(np.ones(3), np.ones((1, 3)), np.array([5.0]), np.array([5.0]),
                 np.zeros(3), np.ones(3))
    again = solve_lp(lp[0], lp[1], np.zeros(k), np.zeros(k), lp[2], lp[3])
    np.testing.assert_array_equal(again.x, first.x)  # bit for bit: no warm start


def test_one_solver_per_thread():
    rng = np.random.default_rng(1)
    c, A, lo, hi = _random_lp(rng, 6, 8)
    out = []
    worker = threading.Thread(target=lambda: out.append(
        solve_lp(c, A, np.zeros(6), np.zeros(6), lo, hi)))
    worker.start()
    worker.join()
    here = solve_lp(c, A, np.zeros(6), np.zeros(6), lo, hi)
    assert out[0].ok and out[0].fun == here.fun


def test_silent_on_stdout():
    # HiGHS prints its banner once per process, at the first solver instance that is not
    # silenced before its first call (highspy.Highs() does that in its constructor), so a
    # fresh process is needed to see it; a command's JSON output depends on this.
    code = ("import numpy as np; from auvctl.allocation.lp import solve_lp; "
            "s = solve_lp(-np.ones(2), np.ones((1, 2)), np.array([-np.inf]), "
            "np.array([1.0]), np.zeros(2), np.ones(2)); assert s.ok")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert run.stdout == "" and run.stderr == ""
