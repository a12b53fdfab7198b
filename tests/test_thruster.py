"""Thruster model (docs/model.rst, paper Eqs. 4-13) against hand derivations and the
paper's figures."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl.exceptions import InputError, ParameterError
from auvctl.thruster import (
    ThrusterParams,
    armature_current,
    current_limited_voltage,
    electrical_power,
    motor_torque,
    propeller_torque,
    steady_speed,
    steady_voltage,
    thrust,
    thrust_bounds,
    thrust_to_voltage,
    thruster_rhs,
    time_constant,
    voltage_to_thrust,
)
from auvctl.thruster_runs import run_thruster_test, step_rise_time, voltage_waveform

# Paper Table I.
P = ThrusterParams(Ra=0.072, Km=0.362, Jp=0.1, Tnn=0.78896, Qnn=0.0604, V_max=24.0)


def test_steady_state_solves_eq13_with_zero_acceleration():
    V = np.linspace(-24, 24, 97)
    n = steady_speed(V, P)
    # Eq. 13 with dn/dt = 0: V = (Ra/Km) [2 pi (Km^2/Ra) n + Qnn |n| n]; evaluated by hand here,
    # independently of steady_voltage. Tolerance: float round-off on values of order 24 V.
    V_eq13 = (P.Ra / P.Km) * (2 * np.pi * P.Km**2 / P.Ra * n + P.Qnn * np.abs(n) * n)
    assert_allclose(V_eq13, V, atol=1e-12)
    # ... and dn/dt vanishes there.
    assert_allclose(thruster_rhs(0.0, n, V, P), 0.0, atol=1e-12)


def test_round_trips():
    T = np.linspace(-79, 79, 159)
    assert_allclose(voltage_to_thrust(thrust_to_voltage(T, P), P), T, rtol=1e-12, atol=1e-12)
    V = np.linspace(-24, 24, 49)
    assert_allclose(steady_voltage(steady_speed(V, P), P), V, atol=1e-12)


def test_steady_thrust_at_24V_is_about_80N():
    # Hand solution of 0.0120133 n^2 + 2.27452 n - 24 = 0 gives n = 10.0213 rps and
    # T = 0.78896 n^2 = 79.23 N. The paper (Figs. 4-5) says "around 80 N"; 1 % tolerance
    # covers reading "around 80" off its figures.
    T = voltage_to_thrust(24.0, P)
    assert_allclose(T, 79.232, atol=1e-3)
    assert_allclose(T, 80.0, rtol=0.01)
    lo, hi = thrust_bounds(P)
    assert_allclose(hi, 79.232, atol=1e-3)
    assert_allclose(lo, -hi)


def test_current_torque_power_hand_values():
    n, V = 5.0, 12.0
    i = (12.0 - 2 * np.pi * 0.362 * 5.0) / 0.072  # Eq. 10 by hand
    assert_allclose(armature_current(n, V, P), i, rtol=1e-14)
    assert_allclose(motor_torque(n, V, P), 0.362 * i, rtol=1e-14)
    assert_allclose(propeller_torque(-n, P), -0.0604 * 25.0, rtol=1e-14)
    assert_allclose(thrust(-n, P), -0.78896 * 25.0, rtol=1e-14)
    assert_allclose(electrical_power(n, V, P), 12.0 * i, rtol=1e-14)


def test_vectorised_over_thrusters():
    p = ThrusterParams(Ra=[0.072, 0.1], Km=0.362, Jp=0.1, Tnn=[0.78896, 0.5], Qnn=0.0604,
                       V_max=[24.0, 12.0])
    lo, hi = thrust_bounds(p)
    assert hi.shape == (2,)
    assert_allclose(hi[0], voltage_to_thrust(24.0, P))
    single = ThrusterParams(Ra=0.1, Km=0.362, Jp=0.1, Tnn=0.5, Qnn=0.0604, V_max=12.0)
    assert_allclose(hi[1], voltage_to_thrust(12.0, single))
    assert p.take(1).Ra == pytest.approx(0.1)


def test_small_step_rise_time_matches_linear_time_constant():
    # About n0 (from a 12 V operating point), a +0.1 V step: the speed's 63.2 % rise time
    # must equal 2 pi Jp / (2 pi Km^2/Ra + 2 Qnn |n0|) (linearised Eq. 11). The step is 0.8 %
    # of the operating voltage, so the nonlinearity changes the slope by < 1 %; 1 % tolerance.
    V0, dV = 12.0, 0.1
    n0 = float(steady_speed(V0, P))
    tau = float(time_constant(n0, P))
    res = run_thruster_test(P, "step", V0 + dV, duration=10 * tau, samples_per_second=2e5, n0=n0)
    n1 = float(steady_speed(V0 + dV, P))
    frac = (res.speed - n0) / (n1 - n0)
    t63 = np.interp(1 - np.exp(-1), frac, res.t)
    assert_allclose(t63, tau, rtol=0.01)


def test_rise_time_from_rest():
    # From rest to 24 V the thrust reaches 63 % when n reaches sqrt(0.63) of its final value:
    # slower than the linear time constant (0.0549 s at rest); checked here to lie between
    # the rest and full-speed time constants times -ln(1 - sqrt(0.63)) bounds.
    t = step_rise_time(P, 24.0)
    lo = -np.log(1 - np.sqrt(0.63)) * time_constant(steady_speed(24.0, P), P)
    hi = -np.log(1 - np.sqrt(0.63)) * time_constant(0.0, P)
    assert lo < t < hi


def test_triangle_and_square_waveforms_reproduce_paper_figs_4_5():
    tri = run_thruster_test(P, "triangle", 24.0, 80.0)
    sq = run_thruster_test(P, "square", 24.0, 8.0)
    # Slow triangle: quasi-static, so the peak is the steady thrust within 0.5 %.
    assert_allclose(np.abs(tri.thrust).max(), 79.23, rtol=0.005)
    # Square wave: 4 s half-periods are ~70 time constants, so the peak is the steady value.
    assert_allclose(sq.thrust.max(), 79.23, rtol=1e-4)
    assert_allclose(sq.thrust.min(), -79.23, rtol=1e-4)
    assert np.all(np.abs(tri.voltage) <= 24.0)


def test_waveform_shapes():
    t = np.array([0.0, 20.0, 40.0, 60.0])
    assert_allclose(voltage_waveform("triangle", t, 24.0, 80.0), [0, 24, 0, -24], atol=1e-12)
    assert_allclose(voltage_waveform("square", np.array([1.0, 5.0]), 24.0, 8.0), [24, -24])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"kind": "sine"}, "waveform"),
        ({"period": 0.0}, "period"),
        ({"period": float("nan")}, "period"),
        ({"amplitude": float("inf")}, "amplitude"),
        ({"duration": -1.0}, "duration"),
    ],
)
def test_thruster_test_bad_input(kwargs, match):
    with pytest.raises(InputError, match=match):
        run_thruster_test(P, **kwargs)


def test_thruster_params_reject_nonpositive():
    with pytest.raises(ParameterError, match="Ra"):
        ThrusterParams(Ra=0.0, Km=0.362, Jp=0.1, Tnn=0.78896, Qnn=0.0604, V_max=24.0)
    with pytest.raises(ParameterError, match="Jp"):
        ThrusterParams(Ra=0.07, Km=0.362, Jp=float("nan"), Tnn=0.78896, Qnn=0.0604, V_max=24.0)


def test_square_wave_current_spike_at_reversal_is_eq10_by_hand():
    # Just before the reversal at 4 s the rotor is at its 24 V steady speed; the first sample
    # after it takes -24 V against that back-EMF. Eq. 10 by hand with Table I's Km = 0.362,
    # Ra = 0.072: i = (-24 - 2 pi 0.362 n_ss) / 0.072 with n_ss = steady_speed(24). The rotor
    # barely slows in one 5 ms sample (time constant 50 ms), so the sampled minimum is within
    # 0.5 % of the instantaneous value.
    sq = run_thruster_test(P, "square", 24.0, 8.0)
    n_ss = float(steady_speed(24.0, P))
    i_hand = (-24.0 - 2 * np.pi * 0.362 * n_ss) / 0.072
    assert i_hand == pytest.approx(-650.0, abs=1.0)      # the figure caption's -650 A
    assert sq.current.min() == pytest.approx(i_hand, rel=5e-3)


def test_current_limit_is_off_by_default_and_bounds_the_current():
    V = np.array([24.0, -24.0, 3.0])
    n = np.array([0.0, 10.0, 2.0])
    # No limit: the voltage passes through unchanged (the paper's driver).
    assert_allclose(current_limited_voltage(n, V, P), V)
    # With a limit, Eq. 10 evaluated at the applied voltage is within +-I_max, and a demand
    # already within the limit is not touched (third entry: (3 - 2 pi 0.362 2) / 0.072 =
    # -21.5 A, inside 40 A).
    Va = current_limited_voltage(n, V, P, 40.0)
    i = armature_current(n, Va, P)
    assert np.all(np.abs(i) <= 40.0 + 1e-9)
    assert_allclose(i[:2], [40.0, -40.0], rtol=1e-12)  # both saturate at the limit
    assert Va[2] == V[2]
    with pytest.raises(ParameterError, match="current limit"):
        current_limited_voltage(n, V, P, 0.0)
    # In the square-wave test the limit holds at every sample, slows the reversal, and leaves
    # the steady thrust (79.2 N at 24 V, where the current is 16.8 A < 40 A) unchanged.
    free = run_thruster_test(P, "square", 24.0, 8.0)
    lim = run_thruster_test(P, "square", 24.0, 8.0, current_limit=40.0)
    assert np.max(np.abs(lim.current)) <= 40.0 * (1 + 1e-9)
    assert np.max(np.abs(lim.thrust)) == pytest.approx(np.max(np.abs(free.thrust)), rel=1e-6)
    k = int(np.argmax(lim.t >= 3.99))                      # steady, just before reversal
    assert lim.thrust[k] == pytest.approx(free.thrust[k], rel=1e-6)
    assert step_rise_time(P, 24.0) < lim.t[int(np.argmax(lim.thrust >= 0.63 * 79.2))]
