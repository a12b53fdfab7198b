"""Controllability of the linearised vehicle under the working thrusters.

The raw Kalman matrix ``[B, AB, ..., A^11 B]`` of the 12-state vehicle is badly scaled (its
singular values span twenty decades even when it has full rank), so its numerical rank is not
a reliable test. :func:`controllable_subspace` instead grows an orthonormal basis of the
reachable subspace one Krylov step at a time (the idea of the staircase algorithm, Van Dooren
1981), deciding the rank of each step's new directions by an SVD with a tolerance relative to
``||A||`` and ``||B||``. The orthogonal complement holds the state combinations the thrusters
cannot influence; the eigenvalues of ``A`` restricted to it are the uncontrollable modes, and
the size of each state's share in it names the degrees of freedom that are lost.

References
----------
Kailath, *Linear Systems*, 1980, section 2.4 (Kalman decomposition);
Van Dooren, "The generalized eigenstructure problem in linear system theory", IEEE TAC 1981.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._linalg import range_and_left_null
from ..health import ThrusterHealth
from ..params import Vehicle
from ..tables import Table
from ..vehicle import VehicleModel
from .vehicle import DOF_LABELS, VehicleOperatingPoint, hover_point, linearize_vehicle
from .vehicle_modes import clean_pole

__all__ = [
    "controllable_subspace",
    "ControllabilityResult",
    "controllability",
    "LOST_SHARE",
]

#: A DOF counts as lost when its states carry at least this share of the uncontrollable
#: subspace (squared entries of an orthonormal basis, summed over the DOF's pose and velocity
#: states, divided by the subspace dimension). The inertial coupling m z_G leaks a few per
#: cent of an uncontrollable direction into a coupled DOF (pitch when surge is lost); 0.1
#: keeps such leaks out while a genuinely lost DOF carries 0.3 or more.
LOST_SHARE = 0.1


def controllable_subspace(
    A: NDArray[np.float64], B: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Orthonormal basis of the controllable (reachable) subspace of ``(A, B)``.

    New directions whose singular value is below :data:`auvctl._linalg.RANK_RTOL` times
    the scale of that step (``||B||`` for the first, ``||A||`` for the later ones, applied
    to an orthonormal basis) are treated as zero.

    Parameters
    ----------
    A : (n, n) ndarray
        State matrix.
    B : (n, k) ndarray
        Input matrix.

    Returns
    -------
    (n, r) ndarray
        Orthonormal columns; ``r`` is the dimension of the controllable subspace.
    """
    n = A.shape[0]
    scale_B = np.linalg.norm(B, 2) if B.size else 0.0
    if scale_B == 0:
        return np.zeros((n, 0))
    V, _ = range_and_left_null(B)
    new = V
    scale_A = max(np.linalg.norm(A, 2), 1e-300)
    while new.shape[1] and V.shape[1] < n:
        W = A @ new
        W = W - V @ (V.T @ W)
        W = W - V @ (V.T @ W)  # re-orthogonalise (classical Gram-Schmidt twice)
        if not W.size:
            break
        new, _ = range_and_left_null(W, scale=scale_A)
        V = np.hstack([V, new])
    return V


@dataclass(frozen=True)
class ControllabilityResult:
    """Controllability of the linearised vehicle for one set of working thrusters.

    Attributes
    ----------
    failed : tuple of str
        Names of the failed thrusters (empty: all working).
    rank : int
        Dimension of the controllable subspace (12 = fully controllable).
    uncontrollable_poles : (12 - rank,) ndarray
        Eigenvalues of ``A`` on the uncontrollable subspace [1/s].
    dof_share : dict of str to float
        Share of each DOF in the uncontrollable subspace (sums to 1; all zero if none).
    lost_dofs : tuple of str
        DOFs with a share of at least :data:`LOST_SHARE`, in DOF order.
    actuated_dofs : tuple of str
        DOFs whose generalised force the working thrusters can produce on its own
        (the unit vector is in the range of ``B_w``).
    uncontrollable_basis : (12, 12 - rank) ndarray
        Orthonormal basis of the orthogonal complement of the controllable subspace, in the
        state coordinates ``[eta, nu]`` [m, rad, m/s, rad/s]: the directions ``w`` with
        ``w^T x`` unaffected by the thrusters.
    """

    failed: tuple[str, ...]
    rank: int
    uncontrollable_poles: NDArray[np.complex128]
    dof_share: dict[str, float]
    lost_dofs: tuple[str, ...]
    actuated_dofs: tuple[str, ...]
    uncontrollable_basis: NDArray[np.float64]

    @property
    def controllable(self) -> bool:
        """True when all 12 states are controllable."""
        return self.rank == 12


