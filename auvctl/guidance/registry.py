"""The guidance laws by name: what a scenario's ``[guidance] law`` selects.

:data:`GUIDANCE_NAMES` lists them; :func:`make_guidance` builds one.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..params import Vehicle
from .fault_aware import (
    FaultAwareGuidance,
    PositionFirstGuidance,
    scale_added_mass,
    scale_damping,
)
from .path import WaypointPath
from .stepping import WaypointSteps

__all__ = ["GUIDANCE_NAMES", "make_guidance"]

#: Names of the guidance laws :func:`make_guidance` builds.
GUIDANCE_NAMES: tuple[str, ...] = ("path", "fault-aware", "position-first", "waypoint-steps")


def make_guidance(name: str, path: WaypointPath, vehicle: Vehicle, *,
                  damping_scale: ArrayLike | None = None,
                  added_mass_scale: ArrayLike | None = None, speed: float | None = None,
                  k_theta: float = 0.5, radius: float | None = None,
                  turn_adaptation_gain: float | None = None
                  ) -> FaultAwareGuidance | PositionFirstGuidance | WaypointSteps | None:
    """Build a guidance law by name (None for ``"path"``: the simulation's fast path).

    Parameters
    ----------
    name : {"path", "fault-aware", "position-first", "waypoint-steps"}
        ``"fault-aware"``: :class:`FaultAwareGuidance` (the heading chosen and held);
        ``"position-first"``: :class:`PositionFirstGuidance` (the heading predicted);
        ``"waypoint-steps"``: :class:`WaypointSteps` (the reference steps to the next
        waypoint when the vehicle arrives).
    path : WaypointPath
    vehicle : Vehicle
        The vehicle; the guidance's model is this vehicle with ``damping_scale`` and
        ``added_mass_scale`` applied.
    damping_scale : (6,) array_like, optional
        Error of the guidance's model damping, per DOF (1 = exact).
    added_mass_scale : (6,) array_like, optional
        Error of the guidance's model added mass, per DOF (1 = exact).
    speed : float, optional
        See :class:`PositionFirstGuidance`.
    k_theta : float, default 0.5
        The controller's attitude gain [1/s] (``"fault-aware"``'s rate feed-forward).
    radius : float, optional
        Arrival radius of ``"waypoint-steps"`` [m] (:class:`WaypointSteps`).
    turn_adaptation_gain : float, optional
        ``"fault-aware"``: gain of the planned turn's adaptation (:class:`FaultAwareGuidance`;
        its default unless given, 0: off).

    Raises
    ------
    ParameterError
        For an unknown name, an option the law does not take, or a vehicle where the
        fault-aware guidance does not apply.
    """
    model_options = (damping_scale is not None or added_mass_scale is not None
                     or speed is not None)
    if turn_adaptation_gain is not None and name != "fault-aware":
        raise ParameterError(f"guidance {name!r} takes no turn_adaptation_gain (an option "
                             "of 'fault-aware')")
    if radius is not None and name != "waypoint-steps":
        raise ParameterError(f"guidance {name!r} takes no radius (an option of "
                             "'waypoint-steps')")
    if name == "path":
        if model_options:
            raise ParameterError("guidance 'path' takes no options (damping_scale, "
                                 "added_mass_scale and speed are options of 'fault-aware' "
                                 "and 'position-first')")
        return None
    if name == "waypoint-steps":
        if model_options:
            raise ParameterError("guidance 'waypoint-steps' takes only radius (damping_scale, "
                                 "added_mass_scale and speed are options of 'fault-aware' "
                                 "and 'position-first')")
        return WaypointSteps(path) if radius is None else WaypointSteps(path, radius)
    if name in ("fault-aware", "position-first"):
        model = vehicle if damping_scale is None else scale_damping(vehicle, damping_scale)
        if added_mass_scale is not None:
            model = scale_added_mass(model, added_mass_scale)
        if name == "position-first":
            return PositionFirstGuidance(path, model, speed=speed)
        extra = ({} if turn_adaptation_gain is None
                 else {"turn_adaptation_gain": turn_adaptation_gain})
        return FaultAwareGuidance(path, model, speed=speed, k_theta=k_theta, **extra)
    raise ParameterError(f"unknown guidance {name!r}; expected one of "
                         f"{', '.join(GUIDANCE_NAMES)}")
