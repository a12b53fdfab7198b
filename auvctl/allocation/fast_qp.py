"""The allocation QP of :mod:`auvctl.allocation.qp`, solved exactly and fast with DAQP.

DAQP (Arnström, Bemporad & Axehill, "A dual active-set solver for embedded quadratic
programming using recursive LDL^T updates", IEEE TAC 67(8), 2022) is a dual active-set method
for small dense QPs. An active-set method ends on the exact solution of the KKT system of its
final working set, so its thrusts are exact up to round-off rather than up to an
interior-point tolerance; that is why it can agree with the tight-tolerance cvxpy reference to
1e-6 N.

Per health state (cached by the base class) a :class:`daqp.Model` is set up once with the
Hessian ``H`` of :class:`~auvctl.allocation.qp.QPFormulation` and the constant box
``-1 <= x <= 1`` (simple bounds, no constraint matrix). Per call only the linear term
``f = G tau`` is updated and the model re-solved; DAQP keeps the previous working set, so a
slowly varying demand in a control loop is solved in zero or one active-set change. Nothing is
rebuilt per call.

Settings: ``eps_prox = 0`` (the Hessian is positive definite, so no proximal iterations) and
``primal_tol = 1e-12`` in scaled units (the default 1e-6 would let a bound be exceeded by
1e-6 x 79 N before it enters the working set). A negative exit flag (infeasible, cycling,
iteration limit) is retried once from a cold working set; if that fails too, the result has
status ``"fallback"`` with the clipped pseudo-inverse's thrusts.

In the compiled closed loop (:mod:`auvctl.simulation.kernel`) the same QP of each health
state (:meth:`FastQPAllocator.qp_form`) is solved by the active-set solver of
:mod:`auvctl.allocation.box_qp`, written for Numba, with DAQP's tolerances; where it gives
up, that instant is allocated here. DAQP is the independent reference it is tested against
(``tests/test_box_qp.py``: the two agree to round-off).
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError
from ..health import ThrusterHealth
from ..params import Vehicle
from .box_qp import QP_FAILED, qp_data, qp_thrusts_batch
from .problem import AllocationProblem
from .qp import DEFAULT_EPSILON, QPBase, QPFormulation
from .setup import AllocationSetup

__all__ = ["FastQPAllocator", "DAQP_SETTINGS", "DAQP_EXITFLAGS", "check_daqp_settings"]

#: DAQP settings used (see the module docstring).
DAQP_SETTINGS: dict[str, Any] = {"primal_tol": 1e-12, "eps_prox": 0.0, "iter_limit": 1000}

#: Meaning of DAQP's exit flags (https://darnstrom.github.io/daqp/parameters).
DAQP_EXITFLAGS = {
    1: "optimal",
    2: "soft optimal",
    -1: "infeasible",
    -2: "cycling detected",
    -3: "unbounded",
    -4: "iteration limit reached",
    -5: "non-convex problem",
    -6: "initial working set overdetermined",
}


#: DAQP settings that are counts (the others are real numbers).
_DAQP_INTEGER = ("cycle_tol", "iter_limit", "eq_reduction", "presolve")


def check_daqp_settings(settings: object) -> dict[str, Any]:
    """Check DAQP settings before they reach the solver.

    Parameters
    ----------
    settings : dict
        Setting names of DAQP (``daqp.Model().settings``) with values: integers for
        ``cycle_tol``, ``iter_limit`` (>= 1), ``eq_reduction`` and ``presolve``, finite
        numbers for the rest, non-negative for the tolerances (names ending in ``_tol``) and
        ``time_limit``.

    Returns
    -------
    dict
        The settings, as given.

    Raises
    ------
    InputError
        For a value that is not a table of known settings with valid values (DAQP itself
        ignores an unknown name and misbehaves mid-run on a bad value).
    """
    import daqp

    if not isinstance(settings, dict):
        raise InputError(f"settings: expected a table of DAQP settings, got {settings!r}")
    known = daqp.Model().settings
    for key, value in settings.items():
        if key not in known:
            raise InputError(f"settings: unknown DAQP setting {key!r}; expected one of "
                             f"{', '.join(sorted(known))}")
        if key in _DAQP_INTEGER:
            low = 1 if key == "iter_limit" else 0
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InputError(f"settings.{key}: expected an integer >= {low}, got "
                                 f"{value!r}")
        elif (isinstance(value, bool) or not isinstance(value, int | float)
              or not math.isfinite(value)):
            raise InputError(f"settings.{key}: expected a finite number, got {value!r}")
        elif (key.endswith("_tol") or key == "time_limit") and value < 0:
            raise InputError(f"settings.{key}: expected a number >= 0, got {value!r}")
    return dict(settings)


class FastQPAllocator(QPBase):
    """The allocation QP solved by DAQP, set up once per health state.

    Parameters
    ----------
    problem : Vehicle or AllocationProblem
    weights : (m,) array_like, optional
        Thrust weights of the regulariser; ones if omitted.
    dof_weights : (n,) array_like, optional
        DOF priority weights on the residual; ones if omitted.
    epsilon : float, default 1e-6
        Regulariser weight [-].
    regularization : {"null", "full"}, default "null"
        See :mod:`auvctl.allocation.qp`.
    settings : dict, optional
        DAQP settings overriding :data:`DAQP_SETTINGS` (checked by
        :func:`check_daqp_settings`).

    Examples
    --------
    >>> from auvctl import load_vehicle
    >>> from auvctl.allocation import make_allocator
    >>> alloc = make_allocator("fast-qp", load_vehicle("paper-auv"))
    >>> r = alloc.allocate([300.0, 0, 0, 0, 0, 0])
    >>> r.status, r.solver_status
    ('saturated', 'optimal')
    >>> r.thrust[:2].round(3).tolist()
    [79.232, 79.232]
    """

    method = "fast-qp"

    def __init__(
        self,
        problem: Vehicle | AllocationProblem,
        *,
        weights: ArrayLike | None = None,
        dof_weights: ArrayLike | None = None,
        epsilon: float = DEFAULT_EPSILON,
        regularization: Literal["null", "full"] = "null",
        settings: dict[str, Any] | None = None,
    ) -> None:
        self.settings = dict(DAQP_SETTINGS)
        if settings is not None:
            self.settings.update(check_daqp_settings(settings))
        super().__init__(problem, weights=weights, dof_weights=dof_weights, epsilon=epsilon,
                         regularization=regularization)

    def qp_form(self, health: ThrusterHealth | None = None
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The QP of one health state for the compiled solver, or None.

        Returns ``(G, qp)``: the ``(m, n)`` linear-term gain (``f = G tau``) and
        :func:`auvctl.allocation.box_qp.qp_data` of :class:`~auvctl.allocation.qp.QPFormulation`
        (kept per health state, so its working set carries over between calls). None when
        DAQP's settings were changed from :data:`DAQP_SETTINGS` (the compiled solver uses
        those tolerances only), so that such a run keeps DAQP.

        Parameters
        ----------
        health : ThrusterHealth, optional
            Health state; healthy if omitted.
        """
        if self.settings != DAQP_SETTINGS:
            return None
        d = self.setup(health).data
        if "box_qp" not in d:
            q: QPFormulation = d["qp"]
            d["box_qp"] = (np.ascontiguousarray(q.G), qp_data(q.H, q.S, q.xl, q.xu))
        return d["box_qp"]

    def _prepare(self, s: AllocationSetup) -> None:
        import daqp

        super()._prepare(s)
        q: QPFormulation = s.data["qp"]
        model = daqp.Model()
        m = self.m
        model.settings = self.settings
        # The box [xl, xu] of the scaled thrusts ([-1, 1] for symmetric bounds).
        flag, _ = model.setup(np.ascontiguousarray(q.H), np.zeros(m), np.zeros((0, m)),
                              np.array(q.xu), np.array(q.xl), np.zeros(m, dtype=np.int32))
        if flag < 0:  # pragma: no cover - H is positive definite by construction
            s.data["daqp"] = None
        else:
            s.data["daqp"] = model
        s.data["G"] = np.ascontiguousarray(q.G)
        s.data["S"] = q.S

    def _solve_batch(self, taus: NDArray[np.float64], s: AllocationSetup
                     ) -> tuple[NDArray[np.float64], list[str | None], list[str], list[str]]:
        """Every demand in one compiled call (:func:`auvctl.allocation.box_qp.qp_thrusts_batch`,
        each warm started from the one before); a demand the compiled solver gives up on,
        and every demand when DAQP's settings were changed, goes to DAQP (:meth:`_solve`)."""
        form = self.qp_form(s.health)
        if form is None:
            return super()._solve_batch(taus, s)
        G, qp = form
        N = len(taus)
        thrust = np.empty((N, self.m))
        codes = np.empty(N, dtype=np.int64)
        qp_thrusts_batch(np.ascontiguousarray(taus, dtype=float), G, qp, s.lb, s.ub, thrust,
                         codes)
        statuses: list[str | None] = [None] * N
        messages, solver = [""] * N, ["optimal (compiled active set)"] * N
        for k in np.flatnonzero(codes == QP_FAILED):
            thrust[k], statuses[k], messages[k], solver[k] = self._solve(taus[k], s)
        return thrust, statuses, messages, solver

    def _solve(self, tau: NDArray[np.float64], s: AllocationSetup
               ) -> tuple[NDArray[np.float64], str | None, str, str]:
        d = s.data
        model = d["daqp"]
        if model is None:  # pragma: no cover
            return self._fallback(tau, s, "DAQP set-up failed", "setup failed")
        f0 = s.data["qp"].f0  # a preferred value's linear term (0 without one)
        model.update(f=d["G"] @ tau + f0)
        x, _, flag, _ = model.solve()
        if flag >= 1:
            return x * d["S"], None, "", "optimal"
        # Retry once from an empty working set before giving up.
        m = self.m
        model.update(f=d["G"] @ tau + f0, sense=np.zeros(m, dtype=np.int32))
        x, _, flag2, _ = model.solve()
        if flag2 >= 1 and np.all(np.isfinite(x)):
            return x * d["S"], None, "", "optimal (after a cold restart)"
        why = DAQP_EXITFLAGS.get(flag2, "unknown")
        return self._fallback(tau, s, f"DAQP exit flag {flag2} ({why})", f"exitflag {flag2}")
