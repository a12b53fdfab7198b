"""Tests of auvctl.health.ThrusterHealth."""

import numpy as np
import pytest

from auvctl import InputError, ParameterError, load_vehicle
from auvctl.health import ThrusterHealth


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("paper-auv")


def test_healthy_state(vehicle):
    h = ThrusterHealth.healthy(vehicle)
    np.testing.assert_array_equal(h.effectiveness, np.ones(6))
    # 24 V is the paper's supply limit (paper Eq. 13).
    np.testing.assert_array_equal(h.V_limit, np.full(6, 24.0))
    assert not h.failed.any()
    assert h.working.all()
    assert h.describe() == "healthy"


def test_failed_and_partial_faults(vehicle):
    h = ThrusterHealth.healthy(vehicle).with_failed([3]).with_fault(0, effectiveness=0.5)
    assert h.failed.tolist() == [False, False, False, True, False, False]
    assert h.describe(vehicle.thruster_names) == "T1 at 50 % effectiveness; T4 failed"
    # A drive that can apply no voltage delivers no thrust: failed as well.
    h2 = h.with_fault(4, V_limit=0.0)
    assert h2.failed[4]
    h3 = h.with_fault(2, V_limit=12.0)
    assert h3.describe(V_max=24.0) == ("T1 at 50 % effectiveness; T3 limited to 12 V; "
                                       "T4 failed")


def test_from_failed_uses_names_and_one_based_numbers(vehicle):
    a = ThrusterHealth.from_failed(vehicle, ["T1", 4])
    assert a.failed.tolist() == [True, False, False, True, False, False]
    with pytest.raises(ParameterError, match="has no thruster 7"):
        ThrusterHealth.from_failed(vehicle, [7])


def test_immutable_and_hashable(vehicle):
    h = ThrusterHealth.healthy(vehicle)
    with pytest.raises(ValueError, match="read-only"):
        h.effectiveness[0] = 0.0
    g = ThrusterHealth(np.ones(6), np.full(6, 24.0))
    assert g == h and hash(g) == hash(h)
    assert h.with_failed([0]) != h


@pytest.mark.parametrize(
    ("eff", "V", "match"),
    [
        (np.ones(5), np.full(6, 24.0), "effectiveness has 5 elements but V_limit has 6"),
        ([1, 1, 1, 1, 1, 1.5], np.full(6, 24.0), r"T6 is 1.5; expected a value in \[0, 1\]"),
        ([1, 1, -0.1, 1, 1, 1], np.full(6, 24.0), "T3 is -0.1"),
        (np.ones(6), [24, 24, 24, -1, 24, 24], "T4 is -1 V; expected a non-negative"),
        ([1, 1, np.nan, 1, 1, 1], np.full(6, 24.0), "expected finite values"),
        (np.ones((2, 3)), np.full(6, 24.0), "expected a 1-D array"),
    ],
)
def test_invalid_health_is_input_error(eff, V, match):
    with pytest.raises(InputError, match=match):
        ThrusterHealth(eff, V)


def test_index_out_of_range(vehicle):
    with pytest.raises(InputError, match="0-based index 0..5"):
        ThrusterHealth.healthy(vehicle).with_failed([6])
