"""Plant-parameter error of a campaign run: a vehicle drawn about the nominal model."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .._validate import make_rng
from ..params import Vehicle
from ..thruster import per_thruster

__all__ = ["perturb_vehicle"]


def perturb_vehicle(vehicle: Vehicle, uncertainty: float, seed: int) -> Vehicle:
    """A copy of ``vehicle`` with its coefficients drawn about their nominal values.

    Added mass, linear and quadratic damping (each of the six), and each thruster's
    ``Tnn`` and ``Qnn``, are multiplied by ``1 + uncertainty z`` with ``z`` standard normal,
    clipped at +-2, drawn from ``numpy.random.default_rng(seed)``. Mass, inertia and geometry
    are kept (they are measured, not identified).

    Parameters
    ----------
    vehicle : Vehicle
        Nominal vehicle.
    uncertainty : float
        Relative standard deviation [-], at most 0.3.
    seed : int
        Seed of the draws.

    Returns
    -------
    Vehicle
        The perturbed plant (``vehicle`` itself when ``uncertainty == 0``).
    """
    if uncertainty == 0:
        return vehicle
    rng = make_rng(seed)
    m = vehicle.n_thrusters

    def factor(size: int) -> np.ndarray:
        return 1.0 + uncertainty * np.clip(rng.standard_normal(size), -2.0, 2.0)

    p = vehicle.thruster_params
    # Thruster draws first, then the vehicle's, in this order (the seed fixes the table).
    tp = replace(p, Tnn=per_thruster(p.Tnn, m) * factor(m), Qnn=per_thruster(p.Qnn, m) * factor(m))
    return replace(vehicle, added_mass=vehicle.added_mass * factor(6),
                   linear_damping=vehicle.linear_damping * factor(6),
                   quadratic_damping=vehicle.quadratic_damping * factor(6), thruster_params=tp)
