"""The compiled prioritised-QP solver against the exact lexicographic solution (with its KKT
certificate, ``tests/lexicographic.py``), against DAQP level by level (the prioritised
allocator's Python path), and in the closed loop."""

import numpy as np
import pytest
from lexicographic import KKT_TOL, lexicographic_kkt

from auvctl.allocation import load_problem, make_allocator
from auvctl.allocation.priority_qp import (
    PRIORITY_FAILED,
    prioritized_thrusts,
    prioritized_thrusts_batch,
    solve_stage,
)
from auvctl.health import ThrusterHealth
from auvctl.params import load_vehicle

# 1e-8 N: the accuracy the prioritised allocation is checked to against the exact
# lexicographic solution (tests/test_allocation_prioritized.py, where DAQP's proximal
# iterations set it). The compiled solver ends on the exact solution of its final working
# set, so it is far closer: measured up to 2.1e-13 N over 750 cases per vehicle (seeds 1,
# 2, 5, 7, 123; default levels), the exact reference's own round-off, and 1.3e-11 N with
# random levels and weights (below).
EXACT_N = 1e-8


def _healths(vehicle, rng, count):
    """Healthy, then up to two failed thrusters and one with lost effectiveness."""
    m = vehicle.n_thrusters
    out = [ThrusterHealth.healthy(vehicle)]
    for _ in range(count):
        failed = rng.choice(m, size=rng.integers(0, 3), replace=False)
        h = ThrusterHealth.healthy(vehicle).with_failed(failed.tolist())
        working = [i for i in range(m) if i not in failed]
        if rng.uniform() < 0.5:
            h = h.with_fault(int(rng.choice(working)),
                             effectiveness=float(rng.uniform(0.2, 0.9)))
        out.append(h)
    return out


def _demands(rng, count):
    # From well inside the attainable set (79 N per thruster on the paper's AUV, 40 N on
    # the BlueROV2) to far outside it (infeasible: the levels trade residual), moments
    # smaller as the lever arms are below 1 m.
    return (rng.normal(size=(count, 6)) * rng.choice([10.0, 30.0, 100.0, 300.0], (count, 1))
            * np.array([1.0, 1.0, 1.0, 0.3, 0.5, 0.5]))


def _check(alloc, health, taus, daqp=True):
    """Compiled thrusts against the exact solution and DAQP; the worst differences [N]."""
    s = alloc.setup(health)
    data = alloc.priority_form(health)
    T = np.empty(alloc.m)
    worst_exact = worst_daqp = 0.0
    for tau in taus:
        code = prioritized_thrusts(tau, data, s.lb, s.ub, T)
        assert code != PRIORITY_FAILED, (tau, health)
        T_exact, kkt, outside = lexicographic_kkt(alloc, tau, health, T)
        # The compiled active set is the optimal one: solved exactly on it, every stage
        # stays inside the bounds (1e-12 of T_max: rounding) and meets its KKT conditions
        # to rounding (KKT_TOL).
        assert outside <= 1e-12 * alloc.T_ref, (tau, health, outside)
        assert max(kkt) <= KKT_TOL, (tau, health, kkt)
        worst_exact = max(worst_exact, float(np.max(np.abs(T - T_exact))))
        assert np.all(T <= s.ub) and np.all(T >= s.lb)
        if health is not None:
            assert np.all(T[~health.working] == 0.0)
        if daqp:
            ref = alloc.allocate(tau, health)
            assert ref.status != "fallback", ref.message
            worst_daqp = max(worst_daqp, float(np.max(np.abs(T - ref.thrust))))
    return worst_exact, worst_daqp


@pytest.mark.parametrize("name", ["paper-auv", "bluerov2-heavy", "bluerov2-heavy-t200"])
def test_equals_the_exact_lexicographic_solution_on_every_vehicle(name):
    vehicle = load_vehicle(name)
    alloc = make_allocator("prioritized-qp", vehicle)
    rng = np.random.default_rng(5)
    for health in _healths(vehicle, rng, 8):
        exact, daqp = _check(alloc, health, _demands(rng, 25))
        assert exact <= EXACT_N
        # DAQP is good to 1e-8 N itself (its stated accuracy against the exact solution).
        assert daqp <= EXACT_N


