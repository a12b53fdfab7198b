"""Compare allocators on a set of demands.

:func:`compare_allocators` runs each allocator on every demand (a grid, random samples, or a
recorded simulation's ``tau`` history) for one health state, one call per demand, as a control
loop would, and returns a :class:`AllocatorComparison`: a table with, per allocator,

- residual ``||B T - tau||`` mean and max, split into force [N] and moment [N m] parts;
- direction error: the angle between the demand and the achieved force [deg], measured after
  dividing each DOF by the healthy vehicle's largest force/moment along it (so N and N m are
  commensurate; see :mod:`auvctl.allocation.attainable`), over demands with a non-zero
  reachable part;
- the share of demands met (status ``ok``), the share with a thruster at its bound, and the
  number of fallbacks;
- mean electrical power of all thrusters from the thruster model, ``sum V_i i_a,i`` at the
  steady-state speed [W] (paper Eqs. 10 and 13);
- microseconds per call (wall time of the loop over demands divided by their number).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..health import ThrusterHealth
from ..params import Vehicle
from ..tables import Table
from ..thruster import electrical_power, thrust_to_speed
from ..vehicle import configuration_matrix
from .attainable import attainable_set, range_basis
from .base import Allocator

__all__ = ["AllocatorComparison", "compare_allocators", "random_demands", "attainable_demands",
           "demand_grid"]


@dataclass(frozen=True)
class AllocatorComparison:
    """Result of :func:`compare_allocators`.

    Attributes
    ----------
    table : Table
        One row per allocator (see the module docstring for the columns).
    thrust : dict of str to (N, m) ndarray
        Thrusts per allocator [N].
    residual : dict of str to (N, 6) ndarray
        Residuals per allocator [N, N m].
    status : dict of str to (N,) ndarray of str
        Statuses per allocator.
    us_per_call : dict of str to float
        Mean wall time per call [us].
    """

    table: Table
    thrust: dict[str, NDArray[np.float64]]
    residual: dict[str, NDArray[np.float64]]
    status: dict[str, NDArray[np.str_]]
    us_per_call: dict[str, float]


def random_demands(n: int, amplitude: ArrayLike, seed: int = 0) -> NDArray[np.float64]:
    """``n`` demands (n, 6) uniform in the box ``|tau_j| <= amplitude_j`` [N, N m].

    Parameters
    ----------
    n : int
        Number of demands.
    amplitude : (6,) array_like
        Half-widths of the box [N, N m] (0 for DOFs to leave at zero, e.g. K).
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.
    """
    from .._validate import as_count, make_rng

    rng = make_rng(seed)
    return (rng.uniform(-1.0, 1.0, (as_count(n, "n (number of demands)"), 6))
            * np.asarray(amplitude, dtype=float))


def attainable_demands(vehicle: Vehicle, n: int, seed: int = 0, scale: float = 1.0,
                       health: ThrusterHealth | None = None) -> NDArray[np.float64]:
    """``n`` demands (n, 6) uniform in ``scale`` times the attainable set of ``health``.

    Parameters
    ----------
    vehicle : Vehicle
    n : int
        Number of demands.
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.
    scale : float, default 1.0
        Factor on the set (above 1 some demands are out of reach).
    health : ThrusterHealth, optional
        Health state; healthy if omitted.
    """
    from .._validate import as_count, make_rng
    from .pinv import PseudoInverseAllocator

    n = as_count(n, "n (number of demands)")
    rng = make_rng(seed)
    s = PseudoInverseAllocator(vehicle).setup(health)
    A = attainable_set(configuration_matrix(vehicle.thrusters), s.lb, s.ub)
    return scale * A.sample(n, rng)


def demand_grid(amplitude: ArrayLike, n_per_axis: int = 5) -> NDArray[np.float64]:
    """A regular grid of demands over the box ``|tau_j| <= amplitude_j`` (DOFs with amplitude 0
    are held at 0) [N, N m].

    Parameters
    ----------
    amplitude : (6,) array_like
        Half-widths [N, N m].
    n_per_axis : int, default 5
        Points per varied DOF.
    """
    amp = np.asarray(amplitude, dtype=float)
    axes = [np.linspace(-a, a, n_per_axis) if a > 0 else np.zeros(1) for a in amp]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in mesh], axis=1)


def compare_allocators(
    allocators: Sequence[Allocator],
    taus: ArrayLike,
    health: ThrusterHealth | None = None,
) -> AllocatorComparison:
    """Run each allocator on every demand and tabulate how they do.

    Parameters
    ----------
    allocators : sequence of Allocator
        Allocators for the same vehicle (build them with
        :func:`~auvctl.allocation.make_allocator`).
    taus : (N, 6) array_like
        Demands, body frame [N, N m].
    health : ThrusterHealth, optional
        Health state shared by all demands; healthy if omitted.

    Returns
    -------
    AllocatorComparison
    """
    taus = np.asarray(taus, dtype=float)
    if not allocators:
        raise ValueError("compare_allocators: expected at least one allocator")
    vehicle = allocators[0].vehicle
    p = vehicle.thruster_params
    B = configuration_matrix(vehicle.thrusters)
    healthy_setup = allocators[0].setup(None)
    Ah = attainable_set(B, healthy_setup.lb, healthy_setup.ub, basis=range_basis(B))
    eye = np.eye(6)
    hmax = np.array([Ah.max_along(eye[j]) for j in range(6)])
    dof_scale = np.where(hmax > 0, hmax, 1.0)
    table = Table(columns=[
        "method", "us per call", "force residual mean [N]", "force residual max [N]",
        "moment residual mean [N m]", "moment residual max [N m]", "direction error mean [deg]",
        "direction error max [deg]", "met [-]", "saturating [-]", "fallbacks",
        "power mean [W]"],
        caption=(f"{len(taus)} demands on {vehicle.name}, "
                 f"{(health.describe(vehicle.thruster_names) if health else 'healthy')}; "
                 "direction error in DOF-scaled space (each DOF over the healthy maximum "
                 "along it); power from the thruster model at steady state."))
    out_T, out_r, out_s, out_us = {}, {}, {}, {}
    for alloc in allocators:
        alloc.setup(health)  # prepare outside the timed loop, as a control loop would
        results = []
        t0 = time.perf_counter()
        for tau in taus:
            results.append(alloc.allocate(tau, health))
        us = (time.perf_counter() - t0) / max(len(taus), 1) * 1e6
        T = np.array([r.thrust for r in results])
        res = np.array([r.residual for r in results])
        ach = np.array([r.tau_achieved for r in results])
        status = np.array([r.status for r in results])
        sat = np.array([r.saturated.any() for r in results])
        volt = np.array([r.voltage for r in results])
        e = np.where(results[0].setup.working, results[0].setup.health.effectiveness, 1.0)
        n = thrust_to_speed(T / e, p)
        power = np.sum(electrical_power(n, volt, p), axis=1)
        # Direction error in DOF-scaled space, for the reachable part of each demand.
        d_scaled = taus / dof_scale
        a_scaled = ach / dof_scale
        nd = np.linalg.norm(d_scaled, axis=1)
        na = np.linalg.norm(a_scaled, axis=1)
        ok = (nd > 1e-9) & (na > 1e-9)
        cosang = np.sum(d_scaled[ok] * a_scaled[ok], axis=1) / (nd[ok] * na[ok])
        ang = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0))) if ok.any() else np.zeros(1)
        f_res = np.linalg.norm(res[:, :3], axis=1)
        m_res = np.linalg.norm(res[:, 3:], axis=1)
        name = alloc.method
        table.add_row([
            name, us, float(f_res.mean()), float(f_res.max()), float(m_res.mean()),
            float(m_res.max()), float(ang.mean()), float(ang.max()),
            float(np.mean(status == "ok")), float(np.mean(sat)),
            int(np.sum(status == "fallback")), float(power.mean()),
        ])
        out_T[name], out_r[name], out_s[name], out_us[name] = T, res, status, us
    return AllocatorComparison(table=table, thrust=out_T, residual=out_r, status=out_s,
                      us_per_call=out_us)
