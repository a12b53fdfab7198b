"""The allocation methods of the literature, each against an independent reference.

References used here, none of them the code under test:

- hand examples worked out on paper (numbers in the comments);
- the textbook recursion of the redistributed pseudo-inverse, written out again below with
  ``numpy.linalg.pinv`` (Bodson 2002, section II.B);
- the attainable set's facets (:mod:`auvctl.allocation_analysis.attainable`) for direct allocation's
  scaling;
- cvxpy with Clarabel at 1e-12 tolerances for the LP and fixed-point optima;
- the exact sequential least-squares solution with its KKT certificate
  (``tests/lexicographic.py``) for SLS/MLS.
"""

import warnings

import cvxpy as cp
import numpy as np
import pytest
from lexicographic import KKT_TOL, lexicographic_kkt

from auvctl import load_vehicle
from auvctl.allocation import ALLOCATOR_NAMES, ALLOCATORS, make_allocator
from auvctl.allocation.direct import max_scaling
from auvctl.allocation.px4 import desaturation_gain
from auvctl.allocation.redistributed import redistributed_pinv
from auvctl.allocation_analysis.attainable import attainable_set, range_basis
from auvctl.exceptions import InputError
from auvctl.health import ThrusterHealth

PAPER = load_vehicle("paper-auv")
ROV = load_vehicle("bluerov2-heavy")
TIGHT = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12}
# Demand amplitudes [N, N m]: beyond the paper vehicle's bounds (79 N per thruster) in
# every producible DOF, so about half the draws saturate.
AMP = np.array([250.0, 250.0, 200.0, 30.0, 80.0, 100.0])


