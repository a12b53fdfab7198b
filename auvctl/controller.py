"""The paper's tracking controller (paper Eqs. 19-20, after Choi & Kondo).

Two cascaded proportional loops, one translational and one rotational:

- translational: desired NED velocity ``v_r = k_rho (rho_r - rho)``, its Euclidean norm
  saturated at ``v_max`` with its direction kept; force ``F = k_v (v_r - v)`` in NED, with
  ``v = J1(eta) nu_1`` the NED velocity, rotated into the body frame for allocation,
  ``tau_1 = J1^T F`` (Eq. 19);
- rotational: desired rates ``w_r = k_theta (Theta_r - Theta)`` for pitch and yaw, each
  saturated at ``+-w_max``; moments ``[M, N] = k_w (w_r - [q, r])`` (Eq. 20). The yaw error is
  wrapped to ``(-pi, pi]``. Roll is not controlled (``K = 0``): the paper's vehicle has no
  thruster that makes a roll moment and relies on its metacentric height.

The rates compared with ``w_r`` are the body rates ``q, r``. The paper (and Choi & Kondo)
compare Euler-angle errors with angular velocities without a transformation; ``J2(phi,
theta)`` differs from the identity by terms of order ``phi`` and ``theta``, which stay below
about 1e-2 rad on the paper's missions.

Every gain and limit is a field of :class:`ControllerGains`. The paper gives the four gains;
the two limits are ours, with the reasoning on each field (docs/simulation.rst repeats it).

The control law is written once, compiled (:func:`paper_law`, :mod:`auvctl._jit`): the
compiled closed loop calls it, :func:`control_law_detailed` and :func:`control_law` are its
Python API. It is a pure function of the pose, velocity and reference, so the same function
serves the closed-loop simulation (:mod:`auvctl.simulation`) and the linear analysis (its
Jacobian at an operating point, where no limit is active, is :func:`linear_gains`).

The closed loop accepts any controller that follows the :class:`Controller` protocol (pose,
velocity and reference in, body-frame force demand out, with a reset before each run);
:class:`PaperController` is the paper's law in that form and the default of
:func:`auvctl.simulation.simulate`.

References
----------
Rauber et al., Eqs. 19-20; Choi & Kondo, OCEANS 2010; Fossen 2021, section 2.2 (J1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._jit import jit
from .exceptions import ParameterError
from .kinematics import j1_entries, rotation_matrix, wrap, wrap_angle

if TYPE_CHECKING:
    from .params import Vehicle

__all__ = [
    "Controller",
    "CONTROLLER_LAWS",
    "PaperController",
    "ControllerGains",
    "ControllerOutput",
    "GAIN_RANGE",
    "control_law",
    "control_law_detailed",
    "paper_law",
    "state_feedback_law",
    "tracking_error",
    "lti_law",
    "lti_data",
    "LAW_OUTPUTS",
    "KINEMATICS_SHA256",
    "linear_gains",
    "wrap_angle",
]


#: Names of the control laws a scenario's ``[controller] law`` selects: the paper's
#: (:class:`PaperController`, this module) and the reconfigurable LQR
#: (:class:`auvctl.reconfigurable_lqr.ReconfigurableLQR`).
CONTROLLER_LAWS: tuple[str, ...] = ("paper", "reconfigurable-lqr")

#: Range accepted for every gain and limit of :class:`ControllerGains` (SI units). The
#: paper's gains are 0.5 and 1000; nine orders of magnitude either side of 1 cover any
#: tuning, while a gain such as 1e200 cannot be meant (it is a typo for an exponent) and
#: would drive the force demand and its products with the state towards overflow.
GAIN_RANGE: tuple[float, float] = (1e-9, 1e9)

#: SHA-256 of ``auvctl/kinematics.py`` (:func:`auvctl._jit.source_digest`), whose compiled
#: ``j1_entries`` and ``wrap`` :func:`paper_law` compiles in (see
#: :data:`auvctl.vehicle.KINEMATICS_SHA256`: updating it recompiles this file's law).
KINEMATICS_SHA256 = "81866608a6a6214a2275fce3c1eea42635132b4c50400ead9feec082e80444c4"

#: Length of the output vector of :func:`paper_law`: ``tau`` (6), ``v_r`` (3), ``w_r`` (2),
#: ``F_ned`` (3), whether ``|v_r|`` was limited (1) and each rate (2), as 1.0 / 0.0.
LAW_OUTPUTS = 17


@dataclass(frozen=True)
class ControllerGains:
    """Gains and limits of the paper's controller (Eqs. 19-20).

    Attributes
    ----------
    k_rho : float, default 0.5
        Position gain: desired velocity per position error [1/s] (paper).
    k_theta : float, default 0.5
        Attitude gain: desired rate per angle error [1/s] (paper; ``k_theta = k_rho``).
    k_v : float, default 1000
        Velocity gain: force per velocity error [N s/m] (paper).
    k_w : float, default 1000
        Rate gain: moment per rate error [N m s/rad] (paper; ``k_w = k_v``).
    v_max : float, default 0.3
        Limit on the norm of the desired velocity ``v_r`` [m/s]. Not in the paper. Chosen
        from what the thrusters sustain: two thrusters act on each axis, 2 x 79.2 N at 24 V;
        sway and heave (the weakest axes, damping ``200 v + 300 v |v|``) need 87 N at
        0.3 m/s, about 55 % of that, which leaves the rest for acceleration and for the
        rotational loop. Surge could go faster, but the limit is on the norm, so the weakest
        direction sets it. It only acts on large errors (after a fault or a start off the
        path); tracking the paper's reference at 0.06 m/s never reaches it.
    w_max : float, default 0.2
        Limit on each desired rate ``|w_r|`` [rad/s]. Not in the paper. Pitch is the weakest
        rotational axis: T5 and T6 give at most 2 x 0.63 m x 79.2 N = 100 N m, and the damping
        ``200 q + 300 q |q|`` takes half of that at 0.19 rad/s; 0.2 rad/s (11.5 deg/s) is that
        rounded. Yaw (up to 201 N m from T1-T4) is limited alike so both axes behave the same.

    Raises
    ------
    ParameterError
        If any value is not a number within :data:`GAIN_RANGE`.
    """

    k_rho: float = 0.5
    k_theta: float = 0.5
    k_v: float = 1000.0
    k_w: float = 1000.0
    v_max: float = 0.3
    w_max: float = 0.2

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise ParameterError(f"controller.{f.name}: expected a number, got {value!r}")
            if not math.isfinite(value) or not GAIN_RANGE[0] <= value <= GAIN_RANGE[1]:
                raise ParameterError(
                    f"controller.{f.name}: expected a positive number in "
                    f"[{GAIN_RANGE[0]:g}, {GAIN_RANGE[1]:g}] (SI units), got {value!r}")
            object.__setattr__(self, f.name, float(value))

    def vector(self) -> NDArray[np.float64]:
        """``[k_rho, k_theta, k_v, k_w, v_max, w_max]``, the gains as :func:`paper_law`
        takes them."""
        return np.array([self.k_rho, self.k_theta, self.k_v, self.k_w, self.v_max, self.w_max])


@dataclass(frozen=True)
class ControllerOutput:
    """Everything the control law computes at one instant.

    Attributes
    ----------
    tau : (6,) ndarray
        Generalised force demand, body frame ``[X, Y, Z, K, M, N]`` [N, N m]; ``K = 0``.
    v_r : (3,) ndarray
        Desired velocity in NED after saturation [m/s].
    w_r : (2,) ndarray
        Desired pitch and yaw rates after saturation [rad/s].
    F_ned : (3,) ndarray
        Force demand in NED [N].
    velocity_limited : bool
        Whether ``|v_r|`` was limited to ``v_max``.
    rate_limited : (2,) ndarray of bool
        Whether each desired rate was limited to ``+-w_max``.
    """

    tau: NDArray[np.float64]
    v_r: NDArray[np.float64]
    w_r: NDArray[np.float64]
    F_ned: NDArray[np.float64]
    velocity_limited: bool
    rate_limited: NDArray[np.bool_]


@jit
def paper_law(x: np.ndarray, eta_ref: np.ndarray, gains: np.ndarray, out: np.ndarray) -> None:
    """The paper's control law (Eqs. 19-20) with its intermediate signals, into ``out``.

    Eq. 19: ``v_r = k_rho (rho_r - rho)`` with ``|v_r|`` limited to ``v_max`` (direction
    kept), ``F = k_v (v_r - J1 nu_1)`` in NED, ``tau_1 = J1^T F``. Eq. 20:
    ``w_r = k_theta (Theta_r - Theta)`` for pitch and yaw (yaw error wrapped), each limited
    to ``+-w_max``; ``[M, N] = k_w (w_r - [q, r])``; ``K = 0``. The limits are decided and
    applied so that nothing overflows: on ``k_rho |e|``, with ``|e|`` by ``math.hypot``
    where the squares would overflow or underflow; the limited velocity built from
    ``e / |e|`` (never ``inf / inf``); a limited rate as ``+-w_max`` itself.

    Parameters
    ----------
    x : (12,) ndarray
        Pose ``[x, y, z, phi, theta, psi]`` in NED [m, rad] and body velocity
        ``[u, v, w, p, q, r]`` [m/s, rad/s].
    eta_ref : (6,) ndarray
        Pose reference [m, rad]; roll is ignored.
    gains : (6,) ndarray
        ``k_rho, k_theta, k_v, k_w, v_max, w_max`` (:meth:`ControllerGains.vector`).
    out : (17,) ndarray
        Filled with ``tau`` [N, N m], ``v_r`` [m/s], ``w_r`` [rad/s], ``F_ned`` [N] and the
        three limit flags (:data:`LAW_OUTPUTS`).
    """
    # Python floats, so that plain Python (NUMBA_DISABLE_JIT=1) overflows to inf silently
    # where compiled code does, not with numpy's scalar warnings.
    k_rho = float(gains[0])
    k_theta = float(gains[1])
    k_v = float(gains[2])
    k_w = float(gains[3])
    v_max = float(gains[4])
    w_max = float(gains[5])
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = j1_entries(
        math.cos(x[3]), math.sin(x[3]), math.cos(x[4]), math.sin(x[4]), math.cos(x[5]),
        math.sin(x[5]))
    # Eq. 19: translational loop in NED.
    e0 = float(eta_ref[0] - x[0])
    e1 = float(eta_ref[1] - x[1])
    e2 = float(eta_ref[2] - x[2])
    e_sq = e0 * e0 + e1 * e1 + e2 * e2
    # sqrt of the squares where they neither overflow nor underflow, else math.hypot.
    e_norm = (math.sqrt(e_sq) if 1e-300 < e_sq < 1e300
              else math.hypot(math.hypot(e0, e1), e2))
    limited = k_rho * e_norm > v_max
    if limited:
        s = v_max / e_norm
        v0 = e0 * s
        v1 = e1 * s
        v2 = e2 * s
    else:
        v0 = k_rho * e0
        v1 = k_rho * e1
        v2 = k_rho * e2
    u = x[6]
    v = x[7]
    w = x[8]
    F0 = k_v * (v0 - (R00 * u + R01 * v + R02 * w))
    F1 = k_v * (v1 - (R10 * u + R11 * v + R12 * w))
    F2 = k_v * (v2 - (R20 * u + R21 * v + R22 * w))
    # Eq. 20: pitch and yaw rates (|yaw error| <= pi; pitch bounded by the simulation).
    eq = float(eta_ref[4] - x[4])
    er = float(wrap(eta_ref[5] - x[5]))
    q_limited = k_theta * abs(eq) > w_max
    r_limited = k_theta * abs(er) > w_max
    wq = math.copysign(w_max, eq) if q_limited else k_theta * eq
    wr = math.copysign(w_max, er) if r_limited else k_theta * er
    out[0] = R00 * F0 + R10 * F1 + R20 * F2
    out[1] = R01 * F0 + R11 * F1 + R21 * F2
    out[2] = R02 * F0 + R12 * F1 + R22 * F2
    out[3] = 0.0
    out[4] = k_w * (wq - x[10])
    out[5] = k_w * (wr - x[11])
    out[6] = v0
    out[7] = v1
    out[8] = v2
    out[9] = wq
    out[10] = wr
    out[11] = F0
    out[12] = F1
    out[13] = F2
    out[14] = 1.0 if limited else 0.0
    out[15] = 1.0 if q_limited else 0.0
    out[16] = 1.0 if r_limited else 0.0


@jit
def state_feedback_law(x: np.ndarray, eta_ref: np.ndarray, K: np.ndarray,
                       out: np.ndarray) -> None:
    """A static state feedback on the tracking error, ``tau = -K s``, into ``out[:6]``.

    ``s = [J1^T (p - p_ref), phi, wrap(theta - theta_r), wrap(psi - psi_r), nu]``: the
    position error in body axes (``J1``: Fossen 2021 Eq. 2.18), roll itself, the pitch and
    yaw errors wrapped to ``(-pi, pi]`` and the body velocity -- the state of the
    reconfigurable LQR (:class:`auvctl.reconfigurable_lqr.ReconfigurableLQR`, whose
    ``force`` calls this function and whose gains ``K`` change at declared health changes).

    Parameters
    ----------
    x : (12,) ndarray
        Pose [m, rad] and body velocity [m/s, rad/s].
    eta_ref : (6,) ndarray
        Pose reference [m, rad]; roll is not used.
    K : (6, 12) ndarray
        Gain [N/m, N m/rad, N s/m, N m s/rad].
    out : (>= 6,) ndarray
        ``tau`` [N, N m] into its first six entries.
    """
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = j1_entries(
        math.cos(x[3]), math.sin(x[3]), math.cos(x[4]), math.sin(x[4]), math.cos(x[5]),
        math.sin(x[5]))
    d0 = x[0] - eta_ref[0]
    d1 = x[1] - eta_ref[1]
    d2 = x[2] - eta_ref[2]
    s = np.empty(12)
    s[0] = R00 * d0 + R10 * d1 + R20 * d2
    s[1] = R01 * d0 + R11 * d1 + R21 * d2
    s[2] = R02 * d0 + R12 * d1 + R22 * d2
    s[3] = x[3]
    s[4] = wrap(x[4] - eta_ref[4])
    s[5] = wrap(x[5] - eta_ref[5])
    for j in range(6, 12):
        s[j] = x[j]
    for i in range(6):
        acc = 0.0
        for j in range(12):
            acc += K[i, j] * s[j]
        out[i] = -acc


@jit
def tracking_error(x: np.ndarray, eta_ref: np.ndarray, u: np.ndarray) -> None:
    """The input of a state-space controller: the tracking error in the body axes, then
    (if ``u`` has 12 entries) the body velocity.

    ``u[:6] = [J1^T (p_ref - p), phi_ref - phi, theta_ref - theta, wrap(psi_ref - psi)]``
    (``J1``: Fossen 2021 Eq. 2.18; the heading error wrapped to ``(-pi, pi]``), ``u[6:12] =
    nu`` -- what :class:`auvctl.linear.adapters.LTIController` feeds its system.

    Parameters
    ----------
    x : (12,) ndarray
        Pose [m, rad] and body velocity [m/s, rad/s].
    eta_ref : (6,) ndarray
        Pose reference [m, rad].
    u : (6,) or (12,) ndarray
        Filled with the error [m, m, m, rad, rad, rad] (and ``nu`` [m/s, rad/s]).
    """
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = j1_entries(
        math.cos(x[3]), math.sin(x[3]), math.cos(x[4]), math.sin(x[4]), math.cos(x[5]),
        math.sin(x[5]))
    d0 = eta_ref[0] - x[0]
    d1 = eta_ref[1] - x[1]
    d2 = eta_ref[2] - x[2]
    u[0] = R00 * d0 + R10 * d1 + R20 * d2
    u[1] = R01 * d0 + R11 * d1 + R21 * d2
    u[2] = R02 * d0 + R12 * d1 + R22 * d2
    u[3] = eta_ref[3] - x[3]
    u[4] = eta_ref[4] - x[4]
    u[5] = wrap(eta_ref[5] - x[5])
    if u.shape[0] == 12:
        for j in range(6):
            u[6 + j] = x[6 + j]


@jit
def lti_law(x: np.ndarray, eta_ref: np.ndarray, ctrl: np.ndarray, k: int,
            out: np.ndarray) -> bool:
    """One control instant of a discrete state-space controller, ``tau = C x_c + D u``.

    At instant ``k`` the controller state first advances over the interval before,
    ``x_c <- A_d x_c + B_d u_prev`` (not at the first instant), then ``u`` is
    :func:`tracking_error` and ``tau = C x_c + D u`` -- the update of
    :meth:`auvctl.linear.adapters.LTIController.force` (a continuous system enters as its
    zero-order-hold discretisation over the control period).

    Parameters
    ----------
    x : (12,) ndarray
        Pose [m, rad] and body velocity [m/s, rad/s].
    eta_ref : (6,) ndarray
        Pose reference [m, rad].
    ctrl : ndarray
        :func:`lti_data`; its state, last input and last instant are updated.
    k : int
        The control instant; nothing is done (False returned) if ``k`` is not after the
        last instant computed, so that each instant advances the state once.
    out : (>= 6,) ndarray
        ``tau`` [N, N m] into its first six entries.

    Returns
    -------
    bool
        Whether ``tau`` was computed.
    """
    nc = int(ctrl[0, 0])
    ni = int(ctrl[0, 1])
    if ctrl[0, 2] >= k:
        return False
    r_state = nc + 7
    if ctrl[0, 2] >= 0.0:  # not the first instant: x_c <- A_d x_c + B_d u_prev
        xn = np.empty(nc)
        for i in range(nc):
            s = 0.0
            for j in range(nc + ni):
                s += ctrl[1 + i, j] * ctrl[r_state, j]
            xn[i] = s
        for i in range(nc):
            ctrl[r_state, i] = xn[i]
    u = np.empty(ni)
    tracking_error(x, eta_ref, u)
    for j in range(ni):
        ctrl[r_state, nc + j] = u[j]
    for i in range(6):
        s = 0.0
        for j in range(nc + ni):
            s += ctrl[1 + nc + i, j] * ctrl[r_state, j]
        out[i] = s
    ctrl[0, 2] = k
    return True


def lti_data(Ad: ArrayLike, Bd: ArrayLike, C: ArrayLike, D: ArrayLike, x: ArrayLike,
             u_prev: ArrayLike | None = None, k_last: int = -1) -> NDArray[np.float64]:
    """A discrete state-space controller packed for :func:`lti_law`.

    Parameters
    ----------
    Ad, Bd : (nc, nc), (nc, ni) array_like
        State update over one control period (``ni`` = 6 or 12 inputs).
    C, D : (6, nc), (6, ni) array_like
        Output ``tau`` [N, N m].
    x : (nc,) array_like
        Controller state at the instant ``k_last`` (or the initial state).
    u_prev : (ni,) array_like, optional
        Input at ``k_last``; zeros by default.
    k_last : int, default -1
        Last instant computed (-1: none yet; the first call does not advance the state).

    Returns
    -------
    (nc + 8, max(nc + ni, 3)) ndarray
        Row 0 ``[nc, ni, k_last]``, rows ``1..nc`` ``[A_d | B_d]``, the next 6 ``[C | D]``,
        row ``nc + 7`` ``[x_c | u_prev]``.
    """
    Ad, Bd, C, D = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (Ad, Bd, C, D))
    ni = D.shape[1]
    nc = np.size(x)
    out = np.zeros((nc + 8, max(nc + ni, 3)))
    out[0, :3] = nc, ni, k_last
    if nc:
        out[1:1 + nc, :nc], out[1:1 + nc, nc:nc + ni] = Ad.reshape(nc, nc), Bd.reshape(nc, ni)
        out[1 + nc:7 + nc, :nc] = C.reshape(6, nc)
        out[nc + 7, :nc] = np.asarray(x, dtype=float)
    out[1 + nc:7 + nc, nc:nc + ni] = D
    if u_prev is not None:
        out[nc + 7, nc:nc + ni] = np.asarray(u_prev, dtype=float)
    return out


def control_law_detailed(
    eta: ArrayLike, nu: ArrayLike, eta_ref: ArrayLike, gains: ControllerGains
) -> ControllerOutput:
    """The control law with its intermediate signals.

    Parameters
    ----------
    eta : (6,) array_like
        Pose ``[x, y, z, phi, theta, psi]`` in NED [m, rad].
    nu : (6,) array_like
        Body velocity ``[u, v, w, p, q, r]`` [m/s, rad/s].
    eta_ref : (6,) array_like
        Pose reference; its roll entry is ignored [m, rad].
    gains : ControllerGains
        Gains and limits.

    Returns
    -------
    ControllerOutput
        ``tau`` (as :func:`control_law` returns it) and the saturated desired velocity and
        rates.
    """
    x = np.empty(12)
    x[:6] = eta
    x[6:] = nu
    out = np.empty(LAW_OUTPUTS)
    paper_law(x, np.ascontiguousarray(eta_ref, dtype=float).reshape(6), gains.vector(), out)
    return ControllerOutput(tau=out[:6], v_r=out[6:9], w_r=out[9:11], F_ned=out[11:14],
                            velocity_limited=bool(out[14]), rate_limited=out[15:17] != 0.0)


def control_law(
    eta: ArrayLike, nu: ArrayLike, eta_ref: ArrayLike, gains: ControllerGains
) -> NDArray[np.float64]:
    """Generalised force demand of the paper's controller (Eqs. 19-20).

    Parameters
    ----------
    eta : (6,) array_like
        Pose ``[x, y, z, phi, theta, psi]`` in NED [m, rad].
    nu : (6,) array_like
        Body velocity ``[u, v, w, p, q, r]`` [m/s, rad/s].
    eta_ref : (6,) array_like
        Pose reference; its roll entry is ignored [m, rad].
    gains : ControllerGains
        Gains and limits.

    Returns
    -------
    (6,) ndarray
        ``tau = [X, Y, Z, K, M, N]`` in the body frame [N, N m], with ``K = 0``.

    Examples
    --------
    >>> import numpy as np
    >>> from auvctl.controller import ControllerGains, control_law
    >>> tau = control_law(np.zeros(6), np.zeros(6), [0.1, 0, 0, 0, 0, 0], ControllerGains())
    >>> tau.round(6).tolist()   # k_v k_rho 0.1 m = 50 N of surge
    [50.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    return control_law_detailed(eta, nu, eta_ref, gains).tau


def linear_gains(
    gains: ControllerGains, eta0: ArrayLike | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Jacobians of the unsaturated control law, ``tau ~ K_eta (eta_ref - eta) - K_nu nu``.

    Valid where no limit is active (``|v_r| < v_max``, ``|w_r| < w_max``) and about a pose
    ``eta0`` at rest with the position error zero (then the derivative of ``J1^T`` with
    respect to the angles multiplies a zero force and drops out).

    Parameters
    ----------
    gains : ControllerGains
    eta0 : (6,) array_like, optional
        Operating pose [m, rad]; only its angles matter. Default zero.

    Returns
    -------
    K_eta : (6, 6) ndarray
        Gain on the pose error: ``k_v k_rho J1^T`` on position, ``k_w k_theta`` on pitch and
        yaw, zero on roll [N/m, N m/rad].
    K_nu : (6, 6) ndarray
        Gain on the body velocity: ``k_v J1^T J1 = k_v I`` on ``u, v, w``, ``k_w`` on
        ``q, r``, zero on ``p`` [N s/m, N m s/rad].
    """
    eta0 = np.zeros(6) if eta0 is None else np.asarray(eta0, dtype=float)
    R = rotation_matrix(eta0[3], eta0[4], eta0[5])
    K_eta = np.zeros((6, 6))
    K_eta[:3, :3] = gains.k_v * gains.k_rho * R.T
    K_eta[4, 4] = K_eta[5, 5] = gains.k_w * gains.k_theta
    K_nu = np.zeros((6, 6))
    K_nu[:3, :3] = gains.k_v * np.eye(3)
    K_nu[4, 4] = K_nu[5, 5] = gains.k_w
    return K_eta, K_nu


@runtime_checkable
class Controller(Protocol):
    """What the closed loop asks of a controller.

    :func:`auvctl.simulation.simulate` calls :meth:`reset` once before a run and
    :meth:`force` once per control instant; the demand is held (zero-order hold) until the
    next instant, through the allocator and the thrusters.

    Notes
    -----
    A controller that reconfigures with the thrusters' health also has a method
    ``reconfigure(t, health)`` (``t`` [s], ``health`` a
    :class:`~auvctl.health.ThrusterHealth`): the loop calls it at the first control instant
    and at each instant where the declared health (the allocator's belief) differs from the
    last one it was given, before :meth:`force`
    (:class:`auvctl.reconfigurable_lqr.ReconfigurableLQR` is one).
    """

    def reset(self, vehicle: Vehicle, t0: float) -> None:
        """Prepare for a run of ``vehicle`` starting at ``t0`` [s] (clear integrators etc.)."""

    def force(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
              eta_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """Force demand at control instant ``t`` [s].

        Parameters
        ----------
        t : float
            Control instant [s].
        eta : (6,) ndarray
            Measured pose ``[x, y, z, phi, theta, psi]`` in NED [m, rad].
        nu : (6,) ndarray
            Measured body velocity ``[u, v, w, p, q, r]`` [m/s, rad/s].
        eta_ref : (6,) ndarray
            Pose reference from guidance, NED [m, rad].

        Returns
        -------
        (6,) ndarray
            ``tau_d = [X, Y, Z, K, M, N]`` in the body frame [N, N m].
        """


@dataclass(frozen=True)
class PaperController:
    """The paper's law (Eqs. 19-20, :func:`control_law`) as a :class:`Controller`.

    Parameters
    ----------
    gains : ControllerGains, optional
        Gains and limits; the paper's by default.

    Examples
    --------
    >>> import numpy as np
    >>> from auvctl.controller import PaperController
    >>> PaperController().force(0.0, np.zeros(6), np.zeros(6), [0.1, 0, 0, 0, 0, 0])[0]
    50.0
    """

    gains: ControllerGains = field(default_factory=ControllerGains)

    def reset(self, vehicle: Vehicle, t0: float) -> None:
        """Nothing to reset: the law is static (no integrator, no memory)."""

    def force(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
              eta_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """:func:`control_law` with :attr:`gains`."""
        return control_law(eta, nu, eta_ref, self.gains)
