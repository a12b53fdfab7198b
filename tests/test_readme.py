"""The README's Python examples run as written (a user's first script must work)."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_readme_has_python_examples():
    assert len(BLOCKS) >= 2


def test_readme_python_examples_run(capsys):
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    namespace: dict = {}
    try:
        for block in BLOCKS:  # later blocks use the names of earlier ones, as a reader would
            exec(compile(block, "README.md", "exec"), namespace)
    finally:
        plt.close("all")
    r = namespace["r"]
    # The first script's promises: a result with figures and a DataFrame, and a short repr.
    assert set(r.plot(("error",))) == {"error"}
    assert namespace["r"].to_pandas().shape[0] == r.t.size
    assert repr(r).count("\n") == 0 and len(repr(r)) < 300
    assert namespace["result"].status == "dof_lost"  # T1 and T4 failed: sway/yaw coupled
    plt.close("all")


@pytest.mark.parametrize("name", ["load_scenario", "simulate", "make_allocator",
                                  "linearize_vehicle", "linearize_loop", "run_campaign",
                                  "SimulationResult", "ThrusterHealth"])
def test_front_door_names(name):
    import auvctl

    assert callable(getattr(auvctl, name))
    assert name in auvctl.__all__ and name in dir(auvctl)


def test_unknown_top_level_name_is_an_attribute_error():
    import auvctl

    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        auvctl.nonexistent  # noqa: B018


HEAVY = ("numpy", "scipy", "cvxpy", "control", "matplotlib", "numba", "pandas",
         "auvctl.params", "auvctl.simulation", "auvctl.allocation")


@pytest.mark.parametrize("code", [
    "import auvctl",
    # what ``auvctl --help`` runs: the parser of every command
    "from auvctl.cli import build_parser; build_parser()",
])
def test_import_auvctl_stays_light(code):
    # ``import auvctl`` loads its version and exceptions only, and the command line's parser
    # no more than the command modules: numpy, the models, the solvers, the compiler and
    # the plotting library load when a name or a command that needs them is first used.
    import subprocess
    import sys

    code += f"; import sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout.strip()
    assert out == "[]"


def test_lazy_model_names_load_their_modules():
    # the names that were imported eagerly before are the same objects through the door
    import auvctl
    from auvctl import params, thruster, vehicle

    assert auvctl.Vehicle is params.Vehicle and auvctl.load_vehicle is params.load_vehicle
    assert auvctl.ThrusterParams is thruster.ThrusterParams
    assert auvctl.VehicleModel is vehicle.VehicleModel
    assert auvctl.configuration_matrix is vehicle.configuration_matrix
    assert auvctl.params is params and auvctl.vehicle is vehicle


def test_lazy_names_are_all_exported():
    import auvctl

    assert set(auvctl._LAZY) <= set(auvctl.__all__)
