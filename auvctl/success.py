"""The success criterion of a fault-tolerance run: the path kept, and the heading kept.

One criterion, used by the campaigns (their ``success`` column and summary), the Case 2
study, the fault-tolerance map and the report; ``docs/fault_tolerance.rst`` ("The success
criterion") states it for users. A run **passes** when

1. **the path is kept** -- the largest distance to the geometric path over the whole
   mission is at most ``max_cross_track``, the final position error at most
   ``final_error``, and the vehicle is inside ``final_error`` of the last waypoint for good
   by ``finish_by`` (the end of the run unless set); a campaign may add a bound on the
   error from the time-parameterised reference after the first fault (``max_error``);
2. **the heading is kept** -- where it is controlled. A strategy's heading counts only if
   it passes the *offset test* in that fault set: the same run is flown again with the
   strategy's own guidance wrapped so that its heading command is :data:`OFFSET_RAD`
   higher from :data:`OFFSET_DELAY_S` after the last fault; the heading *is controlled* if
   it follows the offset -- the median, over the window :data:`OFFSET_WINDOW_S` (after the
   offset starts), of the heading change between the two runs less the change of the
   strategy's own command (the command before the offset is added) is ``OFFSET_RAD +-
   OFFSET_TOLERANCE_RAD`` -- while the cross-track error of the offset run stays at most
   :data:`OFFSET_CROSS_TRACK_M`. A controlled heading is *kept* if its largest deviation
   from the strategy's own command, from ``heading_grace`` after the last fault to the
   end, is at most ``max_heading_deviation``. Otherwise the verdict is "heading not
   controlled" and the run does not pass: a heading that follows no command is not kept,
   however close it happens to stay to a prediction.

   Why the command's own change is taken out: a strategy that keeps the path by turning
   its heading (the only way to steer when the remaining thrusters tie the yaw moment to
   the horizontal force) moves its command to take back the cross-track error an offset
   causes, so on a leg where the reference moves the heading returns to where the path
   needs it -- as a ship's track-keeping loop takes back an offset of its autopilot. The
   heading followed the offset all along; what is asked is that the heading obeys the
   command it is given, not that the path loop stops working. A heading that nobody
   controls does not follow the offset at all (its change, less its command's, is 0), and
   a prediction cannot follow an offset it is not told about. The plain median change is
   reported too (:attr:`OffsetTest.median_change`); where the command does not move (a
   plain path guidance, or a leg at rest) the two are the same.

Without a heading bound (``max_heading_deviation`` None, as in the campaigns that only ask
whether the vehicle gets to the end) the path decides alone.

The thresholds are named constants below, each with its reason; a campaign's
``[success]`` table may set others for its mission.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import InputError, ParameterError
from .kinematics import wrap_angle

if TYPE_CHECKING:
    from .health import ThrusterHealth
    from .params import Vehicle
    from .scenario import Scenario
    from .simulation.result import SimulationResult

__all__ = [
    "SuccessCriterion",
    "Verdict",
    "OffsetTest",
    "OffsetGuidance",
    "PAPER_AUV",
    "BLUEROV2",
    "CROSS_TRACK_M",
    "FINAL_ERROR_M",
    "HEADING_DEVIATION_RAD",
    "HEADING_GRACE_S",
    "OFFSET_RAD",
    "OFFSET_TOLERANCE_RAD",
    "OFFSET_CROSS_TRACK_M",
    "OFFSET_DELAY_S",
    "OFFSET_WINDOW_S",
    "HEADING_VERDICTS",
    "finish_time",
    "heading_command",
    "heading_deviation",
    "offset_schedule",
    "offset_test",
    "run_offset",
    "judge",
    "OUTCOMES",
    "row_outcome",
]

#: Largest distance to the path over the mission on the paper's AUV [m]. Without a fault
#: the paper's pseudo-inverse keeps 0.035 m (Case 1, corners cut at 0.06 m/s); 0.1 m is a
#: third of the vehicle's 0.3 m half-width, so a pass stays clear of anything the path
#: was laid past.
CROSS_TRACK_M = 0.1
#: Final position error on the paper's AUV [m]: the mission ends 36 s after the reference
#: reaches the last waypoint, ample for the P loop (time constant 1 / k_rho = 2 s) to close
#: any error to 1e-4 m; 0.01 m leaves two decades for a degraded plant.
FINAL_ERROR_M = 0.01
#: Largest heading deviation from the strategy's own command after the grace time [rad].
#: 0.1 rad (5.7 deg) is half of Fig. 12's heading axis (+-0.2 rad), the disorientation the
#: paper calls slight.
HEADING_DEVIATION_RAD = 0.1
#: Time after the last fault before the heading deviation counts [s]: the paper's loop
#: turns at most w_max = 0.2 rad/s but settles with k_theta = 0.5 1/s; 60 s is 30 time
#: constants, enough for any strategy that re-plans its heading at the fault to reach it.
HEADING_GRACE_S = 60.0
#: Heading offset of the offset test [rad]: small enough to stay in the linear range of
#: every loop, 3 times the offset tolerance so that a heading that does not move fails.
OFFSET_RAD = 0.15
#: Tolerance on the median heading change [rad]: a third of the offset.
OFFSET_TOLERANCE_RAD = 0.05
#: Largest cross-track error of the offset run [m]: a heading that follows its command by
#: leaving the path is not controlled in any useful sense; 0.3 m is three times the path
#: criterion, room for the transient of the turn.
OFFSET_CROSS_TRACK_M = 0.3
#: When the offset starts, after the last fault [s] (Case 2: T1 at 200 s, offset from
#: 260 s, the time the heading criterion starts counting).
OFFSET_DELAY_S = 60.0
#: Window of the median, after the offset starts [s] (Case 2: 330-450 s): 70 s lets the
#: slowest loop (the BlueROV2's yaw, k_w = 3) settle; it ends at most 190 s after, or at
#: the end of the run, and is refused if shorter than :data:`_MIN_WINDOW_S`.
OFFSET_WINDOW_S = (70.0, 190.0)
_MIN_WINDOW_S = 20.0

#: The heading verdicts of :class:`Verdict`.
HEADING_VERDICTS = ("kept", "lost", "not controlled", "not judged")


@dataclass(frozen=True)
class SuccessCriterion:
    """The thresholds of the criterion (module docstring).

    Attributes
    ----------
    max_cross_track : float or None
        Largest distance to the geometric path over the mission [m]; None: not bounded.
    final_error : float
        Largest final position error [m]; also the radius of "arrived" for
        :func:`finish_time`.
    finish_by : float or None
        Latest finish time [s]; None: the end of the run.
    max_error : float or None
        Largest position error from the time-parameterised reference after the first fault
        [m]; None: not bounded.
    max_heading_deviation : float or None
        Largest deviation of a controlled heading from its command after the grace time
        [rad]; None: the heading is not judged (and no offset run is needed).
    heading_grace : float
        Grace time after the last fault [s].
    """

    max_cross_track: float | None = CROSS_TRACK_M
    final_error: float = FINAL_ERROR_M
    finish_by: float | None = None
    max_error: float | None = None
    max_heading_deviation: float | None = HEADING_DEVIATION_RAD
    heading_grace: float = HEADING_GRACE_S

    def __post_init__(self) -> None:
        for name in ("max_cross_track", "final_error", "finish_by", "max_error",
                     "max_heading_deviation", "heading_grace"):
            v = getattr(self, name)
            if v is None and name not in ("final_error", "heading_grace"):
                continue
            if (isinstance(v, bool) or not isinstance(v, int | float)
                    or not np.isfinite(v) or v < 0 or (v == 0 and name != "heading_grace")):
                raise ParameterError(f"success.{name}: expected a positive number, got {v!r}")

    @property
    def judges_heading(self) -> bool:
        """Whether the heading is part of the criterion (an offset run is needed)."""
        return self.max_heading_deviation is not None

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SuccessCriterion:
        """From a campaign's ``success`` dict (keys as the ``[success]`` table)."""
        return cls(**{k: d.get(k) for k in ("max_cross_track", "finish_by", "max_error",
                                            "max_heading_deviation")},
                   final_error=d["final_error"],
                   heading_grace=d.get("heading_grace", HEADING_GRACE_S))


