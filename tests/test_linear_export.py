"""Linear models exported with their signal names (.npz, .mat, JSON) and read back."""

from __future__ import annotations

import json

import control as ct
import numpy as np
import pytest
from scipy.io import loadmat

from auvctl.cli import main
from auvctl.exceptions import ParameterError
from auvctl.linear.export import load_models, model_arrays, save_models
from auvctl.linear.loop import linearize_loop
from auvctl.linear.vehicle import STATE_NAMES


@pytest.fixture(scope="module")
def models(paper_vehicle):
    loop = linearize_loop(paper_vehicle)
    return {"plant": loop.plant(), "closed_loop": loop.closed_loop(),
            "closed_loop_zoh": loop.closed_loop(0.1), "L_X": loop.loop_transfer(0)}


def test_python_api_names_every_signal(models):
    cl = models["closed_loop"]
    assert isinstance(cl, ct.StateSpace)
    # 12 vehicle states, then the thrust of the six working thrusters (the lag states).
    assert cl.state_labels == [*STATE_NAMES, "T1", "T2", "T3", "T4", "T5", "T6"]
    assert cl.input_labels == ["x_ref", "y_ref", "z_ref", "phi_ref", "theta_ref", "psi_ref"]
    assert cl.output_labels == list(STATE_NAMES)
    assert models["plant"].input_labels == ["X_d", "Y_d", "Z_d", "K_d", "M_d", "N_d"]
    assert models["closed_loop_zoh"].dt == 0.1


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_save_and_load_round_trip(tmp_path, models, suffix):
    paths = save_models(models, tmp_path / "m")
    back = load_models(next(p for p in paths if p.suffix == suffix))
    assert list(back) == list(models)
    for name, sys in models.items():
        b = back[name]
        for key in ("A", "B", "C", "D"):
            # Binary float64 in both formats: exact.
            assert np.array_equal(getattr(b, key), getattr(sys, key)), (name, key)
        assert b.dt == sys.dt
        assert b.state_labels == sys.state_labels
        assert b.input_labels == sys.input_labels and b.output_labels == sys.output_labels


def test_mat_loads_with_scipy_into_the_same_matrices(tmp_path, models):
    _, mat = save_models(models, tmp_path / "m")
    raw = loadmat(mat)  # as a MATLAB user or scipy user reads it, no auvctl involved
    assert np.array_equal(raw["closed_loop_A"], models["closed_loop"].A)
    assert np.array_equal(raw["plant_B"], models["plant"].B)
    assert raw["closed_loop_zoh_dt"].item() == 0.1
    assert [str(s[0]) for s in raw["plant_states"].ravel()][:3] == ["x", "y", "z"]


def test_bad_model_name_and_foreign_file(tmp_path, models):
    from auvctl.exceptions import InputError

    with pytest.raises(InputError, match="MATLAB identifier"):
        save_models({"closed loop": models["plant"]}, tmp_path / "m")
    np.savez(tmp_path / "other.npz", x=np.zeros(2))
    with pytest.raises(ParameterError, match="not a linear-model file"):
        load_models(tmp_path / "other.npz")


def test_cli_out_writes_mat_matching_json(tmp_path, capsys):
    assert main(["linearize", "loop", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    raw = loadmat(tmp_path / "loop_models.mat")
    for name in ("plant", "closed_loop", "closed_loop_zoh"):
        js = data["models"][name]
        for key in ("A", "B", "C", "D"):
            # JSON floats are the shortest repr of the doubles: they read back exactly.
            assert np.array_equal(np.array(js[key]), raw[f"{name}_{key}"]), (name, key)
        assert js["states"][:12] == list(STATE_NAMES)
    assert str(tmp_path / "loop_models.npz") in data["files"]
    assert model_arrays(load_models(tmp_path / "loop_models.npz")["closed_loop_zoh"])["dt"] == 0.1


def test_cli_vehicle_and_thruster_models(tmp_path, capsys):
    assert main(["linearize", "vehicle", "--out", str(tmp_path / "v"), "--json"]) == 0
    v = json.loads(capsys.readouterr().out)["models"]["vehicle"]
    assert np.array(v["A"]).shape == (12, 12) and v["inputs"][0] == "X"
    assert main(["linearize", "thruster", "--operating-point=0,12", "--out",
                 str(tmp_path / "t"), "--json"]) == 0
    t = json.loads(capsys.readouterr().out)
    assert list(t["models"]) == ["thruster_1", "thruster_2"]
    assert t["operating_voltages_V"] == [0.0, 12.0]
    back = load_models(tmp_path / "t" / "thruster_models.mat")["thruster_2"]
    assert back.input_labels == ["V"] and back.output_labels == ["n", "T"]
