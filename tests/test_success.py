"""The one success criterion (auvctl.success): a lost path fails, a kept one passes, a
heading that does not follow an offset of its command is "not controlled"."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auvctl.campaign.summary import summarize
from auvctl.exceptions import ParameterError
from auvctl.faults import FaultSchedule
from auvctl.health import ThrusterHealth
from auvctl.scenario import load_scenario
from auvctl.success import (
    OFFSET_RAD,
    PAPER_AUV,
    OffsetGuidance,
    SuccessCriterion,
    finish_time,
    judge,
    offset_schedule,
    row_outcome,
    run_offset,
)


@pytest.fixture(scope="module")
def case2():
    return load_scenario("paper-case2")


@pytest.fixture(scope="module")
def case2_run(case2):
    return case2.run()


def test_a_run_that_loses_the_path_fails(case2_run):
    v = judge(case2_run, PAPER_AUV, [100.0, 200.0])
    # The paper's pseudo-inverse after T1 fails: 0.371 m off the path and 0.371 m short of
    # the goal (docs/fault_tolerance.rst) -- both bounds broken by more than 3x.
    assert not v.path_kept and not v.success and v.label == "fail: path"
    assert v.max_cross_track > 0.3 and v.final_error > 0.3
    assert np.isnan(v.finish_time)
    assert v.heading == "not judged"  # no offset run for a lost path
    assert any("cross-track" in r for r in v.reasons)


def test_a_run_that_keeps_path_and_heading_passes(case2):
    # T4 alone (sway): T1-T3 still give X, Y and N independently.
    t4 = dataclasses.replace(case2, faults=FaultSchedule(case2.faults.faults[:1]))
    res = t4.run()
    off = run_offset(t4, res, 100.0)
    assert (off.t_on, off.window) == (160.0, (230.0, 350.0))
    v = judge(res, PAPER_AUV, [100.0], off)
    assert v.path_kept and v.heading == "kept" and v.success and v.label == "pass"
    # The paper's loop follows the offset: the median heading change is the offset itself
    # (measured 0.1500 rad; the loop's steady state is exact, tolerance 0.05 rad).
    assert off.controlled and abs(off.median_change - OFFSET_RAD) < 1e-3
    assert v.heading_deviation < 0.01 and v.finish_time < 500.0


def test_a_heading_that_ignores_its_offset_is_not_controlled(case2):
    # The reconfigurable LQR with T1 and T4 lost leaves its heading out of the design
    # (nothing can regulate it with T2 and T3 at hover): the path is kept, the heading
    # does not follow a +0.15 rad command.
    sc = dataclasses.replace(case2, controller="reconfigurable-lqr")
    res = sc.run()
    off = run_offset(sc, res, 200.0)
    assert (off.t_on, off.window) == (260.0, (330.0, 450.0))
    v = judge(res, PAPER_AUV, [100.0, 200.0], off)
    assert v.path_kept
    assert not off.controlled and abs(off.median_change - OFFSET_RAD) > 0.05
    assert v.heading == "not controlled" and v.label == "heading not controlled"
    assert not v.success


def test_without_a_heading_bound_the_path_decides(case2_run):
    lenient = SuccessCriterion(max_cross_track=None, final_error=0.5, max_error=2.0,
                               max_heading_deviation=None)
    v = judge(case2_run, lenient, [100.0, 200.0])
    # The old campaign rule (final <= 0.5 m and error after the fault <= 2 m) on the same
    # run: 0.371 m and 0.59 m -> success, heading not judged.
    assert v.success and v.heading == "not judged"
    assert v.max_error_after_fault < 2.0


def test_offset_guidance_shifts_only_the_heading_after_t_on(case2):
    g = OffsetGuidance(case2.path, 260.0)
    h = ThrusterHealth.healthy(case2.vehicle)
    for t in (0.0, 259.9, 260.0, 400.0):
        ref = g.reference(t, np.zeros(6), np.zeros(6), h)
        base = case2.path.eta_ref(t)
        np.testing.assert_array_equal(ref[:5], base[:5])
        assert ref[5] == pytest.approx(base[5] + (OFFSET_RAD if t >= 260.0 else 0.0))
    assert offset_schedule(200.0, 500.0) == (260.0, 330.0, 450.0)
    assert offset_schedule(30.0, 200.0) == (90.0, 160.0, 200.0)   # BlueROV2 mission
    assert offset_schedule(450.0, 500.0) is None                 # no room for a window


def test_finish_time_is_when_the_vehicle_stays_inside(case2_run):
    # Hand check on the trajectory itself: inside tol from then on, outside just before.
    tol = 0.5
    t = finish_time(case2_run, tol)
    d = np.linalg.norm(case2_run.eta[:, :3] - case2_run.waypoints[-1], axis=1)
    k = int(np.searchsorted(case2_run.t, t))
    assert np.all(d[k:] <= tol) and d[k - 1] > tol


@pytest.mark.parametrize("field, value", [("final_error", 0.0), ("max_cross_track", -1.0),
                                          ("max_heading_deviation", float("nan")),
                                          ("heading_grace", True)])
def test_bad_threshold_is_a_parameter_error(field, value):
    with pytest.raises(ParameterError, match=f"success.{field}: expected a positive number"):
        SuccessCriterion(**{field: value})


def test_outcome_and_summary_use_the_same_verdict():
    rows = [
        {"fault_set": "T1", "strategy": "a", "allocator": "pinv", "status": "ok",
         "success": True, "path_kept": True, "heading_verdict": "kept",
         "max_position_error_after_fault_m": 0.1, "final_position_error_m": 0.0},
        {"fault_set": "T1", "strategy": "b", "allocator": "pinv", "status": "ok",
         "success": False, "path_kept": True, "heading_verdict": "not controlled",
         "max_position_error_after_fault_m": 0.1, "final_position_error_m": 0.0},
        {"fault_set": "T1", "strategy": "c", "allocator": "pinv", "status": "ok",
         "success": False, "path_kept": False, "heading_verdict": "not judged",
         "max_position_error_after_fault_m": 3.0, "final_position_error_m": 1.0},
        {"fault_set": "T1", "strategy": "d", "allocator": "pinv",
         "status": "not applicable", "success": False, "path_kept": None,
         "heading_verdict": None, "max_position_error_after_fault_m": None,
         "final_position_error_m": None},
    ]
    assert [row_outcome(r) for r in rows] == ["pass", "heading not controlled", "fail: path",
                                              "not applicable"]
    t = summarize(rows)
    assert t.columns[1] == "strategy"
    assert list(t.columns[3:6]) == ["failed", "not applicable", "success rate [-]"]
    # (strategy, failed, not applicable, success rate, heading not controlled)
    assert [(r[1], r[3], r[4], r[5], r[6]) for r in t.rows] == [
        ("a", 0, 0, 1.0, 0), ("b", 0, 0, 0.0, 1), ("c", 0, 0, 0.0, 0), ("d", 0, 1, 0.0, 0)]


def test_heading_command_is_the_guidance_history_where_it_steered():
    from types import SimpleNamespace

    from auvctl.success import heading_command, heading_deviation

    t = np.arange(0.0, 10.001, 0.05)
    ref = np.zeros((t.size, 6))
    ref[:, 5] = 0.3  # what the reference handed to the controller says (with feed-forward)
    eta = np.zeros((t.size, 6))
    eta[:, 5] = 1.0
    run = SimpleNamespace(t=t, eta=eta, eta_ref=ref,
                          error=lambda: eta - ref)

    class Steered:  # steered over 2-4 s and 7-8 s, command 1 rad near the +-pi cut too
        def command_history(self):
            ts = np.r_[np.arange(2.0, 4.001, 0.1), np.arange(7.0, 8.001, 0.1)]
            return np.c_[ts, np.ones_like(ts), np.zeros_like(ts)]

    c = heading_command(run, Steered())
    # held one control period (0.1 s) after each recorded instant, as the loop holds it
    steered = ((t >= 2.0) & (t < 4.099)) | ((t >= 7.0) & (t < 8.099))
    assert np.all(c[steered] == 1.0) and np.all(c[~steered] == 0.3)  # the gap: the reference
    assert heading_command(run) is not None and np.all(heading_command(run) == 0.3)
    # judged from the command: 0 where steered, 0.7 elsewhere; from the reference: 0.7
    assert heading_deviation(run, 2.0, c) == pytest.approx(0.7)
    assert heading_deviation(run, 7.0, c) == pytest.approx(0.7)
    inside = SimpleNamespace(t=t[steered], eta=eta[steered], eta_ref=ref[steered])
    assert heading_deviation(inside, 0.0, c[steered]) == 0.0
