"""The BlueROV2 Heavy on identified T200 thrusters (bluerov2-heavy-t200), commanded in PWM.

Checked against independent code paths: the identification's own steady-state model
(:func:`auvctl.identification.bench_curve`, :func:`thrust_to_pwm`, :func:`thrust_limits`)
for the closed-loop plant's equations, and ``solve_ivp`` on the plain right-hand side for
the compiled loop's exact rotor solution with per-direction coefficients and friction.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from auvctl.exceptions import InputError, ParameterError
from auvctl.faults import ThrusterCondition
from auvctl.identification import (
    bench_curve,
    duty_cycle,
    load_thruster_model,
    thrust_limits,
    thrust_to_pwm,
)
from auvctl.params import load_vehicle, parse_vehicle
from auvctl.rotor import rotor_speed_dir
from auvctl.scenario import load_scenario
from auvctl.simulation.plant import Plant

SUPPLY = 16.0


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("bluerov2-heavy-t200")


@pytest.fixture(scope="module")
def model():
    return load_thruster_model("t200")


def test_bounds_are_the_identified_limits_at_16_V(vehicle, model):
    lo, hi = vehicle.thrust_bounds()
    T_min, T_max = thrust_limits(model, SUPPLY)
    # Two code paths (thruster.thrust_bounds on ThrusterParams vs the identification's
    # steady_state): the same closed forms, so to round-off (1e-12 relative).
    np.testing.assert_allclose(lo, T_min, rtol=1e-12)
    np.testing.assert_allclose(hi, T_max, rtol=1e-12)
    assert 50.0 < hi[0] < 53.0 and -41.0 < lo[0] < -38.0  # ~5.2 and ~4.0 kgf at 16 V


def test_held_pwm_settles_to_the_bench_curve_thrust(vehicle, model):
    """The closed loop's plant (kernel primitives: rotor_speed_dir, directional thrust) held
    at a PWM command for 20 s equals the identification's bench curve at that command."""
    plant = Plant(vehicle, ThrusterCondition.nominal(vehicle.n_thrusters))
    pwm = np.array([1100.0, 1200.0, 1380.0, 1480.0, 1520.0, 1620.0, 1750.0, 1900.0])
    V = duty_cycle(model.esc, pwm) * SUPPLY  # what the ESC applies: duty x supply
    n = np.array([rotor_speed_dir(0.0, V[i], 20.0, plant.a[i], plant.b[i], plant.c[i],
                                  plant.c_neg[i]) for i in range(8)])
    thrust = plant.thrust(n)
    expected = bench_curve(model, SUPPLY, pwm)
    # 20 s is > 25 rest time constants (0.73 s), so the transient is below 1e-12; the
    # remaining difference is round-off of two forms of the same root (1e-9 relative).
    np.testing.assert_allclose(thrust, expected.thrust_N, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(n, expected.speed_rps, rtol=1e-9, atol=1e-12)
    assert thrust[3] == 0.0 and thrust[4] == 0.0  # inside the dead band: no thrust


def test_allocator_voltage_map_is_the_identified_inverse(vehicle, model):
    """Thrust -> voltage of the allocation setup (compiled cubic map) -> PWM equals the
    identification's thrust_to_pwm (its own Newton solve and duty inversion)."""
    from auvctl.allocation import make_allocator
    from auvctl.health import ThrusterHealth

    setup = make_allocator("pinv", vehicle).setup(ThrusterHealth.healthy(vehicle))
    T = np.array([-39.0, -10.0, -0.5, 0.0, 1e-3, 2.0, 25.0, 51.0])
    pwm = vehicle.pwm_commands(setup.voltage(T))
    # Both invert the same steady state; Newton's stop (1e-14) and round-off: 1e-9 us.
    np.testing.assert_allclose(pwm, thrust_to_pwm(model, T, SUPPLY), atol=1e-9)
    assert pwm[3] == 1500.0
    # A tiny thrust needs the rotor just past the dead band, where it starts.
    assert model.esc.neutral_us + model.esc.dead_band_fwd_us < pwm[4] < 1527.0


def test_compiled_loop_matches_solve_ivp_on_the_t200_vehicle():
    """The exact held-voltage rotor (per-direction torque, friction, cubic thrust) against
    RK45 on the plain right-hand side, a short stretch of the mission with reversals."""
    from dataclasses import replace

    sc = replace(load_scenario("bluerov2-t200-mission"), duration=8.0)
    fast = sc.run()
    ref = replace(sc, options=replace(sc.options, integrator="solve_ivp")).run()
    # solve_ivp's rtol 1e-9 default of the reference path over 8 s: 1e-6 m and 1e-4 N.
    np.testing.assert_allclose(fast.eta, ref.eta, atol=1e-6)
    np.testing.assert_allclose(fast.thrust, ref.thrust, atol=1e-4)
    assert np.any(fast.thrust < 0) and np.any(fast.thrust > 0)


def test_mission_records_pwm_commands(tmp_path):
    from dataclasses import replace

    sc = replace(load_scenario("bluerov2-t200-mission"), duration=5.0)
    r = sc.run()
    v = sc.vehicle
    assert r.pwm.shape == r.voltage.shape
    np.testing.assert_allclose(
        r.pwm, thrust_to_pwm(v.thruster_model, r.thrust_command, v.supply_V), atol=1e-6)
    assert np.all((r.pwm >= 1100.0) & (r.pwm <= 1900.0))
    cols = r.columns()
    assert "PWM_T1_us" in cols
    stem = tmp_path / "run"
    r.save(stem)
    back = type(r).load(stem)
    np.testing.assert_array_equal(back.pwm, r.pwm)
    # A voltage-driven vehicle's run has none.
    assert replace(load_scenario("paper-case1"), duration=1.0).run().pwm.shape[0] == 0


def test_symmetric_vehicle_refuses_pwm():
    with pytest.raises(InputError, match="ESC model"):
        load_vehicle("bluerov2-heavy").pwm_commands([0.0] * 8)


def _t200_doc(**thruster_model):
    import tomllib

    from auvctl.config import resolve_file

    doc = tomllib.loads(resolve_file("vehicles", "bluerov2-heavy-t200").read_text())
    doc["thruster_model"].update(thruster_model)
    return doc


def test_supply_outside_the_fitted_range_is_refused():
    with pytest.raises(ParameterError, match="supply_V.*10 to 20 V"):
        parse_vehicle(_t200_doc(supply_V=24.0), "x.toml")
    v = parse_vehicle(_t200_doc(supply_V=12.0), "x.toml")
    lo, hi = v.thrust_bounds()
    np.testing.assert_allclose((lo[0], hi[0]), thrust_limits(load_thruster_model("t200"), 12.0),
                               rtol=1e-12)


def test_identified_file_takes_no_motor_keys():
    with pytest.raises(ParameterError, match="Ra"):
        parse_vehicle(_t200_doc(Ra=0.1), "x.toml")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "auvctl", *args], capture_output=True,
                          text=True, timeout=300)


