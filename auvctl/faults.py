"""Thruster faults: what breaks, when, and when the allocator learns of it.

Two separate paths, as in a real vehicle:

1. **The true condition** of each thruster (:class:`ThrusterCondition`) changes the physics
   the simulator integrates. Per thruster it holds four modifiers of the nominal DC-motor +
   propeller model of :mod:`auvctl.thruster`:

   - ``thrust_scale`` ``s_T``: delivered thrust ``T = s_T Tnn |n| n`` (0: no thrust reaches
     the vehicle, the paper's ``F_i = 0``; between 0 and 1: a loss of effectiveness);
   - ``torque_scale`` ``s_Q``: propeller load torque ``Q = s_Q Qnn |n| n`` (0: propeller lost,
     the motor runs unloaded; > 1: a fouled propeller);
   - ``resistance_scale`` ``s_R``: armature resistance ``s_R Ra`` (a winding or connector
     fault);
   - ``jammed``: the rotor is held at ``n = 0`` whatever the voltage (it then draws the
     stall current ``V / (s_R Ra)``).

   A :class:`FaultSchedule` lists :class:`ThrusterFault` events; the condition at time ``t``
   applies every fault whose time is ``<= t``. A later fault on the same thruster replaces
   the modifiers of an earlier one (it describes the thruster's new state, not an extra
   degradation).

2. **The health estimate** (:class:`~auvctl.health.ThrusterHealth`) is what the allocator
   believes (:mod:`auvctl.health`). It comes from a :class:`~auvctl.health.HealthEstimator`,
   which sees only measurements (:class:`~auvctl.health.ThrusterMeasurement`).
   :class:`~auvctl.health.OracleHealthEstimator` is the paper's assumption -- it knows each
   fault at once -- optionally after a per-fault detection delay; a fault detector replaces
   it without touching the simulator.

Fault kinds are entries of :data:`FAULT_KINDS`: a :class:`FaultKind` says which options a
fault of that kind takes (with defaults), which modifiers it sets, and what a perfect
detector would report. Two kinds are the paper's: ``"total"`` (no thrust) and
``"partial"`` (thrust reduced to a share ``effectiveness``); both leave the motor's load as
it was, so they do not show in the motor current. The fault library adds the physical
faults behind them, each with its current signature (:mod:`auvctl.detection`):
``"dead"`` (drive lost: open circuit), ``"lost_propeller"``, ``"jammed"``, ``"fouled"``,
``"damaged_propeller"`` and ``"flooded"``. Adding a kind is adding an entry; the scenario
loader reads each kind's options by name.

A fault may end (``end_time``): from then on its thruster is back to the condition the
earlier faults give it (an intermittent fault, a rope that comes free).

Thrusters are 0-based in code and ``T1..Tm`` in every message.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import ParameterError
from .params import Vehicle
from .thruster import ThrusterParams, per_thruster, rotor_coefficients

__all__ = [
    "ThrusterCondition",
    "FaultKind",
    "FAULT_KINDS",
    "ThrusterFault",
    "FaultSchedule",
    "condition_for",
    "FaultRecord",
]

_MODIFIERS = ("thrust_scale", "torque_scale", "resistance_scale", "jammed")


def _readonly(a: NDArray) -> NDArray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ThrusterCondition:
    """The true physical condition of each of ``m`` thrusters (the simulator's plant).

    Parameters
    ----------
    thrust_scale : (m,) array_like
        Factor on the delivered thrust, ``>= 0`` [-].
    torque_scale : (m,) array_like
        Factor on the propeller load torque ``Qnn``, ``>= 0`` [-].
    resistance_scale : (m,) array_like
        Factor on the armature resistance ``Ra``, ``> 0`` [-].
    jammed : (m,) array_like of bool
        Rotor held at rest.
    """

    thrust_scale: NDArray[np.float64]
    torque_scale: NDArray[np.float64]
    resistance_scale: NDArray[np.float64]
    jammed: NDArray[np.bool_]

    def __post_init__(self) -> None:
        ts = np.asarray(self.thrust_scale, dtype=float)
        qs = np.asarray(self.torque_scale, dtype=float)
        rs = np.asarray(self.resistance_scale, dtype=float)
        jam = np.asarray(self.jammed, dtype=bool)
        if not (ts.shape == qs.shape == rs.shape == jam.shape) or ts.ndim != 1:
            raise ParameterError("ThrusterCondition: expected four (m,) arrays of one shape")
        for name, arr, strict in (("thrust_scale", ts, False), ("torque_scale", qs, False),
                                  ("resistance_scale", rs, True)):
            if not np.all(np.isfinite(arr)) or np.any(arr <= 0 if strict else arr < 0):
                raise ParameterError(f"ThrusterCondition: {name}: expected "
                                     f"{'positive' if strict else 'non-negative'} finite "
                                     f"values, got {arr.tolist()}")
        object.__setattr__(self, "thrust_scale", _readonly(ts))
        object.__setattr__(self, "torque_scale", _readonly(qs))
        object.__setattr__(self, "resistance_scale", _readonly(rs))
        object.__setattr__(self, "jammed", _readonly(jam))

    @classmethod
    def nominal(cls, m: int) -> ThrusterCondition:
        """``m`` thrusters in their nominal condition (every scale 1, none jammed)."""
        return cls(np.ones(m), np.ones(m), np.ones(m), np.zeros(m, dtype=bool))

    @property
    def n_thrusters(self) -> int:
        """Number of thrusters ``m``."""
        return int(self.thrust_scale.size)

    @property
    def is_nominal(self) -> bool:
        """True if no thruster is modified."""
        return bool(np.all(self.thrust_scale == 1) and np.all(self.torque_scale == 1)
                    and np.all(self.resistance_scale == 1) and not np.any(self.jammed))

    def with_modifiers(self, index: int, modifiers: Mapping[str, float | bool]) -> (
            ThrusterCondition):
        """A copy in which thruster ``index`` (0-based) has ``modifiers`` and otherwise its
        nominal condition (a new fault replaces an earlier one on the same thruster)."""
        arrays = {name: np.array(getattr(self, name)) for name in _MODIFIERS}
        unknown = set(modifiers) - set(_MODIFIERS)
        if unknown:
            raise ParameterError(f"ThrusterCondition: unknown modifier(s) {sorted(unknown)}; "
                                 f"expected {', '.join(_MODIFIERS)}")
        for name in _MODIFIERS:
            arrays[name][index] = modifiers.get(name, name != "jammed")
        return ThrusterCondition(**arrays)

    def resistance_params(self, p: ThrusterParams) -> ThrusterParams:
        """``p`` with ``Ra`` scaled by ``resistance_scale`` (the other modifiers are not
        parameters of :class:`~auvctl.thruster.ThrusterParams`)."""
        if np.all(self.resistance_scale == 1):
            return p
        return replace(p, Ra=per_thruster(p.Ra, self.n_thrusters) * self.resistance_scale)

    def rotor_coefficients(self, p: ThrusterParams) -> tuple[NDArray, NDArray, NDArray]:
        """Coefficients of the rotor ODE ``dn/dt = a V - b n - c |n| n`` per thruster under
        this condition (:func:`auvctl.thruster.rotor_coefficients` with ``s_R`` and ``s_Q``).
        """
        return rotor_coefficients(p, self.n_thrusters, self.resistance_scale, self.torque_scale)


@dataclass(frozen=True)
class FaultKind:
    """A kind of thruster fault.

    Attributes
    ----------
    name : str
        Name used in scenario files (``kind = "total"``).
    description : str
        One line for listings and docs.
    options : Mapping[str, float]
        Options a fault of this kind takes, with their defaults; all numbers.
    modifiers : callable
        ``modifiers(options) -> dict`` of :class:`ThrusterCondition` modifiers
        (``thrust_scale``, ``torque_scale``, ``resistance_scale``, ``jammed``); omitted ones
        are nominal.
    belief : callable
        ``belief(options) -> (effectiveness, V_limit or None)``: what a perfect detector tells
        the allocator.
    check : callable, optional
        ``check(options) -> str or None``: an error text for invalid options.
    """

    name: str
    description: str
    options: Mapping[str, float]
    modifiers: Callable[[Mapping[str, float]], dict]
    belief: Callable[[Mapping[str, float]], tuple[float, float | None]]
    check: Callable[[Mapping[str, float]], str | None] = field(default=lambda o: None)


def _check_partial(o: Mapping[str, float]) -> str | None:
    e = o["effectiveness"]
    if not 0.0 <= e <= 1.0:
        return f"effectiveness: expected a number in [0, 1], got {e!r}"
    return None


def _check_fouled(o: Mapping[str, float]) -> str | None:
    problem = _check_partial(o)
    if problem:
        return problem
    if not (math.isfinite(o["torque_scale"]) and o["torque_scale"] >= 1.0):
        return (f"torque_scale: expected a number >= 1 (fouling adds load), got "
                f"{o['torque_scale']!r}")
    return None


def _check_flooded(o: Mapping[str, float]) -> str | None:
    r = o["resistance_scale"]
    if not (math.isfinite(r) and r > 0):
        return f"resistance_scale: expected a positive number, got {r!r}"
    return None


#: Armature-resistance factor of a dead drive (open circuit): 24 V / (1e6 x 0.072 ohm) is
#: 0.3 mA, and the motor torque vanishes.
OPEN_CIRCUIT_SCALE = 1e6


#: The fault kinds known to the scenario loader, by name.
FAULT_KINDS: dict[str, FaultKind] = {
    "total": FaultKind(
        name="total",
        description="no thrust reaches the vehicle from the fault time on (paper: F_i = 0)",
        options=MappingProxyType({}),
        modifiers=lambda o: {"thrust_scale": 0.0},
        belief=lambda o: (0.0, None),
    ),
    "partial": FaultKind(
        name="partial",
        description="loss of effectiveness: the thrust is scaled by 'effectiveness' in [0, 1]",
        options=MappingProxyType({"effectiveness": 0.5}),
        modifiers=lambda o: {"thrust_scale": o["effectiveness"]},
        belief=lambda o: (o["effectiveness"], None),
        check=_check_partial,
    ),
    # -- the fault library: physical faults with a current signature ---------------------
    "dead": FaultKind(
        name="dead",
        description="drive or wiring lost (open circuit): no current, no motor torque, no "
                    "thrust; the rotor coasts down",
        options=MappingProxyType({}),
        modifiers=lambda o: {"thrust_scale": 0.0, "resistance_scale": OPEN_CIRCUIT_SCALE},
        belief=lambda o: (0.0, None),
    ),
    "lost_propeller": FaultKind(
        name="lost_propeller",
        description="propeller lost: no thrust and no load torque; the motor runs free and "
                    "its current drops to the no-load value",
        options=MappingProxyType({}),
        modifiers=lambda o: {"thrust_scale": 0.0, "torque_scale": 0.0},
        belief=lambda o: (0.0, None),
    ),
    "jammed": FaultKind(
        name="jammed",
        description="rotor jammed (n = 0): no thrust; the current rises to the stall "
                    "value V / Ra",
        options=MappingProxyType({}),
        modifiers=lambda o: {"thrust_scale": 0.0, "jammed": True},
        belief=lambda o: (0.0, None),
    ),
    "fouled": FaultKind(
        name="fouled",
        description="propeller fouled (rope, seaweed): load torque up by 'torque_scale', "
                    "thrust down to 'effectiveness'",
        options=MappingProxyType({"effectiveness": 0.7, "torque_scale": 1.5}),
        modifiers=lambda o: {"thrust_scale": o["effectiveness"],
                             "torque_scale": o["torque_scale"]},
        belief=lambda o: (o["effectiveness"], None),
        check=_check_fouled,
    ),
    "damaged_propeller": FaultKind(
        name="damaged_propeller",
        description="part of the blades lost: thrust and load torque both scaled by "
                    "'effectiveness' (blade-element theory, to first order)",
        options=MappingProxyType({"effectiveness": 0.5}),
        modifiers=lambda o: {"thrust_scale": o["effectiveness"],
                             "torque_scale": o["effectiveness"]},
        belief=lambda o: (o["effectiveness"], None),
        check=_check_partial,
    ),
    "flooded": FaultKind(
        name="flooded",
        description="water in the motor electronics: armature resistance scaled by "
                    "'resistance_scale'",
        options=MappingProxyType({"resistance_scale": 0.5}),
        modifiers=lambda o: {"resistance_scale": o["resistance_scale"]},
        belief=lambda o: (1.0, None),
        check=_check_flooded,
    ),
}


@dataclass(frozen=True)
class ThrusterFault:
    """One fault event.

    Attributes
    ----------
    thruster : int
        0-based index of the thruster (``T1`` is 0).
    time : float
        When the fault happens [s].
    kind : str
        A key of :data:`FAULT_KINDS`.
    options : Mapping[str, float]
        The kind's options (missing ones take the kind's defaults).
    detection_delay : float, default 0
        Time from the fault until the oracle health estimate reports it [s]; 0 is the
        paper's instant, perfect detection.
    end_time : float or None, default None
        When the fault ends [s] (``None``: never); from then on the thruster is as the
        earlier faults leave it, and the oracle reports the recovery ``detection_delay``
        later.
    """

    thruster: int
    time: float
    kind: str = "total"
    options: Mapping[str, float] = field(default_factory=dict)
    detection_delay: float = 0.0
    end_time: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ParameterError(f"fault kind {self.kind!r} is unknown; expected one of "
                                 f"{', '.join(FAULT_KINDS)}")
        k = FAULT_KINDS[self.kind]
        unknown = set(self.options) - set(k.options)
        if unknown:
            raise ParameterError(
                f"a {self.kind!r} fault takes the options "
                f"{', '.join(k.options) or 'none'}, got {', '.join(sorted(unknown))}")
        opts = {**k.options, **{key: float(v) for key, v in self.options.items()}}
        problem = k.check(opts)
        if problem:
            raise ParameterError(f"{self.kind!r} fault on T{self.thruster + 1}: {problem}")
        for name in ("time", "detection_delay"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or (name == "detection_delay" and value < 0):
                raise ParameterError(f"fault on T{self.thruster + 1}: {name}: expected a "
                                     f"{'non-negative ' if name == 'detection_delay' else ''}"
                                     f"finite number [s], got {value!r}")
            object.__setattr__(self, name, value)
        if self.end_time is not None:
            end = float(self.end_time)
            if not math.isfinite(end) or end <= self.time:
                raise ParameterError(f"fault on T{self.thruster + 1}: end_time: expected a "
                                     f"time after the fault time {self.time:g} s, got "
                                     f"{self.end_time!r}")
            object.__setattr__(self, "end_time", end)
        object.__setattr__(self, "options", MappingProxyType(opts))

    def __reduce__(self) -> tuple:
        # The options are a read-only mapping, which pickle cannot copy: rebuild the fault
        # from plain values (so a scenario or campaign run with faults goes to a worker).
        return (type(self), (self.thruster, self.time, self.kind, dict(self.options),
                             self.detection_delay, self.end_time))

    def active_at(self, t: float) -> bool:
        """Whether the fault acts on the plant at time ``t`` [s]."""
        return self.time <= t and (self.end_time is None or t < self.end_time)

    def known_at(self, t: float) -> bool:
        """Whether the oracle reports the fault at time ``t`` [s]."""
        return self.detection_time <= t and (
            self.end_time is None or t < self.end_time + self.detection_delay)

    @property
    def detection_time(self) -> float:
        """When the oracle reports the fault, ``time + detection_delay`` [s]."""
        return self.time + self.detection_delay

    def modifiers(self) -> dict:
        """The :class:`ThrusterCondition` modifiers this fault sets on its thruster."""
        return FAULT_KINDS[self.kind].modifiers(self.options)

    def belief(self) -> tuple[float, float | None]:
        """``(effectiveness, V_limit or None)`` a perfect detector reports."""
        return FAULT_KINDS[self.kind].belief(self.options)

    def describe(self, names: tuple[str, ...] | None = None) -> str:
        """Text such as ``"T4 total at 100 s"``."""
        name = names[self.thruster] if names else f"T{self.thruster + 1}"
        opts = ", ".join(f"{k} {v:g}" for k, v in self.options.items())
        delay = f", detected after {self.detection_delay:g} s" if self.detection_delay else ""
        if self.end_time is not None:
            delay = f" until {self.end_time:g} s" + delay
        return f"{name} {self.kind}{' (' + opts + ')' if opts else ''} at {self.time:g} s{delay}"


@dataclass(frozen=True)
class FaultSchedule:
    """Fault events in time order.

    Parameters
    ----------
    faults : sequence of ThrusterFault
        Sorted by time on construction (stable, so simultaneous faults keep their order).
    """

    faults: tuple[ThrusterFault, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "faults",
                           tuple(sorted(self.faults, key=lambda f: f.time)))

    def __len__(self) -> int:
        return len(self.faults)

    def validate(self, vehicle: Vehicle, t_start: float, t_end: float) -> None:
        """Check every fault names one of ``vehicle``'s thrusters and falls in
        ``[t_start, t_end]``.

        Raises
        ------
        ParameterError
            Naming the fault and what was expected.
        """
        m = vehicle.n_thrusters
        for i, f in enumerate(self.faults):
            if not 0 <= f.thruster < m:
                raise ParameterError(
                    f"faults[{i}]: vehicle {vehicle.name!r} has no thruster number "
                    f"{f.thruster + 1}; it has {', '.join(vehicle.thruster_names)}")
            if not t_start <= f.time <= t_end:
                raise ParameterError(
                    f"faults[{i}]: time {f.time:g} s is outside the simulation "
                    f"[{t_start:g}, {t_end:g}] s; a fault after the end would never happen")

    def condition_at(self, t: float, m: int) -> ThrusterCondition:
        """True condition of ``m`` thrusters at time ``t`` [s] (faults with ``time <= t``
        that have not ended)."""
        cond = ThrusterCondition.nominal(m)
        for f in self.faults:
            if f.active_at(t):
                cond = cond.with_modifiers(f.thruster, f.modifiers())
        return cond

    def change_times(self) -> list[float]:
        """Sorted distinct times at which the true condition changes [s] (onsets and ends)."""
        return sorted({f.time for f in self.faults}
                      | {f.end_time for f in self.faults if f.end_time is not None})


def condition_for(m: int, faults: dict[int, tuple[str, dict]] | None = None) -> ThrusterCondition:
    """The true condition of ``m`` thrusters with some of them faulty.

    Parameters
    ----------
    m : int
        Number of thrusters.
    faults : dict, optional
        ``{index: (kind, options)}`` with 0-based thruster indices and kinds of
        :data:`FAULT_KINDS` (missing options take the kind's defaults).

    Returns
    -------
    ThrusterCondition

    Raises
    ------
    ParameterError
        For an unknown kind or invalid options.
    """
    cond = ThrusterCondition.nominal(m)
    for index, (kind, options) in (faults or {}).items():
        fault = ThrusterFault(int(index), 0.0, kind, dict(options or {}))
        cond = cond.with_modifiers(int(index), fault.modifiers())
    return cond


@dataclass(frozen=True)
class FaultRecord:
    """One thruster fault of a run, as the result records it.

    Attributes
    ----------
    thruster : str
        Thruster name, e.g. ``"T4"``.
    time : float
        Onset [s].
    kind : str
        Fault kind (a key of :data:`auvctl.faults.FAULT_KINDS`).
    options : dict
        The kind's options, e.g. ``{"effectiveness": 0.5}``.
    detection_delay : float
        Delay before the allocator learns of it [s] (0: at once).
    end_time : float or None
        End of the fault [s]; ``None`` if it lasts.
    description : str
        One line for people, e.g. ``"T4 total at 150 s"``.
    """

    thruster: str
    time: float
    kind: str
    options: dict[str, Any] = field(default_factory=dict)
    detection_delay: float = 0.0
    end_time: float | None = None
    description: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The record as plain JSON-able values."""
        return {"thruster": self.thruster, "time": self.time, "kind": self.kind,
                "options": dict(self.options), "detection_delay": self.detection_delay,
                "end_time": self.end_time, "description": self.description}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FaultRecord:
        """Inverse of :meth:`to_dict`."""
        return cls(thruster=str(data["thruster"]), time=float(data["time"]),
                   kind=str(data["kind"]), options=dict(data.get("options") or {}),
                   detection_delay=float(data.get("detection_delay") or 0.0),
                   end_time=None if data.get("end_time") is None else float(data["end_time"]),
                   description=str(data.get("description", "")))
