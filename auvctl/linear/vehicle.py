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
from ..tables import Table
from ..vehicle import (
    DOF_NAMES,
    VehicleModel,
    coriolis_from_mass,
    mass_matrix,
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
    "modes_table",
    "per_dof_table",
    "restoring_modes_table",
    "vehicle_step_comparison",
    "dominant_dofs",
    "modes",
    "match_poles",
    "INTEGRATOR_TOL",
    "munk_critical_speed",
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
                     + (model._lin + model._quad * np.abs(nu)) * nu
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


def linearize_vehicle(vehicle: Vehicle, op: VehicleOperatingPoint | str = "hover",
                      model: VehicleModel | None = None) -> VehicleLinearization:
    """Linearise the 12-state vehicle about an operating point.

    Parameters
    ----------
    vehicle : Vehicle
    op : VehicleOperatingPoint or "hover"
        From :func:`hover_point` or :func:`cruise_point`.
    model : VehicleModel, optional
        Reused if given.

    Returns
    -------
    VehicleLinearization
    """
    model = model or VehicleModel(vehicle)
    if isinstance(op, str):
        if op != "hover":
            raise InputError(f"operating point: expected 'hover' or a VehicleOperatingPoint, "
                             f"got {op!r}")
        op = hover_point(vehicle)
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


#: A pole closer than this to the origin [1/s] is an integrator (position and heading at
#: hover: round-off moves those exact zeros by about 1e-14 1/s, the slowest physical pole of
#: the paper's AUV is near 0.1 1/s).
INTEGRATOR_TOL = 1e-9


def modes(sys: ct.LTI) -> tuple[NDArray[np.complex128], NDArray[np.float64],
                                NDArray[np.float64], NDArray[np.float64]]:
    """Poles with natural frequency, damping ratio and time constant.

    Natural frequency and damping are python-control's :meth:`control.LTI.damp` (a sampled
    system's poles mapped to ``s = ln(z) / dt``); added here are the time constant
    ``-1/Re(s)`` and the reading of a pole within :data:`INTEGRATOR_TOL` of the origin as an
    integrator: frequency 0, damping undefined (``nan``), time constant infinite.

    Parameters
    ----------
    sys : control.LTI
        Continuous or sampled system (state space or transfer function).

    Returns
    -------
    s : (n,) ndarray
        Poles in the s-plane [1/s] (a sampled system's mapped by ``ln(z)/dt``), in the
        order of ``sys.poles()``.
    omega_n : (n,) ndarray
        Natural frequency ``|s|`` [rad/s].
    zeta : (n,) ndarray
        Damping ratio ``-Re(s)/|s|`` [-].
    tau : (n,) ndarray
        Time constant ``-1/Re(s)`` [s].
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        wn, zeta, poles = sys.damp()
        s = (np.log(poles.astype(complex)) / sys.dt if sys.isdtime(strict=True)
             else poles.astype(complex))
        tau = np.where(s.real != 0, -1.0 / s.real, np.inf)
    integrator = np.abs(s) < INTEGRATOR_TOL
    wn = np.where(integrator, 0.0, wn)
    zeta = np.where(integrator, np.nan, zeta)
    tau = np.where(integrator, np.inf, tau)
    return s, wn, zeta, tau


def match_poles(ref: NDArray[np.complex128], poles: NDArray[np.complex128]) -> NDArray[np.intp]:
    """For each of ``poles``, the index of the same eigenvalue in ``ref``, one-to-one.

    :func:`numpy.linalg.eig` and ``sys.poles()`` agree to round-off but not in order; the
    least-total-distance assignment (:func:`scipy.optimize.linear_sum_assignment`) pairs
    them, also within a repeated eigenvalue (nearest neighbour would pick one twice).
    """
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(np.abs(poles[:, None] - ref[None, :]))
    out = np.empty(len(poles), dtype=np.intp)
    out[rows] = cols
    return out


def dominant_dofs(A: NDArray[np.float64], n_dof: int = 6,
                  ) -> tuple[NDArray[np.complex128], list[str]]:
    """Eigenvalues of a state matrix whose states are ``[eta, nu, ...]`` and, for each, the
    degree of freedom with the largest participation factor (Pérez-Arriaga et al. 1982).

    Participation factors ``|v_i w_i|`` (right and left eigenvector entries) are scale-free,
    so metres and radians can be compared. States beyond ``2 n_dof`` (thruster lags) count
    as ``"thrusters"``.

    Parameters
    ----------
    A : (n, n) ndarray
        State matrix, states ordered ``[eta (n_dof), nu (n_dof), extra...]``.
    n_dof : int
        Number of degrees of freedom.

    Returns
    -------
    poles : (n,) ndarray
        Eigenvalues [1/s], in the order of :func:`numpy.linalg.eig`.
    labels : list of str
        Dominant DOF per eigenvalue.
    """
    lam, V = np.linalg.eig(A)
    W = np.linalg.pinv(V)
    part = np.abs(V * W.T)
    labels = []
    for k in range(len(lam)):
        per = [part[j, k] + part[j + n_dof, k] for j in range(n_dof)]
        extra = part[2 * n_dof:, k].sum() if A.shape[0] > 2 * n_dof else 0.0
        if extra > max(per):
            labels.append("thrusters")
            continue
        first, second = np.argsort(per)[::-1][:2]
        # Two DOFs sharing a mode (sway and yaw in a cruise, through the Munk moment) are
        # both named when the second participates at least half as much as the first.
        labels.append(DOF_LABELS[first] if per[second] < 0.5 * per[first]
                      else f"{DOF_LABELS[min(first, second)]}+{DOF_LABELS[max(first, second)]}")
    return lam, labels


def clean_pole(lam: complex, tol: float = 1e-9) -> complex:
    """A pole with round-off below ``tol`` set to zero in its real and imaginary parts."""
    lam = complex(lam)
    return complex(0.0 if abs(lam.real) < tol else lam.real,
                   0.0 if abs(lam.imag) < tol else lam.imag)


def modes_table(lin: VehicleLinearization, name: str = "vehicle_modes") -> Table:
    """Eigenvalues of the linearised vehicle with frequency, damping, time constant and the
    dominant DOF.

    Parameters
    ----------
    lin : VehicleLinearization
    name : str
        Table name (file stem).

    Returns
    -------
    Table
        Columns ``pole_1_s`` (complex [1/s]), ``omega_n_rad_s``, ``zeta``, ``tau_s``
        (``-1/Re``; ``inf`` for the position and heading integrators), ``dof``.
    """
    lam_eig, labels_eig = dominant_dofs(lin.A_analytic)
    lam, wn, zeta, tau = modes(ct.ss(lin.A_analytic, lin.B_analytic, np.eye(12), 0))
    labels = [labels_eig[i] for i in match_poles(lam_eig, lam)]
    order = np.lexsort((lam.imag, -lam.real))
    rows = []
    for k in order:
        if lam[k].imag < -1e-12:
            continue  # one row per complex pair
        rows.append((clean_pole(lam[k]), wn[k], zeta[k], tau[k], labels[k]))
    return Table(
        name=name, columns=("pole_1_s", "omega_n_rad_s", "zeta", "tau_s", "dof"), rows=rows,
        caption=f"Open-loop vehicle modes about {lin.op.name}",
        notes=("tau = -1/Re(pole); inf marks the integrators of position and heading.",
               "dof: largest participation factor; one row per complex pair."),
    )


def per_dof_table(lin: VehicleLinearization, name: str = "vehicle_per_dof") -> Table:
    """Per-DOF decoupled models ``M_ii s dnu + N_ii dnu + G_ii deta = dtau`` and their time
    constants, next to the coupled eigenvalues they approximate.

    ``M_ii`` is the diagonal of the mass matrix including added mass (and ``m z_G^2`` in roll
    and pitch), ``N_ii`` the linearised damping (``-Xu - 2 Xuu |u0|`` ...), ``G_ii`` the
    restoring stiffness (roll, pitch: ``z_G W - z_B B``). The decoupled time constant is
    ``M_ii / N_ii``; in roll and pitch the decoupled mode has ``omega_n = sqrt(G/M)`` and
    ``zeta = N / (2 sqrt(G M))``.

    Parameters
    ----------
    lin : VehicleLinearization
    name : str
        Table name (file stem).

    Returns
    -------
    Table
    """
    lam, labels = dominant_dofs(lin.A_analytic)
    s, _, _, tau = modes(ct.ss(lin.A_analytic, lin.B_analytic, np.eye(12), 0))
    tau_all = np.empty_like(tau)
    tau_all[match_poles(lam, s)] = tau  # time constants in the order of lam
    rows = []
    for i, dof in enumerate(DOF_LABELS):
        M, N, G = lin.mass[i, i], lin.damping[i, i], lin.stiffness[i, i]
        if G > 0:
            wn, zeta = np.sqrt(G / M), N / (2 * np.sqrt(G * M))
            tau_dec = 1.0 / (zeta * wn) if zeta > 0 else np.inf
            tf = ct.tf([1.0], [M, N, G])
        else:
            wn, zeta, tau_dec = np.nan, np.nan, (M / N if N > 0 else np.inf)
            tf = ct.tf([1.0], [M, N])
        mine = [k for k in range(len(lam))
                if dof in labels[k].split("+") and abs(lam[k]) > INTEGRATOR_TOL
                and lam[k].imag >= 0]
        slowest = max(mine, key=lambda k: lam[k].real) if mine else None
        coupled = complex(lam[slowest]) if mine else complex(np.nan)
        tau_c = tau_all[slowest] if mine else np.nan
        rows.append((dof, M, N, G, tau_dec, wn, zeta, coupled, tau_c,
                     _tf_text(tf)))
    return Table(
        name=name,
        columns=("dof", "M_ii", "N_ii", "G_ii", "tau_decoupled_s", "omega_n_decoupled_rad_s",
                 "zeta_decoupled", "pole_coupled_1_s", "tau_coupled_s", "model"),
        rows=rows,
        caption=f"Per-DOF linear models about {lin.op.name}",
        notes=(
            "M_ii [kg or kg m^2] includes added mass; N_ii [N s/m or N m s/rad] is the "
            "linearised damping; G_ii [N m/rad] the restoring stiffness.",
            "model: dtau_i -> dnu_i (surge, sway, heave, yaw) or dtau_i -> deta_i (roll, pitch).",
            "pole_coupled: eigenvalue of the full 12-state model that this DOF dominates; "
            "the surge-pitch and sway-roll mass coupling m z_G moves the roll and pitch "
            "frequencies away from the decoupled values.",
        ),
    )


def _tf_text(tf: ct.TransferFunction) -> str:
    num = tf.num[0][0]
    den = tf.den[0][0]
    terms = []
    deg = len(den) - 1
    for k, c in enumerate(den):
        power = deg - k
        if c == 0:
            continue
        s = {0: "", 1: " s"}.get(power, f" s^{power}")
        terms.append(f"{c:.4g}{s}")
    return f"{num[0]:.4g} / ({' + '.join(terms)})"


def restoring_modes_table(vehicle: Vehicle, lin: VehicleLinearization | None = None) -> Table:
    """Roll and pitch restoring modes at hover: hand derivation against the eigenvalues.

    Decoupled: ``I s^2 + d s + k`` with ``k = z_G W - z_B B`` (0.30 W for the paper's AUV),
    ``I`` the diagonal mass-matrix entry (``Ix + m z_G^2 - K_pdot`` in roll). Coupled: roll
    and sway share the off-diagonal mass ``M_vp = -m z_G`` (pitch and surge ``M_uq = m z_G``),
    so the characteristic polynomial of the pair is the cubic
    ``(M_vv s + d_v)(I s^2 + d s + k) - M_vp^2 s^3``; its complex roots are the roll (pitch)
    mode. They match the eigenvalues of the 12-state linearisation to round-off.

    Parameters
    ----------
    vehicle : Vehicle
    lin : VehicleLinearization, optional
        A hover linearisation to compare with; computed if omitted.

    Returns
    -------
    Table
        ``restoring_modes``.
    """
    lin = lin or linearize_vehicle(vehicle, "hover")
    if np.any(lin.op.nu != 0):
        raise InputError("restoring_modes_table needs a hover linearisation")
    M, N, G = lin.mass, lin.damping, lin.stiffness
    lam, wn_all, zeta_all, _ = modes(ct.ss(lin.A_analytic, lin.B_analytic, np.eye(12), 0))
    rows = []
    for dof, i, j in (("roll", 3, 1), ("pitch", 4, 0)):
        inertia, d, k = M[i, i], N[i, i], G[i, i]
        wn_dec = np.sqrt(k / inertia)
        zeta_dec = d / (2.0 * np.sqrt(k * inertia))
        cubic = np.polysub(np.polymul([M[j, j], N[j, j]], [inertia, d, k]),
                           [M[i, j] ** 2, 0, 0, 0])
        roots, wn_r, zeta_r, _ = modes(ct.tf([1.0], cubic))
        k_pair = int(np.argmax(np.abs(roots.imag)))
        pair = complex(roots[k_pair].real, abs(roots[k_pair].imag))
        wn_c, zeta_c = wn_r[k_pair], zeta_r[k_pair]
        k_eig = int(np.argmin(np.abs(lam - pair)))
        wn_e, zeta_e = wn_all[k_eig], zeta_all[k_eig]
        rows.append((dof, k, inertia, d, wn_dec, zeta_dec, wn_c, zeta_c, wn_e, zeta_e))
    return Table(
        name="restoring_modes",
        columns=("mode", "stiffness_N_m_per_rad", "inertia_kg_m2", "damping_N_m_s",
                 "omega_n_decoupled_rad_s", "zeta_decoupled", "omega_n_coupled_rad_s",
                 "zeta_coupled", "omega_n_eig_rad_s", "zeta_eig"),
        rows=rows,
        caption="Roll and pitch restoring modes at hover: hand derivation vs eigenvalues",
        notes=(
            "stiffness = z_G W - z_B B; inertia = diagonal of M (rigid body about CO plus "
            "added mass); damping = -Kp (roll) or -Mq (pitch).",
            "coupled: complex root of (M_vv s + d_v)(I s^2 + d s + k) - M_vp^2 s^3 (roll with "
            "sway; pitch with surge).",
            "eig: eigenvalue of the 12-state control.linearize model.",
        ),
    )


def munk_critical_speed(vehicle: Vehicle) -> float:
    """Surge speed above which the open-loop sway-yaw motion is unstable [m/s].

    About a straight surge at ``u0`` the linearised Coriolis terms couple sway and yaw:
    ``M_vv dv' + d_v dv + M_uu u0 dr = dY`` and ``M_rr dr' + d_r dr + (M_vv - M_uu) u0 dv
    = dN`` (the second coupling is the Munk moment of the added masses). The determinant
    of the static part, ``d_v d_r - M_uu (M_vv - M_uu) u0^2``, changes sign at

    ``u_c = sqrt(d_v d_r / (M_uu (M_vv - M_uu)))``,

    0.589 m/s for the paper's AUV. The sway-roll mass coupling is neglected here; the
    12-state eigenvalues confirm the value to within 1 %.

    Parameters
    ----------
    vehicle : Vehicle

    Returns
    -------
    float
        ``u_c`` [m/s]; ``inf`` if ``M_vv <= M_uu`` (no destabilising Munk moment).

    References
    ----------
    Fossen 2021, section 6.5 (Munk moment); Newman, *Marine Hydrodynamics*, 1977, 4.12.
    """
    M = mass_matrix(vehicle)
    d_v, d_r = -vehicle.linear_damping[1], -vehicle.linear_damping[5]
    diff = M[1, 1] - M[0, 0]
    if diff <= 0:
        return float("inf")
    return float(np.sqrt(d_v * d_r / (M[0, 0] * diff)))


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
    try:
        sol = solve_ivp(lambda _t, x: model.rhs(_t, x, tau1), (0.0, t[-1]), op.x, t_eval=t,
                        rtol=1e-10, atol=1e-13, method="DOP853")
    except SingularityError as exc:
        raise SingularityError(
            f"{what} pitched to +-90 deg within {float(duration):g} s: the motion is far "
            "from a stable one here, so there is no step response to compare with the "
            f"linear model's ({exc})") from exc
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
