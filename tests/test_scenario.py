"""Scenario files (strict TOML, overrides), the built-in paper cases, and the CLI commands
``auvctl simulate`` and ``auvctl scenarios``."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl.cli import main
from auvctl.exceptions import ParameterError
from auvctl.scenario import (
    apply_overrides,
    builtin_scenarios,
    load_scenario,
    parse_override,
    parse_scenario,
)
from auvctl.simulation.result import SimulationResult

SCENARIOS = Path(str(resources.files("auvctl") / "data" / "scenarios"))

MINIMAL = """
name = "mini"
duration = 20.0
[path]
waypoints = [[0, 0, 0], [0.5, 0.5, 0.5]]
speed = 0.1
"""


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------------------------
# Built-in scenarios
# ---------------------------------------------------------------------------------------
def test_builtin_scenarios_are_the_paper_cases():
    assert {"paper-case1", "paper-case2"} <= set(builtin_scenarios())
    s1 = load_scenario("paper-case1")
    s2 = load_scenario("paper-case2")
    assert len(s1.faults) == 0
    # Paper section IV, Case 2: T4 fails at 100 s, T1 at 200 s, known at once.
    assert [(f.thruster, f.time, f.kind, f.detection_delay) for f in s2.faults.faults] == [
        (3, 100.0, "total", 0.0), (0, 200.0, "total", 0.0)]
    for s in (s1, s2):
        assert s.duration == 500.0
        assert (s.gains.k_rho, s.gains.k_theta, s.gains.k_v, s.gains.k_w) == (
            0.5, 0.5, 1000.0, 1000.0)
        assert_allclose(s.path.waypoints[[0, -1]], [[0, 0, 0], [-5, 5, 0]])
        assert s.path.end_time < s.duration          # the reference arrives before the end
        assert s.options.control_rate == 10.0


@pytest.fixture(scope="module")
def case_runs():
    return {name: load_scenario(name).run() for name in ("paper-case1", "paper-case2")}


def test_case1_reproduces_what_the_paper_reports(case_runs):
    m = case_runs["paper-case1"].metrics()
    # Paper section IV, Case 1 (docs/model.rst, 'Scenarios'): no saturation, position errors within about
    # +-0.4 m, angles within about 1e-3 rad. Ours: 0.146 m (the ramp lag
    # U / k_rho + drag / (k_v k_rho) at U = 0.06 m/s) and 1.4e-3 rad (pitch spike at a corner).
    assert m["saturated_time_s"] == 0.0
    assert max(m["max_abs_error_m"].values()) < 0.4
    assert m["max_abs_heading_error_rad"] < 2e-3
    assert m["max_abs_pitch_error_rad"] < 2e-3
    assert m["max_abs_roll_rad"] < 2e-3
    assert m["final_position_error_m"] < 1e-6
    assert m["allocation_status_counts"] == {"ok": 5001}


def test_case2_loses_heading_after_the_second_fault(case_runs):
    r = case_runs["paper-case2"]
    e = r.error()
    before = r.t < 200.0
    # With T1..T3 working (100-200 s) the horizontal allocation is exact: heading held.
    assert np.max(np.abs(e[before, 5])) < 2e-3
    assert set(r.allocation_status[(r.t >= 100) & (r.t < 200)]) == {"ok"}
    # With only T2 and T3 (Eq. 23) X, Y and N are coupled: the demand leaves the range of
    # B and the heading is lost (docs/simulation.rst explains the 3.1 rad).
    assert set(r.allocation_status[r.t >= 200]) == {"dof_lost"}
    assert np.max(np.abs(e[:, 5])) > 1.0
    assert np.all(r.thrust[r.t >= 100, 3] == 0) and np.all(r.thrust[r.t >= 200, 0] == 0)


# ---------------------------------------------------------------------------------------
# Parsing and validation
# ---------------------------------------------------------------------------------------
def test_minimal_scenario_defaults(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    assert s.vehicle.name == "paper-auv" and s.allocator == "pinv"
    assert s.options.integrator == "zoh-exact" and s.options.substeps == 2
    assert_allclose(s.ocean_current, [0, 0, 0])
    r = s.run()
    assert r.metadata["scenario"] == "mini"
    assert r.t[-1] == 20.0


def test_full_scenario_with_current_faults_and_relative_vehicle(tmp_path):
    shutil.copy(resources.files("auvctl") / "data" / "vehicles" / "paper-auv.toml",
                tmp_path / "my-auv.toml")
    text = 'vehicle = "my-auv.toml"\n' + MINIMAL + """