def cases(vehicle, n, seed):
    """``n`` (tau, health) pairs: healthy, one failed, two failed thrusters in turn."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        failed = list(rng.choice(vehicle.thruster_names, size=k % 3, replace=False))
        out.append((rng.uniform(-1, 1, 6) * AMP, ThrusterHealth.from_failed(vehicle, failed)))
    return out


def solve(problem):
    with warnings.catch_warnings():  # "may be inaccurate": the tolerances below decide
        warnings.simplefilter("ignore")
        problem.solve(solver="CLARABEL", **TIGHT)
    assert problem.status in ("optimal", "optimal_inaccurate")
    return problem.value


# -- redistributed pseudo-inverse --------------------------------------------------------
def test_redistributed_hand_example():
    # One DOF, three unit effectors, bounds 0.5, 1, 1; demand 2.5. The pseudo-inverse gives
    # 2.5/3 = 0.833 each; T1 exceeds 0.5 and is fixed there; the remaining 2.0 is split over
    # T2, T3: 1.0 each, exactly at their bounds. Two rounds.
    B = np.array([[1.0, 1.0, 1.0]])
    T, rounds = redistributed_pinv(B, np.array([2.5]), -np.array([0.5, 1, 1]),
                                   np.array([0.5, 1, 1]))
    np.testing.assert_allclose(T, [0.5, 1.0, 1.0], atol=1e-15)
    assert rounds == 2


def textbook_cgi(B, tau, lb, ub):
    """Cascaded generalised inverse as written in Bodson (2002), section II.B."""
    k = B.shape[1]
    u = np.zeros(k)
    free = list(range(k))
    while free:
        fixed = [i for i in range(k) if i not in free]
        u[free] = np.linalg.pinv(B[:, free]) @ (tau - B[:, fixed] @ u[fixed])
        viol = [i for i in free if u[i] > ub[i] or u[i] < lb[i]]
        if not viol:
            break
        for i in viol:
            u[i] = min(max(u[i], lb[i]), ub[i])
        free = [i for i in free if i not in viol]
    return u


@pytest.mark.parametrize("vehicle", [PAPER, ROV], ids=["paper", "bluerov2"])
def test_redistributed_equals_textbook_recursion(vehicle):
    alloc = make_allocator("rpi", vehicle)
    for tau, h in cases(vehicle, 30, seed=1):
        s = alloc.setup(h)
        J = s.idx
        ref = np.zeros(vehicle.n_thrusters)
        ref[J] = textbook_cgi(s.B[:, J], tau, s.lb[J], s.ub[J])
        # Same arithmetic in another order: round-off only (1e-9 N on ~80 N thrusts).
        np.testing.assert_allclose(alloc.allocate(tau, h).thrust, ref, atol=1e-9)


# -- direct allocation --------------------------------------------------------------------
def test_direct_hand_example():
    # Surge only on the paper vehicle: X = T1 + T2 with |T_i| <= 79.2323 N (24 V), so the
    # largest surge force is 158.4646 N; a 300 N demand is scaled by a = 158.4646 / 300.
    r = make_allocator("direct", PAPER).allocate([300.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(r.tau_achieved, [2 * 79.2323, 0, 0, 0, 0, 0], atol=1e-3)
    assert r.solver_status.startswith("optimal, a = 0.5282")


@pytest.mark.parametrize("vehicle", [PAPER, ROV], ids=["paper", "bluerov2"])
def test_direct_scaling_equals_facets(vehicle):
    alloc = make_allocator("direct", vehicle)
    for tau, h in cases(vehicle, 24, seed=2):
        s = alloc.setup(h)
        J = s.idx
        U = range_basis(s.B[:, J])
        tau_r = U @ (U.T @ tau)
        a_lp, _, status = max_scaling(U.T @ s.B[:, J], U.T @ tau_r, s.lb[J], s.ub[J])
        A = attainable_set(s.B, s.lb, s.ub)
        a_facets = A.max_along(tau_r) / np.linalg.norm(tau_r)
        # Two exact computations (LP vertex, facet offsets): agree to 1e-6 (the issue's
        # bound; HiGHS's feasibility tolerance is 1e-7 relative).
        assert status == "optimal"
        assert abs(a_lp - a_facets) <= 1e-6 * max(1.0, a_facets)
        r = alloc.allocate(tau, h)
        # Direction kept: the achieved force is min(a, 1) times the producible demand.
        np.testing.assert_allclose(r.tau_achieved, min(a_facets, 1.0) * tau_r,
                                   atol=1e-6 * (1 + np.abs(tau).max()))


# -- l1 allocation ----------------------------------------------------------------------
@pytest.mark.parametrize("vehicle", [PAPER, ROV], ids=["paper", "bluerov2"])
def test_l1_methods_against_cvxpy(vehicle):
    lp_e, lp_t = make_allocator("lp-error", vehicle), make_allocator("lp-thrust", vehicle)
    m = vehicle.n_thrusters
    for tau, h in cases(vehicle, 12, seed=3):
        s = lp_e.setup(h)
        T = cp.Variable(m)
        box = [T >= s.lb, T <= s.ub]
        e_star = solve(cp.Problem(cp.Minimize(cp.norm1(s.B @ T - tau)), box))
        t_star = solve(cp.Problem(cp.Minimize(cp.norm1(T)),
                                  box + [cp.norm1(s.B @ T - tau) <= e_star + 1e-7]))
        r = lp_e.allocate(tau, h)
        # LP optimum vs interior-point optimum: 1e-6 relative covers both tolerances.
        assert np.sum(np.abs(r.residual)) <= e_star + 1e-6 * (1 + e_star)
        assert np.sum(np.abs(r.thrust)) <= t_star + 1e-5 * (1 + t_star)
        # lp-thrust: direction kept (a tau_r), smallest l1 thrust for that force.
        rt = lp_t.allocate(tau, h)
        target = rt.tau_achieved
        t2 = solve(cp.Problem(cp.Minimize(cp.norm1(T)), box + [s.B @ T == target]))
        assert np.sum(np.abs(rt.thrust)) <= t2 + 1e-5 * (1 + t2)
        if r.status == "ok":  # inside the set the two methods coincide (same total thrust)
            assert rt.status == "ok"
            assert abs(np.sum(np.abs(rt.thrust)) - np.sum(np.abs(r.thrust))) < 1e-5 * (1 + t2)


# -- SLS and MLS ----------------------------------------------------------------------------
@pytest.mark.parametrize("vehicle", [PAPER, ROV], ids=["paper", "bluerov2"])
def test_sls_and_mls_are_the_exact_sequential_solution(vehicle):
    # Sequential least squares is lexicographic allocation with one level of all six DOFs:
    # the exact solution and its KKT certificate of tests/lexicographic.py, on MLS's active
    # set. (A two-stage cvxpy reference is no good here: its first stage's force, a little
    # off optimal, is the second stage's equality constraint, which then moves the thrusts
    # by more than the error of the methods checked.)
    sls, mls = make_allocator("sls", vehicle), make_allocator("mls", vehicle)
    for tau, h in cases(vehicle, 60, seed=4):
        a, b = sls.allocate(tau, h), mls.allocate(tau, h)
        ref, kkt, outside = lexicographic_kkt(mls, tau, h, b.thrust, levels=[range(6)])
        # MLS's active set is the optimal one: solved exactly on it, inside the bounds (to
        # rounding, 1e-12 of the largest bound) with the KKT conditions holding to rounding.
        assert outside <= 1e-12 * float(np.max(mls.setup(h).ub)) and max(kkt) <= KKT_TOL
        # MLS is an active-set method, exact up to rounding: measured 1.5e-12 N (240 draws
        # per vehicle, seeds 1-4); 1e-9 N.
        np.testing.assert_allclose(b.thrust, ref, atol=1e-9)
        # SLS's second phase holds the achieved force only to 1e-10 (1 + max |tau|) in
        # scaled units (auvctl.allocation.sequential): up to 2.5e-8 x 79 N = 2e-6 N of force
        # on these demands; measured 1.9e-7 N in thrust; 1e-6 N.
        np.testing.assert_allclose(a.thrust, ref, atol=1e-6)
        assert a.status == b.status



def test_sls_range_basis_given_or_computed_is_the_same_solve():
    # The allocator computes the range basis of its scaled matrix once per health state and
    # passes it to every solve; sequential_ls given it must return what it returns when it
    # computes the basis itself, bit for bit (the same SVD of the same matrix).
    from auvctl.allocation.sequential import sequential_ls

    sls = make_allocator("sls", ROV)
    for tau, h in cases(ROV, 20, seed=6):
        s = sls.setup(h)
        d = s.data
        J = s.idx
        args = (d["A"], tau / d["T_ref"], s.lb[J] / d["S"], s.ub[J] / d["S"], d["w"],
                np.zeros(J.size))
        x_own, info_own = sequential_ls(*args)
        x_given, info_given = sequential_ls(*args, U=d["U"])
        assert np.array_equal(x_own, x_given) and info_own == info_given
        np.testing.assert_array_equal(d["U"], range_basis(d["A"]))

def test_sls_equals_pinv_inside_bounds():
    sls, pinv = make_allocator("sls", PAPER), make_allocator("pinv", PAPER)
    for tau, h in cases(PAPER, 20, seed=5):
        tau = 0.2 * tau  # small demands: the pseudo-inverse is within bounds
        tp = pinv.unsaturated(tau, h)
        if np.all(np.abs(tp) <= pinv.setup(h).ub):
            # No bound active: both are the minimum-norm exact solution; 1e-7 N covers the
            # 1e-10 relative band in which SLS's second phase holds the achieved force.
            np.testing.assert_allclose(sls.allocate(tau, h).thrust, tp, atol=1e-7)


# -- fixed point --------------------------------------------------------------------------
def test_fixed_point_converges_to_the_weighted_qp():
    fxp = make_allocator("fixed-point", PAPER, max_iter=5000, tol=1e-12)
    e = fxp.epsilon
    for tau, h in cases(PAPER, 6, seed=6):
        fxp.reset()
        s = fxp.setup(h)
        T = cp.Variable(6)
        J = (1 - e) * cp.sum_squares(s.B @ T - tau) + e * cp.sum_squares(T)
        solve(cp.Problem(cp.Minimize(J), [T >= s.lb, T <= s.ub]))
        # Converged projected gradient vs Clarabel: measured 2e-10 N; 1e-6 N bound.
        np.testing.assert_allclose(fxp.allocate(tau, h).thrust, T.value, atol=1e-6)


def test_fixed_point_states_its_iterations():
    fxp = make_allocator("fixed-point", PAPER)
    r = fxp.allocate([100.0, 50, 30, 0, 10, 30])
    n = int(r.solver_status.split()[0])
    assert 1 <= n <= 100


# -- PX4 ------------------------------------------------------------------------------------
def test_px4_desaturation_gain_hand_example():
    # d = [1, -1], T = [1.5, -0.2], bounds +-1: only T1 violates, k = (1 - 1.5) / 1 = -0.5;
    # k_min = -0.5, k_max = 0, gain = -0.5, and T + gain d = [1.0, 0.3].
    d, T = np.array([1.0, -1.0]), np.array([1.5, -0.2])
    g = desaturation_gain(d, T, -np.ones(2), np.ones(2), 1e-7)
    assert g == -0.5
    np.testing.assert_allclose(T + g * d, [1.0, 0.3])


def test_px4_2019_gives_up_yaw_first():
    px4, pinv = make_allocator("px4-2019", PAPER), make_allocator("pinv", PAPER)
    small = [20.0, 5.0, 10.0, 0.0, 2.0, 3.0]  # within bounds: PX4 is the pseudo-inverse
    # No thruster violates a bound, so every desaturation gain is exactly 0: round-off only.
    np.testing.assert_allclose(px4.allocate(small).thrust, pinv.allocate(small).thrust,
                               atol=1e-12)
    # 150 N surge with 60 N m yaw saturates T2 (rpi meets it, see docs): PX4 keeps surge
    # exactly and reduces yaw, its lowest priority.
    r = px4.allocate([150.0, 0, 0, 0, 0, 60.0])
    # Shifts along the yaw column change only N (B P = I on the producible DOFs), so surge
    # is kept to round-off (1e-9 N on 150 N).
    assert abs(r.tau_achieved[0] - 150.0) < 1e-9
    assert 0.0 < r.tau_achieved[5] < 60.0


# -- registry and bad input ------------------------------------------------------------------
def test_every_method_listed_and_built():
    for name in ALLOCATOR_NAMES:
        assert ALLOCATORS[name].description
        if name != "closed-form":
            assert make_allocator(name, ROV).method == name


def test_unsupported_option_is_a_clear_error():
    with pytest.raises(InputError, match="weights: not an option of allocator 'direct'; "
                                         "it takes no options"):
        make_allocator("direct", PAPER, weights=np.ones(6))
    with pytest.raises(InputError, match="epsilon: not an option of allocator 'sls'; it "
                                         "takes 'weights', 'dof_weights'"):
        make_allocator("sls", PAPER, epsilon=1e-3)
    with pytest.raises(InputError, match="lp-thrust.*no residual objective"):
        make_allocator("lp-thrust", PAPER, dof_weights=np.ones(6))
    with pytest.raises(InputError, match="priority"):
        make_allocator("px4", PAPER, priority=["X", "Y"])


def test_a_residual_without_an_active_bound_is_not_blamed_on_the_bounds():
    # the fixed-point method's effort term (epsilon 1e-3) leaves about 1e-3 of a small
    # demand unmet with every thrust far inside its bounds (about 80 N on this vehicle)
    a = make_allocator("fixed-point", load_vehicle("paper-auv"))
    r = a.allocate([10.0, 0, 0, 0, 0, 0])
    assert not r.saturated.any()
    assert r.status == "saturated"
    assert "no thruster is at a bound" in r.message and "prevent" not in r.message
    big = a.allocate([400.0, 0, 0, 0, 0, 0])  # beyond the 158 N the set allows in surge
    assert big.saturated.any() and "thrust bounds prevent meeting the demand" in big.message