#: The paper's AUV on the paper's path (Case 2 and the map).
PAPER_AUV = SuccessCriterion()
#: The BlueROV2 Heavy on ``bluerov2-mission``: without a fault that mission cuts corners by
#: 0.16 m (0.1 m/s, gains 30x lower than the paper's) and ends 0.066 m off (the P-only
#: depth loop against its 1 N of net buoyancy); 0.3 m and 0.1 m leave room for that.
BLUEROV2 = SuccessCriterion(max_cross_track=0.3, final_error=0.1)


def finish_time(result: SimulationResult, tol: float) -> float:
    """First time after which the vehicle stays within ``tol`` [m] of the last waypoint of
    ``result`` [s] (NaN if it is outside at the end; the run's start if never outside)."""
    wp = result.waypoints[-1]
    d = np.linalg.norm(result.eta[:, :3] - wp, axis=1)
    outside = np.flatnonzero(d > tol)
    if outside.size == 0:
        return float(result.t[0])
    if outside[-1] == len(d) - 1:
        return float("nan")
    return float(result.t[outside[-1] + 1])


def heading_command(result: SimulationResult, guidance: Any = None) -> NDArray[np.float64]:
    """The strategy's heading command at each sample of ``result`` [rad].

    A guidance that records its command (``command_history()``, as
    :class:`~auvctl.guidance.FaultAwareGuidance`: the command ``psi_c`` without the
    heading-rate feed-forward ``r_c / k_theta`` it adds to the reference handed to the
    controller) gives that command wherever it recorded one (its coupled health states),
    each recorded command held from its control instant for one control period, as the
    loop holds it; elsewhere, and for any other guidance, the command is the heading
    reference the run recorded.

    Parameters
    ----------
    result : SimulationResult
    guidance : Guidance, optional
        The guidance object the run was flown with (after the run).

    Returns
    -------
    (K,) ndarray
    """
    return _command_and_recorded(result, guidance)[0]


