"""Controllers from outside as the closed loop's controller: a python-control LTI system
(:class:`LTIController`) or a plain function (:class:`FunctionController`).

:func:`auvctl.simulation.simulate` (and :meth:`auvctl.scenario.Scenario.run`) take any
object with the :class:`~auvctl.controller.Controller` methods ``reset`` and ``force``. A
controller designed with python-control -- a :class:`control.StateSpace` or
:class:`control.TransferFunction`, continuous or discrete -- becomes one through
:class:`LTIController`; given as it is, ``simulate`` refuses it with a message naming this
adapter. A plain function ``f(t, eta, nu, eta_ref) -> tau_d`` becomes one through
:class:`FunctionController`.

What the LTI system sees and gives (one control instant, held by the zero-order hold):

- **input** ``u``: the tracking error in the body axes, ``e = [R^T (p_ref - p),
  phi_ref - phi, theta_ref - theta, psi_ref - psi]`` (6,) [m, m, m, rad, rad, rad], with
  ``R = J1(phi, theta, psi)`` (Fossen 2021 Eq. 2.18) and the heading error wrapped to
  ``(-pi, pi]``; with 12 inputs also the measured body velocity ``nu = [u, v, w, p, q,
  r]`` [m/s, rad/s] after it, ``u = [e, nu]``;
- **output** ``y``: the generalised force demand ``tau_d = [X, Y, Z, K, M, N]`` in the
  body frame [N, N m], 6 outputs.

So the paper's law about hover without active limits is the static gain
``D = [K_e, -K_nu]`` (:func:`auvctl.controller.linear_gains` with ``R`` taken out of the
position block), and any dynamic law (an integrator, a filter, a design from
:func:`control.lqr` on :func:`auvctl.linear.linearize_vehicle`) is a state-space system of
the same inputs and outputs.

Sampling: a discrete system (``dt > 0``) is stepped once per control instant and its
``dt`` must be the control period (checked at every instant, to 1e-9 relative); a
continuous one is discretised exactly for a held input (zero-order hold,
``[[A, B], [0, 0]]`` exponentiated over each interval, cached per interval length) --
the same hold the simulator applies to the force demand.

In the compiled closed loop (the precomputed path, the oracle's health estimate, a
compiled allocator) the same update runs as compiled code,
:func:`auvctl.controller.lti_law` on :meth:`LTIController.compiled_form`, with the input
of :func:`auvctl.controller.tracking_error` that :meth:`LTIController.inputs` computes
too; after the run the controller holds the state :meth:`LTIController.force` would have
left.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..controller import lti_data, tracking_error
from ..exceptions import InputError, SimulationError

__all__ = ["LTIController", "FunctionController", "is_lti"]

#: Relative mismatch allowed between a discrete controller's dt and the control period.
DT_TOL = 1e-9


def is_lti(obj: Any) -> bool:
    """Whether ``obj`` is a python-control LTI system (without importing python-control
    when it is not loaded)."""
    import sys

    ct = sys.modules.get("control")
    return ct is not None and isinstance(obj, ct.LTI)


class LTIController:
    """A python-control LTI system from tracking error (and velocity) to force demand.

    See the module docstring for its inputs, outputs and sampling.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        6 or 12 inputs, 6 outputs; continuous (``dt = 0``) or discrete (``dt > 0``, the
        control period). A transfer function is converted with :func:`control.ss`.
    x0 : (n,) array_like, optional
        Initial controller state (default zero), restored by :meth:`reset`.

    Raises
    ------
    InputError
        If ``sys`` is not an LTI system of python-control, has the wrong number of inputs
        or outputs, is discrete with an unspecified ``dt`` (``True``), or ``x0`` does not
        fit.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> from auvctl.linear.lti_controller import LTIController
    >>> c = LTIController(ct.ss([], [], [], 50.0 * np.eye(6)))  # 50 N/m, N m/rad
    >>> c.force(0.0, np.zeros(6), np.zeros(6), [0.1, 0, 0, 0, 0, 0])[0]
    5.0
    """

    def __init__(self, sys: Any, x0: Any = None) -> None:
        if not is_lti(sys):
            raise InputError(f"LTIController: expected a control.StateSpace or "
                             f"control.TransferFunction, got {type(sys).__name__}")
        import control as ct

        ss = ct.ss(sys)
        if ss.noutputs != 6 or ss.ninputs not in (6, 12):
            raise InputError(
                f"LTIController: expected 6 inputs (the body-axes tracking error) or 12 "
                f"(the error, then the body velocity nu) and 6 outputs (tau_d = [X Y Z K M "
                f"N]); got {ss.ninputs} inputs and {ss.noutputs} outputs")
        if ss.dt is True:
            raise InputError("LTIController: a discrete system needs its sampling time; "
                             "got dt=True (unspecified); give dt = the control period [s]")
        self.A, self.B, self.C, self.D = (np.asarray(m, dtype=float)
                                          for m in (ss.A, ss.B, ss.C, ss.D))
        self.dt = float(ss.dt or 0.0)
        self.n_inputs = ss.ninputs
        n = self.A.shape[0]
        self.x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
        if self.x0.shape != (n,) or not np.all(np.isfinite(self.x0)):
            raise InputError(f"LTIController: x0: expected {n} finite values, got {x0!r}")
        self._zoh: dict[float, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        self.reset(None, 0.0)

    def reset(self, vehicle: Any, t0: float) -> None:
        """Back to the initial state ``x0`` at ``t0`` [s] (``vehicle`` is not used)."""
        self.x = self.x0.copy()
        self._t: float | None = None
        self._u: NDArray[np.float64] | None = None

    def _hold(self, h: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(Ad, Bd)`` of the continuous system for a held input over ``h`` seconds."""
        key = round(h, 12)
        if key not in self._zoh:
            from scipy.linalg import expm

            n, m = self.B.shape
            M = np.zeros((n + m, n + m))
            M[:n, :n], M[:n, n:] = self.A, self.B
            E = expm(M * h)
            self._zoh[key] = (E[:n, :n], E[:n, n:])
        return self._zoh[key]

    def inputs(self, eta: NDArray[np.float64], nu: NDArray[np.float64],
               eta_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """The LTI system's input at one instant (see the module docstring;
        :func:`auvctl.controller.tracking_error`)."""
        x = np.concatenate([np.asarray(eta, dtype=float), np.asarray(nu, dtype=float)])
        u = np.empty(self.n_inputs)
        tracking_error(x, np.ascontiguousarray(eta_ref, dtype=float), u)
        return u

    def compiled_form(self, periods: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The controller for the compiled closed loop over control intervals of the
        given lengths, or None.

        :func:`auvctl.controller.lti_data` of the state after :meth:`reset`: for a discrete
        system its matrices, for a continuous one its zero-order hold over the control
        period (what :meth:`force` uses). None -- the loop then calls :meth:`force` from
        Python -- when the intervals are not all the one the update is for (a discrete
        system's ``dt`` differing from them, which :meth:`force` reports; a continuous
        system's shorter last interval).

        Parameters
        ----------
        periods : (K,) ndarray
            Lengths of the control intervals [s].
        """
        periods = np.asarray(periods, dtype=float)
        if periods.size == 0:
            return None
        if self.dt:
            if np.any(np.abs(periods - self.dt) > DT_TOL * self.dt):
                return None
            Ad, Bd = self.A, self.B
        else:
            keys = {round(float(h), 12) for h in periods}
            if len(keys) != 1 or not periods[0] > 0:
                return None
            Ad, Bd = self._hold(float(periods[0]))
        # From the state of reset() (simulate resets the controller before a run): the
        # first instant does not advance it.
        return lti_data(Ad, Bd, self.C, self.D, self.x)

    def take_compiled_state(self, ctrl: NDArray[np.float64], t_last: float) -> None:
        """Take over the state a compiled run left in ``ctrl`` (:meth:`compiled_form`),
        its last instant at ``t_last`` [s], as if :meth:`force` had run there."""
        n = self.A.shape[0]
        if ctrl[0, 2] >= 0:
            self.x = ctrl[n + 7, :n].copy()
            self._u = ctrl[n + 7, n:n + self.n_inputs].copy()
            self._t = float(t_last)

    def force(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
              eta_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """Force demand ``tau_d`` at control instant ``t`` [s], body frame [N, N m].

        Raises
        ------
        SimulationError
            If a discrete system's ``dt`` differs from the interval between two instants.
        """
        if self._t is not None:
            h = float(t) - self._t
            if self.dt:
                if abs(h - self.dt) > DT_TOL * self.dt:
                    raise SimulationError(
                        f"LTIController: the system is sampled at dt = {self.dt:g} s but the "
                        f"control period is {h:g} s; sample it at the control period "
                        "(control.sample_system) or pass the continuous system")
                self.x = self.A @ self.x + self.B @ self._u
            elif h > 0:
                Ad, Bd = self._hold(h)
                self.x = Ad @ self.x + Bd @ self._u
        u = self.inputs(eta, nu, eta_ref)
        self._t, self._u = float(t), u
        return self.C @ self.x + self.D @ u


class FunctionController:
    """A function ``f(t, eta, nu, eta_ref) -> tau_d`` as a stateless controller.

    Parameters
    ----------
    f : callable
        Called at each control instant with the time [s], pose [m, rad], body velocity
        [m/s, rad/s] and pose reference [m, rad]; returns the force demand (6,) in the
        body frame [N, N m].

    Raises
    ------
    InputError
        If ``f`` is not callable, or (when called) returns something that is not 6 finite
        numbers.
    """

    def __init__(self, f: Callable[..., Any]) -> None:
        if not callable(f):
            raise InputError(f"FunctionController: expected a function f(t, eta, nu, "
                             f"eta_ref) -> tau_d, got {type(f).__name__}")
        self.f = f

    def reset(self, vehicle: Any, t0: float) -> None:
        """Nothing to reset: a function keeps no state of ours."""

    def force(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
              eta_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """``f(t, eta, nu, eta_ref)``, checked to be 6 finite numbers [N, N m]."""
        tau = np.asarray(self.f(t, eta, nu, eta_ref), dtype=float)
        if tau.shape != (6,) or not np.all(np.isfinite(tau)):
            raise InputError(f"FunctionController: the function returned {tau.tolist()!r}; "
                             "expected 6 finite numbers tau_d = [X Y Z K M N] [N, N m]")
        return tau
