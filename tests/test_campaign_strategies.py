"""Campaign axes for the fault-tolerance map and the Case 2 sweep: strategies and swept
settings, with the cross-track and heading-deviation columns."""

from __future__ import annotations

import pytest

from auvctl.campaign import execute_run, load_campaign, parse_campaign
from auvctl.cli import main
from auvctl.exceptions import ParameterError
from auvctl.strategy import STRATEGIES, get_strategy

BASE = {
    "name": "t", "scenario": "paper-case2", "set": ["duration=220"],
    "faults": {"sets": [["T4", "T1"]], "times": [100.0], "stagger": 100.0},
}


def test_strategies_set_allocator_and_guidance():
    doc = {**BASE, "axes": {"strategies": ["paper-pinv", "fault-aware"]}}
    camp = parse_campaign(doc)
    assert [r.inputs["strategy"] for r in camp.runs] == ["paper-pinv", "fault-aware"]
    rows = [execute_run(r).to_dict() for r in camp.runs]
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    pinv, ftc = rows
    assert (pinv["allocator"], ftc["allocator"]) == ("pinv", "prioritized-qp")
    # By 220 s the pseudo-inverse has started to lose the heading (T1 failed at 200 s), the
    # strategy follows its command: deviation from the command after the first fault is
    # larger for the former (measured 0.22 against 0.013 rad).
    assert ftc["max_heading_deviation_after_fault_rad"] < pinv[
        "max_heading_deviation_after_fault_rad"]
    assert 0 < ftc["max_cross_track_m"] < 0.1


def test_settings_are_labelled_override_sets():
    doc = {**BASE, "axes": {"settings": [
        {"label": "w_max 0.05", "set": ["controller.w_max=0.05"]},
        {"label": "base", "set": []}]}}
    camp = parse_campaign(doc)
    assert [r.inputs["setting"] for r in camp.runs] == ["w_max 0.05", "base"]
    assert camp.runs[0].inputs["set"] == ["controller.w_max=0.05"]


@pytest.mark.parametrize("axes, faults, match", [
    ({"strategies": ["magic"]}, BASE["faults"], r"strategies\[0\]: expected one of"),
    ({"strategies": ["fault-aware"], "allocators": ["pinv"]}, BASE["faults"],
     "give allocators or strategies, not both"),
    ({"strategies": ["fault-aware"]}, None, "a fault-tolerance map needs fault sets"),
    ({"settings": [{"set": []}]}, BASE["faults"], r"settings\[0\]\.label: missing"),
    ({"settings": [{"label": "x", "set": "controller.w_max=1"}]}, BASE["faults"],
     r"settings\[0\]\.set: expected a list"),
    ({"settings": [{"label": "x", "set": ["controller.w_maxx=1"]}]}, BASE["faults"],
     "w_maxx"),
])
def test_bad_axes_are_rejected(axes, faults, match):
    doc = {k: v for k, v in BASE.items() if k != "faults"}
    doc["axes"] = axes
    if faults is not None:
        doc["faults"] = faults
    with pytest.raises(ParameterError, match=match):
        parse_campaign(doc)


def test_map_without_fault_sets_is_one_line_in_the_cli(tmp_path, capsys):
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\nscenario = "paper-case1"\n[axes]\nstrategies = ["fault-aware"]\n')
    assert main(["campaign", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "needs fault sets" in err


def test_builtin_map_and_sweep_campaigns_have_the_stated_size():
    # 6 + 15 sets x 6 strategies; 8 + 28 sets x 6; a 2 x 3 x 4 x 3 grid of settings.
    assert len(load_campaign("fault-map-paper")) == 126
    assert len(load_campaign("fault-map-bluerov2")) == 216
    assert len(load_campaign("case2-sweep")) == 72
    assert set(STRATEGIES) == {"paper-pinv", "bounded-qp", "prioritized-qp", "position-first",
                               "fault-aware", "reconfigurable-lqr"}
    with pytest.raises(ParameterError, match="unknown strategy 'x'"):
        get_strategy("x")
