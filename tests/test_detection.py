"""Current-based fault detection and isolation (auvctl.detection), on the thruster alone.

Operating point unless stated: one thruster at 25 N (the 1 m/s cruise of
:func:`operating_points`: 5.29 A, 8.3 V), sampled at 10 Hz, current noise 0.1 A and speed
noise 0.02 rps (the detector's design values).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl.detection import (
    CurrentFaultDetector,
    DetectorSettings,
    SensorNoise,
    evaluate_detector,
    operating_points,
    run_detector,
    simulate_evaluation_run,
)
from auvctl.detection.detector import cascade_gain
from auvctl.exceptions import InputError, ParameterError
from auvctl.faults import ThrusterCondition
from auvctl.thruster import armature_current, rotor_speed_zoh, rotor_step, steady_speed

CRUISE = 25.0  # N per surge thruster at 1 m/s: (20 * 1 + 30 * 1^2) / 2 (paper damping)


@pytest.fixture(scope="module")
def p1(paper_vehicle):
    return paper_vehicle.thruster_params.take(0)


def test_operating_points(paper_vehicle):
    ops = operating_points(paper_vehicle)
    # hover: 1 % of W = 390 kg * 9.8 m/s^2 = 3822 N, over T5 and T6 -> 19.11 N each.
    assert_allclose(ops["hover"], 0.01 * 390 * 9.8 / 2, rtol=1e-12)
    # cruise: surge damping at 1 m/s, -Xu - Xuu = 20 + 30 = 50 N over T1 and T2.
    assert_allclose(ops["cruise"], CRUISE, rtol=1e-12)


def test_cascade_gain_matches_impulse_response():
    # Two cascaded y += alpha (u - y): sum of the squared impulse response, numerically.
    alpha = 1 / 3
    u = np.zeros(400)
    u[0] = 1.0
    y1 = y2 = 0.0
    h = []
    for x in u:
        y1 += alpha * (x - y1)
        y2 += alpha * (y1 - y2)
        h.append(y2)
    assert_allclose(cascade_gain(alpha), math.sqrt(np.sum(np.square(h))), rtol=1e-10)


def test_rotor_step_reaches_steady_speed(p1):
    coef = ThrusterCondition.nominal(1).rotor_coefficients(p1)
    n = rotor_step(np.zeros(1), np.full(1, 24.0), coef, 2.0)  # 40 time constants
    assert_allclose(n, steady_speed(24.0, p1), rtol=1e-10)


def test_voltage_model_residual_is_zero_without_fault_or_noise(p1):
    # The detector's model and the plant are the same equations solved independently
    # (closed form, and RK4 at 2.5 ms): the residual is integration error only, < 1e-4 A.
    run, _ = simulate_evaluation_run(p1, None, thrust=CRUISE, seeds=[0], variation=0.3)
    det = CurrentFaultDetector(p1, 1, DetectorSettings(), record=True)
    det.reset()
    for k in range(1, run.t.size):
        det.update(run.t[k], run.V[k], run.current[k], run.n[k])
    assert np.max(np.abs(np.array(det.history["r_V"]))) < 1e-4
    assert np.max(np.abs(np.array(det.history["r_E"]))) < 1e-9


def test_total_loss_detected_within_stated_delay(p1):
    # Dead drive at cruise (5.29 A -> 0): the filtered residual (two first-order filters,
    # 0.2 s each, 10 Hz) crosses the band 5 sd + 15 % of |i_V| two samples after the fault,
    # then the 0.5 s hold: 0.7 s. Stated: every one of 100 seeds within 1.0 s, and the kind
    # isolated as "dead".
    s = evaluate_detector(p1, "dead", thrust=CRUISE, seeds=range(100), variation=0.1)
    assert s.detected == 100 and s.false_alarms == 0
    assert s.max_delay <= 1.0
    assert s.isolated == 100


@pytest.mark.parametrize("variation, spread", [(0.1, 0.0), (0.3, 0.03)])
def test_no_false_alarm_over_stated_noise_and_duration(p1, variation, spread):
    # Stated: current noise 0.1 A, speed noise 0.02 rps, 100 seeds x 120 s = 3.3 h of 10 Hz
    # samples at cruise with a 10 % (30 %) 0.1 Hz voltage variation, and with a 3 %
    # standard deviation of plant Qnn and Ra against the model in the second case: no false
    # alarm. (5 sd thresholds: a filtered sample exceeds one with probability 6e-7.)
    s = evaluate_detector(p1, None, thrust=CRUISE, seeds=range(100), variation=variation,
                          param_spread=spread, t_fault=0.0, window=120.0)
    assert s.false_alarms == 0


def test_false_alarms_appear_when_the_band_ignores_model_error(p1):
    # Sanity of the false-alarm count: with no relative band and a 10 % model error, the
    # detector trips in most fault-free runs.
    s = evaluate_detector(p1, None, thrust=CRUISE, seeds=range(40), param_spread=0.1,
                          settings=DetectorSettings(relative=0.0), t_fault=0.0, window=20.0)
    assert s.false_alarms >= 20


@pytest.mark.parametrize("kind, options", [
    ("dead", {}), ("lost_propeller", {}), ("jammed", {}), ("fouled", {}),
    ("damaged_propeller", {"effectiveness": 0.5}), ("flooded", {"resistance_scale": 0.5}),
    ("flooded", {"resistance_scale": 2.0}),
])
def test_isolation_with_speed(p1, kind, options):
    # With current and speed measured every kind is told apart (at cruise, 30 seeds).
    s = evaluate_detector(p1, kind, options, thrust=CRUISE, seeds=range(30), variation=0.1)
    assert s.detected == 30 and s.false_alarms == 0
    assert s.isolated == 30
    assert s.max_delay <= 3.0


@pytest.mark.parametrize("kind, group", [
    ("dead", ("dead", "lost_propeller")), ("lost_propeller", ("dead", "lost_propeller")),
    ("jammed", ("jammed",)), ("fouled", ("fouled", "flooded")),
    ("damaged_propeller", ("damaged_propeller", "flooded")),
])
def test_isolation_with_current_only_gives_groups(p1, kind, group):
    settings = DetectorSettings(sensors="current")
    run, _ = simulate_evaluation_run(p1, kind, {"effectiveness": 0.5} if kind ==
                                     "damaged_propeller" else {}, thrust=CRUISE, seeds=range(10))
    for d in run_detector(run, p1, settings, seeds=range(10)):
        assert d is not None
        assert d.candidates == group


def test_damaged_propeller_effectiveness_estimated(p1):
    # The load ratio i / (Qnn n^2 / Km) estimates the remaining share of the blades (both
    # thrust and torque scale with it): e = 0.5 estimated within 0.05 at cruise.
    run, _ = simulate_evaluation_run(p1, "damaged_propeller", {"effectiveness": 0.5},
                                     thrust=CRUISE, seeds=range(10))
    for d in run_detector(run, p1, DetectorSettings(), seeds=range(10)):
        assert d.kind == "damaged_propeller"
        assert d.estimates["effectiveness"] == pytest.approx(0.5, abs=0.05)


@pytest.mark.parametrize("kind", ["total", "partial"])
def test_thrust_only_faults_are_never_detected(p1, kind):
    s = evaluate_detector(p1, kind, thrust=CRUISE, seeds=range(20))
    assert s.detected == 0 and s.missed == 20


def test_same_seed_same_detection(p1):
    a = evaluate_detector(p1, "damaged_propeller", {"effectiveness": 0.8}, thrust=10.0,
                          seeds=[3, 4, 5], variation=0.1)
    b = evaluate_detector(p1, "damaged_propeller", {"effectiveness": 0.8}, thrust=10.0,
                          seeds=[3, 4, 5], variation=0.1)
    assert_allclose(a.delays, b.delays)
    n1 = SensorNoise(seed=7)
    first = n1.apply(np.zeros(6), np.zeros(6))
    n1.reset()
    assert_allclose(n1.apply(np.zeros(6), np.zeros(6))[0], first[0])


def test_non_latching_detector_clears(p1):
    # PX4's behaviour: the declaration clears once the residual is back in band.
    det = CurrentFaultDetector(p1, 1, DetectorSettings(latch=False, sensors="current"))
    det.reset()
    V = 8.3
    n_ss = float(steady_speed(V, p1))
    i_ss = float(armature_current(n_ss, V, p1))
    t = 0.0
    for k in range(30):  # settle the model (rotor and filters)
        t += 0.1
        det.update(t, [V], [i_ss if k > 10 else float(armature_current(0, V, p1))])
    for _ in range(20):  # current gone for 2 s
        t += 0.1
        det.update(t, [V], [0.0])
    assert det.declared[0]
    for _ in range(20):  # back to normal
        t += 0.1
        det.update(t, [V], [i_ss])
    assert not det.declared[0]


def test_health_policy(p1, paper_vehicle):
    run, _ = simulate_evaluation_run(p1, "damaged_propeller", {"effectiveness": 0.5},
                                     thrust=CRUISE, seeds=range(6))
    for policy, expect in (("exclude", 0.0), ("estimate", 0.5)):
        det = CurrentFaultDetector(p1, 6, DetectorSettings(policy=policy))
        det.reset()
        for k in range(1, run.t.size):
            det.update(run.t[k], run.V[k], run.current[k], run.n[k])
        h = det.health(paper_vehicle)
        assert_allclose(h.effectiveness, expect, atol=0.05)


@pytest.mark.parametrize("kwargs, match", [
    ({"sensors": "speed"}, "sensors"),
    ({"policy": "guess"}, "policy"),
    ({"filter_time": 0.0}, "filter_time"),
    ({"hold_time": -1.0}, "hold_time"),
    ({"k_sigma": float("nan")}, "k_sigma"),
])
def test_bad_settings(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        DetectorSettings(**kwargs)


def test_bad_updates(p1):
    det = CurrentFaultDetector(p1, 1)
    det.reset(0.0)
    with pytest.raises(InputError, match="no speed"):
        det.update(0.1, [1.0], [0.0])
    det.update(0.1, [1.0], [0.0], [0.0])
    with pytest.raises(InputError, match="not after"):
        det.update(0.1, [1.0], [0.0], [0.0])
    with pytest.raises(InputError, match="sigma_current"):
        SensorNoise(sigma_current=-1)


@pytest.mark.parametrize("n0, V", [(0.0, 24.0), (10.0, -24.0), (3.0, 8.0)])
def test_rotor_step_matches_closed_form(p1, n0, V):
    # RK4 at 5 ms against the exact held-voltage solution (auvctl.thruster.rotor_speed_zoh)
    # over one 0.1 s control interval, including a reversal: relative error < 1e-6 (measured
    # 3e-7 at worst; the docstring's claim).
    coef = ThrusterCondition.nominal(1).rotor_coefficients(p1)
    x = rotor_step(np.array([n0]), np.array([V]), coef, 0.1, max_step=0.005)
    exact = rotor_speed_zoh([n0], [V], [0.1], *coef)[:, -1]
    assert_allclose(x, exact, rtol=1e-6)
