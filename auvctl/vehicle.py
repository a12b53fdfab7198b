"""Fossen 6-DOF vehicle dynamics (paper Eq. 3; docs/model.rst, 'Vehicle dynamics').

``M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau`` with ``M = M_RB + M_A``, and the thruster
configuration matrix ``B`` with ``tau = B T`` (paper Eq. 14), built from each thruster's
position and direction. Frames: NED inertial, body ``x`` forward, ``y`` starboard, ``z`` down.
``eta = [x, y, z, phi, theta, psi]`` [m, rad]; ``nu = [u, v, w, p, q, r]`` [m/s, rad/s];
``tau = [X, Y, Z, K, M, N]`` [N, N m].

The functions take a :class:`~auvctl.params.Vehicle`; :class:`VehicleModel` precomputes the
constant matrices once so that the right-hand side :meth:`VehicleModel.rhs` is cheap enough
for a simulation loop.

References
----------
Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., Wiley, 2021:
Eq. 3.44 (M_RB), Eq. 6.43 / Thm. 3.2 (C from M), Eq. 4.6 (g), section 11.2 (B).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validate import as_vector
from .kinematics import DOF_NAMES, DOF_UNITS, jacobian, skew
from .mass import added_mass_matrix, rigid_body_mass_matrix
from .params import Thruster, Vehicle

__all__ = [
    "skew",
    "rigid_body_mass",
    "added_mass",
    "mass_matrix",
    "coriolis_from_mass",
    "damping_matrix",
    "restoring_forces",
    "configuration_matrix",
    "VehicleModel",
    "DOF_NAMES",
    "DOF_UNITS",
]



def rigid_body_mass(vehicle: Vehicle) -> NDArray[np.float64]:
    """Rigid-body mass matrix about CO, ``M_RB`` (Fossen 2021, Eq. 3.44) [kg, kg m, kg m^2].

    See :func:`auvctl.mass.rigid_body_mass_matrix`.

    Parameters
    ----------
    vehicle : Vehicle
        Parameter set.

    Returns
    -------
    (6, 6) ndarray
    """
    return rigid_body_mass_matrix(vehicle.mass, vehicle.inertia, vehicle.r_G)


def added_mass(vehicle: Vehicle) -> NDArray[np.float64]:
    """Added-mass matrix ``M_A = -diag(X_udot, ..., N_rdot)`` (see :mod:`auvctl.mass`).

    Parameters
    ----------
    vehicle : Vehicle
        Parameter set.

    Returns
    -------
    (6, 6) ndarray
    """
    return added_mass_matrix(vehicle.added_mass)


def mass_matrix(vehicle: Vehicle) -> NDArray[np.float64]:
    """Total mass matrix ``M = M_RB + M_A`` (6, 6), symmetric positive definite.

    Parameters
    ----------
    vehicle : Vehicle
        Parameter set.

    Returns
    -------
    (6, 6) ndarray
    """
    return rigid_body_mass(vehicle) + added_mass(vehicle)


def coriolis_from_mass(M: NDArray[np.float64], nu: ArrayLike) -> NDArray[np.float64]:
    """Coriolis-centripetal matrix of a mass matrix (Fossen 2021, Thm. 3.2 / Eq. 6.43).

    ``C = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]]``.
    Skew-symmetric for symmetric ``M``, so ``nu^T C(nu) nu = 0``. Linear in ``M``: applied to
    ``M_RB + M_A`` it equals ``C_RB + C_A``.

    Parameters
    ----------
    M : (6, 6) ndarray
        A symmetric mass matrix.
    nu : (6,) array_like
        Body velocity [m/s, rad/s].

    Returns
    -------
    (6, 6) ndarray
    """
    nu = np.asarray(nu, dtype=float)
    a = M[:3, :3] @ nu[:3] + M[:3, 3:] @ nu[3:]
    b = M[3:, :3] @ nu[:3] + M[3:, 3:] @ nu[3:]
    C = np.zeros((6, 6))
    Sa = skew(a)
    C[:3, 3:] = -Sa
    C[3:, :3] = -Sa
    C[3:, 3:] = -skew(b)
    return C


def damping_matrix(vehicle: Vehicle, nu: ArrayLike) -> NDArray[np.float64]:
    """Hydrodynamic damping matrix ``D(nu)`` (6, 6).

    ``D(nu) = -diag(Xu, ..., Nr) - diag(Xuu |u|, ..., Nrr |r|)`` (paper Eq. 3).

    Parameters
    ----------
    vehicle : Vehicle
        Parameter set.
    nu : (6,) array_like
        Body velocity relative to the water [m/s, rad/s].

    Returns
    -------
    (6, 6) ndarray
        Positive for Fossen-signed (<= 0) coefficients.
    """
    nu = np.asarray(nu, dtype=float)
    return -np.diag(vehicle.linear_damping + vehicle.quadratic_damping * np.abs(nu))


def restoring_forces(vehicle: Vehicle, eta: ArrayLike) -> NDArray[np.float64]:
    """Restoring forces and moments ``g(eta)`` of a submerged body (Fossen 2021, Eq. 4.6).

    Parameters
    ----------
    vehicle : Vehicle
    eta : (6,) array_like
        Pose; only ``phi`` and ``theta`` matter [rad].

    Returns
    -------
    (6,) ndarray
        ``g`` [N, N m], on the left-hand side of the equation of motion.
    """
    eta = np.asarray(eta, dtype=float)
    W, B = vehicle.weight, vehicle.buoyancy
    xg, yg, zg = vehicle.r_G
    xb, yb, zb = vehicle.r_B
    sphi, cphi = np.sin(eta[3]), np.cos(eta[3])
    sth, cth = np.sin(eta[4]), np.cos(eta[4])
    return np.array(
        [
            (W - B) * sth,
            -(W - B) * cth * sphi,
            -(W - B) * cth * cphi,
            -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi,
            (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi,
            -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth,
        ]
    )


def configuration_matrix(thrusters: tuple[Thruster, ...] | list[Thruster]) -> NDArray[np.float64]:
    """Thruster configuration matrix ``B`` (6, m): column ``i`` is ``[d_i; r_i x d_i]``.

    Parameters
    ----------
    thrusters : sequence of Thruster
        Positions ``r_i`` [m] and unit directions ``d_i`` in the body frame.

    Returns
    -------
    (6, m) ndarray
        ``tau = B T`` for thrusts ``T`` [N] (paper Eq. 14; Fossen 2021, section 11.2).
    """
    return np.column_stack(
        [np.concatenate([t.direction, np.cross(t.position, t.direction)]) for t in thrusters]
    )


class VehicleModel:
    """The vehicle's equations of motion with its constant matrices computed once.

    Parameters
    ----------
    vehicle : Vehicle
        Parameter set.

    Attributes
    ----------
    vehicle : Vehicle
    M : (6, 6) ndarray
        Total mass matrix.
    M_inv : (6, 6) ndarray
        Its inverse.
    B : (6, m) ndarray
        Thruster configuration matrix.
    """

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle
        self.M = mass_matrix(vehicle)
        self.M_inv = np.linalg.inv(self.M)
        self.B = configuration_matrix(vehicle.thrusters)
        self._lin = -np.asarray(vehicle.linear_damping)
        self._quad = -np.asarray(vehicle.quadratic_damping)

    def generalized_acceleration(
        self, eta: NDArray[np.float64], nu_r: NDArray[np.float64], tau: NDArray[np.float64],
        damping: bool = True, restoring: bool = True,
    ) -> NDArray[np.float64]:
        """``nu_dot = M^-1 (tau - C(nu) nu - D(nu) nu - g(eta))`` for relative velocity ``nu_r``."""
        rhs = tau - coriolis_from_mass(self.M, nu_r) @ nu_r
        if damping:
            rhs = rhs - (self._lin + self._quad * np.abs(nu_r)) * nu_r
        if restoring:
            rhs = rhs - restoring_forces(self.vehicle, eta)
        return self.M_inv @ rhs

    def rhs(
        self,
        t: float,
        x: ArrayLike,
        tau: ArrayLike,
        current: ArrayLike | None = None,
        *,
        damping: bool = True,
        restoring: bool = True,
    ) -> NDArray[np.float64]:
        """Right-hand side of the 12 vehicle states, ``x_dot = f(t, x, tau)``.

        Pure: nothing is stored or mutated, so one function serves a fixed-step loop,
        :func:`scipy.integrate.solve_ivp` and :func:`control.nlsys`.

        Parameters
        ----------
        t : float
            Time [s] (unused: the dynamics are time-invariant).
        x : (12,) array_like
            ``[eta, nu]``: NED pose [m, rad] and body velocity [m/s, rad/s].
        tau : (6,) array_like
            Generalised force on the vehicle, body frame [N, N m].
        current : (3,) array_like, optional
            Constant, irrotational ocean current in NED [m/s]. Hydrodynamic forces act on the
            velocity relative to the water, ``nu_r = nu - [R^T v_c; 0]`` (Fossen 2021,
            section 10.3).
        damping, restoring : bool, default True
            Switch off damping or restoring forces (for tests of energy conservation).

        Returns
        -------
        (12,) ndarray
            ``[eta_dot, nu_dot]``.
        """
        x = np.asarray(x, dtype=float)
        tau = np.asarray(tau, dtype=float)
        eta, nu = x[:6], x[6:12]
        J = jacobian(eta)
        if current is None:
            nu_dot = self.generalized_acceleration(eta, nu, tau, damping, restoring)
        else:
            # For a constant current in NED, d/dt (R^T v_c) = -omega x (R^T v_c), so
            # nu_dot = nu_r_dot + [-omega x v_c_body; 0].
            v_c = J[:3, :3].T @ np.asarray(current, dtype=float)
            nu_r = nu - np.concatenate([v_c, np.zeros(3)])
            nu_dot = self.generalized_acceleration(eta, nu_r, tau, damping, restoring)
            nu_dot[:3] -= np.cross(nu[3:], v_c)
        return np.concatenate([J @ nu, nu_dot])

    def kinetic_energy(self, nu: ArrayLike) -> float:
        """Kinetic energy ``0.5 nu^T M nu`` including added mass [J]."""
        nu = as_vector(nu, 6, "nu [m/s, rad/s]")
        return 0.5 * float(nu @ self.M @ nu)
