"""The compiled box-QP solver against DAQP (the fast-qp allocator's Python path), a closed
form and the KKT conditions."""

import numpy as np
import pytest

from auvctl.allocation import load_problem, make_allocator
from auvctl.allocation.box_qp import QP_FAILED, qp_data, qp_thrusts, qp_thrusts_batch, solve_box_qp
from auvctl.health import ThrusterHealth
from auvctl.params import load_vehicle

# Both solvers end on the KKT system of the same working set, so they differ by round-off
# only, and that is set by the conditioning: the Hessian's condition number is about 2e6
# (qp.py), times the 1.1e-16 of float64, times the ~80 N thrust scale gives about 2e-8 N.
# Measured on paper-auv: the two differ by up to 2.1e-8 N, and each is up to 1.2e-8 N from
# the exact (rational-arithmetic) solution of that working set's KKT system; on the other
# problems up to a few 1e-11 N. So 1e-9 N cannot be asked of two float64 solvers here;
# 5e-8 N is the round-off bound with a factor 2.5 of margin.
AGREE_N = 5e-8


def _healths(vehicle, rng, count):
    m = vehicle.n_thrusters
    out = [ThrusterHealth.healthy(vehicle)]
    for _ in range(count):
        h = ThrusterHealth.healthy(vehicle)
        failed = rng.choice(m, size=rng.integers(1, 3), replace=False)
        h = h.with_failed(failed.tolist())
        working = [i for i in range(m) if i not in failed]
        i = int(rng.choice(working))
        out.append(h.with_fault(i, effectiveness=float(rng.uniform(0.2, 0.9))))
    return out


def _compare(alloc, health, taus):
    s = alloc.setup(health)
    q = s.data["qp"]
    qp = qp_data(q.H, q.S, q.xl, q.xu)
    G = np.ascontiguousarray(q.G)
    worst = 0.0
    T = np.empty(alloc.m)
    for tau in taus:
        ref = alloc.allocate(tau, health)
        assert ref.solver_status.startswith("optimal")
        code = qp_thrusts(tau, G, qp, s.lb, s.ub, T)
        assert code >= 1
        worst = max(worst, float(np.max(np.abs(T - ref.thrust))))
        # The KKT conditions hold at the compiled answer itself (scaled units).
        assert q.kkt_violation(T, tau) < 1e-9
    return worst


@pytest.mark.parametrize("name", ["paper-auv", "bluerov2-heavy"])
def test_compiled_qp_agrees_with_daqp_on_vehicles(name):
    vehicle = load_vehicle(name)
    alloc = make_allocator("fast-qp", vehicle)
    rng = np.random.default_rng(7)
    T_max = float(np.max(alloc.setup(None).ub))
    for health in _healths(vehicle, rng, 6):
        # Demands from well inside the attainable set to several times beyond it
        # (infeasible: the QP then trades the residual), in a random walk as in a loop
        # and in independent jumps (cold working sets).
        scale = T_max * np.array([2, 2, 2, 0.5, 0.5, 0.5]) * rng.uniform(0.05, 3.0, (1, 6))
        jumps = rng.uniform(-1, 1, (60, 6)) * scale
        walk = np.cumsum(rng.normal(0, 0.05, (60, 6)), axis=0) * scale
        assert _compare(alloc, health, np.vstack([jumps, walk])) <= AGREE_N


@pytest.mark.parametrize("name", ["admire", "paparazzi-4x6", "px4-quad-x"])
def test_compiled_qp_agrees_with_daqp_on_asymmetric_bounds(name):
    problem = load_problem(name)
    alloc = make_allocator("fast-qp", problem)
    s = alloc.setup(None)
    rng = np.random.default_rng(3)
    reach = np.abs(problem.B) @ np.maximum(np.abs(s.lb), np.abs(s.ub))
    taus = rng.uniform(-1.5, 1.5, (150, problem.B.shape[0])) * reach
    assert _compare(alloc, None, taus) <= AGREE_N


def test_diagonal_hessian_is_the_clipped_unconstrained_minimum():
    # With H diagonal the problem separates: x_i = clip(-f_i / H_ii, xl_i, xu_i) exactly.
    rng = np.random.default_rng(1)
    for _ in range(50):
        m = int(rng.integers(1, 13))
        h = rng.uniform(0.1, 10.0, m)
        f = rng.normal(0, 5, m)
        xl = -rng.uniform(0.0, 2.0, m)
        xu = rng.uniform(0.0, 2.0, m)
        x = np.empty(m)
        state = rng.choice([-1.0, 0.0, 1.0], m)  # any starting guess
        assert solve_box_qp(np.diag(h), f, xl, xu, state, x) >= 1
        assert np.allclose(x, np.clip(-f / h, xl, xu), rtol=0, atol=1e-14)
        assert np.array_equal(state != 0, (-f / h < xl) | (-f / h > xu))


def test_warm_and_cold_starts_give_the_same_answer_and_bad_input_fails():
    vehicle = load_vehicle("paper-auv")
    alloc = make_allocator("fast-qp", vehicle)
    s = alloc.setup(ThrusterHealth.healthy(vehicle).with_failed([3]))
    q = s.data["qp"]
    rng = np.random.default_rng(5)
    taus = rng.uniform(-1, 1, (200, 6)) * [300, 300, 300, 50, 50, 50]
    warm = np.empty((200, alloc.m))
    codes = np.empty(200, dtype=np.int64)
    qp_thrusts_batch(taus, np.ascontiguousarray(q.G), qp_data(q.H, q.S, q.xl, q.xu), s.lb,
                     s.ub, warm, codes)
    assert np.all(codes >= 1)
    T = np.empty(alloc.m)
    for k in range(0, 200, 17):
        qp_thrusts(taus[k], np.ascontiguousarray(q.G), qp_data(q.H, q.S, q.xl, q.xu), s.lb,
                   s.ub, T)
        assert np.max(np.abs(T - warm[k])) <= AGREE_N
    bad = taus[0].copy()
    bad[2] = np.nan
    assert qp_thrusts(bad, np.ascontiguousarray(q.G), qp_data(q.H, q.S, q.xl, q.xu), s.lb,
                      s.ub, T) == QP_FAILED


def test_fast_qp_closed_loop_compiled_equals_the_daqp_loop():
    """Case 2 with fast-qp: the compiled loop (QP solved in Numba code) against the loop
    that asks the allocator (DAQP) from Python at every instant."""
    from auvctl.scenario import load_scenario

    scen = load_scenario("paper-case2", ["allocator.name=fast-qp"])
    compiled = scen.run(allocator=scen.make_allocator())
    daqp_alloc = scen.make_allocator()
    daqp_alloc.qp_form = lambda health=None: None  # no compiled form: DAQP at each instant
    reference = scen.run(allocator=daqp_alloc)
    assert np.isnan(compiled.solve_time).all()  # it did run compiled
    assert np.isfinite(reference.solve_time).all()
    # 1e-9 m: the thrusts differ by round-off (AGREE_N), and the vehicle filters them;
    # measured 2.7e-12 m over the 500 s.
    assert np.max(np.abs(compiled.eta - reference.eta)) <= 1e-9
    assert np.max(np.abs(compiled.thrust_command - reference.thrust_command)) <= AGREE_N
    assert np.array_equal(compiled.allocation_status, reference.allocation_status)
