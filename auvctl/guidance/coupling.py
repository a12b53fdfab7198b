"""The horizontal coupling a thruster fault leaves, and what it allows.

With some thrusters failed, the working ones may no longer make the horizontal force
``(X, Y)`` and the yaw moment ``N`` independently: the ``X, Y, N`` rows of their ``B`` have
rank 2 and every achievable ``(X, Y, N)`` satisfies ``c . (X, Y, N) = 0``
(:func:`horizontal_coupling`). :func:`moment_free_direction` finds the body directions of
steady motion whose force that relation allows (the physics is in
:mod:`auvctl.guidance.fault_aware`); :func:`heading_authority_refusal` says when a guidance
that chooses and holds a heading cannot act at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import range_and_left_null
from ..kinematics import wrap_angle
from ..params import Vehicle
from ..vehicle import coriolis_from_mass, damping_matrix, mass_matrix

__all__ = ["HorizontalCoupling", "horizontal_coupling", "heading_authority_refusal",
           "moment_free_direction", "H_ROWS"]

#: Rows X, Y, N of tau.
H_ROWS = [0, 1, 5]
_H = H_ROWS


@dataclass(frozen=True)
class HorizontalCoupling:
    """How the working thrusters constrain the horizontal plane.

    Attributes
    ----------
    rank : int
        Rank of the ``X, Y, N`` rows of the working thrusters' ``B`` (3: independent).
    c : (3,) ndarray or None
        For rank 2, the unit left null vector: every achievable ``(X, Y, N)`` has
        ``c . (X, Y, N) = 0``; None otherwise.
    push_direction : float or None
        For rank 2 with ``c_N != 0``: body angle [rad] of the horizontal force the thrusters
        make with no yaw moment (``c_X X + c_Y Y = 0``); None otherwise.
    """

    rank: int
    c: NDArray[np.float64] | None
    push_direction: float | None


def horizontal_coupling(B: NDArray[np.float64], working: ArrayLike) -> HorizontalCoupling:
    """The coupling of ``X, Y, N`` left by the working thrusters.

    Parameters
    ----------
    B : (6, m) ndarray
        Configuration matrix.
    working : (m,) bool array_like
        Thrusters that can deliver thrust.

    Returns
    -------
    HorizontalCoupling
    """
    Bh = np.asarray(B, float)[_H][:, np.asarray(working, bool)]
    if Bh.size == 0 or not np.any(Bh):
        return HorizontalCoupling(0, None, None)
    span, left = range_and_left_null(Bh)
    rank = span.shape[1]
    if rank != 2:
        return HorizontalCoupling(rank, None, None)
    c = left[:, 0]
    c = c / np.linalg.norm(c) * (1.0 if c[2] <= 0 else -1.0)
    push = None
    if abs(c[2]) > 1e-9:
        push = math.atan2(-c[0], c[1])  # N = 0 needs (X, Y) along (c_Y, -c_X)
    return HorizontalCoupling(rank, c, push)


#: Relative size below which a row of the working thrusters' ``B`` counts as zero (of the
#: largest horizontal entry of the healthy ``B``): entries of a thruster layout are lever
#: arms and direction cosines of order 0.01-1; 1e-9 only removes rounding.
_ZERO_RTOL = 1e-9


def heading_authority_refusal(B: NDArray[np.float64], working: ArrayLike) -> str | None:
    """Why a guidance that chooses and holds a heading cannot act with these thrusters, or
    None if it can.

    It cannot when (from the ``X, Y, N`` rows of the working thrusters' ``B``):

    - no working thruster gives a horizontal force (``X`` and ``Y`` rows zero): nothing
      moves the vehicle along the path;
    - no working thruster gives a yaw moment (``N`` row zero): no heading can be held, the
      hydrodynamic moments alone turn the vehicle;
    - the working thrusters make ``X, Y, N`` along one direction only (rank 1): the force
      that moves the vehicle fixes the moment, so the heading cannot be chosen.

    Rank 3 (no coupling) and rank 2 (the coupled state the guidance is for, or yaw free and
    one force direction lost) are not refusals: with rank 3 the guidance applies and has
    nothing to do.

    Parameters
    ----------
    B : (6, m) ndarray
        Configuration matrix.
    working : (m,) bool array_like
        Thrusters that can deliver thrust (the health estimate's).

    Returns
    -------
    str or None
    """
    B = np.asarray(B, float)
    scale = float(np.abs(B[_H]).max()) if B.size else 0.0
    Bh = B[_H][:, np.asarray(working, bool)]
    tol = _ZERO_RTOL * max(scale, 1e-300)
    if Bh.size == 0 or not np.abs(Bh[:2]).max() > tol:
        return "no working thruster gives a horizontal force"
    if not np.abs(Bh[2]).max() > tol:
        return ("no working thruster gives a yaw moment, so no heading can be held (only the "
                "water's moments turn the vehicle)")
    if horizontal_coupling(B, working).rank < 2:
        return ("the working thrusters make X, Y and N along one direction only: the force "
                "that moves the vehicle fixes its yaw moment, so no heading can be chosen")
    return None


def moment_free_direction(vehicle: Vehicle, c: NDArray[np.float64], speed: float,
                          n_grid: int = 721) -> list[tuple[float, float]]:
    """Body directions of steady motion whose required force the coupling allows.

    Solves ``g(beta) = c . tau_h(beta) = 0`` with ``tau(beta) = C(nu) nu + D(nu) nu`` at
    ``nu = speed (cos beta, sin beta, 0, 0, 0, 0)`` (sign changes on a grid, refined by
    bisection to 1e-12 rad).

    Parameters
    ----------
    vehicle : Vehicle
        The model (mass, added mass, damping).
    c : (3,) ndarray
        Left null vector of the ``X, Y, N`` rows (:func:`horizontal_coupling`).
    speed : float
        Speed through the water [m/s], > 0.
    n_grid : int, default 721
        Grid points on ``[-pi, pi]``.

    Returns
    -------
    list of (beta, slope)
        Each root ``beta`` [rad] with ``slope = d g / d beta`` [N / rad]. With ``c_N < 0``
        (the convention of :func:`horizontal_coupling`) a root with ``slope > 0`` is one
        where a heading error is opposed by the coupled yaw moment.
    """
    M = mass_matrix(vehicle)

    def g(beta: float) -> float:
        nu = speed * np.array([math.cos(beta), math.sin(beta), 0.0, 0.0, 0.0, 0.0])
        tau = coriolis_from_mass(M, nu) @ nu + damping_matrix(vehicle, nu) @ nu
        return float(c @ tau[_H])

    grid = np.linspace(-math.pi, math.pi, n_grid)
    vals = np.array([g(b) for b in grid])
    roots = []
    for i in range(n_grid - 1):
        a, b = grid[i], grid[i + 1]
        fa, fb = vals[i], vals[i + 1]
        if fa == 0.0:
            roots.append(a)
            continue
        if fa * fb < 0:
            for _ in range(60):
                mid = 0.5 * (a + b)
                fm = g(mid)
                if fa * fm <= 0:
                    b, fb = mid, fm
                else:
                    a, fa = mid, fm
                if b - a < 1e-12:
                    break
            roots.append(0.5 * (a + b))
    h = 1e-6
    return [(float(wrap_angle(r)), (g(r + h) - g(r - h)) / (2 * h)) for r in roots]
