"""``auvctl attainable --problem`` and ``auvctl faults --problem``: raw allocation problems in
the attainable-set and fault-table commands, as in ``auvctl allocate --problem``."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from auvctl.allocation import load_problem
from auvctl.allocation_analysis.attainable import attainable_metrics
from auvctl.allocation_analysis.fault_table import fault_case_table
from auvctl.health import ThrusterHealth


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "auvctl", *args], capture_output=True,
                          text=True, timeout=300)


def test_faults_problem_json_is_the_library_table():
    out = _cli("faults", "--problem", "admire", "--samples", "0", "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["problem"] == "admire"
    table = fault_case_table(load_problem("admire"), n_samples=0)
    rows = next(iter(v for v in doc.values() if isinstance(v, list)))
    assert len(rows) == len(table.rows) == 16  # every subset of 4 surfaces


def test_attainable_problem_writes_the_metrics_only(tmp_path):
    out_dir = tmp_path / "att"
    out = _cli("attainable", "--problem", "admire", "--failed", "canard", "--out",
               str(out_dir), "--json")
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in out_dir.iterdir()) == ["metrics.json"]
    doc = json.loads((out_dir / "metrics.json").read_text())
    problem = load_problem("admire")
    health = ThrusterHealth(np.ones(4), np.ones(4)).with_failed([0])  # as the CLI builds it
    m = attainable_metrics(problem, health, seed=0)
    # The same computation (same seed): equal to round-off of the JSON print.
    assert doc["relative_volume"] == pytest.approx(m.relative_volume, rel=1e-12)
    assert doc["health"] == "canard failed"


@pytest.mark.parametrize("command", ["attainable", "faults"])
def test_vehicle_and_problem_together_are_refused(command, tmp_path):
    out = _cli(command, "--problem", "admire", "--vehicle", "paper-auv", "--out",
               str(tmp_path / "x")) if command == "attainable" else _cli(
        command, "--problem", "admire", "--vehicle", "paper-auv")
    assert out.returncode != 0
    assert out.stderr.strip().count("\n") == 0 and "not both" in out.stderr
