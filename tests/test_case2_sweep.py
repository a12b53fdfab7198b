"""The Case 2 sweep as a grid: the setting grid of campaign files, the stepping reference,
the error from the path, and the study on a tiny grid."""

from __future__ import annotations

import numpy as np
import pytest

from auvctl.campaign import parse_campaign
from auvctl.envelopes import compare_to_envelope, load_paper_envelopes, path_error
from auvctl.exceptions import ParameterError
from auvctl.guidance import WaypointPath, distance_to_polyline, make_guidance
from auvctl.guidance.stepping import WaypointSteps
from auvctl.health import ThrusterHealth
from auvctl.scenario import load_scenario

BASE = {"name": "g", "scenario": "paper-case2", "faults": {"sets": [["T4"]],
                                                          "times": [100.0]}}


def test_setting_axes_expand_to_every_combination():
    doc = {**BASE, "axes": {"setting_axes": [
        [{"label": "a", "set": []}, {"label": "b", "set": ["controller.v_max=0.1"]}],
        [{"label": "c", "set": ["controller.w_max=0.05"]}, {"label": "d", "set": []}]]}}
    camp = parse_campaign(doc)
    labels = [r.inputs["setting"] for r in camp.runs]
    assert labels == ["a, c", "a, d", "b, c", "b, d"]
    sets = {r.inputs["setting"]: r.inputs["set"] for r in camp.runs}
    assert sets["b, c"] == ["controller.v_max=0.1", "controller.w_max=0.05"]
    bc = next(r for r in camp.runs if r.inputs["setting"] == "b, c").scenario
    assert (bc.gains.v_max, bc.gains.w_max) == (0.1, 0.05)


@pytest.mark.parametrize("axes, match", [
    ([], r"setting_axes: expected a list of non-empty lists"),
    ([[{"label": "a"}]], r"setting_axes\[0\]\[0\]: expected a table"),
    ([[{"label": "a", "set": ["controller.w_maxx=1"]}]], r"unknown key"),
])
def test_bad_setting_axes_is_one_parameter_error(axes, match):
    with pytest.raises(ParameterError, match=match):
        parse_campaign({**BASE, "axes": {"setting_axes": axes}})


def test_waypoint_steps_steps_on_arrival_only():
    path = WaypointPath([[0, 0, 0], [0, 0, 5], [-5, 0, 5]], speed=0.06, heading=0.3)
    g = make_guidance("waypoint-steps", path, load_scenario("paper-case2").vehicle,
                      radius=0.2)
    assert isinstance(g, WaypointSteps)
    h = ThrusterHealth.healthy(load_scenario("paper-case2").vehicle)
    far, near = np.array([0, 0, 2.0, 0, 0, 0]), np.array([0, 0, 4.85, 0, 0, 0])
    g.reset(None, 0.0)
    np.testing.assert_array_equal(g.reference(0.0, far, far, h), [0, 0, 5, 0, 0, 0.3])
    # Within 0.2 m of the target: the reference moves to the next (and last) waypoint ...
    np.testing.assert_array_equal(g.reference(1.0, near, near, h), [-5, 0, 5, 0, 0, 0.3])
    # ... and stays there, whatever the time or where the vehicle goes.
    np.testing.assert_array_equal(g.reference(1e4, far, far, h), [-5, 0, 5, 0, 0, 0.3])
    g.reset(None, 0.0)  # a new run starts at the first leg again
    np.testing.assert_array_equal(g.reference(2.0, far, far, h), [0, 0, 5, 0, 0, 0.3])
    with pytest.raises(ParameterError, match="guidance.radius: expected a positive number"):
        WaypointSteps(path, radius=0.0)
    with pytest.raises(ParameterError, match="takes no radius"):
        make_guidance("path", path, load_scenario("paper-case2").vehicle, radius=0.1)


def test_path_error_is_the_vector_whose_norm_is_the_cross_track():
    wp = np.array([[0, 0, 0], [0, 0, 5], [-5, 0, 5], [0, 3, 5]], float)
    pts = np.random.default_rng(3).uniform(-6, 6, (400, 3))
    e = path_error(pts, wp)
    # Second code path: the cross-track distance of auvctl.guidance (to 1e-12 m).
    np.testing.assert_allclose(np.linalg.norm(e, axis=1), distance_to_polyline(pts, wp),
                               atol=1e-12)
    # Hand example: 0.3 m east of the first leg, half-way down.
    np.testing.assert_allclose(path_error([[0, 0.3, 2.5]], wp), [[0, 0.3, 0]], atol=1e-15)


def test_envelope_by_path_ignores_a_lag_along_the_path():
    # A vehicle that lags its reference point along the path has no error from the path:
    # Case 1 (no fault) lags by 0.11-0.14 m per axis from the point, 0.035 m from the path.
    res = load_scenario("paper-case1").run()
    env = load_paper_envelopes()["case1"]
    point = {r["dof"]: r["ours_max_abs"] for r in compare_to_envelope(res, env)}
    path = {r["dof"]: r["ours_max_abs"] for r in compare_to_envelope(res, env, "path")}
    assert max(path[a] for a in "xyz") < 0.5 * max(point[a] for a in "xyz")
    assert path["psi"] == point["psi"]
    with pytest.raises(Exception, match="error measure: expected one of point, path"):
        compare_to_envelope(res, env, "nearest")


def test_tiny_grid_study(tmp_path):
    from auvctl.studies import case2_sweep

    res = case2_sweep.run(tmp_path, quick=True)
    rows = res.tables[0].table.rows
    assert len(rows) == 2  # both reference motions, v_max 0.1, w_max 0.05, yaw weight 1
    by_ref = {r[0]: r for r in rows}
    # The time-parameterised point loses the heading after T1 fails (3.1 rad); stepping
    # on arrival ends the horizontal legs before 200 s and stays inside Fig. 12's x, y, z
    # and heading ranges when the error is taken from the path (measured: 0.093, 0.155,
    # 0.071 m and 0.002 rad), not from the stepping point (a whole leg ahead).
    assert by_ref["reference point"][10:] == ["no", "no"]
    assert by_ref["waypoint steps"][10:] == ["no", "yes"]
    assert "Error from the path: 1 of 2 inside (waypoint steps" in res.intro
    assert "before T1 fails at 200 s" in res.intro
    assert (tmp_path / "case2_sweep_grid.png").exists()
    # The summary's row counts the table's "inside" columns (the same two runs).
    (o,) = res.outcomes
    assert o.ours == "0 of 2 with the error from the point, 1 of 2 from the path"
    assert o.verdict == "reached by 1 of 2 settings" and o.good
    assert "from the path: waypoint steps, v_max 0.1, w_max 0.05, yaw weight 1" in o.why
    assert o.table == "case2_sweep" and o.figure == "case2_sweep_grid"
