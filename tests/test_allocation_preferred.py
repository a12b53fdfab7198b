"""A preferred actuator value (``AllocationProblem.preferred``, Paparazzi's ``u_pref``) in
the secondary objective of the methods that have one: sls, mls (effort), qp and fast-qp
(regulariser)."""

from __future__ import annotations

import numpy as np
import pytest

from auvctl.allocation import AllocationProblem, load_problem, make_allocator
from auvctl.exceptions import InputError, ParameterError

#: Paparazzi's test_overdetermined (sw/airborne/test/test_alloc.c, commit
#: 9dd8452e9e29bc476e5b81d24e22fa3d1623af97) calls wls_alloc with u_p = du_min, the lower
#: bounds of the increments; its file prints the Matlab lsqlin solution of the primary
#: objective, which leaves no freedom here (five commands at a bound, one free).
PPRZ_WV = np.array([100.0, 100.0, 1.0, 10.0])
PPRZ_V = np.array([240.0, -240.5658, 600.0, 1.8532])
PPRZ_LSQLIN = np.array([-4614.0, 426.064612091305, 5390.0, -4614.0, -4210.0, 5390.0])

METHODS = [
    # Exact lexicographic methods: round-off on commands of thousands.
    ("mls", {}, 1e-9),
    ("sls", {}, 1e-4),  # BVLS's tolerance and DAQP's equality band, as without u_p
    # The weighted QP with Paparazzi's cost, eps = 1e-10: the regulariser's pull toward
    # u_p (4000 away) moves the optimum by ~1e-8 (as ||u|| does without it).
    ("qp", {"epsilon": 1e-10, "regularization": "full"}, 1e-6),
    ("fast-qp", {"epsilon": 1e-10, "regularization": "full"}, 1e-6),
]


@pytest.mark.parametrize(("method", "options", "tol"), METHODS)
def test_paparazzi_overdetermined_with_its_preferred_value(method, options, tol):
    base = load_problem("paparazzi-4x6")
    problem = AllocationProblem(base.B, base.lower, base.upper, names=base.names,
                                dof_names=base.dof_names, name=base.name, unit=base.unit,
                                preferred=base.lower)
    r = make_allocator(method, problem, dof_weights=PPRZ_WV, **options).allocate(PPRZ_V)
    np.testing.assert_allclose(r.thrust, PPRZ_LSQLIN, rtol=0, atol=tol)


@pytest.mark.parametrize(("method", "options", "tol"), [
    ("mls", {}, 1e-12), ("sls", {}, 1e-6),
    # eps = 1e-8 regulariser against a primary of weight 1: the optimum is the hand value
    # to O(eps) = 1e-8.
    ("qp", {"epsilon": 1e-8, "regularization": "full"}, 1e-6),
    ("fast-qp", {"epsilon": 1e-8, "regularization": "full"}, 1e-6),
])
def test_preferred_value_sets_the_null_space_by_hand(method, options, tol):
    """One row, three actuators, weights w: min sum w_i (u_i - p_i)^2 with sum u = v gives
    u_i = p_i + (v - sum p) / (w_i sum 1/w) (Lagrange), inside the bounds here."""
    w = np.array([1.0, 2.0, 4.0])
    p = np.array([2.0, -1.0, 0.5])
    v = 0.8
    hand = p + (v - p.sum()) / (w * np.sum(1.0 / w))
    problem = AllocationProblem([[1.0, 1.0, 1.0]], [-3.0, -3.0, -3.0], [3.0, 3.0, 3.0],
                                weights=w, preferred=p)
    r = make_allocator(method, problem, **options).allocate([v])
    np.testing.assert_allclose(r.thrust, hand, atol=tol)
    # Without it the same methods give the minimum-effort point, which differs.
    plain = AllocationProblem([[1.0, 1.0, 1.0]], [-3.0] * 3, [3.0] * 3, weights=w)
    r0 = make_allocator(method, plain, **options).allocate([v])
    np.testing.assert_allclose(r0.thrust, v / (w * np.sum(1.0 / w)), atol=tol)


def test_preferred_is_zero_for_a_failed_actuator():
    from auvctl.health import ThrusterHealth

    problem = AllocationProblem([[1.0, 1.0, 1.0]], [-3.0] * 3, [3.0] * 3,
                                preferred=[2.0, -1.0, 0.5])
    health = ThrusterHealth(np.ones(3), np.ones(3)).with_failed([0])
    r = make_allocator("mls", problem).allocate([0.8], health)
    # u_1 failed (0, its preferred value ignored); the two working ones, unit weights:
    # p + (v - sum p) / 2 with p = (-1, 0.5), v = 0.8, by hand.
    np.testing.assert_allclose(r.thrust, [0.0, -1.0 + 1.3 / 2, 0.5 + 1.3 / 2], atol=1e-12)


@pytest.mark.parametrize(("preferred", "match"), [
    ([0.0, 4.0, 0.0], "within the bounds of actuator 2"),
    ([0.0, 0.0], "expected 3 finite values"),
    ([0.0, np.nan, 0.0], "expected 3 finite values"),
])
def test_bad_preferred_values(preferred, match):
    with pytest.raises(InputError, match=match):
        AllocationProblem([[1.0, 1.0, 1.0]], [-3.0] * 3, [3.0] * 3, preferred=preferred)


def test_problem_file_takes_preferred(tmp_path):
    from auvctl.allocation.problem import parse_problem

    doc = {"name": "p", "B": [[1.0, 1.0]], "lower": [-1.0, -1.0], "upper": [1.0, 1.0],
           "preferred": [0.5, 2.0]}
    with pytest.raises(ParameterError, match="preferred"):
        parse_problem(doc, "p.toml")
    doc["preferred"] = [0.5, -0.5]
    assert parse_problem(doc, "p.toml").preferred.tolist() == [0.5, -0.5]