def controllability(
    vehicle: Vehicle, failed: Iterable[str | int] = (),
    op: VehicleOperatingPoint | None = None, model: VehicleModel | None = None,
) -> ControllabilityResult:
    """Controllability of the vehicle linearised about ``op`` with thrusters ``failed`` out.

    The input matrix is ``[0; M^-1] B_w``, ``B_w`` the configuration matrix restricted to the
    working thrusters (the thruster lag, a stable first-order filter on each input, does
    not change controllability).

    Parameters
    ----------
    vehicle : Vehicle
    failed : iterable of str or int
        Failed thrusters, by name (``"T3"``) or 1-based number.
    op : VehicleOperatingPoint, optional
        Default hover.
    model : VehicleModel, optional

    Returns
    -------
    ControllabilityResult

    Raises
    ------
    ParameterError
        For a thruster the vehicle does not have.
    """
    health = ThrusterHealth.from_failed(vehicle, list(failed))
    model = model or VehicleModel(vehicle)
    op = op or hover_point(vehicle)
    lin = linearize_vehicle(vehicle, op, model)
    working = np.flatnonzero(health.working)
    B_w = model.B[:, working]
    A = lin.A_analytic
    B = lin.B_analytic @ B_w
    V = controllable_subspace(A, B)
    rank = V.shape[1]
    names = vehicle.thruster_names
    failed_names = tuple(names[i] for i in np.flatnonzero(health.failed))
    if rank < 12:
        Q, _ = np.linalg.qr(np.hstack([V, np.eye(12)]))
        Vu = Q[:, rank:12]
        poles = np.sort_complex(np.linalg.eigvals(Vu.T @ A @ Vu))
        sq = (Vu**2).sum(axis=1)
        share = {d: float(sq[j] + sq[j + 6]) / (12 - rank) for j, d in enumerate(DOF_LABELS)}
    else:
        Vu = np.zeros((12, 0))
        poles = np.zeros(0, dtype=complex)
        share = dict.fromkeys(DOF_LABELS, 0.0)
    lost = tuple(d for d in DOF_LABELS if share[d] >= LOST_SHARE)
    # Directly actuated: e_j in range(B_w), tested by least squares.
    actuated = []
    if B_w.size:
        P = np.linalg.pinv(B_w)
        for j, d in enumerate(DOF_LABELS):
            e = np.eye(6)[j]
            if np.linalg.norm(B_w @ (P @ e) - e) < 1e-9:
                actuated.append(d)
    return ControllabilityResult(failed=failed_names, rank=rank, uncontrollable_poles=poles,
                                 dof_share=share, lost_dofs=lost, actuated_dofs=tuple(actuated),
                                 uncontrollable_basis=Vu)


def controllability_table(results: list[ControllabilityResult]) -> Table:
    """One row per fault configuration: rank, uncontrollable modes, lost and actuated DOFs.

    Parameters
    ----------
    results : list of ControllabilityResult

    Returns
    -------
    Table
        ``controllability``.
    """
    rows = []
    for r in results:
        rows.append((
            "+".join(r.failed) or "none", r.rank, 12 - r.rank,
            [clean_pole(p) for p in r.uncontrollable_poles],
            " ".join(r.lost_dofs) or "none", " ".join(r.actuated_dofs),
            " ".join(f"{d}:{r.dof_share[d]:.2f}" for d in DOF_LABELS if r.dof_share[d] > 0.005),
        ))
    return Table(
        name="controllability",
        columns=("failed", "rank", "n_uncontrollable", "uncontrollable_poles_1_s", "lost_dofs",
                 "actuated_dofs", "dof_share"),
        rows=rows,
        caption="Controllability of the hover linearisation under the working thrusters",
        notes=(
            "rank: dimension of the controllable subspace of the 12-state model (orthonormal "
            "Krylov basis); the rest is uncontrollable.",
            f"lost_dofs: DOFs carrying at least {LOST_SHARE:g} of the uncontrollable "
            "subspace; dof_share lists every share above 0.005.",
            "actuated_dofs: generalised force directions the working thrusters make alone; "
            "roll never is (K = 0), yet it is controllable through the sway-roll mass "
            "coupling m z_G while sway is actuated.",
        ),
    )


__all__ += ["controllability_table"]