def test_other_levels_and_dof_weights():
    """The fault-aware strategy's levels and yaw weight (paper-case2-ftc), on the paper's
    AUV with the Case 2 faults, where position and heading compete for T2 and T3."""
    vehicle = load_vehicle("paper-auv")
    alloc = make_allocator("prioritized-qp", vehicle, levels=[["Z"], ["X", "Y", "N"],
                                                              ["K", "M"]],
                           dof_weights=[1.0, 1.0, 1.0, 1.0, 1.0, 3.0],
                           weights=[1.0, 2.0, 1.0, 0.5, 1.0, 1.0])
    rng = np.random.default_rng(9)
    for health in [ThrusterHealth.from_failed(vehicle, f) for f in ([], ["T4"],
                                                                   ["T1", "T4"], ["T5"])]:
        exact, daqp = _check(alloc, health, _demands(rng, 40))
        assert exact <= EXACT_N and daqp <= EXACT_N


def test_random_levels_weights_and_faults():
    """Random priority levels (1 to 5, the DOFs shuffled), DOF and thrust weights, up to
    three failed thrusters and a lost effectiveness, demands in a random walk and in jumps.
    Measured over 10,800 such cases (seed 2024): no give-up, every one certified, up to
    1.3e-11 N from the exact solution."""
    rng = np.random.default_rng(17)
    names = ["X", "Y", "Z", "K", "M", "N"]
    for vname in ["paper-auv", "bluerov2-heavy"]:
        vehicle = load_vehicle(vname)
        m = vehicle.n_thrusters
        for _ in range(6):
            perm = rng.permutation(6)
            cuts = sorted(rng.choice(range(1, 6), rng.integers(0, 5), replace=False))
            levels = [[names[j] for j in part] for part in np.split(perm, cuts)]
            alloc = make_allocator("prioritized-qp", vehicle, levels=levels,
                                   dof_weights=rng.uniform(0.3, 3.0, 6),
                                   weights=rng.uniform(0.3, 3.0, m))
            failed = rng.choice(m, rng.integers(0, 4), replace=False).tolist()
            health = ThrusterHealth.healthy(vehicle).with_failed(failed)
            working = np.flatnonzero(health.working)
            health = health.with_fault(int(rng.choice(working)),
                                       effectiveness=float(rng.uniform(0.2, 0.9)))
            walk = np.cumsum(rng.normal(0, 20.0, (8, 6)), axis=0) * [1, 1, 1, 0.3, 0.5, 0.5]
            exact, _ = _check(alloc, health, np.vstack([walk, _demands(rng, 8)]), daqp=False)
            assert exact <= EXACT_N


def test_asymmetric_bounds_on_a_vehicle():
    """The paper AUV with reverse thrust capped at 30 N and forward at 60 N: the box of
    every stage is [lb, ub], not +-ub."""
    from auvctl.config import read_toml, resolve_file
    from auvctl.params import parse_vehicle

    data = read_toml(resolve_file("vehicles", "paper-auv"))
    for t in data["thrusters"]:
        t["thrust_min_N"], t["thrust_max_N"] = -30.0, 60.0
    vehicle = parse_vehicle(data, "paper-auv-capped.toml")
    alloc = make_allocator("prioritized-qp", vehicle)
    rng = np.random.default_rng(11)
    for health in _healths(vehicle, rng, 5):
        exact, daqp = _check(alloc, health, _demands(rng, 20))
        assert exact <= EXACT_N and daqp <= EXACT_N


