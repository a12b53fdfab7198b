"""The result of a closed-loop simulation: named time series with units, metrics, files.

A :class:`SimulationResult` holds one row per control instant ``t_k`` (the controller's
sampling times, plus the final time). Each signal is listed in :data:`SIGNALS` with its
unit, its columns and what it means. Signals held over an interval (the voltage, the
allocation) are the values chosen at ``t_k`` and applied on ``[t_k, t_k+1)``; the state and
the quantities computed from it (thrust, armature current, delivered force) are their
values at ``t_k``.

Files (:meth:`SimulationResult.save`, :meth:`SimulationResult.load`):

``<stem>.npz``
    One array per signal, under the signal's name (numpy ``savez_compressed``).
``<stem>.json``
    ``{"format": "auvctl-simulation-result", "version": 1, "metadata": {...},
    "metrics": {...}, "signals": {name: {"unit", "columns", "description"}}}``.
``<stem>.csv`` (:meth:`SimulationResult.to_csv`)
    One column per scalar series, named with its unit (``x_m``, ``n_T1_rps``,
    ``X_demand_N``, ...); the allocation status as text. For spreadsheets; it does not load
    back (use the ``.npz`` + ``.json`` pair).

Frames and units: NED pose [m, rad], body velocity [m/s, rad/s], forces in the body frame
[N, N m], thrusters named ``T1..Tm``.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._json import to_jsonable
from .exceptions import InputError, ParameterError

__all__ = ["SimulationResult", "SIGNALS", "Signal", "RESULT_FORMAT", "RESULT_VERSION"]

RESULT_FORMAT = "auvctl-simulation-result"
RESULT_VERSION = 1

_ETA = ("x", "y", "z", "phi", "theta", "psi")
_ETA_UNITS = ("m", "m", "m", "rad", "rad", "rad")
_NU = ("u", "v", "w", "p", "q", "r")
_NU_UNITS = ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
_TAU = ("X", "Y", "Z", "K", "M", "N")
_TAU_UNITS = ("N", "N", "N", "N m", "N m", "N m")


@dataclass(frozen=True)
class Signal:
    """Description of one recorded signal.

    Attributes
    ----------
    unit : str
        Unit (``"m, rad"`` for mixed vectors, per column in ``columns``).
    description : str
        What the signal is.
    per : str
        ``"time"`` (one value per row), ``"dof"`` (6 columns), ``"thruster"`` (m columns).
    """

    unit: str
    description: str
    per: str


#: Every signal of a :class:`SimulationResult`, with its unit and meaning.
SIGNALS: dict[str, Signal] = {
    "t": Signal("s", "control instants t_k", "time"),
    "eta": Signal("m, rad", "pose [x, y, z, phi, theta, psi] in NED", "dof"),
    "nu": Signal("m/s, rad/s", "body velocity [u, v, w, p, q, r]", "dof"),
    "eta_ref": Signal("m, rad", "pose reference from guidance (roll entry unused)", "dof"),
    "n": Signal("rps", "propeller speed of each thruster", "thruster"),
    "voltage": Signal("V", "armature voltage applied on [t_k, t_k+1) after +-V_max "
                      "saturation", "thruster"),
    "armature_current": Signal("A", "armature current at t_k under the applied voltage",
                               "thruster"),
    "thrust": Signal("N", "thrust delivered to the vehicle at t_k (true fault state)",
                     "thruster"),
    "thrust_command": Signal("N", "thrust the allocator asked for on [t_k, t_k+1)",
                             "thruster"),
    "tau_demand": Signal("N, N m", "generalised force demanded by the controller, body "
                         "frame", "dof"),
    "tau_allocated": Signal("N, N m", "force the allocation achieves in steady state, "
                            "B @ thrust_command", "dof"),
    "tau_delivered": Signal("N, N m", "force the thrusters deliver at t_k, B @ thrust",
                            "dof"),
    "allocation_residual": Signal("N, N m", "tau_allocated - tau_demand", "dof"),
    "allocation_status": Signal("", "allocator status (ok, saturated, dof_lost, inaccurate, "
                                "fallback)", "time"),
    "saturated": Signal("", "thrusters the allocator put at a thrust bound", "thruster"),
    "effectiveness_estimate": Signal("-", "effectiveness the allocator believes "
                                     "(health estimate)", "thruster"),
    "thrust_scale": Signal("-", "true share of the nominal thrust delivered (fault state)",
                           "thruster"),
    "energy": Signal("J", "electrical energy drawn since the start, integral of sum V i_a",
                     "time"),
    "solve_time": Signal("s", "wall time of the allocation at t_k", "time"),
}

_CSV_NAMES = {
    "n": ("n", "rps"), "voltage": ("V", "V"), "armature_current": ("i", "A"),
    "thrust": ("T", "N"), "thrust_command": ("Tcmd", "N"), "saturated": ("sat", ""),
    "effectiveness_estimate": ("e_est", ""), "thrust_scale": ("s_T", ""),
}
_CSV_DOF = {"tau_demand": "demand", "tau_allocated": "allocated",
            "tau_delivered": "delivered", "allocation_residual": "residual"}



def _unit_tag(unit: str) -> str:
    return unit.replace("/", "_").replace(" ", "")


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time series of one closed-loop run, one row per control instant.

    Attributes
    ----------
    t : (K,) ndarray
        Time [s].
    eta, nu, eta_ref : (K, 6) ndarray
        Pose, body velocity and pose reference [m, rad], [m/s, rad/s].
    n, voltage, armature_current, thrust, thrust_command : (K, m) ndarray
        [rps], [V], [A], [N], [N]; see :data:`SIGNALS`.
    tau_demand, tau_allocated, tau_delivered, allocation_residual : (K, 6) ndarray
        [N, N m].
    allocation_status : (K,) ndarray of str
    saturated : (K, m) ndarray of bool
    effectiveness_estimate, thrust_scale : (K, m) ndarray
        [-].
    energy : (K,) ndarray
        Cumulative electrical energy [J].
    solve_time : (K,) ndarray
        [s].
    metadata : dict
        Scenario, vehicle, allocator, thruster names, faults, options, wall time (JSON-able).
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    nu: NDArray[np.float64]
    eta_ref: NDArray[np.float64]
    n: NDArray[np.float64]
    voltage: NDArray[np.float64]
    armature_current: NDArray[np.float64]
    thrust: NDArray[np.float64]
    thrust_command: NDArray[np.float64]
    tau_demand: NDArray[np.float64]
    tau_allocated: NDArray[np.float64]
    tau_delivered: NDArray[np.float64]
    allocation_residual: NDArray[np.float64]
    allocation_status: NDArray[np.str_]
    saturated: NDArray[np.bool_]
    effectiveness_estimate: NDArray[np.float64]
    thrust_scale: NDArray[np.float64]
    energy: NDArray[np.float64]
    solve_time: NDArray[np.float64]
    metadata: dict[str, Any] = field(default_factory=dict)

    # -- derived quantities ----------------------------------------------------------------
    @property
    def thruster_names(self) -> tuple[str, ...]:
        """Thruster names, ``T1..Tm`` unless the metadata says otherwise."""
        names = self.metadata.get("thruster_names")
        return tuple(names) if names else tuple(f"T{i + 1}" for i in range(self.n.shape[1]))

    @property
    def fault_times(self) -> list[float]:
        """Times of the faults in the metadata [s]."""
        return sorted({float(f["time"]) for f in self.metadata.get("faults", [])})

    def error(self) -> NDArray[np.float64]:
        """Tracking error ``eta - eta_ref`` (K, 6) [m, rad], angles wrapped to (-pi, pi].

        The roll column is the roll angle itself (roll has no reference; 0 is where the
        restoring moment holds it).
        """
        e = self.eta - self.eta_ref
        e[:, 3] = self.eta[:, 3]
        e[:, 3:] = np.pi - np.mod(np.pi - e[:, 3:], 2.0 * np.pi)
        return e

    def cross_track_error(self) -> NDArray[np.float64]:
        """Distance from the vehicle to the geometric path, (K,) [m].

        The path is the polyline through ``metadata["path"]["waypoints_m"]`` (written by
        :func:`~auvctl.simulation.simulate`); unlike :meth:`error` it does not depend on where
        the time-parameterised reference point is, only on how far the vehicle is from the
        path (:func:`auvctl.guidance.distance_to_polyline`).

        Raises
        ------
        InputError
            If the metadata has no path.
        """
        from .guidance import distance_to_polyline

        wp = (self.metadata.get("path") or {}).get("waypoints_m")
        if not wp:
            raise InputError("cross-track error: the result's metadata has no path "
                             "(metadata['path']['waypoints_m'])")
        return distance_to_polyline(self.eta[:, :3], np.asarray(wp, dtype=float))

    def metrics(self) -> dict[str, Any]:
        """Summary numbers of the run (plain floats, JSON-able).

        Returns
        -------
        dict
            ``max_abs_error_m`` and ``rms_error_m`` ({"x", "y", "z"}) [m],
            ``max_position_error_norm_m`` [m], ``final_position_error_m`` (norm at the end)
            [m], ``max_cross_track_m`` and ``rms_cross_track_m`` (distance to the geometric
            path, :meth:`cross_track_error`; None without a path) [m],
            ``max_abs_heading_error_rad`` (from the heading reference, which a fault-aware
            guidance commands), ``max_abs_pitch_error_rad``,
            ``max_abs_roll_rad`` [rad], ``saturated_time_s`` (time with any thruster at a
            bound) [s], ``energy_J`` [J], ``max_abs_thrust_N`` per thruster [N],
            ``allocation_status_counts`` (control instants per status), ``duration_s``,
            ``wall_time_s`` and ``real_time_factor`` (simulated / wall time).
        """
        e = self.error()
        pos = e[:, :3]
        dt = np.diff(self.t)
        sat_any = np.any(self.saturated[:-1], axis=1) if len(self.t) > 1 else np.zeros(0, bool)
        statuses, counts = np.unique(self.allocation_status, return_counts=True)
        duration = float(self.t[-1] - self.t[0])
        wall = self.metadata.get("wall_time_s")
        try:
            xte = self.cross_track_error()
            max_xte, rms_xte = float(np.max(xte)), float(np.sqrt(np.mean(xte ** 2)))
        except InputError:
            max_xte = rms_xte = None
        return {
            "max_abs_error_m": dict(zip("xyz", np.max(np.abs(pos), axis=0).tolist(),
                                        strict=True)),
            "rms_error_m": dict(zip("xyz", np.sqrt(np.mean(pos**2, axis=0)).tolist(),
                                    strict=True)),
            "max_position_error_norm_m": float(np.max(np.linalg.norm(pos, axis=1))),
            "final_position_error_m": float(np.linalg.norm(pos[-1])),
            "max_cross_track_m": max_xte,
            "rms_cross_track_m": rms_xte,
            "max_abs_heading_error_rad": float(np.max(np.abs(e[:, 5]))),
            "max_abs_pitch_error_rad": float(np.max(np.abs(e[:, 4]))),
            "max_abs_roll_rad": float(np.max(np.abs(e[:, 3]))),
            "saturated_time_s": float(np.sum(dt[sat_any])),
            "energy_J": float(self.energy[-1]),
            "max_abs_thrust_N": dict(zip(self.thruster_names,
                                         np.max(np.abs(self.thrust), axis=0).tolist(),
                                         strict=True)),
            "allocation_status_counts": {str(s): int(c) for s, c in
                                         zip(statuses, counts, strict=True)},
            "duration_s": duration,
            "wall_time_s": None if wall is None else float(wall),
            "real_time_factor": (None if not wall else duration / float(wall)),
        }

    def window(self, t_start: float, t_end: float) -> SimulationResult:
        """The rows with ``t_start <= t <= t_end`` (for metrics over part of a run)."""
        keep = (self.t >= t_start) & (self.t <= t_end)
        if not np.any(keep):
            raise InputError(f"window [{t_start:g}, {t_end:g}] s holds no sample of a run "
                             f"over [{self.t[0]:g}, {self.t[-1]:g}] s")
        arrays = {name: getattr(self, name)[keep] for name in SIGNALS}
        e0 = self.energy[keep][0]
        arrays["energy"] = arrays["energy"] - e0
        return SimulationResult(**arrays, metadata=dict(self.metadata))

    # -- files ---------------------------------------------------------------------------
    def signal_info(self) -> dict[str, dict[str, Any]]:
        """Unit, column names and description of every signal (as written to JSON)."""
        names = list(self.thruster_names)
        info = {}
        for name, sig in SIGNALS.items():
            if sig.per == "dof":
                cols = list(_TAU if name.startswith(("tau", "allocation")) else
                            (_NU if name == "nu" else _ETA))
            elif sig.per == "thruster":
                cols = names
            else:
                cols = [name]
            info[name] = {"unit": sig.unit, "columns": cols, "description": sig.description}
        return info

    def save(self, stem: str | Path) -> list[Path]:
        """Write ``<stem>.npz`` and ``<stem>.json`` (see the module docstring).

        Parameters
        ----------
        stem : str or pathlib.Path
            Path without suffix, e.g. ``out/case2/result``.

        Returns
        -------
        list of pathlib.Path
            The two files written.
        """
        stem = Path(stem)
        npz = stem.with_name(stem.name + ".npz")
        js = stem.with_name(stem.name + ".json")
        np.savez_compressed(npz, **{name: getattr(self, name) for name in SIGNALS})
        doc = {
            "format": RESULT_FORMAT,
            "version": RESULT_VERSION,
            "metadata": self.metadata,
            "metrics": self.metrics(),
            "signals": self.signal_info(),
        }
        js.write_text(json.dumps(to_jsonable(doc), indent=2) + "\n")
        return [npz, js]

    @classmethod
    def load(cls, stem: str | Path) -> SimulationResult:
        """Read a result written by :meth:`save`.

        Parameters
        ----------
        stem : str or pathlib.Path
            The path given to :meth:`save`, or either file's path.

        Raises
        ------
        ParameterError
            If a file is missing, is not an auvctl result, or lacks a signal.
        """
        stem = Path(stem)
        if stem.suffix in (".npz", ".json"):
            stem = stem.with_suffix("")
        npz = stem.with_name(stem.name + ".npz")
        js = stem.with_name(stem.name + ".json")
        for path in (npz, js):
            if not path.is_file():
                raise ParameterError(f"{path}: no such file (a result is a .npz + .json pair)")
        doc = json.loads(js.read_text())
        if doc.get("format") != RESULT_FORMAT:
            raise ParameterError(f"{js}: not an auvctl simulation result (format "
                                 f"{doc.get('format')!r}, expected {RESULT_FORMAT!r})")
        if doc.get("version") != RESULT_VERSION:
            raise ParameterError(f"{js}: result version {doc.get('version')!r}; this auvctl "
                                 f"reads version {RESULT_VERSION}")
        with np.load(npz, allow_pickle=False) as data:
            missing = [name for name in SIGNALS if name not in data]
            if missing:
                raise ParameterError(f"{npz}: missing signal(s) {', '.join(missing)}")
            arrays = {name: np.array(data[name]) for name in SIGNALS}
        return cls(**arrays, metadata=doc.get("metadata", {}))

    def columns(self) -> dict[str, NDArray]:
        """Every scalar series keyed by its CSV column name (with unit)."""
        cols: dict[str, NDArray] = {"t_s": self.t}
        for prefix, arr, labels, units in (("", self.eta, _ETA, _ETA_UNITS),
                                           ("ref_", self.eta_ref, _ETA, _ETA_UNITS),
                                           ("", self.nu, _NU, _NU_UNITS)):
            for j, (lab, unit) in enumerate(zip(labels, units, strict=True)):
                if prefix == "ref_" and lab == "phi":
                    continue
                cols[f"{prefix}{lab}_{_unit_tag(unit)}"] = arr[:, j]
        for name, (short, unit) in _CSV_NAMES.items():
            arr = getattr(self, name)
            for i, tn in enumerate(self.thruster_names):
                cols[f"{short}_{tn}" + (f"_{_unit_tag(unit)}" if unit else "")] = arr[:, i]
        for name, tag in _CSV_DOF.items():
            arr = getattr(self, name)
            for j, (lab, unit) in enumerate(zip(_TAU, _TAU_UNITS, strict=True)):
                cols[f"{lab}_{tag}_{_unit_tag(unit)}"] = arr[:, j]
        cols["energy_J"] = self.energy
        cols["solve_time_s"] = self.solve_time
        cols["allocation_status"] = self.allocation_status
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Write every scalar series as CSV, one row per control instant; return the path."""
        path = Path(path)
        cols = self.columns()
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols.keys())
            data = list(cols.values())
            for k in range(len(self.t)):
                w.writerow([(f"{c[k]:.9g}" if c.dtype.kind == "f" else
                             (int(c[k]) if c.dtype.kind == "b" else c[k])) for c in data])
        return path