[controller]
k_v = 800.0
w_max = 0.1
[allocator]
name = "pinv"
dof_weights = [1, 1, 1, 1, 1, 0.1]
[simulation]
control_rate = 20.0
substeps = 1
[environment]
current = [0.1, -0.05, 0.0]
[initial]
eta = [0.1, 0, 0, 0, 0, 0.05]
[[faults]]
thruster = 3
time = 5.0
kind = "partial"
effectiveness = 0.25
detection_delay = 0.5
"""
    s = load_scenario(write(tmp_path, text))
    assert s.gains.k_v == 800.0 and s.gains.w_max == 0.1 and s.gains.k_rho == 0.5
    assert s.options.control_rate == 20.0
    assert_allclose(s.eta0, [0.1, 0, 0, 0, 0, 0.05])
    f = s.faults.faults[0]
    assert (f.thruster, f.kind, f.options["effectiveness"], f.detection_delay) == (
        2, "partial", 0.25, 0.5)
    r = s.run()
    assert_allclose(r.metadata["ocean_current_ned_m_s"], [0.1, -0.05, 0.0])
    assert_allclose(np.diff(r.t), 0.05, rtol=1e-9)
    assert r.metadata["allocator_options"]["dof_weights"] == [1, 1, 1, 1, 1, 0.1]


@pytest.mark.parametrize("extra, match", [
    ("colour = 'red'\n", r"colour: unknown key"),
    ("[controller]\nk_vv = 3.0\n", r"controller.k_vv: unknown key.*did you mean 'k_v'"),
    ("[controller]\nk_v = nan\n", r"controller.k_v: expected a finite number, got nan"),
    ("[controller]\nk_rho = -0.5\n", r"controller.k_rho: expected a positive number"),
    ("[[faults]]\nthruster = 'T9'\ntime = 1.0\n", r"faults\[0\].thruster: .*no thruster 'T9'"),
    ("[[faults]]\nthruster = 7\ntime = 1.0\n", r"faults\[0\].thruster: .*no thruster 7"),
    ("[[faults]]\nthruster = 'T1'\ntime = 25.0\n", r"faults\[0\].time: .*after the end"),
    ("[[faults]]\nthruster = 'T1'\ntime = 1.0\nkind = 'melted'\n", r"faults\[0\].kind"),
    ("[[faults]]\nthruster = 'T1'\ntime = 1.0\nkind = 'partial'\neffectiveness = 2.0\n",
     r"effectiveness: expected a number in \[0, 1\]"),
    ("[[faults]]\nthruster = 'T1'\ntime = 1.0\neffectiveness = 0.5\n",
     r"faults\[0\].effectiveness: unknown key"),
    ("[allocator]\nname = 'magic'\n", r"allocator.name: expected one of 'pinv'"),
    ("[simulation]\nintegrator = 'euler'\n", r"simulation.integrator"),
    ("[simulation]\nsubsteps = 0\n", r"simulation.substeps: expected an integer >= 1"),
    ("[environment]\ncurrent = [0.1, 0]\n", r"environment.current: expected a list of 3"),
])
def test_bad_scenarios_give_one_clear_error(tmp_path, extra, match):
    with pytest.raises(ParameterError, match=match) as info:
        load_scenario(write(tmp_path, MINIMAL + extra))
    assert str(info.value).startswith("s.toml: ")


@pytest.mark.parametrize("path_table, match", [
    ("waypoints = []\nspeed = 0.1\n", r"path.waypoints: the path is empty"),
    ("waypoints = [[0, 0]]\nspeed = 0.1\n", r"path.waypoints\[0\]: expected a point"),
    ("waypoints = [[0, 0, 0]]\nspeed = 0.0\n", r"path.speed: expected a positive number"),
    ("waypoints = [[0, 0, 0]]\n", r"path.speed: missing required key"),
    ("waypoints = [[0, 0, 0]]\nspeed = 0.1\nholds = [1, 2]\n", r"path.holds: expected a list"),
])
def test_bad_paths(tmp_path, path_table, match):
    text = 'name = "p"\nduration = 10.0\n[path]\n' + path_table
    with pytest.raises(ParameterError, match=match):
        load_scenario(write(tmp_path, text))


def test_unknown_allocator_option_is_a_parameter_error(tmp_path):
    # Refused when the file is loaded (the allocator is built once then), not mid-run.
    with pytest.raises(ParameterError, match="allocator.bogus: not an option of allocator "
                                             "'pinv'"):
        load_scenario(write(tmp_path, MINIMAL + "[allocator]\nname = 'pinv'\nbogus = 1\n"))


def test_unknown_scenario_name():
    with pytest.raises(ParameterError, match="unknown scenario 'paper-case9'.*paper-case1"):
        load_scenario("paper-case9")


# ---------------------------------------------------------------------------------------
# Overrides
# ---------------------------------------------------------------------------------------
def test_parse_override_values():
    assert parse_override("controller.k_v=500") == (["controller", "k_v"], 500)
    assert parse_override("allocator.name=qp") == (["allocator", "name"], "qp")
    assert parse_override('allocator.name="qp"') == (["allocator", "name"], "qp")
    assert parse_override("faults[1].time=150.5") == (["faults", 1, "time"], 150.5)
    assert parse_override("environment.current=[0.1, 0, 0]") == (
        ["environment", "current"], [0.1, 0, 0])
    keys, value = parse_override("controller.k_v=nan")
    assert np.isnan(value)
    with pytest.raises(ParameterError, match="expected key=value"):
        parse_override("controller.k_v")
    with pytest.raises(ParameterError, match="dotted key"):
        parse_override("controller..k_v=1")


def test_overrides_are_validated_like_the_file():
    s = load_scenario("paper-case2", ["controller.k_v=500", "faults.1.time=150",
                                      "allocator.name=fast-qp", "duration=300"])
    assert s.gains.k_v == 500.0 and s.duration == 300.0 and s.allocator == "fast-qp"
    assert [f.time for f in s.faults.faults] == [100.0, 150.0]
    with pytest.raises(ParameterError, match=r"with override controller.k_v=nan\): controller"):
        load_scenario("paper-case2", ["controller.k_v=nan"])
    with pytest.raises(ParameterError, match="controler: unknown key.*did you mean"):
        load_scenario("paper-case2", ["controler.k_v=1"])
    with pytest.raises(ParameterError, match=r"faults.5: expected an index 0..1"):
        load_scenario("paper-case2", ["faults.5.time=1"])
    with pytest.raises(ParameterError, match="duration is a value, not a table"):
        load_scenario("paper-case2", ["duration.x=1"])
    with pytest.raises(ParameterError, match="after the end"):
        load_scenario("paper-case2", ["duration=150"])


def test_apply_overrides_does_not_modify_the_input():
    doc = {"controller": {"k_v": 1.0}}
    out = apply_overrides(doc, ["controller.k_v=2", "simulation.substeps=4"])
    assert doc == {"controller": {"k_v": 1.0}}
    assert out == {"controller": {"k_v": 2}, "simulation": {"substeps": 4}}


def test_parse_scenario_from_a_dict():
    import tomllib

    s = parse_scenario(tomllib.loads(MINIMAL), source_name="inline")
    assert s.name == "mini"
    with pytest.raises(ParameterError, match="^inline: "):
        parse_scenario({"name": "x"}, source_name="inline")


# ---------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------
SHORT_CASE2 = ["--set", "duration=30", "--set", "faults.0.time=10", "--set",
               "faults.1.time=20"]


def test_cli_simulate_json_files_and_figures(tmp_path, capsys):
    out = tmp_path / "case2"
    code = main(["simulate", "paper-case2", *SHORT_CASE2, "--allocator", "fast-qp",
                 "--out", str(out), "--json"])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("max_abs_error_m", "rms_error_m", "max_abs_heading_error_rad",
                "saturated_time_s", "energy_J", "wall_time_s"):
        assert key in doc
    assert set(doc["max_abs_error_m"]) == {"x", "y", "z"}
    assert doc["allocator"] == "fast-qp"
    assert doc["faults"] == ["T4 total at 10 s", "T1 total at 20 s"]
    for name in ("result.npz", "result.json", "result.csv", "path.png", "thrust.svg",
                 "error.png"):
        assert (out / name).is_file(), name
    back = SimulationResult.load(out / "result")
    assert back.t[-1] == 30.0 and back.allocator == "fast-qp"
    # A second run into the same folder refuses without --overwrite.
    assert main(["simulate", "paper-case2", *SHORT_CASE2, "--out", str(out), "--json",
                 "--no-figures"]) == 2
    assert "already exists" in capsys.readouterr().err


def test_cli_errors_are_one_line(tmp_path):
    res = subprocess.run([sys.executable, "-m", "auvctl", "simulate", "paper-case2", "--set",
                          "controller.k_v=nan", "--out", str(tmp_path)],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1
    assert res.stderr.startswith("auvctl simulate: error: paper-case2.toml")
    assert "controller.k_v: expected a finite number, got nan" in res.stderr


def test_cli_scenarios_lists_the_builtins(capsys):
    # A fixed width: the wrapping of a cell depends on it (a test worker's terminal, if any,
    # is not the one the expectation was written for).
    assert main(["scenarios", "--width", "200"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "paper-case1" in text and "T4 total at 100 s; T1 total at 200 s" in text
    assert main(["scenarios", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["name"] for r in rows} >= {"paper-case1", "paper-case2"}
    assert all(Path(r["file"]).is_file() for r in rows)
