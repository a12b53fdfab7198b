"""A tiny campaign on a vehicle with asymmetric thrust bounds: the identified T200s of
bluerov2-heavy-t200 (-39.5 / +51.2 N), their reverse thrust further capped at -0.6 N on the
vertical thrusters so that the bounds act during the dive. Each campaign row must be the
run the library gives for the same scenario, fault and allocator, with the thrusts inside
the asymmetric bounds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from auvctl.allocation import make_allocator
from auvctl.campaign import load_campaign, run_campaign
from auvctl.config import resolve_file
from auvctl.faults import FaultSchedule, ThrusterFault
from auvctl.params import load_vehicle
from auvctl.scenario import load_scenario

CAP = -0.6  # [N]: reverse cap of T5..T8 (the dive asks about -1 N of them)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("asym")
    text = resolve_file("vehicles", "bluerov2-heavy-t200").read_text()
    head, sep, rest = text.partition('name = "T5"')
    parts = (sep + rest).split("[[thrusters]]")
    capped = "[[thrusters]]".join(p.replace("direction = [0.0, 0.0, -1.0]",
                                            f"direction = [0.0, 0.0, -1.0]\nthrust_min_N = {CAP}")
                                  for p in parts)
    (folder / "capped.toml").write_text(head.replace('name = "bluerov2-heavy-t200"',
                                                     'name = "capped-t200"') + capped)
    scen = resolve_file("scenarios", "bluerov2-t200-mission").read_text()
    scen = scen.replace('vehicle = "bluerov2-heavy-t200"', 'vehicle = "capped.toml"')
    scen = scen.replace("duration = 200.0", "duration = 12.0")
    (folder / "mission.toml").write_text(scen)
    (folder / "campaign.toml").write_text(
        'name = "asym"\nscenario = "mission.toml"\nseed = 0\n'
        '[faults]\nsets = [["T5"]]\ntimes = [6.0]\nkinds = ["total"]\n'
        '[axes]\nallocators = ["pinv", "qp"]\n')
    return folder


def test_the_capped_vehicle_is_asymmetric(files):
    v = load_vehicle(files / "capped.toml")
    lo, hi = v.thrust_bounds()
    np.testing.assert_allclose(lo[4:], CAP)
    assert np.all(hi > 51.0) and np.all(lo[:4] < -39.0)


def test_campaign_rows_are_the_library_runs(files, tmp_path):
    res = run_campaign(load_campaign(files / "campaign.toml"), tmp_path / "out", workers=1)
    assert res.complete and res.failed == 0 and res.ran == 2
    scenario = load_scenario(files / "mission.toml")
    lo, hi = scenario.vehicle.thrust_bounds()
    faults = FaultSchedule((ThrusterFault(4, 6.0, "total"),))
    sc = replace(scenario, faults=faults)
    for row in res.rows:
        r = sc.run(allocator=make_allocator(row["allocator"], sc.vehicle,
                                            **sc.allocator_options))
        # Same inputs, same code: equal to the last bit but for JSON's float round trip.
        assert row["max_position_error_m"] == pytest.approx(
            r.metrics()["max_position_error_norm_m"], rel=1e-12)
        assert row["saturated_time_s"] == pytest.approx(r.metrics()["saturated_time_s"])
        assert row["saturated_time_s"] > 0  # the -0.6 N reverse cap acts in the dive
        assert np.all(r.thrust_command >= lo - 1e-9) and np.all(r.thrust_command <= hi + 1e-9)
        assert np.min(r.thrust_command[:, 5:]) == pytest.approx(CAP, abs=1e-9)