def test_allocate_units_pwm_cli():
    out = _cli("allocate", "--vehicle", "bluerov2-heavy-t200", "--tau", "20", "0", "-10",
               "0", "0", "1", "--method", "pinv", "--units", "pwm", "--json", "--repeat", "0")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)["results"][0]
    model = load_thruster_model("t200")
    np.testing.assert_allclose(res["pwm_us"], thrust_to_pwm(model, res["thrust_N"], SUPPLY),
                               atol=1e-6)
    bad = _cli("allocate", "--vehicle", "bluerov2-heavy", "--tau", "1", "0", "0", "0", "0",
               "0", "--units", "pwm")
    assert bad.returncode != 0
    assert bad.stderr.strip().count("\n") == 0 and "no ESC model" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_time_constant_counts_friction_and_direction(vehicle):
    """The small-signal lag of the identified rotor (auvctl.linear's thruster lag) against a
    finite difference of the rotor's own right-hand side (thruster_rhs)."""
    from auvctl.thruster import steady_speed, thruster_rhs, time_constant

    p = vehicle.thruster_params.take(0)
    for V0 in (0.0, 9.0, -9.0, 16.0, -16.0):
        n0 = float(steady_speed(V0, p))
        # Central difference: exact for the quadratic law away from 0; at n0 = 0 the kink of
        # |n| n adds c h / b ~ 1e-8 relative; round-off (|a V| 1e-16 / h) ~ 1e-8.
        h = 1e-7 * max(1.0, abs(n0))
        slope = (thruster_rhs(0.0, n0 + h, V0, p) - thruster_rhs(0.0, n0 - h, V0, p)) / (2 * h)
        np.testing.assert_allclose(time_constant(n0, p), -1.0 / float(slope), rtol=1e-7)