@pytest.mark.parametrize("name", ["admire", "paparazzi-4x6", "px4-quad-x"])
def test_asymmetric_bounds_on_the_shipped_problems(name):
    """Raw configuration matrices with asymmetric bounds (one level of every row, then the
    least-norm step); demands up to 1.5 times the reach of each row."""
    problem = load_problem(name)
    alloc = make_allocator("prioritized-qp", problem)
    s = alloc.setup(None)
    rng = np.random.default_rng(3)
    reach = np.abs(problem.B) @ np.maximum(np.abs(s.lb), np.abs(s.ub))
    taus = rng.uniform(-1.5, 1.5, (60, problem.B.shape[0])) * reach
    exact, _ = _check(alloc, None, taus, daqp=False)
    assert exact <= EXACT_N
    # Two priority levels over the rows, highest first.
    n = problem.B.shape[0]
    two = make_allocator("prioritized-qp", problem, levels=[list(range(n // 2)),
                                                            list(range(n // 2, n))])
    exact, _ = _check(two, None, taus[:30], daqp=False)
    assert exact <= EXACT_N


def test_warm_and_cold_starts_agree_and_bad_input_fails():
    vehicle = load_vehicle("bluerov2-heavy")
    alloc = make_allocator("prioritized-qp", vehicle)
    health = ThrusterHealth.from_failed(vehicle, ["T5", "T6"])
    s = alloc.setup(health)
    rng = np.random.default_rng(2)
    taus = np.cumsum(rng.normal(0, 8.0, (200, 6)), axis=0)  # a random walk, as in a loop
    warm = np.empty((200, alloc.m))
    codes = np.empty(200, dtype=np.int64)
    prioritized_thrusts_batch(taus, alloc.priority_form(health), s.lb, s.ub, warm, codes)
    assert np.all(codes != PRIORITY_FAILED)
    assert np.any(codes > 0)  # the walk leaves the attainable set: stages were solved
    fresh = alloc.priority_form(health).copy()
    T = np.empty(alloc.m)
    for k in range(0, 200, 13):
        data = fresh.copy()  # a cold working set each time
        assert prioritized_thrusts(taus[k], data, s.lb, s.ub, T) != PRIORITY_FAILED
        # Both end on the exact solution of the same optimal active set: round-off apart.
        assert np.max(np.abs(T - warm[k])) <= EXACT_N
    # allocate_batch runs the same solver (from the working set the walk left: round-off).
    batch = alloc.allocate_batch(taus[:20], health)
    np.testing.assert_allclose(batch.thrust, warm[:20], rtol=0, atol=EXACT_N)
    assert "compiled" in batch.solver_status[-1] or "pseudo" in batch.solver_status[-1]
    bad = taus[0].copy()
    bad[3] = np.inf
    assert prioritized_thrusts(bad, fresh.copy(), s.lb, s.ub, T) == PRIORITY_FAILED


def test_a_stage_is_the_clipped_least_squares_solution_when_it_separates():
    """With ``A`` diagonal and no equality rows a stage separates: ``x_i = clip(b_i / a_i)``
    exactly; with one equality row ``x_1 + x_2`` kept and a target only on ``x_1``,
    ``x_1`` moves as far as the box of ``x_2`` lets it (a hand solution)."""
    rng = np.random.default_rng(1)
    for _ in range(40):
        m = int(rng.integers(1, 9))
        a = rng.uniform(0.2, 3.0, m)
        b = rng.normal(0, 3.0, m)
        xl, xu = -rng.uniform(0.1, 2.0, m), rng.uniform(0.1, 2.0, m)
        state, x = np.zeros(m), np.zeros(m)
        assert solve_stage(np.diag(a), b, np.zeros((0, m)), 0, xl, xu, np.ones(m), state,
                           x) >= 1
        np.testing.assert_allclose(x, np.clip(b / a, xl, xu), rtol=0, atol=1e-14)
    # x1 + x2 = 0 kept; minimise (x1 - 2)^2 on [-1, 1]^2: x1 = 1 (x2 = -1 at its bound).
    E = np.array([[1.0, 1.0]])
    state, x = np.zeros(2), np.zeros(2)
    assert solve_stage(np.array([[1.0, 0.0]]), np.array([2.0]), E, 1, -np.ones(2),
                       np.ones(2), np.ones(2), state, x) >= 1
    np.testing.assert_allclose(x, [1.0, -1.0], rtol=0, atol=1e-15)


def _path_scenario(name, extra=()):
    from auvctl.scenario import load_scenario

    return load_scenario(name, ["allocator.name=prioritized-qp", *extra])


@pytest.mark.parametrize("name, extra", [
    ("paper-case2", ()),
    ("bluerov2-mission", ("faults=[{thruster='T5', time=30.0}, {thruster='T6', time=30.0}]",)),
])
def test_closed_loop_compiled_equals_the_daqp_loop(name, extra):
    """A prioritised-QP scenario on the plain path: the compiled loop (stages solved in
    Numba code) against the loop that asks the allocator (DAQP) from Python at each
    instant."""
    scen = _path_scenario(name, extra)
    compiled = scen.run(allocator=scen.make_allocator())
    daqp_alloc = scen.make_allocator()
    daqp_alloc.priority_form = lambda health=None: None  # no compiled form: DAQP each instant
    reference = scen.run(allocator=daqp_alloc)
    assert np.isnan(compiled.solve_time).all()  # it did run compiled, every instant
    assert np.isfinite(reference.solve_time).all()
    # 1e-9 m: the thrusts differ by DAQP's accuracy (<= 1e-8 N, measured 4.4e-10 N on
    # Case 2 and 9.9e-11 N on the BlueROV2), which the vehicle filters: measured 1.5e-13 m
    # and 1.7e-11 m.
    assert np.max(np.abs(compiled.eta - reference.eta)) <= 1e-9
    assert np.max(np.abs(compiled.thrust_command - reference.thrust_command)) <= EXACT_N
    assert np.array_equal(compiled.allocation_status, reference.allocation_status)


def test_the_fault_aware_scenario_s_allocator_on_the_plain_path_runs_compiled():
    """paper-case2-ftc's allocation (its levels and yaw weight) with the path itself as
    guidance (``guidance=None``) runs fully compiled and is the DAQP loop's run; with its
    own fault-aware guidance the loop asks guidance, controller and allocator from Python."""
    from auvctl.scenario import load_scenario

    scen = load_scenario("paper-case2-ftc", ["duration=250"])
    compiled = scen.run(guidance=None)
    daqp_alloc = scen.make_allocator()
    daqp_alloc.priority_form = lambda health=None: None
    reference = scen.run(allocator=daqp_alloc, guidance=None)
    assert np.isnan(compiled.solve_time).all()
    # As in the closed-loop test above (1e-9 m; measured 2.5e-13 m over these 250 s).
    assert np.max(np.abs(compiled.eta - reference.eta)) <= 1e-9
    assert np.array_equal(compiled.allocation_status, reference.allocation_status)
    own = scen.run(allocator=scen.make_allocator())
    assert np.isfinite(own.solve_time).all()


def test_an_instant_the_solver_gives_up_on_is_allocated_by_daqp():
    """The compiled loop's hand-over: data whose objective scale is NaN make every stage
    non-finite, so the compiled solver gives up on every demand outside the pseudo-inverse's
    reach (those it still answers by the shortcut); each such instant is allocated by DAQP
    from Python and the loop goes on compiled. The run is the DAQP loop's."""
    from auvctl.allocation.priority_qp import _offsets

    scen = _path_scenario("paper-case2", ["duration=250"])
    broken = scen.make_allocator()
    form = broken.priority_form

    def nan_scale(health=None):
        data = form(health)
        m, n = int(data[0, 0]), int(data[0, 1])
        data[0, _offsets(m, n)[11]] = np.nan  # T_ref
        return data

    broken.priority_form = nan_scale
    mixed = scen.run(allocator=broken)
    daqp_alloc = scen.make_allocator()
    daqp_alloc.priority_form = lambda health=None: None
    reference = scen.run(allocator=daqp_alloc)
    handed = np.isfinite(mixed.solve_time)
    assert 0 < handed.sum() < handed.size  # some instants each way
    # Identical allocations (DAQP, or the pseudo-inverse that both take inside the
    # attainable set): the runs agree to the round-off of the shortcut's two products.
    assert np.max(np.abs(mixed.eta - reference.eta)) <= 1e-9
    assert np.array_equal(mixed.allocation_status, reference.allocation_status)


def test_changed_daqp_settings_keep_the_python_path():
    vehicle = load_vehicle("paper-auv")
    alloc = make_allocator("prioritized-qp", vehicle, settings={"eta_prox": 1e-11})
    assert alloc.priority_form() is None