def _without_offset(result: SimulationResult, guidance: Any, t_on: float,
                    offset: float) -> NDArray[np.float64]:
    """:func:`heading_command` of a run flown with :class:`OffsetGuidance` around
    ``guidance``, less ``offset`` [rad] where that is the recorded reference."""
    command, recorded = _command_and_recorded(result, guidance)
    # The recorded reference at a sample is the one computed at the last control instant
    # at or before it, so the offset is in it from t_on on.
    raised = ~recorded & (result.t >= t_on - 1e-9)
    command[raised] = wrap_angle(command[raised] - offset)
    return command


def _command_and_recorded(result: SimulationResult, guidance: Any
                          ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """:func:`heading_command`, and which samples it took from the guidance's record."""
    command = np.array(result.eta_ref[:, 5], dtype=float)
    recorded = np.zeros(command.shape, dtype=bool)
    history = getattr(guidance, "command_history", None)
    hist = np.empty((0, 3)) if history is None else np.asarray(history(), float)
    if hist.shape[0] >= 1:
        th = hist[:, 0]
        # A sample is under the command recorded at the last control instant at or before
        # it, if that instant is less than one control period back (the loop holds each
        # reference for one period); after a gap in the history (a state the guidance did
        # not steer) the recorded reference is the command.
        period = float(np.median(np.diff(th))) if th.size >= 2 else 0.0
        last = np.searchsorted(th, result.t + 1e-9, side="right") - 1
        near = last >= 0
        near[near] = (result.t[near] - th[last[near]]) < period * (1.0 - 1e-6) + 1e-9
        command[near] = hist[last[near], 1]  # held, as the loop holds it
        recorded = near
    return command, recorded


def heading_deviation(result: SimulationResult, t_from: float,
                      command: NDArray[np.float64] | None = None) -> float:
    """Largest ``|wrap(psi - command)|`` of ``result`` from ``t_from`` [s] on [rad] (NaN if
    nothing is left).

    ``command`` is :func:`heading_command` of the run; the recorded heading reference by
    default.
    """
    after = result.t >= t_from
    if not np.any(after):
        return float("nan")
    if command is None:
        return float(np.max(np.abs(result.error()[after, 5])))
    return float(np.max(np.abs(wrap_angle(result.eta[after, 5] - command[after]))))


class OffsetGuidance:
    """A guidance with its heading command raised by ``offset`` [rad] from ``t_on`` [s].

    Parameters
    ----------
    base : Guidance
        The strategy's guidance (a :class:`~auvctl.guidance.WaypointPath` or any other
        :class:`~auvctl.guidance.Guidance`).
    t_on : float
        When the offset starts [s].
    offset : float, default OFFSET_RAD
        [rad].
    """

    def __init__(self, base: Any, t_on: float, offset: float = OFFSET_RAD) -> None:
        self.base, self.t_on, self.offset = base, float(t_on), float(offset)
        self.waypoints = base.waypoints  # the result records the path it followed

    def reset(self, vehicle: Vehicle, t0: float) -> None:
        """Reset the base guidance."""
        self.base.reset(vehicle, t0)

    def own_command(self, result: SimulationResult) -> NDArray[np.float64]:
        """The base guidance's own heading command in ``result`` (a run flown with this
        wrapper) [rad]: :func:`heading_command` of the base guidance, less the offset where
        that is the recorded reference (which carries the offset from ``t_on``)."""
        return _without_offset(result, self.base, self.t_on, self.offset)

    def reference(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
                  health: ThrusterHealth) -> NDArray[np.float64]:
        """The base reference, heading raised by the offset from ``t_on``."""
        ref = np.array(self.base.reference(t, eta, nu, health), dtype=float)
        if t >= self.t_on:
            ref[5] = float(wrap_angle(ref[5] + self.offset))
        return ref


def offset_schedule(last_fault: float, t_end: float) -> tuple[float, float, float] | None:
    """``(t_on, window start, window end)`` [s] of the offset test for a run whose last fault
    is at ``last_fault`` [s] and which ends at ``t_end`` [s], or None if it is too short
    after the fault for a window of 20 s."""
    t_on = last_fault + OFFSET_DELAY_S
    w0, w1 = t_on + OFFSET_WINDOW_S[0], min(t_on + OFFSET_WINDOW_S[1], t_end)
    if w1 - w0 < _MIN_WINDOW_S:
        return None
    return t_on, w0, w1


@dataclass(frozen=True)
class OffsetTest:
    """The outcome of the offset test.

    Attributes
    ----------
    t_on : float
        When the offset started [s].
    window : (float, float)
        Window of the median [s].
    median_change : float
        Median of ``wrap(psi_offset - psi_base)`` over the window [rad].
    median_follow : float
        Median of that change less the change of the strategy's own command,
        ``wrap(c_offset - c_base)``, over the window [rad]: how much of the offset the
        heading follows (module docstring).
    max_cross_track : float
        Largest cross-track error of the offset run from ``t_on`` on [m].
    completed : bool
        Whether the offset run reached the end of the window.
    controlled : bool
        The verdict: ``median_follow`` within ``OFFSET_RAD +- OFFSET_TOLERANCE_RAD`` and
        cross-track within :data:`OFFSET_CROSS_TRACK_M`, the run completed.
    """

    t_on: float
    window: tuple[float, float]
    median_change: float
    median_follow: float
    max_cross_track: float
    completed: bool
    controlled: bool


def offset_test(base: SimulationResult, shifted: SimulationResult, t_on: float,
                window: tuple[float, float],
                base_command: NDArray[np.float64] | None = None,
                shifted_command: NDArray[np.float64] | None = None) -> OffsetTest:
    """Compare a run with its offset twin (module docstring).

    Parameters
    ----------
    base, shifted : SimulationResult
        The run and the same run with :class:`OffsetGuidance`; same time grid.
    t_on : float
        When the offset started [s].
    window : (float, float)
        [s].
    base_command, shifted_command : (K,) ndarray, optional
        The strategy's own heading command in each run [rad] (:func:`heading_command`,
        :meth:`OffsetGuidance.own_command`: without the offset); by default the recorded
        heading reference of ``base`` and that of ``shifted`` less the offset from
        ``t_on``.

    Raises
    ------
    InputError
        If the two runs do not share their time grid.
    """
    n = min(len(base.t), len(shifted.t))
    if not np.array_equal(base.t[:n], shifted.t[:n]):
        raise InputError("offset test: the run and its offset twin have different time grids")
    t = base.t[:n]
    if base_command is None:
        base_command = base.eta_ref[:, 5]
    if shifted_command is None:
        shifted_command = _without_offset(shifted, None, t_on, OFFSET_RAD)
    completed = bool(shifted.t[-1] >= window[1] - 1e-9 and base.t[-1] >= window[1] - 1e-9)
    inside = (t >= window[0]) & (t <= window[1])
    change = wrap_angle(shifted.eta[:n, 5] - base.eta[:n, 5])
    follow = change - wrap_angle(np.asarray(shifted_command, float)[:n]
                                 - np.asarray(base_command, float)[:n])
    median = float(np.median(change[inside])) if np.any(inside) else float("nan")
    followed = float(np.median(follow[inside])) if np.any(inside) else float("nan")
    xte = shifted.cross_track_error()
    xt = float(np.max(xte[shifted.t >= t_on])) if np.any(shifted.t >= t_on) else float("nan")
    controlled = bool(completed and abs(followed - OFFSET_RAD) <= OFFSET_TOLERANCE_RAD
                      and xt <= OFFSET_CROSS_TRACK_M)
    return OffsetTest(t_on=float(t_on), window=(float(window[0]), float(window[1])),
                      median_change=median, median_follow=followed, max_cross_track=xt,
                      completed=completed, controlled=controlled)


def run_offset(scenario: Scenario, base: SimulationResult, last_fault: float,
               base_command: NDArray[np.float64] | None = None,
               **run_kwargs: Any) -> OffsetTest | None:
    """Fly ``scenario`` with its guidance offset and compare with ``base`` (its own run).

    Parameters
    ----------
    scenario : Scenario
        The scenario of ``base``, strategy applied.
    base : SimulationResult
        Its run.
    last_fault : float
        Time of the last fault [s].
    base_command : (K,) ndarray, optional
        The strategy's heading command in ``base`` (:func:`heading_command` with the
        guidance ``base`` was flown with) [rad]; its recorded heading reference by default,
        which is the command of every guidance that does not record one.
    **run_kwargs
        Passed to :meth:`Scenario.run` (a fresh allocator, controller, estimator: the same
        ones the base run was built with, unused).

    Returns
    -------
    OffsetTest or None
        None if the run is too short after the last fault for the test.
    """
    times = offset_schedule(last_fault, float(base.t[-1]))
    if times is None:
        return None
    t_on, w0, w1 = times
    guidance = scenario.make_guidance()
    wrapped = OffsetGuidance(scenario.path if guidance is None else guidance, t_on)
    shifted = scenario.run(guidance=wrapped, **run_kwargs)
    return offset_test(base, shifted, t_on, (w0, w1),
                       base.eta_ref[:, 5] if base_command is None else base_command,
                       wrapped.own_command(shifted))


@dataclass(frozen=True)
class Verdict:
    """The criterion applied to one run.

    Attributes
    ----------
    path_kept : bool
    heading : str
        One of :data:`HEADING_VERDICTS`: ``"kept"``, ``"lost"`` (controlled, but further
        from its command than the bound), ``"not controlled"`` (failed the offset test, or
        it could not be run), ``"not judged"`` (the criterion has no heading bound, or the
        run has no fault).
    success : bool
        Path kept and, where judged, heading kept.
    max_cross_track, final_error, finish_time, max_error_after_fault : float
        The path numbers [m, m, s, m].
    heading_deviation : float
        Largest ``|psi - psi_ref|`` from the grace time after the last fault [rad].
    offset : OffsetTest or None
    reasons : tuple of str
        Which bounds failed, for tables.
    """

    path_kept: bool
    heading: str
    success: bool
    max_cross_track: float
    final_error: float
    finish_time: float
    max_error_after_fault: float
    heading_deviation: float
    offset: OffsetTest | None
    reasons: tuple[str, ...]

    @property
    def label(self) -> str:
        """``"pass"``, ``"fail: path"``, ``"fail: heading"`` or ``"heading not controlled"``."""
        if not self.path_kept:
            return "fail: path"
        if self.heading == "not controlled":
            return "heading not controlled"
        if self.heading == "lost":
            return "fail: heading"
        return "pass"


def judge(result: SimulationResult, criterion: SuccessCriterion, fault_times: list[float],
          offset: OffsetTest | None = None,
          command: NDArray[np.float64] | None = None) -> Verdict:
    """Apply the criterion to a run (module docstring).

    Parameters
    ----------
    result : SimulationResult
        The run (with waypoints).
    criterion : SuccessCriterion
    fault_times : list of float
        When each fault happened [s] (empty: a fault-free run).
    offset : OffsetTest, optional
        The run's offset test (:func:`run_offset`); needed for a heading verdict when the
        criterion judges the heading and the run has a fault and keeps its path, else
        "not controlled".
    command : (K,) ndarray, optional
        The strategy's heading command at each sample (:func:`heading_command`); the
        recorded heading reference by default.

    Returns
    -------
    Verdict
    """
    m = result.metrics()
    reasons = []
    xt = m["max_cross_track_m"]
    xt = float("nan") if xt is None else float(xt)
    fe = float(m["final_position_error_m"])
    t_fin = finish_time(result, criterion.final_error)
    first = min(fault_times) if fault_times else None
    if first is not None and first < result.t[-1]:
        err_after = float(result.window(first, float(result.t[-1])).metrics()
                          ["max_position_error_norm_m"])
    else:
        err_after = float(m["max_position_error_norm_m"])
    if criterion.max_cross_track is not None and not xt <= criterion.max_cross_track:
        reasons.append(f"cross-track {xt:.3g} m > {criterion.max_cross_track:g} m")
    if not fe <= criterion.final_error:
        reasons.append(f"final error {fe:.3g} m > {criterion.final_error:g} m")
    deadline = float(result.t[-1]) if criterion.finish_by is None else criterion.finish_by
    if not t_fin <= deadline:
        reasons.append(f"not within {criterion.final_error:g} m of the goal by {deadline:g} s")
    if criterion.max_error is not None and not err_after <= criterion.max_error:
        reasons.append(f"error after the fault {err_after:.3g} m > {criterion.max_error:g} m")
    if not result.completed:
        reasons.append("the run stopped early")
    path_kept = not reasons
    last = max(fault_times) if fault_times else None
    dev = heading_deviation(result, (last or float(result.t[0])) + criterion.heading_grace,
                            command)
    if not criterion.judges_heading or last is None or (offset is None and not path_kept):
        heading = "not judged"  # (a path lost fails whatever the heading does)
    elif offset is None or not offset.controlled:
        heading = "not controlled"
        reasons.append("heading not controlled (offset test)")
    elif dev <= criterion.max_heading_deviation:
        heading = "kept"
    else:
        heading = "lost"
        reasons.append(f"heading {dev:.3g} rad from its command > "
                       f"{criterion.max_heading_deviation:g} rad")
    return Verdict(path_kept=path_kept, heading=heading,
                   success=path_kept and heading in ("kept", "not judged"),
                   max_cross_track=xt, final_error=fe, finish_time=t_fin,
                   max_error_after_fault=err_after, heading_deviation=dev, offset=offset,
                   reasons=tuple(reasons))


#: The outcomes of a run, as tables and the map show them (:attr:`Verdict.label`;
#: ``"not applicable"`` for a strategy that refused the vehicle or fault set,
#: :class:`~auvctl.exceptions.NotApplicableError`; ``"error"`` for a run that did not
#: finish).
OUTCOMES = ("pass", "heading not controlled", "fail: heading", "fail: path",
            "not applicable", "error")


def row_outcome(row: dict[str, Any]) -> str:
    """The outcome of a campaign ``row`` (its ``status``, ``path_kept``, ``heading_verdict``
    and ``success`` columns): one of :data:`OUTCOMES`."""
    if row.get("status") == "not applicable":
        return "not applicable"
    if row.get("status") != "ok":
        return "error"
    if not row.get("path_kept", row.get("success")):
        return "fail: path"
    verdict = row.get("heading_verdict")
    if verdict == "not controlled":
        return "heading not controlled"
    if verdict == "lost":
        return "fail: heading"
    return "pass" if row.get("success") else "fail: path"
