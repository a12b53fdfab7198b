"""The command line: every command has --help; errors are one line and a non-zero exit."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from auvctl.cli import COMMANDS, main


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """Run ``python -m auvctl ARGS`` in a subprocess, as a user would."""
    return subprocess.run([sys.executable, "-m", "auvctl", *args], capture_output=True,
                          text=True, check=False)


def test_top_level_help_lists_every_command():
    res = run_cli("--help")
    assert res.returncode == 0
    for name in COMMANDS:
        assert name in res.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: auvctl " + command)
    assert len(out.splitlines()) > 3


def test_info_json(tmp_path):
    res = run_cli("info", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["mass_kg"] == 390.0
    B = np.array(data["configuration_matrix"])
    assert B.shape == (6, 6)
    assert np.allclose(B[5, :4], [-0.47, 0.47, 0.8, -0.8])
    assert data["thrusters"][0]["thrust_max_N"] == pytest.approx(79.232, abs=1e-3)
    assert np.array(data["mass_matrix"]).shape == (6, 6)


def test_info_text():
    res = run_cli("info")
    assert res.returncode == 0
    assert "configuration matrix b" in res.stdout.lower() and "T6" in res.stdout


def test_thruster_command_writes_figure_and_csv(tmp_path):
    out = tmp_path / "th"
    res = run_cli("thruster", "square", "--out", str(out), "--json")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["peak_thrust_N"] == pytest.approx(79.23, abs=0.01)
    # Steady state at 24 V: n = 10.0213 rps (hand solution of Eq. 13, see test_thruster) and
    # i = (24 - 2 pi 0.362 n) / 0.072 = 16.756 A.
    assert summary["steady_speed_rps"] == pytest.approx(10.0213, abs=1e-4)
    assert summary["steady_current_A"] == pytest.approx(16.756, abs=1e-3)
    assert 0.05 < summary["rise_time_63_s"] < 0.12
    assert (out / "thruster_square.png").stat().st_size > 10_000
    with open(out / "thruster_square.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t_s", "voltage_V", "speed_rps", "thrust_N", "current_A", "power_W"]
    assert len(rows) > 100


def test_thruster_refuses_to_overwrite(tmp_path):
    out = tmp_path / "th"
    assert run_cli("thruster", "step", "--out", str(out)).returncode == 0
    before = (out / "thruster_step.csv").read_bytes()
    res = run_cli("thruster", "step", "--amplitude", "12", "--out", str(out))
    assert res.returncode == 2
    assert "already exists; pass --overwrite" in res.stderr
    assert (out / "thruster_step.csv").read_bytes() == before  # nothing lost
    assert run_cli("thruster", "step", "--amplitude", "12", "--out", str(out),
                   "--overwrite").returncode == 0


@pytest.mark.parametrize(
    "args, message",
    [
        (["thruster", "square", "--period", "0"], "period [s]: expected a positive number"),
        (["thruster", "square", "--amplitude", "nan"], "amplitude [V]: expected a finite number"),
        (["thruster", "square", "--thruster", "T9"], "has no thruster 'T9'"),
        (["info", "--vehicle", "no-such-vehicle"], "unknown vehicle 'no-such-vehicle'"),
    ],
)
def test_cli_errors_are_one_line(tmp_path, args, message):
    res = run_cli(*args, *(["--out", str(tmp_path / "o")] if args[0] == "thruster" else []))
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0
    assert message in res.stderr


def test_process_tunes_the_garbage_collector_and_a_caller_keeps_its_own():
    # Run as the process itself (no argv), the command line raises the youngest
    # generation's threshold and freezes its objects at the end (auvctl.cli.main); called
    # from Python with argv, it leaves the caller's collector as it was.
    import gc

    from auvctl.cli import GC_THRESHOLD

    code = ("import gc, sys; from auvctl.cli import main; sys.argv = ['auvctl', 'scenarios']; "
            "status = main(); print(status, gc.get_threshold()[0], gc.get_freeze_count() > 0, "
            "file=sys.stderr)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert res.stderr.split() == ["0", str(GC_THRESHOLD), "True"]
    before = gc.get_threshold(), gc.get_freeze_count()
    assert main(["scenarios"]) == 0
    assert (gc.get_threshold(), gc.get_freeze_count()) == before
