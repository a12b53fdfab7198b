"""Linearised vehicle: the 12-state Fossen model about hover or a cruise velocity.

The state is ``x = [eta, nu]`` (NED pose [m, rad], body velocity [m/s, rad/s]) and the input
the generalised force ``tau`` [N, N m] in the body frame, exactly as in
:meth:`auvctl.vehicle.VehicleModel.rhs`, the right-hand side the simulator integrates. Two
linearisations are built and checked against each other:

- numerical: :func:`control.nlsys` wrapping ``VehicleModel.rhs``, the operating force found by
  :func:`control.find_operating_point`, then :func:`control.linearize`;
- analytic: :func:`analytic_jacobian`, from

  .. math::

     \\dot\\eta = J(\\eta)\\nu, \\qquad
     \\dot\\nu = M^{-1}\\bigl(\\tau - C(\\nu)\\nu - D(\\nu)\\nu - g(\\eta)\\bigr),

  with ``d(C(nu) nu)/dnu = C(nu0) + [C(e_j) nu0]_j`` (C is linear in nu),
  ``d(D(nu) nu)/dnu = -diag(Xu..Nr) - 2 diag(Xuu|u0| .. Nrr|r0|)`` and the derivatives of the
  rotation matrices ``dRx/dphi = Rx S(e1)`` and so on.

The quadratic damping ``Xuu |u| u`` has derivative ``2 Xuu |u0|``, zero at hover: about rest
only the linear damping acts, and it grows with the cruise speed. Ocean current is not part
of the operating point (velocities are relative to still water).

References
----------
Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2021: section 7.5
(linearised equations of motion), Eq. 4.6 (restoring forces), section 2.2 (kinematics).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._validate import as_vector
from ..exceptions import InputError, SimulationError, SingularityError
from ..kinematics import (
    DOF_LABELS,
    ETA_NAMES,
    ETA_UNITS,
    NU_NAMES,
    NU_UNITS,
    jacobian,
    rotation_matrix,
)
from ..params import Vehicle
from ..vehicle import (
    DOF_NAMES,
    VehicleModel,
    coriolis_from_mass,
    damping_matrix,
    restoring_forces,
    skew,
)
from .thruster import StepComparison

__all__ = [
    "STATE_NAMES",
    "STATE_UNITS",
    "DOF_LABELS",
    "VehicleOperatingPoint",
    "VehicleLinearization",
    "vehicle_nlsys",
    "operating_point",
    "hover_point",
    "cruise_point",
    "analytic_jacobian",
    "linearize_vehicle",
    "parse_operating_point",
    "operating_point_from_text",
    "vehicle_step_comparison",
]

#: State names of the 12-state model: pose in NED, then body velocity.
STATE_NAMES = ETA_NAMES + NU_NAMES
#: Units of the 12 states.
STATE_UNITS = ETA_UNITS + NU_UNITS
_INPUT_NAMES = tuple(DOF_NAMES)


def vehicle_nlsys(model: VehicleModel, name: str = "vehicle") -> ct.NonlinearIOSystem:
    """The vehicle as a python-control system: 12 states, inputs ``tau``, outputs the state.

    Parameters
    ----------
    model : VehicleModel
        Equations of motion; its :meth:`~auvctl.vehicle.VehicleModel.rhs` is the update
        function, unchanged.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        States and outputs ``x, y, z, phi, theta, psi, u, v, w, p, q, r``; inputs
        ``X, Y, Z, K, M, N``.
    """

    def updfcn(t, x, u, params):
        return model.rhs(t, x, u)

    return ct.nlsys(updfcn, None, states=list(STATE_NAMES), inputs=list(_INPUT_NAMES),
                    outputs=list(STATE_NAMES), name=name)


@dataclass(frozen=True)
class VehicleOperatingPoint:
    """A steady motion of the vehicle: pose, constant body velocity and the force holding it.

    Attributes
    ----------
    name : str
        ``"hover"`` or a description such as ``"cruise u=1 v=0 w=0 m/s"``.
    eta : (6,) ndarray
        Pose at the operating point, NED [m, rad]. Positions drift at ``J1 nu`` during a
        cruise; they do not enter the dynamics.
    nu : (6,) ndarray
        Body velocity [m/s, rad/s] (angular part zero).
    tau : (6,) ndarray
        Generalised force that holds it, ``C(nu) nu + D(nu) nu + g(eta)`` [N, N m].
    residual : float
        ``max |nu_dot|`` at the operating point [m/s^2, rad/s^2] (0 up to round-off).
    realisable : bool
        Whether ``tau`` lies in the range of the thruster configuration matrix ``B`` (a roll
        moment, for instance, cannot be produced by the paper's thrusters).
    thrust : (m,) ndarray
        Least-squares thrusts ``pinv(B) tau`` of the operating point [N].
    """

    name: str
    eta: NDArray[np.float64]
    nu: NDArray[np.float64]
    tau: NDArray[np.float64]
    residual: float
    realisable: bool
    thrust: NDArray[np.float64]

    @property
    def x(self) -> NDArray[np.float64]:
        """The 12-state vector ``[eta, nu]``."""
        return np.concatenate([self.eta, self.nu])


def _check_attitude(eta: NDArray[np.float64]) -> None:
    # Raises SingularityError at pitch +-90 deg with the kinematics module's message.
    jacobian(eta)


def operating_point(vehicle: Vehicle, eta: ArrayLike, nu: ArrayLike, name: str | None = None,
                    model: VehicleModel | None = None) -> VehicleOperatingPoint:
    """The steady motion with pose ``eta`` and constant body velocity ``nu``, and the force
    that holds it, found by :func:`control.find_operating_point`.

    Parameters
    ----------
    vehicle : Vehicle
    eta : (6,) array_like
        Pose [m, rad].
    nu : (6,) array_like
        Body velocity [m/s, rad/s]; its angular part must be zero.
    name : str, optional
        Label; default ``"hover"`` or ``"cruise u=.. v=.. w=.. m/s"``.
    model : VehicleModel, optional

    Returns
    -------
    VehicleOperatingPoint

    Raises
    ------
    InputError
        For a wrong shape, non-finite values or a non-zero angular velocity.
    SingularityError
        At pitch +-90 degrees.
    """
    model = model or VehicleModel(vehicle)
    eta = as_vector(eta, 6, "operating point eta [m, rad]")
    nu = as_vector(nu, 6, "operating point nu [m/s, rad/s]")
    if np.any(nu[3:] != 0):
        raise InputError(
            "operating point: expected zero angular velocity (p, q, r) for a steady motion, "
            f"got {nu[3:].tolist()} rad/s"
        )
    _check_attitude(eta)
    if name is None:
        u, v, w = nu[:3]
        name = "hover" if not np.any(nu) else f"cruise u={u:.3g} v={v:.3g} w={w:.3g} m/s"
    x0 = np.concatenate([eta, nu])
    with np.errstate(over="ignore", invalid="ignore"):
        tau_guess = (coriolis_from_mass(model.M, nu) @ nu
                     + damping_matrix(vehicle, nu) @ nu
                     + restoring_forces(vehicle, eta))
    if not np.all(np.isfinite(tau_guess)):
        raise InputError(
            f"operating point nu = {nu[:3].tolist()} m/s: the force that holds this motion "
            "overflows the float range (drag grows with the square of the speed); expected "
            "a speed the vehicle model can represent")
    # Analytic guess (above), then python-control's root finder: the states are fixed except the
    # velocities, which are fixed through the outputs, and the six inputs are free; the
    # constraints are nu_dot = 0 (six) and y_nu = nu (six).
    sys = vehicle_nlsys(model)
    op = ct.find_operating_point(
        sys, x0, tau_guess, outputs=x0, state_indices=list(range(6)),
        output_indices=list(range(6, 12)), deriv_indices=list(range(6, 12)),
        return_result=True,
    )
    tau = np.asarray(op.inputs, dtype=float)
    residual = float(np.max(np.abs(model.rhs(0.0, x0, tau)[6:])))
    B = model.B
    T = np.linalg.pinv(B) @ tau
    realisable = bool(np.allclose(B @ T, tau, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(tau).max())))
    return VehicleOperatingPoint(name=name, eta=eta, nu=nu, tau=tau, residual=residual,
                                 realisable=realisable, thrust=T)


def hover_point(vehicle: Vehicle, eta: ArrayLike | None = None) -> VehicleOperatingPoint:
    """Hover (zero velocity) at pose ``eta``.

    Parameters
    ----------
    vehicle : Vehicle
    eta : (6,) array_like, optional
        Pose [m, rad]; default the origin, level. A non-level attitude needs a restoring
        moment, which :attr:`VehicleOperatingPoint.realisable` reports on.

    Returns
    -------
    VehicleOperatingPoint

    Raises
    ------
    SingularityError
        At pitch +-90 degrees.
    """
    return operating_point(vehicle, np.zeros(6) if eta is None else eta, np.zeros(6), "hover")


def cruise_point(
    vehicle: Vehicle, speed: float, direction: ArrayLike = (1.0, 0.0, 0.0),
    attitude: ArrayLike = (0.0, 0.0, 0.0),
) -> VehicleOperatingPoint:
    """Steady translation at ``speed`` along a body-frame ``direction``.

    Parameters
    ----------
    vehicle : Vehicle
    speed : float
        Speed through the water [m/s], >= 0.
    direction : (3,) array_like, default (1, 0, 0)
        Direction of the velocity in the body frame (normalised); ``(1, 0, 0)`` is surge,
        ``(0, 1, 0)`` sway, ``(0, 0, 1)`` heave (down), any other vector a combination.
    attitude : (3,) array_like, default level, heading north
        ``phi, theta, psi`` [rad].

    Returns
    -------
    VehicleOperatingPoint

    Raises
    ------
    InputError
        For a negative speed or a zero direction.
    SingularityError
        At pitch +-90 degrees.
    """
    speed = float(speed)
    if not np.isfinite(speed) or speed < 0:
        raise InputError(f"cruise speed [m/s]: expected a non-negative number, got {speed!r}")
    d = as_vector(direction, 3, "cruise direction (body frame)")
    norm = float(np.linalg.norm(d))
    if norm < 1e-12:
        raise InputError(f"cruise direction: expected a non-zero vector, got {d.tolist()}")
    att = as_vector(attitude, 3, "attitude [phi, theta, psi] [rad]")
    nu = np.concatenate([speed * d / norm, np.zeros(3)])
    return operating_point(vehicle, np.concatenate([np.zeros(3), att]), nu)


def _dJ_deta(eta: NDArray[np.float64], nu: NDArray[np.float64]) -> NDArray[np.float64]:
    """``d(J(eta) nu)/d eta`` (6, 6): only the Euler angles enter."""
    phi, theta, psi = eta[3:]
    Rx, Ry, Rz = (rotation_matrix(phi, 0, 0), rotation_matrix(0, theta, 0),
                  rotation_matrix(0, 0, psi))
    e1, e2, e3 = np.eye(3)
    v1, w = nu[:3], nu[3:]
    out = np.zeros((6, 6))
    # J1 = Rz Ry Rx; dRx/dphi = Rx S(e1), dRy/dtheta = Ry S(e2), dRz/dpsi = S(e3) Rz.
    out[:3, 3] = Rz @ Ry @ Rx @ skew(e1) @ v1
    out[:3, 4] = Rz @ Ry @ skew(e2) @ Rx @ v1
    out[:3, 5] = skew(e3) @ Rz @ Ry @ Rx @ v1
    sp, cp, tt, ct_ = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    st = np.sin(theta)
    dJ2_dphi = np.array([[0, cp * tt, -sp * tt], [0, -sp, -cp], [0, cp / ct_, -sp / ct_]])
    dJ2_dtheta = np.array([[0, sp / ct_**2, cp / ct_**2], [0, 0, 0],
                           [0, sp * st / ct_**2, cp * st / ct_**2]])
    out[3:, 3] = dJ2_dphi @ w
    out[3:, 4] = dJ2_dtheta @ w
    return out


def _dg_deta(vehicle: Vehicle, eta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``d g(eta)/d eta`` (6, 6) of :func:`auvctl.vehicle.restoring_forces`."""
    W, Bf = vehicle.weight, vehicle.buoyancy
    Kx, Ky, Kz = (np.asarray(vehicle.r_G) * W - np.asarray(vehicle.r_B) * Bf)
    Wd = W - Bf
    sp, cp = np.sin(eta[3]), np.cos(eta[3])
    st, ct_ = np.sin(eta[4]), np.cos(eta[4])
    out = np.zeros((6, 6))
    out[:, 3] = [0.0, -Wd * ct_ * cp, Wd * ct_ * sp, Ky * ct_ * sp + Kz * ct_ * cp,
                 -Kx * ct_ * sp, -Kx * ct_ * cp]
    out[:, 4] = [Wd * ct_, Wd * st * sp, Wd * st * cp, Ky * st * cp - Kz * st * sp,
                 Kz * ct_ - Kx * st * cp, Kx * st * sp - Ky * ct_]
    return out


def analytic_jacobian(
    model: VehicleModel, x0: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact Jacobians ``A = df/dx`` (12, 12) and ``B = df/dtau`` (12, 6) of
    :meth:`~auvctl.vehicle.VehicleModel.rhs` at state ``x0`` (no current).

    The input does not enter ``A``: the model is affine in ``tau``.

    Parameters
    ----------
    model : VehicleModel
    x0 : (12,) array_like
        ``[eta, nu]`` [m, rad, m/s, rad/s].

    Returns
    -------
    A : (12, 12) ndarray
        [1/s and mixed units].
    B : (12, 6) ndarray
        ``[0; M^-1]``.
    """
    x0 = as_vector(x0, 12, "x0 [eta, nu]")
    eta, nu = x0[:6], x0[6:]
    M = model.M
    # d(C(nu) nu)/d nu_j = C(e_j) nu0 + C(nu0) e_j (Fossen 2021, section 7.5).
    dC = coriolis_from_mass(M, nu) + np.column_stack(
        [coriolis_from_mass(M, e) @ nu for e in np.eye(6)])
    dD = np.diag(model._lin + 2.0 * model._quad * np.abs(nu))
    A = np.zeros((12, 12))
    A[:6, :6] = _dJ_deta(eta, nu)
    A[:6, 6:] = jacobian(eta)
    A[6:, :6] = -model.M_inv @ _dg_deta(model.vehicle, eta)
    A[6:, 6:] = -model.M_inv @ (dC + dD)
    B = np.zeros((12, 6))
    B[6:, :] = model.M_inv
    return A, B


@dataclass(frozen=True)
class VehicleLinearization:
    """The vehicle linearised about an operating point.

    Attributes
    ----------
    op : VehicleOperatingPoint
    sys : control.StateSpace
        ``d tau -> d x`` (12 states = 12 outputs, 6 inputs), from :func:`control.linearize`.
    A_analytic, B_analytic : ndarray
        The same matrices from :func:`analytic_jacobian`.
    mass : (6, 6) ndarray
        ``M`` [kg, kg m, kg m^2].
    damping : (6, 6) ndarray
        ``d(C(nu) nu + D(nu) nu)/d nu`` at the operating point.
    stiffness : (6, 6) ndarray
        ``d g/d eta`` at the operating point.
    """

    op: VehicleOperatingPoint
    sys: ct.StateSpace
    A_analytic: NDArray[np.float64]
    B_analytic: NDArray[np.float64]
    mass: NDArray[np.float64]
    damping: NDArray[np.float64]
    stiffness: NDArray[np.float64]

    @property
    def A(self) -> NDArray[np.float64]:
        """State matrix of :attr:`sys`."""
        return np.asarray(self.sys.A)

    @property
    def B(self) -> NDArray[np.float64]:
        """Input matrix of :attr:`sys`."""
        return np.asarray(self.sys.B)

    def jacobian_mismatch(self) -> float:
        """``max |A_linearize - A_analytic| / max(1, |A_analytic|)`` (forward-difference
        error of :func:`control.linearize`, about 1e-6)."""
        scale = max(1.0, float(np.abs(self.A_analytic).max()))
        return float(max(np.abs(self.A - self.A_analytic).max(),
                         np.abs(self.B - self.B_analytic).max()) / scale)

    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``A`` [1/s], sorted by real part then imaginary part."""
        return np.sort_complex(np.linalg.eigvals(self.A_analytic))


#: Keys of an operating point written as text, and the state each sets (12-state order).
_OP_KEYS = {"u": 6, "v": 7, "w": 8, "phi": 3, "theta": 4, "psi": 5,
            "phi_deg": 3, "theta_deg": 4, "psi_deg": 5}


def parse_operating_point(spec: str | None) -> dict[str, float]:
    """Parse ``"hover"`` or ``"u=0.2,psi_deg=30"`` into velocities [m/s] and angles [rad].

    The text ``auvctl linearize --operating-point`` takes, and
    :func:`linearize_vehicle` and :func:`~auvctl.linear.loop.linearize_loop` too.

    Parameters
    ----------
    spec : str or None
        ``None`` or ``"hover"`` is hover; else comma-separated ``key=value`` pairs with
        keys ``u, v, w`` [m/s], ``phi, theta, psi`` [rad], ``phi_deg, theta_deg,
        psi_deg`` [deg].

    Returns
    -------
    dict
        Keys ``u, v, w`` [m/s] and ``phi, theta, psi`` [rad], only those given.

    Raises
    ------
    InputError
        For an unknown key, a missing ``=`` or a value that is not a number.
    """
    if spec is None or spec.strip().lower() == "hover":
        return {}
    out: dict[str, float] = {}
    for item in spec.split(","):
        if not item.strip():
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in _OP_KEYS:
            from ..config import closest_names

            raise InputError(
                f"operating point: expected 'hover' or key=value pairs with keys "
                f"{', '.join(_OP_KEYS)}; got {item.strip()!r}"
                + (closest_names(key, list(_OP_KEYS)) if sep else ""))
        try:
            x = float(value)
        except ValueError as exc:
            raise InputError(f"operating point: {key}: expected a number, got "
                             f"{value.strip()!r}") from exc
        if not math.isfinite(x):
            raise InputError(f"operating point: {key}: expected a finite number, got {x}")
        if key.endswith("_deg"):
            key, x = key[:-4], math.radians(x)
        out[key] = x
    return out


def operating_point_from_text(vehicle: Vehicle, spec: str | None,
                              model: VehicleModel | None = None) -> VehicleOperatingPoint:
    """The operating point a text names: ``"hover"`` or ``"u=0.25,psi_deg=30"``.

    Parameters
    ----------
    vehicle : Vehicle
    spec : str or None
        See :func:`parse_operating_point`.
    model : VehicleModel, optional

    Returns
    -------
    VehicleOperatingPoint
        :func:`hover_point` for hover, else :func:`operating_point` at the pose and body
        velocity given (the rest zero).

    Raises
    ------
    InputError
        For text that is not an operating point (the message says what is accepted).
    """
    values = parse_operating_point(spec)
    if not values:
        return hover_point(vehicle)
    x = np.zeros(12)
    for key, value in values.items():
        x[_OP_KEYS[key]] = value
    return operating_point(vehicle, x[:6], x[6:], model=model)


def linearize_vehicle(vehicle: Vehicle, op: VehicleOperatingPoint | str = "hover",
                      model: VehicleModel | None = None) -> VehicleLinearization:
    """Linearise the 12-state vehicle about an operating point.

    Parameters
    ----------
    vehicle : Vehicle
    op : VehicleOperatingPoint or str
        From :func:`hover_point`, :func:`cruise_point` or :func:`operating_point`, or as
        text: ``"hover"`` or ``"u=0.25,psi_deg=30"`` (:func:`parse_operating_point`, as
        ``auvctl linearize --operating-point``).
    model : VehicleModel, optional
        Reused if given.

    Returns
    -------
    VehicleLinearization
    """
    model = model or VehicleModel(vehicle)
    if isinstance(op, str):
        op = operating_point_from_text(vehicle, op, model)
    sys = ct.linearize(vehicle_nlsys(model), op.x, op.tau,
                       name="vehicle_" + op.name.replace(".", "p").replace(" ", "_"),
                       states=list(STATE_NAMES), inputs=list(_INPUT_NAMES),
                       outputs=list(STATE_NAMES))
    A, B = analytic_jacobian(model, op.x)
    nu = op.nu
    dC = coriolis_from_mass(model.M, nu) + np.column_stack(
        [coriolis_from_mass(model.M, e) @ nu for e in np.eye(6)])
    return VehicleLinearization(
        op=op, sys=sys, A_analytic=A, B_analytic=B, mass=model.M.copy(),
        damping=dC + np.diag(model._lin + 2.0 * model._quad * np.abs(nu)),
        stiffness=_dg_deta(vehicle, op.eta),
    )


def vehicle_step_comparison(
    vehicle: Vehicle, op: VehicleOperatingPoint, dof: int, step: float, duration: float,
    n_points: int = 601, model: VehicleModel | None = None,
) -> StepComparison:
    """Step one generalised force about an operating point: nonlinear vs linear.

    The nonlinear model is integrated with :func:`scipy.integrate.solve_ivp` (DOP853,
    rtol 1e-10) from ``op.x`` under ``op.tau + step e_dof``; the linear model is the
    :func:`control.linearize` model driven by the same step. Compared are the deviations of
    the body velocities and of roll and pitch (the bounded outputs; positions and heading
    integrate, and during a cruise they drift along the operating trajectory).

    Parameters
    ----------
    vehicle : Vehicle
    op : VehicleOperatingPoint
    dof : int
        Index 0..5 of the force component stepped (X, Y, Z, K, M, N).
    step : float
        Step size [N or N m].
    duration : float
        Window [s].
    n_points : int
        Samples.
    model : VehicleModel, optional

    Returns
    -------
    StepComparison
        Outputs ``u, v, w, p, q, r, phi, theta`` (deviations).

    Raises
    ------
    SingularityError
        If the nonlinear vehicle pitches through +-90 deg within ``duration`` (where the
        Euler-angle model has no solution, and the motion is far from a step response).
    """
    if not 0 <= int(dof) < 6:
        raise InputError(f"dof: expected an index 0..5 (X, Y, Z, K, M, N), got {dof!r}")
    model = model or VehicleModel(vehicle)
    lin = linearize_vehicle(vehicle, op, model)
    t = np.linspace(0.0, float(duration), n_points)
    tau1 = op.tau.copy()
    tau1[dof] += step
    what = (f"{op.name}: the nonlinear vehicle under a {step:g} {'N' if dof < 3 else 'N m'} "
            f"{'XYZKMN'[dof]} step")
    flipped = (f"{what} pitched to +-90 deg within {float(duration):g} s: the motion is far "
               "from a stable one here, so there is no step response to compare with the "
               "linear model's")

    # Pitch through +-90 deg, where the Euler-angle model is singular, stops the integration
    # (a terminal event on cos(theta) = 0): the right-hand side raises only when a step
    # lands within PITCH_SINGULARITY_TOL of it, and a tumbling vehicle can step over it.
    def pitch_at_90(_t, x):
        return math.cos(x[4])

    pitch_at_90.terminal = True
    try:
        sol = solve_ivp(lambda _t, x: model.rhs(_t, x, tau1), (0.0, t[-1]), op.x, t_eval=t,
                        rtol=1e-10, atol=1e-13, method="DOP853", events=pitch_at_90)
    except SingularityError as exc:
        raise SingularityError(f"{flipped} ({exc})") from exc
    if sol.status == 1:
        raise SingularityError(f"{flipped} (theta crossed +-90 deg at t = "
                               f"{sol.t_events[0][0]:.6g} s)")
    if not sol.success:
        raise SimulationError(f"{what}: the integration failed ({sol.message})")
    x_op = op.x[None, :] + np.outer(t, model.rhs(0.0, op.x, op.tau))  # operating trajectory
    dx_nl = sol.y.T - x_op
    U = np.zeros((6, t.size))
    U[dof] = step
    dx_lin = np.asarray(ct.forced_response(lin.sys, timepts=t, inputs=U).outputs).T
    keep = [6, 7, 8, 9, 10, 11, 3, 4]
    names = tuple(f"{STATE_NAMES[k]} [{STATE_UNITS[k]}]" for k in keep)
    return StepComparison(
        label=f"{op.name}: step {DOF_NAMES[dof]} {step:+g}",
        t=t, step=float(step), outputs=names, nonlinear=dx_nl[:, keep].T,
        linear=dx_lin[:, keep].T,
    )
