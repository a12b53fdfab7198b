"""Per-period thrust-change bounds from the thruster model, and rate-limited allocation.

A thruster cannot change its thrust arbitrarily within one control period ``h``: its rotor
obeys Eq. 11, ``2 pi Jp dn/dt = Km (V - 2 pi Km n) / Ra - Qnn |n| n``, with ``|V| <= V_cap``
(``V_cap = min(V_limit, V_max)``). From a rotor at the steady speed of the previous thrust
``T_prev`` (``n0 = sign(T) sqrt(|T| / (e Tnn))``), the fastest changes over one period are
those under ``V = +V_cap`` and ``V = -V_cap``; they give the reachable speeds
``[n_lo(n0), n_hi(n0)]`` and thrusts ``[T_lo, T_hi] = e Tnn |n| n``. So the rate bounds are
derived from the same model the simulation integrates, not chosen by hand.

:class:`ThrustRateLimits` evaluates both per call with the exact held-voltage solution of
the rotor equation (:func:`auvctl.thruster.rotor_speed_zoh`, the same closed form the
simulation integrates the rotors with; tested against :func:`scipy.integrate.solve_ivp` on
:func:`auvctl.thruster.thruster_rhs`), for the nominal rotor of each working thruster.

:class:`RateLimitedAllocator` (method ``"sls-rate"``) is sequential least squares
(:mod:`auvctl.allocation.sequential`) with the bounds ``[max(lb, T_lo), min(ub, T_hi)]``. It
keeps its previous thrust in the instance (updated by every call; cleared to zero, the rotor
at rest, by :meth:`~RateLimitedAllocator.reset`, which the simulation calls at the start of a
run).

A previous thrust that the new health state makes unreachable (a working thruster whose
voltage limit dropped below what its rotor can be braked from within one period) is handled
by a documented fallback: that thruster's interval becomes the nearest reachable bound, the
result has status ``"fallback"`` and the message names the thruster. A failed thruster is 0
whatever its previous thrust (its rotor no longer matters). A previous thrust given to
:meth:`~RateLimitedAllocator.reset` that is not within the healthy bounds is an
:class:`~auvctl.exceptions.InputError`.

References
----------
Härkegård, O., "Dynamic control allocation using constrained quadratic programming",
J. Guidance, Control, and Dynamics 27(6), 2004 (rate limits as position limits per
sample); Fossen 2021, section 11.2.4; Rauber et al., Eq. 11 (the rotor model).
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError
from ..health import ThrusterHealth
from ..params import Vehicle
from ..thruster import per_thruster, rotor_coefficients, rotor_speed_zoh
from .problem import AllocationProblem
from .sequential import SequentialLSAllocator
from .setup import AllocationSetup

__all__ = ["ThrustRateLimits", "RateLimitedAllocator", "DEFAULT_PERIOD"]

#: Control period [s] assumed when none is given: the paper's 10 Hz control rate.
DEFAULT_PERIOD = 0.1


class ThrustRateLimits:
    """Reachable thrust interval after one control period, per thruster (see the module).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its thruster model gives the rotor dynamics).
    health : ThrusterHealth
        Effectiveness and voltage limits.
    period : float
        Control period [s], > 0.
    """

    def __init__(self, vehicle: Vehicle, health: ThrusterHealth, period: float) -> None:
        p = vehicle.thruster_params
        m = vehicle.n_thrusters
        self.coefficients = rotor_coefficients(p, m)
        self.V_cap = np.minimum(health.V_limit, vehicle.V_max)
        self.e = np.where(health.working, health.effectiveness, 1.0)
        self.Tnn = per_thruster(p.Tnn, m)
        self.period = float(period)

    def bounds(self, T_prev: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                           NDArray[np.float64]]:
        """Reachable delivered thrust ``[T_lo, T_hi]`` after one period from ``T_prev`` [N].

        Parameters
        ----------
        T_prev : (m,) ndarray
            Previous delivered thrust [N] (rotor assumed at its steady speed).

        Returns
        -------
        T_lo, T_hi : (m,) ndarray
            [N].
        """
        k = self.e * self.Tnn
        # A failed thruster (e = 0) delivers nothing and starts from rest: x = 0, not 0/0.
        T_prev = np.asarray(T_prev, dtype=float)
        x = np.divide(T_prev, k, out=np.zeros_like(T_prev), where=k != 0)
        n0 = np.sign(x) * np.sqrt(np.abs(x))
        t = [self.period]
        lo = rotor_speed_zoh(n0, -self.V_cap, t, *self.coefficients)[:, 0]
        hi = rotor_speed_zoh(n0, self.V_cap, t, *self.coefficients)[:, 0]
        return k * np.abs(lo) * lo, k * np.abs(hi) * hi


class RateLimitedAllocator(SequentialLSAllocator):
    """Sequential least squares within per-period thrust-change bounds (``"sls-rate"``).

    Parameters
    ----------
    problem : Vehicle or AllocationProblem
        A vehicle: the per-period bounds come from its thruster model, so a raw
        :class:`~auvctl.allocation.problem.AllocationProblem` (no rotor dynamics) is refused.
    period : float, default 0.1
        Control period [s] (the simulation's ``1 / control_rate``).
    weights : (m,) array_like, optional
        Thrust weights of the effort phase; ones if omitted.
    dof_weights : (n,) array_like, optional
        Residual weights; ones if omitted.

    Examples
    --------
    >>> from auvctl import load_vehicle
    >>> from auvctl.allocation import make_allocator
    >>> alloc = make_allocator("sls-rate", load_vehicle("paper-auv"))
    >>> r = alloc.allocate([150.0, 0, 0, 0, 0, 0])  # from rest: one period is not enough
    >>> r.status, bool(r.thrust[0] < 75.0)
    ('saturated', True)
    """

    method = "sls-rate"

    def __init__(self, problem: Vehicle | AllocationProblem, *, period: float = DEFAULT_PERIOD,
                 weights: ArrayLike | None = None, dof_weights: ArrayLike | None = None
                 ) -> None:
        super().__init__(problem, weights=weights, dof_weights=dof_weights)
        if (not isinstance(period, numbers.Real) or isinstance(period, bool | np.bool_)
                or not (math.isfinite(period) and period > 0)):
            raise InputError(f"period [s]: expected a positive control period, got {period!r}")
        self.period = float(period)
        self.rate_limited = True
        self.previous = np.zeros(self.m)
        if type(self) is RateLimitedAllocator:
            self._require_rotor_model()

    def _require_rotor_model(self) -> None:
        if self.vehicle is None:
            raise InputError(
                f"{self.method}: the per-period thrust-change bounds come from a vehicle's "
                f"rotor model, and {self.problem.name!r} is a raw allocation problem without "
                "one; build it from a vehicle, or use 'dynamic' with rate_limit=False")

    def reset(self, previous: ArrayLike | None = None) -> None:
        """Start again from rest, or from the thrust ``previous`` [N].

        Parameters
        ----------
        previous : (m,) array_like, optional
            Thrust the thrusters deliver now [N]; zero (rotors at rest) if omitted.

        Raises
        ------
        InputError
            If ``previous`` is not ``m`` finite thrusts within the healthy bounds.
        """
        if previous is None:
            self.previous = np.zeros(self.m)
            return
        T = np.asarray(previous, dtype=float)
        s0 = self.setup(None)
        if (T.shape != (self.m,) or not np.all(np.isfinite(T)) or np.any(T > s0.ub)
                or np.any(T < s0.lb)):
            raise InputError(
                f"previous thrust [N]: expected {self.m} finite values within the healthy "
                f"bounds {np.round(s0.lb, 3).tolist()} .. {np.round(s0.ub, 3).tolist()}, got "
                f"{np.asarray(previous).tolist()}")
        self.previous = T.copy()

    def _prepare(self, s: AllocationSetup) -> None:
        super()._prepare(s)
        if self.rate_limited:
            s.data["rate"] = ThrustRateLimits(self.vehicle, s.health, self.period)

    def call_bounds(self, s: AllocationSetup) -> tuple[NDArray[np.float64],
                                                       NDArray[np.float64], str]:
        """This call's thrust bounds [N] and a fallback message (``""`` if none)."""
        if not self.rate_limited:
            return s.lb, s.ub, ""
        lo, hi = s.data["rate"].bounds(np.where(s.working, self.previous, 0.0))
        lb = np.maximum(s.lb, lo)
        ub = np.minimum(s.ub, hi)
        bad = s.working & (lb > ub)
        if not bad.any():
            return lb, ub, ""
        # Documented fallback: the nearest bound the thruster can still reach.
        near = np.where(hi[bad] < s.lb[bad], s.lb[bad], s.ub[bad])
        lb[bad] = ub[bad] = near
        names = ", ".join(f"{s.names[i]} (previous {self.previous[i]:.4g} N, bounds "
                          f"[{s.lb[i]:.4g}, {s.ub[i]:.4g}] N)" for i in np.flatnonzero(bad))
        return lb, ub, (f"rate limit relaxed: the previous thrust of {names} cannot be "
                        "brought within the bounds in one period; held at the nearest bound")

    def desired(self, s: AllocationSetup) -> tuple[NDArray[np.float64],
                                                   NDArray[np.float64] | None]:
        """Desired thrust and effort weights of the effort phase (zero, thrust weights)."""
        return np.zeros(self.m), None

    def _solve(self, tau: NDArray[np.float64], s: AllocationSetup
               ) -> tuple[NDArray[np.float64], str | None, str, str]:
        lb, ub, relaxed = self.call_bounds(s)
        Td, w = self.desired(s)
        T, info = self.solve_scaled(tau, s, lb, ub, Td, w)
        T = np.minimum(np.maximum(T, lb), ub)
        self.previous = T
        if relaxed:
            return T, "fallback", relaxed, info.status
        if not info.ok:
            return T, "inaccurate", f"{info.status}; the error phase's thrust is used", \
                info.status
        return T, None, "", info.status
