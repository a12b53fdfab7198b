"""A strategy that cannot act for a vehicle or fault set is refused with one clear message
(library), one line and a non-zero exit (command line), and a "not applicable" row
(campaign); where no fault couples the heading to the force it applies and does nothing."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from auvctl.allocation import make_allocator
from auvctl.exceptions import NotApplicableError
from auvctl.faults import FaultSchedule, ThrusterFault
from auvctl.guidance.coupling import heading_authority_refusal
from auvctl.health import ThrusterHealth
from auvctl.params import load_vehicle
from auvctl.reconfigurable_lqr import ReconfigurableLQR
from auvctl.scenario import load_scenario
from auvctl.vehicle import configuration_matrix

ROOT = Path(__file__).resolve().parents[1]


def working(m, failed):
    w = np.ones(m, bool)
    w[list(failed)] = False
    return w


def test_the_refusal_rules_on_the_paper_auv():
    B = configuration_matrix(load_vehicle("paper-auv").thrusters)
    # Rank 3 (nothing to do), the coupled pairs, and a lost force direction all apply.
    for failed in ((), (3,), (0, 3), (1, 2), (0, 1), (2, 3), (4, 5)):
        assert heading_authority_refusal(B, working(6, failed)) is None, failed
    # T4 alone is left horizontally: its force fixes its moment (rank 1).
    assert "one direction only" in heading_authority_refusal(B, working(6, (0, 1, 2)))
    # No horizontal thruster left.
    assert "no working thruster gives a horizontal force" in heading_authority_refusal(
        B, working(6, (0, 1, 2, 3)))


def test_no_yaw_moment_is_refused():
    # Two thrusters pushing through the centre (surge and sway, no lever arm): X and Y
    # independent, N = 0 whatever they do.
    B = np.zeros((6, 2))
    B[0, 0] = B[1, 1] = 1.0
    assert "no working thruster gives a yaw moment" in heading_authority_refusal(
        B, [True, True])


def test_the_guidance_refuses_a_health_estimate_naming_vehicle_set_and_reason():
    sc = load_scenario("paper-case2-ftc")
    g = sc.make_guidance()
    g.reset(sc.vehicle, 0.0)
    health = ThrusterHealth.healthy(sc.vehicle).with_failed([0, 1, 2])
    with pytest.raises(NotApplicableError) as info:
        g.reference(250.0, np.zeros(6), np.zeros(6), health)
    msg = str(info.value)
    assert "'fault-aware'" in msg and "'paper-auv'" in msg
    assert health.describe(sc.vehicle.thruster_names) in msg and "one direction" in msg


def test_a_scenario_is_refused_before_flying_and_case_1_applies():
    sc = load_scenario("paper-case2-ftc")
    third = replace(sc, faults=FaultSchedule(sc.faults.faults + (ThrusterFault(1, 250.0),)))
    with pytest.raises(NotApplicableError, match="T1, T2, T4 failed|one direction"):
        third.run()
    # Case 1 (no fault) and Case 2 (the coupled pair) apply: no refusal.
    for name in ("paper-case1", "paper-case2-ftc"):
        s = load_scenario(name, ["guidance.name=fault-aware"] if name == "paper-case1" else [])
        s.check_applies(s.make_guidance(), None)


def test_the_reconfigurable_lqr_refuses_without_horizontal_force():
    v = load_vehicle("paper-auv")
    lqr = ReconfigurableLQR(v, make_allocator("pinv", v), period=0.1)
    lqr.check_applies(ThrusterHealth.healthy(v).with_failed([0, 3]))  # Case 2: applies
    with pytest.raises(NotApplicableError, match="reconfigurable-lqr.*x and y free"):
        lqr.check_applies(ThrusterHealth.healthy(v).with_failed([0, 1, 2, 3]))


def test_the_command_line_prints_one_line(tmp_path):
    text = (ROOT / "auvctl/data/scenarios/paper-case2-ftc.toml").read_text()
    text += '\n[[faults]]\nthruster = "T2"\ntime = 250.0\nkind = "total"\n'
    path = tmp_path / "three.toml"
    path.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "auvctl", "simulate", str(path), "--out",
                           str(tmp_path / "out"), "--no-progress"],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 2  # EXIT_ERROR of auvctl.cli
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "does not apply to 'paper-auv'" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


SCENARIO = """\
name = "short"
vehicle = "paper-auv"
duration = 20.0
[path]
waypoints = [[0, 0, 2], [-2, 0, 2]]
speed = 0.2
"""

CAMPAIGN = """\
name = "refused"
scenario = "short.toml"
seed = 0
[faults]
thrusters = ["T1", "T2", "T3"]
sizes = [3]
times = [5.0]
[axes]
strategies = ["fault-aware", "paper-pinv"]
"""


def test_a_campaign_records_not_applicable_apart(tmp_path):
    from auvctl.campaign import load_campaign, run_campaign
    from auvctl.campaign.summary import summarize
    from auvctl.success import row_outcome

    (tmp_path / "short.toml").write_text(SCENARIO)
    (tmp_path / "c.toml").write_text(textwrap.dedent(CAMPAIGN))
    res = run_campaign(load_campaign(tmp_path / "c.toml"), tmp_path / "out", workers=1)
    rows = {r["strategy"]: r for r in res.rows}
    assert rows["fault-aware"]["status"] == "not applicable"
    assert "does not apply" in rows["fault-aware"]["error"]
    assert row_outcome(rows["fault-aware"]) == "not applicable"
    assert rows["paper-pinv"]["status"] == "ok"
    table = summarize(res.rows)
    col = {c: i for i, c in enumerate(table.columns)}
    by = {r[col["strategy"]]: r for r in table.rows}
    assert by["fault-aware"][col["not applicable"]] == 1
    assert by["fault-aware"][col["failed"]] == 0
    assert by["paper-pinv"][col["not applicable"]] == 0
