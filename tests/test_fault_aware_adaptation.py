"""The fault-aware guidance's adaptation of its planned turn, and its rest heading on a
model without linear yaw damping (unit checks on the guidance alone; the closed-loop
numbers are in docs/benchmarks/ftc_robustness.rst)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvctl.guidance.fault_aware import ADAPTATION_DEADZONE, FaultAwareGuidance
from auvctl.health import ThrusterHealth
from auvctl.scenario import load_scenario


def fly_beside_the_path(g, vehicle, health, offset, t0=205.0, t1=225.0, dt=0.1):
    """Call the guidance as the loop does, the vehicle held ``offset`` [m] to starboard of
    the reference point (on the diagonal leg of Case 2's path, at rest in the water), and
    return the plan's rates seen."""
    g.reset(vehicle, 0.0)
    rates = []
    for t in np.arange(t0, t1, dt):
        ref = g.path.eta_ref(t)
        chi = g.leg_course(t)
        eta = np.array(ref, dtype=float)
        eta[0] += -math.sin(chi) * offset
        eta[1] += math.cos(chi) * offset
        g.reference(float(t), eta, np.zeros(6), health)
        rates.append(g._r_cmd)
    return np.array(rates)


@pytest.fixture(scope="module")
def case2():
    sc = load_scenario("paper-case2-ftc")
    return sc, ThrusterHealth.healthy(sc.vehicle).with_failed([0, 3])


def test_inside_the_dead_zone_the_plan_is_the_models(case2):
    sc, health = case2
    g = FaultAwareGuidance(sc.path, sc.vehicle, turn_adaptation_gain=60.0)
    fly_beside_the_path(g, sc.vehicle, health, 0.9 * ADAPTATION_DEADZONE)
    assert g._turn_gain == 1.0  # exactly: the model exact keeps Case 2 the same run


def test_outside_it_the_factor_moves_against_error_times_turn_rate(case2):
    sc, health = case2
    for offset in (0.3, -0.3):
        g = FaultAwareGuidance(sc.path, sc.vehicle, turn_adaptation_gain=60.0)
        rates = fly_beside_the_path(g, sc.vehicle, health, offset)
        turning = float(np.sum(rates))  # the plan turns one way after the fault
        assert abs(turning) > 0
        # k_dot = -gamma (y - dead zone) r_p: the sign of -offset * turn
        assert np.sign(g._turn_gain - 1.0) == -np.sign(offset * turning), offset
        assert 0.5 <= g._turn_gain <= 2.0
    off = FaultAwareGuidance(sc.path, sc.vehicle)  # off by default
    fly_beside_the_path(off, sc.vehicle, health, 0.3)
    assert off._turn_gain == 1.0


def test_without_linear_yaw_damping_the_rest_command_holds_and_is_finite():
    # The BlueROV2's yaw damping is purely quadratic: no conserved J at rest, so the
    # command holds (it used to divide by d_r = 0 and stop the run).
    sc = load_scenario("bluerov2-mission")
    g = FaultAwareGuidance(sc.path, sc.vehicle)
    health = ThrusterHealth.healthy(sc.vehicle).with_failed([0, 1])
    g.reset(sc.vehicle, 0.0)
    t_rest = float(sc.path.arrival_times[-2]) + 1.0  # on the last (vertical) leg
    assert g.leg_course(t_rest) is None
    eta = np.array(sc.path.eta_ref(t_rest), dtype=float) + [0.05, -0.04, 0, 0, 0, 0.1]
    first = g.reference(t_rest, eta, np.zeros(6), health)
    later = g.reference(t_rest + 5.0, eta + [0.02, 0, 0, 0, 0, 0.2], np.zeros(6), health)
    assert np.all(np.isfinite(first)) and np.all(np.isfinite(later))
    assert later[5] == first[5]
