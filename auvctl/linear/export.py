"""Export of linear models: state-space matrices with their signal names, to NumPy and MATLAB.

A model is a :class:`control.StateSpace` with named states, inputs and outputs (every model
of :mod:`auvctl.linear` names them: ``x, y, z, phi, theta, psi, u, v, w, p, q, r`` for the
vehicle, ``X_d .. N_d`` for force demands, ``x_ref ..`` for references). Several models are
written into one file, each under its own prefix: ``<model>_A``, ``<model>_B``, ``<model>_C``,
``<model>_D`` (float arrays), ``<model>_dt`` (sample time [s]; 0 for continuous time) and
``<model>_states``, ``<model>_inputs``, ``<model>_outputs`` (names), plus ``models`` (the
model names, in order). In the ``.npz`` the names are arrays of str; in the ``.mat`` (MATLAB
5 format, :func:`scipy.io.savemat`) they are cell arrays of char, so that in MATLAB
``ss(plant_A, plant_B, plant_C, plant_D)`` rebuilds the plant and ``plant_states{1}`` names its
first state.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from .._files import atomic_path
from ..exceptions import InputError, ParameterError

__all__ = ["load_models", "model_arrays", "model_json", "save_models"]

_IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,40}$")


def _check_name(name: str) -> str:
    if not _IDENT.match(name):
        raise InputError(f"model name: expected a MATLAB identifier (a letter, then letters, "
                         f"digits or _ ; at most 41 characters), got {name!r}")
    return name


def model_arrays(sys: ct.StateSpace) -> dict[str, Any]:
    """The matrices, sample time and signal names of one model.

    Parameters
    ----------
    sys : control.StateSpace

    Returns
    -------
    dict
        ``A, B, C, D`` (float ndarrays), ``dt`` [s] (0 for continuous time), ``states``,
        ``inputs``, ``outputs`` (lists of str).
    """
    dt = sys.dt
    return {"A": np.asarray(sys.A, dtype=float), "B": np.asarray(sys.B, dtype=float),
            "C": np.asarray(sys.C, dtype=float), "D": np.asarray(sys.D, dtype=float),
            "dt": 0.0 if dt in (0, None) else float(dt),
            "states": list(sys.state_labels), "inputs": list(sys.input_labels),
            "outputs": list(sys.output_labels)}


def model_json(sys: ct.StateSpace) -> dict[str, Any]:
    """:func:`model_arrays` of ``sys`` as JSON-ready lists (matrices as lists of rows)."""
    arr = model_arrays(sys)
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in arr.items()}


def save_models(models: Mapping[str, ct.StateSpace], stem: str | Path) -> list[Path]:
    """Write ``stem.npz`` and ``stem.mat`` holding every model; return both paths.

    Parameters
    ----------
    models : mapping of str to control.StateSpace
        Model name (a MATLAB identifier, the key prefix) to model.
    stem : str or pathlib.Path
        Path without extension.

    Returns
    -------
    list of pathlib.Path
        ``[stem.npz, stem.mat]``.
    """
    from scipy.io import savemat

    stem = Path(stem)
    flat_np: dict[str, NDArray] = {"models": np.array(list(models), dtype=str)}
    flat_mat: dict[str, Any] = {"models": np.array(list(models), dtype=object)}
    for name, sys in models.items():
        _check_name(name)
        arr = model_arrays(sys)
        for key in ("A", "B", "C", "D"):
            flat_np[f"{name}_{key}"] = flat_mat[f"{name}_{key}"] = arr[key]
        flat_np[f"{name}_dt"] = flat_mat[f"{name}_dt"] = np.float64(arr["dt"])
        for key in ("states", "inputs", "outputs"):
            flat_np[f"{name}_{key}"] = np.array(arr[key], dtype=str)
            flat_mat[f"{name}_{key}"] = np.array(arr[key], dtype=object)
    npz = stem.parent / f"{stem.name}.npz"
    mat = stem.parent / f"{stem.name}.mat"
    with atomic_path(npz) as tmp:
        np.savez(tmp, **flat_np)
    with atomic_path(mat) as tmp:
        savemat(tmp, flat_mat, long_field_names=True, do_compression=True)
    return [npz, mat]


def load_models(path: str | Path) -> dict[str, ct.StateSpace]:
    """Read the models of a file written by :func:`save_models` (``.npz`` or ``.mat``).

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    dict of str to control.StateSpace
        With the signal names and sample time of the saved models.

    Raises
    ------
    ParameterError
        If the file lacks a key :func:`save_models` writes.
    """
    path = Path(path)
    if path.suffix == ".mat":
        from scipy.io import loadmat

        raw = loadmat(path, squeeze_me=True, chars_as_strings=True)
        get = raw.__getitem__
    else:
        data = np.load(path, allow_pickle=False)
        get = data.__getitem__
    try:
        names = [str(n) for n in np.atleast_1d(get("models"))]
        out = {}
        for name in names:
            mats = [np.atleast_2d(np.asarray(get(f"{name}_{k}"), dtype=float))
                    for k in ("A", "B", "C", "D")]
            labels = {k: [str(s) for s in np.atleast_1d(get(f"{name}_{k}"))]
                      for k in ("states", "inputs", "outputs")}
            n, m, p = len(labels["states"]), len(labels["inputs"]), len(labels["outputs"])
            # squeeze_me flattens 1-row or 1-column matrices: restore the shapes.
            mats = [a.reshape(shape) for a, shape in
                    zip(mats, ((n, n), (n, m), (p, n), (p, m)), strict=True)]
            out[name] = ct.ss(*mats, float(get(f"{name}_dt")), name=name, **labels)
    except KeyError as exc:
        raise ParameterError(f"{path}: not a linear-model file of auvctl (missing the key "
                             f"{exc.args[0]!r})") from exc
    return out
