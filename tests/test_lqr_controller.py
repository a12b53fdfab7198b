"""A controller of the user's own (an LQR on auvctl's linear model) through scenario.run()."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

from auvctl.faults import FaultSchedule
from auvctl.kinematics import wrap_angle
from auvctl.linear import linearize_vehicle
from auvctl.scenario import load_scenario


class LQR:
    """``tau_d = -K [eta - eta_ref; nu]`` with roll and roll rate not fed back."""

    def __init__(self, K):
        self.K = K
        self.resets = 0

    def reset(self, vehicle, t0):
        self.resets += 1

    def force(self, t, eta, nu, eta_ref):
        e = np.asarray(eta, float) - eta_ref
        e[3:] = wrap_angle(e[3:])
        x = np.concatenate([e, nu])
        x[[3, 9]] = 0.0
        return -self.K @ x


@pytest.fixture(scope="module")
def gain(paper_vehicle):
    # Bryson's rule as in the gallery example: 0.1 m, 0.05 rad, 0.1 m/s (rad/s); 40 N, 25 N m.
    q = np.array([0.1, 0.1, 0.1, np.inf, 0.05, 0.05, 0.1, 0.1, 0.1, np.inf, 0.1, 0.1])
    r = np.array([40.0, 40.0, 40.0, 25.0, 25.0, 25.0])
    sys = linearize_vehicle(paper_vehicle).sys
    sys_d = ct.sample_system(ct.ss(sys.A, sys.B, np.eye(12), 0), 0.1, method="zoh")
    K, _, poles = ct.dlqr(sys_d, np.diag(1 / q**2), np.diag(1 / r**2))
    # Every designed pole inside the unit circle (roll's open-loop pair included: stable).
    assert np.abs(poles).max() < 1.0
    return np.asarray(K)


def test_lqr_tracks_the_path_with_t4_failed(gain):
    case2 = load_scenario("paper-case2")
    t4_only = dataclasses.replace(case2, faults=FaultSchedule(case2.faults.faults[:1]))
    ctrl = LQR(gain)
    res = t4_only.run(controller=ctrl)
    assert ctrl.resets == 1
    m = res.metrics()
    # Measured 0.111, 0.137, 0.138 m (the paper's law: 0.123, 0.146, 0.146 m on the same
    # run); 0.2 m is the bound a tracking failure would break by metres.
    assert max(m["max_abs_error_m"].values()) < 0.2
    assert m["saturated_time_s"] == 0.0
    assert m["final_position_error_m"] < 0.01
    assert res.metadata["controller"] == "LQR" and "gains" not in res.metadata
    # The failed thruster gives nothing after its fault at 100 s.
    assert np.all(res.thrust[res.t > 100.0, 3] == 0.0)