def test_thruster_linearization_analytic_matches_nlsys(vehicle):
    """The closed-form small-signal model of an identified thruster (per-direction torque
    and thrust, cubic term, friction) against python-control's numerical linearisation."""
    from auvctl.linear import linearize_thruster

    p = vehicle.thruster_params.take(0)
    for V0 in (9.0, -9.0, 16.0, -16.0):
        exact = linearize_thruster(p, V0, method="analytic")
        numeric = linearize_thruster(p, V0, method="nlsys")
        # control.linearize's forward differences (step 1e-6): about 1e-6 relative.
        np.testing.assert_allclose([exact.a, exact.b, exact.c_T],
                                   [numeric.a, numeric.b, numeric.c_T], rtol=1e-5)


def test_detector_predicts_the_identified_supply_current(vehicle, model):
    """The detector's expected current for an ESC-driven thruster at steady state equals
    the identification's supply-current prediction (bench_curve) at that command."""
    from auvctl.detection import CurrentFaultDetector
    from auvctl.thruster import armature_current, steady_speed

    det = CurrentFaultDetector(vehicle.thruster_params, 8, esc=model, supply_V=SUPPLY)
    pwm = np.array([1100.0, 1250.0, 1400.0, 1500.0, 1540.0, 1650.0, 1800.0, 1900.0])
    V = duty_cycle(model.esc, pwm) * SUPPLY
    n = steady_speed(V, vehicle.thruster_params)
    i_s = det.expected(V, armature_current(n, V, vehicle.thruster_params))
    # Same closed forms on two paths (steady_speed vs the identification's quadratic root).
    np.testing.assert_allclose(i_s, bench_curve(model, SUPPLY, pwm).current_A, rtol=1e-9)


def test_supply_current_detection_on_the_t200_vehicle():
    """Closed loop, the allocator's health from the current-based detector on supply
    currents (noise 0.02 A, seed 1): no false alarm in a fault-free run; a jammed or dead
    T1 is declared (and only T1) within 1.5 s (two 0.2 s filters + 0.5 s hold + margin)."""
    from auvctl.detection import DetectorHealthEstimator, DetectorSettings, SensorNoise
    from auvctl.faults import FaultSchedule, ThrusterFault
    from auvctl.guidance import WaypointPath
    from auvctl.simulation import simulate

    sc = load_scenario("bluerov2-t200-mission")
    # A 0.3 m/s surge leg: the horizontal thrusters near 1.5 N, duty about 0.06.
    path = WaypointPath(np.array([[0.0, 0.0, 1.0], [10.0, 0.0, 1.0]]), speed=0.3)
    for kind in (None, "jammed", "dead"):
        det = DetectorHealthEstimator(
            settings=DetectorSettings(sensors="current", sigma_current=0.02),
            noise=SensorNoise(0.02, 0.02, seed=1))
        faults = FaultSchedule(() if kind is None else (ThrusterFault(0, 20.0, kind),))
        simulate(sc.vehicle, path, sc.make_allocator(), duration=24.0, gains=sc.gains,
                 faults=faults, health_estimator=det, options=sc.options)
        found = [(d.thruster, d.time) for d in det.detections]
        if kind is None:
            assert found == []
        else:
            assert len(found) == 1 and found[0][0] == 0, (kind, found)
            assert 20.0 < found[0][1] <= 21.5, (kind, found)


def test_pwm_to_thrust_refuses_commands_outside_the_esc_range(vehicle, model):
    np.testing.assert_allclose(vehicle.pwm_to_thrust([1100.0, 1500.0, 1900.0]),
                               [*thrust_limits(model, SUPPLY)[:1], 0.0,
                                thrust_limits(model, SUPPLY)[1]], rtol=1e-12)
    for bad in (1050.0, 1950.0, float("nan")):
        with pytest.raises(InputError, match="expected 1100 to 1900 us"):
            vehicle.pwm_to_thrust([1500.0, bad])
    with pytest.raises(InputError, match="ESC model"):
        load_vehicle("paper-auv").pwm_to_thrust([1500.0])
