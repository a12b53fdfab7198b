"""Guidance: a reference moving along waypoints at constant speed, with holds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl.exceptions import ParameterError
from auvctl.guidance import PAPER_WAYPOINTS, WaypointPath


def test_paper_path_length_and_timing():
    path = WaypointPath(PAPER_WAYPOINTS, speed=0.06)
    # 5 + 5 + sqrt(5^2 + 3^2) + 2 + 5 + 5 m (paper Fig. 7), by hand.
    assert_allclose(path.length, 22.0 + math.sqrt(34.0), rtol=1e-14)
    assert_allclose(path.duration, path.length / 0.06, rtol=1e-14)
    # Arrival at each waypoint after its cumulative length / speed.
    cum = np.concatenate([[0.0], np.cumsum([5, 5, math.sqrt(34), 2, 5, 5])])
    assert_allclose(path.arrival_times, cum / 0.06, rtol=1e-13)
    for t_arr, wp in zip(path.arrival_times, PAPER_WAYPOINTS, strict=True):
        assert_allclose(path.position(t_arr), wp, atol=1e-12)


def test_reference_moves_at_constant_speed_on_each_leg():
    path = WaypointPath(PAPER_WAYPOINTS, speed=0.06)
    t = np.linspace(0.0, path.end_time, 20001)
    pos = path.position(t)
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(t)
    # Away from the corners (where a difference straddles two legs) the speed is exact.
    corners = np.any(np.abs(t[:-1, None] - path.arrival_times[None, :]) < 0.1, axis=1)
    assert_allclose(speed[~corners], 0.06, rtol=1e-9)
    # The analytic velocity matches the finite difference, and points along each leg.
    mid = 0.5 * (t[:-1] + t[1:])
    fd = np.diff(pos, axis=0) / np.diff(t)[:, None]
    assert_allclose(path.velocity(mid)[~corners], fd[~corners], atol=1e-9)


def test_holds_keep_the_reference_at_the_waypoint():
    wp = [[0, 0, 0], [1, 0, 0], [1, 2, 0]]
    path = WaypointPath(wp, speed=0.5, holds=[3.0, 4.0, 5.0])
    # Hold 3 s at the start, 2 s to the second waypoint, hold 4 s, 4 s to the third, hold 5 s.
    assert_allclose(path.arrival_times, [0.0, 5.0, 13.0])
    assert path.duration == pytest.approx(18.0)
    assert_allclose(path.position(np.array([0.0, 2.9])), [[0, 0, 0], [0, 0, 0]])
    assert_allclose(path.position(4.0), [0.5, 0, 0], atol=1e-12)
    assert_allclose(path.position(np.array([5.0, 7.0, 9.0])), [[1, 0, 0]] * 3, atol=1e-12)
    assert_allclose(path.position(11.0), [1, 1, 0], atol=1e-12)
    assert_allclose(path.velocity(8.0), [0, 0, 0])
    assert_allclose(path.velocity(10.0), [0, 0.5, 0])
    assert_allclose(path.position(100.0), [1, 2, 0])


def test_before_start_after_end_and_station_keeping():
    path = WaypointPath([[1, 2, 3], [1, 2, 4]], speed=1.0, start_time=10.0)
    assert_allclose(path.position(0.0), [1, 2, 3])
    assert_allclose(path.position(10.5), [1, 2, 3.5])
    assert_allclose(path.position(1e6), [1, 2, 4])
    still = WaypointPath([[4, 5, 6]], speed=0.1)
    assert still.length == 0.0
    assert_allclose(still.position(np.array([0.0, 50.0])), [[4, 5, 6], [4, 5, 6]])


def test_duplicate_waypoints_take_no_time():
    path = WaypointPath([[0, 0, 0], [0, 0, 0], [2, 0, 0]], speed=1.0)
    assert_allclose(path.arrival_times, [0.0, 0.0, 2.0])
    assert_allclose(path.position(1.0), [1, 0, 0])


def test_eta_ref_layout():
    path = WaypointPath(PAPER_WAYPOINTS, speed=0.06, heading=0.3)
    e = path.eta_ref(np.array([0.0, 50.0]))
    assert e.shape == (2, 6)
    assert_allclose(e[:, 3:], [[0, 0, 0.3], [0, 0, 0.3]])   # roll, pitch 0; heading constant
    assert_allclose(path.eta_ref(50.0), e[1])


@pytest.mark.parametrize("kwargs, text", [
    ({"waypoints": [], "speed": 1.0}, "empty"),
    ({"waypoints": [[0, 0]], "speed": 1.0}, "shape"),
    ({"waypoints": [[0, 0, float("nan")]], "speed": 1.0}, "finite"),
    ({"waypoints": [[0, 0, 0]], "speed": 0.0}, "positive speed"),
    ({"waypoints": [[0, 0, 0]], "speed": float("nan")}, "positive speed"),
    ({"waypoints": [[0, 0, 0], [1, 0, 0]], "speed": 1.0, "holds": [1.0]}, "one hold time"),
    ({"waypoints": [[0, 0, 0]], "speed": 1.0, "holds": [-1.0]}, "non-negative"),
    ({"waypoints": [[0, 0, 0]], "speed": 1.0, "heading": float("inf")}, "heading"),
])
def test_bad_paths_are_rejected(kwargs, text):
    with pytest.raises(ParameterError, match=text):
        WaypointPath(**kwargs)


def test_cross_track_is_the_distance_to_the_polyline():
    from auvctl.guidance import distance_to_polyline

    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 5.0], [-5.0, 0.0, 5.0]])
    pts = np.array([
        [0.3, 0.4, 2.0],     # beside the first (vertical) leg: sqrt(0.3^2 + 0.4^2) = 0.5
        [-2.0, 0.0, 5.0],    # on the second leg: 0
        [-6.0, 0.0, 5.0],    # 1 m past the last waypoint: 1
        [0.0, 0.0, -2.0],    # 2 m above the first waypoint: 2
        [-1.0, 1.0, 4.0],    # nearest the second leg at (-1, 0, 5): sqrt(1 + 1) = 1.414
    ])
    np.testing.assert_allclose(distance_to_polyline(pts, wp),
                               [0.5, 0.0, 1.0, 2.0, np.sqrt(2.0)], atol=1e-12)
    # A zero-length leg (a duplicate waypoint) and a single waypoint are allowed.
    wp2 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(distance_to_polyline([[0.5, 2.0, 0.0]], wp2), [2.0])
    np.testing.assert_allclose(distance_to_polyline([[3.0, 4.0, 0.0]], wp[:1]), [5.0])
    # A lagging point on the path has zero cross-track error whatever the reference does.
    path = WaypointPath(wp, speed=0.1)
    np.testing.assert_allclose(path.cross_track(path.position([0.0, 10.0, 60.0, 90.0])), 0.0,
                               atol=1e-12)
