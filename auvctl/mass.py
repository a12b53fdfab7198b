"""Mass matrices of a rigid body with added mass, from plain numbers (paper Eq. 3).

``M = M_RB + M_A``: the rigid-body mass matrix about the body origin CO (Fossen 2021,
Eq. 3.44) and the diagonal added-mass matrix. The functions take arrays, not a
:class:`~auvctl.params.Vehicle`, so that the parameter loader can check ``M`` positive
definite without importing the vehicle model; :mod:`auvctl.vehicle` wraps them for a
``Vehicle``.

Frames and units: body ``x`` forward, ``y`` starboard, ``z`` down; [kg, kg m, kg m^2].

References
----------
Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., Wiley, 2021:
Eq. 3.44 (M_RB), section 6.3 (M_A).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import skew

__all__ = ["rigid_body_mass_matrix", "added_mass_matrix"]


def rigid_body_mass_matrix(
    mass: float, inertia: ArrayLike, r_G: ArrayLike
) -> NDArray[np.float64]:
    """Rigid-body mass matrix about CO, ``M_RB`` (Fossen 2021, Eq. 3.44) [kg, kg m, kg m^2].

    ``M_RB = [[m I, -m S(r_G)], [m S(r_G), I_G - m S(r_G)^2]]`` with ``I_G = diag(Ix, Iy, Iz)``
    about the centre of gravity.

    Parameters
    ----------
    mass : float
        Mass ``m`` [kg].
    inertia : (3,) array_like
        Principal moments of inertia about the centre of gravity, body axes [kg m^2].
    r_G : (3,) array_like
        Centre of gravity relative to CO, body frame [m].

    Returns
    -------
    (6, 6) ndarray
    """
    S = skew(r_G)
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[:3, 3:] = -mass * S
    M[3:, :3] = mass * S
    M[3:, 3:] = np.diag(np.asarray(inertia, dtype=float)) - mass * S @ S
    return M


def added_mass_matrix(derivatives: ArrayLike) -> NDArray[np.float64]:
    """Added-mass matrix ``M_A = -diag(X_udot, ..., N_rdot)`` [kg, kg m, kg m^2].

    Parameters
    ----------
    derivatives : (6,) array_like
        Added-mass derivatives ``X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot`` (Fossen's
        sign: usually <= 0).

    Returns
    -------
    (6, 6) ndarray
    """
    return -np.diag(np.asarray(derivatives, dtype=float))
