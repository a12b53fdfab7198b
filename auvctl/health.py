"""Thruster health: working, failed, or partly failed.

One type, :class:`ThrusterHealth`, is shared by allocation, simulation and reports. Per
thruster it holds

- ``effectiveness`` ``e_i`` in ``[0, 1]``: the share of the nominal model's thrust that reaches
  the vehicle. ``e_i = 1`` is healthy, ``e_i = 0`` is failed (no thrust, paper section IV:
  ``F_i = 0``), values in between model a fouled or damaged propeller. The thrust that acts on
  the vehicle is ``T_i = e_i T_nom,i`` where ``T_nom,i`` is the steady-state thrust of the
  nominal thruster model (:mod:`auvctl.thruster`) at the commanded voltage.
- ``V_limit`` [V]: the largest voltage magnitude the thruster's drive can still apply. Healthy
  is the supply limit ``V_max`` (24 V for the paper's vehicle); a lower value models a drive
  that can no longer reach it. Allocation caps it at ``V_max``.

So the bounds on the delivered thrust are ``|T_i| <= e_i T_max(min(V_limit_i, V_max_i))``.
A thruster is *failed* when it can deliver no thrust at all: ``e_i = 0`` or ``V_limit_i = 0``.

Instances are immutable (frozen, with read-only arrays), so an allocator can cache the work
it does per health state and recognise the same state by identity.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InputError
from .faults import FaultSchedule
from .params import Vehicle
from .thruster import per_thruster

__all__ = ["ThrusterHealth", "ThrusterMeasurement", "HealthEstimator", "OracleHealthEstimator",
           "split_thrusters"]


def _readonly(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a



def split_thrusters(failed: str | int | Iterable[str | int]) -> list[str | int]:
    """The thruster names or numbers in ``failed``, one item each.

    Parameters
    ----------
    failed : str, int or iterable of str or int
        ``"T1,T4"``, ``"1 4"``, ``4``, ``["T1", 4]`` or ``["T1,T4"]`` (strings are split on
        commas and white space; empty items are dropped).

    Returns
    -------
    list of str or int
        ``["T1", "T4"]``, ``["1", "4"]``, ``[4]``, ``["T1", 4]``, ...

    Raises
    ------
    InputError
        If ``failed`` is neither a string, an integer nor an iterable of them.
    """
    if isinstance(failed, str):
        return [t for t in re.split(r"[\s,]+", failed) if t]
    if isinstance(failed, int | np.integer) and not isinstance(failed, bool):
        return [int(failed)]
    try:
        items = list(failed)
    except TypeError:
        raise InputError(f"failed thrusters: expected names or 1-based numbers (\"T1,T4\", "
                         f"[1, 4]), got {type(failed).__name__} {failed!r}") from None
    out: list[str | int] = []
    for item in items:
        if isinstance(item, str):
            out += [t for t in re.split(r"[\s,]+", item) if t]
        else:
            out.append(item)
    return out


@dataclass(frozen=True, eq=False)
class ThrusterHealth:
    """The health of each of a vehicle's ``m`` thrusters.

    Parameters
    ----------
    effectiveness : (m,) array_like
        Share of the nominal thrust that each thruster delivers, in ``[0, 1]`` [-];
        0 means failed.
    V_limit : (m,) array_like
        Largest voltage magnitude each thruster's drive can apply [V], ``>= 0``.

    Raises
    ------
    InputError
        If the arrays are not 1-D, differ in length, are not finite, an effectiveness is
        outside ``[0, 1]`` or a voltage limit is negative.

    Examples
    --------
    >>> from auvctl import load_vehicle
    >>> from auvctl.health import ThrusterHealth
    >>> v = load_vehicle("paper-auv")
    >>> h = ThrusterHealth.healthy(v).with_failed([3]).with_fault(0, effectiveness=0.5)
    >>> h.failed.tolist()
    [False, False, False, True, False, False]
    >>> h.describe(v.thruster_names)
    'T1 at 50 % effectiveness; T4 failed'
    """

    effectiveness: NDArray[np.float64]
    V_limit: NDArray[np.float64]

    def __post_init__(self) -> None:
        e = self._vector(self.effectiveness, "effectiveness [-]")
        V = self._vector(self.V_limit, "V_limit [V]")
        if e.shape != V.shape:
            raise InputError(
                f"ThrusterHealth: effectiveness has {e.size} elements but V_limit has "
                f"{V.size}; expected one value per thruster in both"
            )
        if e.size == 0:
            raise InputError("ThrusterHealth: expected at least one thruster, got none")
        bad = np.flatnonzero((e < 0) | (e > 1))
        if bad.size:
            raise InputError(
                f"ThrusterHealth: effectiveness of thruster T{bad[0] + 1} is {e[bad[0]]:g}; "
                "expected a value in [0, 1] (0 = failed, 1 = healthy)"
            )
        bad = np.flatnonzero(V < 0)
        if bad.size:
            raise InputError(
                f"ThrusterHealth: V_limit of thruster T{bad[0] + 1} is {V[bad[0]]:g} V; "
                "expected a non-negative voltage"
            )
        object.__setattr__(self, "effectiveness", _readonly(e))
        object.__setattr__(self, "V_limit", _readonly(V))

    @staticmethod
    def _vector(value: ArrayLike, name: str) -> NDArray[np.float64]:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"ThrusterHealth: {name}: expected numbers, got {value!r}") from exc
        if arr.ndim != 1:
            raise InputError(f"ThrusterHealth: {name}: expected a 1-D array, got shape "
                             f"{arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"ThrusterHealth: {name}: expected finite values, got "
                             f"{arr.tolist()}")
        return arr

    # -- constructors ----------------------------------------------------------------------
    @classmethod
    def healthy(cls, vehicle: Vehicle) -> ThrusterHealth:
        """Every thruster working: effectiveness 1 and ``V_limit = V_max`` of each thruster."""
        return cls(np.ones(vehicle.n_thrusters), vehicle.V_max)

    @classmethod
    def from_failed(cls, vehicle: Vehicle,
                    failed: str | int | Iterable[str | int]) -> ThrusterHealth:
        """Healthy except the thrusters named in ``failed``, which have failed.

        Parameters
        ----------
        vehicle : Vehicle
        failed : str, int or iterable of str or int
            Thruster names (``"T4"``) or **1-based** numbers (``4``), as a user writes them:
            a list (``["T1", "T4"]``, ``[1, 4]``), one number, or one string of names or
            numbers separated by commas or spaces (``"T1,T4"``, ``"1, 4"``, ``"T1 T4"``;
            ``""`` is healthy), as the command line's ``--failed`` takes them. Items of a
            list may be such strings too (``["T1,T4"]``).

        Raises
        ------
        ParameterError
            If a name or number is not one of the vehicle's thrusters (the message lists
            the vehicle's thrusters).
        """
        return cls.healthy(vehicle).with_failed(
            [vehicle.thruster_index(f) for f in split_thrusters(failed)])

    # -- derived states ----------------------------------------------------------------------
    def _index(self, index: int) -> int:
        i = int(index)
        if isinstance(index, bool) or i != index or not 0 <= i < self.n_thrusters:
            raise InputError(
                f"ThrusterHealth: thruster index {index!r} out of range; expected a 0-based "
                f"index 0..{self.n_thrusters - 1} (thrusters T1..T{self.n_thrusters})"
            )
        return i

    def with_failed(self, indices: Iterable[int]) -> ThrusterHealth:
        """A copy in which the thrusters at the **0-based** ``indices`` have failed (e = 0)."""
        e = self.effectiveness.copy()
        for i in indices:
            e[self._index(i)] = 0.0
        return ThrusterHealth(e, self.V_limit)

    def with_fault(
        self, index: int, effectiveness: float | None = None, V_limit: float | None = None
    ) -> ThrusterHealth:
        """A copy with a partial fault on the thruster at 0-based ``index``.

        Parameters
        ----------
        index : int
            0-based thruster index.
        effectiveness : float, optional
            New effectiveness in ``[0, 1]`` [-]; unchanged if omitted.
        V_limit : float, optional
            New voltage limit [V]; unchanged if omitted.
        """
        i = self._index(index)
        e = self.effectiveness.copy()
        V = self.V_limit.copy()
        if effectiveness is not None:
            e[i] = effectiveness
        if V_limit is not None:
            V[i] = V_limit
        return ThrusterHealth(e, V)

    # -- queries -------------------------------------------------------------------------------
    @property
    def n_thrusters(self) -> int:
        """Number of thrusters ``m``."""
        return int(self.effectiveness.size)

    @property
    def failed(self) -> NDArray[np.bool_]:
        """(m,) bool: thrusters that deliver no thrust (``e = 0`` or ``V_limit = 0``)."""
        return (self.effectiveness == 0.0) | (self.V_limit == 0.0)

    @property
    def working(self) -> NDArray[np.bool_]:
        """(m,) bool: thrusters that can deliver some thrust (``~failed``)."""
        return ~self.failed

    def key(self) -> bytes:
        """Bytes that identify this state, for caches keyed on the health state."""
        return self.effectiveness.tobytes() + self.V_limit.tobytes()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ThrusterHealth):
            return NotImplemented
        return self.key() == other.key()

    def __hash__(self) -> int:
        return hash(self.key())

    def describe(self, names: Iterable[str] | None = None, V_max: ArrayLike | None = None) -> str:
        """Short text such as ``"T1 at 50 % effectiveness; T3, T4 failed"`` (or ``"healthy"``).

        Parameters
        ----------
        names : iterable of str, optional
            Thruster names; ``T1..Tm`` if omitted.
        V_max : float or (m,) array_like, optional
            Supply limit [V]; when given, a ``V_limit`` below it is reported.
        """
        names = list(names) if names is not None else [f"T{i + 1}" for i in range(
            self.n_thrusters)]
        V_max = None if V_max is None else per_thruster(V_max, self.n_thrusters)
        parts = []
        failed = [name for i, name in enumerate(names) if self.failed[i]]
        for i, name in enumerate(names):
            if self.failed[i]:
                continue
            bits = []
            if self.effectiveness[i] < 1.0:
                bits.append(f"at {100 * self.effectiveness[i]:.3g} % effectiveness")
            if V_max is not None and self.V_limit[i] < V_max[i]:
                bits.append(f"limited to {self.V_limit[i]:.3g} V")
            if bits:
                parts.append(f"{name} " + " and ".join(bits))
        if failed:
            parts.append(", ".join(failed) + " failed")
        return "; ".join(parts) if parts else "healthy"

    def __repr__(self) -> str:
        return (f"ThrusterHealth(effectiveness={self.effectiveness.tolist()}, "
                f"V_limit={self.V_limit.tolist()})")


@dataclass(frozen=True)
class ThrusterMeasurement:
    """What the vehicle's electronics measure at a control instant (a detector's input).

    Attributes
    ----------
    t : float
        Time [s].
    n : (m,) ndarray
        Propeller speeds [rps].
    V : (m,) ndarray
        Voltages applied over the interval that just ended [V].
    current : (m,) ndarray
        Armature currents at ``t`` under ``V`` [A].
    thrust_command : (m,) ndarray
        Thrust the allocator asked for over that interval [N].
    """

    t: float
    n: NDArray[np.float64]
    V: NDArray[np.float64]
    current: NDArray[np.float64]
    thrust_command: NDArray[np.float64]


class HealthEstimator(Protocol):
    """What the allocator believes about the thrusters, updated at each control instant.

    The simulator calls :meth:`reset` once, then :meth:`update` at each control instant
    before allocating. An estimator may keep state between calls (a detector's filters); it
    sees only measurements, never the true :class:`ThrusterCondition`.
    """

    def reset(self, vehicle: Vehicle, t0: float) -> ThrusterHealth:
        """Start a run at time ``t0`` [s]; return the initial belief."""
        ...

    def update(self, t: float, measurement: ThrusterMeasurement) -> ThrusterHealth:
        """Return the belief at control instant ``t`` [s] given the latest measurement."""
        ...


class OracleHealthEstimator:
    """Perfect fault knowledge, optionally late: the paper's assumption.

    At time ``t`` it reports every fault of ``schedule`` with ``detection_time <= t``, with
    the effectiveness its kind says (0 for a total fault). It ignores the measurements.

    Parameters
    ----------
    schedule : FaultSchedule
        The same schedule the plant uses.
    """

    def __init__(self, schedule: FaultSchedule) -> None:
        self.schedule = schedule
        self._vehicle: Vehicle | None = None
        self._cache: dict[tuple[int, ...], ThrusterHealth] = {}

    def _belief(self, t: float) -> ThrusterHealth:
        # The schedule is in fault-time order, so a later fault on a thruster replaces the
        # belief about it, as in the plant.
        known = tuple(i for i, f in enumerate(self.schedule.faults) if f.known_at(t))
        key = known
        if key not in self._cache:
            assert self._vehicle is not None
            health = ThrusterHealth.healthy(self._vehicle)
            V_max = self._vehicle.V_max
            for i in known:
                f = self.schedule.faults[i]
                e, V_limit = f.belief()
                health = health.with_fault(f.thruster, effectiveness=e,
                                           V_limit=V_max[f.thruster] if V_limit is None
                                           else V_limit)
            self._cache[key] = health
        return self._cache[key]

    def change_times(self) -> list[float]:
        """Sorted times at which the belief can change [s]: each fault's detection time and,
        for a fault that ends, the end plus the detection delay. Between two of them
        :meth:`update` returns the same :class:`~auvctl.health.ThrusterHealth` object."""
        return sorted({f.detection_time for f in self.schedule.faults}
                      | {f.end_time + f.detection_delay for f in self.schedule.faults
                         if f.end_time is not None})

    def reset(self, vehicle: Vehicle, t0: float) -> ThrusterHealth:
        self._vehicle = vehicle
        self._cache = {}
        return self._belief(t0)

    def update(self, t: float, measurement: ThrusterMeasurement) -> ThrusterHealth:
        return self._belief(t)
