"""Rate limits from the rotor model, rate-limited and dynamic allocation, in closed loop.

Independent references: the rotor equation integrated by :func:`scipy.integrate.solve_ivp`
(DOP853 at rtol 1e-12) on :func:`auvctl.thruster.thruster_rhs` -- not the closed form the
rate limits use -- and the closed-form equality-constrained least-squares solution of
Härkegård's dynamic problem.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvctl import load_vehicle
from auvctl.allocation import make_allocator
from auvctl.allocation.pinv import weighted_pinv
from auvctl.allocation.rate_limits import ThrustRateLimits
from auvctl.exceptions import InputError, ParameterError
from auvctl.health import ThrusterHealth
from auvctl.scenario import load_scenario
from auvctl.thruster import thruster_rhs

PAPER = load_vehicle("paper-auv")


def exact_reachable(T_prev, V, period, vehicle=PAPER):
    """Thrust after ``period`` under held ``V`` from the steady speed of ``T_prev`` [N]."""
    p = vehicle.thruster_params
    Tnn = float(np.mean(p.Tnn))
    n0 = np.sign(T_prev) * np.sqrt(np.abs(T_prev) / Tnn)
    sol = solve_ivp(lambda t, n: thruster_rhs(t, n, V, p), (0.0, period), n0,
                    method="DOP853", rtol=1e-12, atol=1e-12)
    n = sol.y[:, -1]
    return Tnn * np.abs(n) * n


@pytest.mark.parametrize("period", [0.05, 0.1])
def test_rate_bounds_match_the_exact_rotor_solution(period):
    h = ThrusterHealth.healthy(PAPER)
    lim = ThrustRateLimits(PAPER, h, period)
    rng = np.random.default_rng(0)
    for _ in range(5):
        T_prev = rng.uniform(-79, 79, 6)
        lo, hi = lim.bounds(T_prev)
        # Closed form vs DOP853 at 1e-12: agree to 1e-8 N on thrusts of up to 79 N.
        np.testing.assert_allclose(lo, exact_reachable(T_prev, np.full(6, -24.0), period),
                                   atol=1e-8)
        np.testing.assert_allclose(hi, exact_reachable(T_prev, np.full(6, 24.0), period),
                                   atol=1e-8)


def test_rate_limited_steps_stay_reachable_and_reach_the_demand():
    alloc = make_allocator("sls-rate", PAPER, period=0.1)
    lim = ThrustRateLimits(PAPER, ThrusterHealth.healthy(PAPER), 0.1)
    tau = np.array([150.0, 0, 0, 0, 0, 20.0])
    T_prev = np.zeros(6)
    for _ in range(8):
        r = alloc.allocate(tau)
        lo, hi = lim.bounds(T_prev)
        # The bounds are constraints of the solve and the result is clipped to them: only
        # round-off (1e-9 N) can separate them.
        assert np.all(r.thrust >= lo - 1e-9) and np.all(r.thrust <= hi + 1e-9)
        T_prev = r.thrust
    # After 0.8 s (16 rotor time constants) the rate limit no longer binds: SLS's answer,
    # to 1e-3 N (the last step's approach to the optimum decays by e^-2 per period).
    np.testing.assert_allclose(r.thrust, make_allocator("sls", PAPER).allocate(tau).thrust,
                               atol=1e-3)
    alloc.reset()
    assert np.all(alloc.previous == 0.0)
    first = alloc.allocate(tau)
    # From rest one period at +24 V reaches the integrated rotor's thrust on T1: measured
    # 2e-8 N (the SLS solve holds its bounds to within its 1e-10 relative band); 1e-6 N.
    assert abs(first.thrust[0] - exact_reachable(np.zeros(6), np.full(6, 24.0), 0.1)[0]) < 1e-6


def test_unreachable_previous_thrust_is_a_reported_fallback():
    alloc = make_allocator("sls-rate", PAPER)
    alloc.reset(np.array([79.0, 79.0, 0, 0, 0, 0]))
    # T1's drive now reaches 1 V only: its bound is ~0.03 N, and braking from 79 N at -1 V
    # for 0.1 s cannot get there, so the rate limit is relaxed and the status says so.
    h = ThrusterHealth.healthy(PAPER).with_fault(0, V_limit=1.0)
    r = alloc.allocate([150.0, 0, 0, 0, 0, 0], h)
    assert r.status == "fallback"
    assert "T1 (previous 79 N" in r.message and "nearest bound" in r.message
    assert abs(r.thrust[0]) <= r.setup.ub[0]
    # A failed thruster is simply zero, whatever its previous thrust: no fallback.
    alloc.reset(np.array([79.0, 79.0, 0, 0, 0, 0]))
    r = alloc.allocate([100.0, 0, 0, 0, 0, 0], ThrusterHealth.from_failed(PAPER, ["T1"]))
    assert r.status != "fallback" and r.thrust[0] == 0.0


def test_bad_rate_limit_input():
    for bad in (0.0, -0.1, float("nan"), None):
        with pytest.raises(InputError, match=r"period \[s\]: expected a positive control"):
            make_allocator("sls-rate", PAPER, period=bad)
    for bad in ("0.1", True):  # not a number: refused by the options' type, at the door
        with pytest.raises(InputError, match=r"period: expected a number \(an option of "
                                             r"allocator 'sls-rate'\)"):
            make_allocator("sls-rate", PAPER, period=bad)
    assert make_allocator("sls-rate", PAPER, period=np.int64(1)).period == 1.0
    alloc = make_allocator("dynamic", PAPER)
    with pytest.raises(InputError, match="previous thrust .* within the healthy bounds"):
        alloc.reset(np.full(6, 100.0))
    with pytest.raises(InputError, match="change_weights"):
        make_allocator("dynamic", PAPER, change_weights=[-1.0] * 6)


def test_dynamic_step_equals_the_closed_form_filter():
    # Unsaturated, no rate limit: min ||T||^2 + w2 ||T - T_prev||^2 s.t. B T = tau has the
    # solution T = T_d + P (tau - B T_d), T_d = w2 T_prev / (1 + w2), P the pseudo-inverse
    # (Härkegård 2004, Theorem 1, with W1 = I and W2 = w2 I).
    w2 = 4.0
    alloc = make_allocator("dynamic", PAPER, change_weights=w2, rate_limit=False)
    B = alloc.B
    P = weighted_pinv(B)
    T_prev = np.array([5.0, -3.0, 2.0, 1.0, 4.0, -1.0])
    alloc.reset(T_prev)
    tau = np.array([20.0, 10.0, 5.0, 0.0, 3.0, 4.0])
    Td = w2 * T_prev / (1 + w2)
    # Exact solves on both sides; 1e-7 N covers SLS's 1e-10 relative equality band.
    np.testing.assert_allclose(alloc.allocate(tau).thrust, Td + P @ (tau - B @ Td), atol=1e-7)
    # A constant demand: the filter converges to the pseudo-inverse (its fixed point); the
    # null-space part decays as (w2 / (1 + w2))^k = 0.8^k, 3e-12 N after 120 steps.
    for _ in range(120):
        r = alloc.allocate(tau)
    np.testing.assert_allclose(r.thrust, P @ tau, atol=1e-6)


def test_closed_loop_resets_the_allocator_memory():
    sc = load_scenario("paper-case2", overrides=["duration=15.0", "faults[0].time=5.0",
                                                 "faults[1].time=10.0"])
    alloc = make_allocator("dynamic", sc.vehicle, period=1.0 / sc.options.control_rate)
    a = sc.run(allocator=alloc)
    b = sc.run(allocator=alloc)  # same instance: reset() at the start makes it identical
    np.testing.assert_array_equal(a.thrust_command, b.thrust_command)
    assert set(a.allocation_status) <= {"ok", "saturated", "dof_lost"}


@pytest.mark.parametrize("name", ["sls-rate", "dynamic"])
def test_a_scenario_gives_the_rate_limited_methods_its_control_period(name):
    # at 50 Hz the thrust may change only as much as the rotor allows in 0.02 s, not in
    # the 0.1 s the methods assume without a scenario
    sc = load_scenario("paper-case2", [f'allocator.name="{name}"',
                                       "simulation.control_rate=50.0"])
    a = sc.make_allocator()
    assert a.period == pytest.approx(0.02, rel=1e-15)
    same = load_scenario("paper-case2", [f'allocator.name="{name}"',
                                         "simulation.control_rate=50.0",
                                         "allocator.period=0.02"])
    assert same.make_allocator().period == pytest.approx(0.02, rel=1e-15)
    with pytest.raises(ParameterError, match=r"period = 0.1 s differs from the control "
                                             r"period 1 / simulation.control_rate = 0.02 s"):
        load_scenario("paper-case2", [f'allocator.name="{name}"',
                                      "simulation.control_rate=50.0", "allocator.period=0.1"])
