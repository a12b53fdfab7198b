"""Fault-aware guidance: the heading an under-actuated horizontal plane can hold.

When thrusters fail so that the remaining ones can no longer make the horizontal force
``(X, Y)`` and the yaw moment ``N`` independently (rank 2 of the ``X, Y, N`` rows of the
working thrusters' ``B``; e.g. the paper's Case 2 after T1 and T4 fail, where T2 and T3
give ``N = a X + b Y``), every achievable ``tau_h = (X, Y, N)`` satisfies one linear
relation ``c^T tau_h = 0``, with ``c`` the left null vector of those rows. A heading fixed in
advance then cannot be held while the vehicle moves: the force that steady motion needs
comes with a yaw moment. The guidance laws here instead take the heading at which the motion
the path needs is sustainable with the remaining thrusters and no unbalanced yaw moment, and
turn it as the path turns: one predicts it, one chooses and holds it (below).

The physics (derived from the vehicle model, not only from the geometry):

- Steady motion at speed ``U`` in the body direction ``beta`` (``nu = U (cos beta,
  sin beta, 0, 0, 0, 0)``) needs the generalised force ``tau(beta) = C(nu) nu + D(nu) nu``
  (Fossen 2021, Eq. 6.2 at zero acceleration; ``C`` includes the added-mass Munk moment
  ``(Y_vdot - X_udot) u v``, ``D`` the linear and quadratic damping). Drag is not parallel
  to the velocity when surge and sway damping differ, so the direction the vehicle can
  *move* without yawing, ``beta*`` with ``c^T tau_h(beta*) = 0``, is not the direction it
  can *push* without yawing (``c^T (X, Y, 0) = 0``): for the paper's AUV after T1 and T4
  fail the push direction is 30.4 deg to port of the bow but the motion direction only
  4.0 deg (surge drag is ten times smaller than sway drag).
- With ``beta*`` found, the heading command is ``psi_c = chi - beta*`` where ``chi`` is the
  course of the path's current leg (NED). Of the roots of ``c^T tau_h(beta) = 0`` (motion
  "nose first" or "tail first" along the same line) the guidance takes one where the
  unbalanced moment restores the heading: with the horizontal force held by the position
  loop, a heading error ``d psi`` changes the body direction of motion by ``-d psi`` and the
  thrusters' coupled moment by ``-(d/d beta)(c^T tau_h / -c_N) d psi``; the root is stable if
  that opposes the error (a towed body: the thrusters' common point of action leads). Where
  ``c_N = 0`` (yaw independent, a force direction lost) both roots are equally good and the
  one nearer the current command is kept.
- Every heading change slides the vehicle sideways: every yaw moment the two thrusters make
  comes with a force through their common point of action (the intersection of their lines
  of action, 0.8 m ahead and 0.47 m to port for T2/T3). Near rest this is exact to first
  order: with linear damping ``D_l`` and mass ``M`` (added mass included), ``q = D_l e + M
  nu`` over the horizontal DOFs (``e`` the body-frame pose offset) obeys ``q_dot = B_h T``,
  so ``J = c . q`` is *conserved* by anything the thrusters do. A heading change ``d psi``
  at rest costs a position change with ``c_X d_u dx + c_Y d_v dy = -c_N d_r d psi``: 1.25 m
  of sway per radian for T2/T3 (``d_r / (b d_v)`` = 200 / (0.8 x 200)).

Two strategies are built on this (:mod:`auvctl.strategy`):

- :class:`PositionFirstGuidance` (strategy ``"position-first"``): the position is served
  first by the allocation and the heading turns only by the moment the motion itself
  produces (a towed body); its heading reference is the model's *prediction* of that turn,
  which no loop acts on.
- :class:`FaultAwareGuidance` (strategy ``"fault-aware"``): the heading is *controlled*. The
  allocation serves ``X, Y, N`` together in one weighted level (:mod:`auvctl.strategy`), so
  the heading loop's demand acts, and the guidance chooses a heading command the vehicle
  can hold while it follows the path: the predicted turn as a plan, an integral of the
  signed cross-track error that corrects the plan for a wrong model while the reference
  moves, the heading allowed by the invariant ``J`` (which makes the position error
  removable) while it does not, and a heading-rate feed-forward (see its Notes).

When the working thrusters make ``X, Y, N`` independently (no fault, or one horizontal
fault on the paper's AUV) the guidance returns the path's reference unchanged, so a run
without faults is the same run to the last bit. With fewer than two independent horizontal
DOFs the position-first guidance returns the path's reference too (the allocator reports
the lost DOFs); the fault-aware guidance refuses such a state, and one without any yaw
moment or any horizontal force, with :class:`~auvctl.exceptions.NotApplicableError`
(:func:`heading_authority_refusal`). The reconfiguration is chosen from the health
*estimate* at each control instant (the one the allocator uses), so it starts when a fault
is declared.

Position reference: the path's time-parameterised point, as for :class:`WaypointPath`.

References
----------
Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., 2021:
Eq. 6.2 (model), section 12.4 (line-of-sight path following, course vs heading and the
crab/drift angle ``beta``); Rauber et al., Eq. 23 (the T2/T3 configuration).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError, NotApplicableError, ParameterError
from ..health import ThrusterHealth
from ..kinematics import wrap_angle
from ..params import Vehicle
from ..vehicle import configuration_matrix, coriolis_from_mass, damping_matrix, mass_matrix
from .coupling import (
    H_ROWS,
    HorizontalCoupling,
    heading_authority_refusal,
    horizontal_coupling,
    moment_free_direction,
)
from .path import WaypointPath

__all__ = ["FaultAwareGuidance", "PositionFirstGuidance", "HorizontalCoupling",
           "horizontal_coupling", "heading_authority_refusal", "moment_free_direction",
           "scale_damping",
           "scale_added_mass", "signed_cross_track"]

_H = H_ROWS  # rows X, Y, N of tau

#: Distance to the reference point [m] within which the pure-pursuit heading (used when yaw
#: is independent of the forces) is held instead of recomputed: the direction to a point
#: the vehicle sits on is undefined.
PURSUIT_DEADBAND = 0.02

#: Dead zone of the planned turn's adaptation [m]: cross-track errors below it do not
#: adapt the plan. The fault-free Case 1 cuts its corners by 0.035 m, always to the inside
#: of the turn, so a cross-track error of that size is correlated with the turn rate
#: whatever the model; 0.05 m leaves it out.
ADAPTATION_DEADZONE = 0.05


class PositionFirstGuidance:
    """Pose reference with a heading *predicted* from the health estimate and the model.

    Parameters
    ----------
    path : WaypointPath
        The path; its time-parameterised point is the position reference, and its heading
        the heading reference while the horizontal plane is fully actuated.
    model : Vehicle
        The vehicle model the guidance uses (moment-free direction, turning dynamics); its
        damping may differ from the plant's, which is the robustness check. Its thruster
        layout gives ``B``.
    speed : float, optional
        Speed through the water [m/s] at which the heading dynamics are predicted while the
        reference moves horizontally; the path's speed by default.

    Raises
    ------
    ParameterError
        If the model's horizontal DOFs cannot be steered at all (fewer than two independent
        horizontal DOFs with every thruster working), or a non-positive speed.

    Notes
    -----
    While steered, the heading reference ``psi_c`` (a prediction: with the position served
    first no loop acts on it; :class:`FaultAwareGuidance` uses the same dynamics as the plan
    of a heading it holds) obeys the model's own turning dynamics
    with the position held on the path: ``(I_z - N_rdot) r_dot + d_r(r) r = M(chi - psi_c)``
    with ``M(beta) = c . tau_h(beta) / (-c_N)`` the unbalanced coupled moment of steady
    motion at ``speed`` in body direction ``beta`` (:func:`moment_free_direction`), ``chi``
    the course of the reference's leg, ``d_r(r) = -(N_r + N_rr |r|)``. It settles at
    ``chi - beta*`` (no yaw moment needed); where the reference does not move horizontally
    (a vertical leg, a hold, the end) ``M = 0`` and the reference holds. This is the heading
    the remaining thrusters can sustain while the position loop keeps the vehicle on the
    path: it is the only yaw moment they can make without giving up position.
    """

    #: Name used in messages.
    label = "position-first"

    def __init__(self, path: WaypointPath, model: Vehicle, *,
                 speed: float | None = None) -> None:
        self.path = path
        self.model = model
        self.B = configuration_matrix(model.thrusters)
        self.speed = float(path.speed if speed is None else speed)
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ParameterError(f"{self.label} guidance: speed: expected a positive speed "
                                 f"[m/s], got {speed!r}")
        healthy = horizontal_coupling(self.B, np.ones(model.n_thrusters, bool))
        if healthy.rank < 2:
            raise NotApplicableError(
                f"{self.label} guidance does not apply to {model.name!r}: with every thruster "
                f"working its thrusters make only {healthy.rank} independent horizontal "
                "DOF(s) of X, Y, N; at least 2 are needed to steer")
        M = mass_matrix(model)
        self._M = M
        self._Iz = float(M[5, 5])
        self._Nr = float(-model.linear_damping[5])
        self._Nrr = float(-model.quadratic_damping[5])
        self._cache: dict[bytes, tuple[HorizontalCoupling, list[tuple[float, float]]]] = {}
        self.reset(model, path.start_time)

    @property
    def waypoints(self) -> NDArray[np.float64]:
        """(k, 3) waypoints of the path followed, NED [m] (recorded in the result)."""
        return self.path.waypoints

    # -- the Guidance protocol (auvctl.guidance.Guidance) ------------------------------------
    def reset(self, vehicle: Vehicle, t0: float) -> None:
        """Start a run: forget the heading command.

        Parameters
        ----------
        vehicle : Vehicle
            The simulated vehicle (its thruster count must match the model's).
        t0 : float
            Start time [s].
        """
        if vehicle.n_thrusters != self.model.n_thrusters:
            raise InputError(f"{self.label} guidance: the model has {self.model.n_thrusters} "
                             f"thrusters, the vehicle {vehicle.name!r} has "
                             f"{vehicle.n_thrusters}")
        self._psi_cmd: float | None = None
        self._r_cmd = 0.0
        self._t_prev = float(t0)
        self._course: float | None = None
        #: Factor on the model's coupled moment in the planned turn (1: the model's own).
        self._turn_gain = 1.0
        #: ``"path"`` (the path's heading) or ``"steered"`` (commanded from the coupling).
        self.mode = "path"

    def coupling(self, health: ThrusterHealth) -> tuple[HorizontalCoupling,
                                                        list[tuple[float, float]]]:
        """The horizontal coupling of a health state and its moment-free directions (cached).

        Parameters
        ----------
        health : ThrusterHealth
        """
        key = health.working.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            hc = horizontal_coupling(self.B, health.working)
            roots = (moment_free_direction(self.model, hc.c, self.speed)
                     if hc.rank == 2 else [])
            hit = (hc, roots)
            self._cache[key] = hit
        return hit

    def coupled_moment(self, c: NDArray[np.float64], beta: float, speed: float) -> float:
        """Unbalanced yaw moment of steady motion in body direction ``beta`` [N m].

        ``c . tau_h / (-c_N)``: the moment the thrusters make with the force that motion at
        ``speed`` [m/s] needs, minus the moment it needs (positive turns to starboard).

        Parameters
        ----------
        c : (3,) ndarray
            Coupling vector with ``c_N < 0`` (:func:`horizontal_coupling`).
        beta : float
            Body direction of motion [rad].
        speed : float
            [m/s].
        """
        nu = speed * np.array([math.cos(beta), math.sin(beta), 0.0, 0.0, 0.0, 0.0])
        tau = coriolis_from_mass(self._M, nu) @ nu + damping_matrix(self.model, nu) @ nu
        return float(c @ tau[_H]) / -float(c[2])

    def turn_time_constant(self, health: ThrusterHealth) -> float | None:
        """Time constant of the model's turning dynamics at the moment-free direction [s].

        ``tau_psi = d_r |c_N| / g'(beta*)`` with ``d_r`` the linear yaw damping and ``g'``
        the slope of ``c . tau_h`` at the stable root (:func:`moment_free_direction`); None
        where the health state is not steered or yaw is independent of the forces.

        Parameters
        ----------
        health : ThrusterHealth
        """
        hc, roots = self.coupling(health)
        slopes = [sl for _, sl in roots if sl > 0]
        if hc.rank != 2 or abs(hc.c[2]) <= 1e-9 or not slopes:
            return None
        return self._Nr * abs(float(hc.c[2])) / max(slopes)

    def leg_course(self, t: float) -> float | None:
        """Course [rad] of the path's leg at ``t`` (NED), None where the reference does not
        move horizontally (a vertical leg, a hold, the end).

        Parameters
        ----------
        t : float
            Time [s].
        """
        v = self.path.velocity(t)
        if math.hypot(v[0], v[1]) < 1e-9 * self.speed:
            return None
        return math.atan2(v[1], v[0])

    def reference(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
                  health: ThrusterHealth) -> NDArray[np.float64]:
        """Pose reference at one control instant.

        Parameters
        ----------
        t : float
            Time [s].
        eta : (6,) ndarray
            Measured pose [m, rad] (its heading starts the command when a fault is declared).
        nu : (6,) ndarray
            Measured body velocity [m/s, rad/s] (unused).
        health : ThrusterHealth
            Health estimate.

        Returns
        -------
        (6,) ndarray
            ``[x_r, y_r, z_r, 0, 0, psi_c]`` [m, rad].
        """
        ref = self.path.eta_ref(t)
        dt = max(0.0, t - self._t_prev)
        self._t_prev = t
        hc, roots = self.coupling(health)
        if hc.rank != 2 or not roots:
            self.mode = "path"
            self._psi_cmd = None
            return ref
        self.mode = "steered"
        if self._psi_cmd is None:
            # The command starts from the heading the vehicle has when the fault is declared.
            self._psi_cmd = float(eta[5])
            self._r_cmd = 0.0
        chi = self.leg_course(t)
        if chi is not None:
            self._course = chi
        if abs(hc.c[2]) <= 1e-9:
            # Yaw independent of the forces (c_N = 0) but a force direction lost: point the
            # direction the thrusters can push along the line of sight to the reference
            # point (pure pursuit, Fossen 2021 sec. 12.4), which also corrects the
            # cross-track error; hold it within PURSUIT_DEADBAND of the point.
            e = ref[:2] - np.asarray(eta[:2], float)
            if math.hypot(e[0], e[1]) > PURSUIT_DEADBAND:
                chi = math.atan2(e[1], e[0])
        if chi is None or abs(hc.c[2]) <= 1e-9:
            # No horizontal motion: nothing turns the vehicle and any heading is moment-free.
            # Yaw independent of the forces: the heading loop turns the vehicle directly.
            if chi is not None:
                target = min((chi - b for b, _ in roots),
                             key=lambda h: abs(wrap_angle(h - self._psi_cmd)))
                self._psi_cmd = float(self._psi_cmd + wrap_angle(target - self._psi_cmd))
            ref[5] = self._psi_cmd
            return ref
        # Integrate the model's turning dynamics over dt (semi-implicit Euler, 10 substeps).
        n_sub = 10
        h = dt / n_sub
        psi, r = self._psi_cmd, self._r_cmd
        for _ in range(n_sub):
            Mz = self._turn_gain * self.coupled_moment(hc.c, chi - psi, self.speed)
            r = (self._Iz * r + h * Mz) / (self._Iz + h * (self._Nr + self._Nrr * abs(r)))
            psi += h * r
        self._psi_cmd, self._r_cmd = float(psi), float(r)
        ref[5] = self._psi_cmd
        return ref

    def target_heading(self, health: ThrusterHealth, course: float) -> float | None:
        """Heading [rad] at which motion along ``course`` needs no yaw moment (the stable
        root), or None if the health state is not steered.

        Parameters
        ----------
        health : ThrusterHealth
        course : float
            Course over ground [rad], NED.
        """
        hc, roots = self.coupling(health)
        if hc.rank != 2 or not roots:
            return None
        stable = [b for b, slope in roots if slope > 0] or [b for b, _ in roots]
        return float(wrap_angle(course - stable[0]))


def _six_factors(factors: ArrayLike, what: str) -> NDArray[np.float64]:
    """``factors`` as 6 positive finite per-DOF factors, or a ParameterError naming ``what``."""
    f = np.asarray(factors, dtype=float)
    if f.shape != (6,) or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError(f"{what}: expected 6 positive factors for X, Y, Z, K, M, N, got "
                             f"{np.asarray(factors).tolist()}")
    return f


def scale_damping(vehicle: Vehicle, factors: ArrayLike) -> Vehicle:
    """A copy of ``vehicle`` with each DOF's linear and quadratic damping scaled.

    Parameters
    ----------
    vehicle : Vehicle
    factors : (6,) array_like
        Factors on ``Xu, Yv, Zw, Kp, Mq, Nr`` and ``Xuu, ..., Nrr`` [-], > 0.

    Raises
    ------
    ParameterError
        Unless 6 positive finite factors.
    """
    from dataclasses import replace

    f = _six_factors(factors, "damping_scale")
    return replace(vehicle, linear_damping=vehicle.linear_damping * f,
                   quadratic_damping=vehicle.quadratic_damping * f)


def scale_added_mass(vehicle: Vehicle, factors: ArrayLike) -> Vehicle:
    """A copy of ``vehicle`` with each DOF's added mass scaled.

    Parameters
    ----------
    vehicle : Vehicle
    factors : (6,) array_like
        Factors on ``X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot`` [-], > 0.

    Raises
    ------
    ParameterError
        Unless 6 positive finite factors.
    """
    from dataclasses import replace

    f = _six_factors(factors, "added_mass_scale")
    return replace(vehicle, added_mass=vehicle.added_mass * f)


def signed_cross_track(waypoints: NDArray[np.float64], p: ArrayLike
                       ) -> tuple[float, float] | None:
    """Signed horizontal distance [m] from ``p`` to the nearest horizontal leg of the path,
    and that leg's course [rad].

    The distance is positive to starboard of the leg's course (NED: to the right when
    looking along it). Legs without horizontal length (vertical legs) are left out; None if
    every leg is one.

    Parameters
    ----------
    waypoints : (k, 3) ndarray
        NED [m].
    p : (2,) or (3,) array_like
        Position, NED [m] (only north and east are used).
    """
    px, py = float(p[0]), float(p[1])
    best: tuple[float, float, float] | None = None
    for i in range(len(waypoints) - 1):
        ax, ay = float(waypoints[i, 0]), float(waypoints[i, 1])
        dx, dy = float(waypoints[i + 1, 0]) - ax, float(waypoints[i + 1, 1]) - ay
        L2 = dx * dx + dy * dy
        if L2 < 1e-18:
            continue
        s = min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / L2))
        rx, ry = px - ax - s * dx, py - ay - s * dy
        dist = math.hypot(rx, ry)
        if best is None or dist < best[0] - 1e-12:
            best = (dist, (dx * ry - dy * rx) / math.sqrt(L2), math.atan2(dy, dx))
    return None if best is None else (best[1], best[2])


class FaultAwareGuidance(PositionFirstGuidance):
    """Pose reference with a heading command chosen for the remaining thrusters, and held.

    Used with an allocation that serves ``X, Y, N`` together (strategy ``"fault-aware"``,
    :mod:`auvctl.strategy`): the heading loop's demand then acts on the vehicle, and this
    guidance chooses a command under which the vehicle can both hold the heading and follow
    the path. Where the working thrusters make ``X, Y, N`` independently it returns the
    path's reference unchanged, like :class:`PositionFirstGuidance`.

    Parameters
    ----------
    path : WaypointPath
    model : Vehicle
        The guidance's vehicle model (its damping and added mass may be wrong: the
        robustness check).
    speed : float, optional
        See :class:`PositionFirstGuidance`.
    k_theta : float, default 0.5
        The loop's attitude gain [1/s] (:class:`auvctl.controller.ControllerGains`; the
        paper's by default): it turns the command's rate into the feed-forward.
    cross_track_gain : float, default 0
        ``k_P`` [rad / m]: a proportional (line-of-sight) term ``-k_P y_e`` on the command;
        off by default (with it, the command moves with every corner cut and the heading
        loop follows a command that changes as fast as the position does).
    cross_track_integral_gain : float, default 0.06
        ``k_I`` [rad / (m s)] of the plan's correction (Notes).
    correction_limit : float, default 0.5
        Bound on that correction [rad].
    turn_adaptation_gain : float, default 0
        ``gamma`` [1 / (m rad)] of the planned turn's adaptation (Notes); 0, the default,
        turns it off.

    Notes
    -----
    In a coupled health state (rank 2, ``c_N != 0``) the command is built from three parts.

    *While the reference moves horizontally* the command is ``psi_c = psi_p + delta - k_P
    y_e``:
    ``psi_p`` is the plan, the model's own turning dynamics with the position held on the
    path (:class:`PositionFirstGuidance`, Notes): the heading under which the force the path
    needs comes with the yaw moment that heading needs, including the towed-body turn after a
    change of course; ``delta`` corrects it for a wrong model, ``delta_dot = -k_I y_e`` with
    ``y_e`` the signed cross-track error (:func:`signed_cross_track`) -- an integral
    line-of-sight correction (Fossen 2021, section 12.4): a wrong moment-free direction makes
    the vehicle crab off the path at ``U sin(d beta)``, and ``delta`` turns the heading until
    it does not. With ``U`` = 0.06 m/s and ``k_I`` = 0.06 the cross-track error obeys
    ``y_e'' + U k_I y_e = 0`` plus the position loop's own damping: a 105 s period, slower
    than the position loop so that it does not fight it, and fast enough to remove within
    one leg a lateral error a wrong heading leaves (with 0.02, a 180 s period, the lateral
    error a heading offset leaves on the moving legs of Case 2 was still there when the
    reference stopped, and the rest heading of ``J`` took most of the offset back: a median
    change of 0.061 rad instead of 0.122 in ``tests/test_heading_authority.py``).

    *While it does not* (a vertical leg, a hold, the end) any heading is moment-free, but
    the invariant ``J = c . (D_l e + M nu)`` (module docstring) ties the heading that can be
    reached to the position error: the command is the heading at which the target pose has
    the vehicle's present ``J``, ``psi_c = psi + J / (c_N d_r)`` with ``e`` the body-frame
    offset from the reference point. ``J`` is conserved by the thrusters, so this command
    is constant while the vehicle moves to it, and the position error can go to zero. The
    plan continues from it when the reference moves again. A model without linear yaw
    damping (``d_r = 0``: the BlueROV2's yaw damping is purely quadratic) has no such
    ``J``: near rest its damping vanishes and the coupling only constrains the
    acceleration, so the vehicle, heading held, can still move along one body direction;
    the command then holds. (Turning that direction towards the reference point instead,
    pure pursuit, was tried: it asks for heading changes of order 1 rad for position errors
    of a few centimetres: on the BlueROV2 with T1 and T2 lost the command jumped 2.6 rad
    at rest, and with the yaw weight 30 the vehicle spun through 13 rad.)

    *Adapting the planned turn*: the plan's turn is as fast as the model's ratio of yaw
    to sway damping makes it (its time constant ``d_r |c_N| / g'``), and with that ratio
    30 % off the planned heading turns 30-45 % too slowly or too fast after a change of
    course; the heading loop holds the wrong plan and the vehicle crabs off the path faster
    than ``delta`` corrects it. The plan's coupled moment is therefore scaled by a factor
    ``k`` (1 at the start, bounded to [0.5, 2]) adapted from the measured cross-track error
    while the plan turns, a gradient (MIT) rule: ``k_dot = -gamma y_dz r_p``, with ``r_p``
    the plan's turn rate (a faster turn moves the heading by ``r_p`` per unit of ``k``, and
    a heading increment increases ``y_e``'s rate) and ``y_dz`` the cross-track error less a
    dead zone of :data:`ADAPTATION_DEADZONE` (corners are cut to the inside of the turn
    whatever the model). On a straight leg ``r_p`` is zero and ``k`` does not move, so it
    does not turn the heading back from an offset of the command; with the model exact the
    error stays inside the dead zone and ``k`` stays 1 (Case 2 is the same run to the
    last bit). It is **off by default**: with ``gamma = 60`` the four damping corners that
    change the yaw-to-sway ratio keep 0.09-0.12 m of cross-track instead of 0.24-0.66 m,
    but the offset test of Case 2 drops from a median change of 0.122 to 0.099 rad (0.15
    +- 0.05 required): the cross-track error an offset of the command causes in the turns
    at 264 and 297 s adapts the plan too, and the plan then takes part of the offset back
    (docs/fault_tolerance.rst, "Robustness").

    *Feed-forward*: the heading reference handed to the controller is ``psi_c + r_c /
    k_theta``, with ``r_c = r_p - k_I y_e - k_P y_e'`` the command's own rate (``r_p`` the
    plan's; ``y_e'`` from the measured velocity), so the rate loop's demand is ``k_theta (psi_c -
    psi) + r_c`` and it does not lag a turning command by ``r_c / k_theta``.
    :meth:`command_history` gives ``psi_c`` and ``r_c`` of the last run.
    """

    label = "fault-aware"

    def __init__(self, path: WaypointPath, model: Vehicle, *, speed: float | None = None,
                 k_theta: float = 0.5, cross_track_gain: float = 0.0,
                 cross_track_integral_gain: float = 0.06,
                 correction_limit: float = 0.5, turn_adaptation_gain: float = 0.0) -> None:
        for name, value in (("k_theta", k_theta), ("cross_track_gain", cross_track_gain),
                            ("cross_track_integral_gain", cross_track_integral_gain),
                            ("correction_limit", correction_limit),
                            ("turn_adaptation_gain", turn_adaptation_gain)):
            if (isinstance(value, bool) or not isinstance(value, int | float)
                    or not math.isfinite(value) or value < 0 or (name == "k_theta" and value == 0)):
                raise ParameterError(f"fault-aware guidance: {name}: expected a non-negative "
                                     f"number, got {value!r}")
        self.k_theta = float(k_theta)
        self.k_p = float(cross_track_gain)
        self.k_i = float(cross_track_integral_gain)
        self.delta_max = float(correction_limit)
        self.gamma = float(turn_adaptation_gain)
        super().__init__(path, model, speed=speed)
        lin = -np.asarray(model.linear_damping, float)
        self._d = lin[_H]
        self._m = np.diag(self._M)[_H]

    def check_applies(self, health: ThrusterHealth) -> None:
        """Refuse a health state in which the strategy cannot act
        (:func:`heading_authority_refusal`).

        Parameters
        ----------
        health : ThrusterHealth
            A health estimate (the guidance checks each one it is given, once).

        Raises
        ------
        NotApplicableError
            Naming the vehicle, the fault set and why.
        """
        key = health.working.tobytes()
        if key in self._applies:
            return
        reason = heading_authority_refusal(self.B, health.working)
        if reason is not None:
            raise NotApplicableError(
                f"strategy {self.label!r} does not apply to {self.model.name!r} with "
                f"{health.describe(self.model.thruster_names)}: {reason}")
        self._applies.add(key)

    def reset(self, vehicle: Vehicle, t0: float) -> None:
        """Start a run: forget the command, its correction and its history."""
        self._applies: set[bytes] = getattr(self, "_applies", set())
        super().reset(vehicle, t0)
        self._delta = 0.0
        self._tc_prev = float(t0)
        self._hist: list[tuple[float, float, float]] = []

    def command_history(self) -> NDArray[np.float64]:
        """``(k, 3)`` rows ``[t, psi_c, r_c]`` [s, rad, rad/s] of the last run's control
        instants in a coupled state (the command without the feed-forward)."""
        return np.array(self._hist, dtype=float).reshape(-1, 3)

    def rest_heading(self, c: NDArray[np.float64], eta: NDArray[np.float64],
                     nu: NDArray[np.float64], ref: NDArray[np.float64]) -> float:
        """Heading [rad] at which the reference pose, at rest, has the vehicle's ``J``.

        Parameters
        ----------
        c : (3,) ndarray
            Coupling vector with ``c_N != 0``.
        eta, nu : (6,) ndarray
            Measured pose and velocity [m, rad, m/s, rad/s].
        ref : (6,) ndarray
            Reference pose (its position) [m].
        """
        psi = float(eta[5])
        cp, sp = math.cos(psi), math.sin(psi)
        dx, dy = float(eta[0] - ref[0]), float(eta[1] - ref[1])
        xb, yb = cp * dx + sp * dy, -sp * dx + cp * dy
        J = (c[0] * (self._d[0] * xb + self._m[0] * nu[0])
             + c[1] * (self._d[1] * yb + self._m[1] * nu[1]) + c[2] * self._m[2] * nu[5])
        return psi + float(J) / (float(c[2]) * self._d[2])

    def reference(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
                  health: ThrusterHealth) -> NDArray[np.float64]:
        """Pose reference at one control instant (see the class Notes).

        Parameters
        ----------
        t : float
            Time [s].
        eta, nu : (6,) ndarray
            Measured pose and body velocity [m, rad, m/s, rad/s].
        health : ThrusterHealth
            Health estimate.

        Returns
        -------
        (6,) ndarray
            ``[x_r, y_r, z_r, 0, 0, psi_c + r_c / k_theta]`` [m, rad].

        Raises
        ------
        NotApplicableError
            For a health estimate in which the strategy cannot act (:meth:`check_applies`).
        """
        self.check_applies(health)
        hc, roots = self.coupling(health)
        if hc.rank != 2 or not roots or abs(hc.c[2]) <= 1e-9:
            self._delta = 0.0
            self._tc_prev = float(t)
            return super().reference(t, eta, nu, health)
        dt = max(0.0, t - self._tc_prev)
        self._tc_prev = float(t)
        ref = super().reference(t, eta, nu, health)  # the plan psi_p (and its rate)
        if self.leg_course(t) is None and not self._d[2] > 0:
            # No linear yaw damping (the BlueROV2's is purely quadratic): no J to trade at
            # rest, any heading is moment-free there and the command holds (class Notes).
            psi_c = float(ref[5]) + self._delta
            self._r_cmd = 0.0
            r_c = 0.0
        elif self.leg_course(t) is None:
            psi_c = self.rest_heading(hc.c, eta, nu, ref)
            self._psi_cmd = psi_c - self._delta  # the plan continues from here
            self._r_cmd = 0.0
            r_c = 0.0
        else:
            xt = signed_cross_track(self.path.waypoints, eta)
            y_e = y_dot = 0.0
            if xt is not None:
                y_e, leg = xt
                # Rate of y_e: the NED velocity across the leg.
                psi = float(eta[5])
                vn = math.cos(psi) * nu[0] - math.sin(psi) * nu[1]
                ve = math.sin(psi) * nu[0] + math.cos(psi) * nu[1]
                y_dot = -math.sin(leg) * vn + math.cos(leg) * ve
                self._delta = min(self.delta_max,
                                  max(-self.delta_max, self._delta - dt * self.k_i * y_e))
                y_dz = math.copysign(max(0.0, abs(y_e) - ADAPTATION_DEADZONE), y_e)
                self._turn_gain = min(2.0, max(0.5, self._turn_gain
                                               - dt * self.gamma * y_dz * self._r_cmd))
            psi_c = float(ref[5]) + self._delta - self.k_p * y_e
            r_c = self._r_cmd - self.k_i * y_e - self.k_p * y_dot
        self._hist.append((float(t), psi_c, r_c))
        ref[5] = psi_c + r_c / self.k_theta
        return ref
