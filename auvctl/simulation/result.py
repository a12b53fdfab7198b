"""The result of a closed-loop simulation: named time series with units, metrics, files.

A :class:`SimulationResult` holds one row per control instant ``t_k`` (the controller's
sampling times, plus the final time). Each signal is listed in :data:`SIGNALS` with its
unit, its columns and what it means. Signals held over an interval (the voltage, the
allocation) are the values chosen at ``t_k`` and applied on ``[t_k, t_k+1)``; the state and
the quantities computed from it (thrust, armature current, delivered force) are their
values at ``t_k``.

Files (:meth:`SimulationResult.save`, :meth:`SimulationResult.load`):

``<stem>.npz``
    One array per signal, under the signal's name (numpy's compressed ``.npz``, zlib
    level 1).
``<stem>.json``
    ``{"format": "auvctl-simulation-result", "version": 2, "run": {...}, "metadata": {...},
    "metrics": {...}, "signals": {name: {"unit", "columns", "description"}}}``; ``run``
    holds the typed facts of the run (:data:`RUN_FIELDS`: vehicle, thruster names and
    bounds, allocator, faults, ...). Version-1 files, which kept those facts in
    ``metadata``, load too.
``<stem>.csv`` (:meth:`SimulationResult.to_csv`)
    One column per scalar series, named with its unit (``x_m``, ``n_T1_rps``,
    ``X_demand_N``, ...); the allocation status as text. For spreadsheets; it does not load
    back (use the ``.npz`` + ``.json`` pair).

Frames and units: NED pose [m, rad], body velocity [m/s, rad/s], forces in the body frame
[N, N m], thrusters named ``T1..Tm``.
"""

from __future__ import annotations

import csv
import io
import json
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._files import atomic_write, read_bounded, read_text_bounded, staged, write_text
from .._json import to_jsonable
from ..exceptions import InputError, ParameterError
from ..faults import FaultRecord
from ..kinematics import (
    DOF_NAMES,
    DOF_UNITS,
    ETA_NAMES,
    ETA_UNITS,
    NU_NAMES,
    NU_UNITS,
    wrap_angle,
)

__all__ = ["SimulationResult", "SIGNALS", "Signal", "RUN_FIELDS",
           "RESULT_FORMAT", "RESULT_VERSION"]

RESULT_FORMAT = "auvctl-simulation-result"
RESULT_VERSION = 2
#: Largest result record read back [bytes] (the metadata and metrics: a few kB).
MAX_RESULT_JSON_BYTES = 16 * 2**20
#: Largest signal file read back [bytes] (a 500 s run at 100 Hz is about 1 MB compressed;
#: a file this large is not one auvctl wrote).$
MAX_RESULT_NPZ_BYTES = 2 * 2**30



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
    "voltage": Signal("V", "voltage commanded on [t_k, t_k+1), within +-min(V_limit, V_max) "
                      "(a driver with a current limit applies less while it acts)",
                      "thruster"),
    "armature_current": Signal("A", "armature current at t_k under the applied voltage "
                               "(within the driver's current limit, if any)", "thruster"),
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
    "solve_time": Signal("s", "wall time of the allocation at t_k (NaN where it ran inside "
                         "the compiled loop)", "time"),
}

_CSV_NAMES = {
    "n": ("n", "rps"), "voltage": ("V", "V"), "armature_current": ("i", "A"),
    "thrust": ("T", "N"), "thrust_command": ("Tcmd", "N"), "saturated": ("sat", ""),
    "effectiveness_estimate": ("e_est", ""), "thrust_scale": ("s_T", ""),
}
_CSV_DOF = {"tau_demand": "demand", "tau_allocated": "allocated",
            "tau_delivered": "delivered", "allocation_residual": "residual"}



