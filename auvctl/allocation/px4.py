"""PX4's sequential desaturation: pseudo-inverse, then shift along lower-priority axes.

The allocation of the PX4 autopilot's ``ControlAllocationSequentialDesaturation`` module,
the deployed reference: ``T = P tau`` with ``P`` the (weighted) pseudo-inverse of the working
columns; then, for each DOF ``j`` from the lowest priority to the highest, the thrusts are
shifted along ``P``'s column ``j`` (which changes only DOF ``j`` of the achieved force) by

``k = k_min + k_max``, the sum of the most negative and the most positive gain
``(bound_i - T_i) / P_ij`` that would bring a violating thruster ``i`` to its bound
(columns entries with ``|P_ij| < 1.2e-7 max|P|`` are skipped, PX4's ``FLT_EPSILON``);
PX4 applies ``T += k P_j`` and then half of the gain computed again, ``T += k'/2 P_j``.

Finally every thrust is clipped to its bounds. PX4's default order of increasing priority,
``YAW, THRUST_Y, THRUST_X, THRUST_Z, PITCH, ROLL``, is here ``N, Y, X, Z, M, K``: yaw
gives way first, roll last. The shift is not limited: a low-priority DOF can be driven past
zero to relieve a saturation (PX4 does the same), so the achieved force need not keep the
demand's direction.

References
----------
PX4 Autopilot, ``src/modules/control_allocator/ControlAllocation/
ControlAllocationSequentialDesaturation.{hpp,cpp}`` (R. Bapst, 2019; BSD-3 licence);
the algorithm is re-implemented here from its description, not copied.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError
from ..params import Vehicle
from ..vehicle import DOF_NAMES
from .base import Allocator
from .pinv import weighted_pinv
from .setup import AllocationSetup

__all__ = ["PX4Allocator", "PX4_PRIORITY", "desaturation_gain"]

#: PX4's order of increasing priority (yaw, sway, surge, heave, pitch, roll) in DOF names.
PX4_PRIORITY: tuple[str, ...] = ("N", "Y", "X", "Z", "M", "K")
#: Entries of a desaturation vector below this share of ``max|P|`` are skipped (float32
#: machine epsilon, PX4's ``FLT_EPSILON``).
SKIP_REL = 1.1920929e-07


def desaturation_gain(d: NDArray[np.float64], T: NDArray[np.float64],
                      lb: NDArray[np.float64], ub: NDArray[np.float64], skip: float) -> float:
    """PX4's ``computeDesaturationGain``: ``k_min + k_max`` over the violating thrusters.

    Parameters
    ----------
    d : (m,) ndarray
        Desaturation vector (a column of ``P``) [N per N or N m].
    T : (m,) ndarray
        Thrusts [N].
    lb, ub : (m,) ndarray
        Bounds [N].
    skip : float
        Entries with ``|d_i| < skip`` are ignored.

    Returns
    -------
    float
        The gain [N or N m].
    """
    use = np.abs(d) >= skip
    k = np.concatenate([((lb - T) / np.where(use, d, 1.0))[use & (T < lb)],
                        ((ub - T) / np.where(use, d, 1.0))[use & (T > ub)]])
    if k.size == 0:
        return 0.0
    return float(min(0.0, k.min()) + max(0.0, k.max()))


class PX4Allocator(Allocator):
    """PX4's sequential desaturation; see the module docstring.

    Parameters
    ----------
    vehicle : Vehicle
    weights : (m,) array_like, optional
        Thrust weights of the pseudo-inverse; ones if omitted (PX4 uses none).
    dof_weights : (6,) array_like, optional
        Residual weights of the pseudo-inverse; ones if omitted.
    priority : sequence of str, optional
        The six DOF names ``X, Y, Z, K, M, N`` in order of *increasing* priority;
        :data:`PX4_PRIORITY` if omitted.
    """

    method = "px4"

    def __init__(self, vehicle: Vehicle, *, weights: ArrayLike | None = None,
                 dof_weights: ArrayLike | None = None,
                 priority: Sequence[str] | None = None) -> None:
        super().__init__(vehicle, dof_weights=dof_weights)
        self.weights = self._check_thrust_weights(weights)
        prio = tuple(PX4_PRIORITY if priority is None else priority)
        if sorted(prio) != sorted(DOF_NAMES):
            raise InputError(f"priority: expected the six DOFs {', '.join(DOF_NAMES)} in "
                             f"order of increasing priority, got {list(prio)}")
        self.priority = prio
        self._order = [DOF_NAMES.index(name) for name in prio]

    def _prepare(self, s: AllocationSetup) -> None:
        P = np.zeros((self.m, 6))
        P[s.idx] = weighted_pinv(self.B[:, s.idx], self.weights[s.idx], self.dof_weights)
        s.data["P"] = P
        s.data["skip"] = SKIP_REL * float(np.max(np.abs(P))) if P.size else 0.0

    def _solve(self, tau: NDArray[np.float64], s: AllocationSetup
               ) -> tuple[NDArray[np.float64], None, str, str]:
        P, skip = s.data["P"], s.data["skip"]
        lb, ub = s.lb, s.ub
        T = P @ tau
        for j in self._order:
            d = P[:, j]
            T = T + desaturation_gain(d, T, lb, ub, skip) * d
            T = T + 0.5 * desaturation_gain(d, T, lb, ub, skip) * d
        return np.minimum(np.maximum(T, lb), ub), None, "", ""
