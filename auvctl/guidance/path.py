"""Guidance: a time-parameterised reference along waypoints (paper Fig. 7).

The reference point moves along straight legs between waypoints at a constant speed, and
may wait (a *hold*) at any waypoint before leaving it. The pose reference is
``eta_r = [x_r, y_r, z_r, 0, theta_r, psi_r]``: position in NED [m], pitch reference 0 (the
paper's vehicle hovers level), a constant heading reference ``psi_r`` [rad] (the paper's
hovering AUV translates in every direction without turning, so it keeps its heading), and
roll 0 (roll is not controlled; the entry is only there so the vector has the shape of
``eta``).

How the paper moves its reference along the path is not given (docs/model.rst, 'Scenarios'); a point
moving at constant speed is the natural reading, and it is what :class:`WaypointPath` does.
The reference velocity is discontinuous at each waypoint; the controller of
:mod:`auvctl.controller` does not use it (the paper's law has no feed-forward), it is
provided for plots and for other controllers.

Frames: NED, ``z`` positive down (so ``z = 5`` is 5 m deep).

The closed loop (:func:`auvctl.simulation.simulate`) asks guidance for nothing but the
:class:`Guidance` protocol: a pose reference at each control instant, given the measured state
and the allocator's belief about the thrusters. :class:`WaypointPath` follows it (its reference
depends on time only, so the loop evaluates it for the whole run at once); a guidance law that
reacts to the state or to a thruster fault (a heading chosen so that the remaining
thrusters can push along the path, say) is any other object with the same two methods.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError, ParameterError

if TYPE_CHECKING:
    from ..health import ThrusterHealth
    from ..params import Vehicle

__all__ = ["WaypointPath", "PAPER_WAYPOINTS", "distance_to_polyline"]


#: The paper's path (paper Fig. 7; docs/model.rst, 'Scenarios') in NED [m]: submerge 5 m, -5 m in x,
#: back to x = 0 while moving 3 m in y, 2 m more in y, -5 m in x, surface.
PAPER_WAYPOINTS: NDArray[np.float64] = np.array(
    [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 5.0],
        [-5.0, 0.0, 5.0],
        [0.0, 3.0, 5.0],
        [0.0, 5.0, 5.0],
        [-5.0, 5.0, 5.0],
        [-5.0, 5.0, 0.0],
    ]
)


def distance_to_polyline(points: ArrayLike, waypoints: ArrayLike) -> NDArray[np.float64]:
    """Distance from each point to the polyline through ``waypoints`` (the cross-track error).

    The distance to the nearest point of any leg (a segment between consecutive waypoints,
    end points included), so it does not depend on where a time-parameterised reference is:
    a vehicle that lags along the path has zero cross-track error.

    Parameters
    ----------
    points : (N, 3) array_like
        Positions in NED [m].
    waypoints : (k, 3) array_like
        The path's waypoints in NED [m], ``k >= 1`` (one waypoint: distance to it).

    Returns
    -------
    (N,) ndarray
        Distances [m].

    Examples
    --------
    >>> distance_to_polyline([[1.0, 2.0, 0.0], [5.0, 0.0, 0.0]], [[0, 0, 0], [4, 0, 0]])
    array([2., 1.])
    """
    P = np.atleast_2d(np.asarray(points, dtype=float))
    W = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if P.shape[-1] != 3 or W.shape[-1] != 3 or W.shape[0] == 0:
        raise InputError(f"distance_to_polyline: expected (N, 3) points and (k >= 1, 3) "
                         f"waypoints [m], got shapes {P.shape} and {W.shape}")
    if len(W) == 1:
        return np.linalg.norm(P - W[0], axis=1)
    a, d = W[:-1], np.diff(W, axis=0)                      # (L, 3) leg starts and vectors
    dd = np.einsum("ij,ij->i", d, d)
    rel = P[:, None, :] - a[None, :, :]                    # (N, L, 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(dd > 0, np.einsum("nlj,lj->nl", rel, d) / dd, 0.0)
    s = np.clip(s, 0.0, 1.0)
    dist = np.linalg.norm(rel - s[:, :, None] * d[None, :, :], axis=2)
    return dist.min(axis=1)


@dataclass(frozen=True, eq=False)
class WaypointPath:
    """A reference point moving along straight legs between waypoints at constant speed.

    Parameters
    ----------
    waypoints : (k, 3) array_like
        Waypoints in NED [m], ``k >= 1``. A single waypoint is a station-keeping reference.
        Consecutive duplicates are allowed (a zero-length leg takes no time).
    speed : float
        Speed of the reference point along each leg [m/s], > 0.
    holds : (k,) array_like, optional
        Time to wait at each waypoint before leaving it [s], >= 0; default all 0. The hold
        at the last waypoint only lengthens :attr:`duration`.
    heading : float, default 0
        Heading reference ``psi_r`` [rad], constant along the path.
    start_time : float, default 0
        Time at which the reference leaves the first waypoint (after its hold) [s].

    Raises
    ------
    ParameterError
        For an empty path, non-finite waypoints, a non-positive speed, negative holds or a
        ``holds`` of the wrong length.

    Examples
    --------
    >>> from auvctl.guidance import WaypointPath, PAPER_WAYPOINTS
    >>> path = WaypointPath(PAPER_WAYPOINTS, speed=0.06)
    >>> round(path.length, 3)
    27.831
    >>> path.eta_ref(50.0)[:3].tolist()
    [0.0, 0.0, 3.0]
    """

    waypoints: NDArray[np.float64]
    speed: float
    holds: NDArray[np.float64] | None = None
    heading: float = 0.0
    start_time: float = 0.0

    def __post_init__(self) -> None:
        try:
            wp = np.array(self.waypoints, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"path.waypoints: expected a list of [x, y, z] points [m], "
                                 f"got {self.waypoints!r}") from exc
        if wp.size == 0:
            raise ParameterError("path.waypoints: the path is empty; expected at least one "
                                 "[x, y, z] waypoint [m]")
        if wp.ndim != 2 or wp.shape[1] != 3:
            raise ParameterError(f"path.waypoints: expected a list of [x, y, z] points [m], "
                                 f"got an array of shape {wp.shape}")
        if not np.all(np.isfinite(wp)):
            raise ParameterError("path.waypoints: expected finite coordinates [m]")
        speed = float(self.speed)
        if not np.isfinite(speed) or speed <= 0:
            raise ParameterError(f"path.speed: expected a positive speed [m/s], got {speed!r}")
        holds = np.zeros(len(wp)) if self.holds is None else np.array(self.holds, dtype=float)
        if holds.shape != (len(wp),):
            raise ParameterError(f"path.holds: expected one hold time [s] per waypoint "
                                 f"({len(wp)}), got {holds.size}")
        if not np.all(np.isfinite(holds)) or np.any(holds < 0):
            raise ParameterError(f"path.holds: expected non-negative times [s], got "
                                 f"{holds.tolist()}")
        for name in ("heading", "start_time"):
            if not np.isfinite(float(getattr(self, name))):
                raise ParameterError(f"path.{name}: expected a finite number, got "
                                     f"{getattr(self, name)!r}")
        wp.setflags(write=False)
        holds.setflags(write=False)
        object.__setattr__(self, "waypoints", wp)
        object.__setattr__(self, "holds", holds)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "heading", float(self.heading))
        object.__setattr__(self, "start_time", float(self.start_time))
        # Schedule: the reference is at waypoint i during [arrive[i], depart[i]] and on leg i
        # (from waypoint i to i+1) during [depart[i], arrive[i+1]].
        lengths = np.linalg.norm(np.diff(wp, axis=0), axis=1)
        arrive = np.empty(len(wp))
        depart = np.empty(len(wp))
        t = self.start_time
        for i in range(len(wp)):
            arrive[i] = t
            t += holds[i]
            depart[i] = t
            if i < len(lengths):
                t += lengths[i] / speed
        object.__setattr__(self, "_lengths", lengths)
        object.__setattr__(self, "_arrive", arrive)
        object.__setattr__(self, "_depart", depart)

    # -- properties ------------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Total length of the path [m]."""
        return float(self._lengths.sum())

    @property
    def duration(self) -> float:
        """Time from ``start_time`` until the reference has arrived at the last waypoint and
        finished its hold there [s]."""
        return float(self._depart[-1] - self.start_time)

    @property
    def end_time(self) -> float:
        """Absolute time at which the reference reaches its final rest [s]."""
        return float(self._depart[-1])

    @property
    def arrival_times(self) -> NDArray[np.float64]:
        """(k,) times at which the reference reaches each waypoint [s]."""
        return self._arrive.copy()

    # -- evaluation ------------------------------------------------------------------------
    def position(self, t: ArrayLike) -> NDArray[np.float64]:
        """Reference position at time(s) ``t`` [s]: (3,) for a scalar, (N, 3) for an array [m].

        Before ``start_time`` the reference is at the first waypoint; after the end, at the
        last one.
        """
        tt = np.asarray(t, dtype=float)
        scalar = tt.ndim == 0
        tt = np.atleast_1d(tt)
        if not np.all(np.isfinite(tt)):
            raise InputError("guidance: time t [s] must be finite")
        wp = self.waypoints
        out = np.repeat(wp[-1:], tt.size, axis=0)
        if len(wp) > 1:
            # Leg index: last leg whose departure time is <= t.
            leg = np.clip(np.searchsorted(self._depart[:-1], tt, side="right") - 1, 0,
                          len(wp) - 2)
            dt_leg = self._arrive[leg + 1] - self._depart[leg]
            with np.errstate(invalid="ignore", divide="ignore"):
                s = np.where(dt_leg > 0, (tt - self._depart[leg]) / dt_leg, 1.0)
            s = np.clip(s, 0.0, 1.0)
            out = wp[leg] + s[:, None] * (wp[leg + 1] - wp[leg])
            out[tt >= self._depart[-1]] = wp[-1]
        return out[0] if scalar else out

    def velocity(self, t: ArrayLike) -> NDArray[np.float64]:
        """Reference velocity in NED at time(s) ``t`` [m/s]; (3,) or (N, 3).

        Zero during holds and after the end; right-continuous at the corners.
        """
        tt = np.asarray(t, dtype=float)
        scalar = tt.ndim == 0
        tt = np.atleast_1d(tt)
        out = np.zeros((tt.size, 3))
        wp = self.waypoints
        for i in range(len(wp) - 1):
            if self._lengths[i] == 0:
                continue
            on = (tt >= self._depart[i]) & (tt < self._arrive[i + 1])
            out[on] = (wp[i + 1] - wp[i]) / self._lengths[i] * self.speed
        return out[0] if scalar else out

    def cross_track(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distance from each position to the path's polyline [m] (:func:`distance_to_polyline`).

        Parameters
        ----------
        points : (N, 3) array_like
            Positions in NED [m].
        """
        return distance_to_polyline(points, self.waypoints)
    def reset(self, vehicle: Vehicle, t0: float) -> None:
        """Nothing to prepare: the reference depends on time only (:class:`Guidance`)."""

    def reference(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
                  health: ThrusterHealth) -> NDArray[np.float64]:
        """:meth:`eta_ref` at ``t`` [s]; the state and health are not used (:class:`Guidance`)."""
        return self.eta_ref(t)

    def eta_ref(self, t: ArrayLike) -> NDArray[np.float64]:
        """Pose reference ``[x_r, y_r, z_r, 0, 0, psi_r]`` [m, rad]; (6,) or (N, 6)."""
        pos = self.position(t)
        if pos.ndim == 1:
            return np.array([pos[0], pos[1], pos[2], 0.0, 0.0, self.heading])
        out = np.zeros((len(pos), 6))
        out[:, :3] = pos
        out[:, 5] = self.heading
        return out