#: The typed facts of a run saved under ``"run"`` in the JSON file, with their units.
RUN_FIELDS: dict[str, str] = {
    "vehicle": "vehicle name",
    "thruster_names": "thruster names, T1..Tm",
    "thrust_min": "lower thrust bound of each thruster the allocator used, healthy [N]",
    "thrust_max": "upper thrust bound of each thruster the allocator used, healthy [N]",
    "V_max": "voltage limit of each thruster [V]",
    "allocator": "allocator name (auvctl.allocation.ALLOCATOR_NAMES)",
    "faults": "the run's faults (FaultRecord)",
    "waypoints": "guidance waypoints in NED (P, 3) [m]",
    "health_estimator": "class of the allocator's health estimator",
    "wall_time_s": "wall-clock time of the run [s]",
    "completed": "whether the run reached its end (false: it stopped early)",
    "stop_reason": "why and when a run stopped early ('' if it completed)",
    "warnings": "what looks broken in the run, one sentence each",
}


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
    vehicle : str
        Vehicle name.
    thruster_names : tuple of str
        Thruster names; ``T1..Tm`` if empty.
    thrust_min, thrust_max : (m,) ndarray
        Lower and upper bound on each thruster's thrust that the allocator used for the
        healthy vehicle [N]: the thruster model at ``V_max`` within the file's
        ``thrust_min_N``/``thrust_max_N`` caps, so asymmetric for a capped thruster; empty
        if unknown. ``thrust_min`` defaults to ``-thrust_max`` (files written before it
        was recorded held the symmetric model bound only).
    V_max : (m,) ndarray
        Voltage limit of each thruster [V]; empty if unknown.
    allocator : str
        Allocator name.
    faults : tuple of FaultRecord
        The run's faults.
    waypoints : (P, 3) ndarray
        Guidance waypoints in NED [m]; empty if unknown.
    health_estimator : str
        Class name of the health estimator the allocator used.
    wall_time_s : float or None
        Wall-clock time of the run [s].
    completed : bool
        False if the run stopped before its end (every thruster lost); the signals then
        end at the last control instant before.
    stop_reason : str
        Why and when it stopped (``""`` if it completed).
    warnings : tuple of str
        What looks broken in the run, one sentence each (empty for a healthy run), found by
        :func:`~auvctl.simulation.diagnostics.run_warnings` when the run ended.
    metadata : dict
        Free JSON-able extras, not read by auvctl: the scenario (name, file, overrides,
        allocator options) and the run's inputs as given (gains, path, integrator, control
        rate, duration, ocean current).
    pwm : (K, m) ndarray, or empty
        The PWM command sent to each ESC [us] (held like ``voltage``, whose duty cycle it
        encodes: :meth:`auvctl.params.Vehicle.pwm_commands`), for a vehicle with identified
        ESC-driven thrusters; shape ``(0, m)`` for the paper's voltage-driven ones.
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
    vehicle: str = ""
    thruster_names: tuple[str, ...] = ()
    thrust_max: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    thrust_min: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    V_max: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    allocator: str = ""
    faults: tuple[FaultRecord, ...] = ()
    waypoints: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    health_estimator: str = ""
    wall_time_s: float | None = None
    completed: bool = True
    stop_reason: str = ""
    warnings: tuple[str, ...] = ()
    metadata: dict[str, Any] = field(default_factory=dict)
    pwm: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))

    def __post_init__(self) -> None:
        m = self.n.shape[1] if self.n.ndim == 2 else 0
        names = tuple(self.thruster_names) or tuple(f"T{i + 1}" for i in range(m))
        if len(names) != m:
            raise InputError(f"thruster_names: expected {m} names (one per column of n), "
                             f"got {len(names)}")
        object.__setattr__(self, "thruster_names", names)
        for name in ("thrust_max", "thrust_min", "V_max"):
            arr = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if arr.size not in (0, m):
                raise InputError(f"{name}: expected {m} values (one per thruster) or none, "
                                 f"got {arr.size}")
            object.__setattr__(self, name, arr)
        if self.thrust_min.size == 0:
            object.__setattr__(self, "thrust_min", -self.thrust_max)
        elif self.thrust_max.size == 0:
            raise InputError("thrust_min: given without thrust_max; expected both bounds "
                             "or thrust_max alone")
        if np.any(self.thrust_min > 0) or np.any(self.thrust_max < 0):
            raise InputError(f"thrust bounds: expected thrust_min <= 0 <= thrust_max, got "
                             f"{self.thrust_min.tolist()} .. {self.thrust_max.tolist()} N")
        object.__setattr__(self, "waypoints",
                           np.asarray(self.waypoints, dtype=float).reshape(-1, 3))
        object.__setattr__(self, "faults", tuple(self.faults))
        pwm = np.asarray(self.pwm, dtype=float)
        if pwm.size == 0:
            pwm = np.zeros((0, m))
        elif pwm.shape != self.n.shape:
            raise InputError(f"pwm: expected one command per thruster and instant, shape "
                             f"{self.n.shape}, or none; got shape {pwm.shape}")
        object.__setattr__(self, "pwm", pwm)
        object.__setattr__(self, "warnings", tuple(str(w) for w in self.warnings))

    def __repr__(self) -> str:
        m = len(self.thruster_names)
        span = f"t = {self.t[0]:g}..{self.t[-1]:g} s" if self.t.size else "no samples"
        faults = ", ".join(f.description or f"{f.thruster} {f.kind} at {f.time:g} s"
                           for f in self.faults) or "no fault"
        end = "completed" if self.completed else f"stopped early: {self.stop_reason}"
        return (f"<SimulationResult of {self.vehicle or 'a vehicle'} ({m} thrusters), "
                f"{len(self.t)} samples, {span}, allocator {self.allocator or '?'}, "
                f"{faults}; {end}>")

    def plot(self, kinds: str | tuple[str, ...] = ("path", "plan", "error", "thrust")
             ) -> dict[str, Any]:
        """Draw the run's standard figures (those of ``auvctl simulate``).

        A convenience over :mod:`auvctl.plotting.simulation`, as python-control's
        ``TimeResponseData.plot`` is over its plotting functions: the result is computed
        first, plotting is separate, and nothing is shown or saved.

        Parameters
        ----------
        kinds : str or tuple of str, default ("path", "plan", "error", "thrust")
            Which figures: ``"path"`` (3-D path, paper Figs. 7 and 10), ``"plan"`` (the
            path from above with heading marks), ``"error"`` (tracking error per DOF, Figs.
            9 and 12), ``"thrust"`` (thrust per thruster, Figs. 8 and 11), ``"pwm"`` (the
            PWM commands, for a vehicle with ESC-driven thrusters).

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            One figure per kind, in the order asked.

        Raises
        ------
        InputError
            For an unknown kind.
        """
        from ..plotting import simulation as plots

        draw = {"path": lambda: plots.path_plot(self).figure,
                "plan": lambda: plots.plan_plot(self).figure,
                "error": lambda: plots.error_plot(self),
                "thrust": lambda: plots.thrust_plot(self),
                "pwm": lambda: plots.pwm_plot(self)}
        asked = (kinds,) if isinstance(kinds, str) else tuple(kinds)
        unknown = [k for k in asked if k not in draw]
        if unknown:
            raise InputError(f"plot: unknown kind {unknown[0]!r}; expected some of "
                             f"{', '.join(draw)}")
        return {k: draw[k]() for k in asked}

    # -- derived quantities ----------------------------------------------------------------
    def error(self) -> NDArray[np.float64]:
        """Tracking error ``eta - eta_ref`` (K, 6) [m, rad], angles wrapped to (-pi, pi].

        The roll column is the roll angle itself (roll has no reference; 0 is where the
        restoring moment holds it).
        """
        e = self.eta - self.eta_ref
        e[:, 3] = self.eta[:, 3]
        e[:, 3:] = wrap_angle(e[:, 3:])
        return e

    def cross_track_error(self) -> NDArray[np.float64]:
        """Distance from the vehicle to the geometric path, (K,) [m].

        The path is the polyline through :attr:`waypoints`; unlike :meth:`error` it does not
        depend on where the time-parameterised reference point is, only on how far the
        vehicle is from the path (:func:`auvctl.guidance.distance_to_polyline`).

        Raises
        ------
        InputError
            If the result has no waypoints.
        """
        from ..guidance import distance_to_polyline

        if len(self.waypoints) == 0:
            raise InputError("cross-track error: the result has no waypoints (the path it "
                             "followed is unknown)")
        return distance_to_polyline(self.eta[:, :3], self.waypoints)

    def metrics(self) -> dict[str, Any]:
        """Summary numbers of the run (plain floats, JSON-able).

        Returns
        -------
        dict
            ``max_abs_error_m`` and ``rms_error_m`` ({"x", "y", "z"}) [m],
            ``max_position_error_norm_m`` [m], ``final_position_error_m`` (norm at the end)
            [m], ``max_cross_track_m`` and ``rms_cross_track_m`` (distance to the geometric
            path, :meth:`cross_track_error`; None without waypoints) [m],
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
        wall = self.wall_time_s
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
        if self.pwm.size:
            arrays["pwm"] = self.pwm[keep]
        e0 = self.energy[keep][0]
        arrays["energy"] = arrays["energy"] - e0
        return replace(self, **arrays, metadata=dict(self.metadata))

    # -- files ---------------------------------------------------------------------------
    def run_info(self) -> dict[str, Any]:
        """The typed facts of the run (:data:`RUN_FIELDS`) as plain JSON-able values."""
        return {"vehicle": self.vehicle, "thruster_names": list(self.thruster_names),
                "thrust_min": self.thrust_min.tolist(), "thrust_max": self.thrust_max.tolist(),
                "V_max": self.V_max.tolist(),
                "allocator": self.allocator, "faults": [f.to_dict() for f in self.faults],
                "waypoints": self.waypoints.tolist(), "health_estimator": self.health_estimator,
                "wall_time_s": self.wall_time_s, "completed": self.completed,
                "stop_reason": self.stop_reason, "warnings": list(self.warnings)}

    def signal_info(self) -> dict[str, dict[str, Any]]:
        """Unit, column names and description of every signal (as written to JSON)."""
        names = list(self.thruster_names)
        info = {}
        for name, sig in SIGNALS.items():
            if sig.per == "dof":
                cols = list(DOF_NAMES if name.startswith(("tau", "allocation")) else
                            (NU_NAMES if name == "nu" else ETA_NAMES))
            elif sig.per == "thruster":
                cols = names
            else:
                cols = [name]
            info[name] = {"unit": sig.unit, "columns": cols, "description": sig.description}
        return info

    def save(self, stem: str | Path) -> list[Path]:
        """Write ``<stem>.npz`` and ``<stem>.json`` (see the module docstring), as a pair.

        Both files are written into a staging folder of ours next to them and swapped in
        together (:func:`auvctl._files.staged`): a kill, a full disk or an error leaves the
        previous pair whole, never a new ``.npz`` beside an old ``.json``.

        Parameters
        ----------
        stem : str or pathlib.Path
            Path without suffix, e.g. ``out/case2/result``.

        Returns
        -------
        list of pathlib.Path
            The two files written.

        Raises
        ------
        OutputExistsError
            If either file is a symlink, FIFO, device or folder.
        """
        stem = Path(stem)
        npz = stem.with_name(stem.name + ".npz")
        js = stem.with_name(stem.name + ".json")
        doc = {
            "format": RESULT_FORMAT,
            "version": RESULT_VERSION,
            "run": self.run_info(),
            "metadata": self.metadata,
            "metrics": self.metrics(),
            "signals": self.signal_info(),
        }
        with staged(stem.parent, [npz.name, js.name]) as staging:
            arrays = {name: getattr(self, name) for name in SIGNALS}
            if self.pwm.size:
                arrays["pwm"] = self.pwm
            _write_npz(staging / npz.name, arrays)
            write_text(staging / js.name, json.dumps(to_jsonable(doc), indent=2) + "\n")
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
            if not path.exists():
                raise ParameterError(f"{path}: no such file (a result is a .npz + .json pair)")
        try:
            doc = json.loads(read_text_bounded(js, MAX_RESULT_JSON_BYTES,
                                               what="result record"))
        except ValueError as exc:  # ParameterError (read) or JSONDecodeError
            raise ParameterError(f"{js}: not an auvctl simulation result ({exc})") from exc
        if not isinstance(doc, dict) or doc.get("format") != RESULT_FORMAT:
            doc = doc if isinstance(doc, dict) else {}
            raise ParameterError(f"{js}: not an auvctl simulation result (format "
                                 f"{doc.get('format')!r}, expected {RESULT_FORMAT!r})")
        version = doc.get("version")
        if version not in (1, RESULT_VERSION):
            raise ParameterError(f"{js}: result version {version!r}; this auvctl reads "
                                 f"versions 1 and {RESULT_VERSION}")
        metadata = dict(doc.get("metadata", {}))
        try:
            run = doc["run"] if version == RESULT_VERSION else _run_from_v1(metadata)
            typed = {
                "vehicle": str(run.get("vehicle", "")),
                "thruster_names": tuple(run.get("thruster_names") or ()),
                "thrust_max": np.array(run.get("thrust_max") or [], dtype=float),
                "thrust_min": np.array(run.get("thrust_min") or [], dtype=float),
                "V_max": np.array(run.get("V_max") or [], dtype=float),
                "allocator": str(run.get("allocator", "")),
                "faults": tuple(FaultRecord.from_dict(f) for f in run.get("faults") or ()),
                "waypoints": np.array(run.get("waypoints") or np.zeros((0, 3)), dtype=float),
                "health_estimator": str(run.get("health_estimator", "")),
                "wall_time_s": (None if run.get("wall_time_s") is None
                                else float(run["wall_time_s"])),
                "completed": bool(run.get("completed", True)),
                "stop_reason": str(run.get("stop_reason", "")),
                "warnings": tuple(str(w) for w in run.get("warnings") or ()),
            }
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError(f"{js}: malformed run record ({type(exc).__name__}: {exc}); "
                                 f"expected the fields {', '.join(RUN_FIELDS)}") from exc
        import io

        raw = read_bounded(npz, MAX_RESULT_NPZ_BYTES, what="result's signals")
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            missing = [name for name in SIGNALS if name not in data]
            if missing:
                raise ParameterError(f"{npz}: missing signal(s) {', '.join(missing)}")
            arrays = {name: np.array(data[name]) for name in SIGNALS}
            if "pwm" in data:  # written for a vehicle with ESC-driven thrusters
                arrays["pwm"] = np.array(data["pwm"])
        try:
            return cls(**arrays, **typed, metadata=metadata)
        except InputError as exc:
            raise ParameterError(f"{js}: {exc}") from exc

    def columns(self) -> dict[str, NDArray]:
        """Every scalar series keyed by its CSV column name (with unit)."""
        cols: dict[str, NDArray] = {"t_s": self.t}
        for prefix, arr, labels, units in (("", self.eta, ETA_NAMES, ETA_UNITS),
                                           ("ref_", self.eta_ref, ETA_NAMES, ETA_UNITS),
                                           ("", self.nu, NU_NAMES, NU_UNITS)):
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
            for j, (lab, unit) in enumerate(zip(DOF_NAMES, DOF_UNITS, strict=True)):
                cols[f"{lab}_{tag}_{_unit_tag(unit)}"] = arr[:, j]
        if self.pwm.size:
            for i, tn in enumerate(self.thruster_names):
                cols[f"PWM_{tn}_us"] = self.pwm[:, i]
        cols["energy_J"] = self.energy
        cols["solve_time_s"] = self.solve_time
        cols["allocation_status"] = self.allocation_status
        return cols

    def to_pandas(self):
        """Every scalar series as a :class:`pandas.DataFrame` indexed by time ``t_s`` [s].

        The columns are those of :meth:`columns` (the CSV's: ``x_m``, ``u_m_s``,
        ``T_T1_N``, ``X_demand_N`` ..., each with its unit), the values the result's
        own arrays (no rounding); pandas is imported when called (python-control's
        convention). The run facts (vehicle, allocator, faults) are in ``DataFrame.attrs``.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'auvctl[pandas]'``).
        """
        from ..tables import import_pandas

        pd = import_pandas("SimulationResult.to_pandas")
        cols = self.columns()
        t = cols.pop("t_s")
        df = pd.DataFrame(cols, index=pd.Index(t, name="t_s"))
        df.attrs.update(self.run_info())
        return df

    def to_csv(self, path: str | Path) -> Path:
        """Write every scalar series as CSV, one row per control instant; return the path.

        Floats are written as ``%.9g``, flags as ``0``/``1``, text as it is (quoted by the
        :mod:`csv` rules where it holds a comma, quote or line end).
        """
        path = Path(path)
        cols = self.columns()
        # One printf-style format per row over Python scalars (tolist): the same text as
        # ``f"{x:.9g}"`` per value through ``csv.writer``, about twice as fast. A text
        # column that would need quoting goes through ``csv.writer`` instead.
        plain = all(c.dtype.kind in "fb" or not any(
            ch in str(x) for x in c.tolist() for ch in ',"\r\n') for c in cols.values())
        with atomic_write(path, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols.keys())
            if plain:
                row = ",".join("%.9g" if c.dtype.kind == "f" else "%d" if c.dtype.kind == "b"
                               else "%s" for c in cols.values()) + "\r\n"
                fh.write("".join([row % values for values in
                                  zip(*[c.tolist() for c in cols.values()], strict=True)]))
            else:
                data = [[f"{x:.9g}" for x in c.tolist()] if c.dtype.kind == "f" else
                        [int(x) for x in c.tolist()] if c.dtype.kind == "b" else c.tolist()
                        for c in cols.values()]
                w.writerows(zip(*data, strict=True))
        return path


def _write_npz(path: Path, arrays: dict[str, NDArray]) -> None:
    """``numpy.savez_compressed`` at zlib level 1 (numpy's uses 6): the same ``.npz``
    format, read by :func:`numpy.load`; float signals barely compress further (1.96 MB
    against 1.93 MB for the paper's Case 2) and it writes in about half the time."""
    with atomic_write(path, "wb") as fh, zipfile.ZipFile(
            fh, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for name, value in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asanyarray(value), allow_pickle=False)
            zf.writestr(name + ".npy", buf.getvalue())


def _run_from_v1(metadata: dict[str, Any]) -> dict[str, Any]:
    """The typed run facts of a version-1 file, taken out of its ``metadata``."""
    run = {"vehicle": metadata.pop("vehicle", ""),
           "thruster_names": metadata.pop("thruster_names", None),
           "thrust_max": metadata.pop("thrust_max_N", None),
           "V_max": metadata.pop("V_max_V", None),
           "allocator": metadata.pop("allocator", ""),
           "faults": metadata.pop("faults", None),
           "health_estimator": metadata.pop("health_estimator", ""),
           "wall_time_s": metadata.pop("wall_time_s", None)}
    run["waypoints"] = (metadata.get("path") or {}).get("waypoints_m")
    return run
