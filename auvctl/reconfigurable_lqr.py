"""Reconfigurable LQR: a discrete LQR redesigned on the faulted plant at each health change.

At the start of a run and whenever the declared health of the thrusters changes, the
controller designs a discrete-time LQR (:func:`control.dlqr`) on the vehicle linearised
about hover and sampled with a zero-order hold at the control period, with the input
matrix of *that* health state: the map from the controller's generalised-force demand to
the force the working thrusters deliver through the allocator,

.. math::  E(h) = B \\, \\operatorname{diag}(e_h) \\, P(h)

(``B`` the thruster configuration matrix, ``e_h`` the believed effectiveness of each
thruster, ``P(h)`` the allocation's thrust per unit demand below the thrust bounds; for the
paper's pseudo-inverse, Eq. 18 restricted to the working thrusters). So a design on the
faulted plant, which a gain tuned for the healthy vehicle lacks (``docs/examples``, the LQR
example), is what this controller does at every fault.

**What cannot be regulated is left out, by priority.** After some faults the working
thrusters cannot stabilise every pose: with the paper's T1 and T4 lost, T2 and T3 give X, Y
and N only in two combinations (Eq. 23), and at hover the combination of x, y and heading
that no input reaches is an integrator (a mode at ``z = 1``) that no gain can move, so no
LQR exists. The design then drops pose states -- heading first, then horizontal position,
then depth, the reverse of the priority order of the prioritised allocation
(:mod:`auvctl.strategy`) -- until the rest is stabilisable (a discrete Popov-Belevitch-Hautus
test on every eigenvalue on or outside the unit circle). A dropped state is not fed back and
its integrator stays free: the heading of that health state is then not controlled, which
the success criterion's offset test (:mod:`auvctl.success`) reports. Dropping x, y, z or
the heading is exact at hover: the dynamics do not depend on them (translation and yaw
invariance), so their columns of ``A`` are zero. The velocities are damped and roll and
pitch are held by the restoring moment, so with every such pose dropped what remains is
stable: a design always exists.

**Frames.** The model is linearised at zero heading; by yaw invariance the same gain holds
at any heading when the position error is taken in the body frame,
``e_b = J1(eta)^T (p - p_ref)`` (Fossen 2021, Eq. 2.18). The state fed back is
``[e_b, phi, theta - theta_ref, psi - psi_ref, nu]`` (angles wrapped to (-pi, pi], roll
regulated to 0) and the demand is ``tau_d = -K x`` [N, N m]. The linearisation is central
differences of :meth:`auvctl.vehicle.VehicleModel.rhs` (the function the simulator
integrates); ``tests/test_reconfigurable_lqr.py`` checks it against the analytic Jacobian
of :func:`auvctl.linear.vehicle.analytic_jacobian`.

**Weights.** Bryson's rule (``Q = diag(1/q_max^2)``, ``R = diag(1/r_max^2)``), as in the
gallery's LQR example: 0.1 m of position, 0.05 rad of attitude, 0.1 m/s and 0.1 rad/s of
velocity, and per force channel half of what one thruster gives in it at its supply
voltage (``0.5 T_max max_j |B_ij|``: 39.6 N and 25-32 N m on the paper's AUV, where the
example took 40 N and 25 N m). A vehicle without any thruster that makes a roll moment
(the paper's) has roll and roll rate unweighted: roll is held by the metacentric height.
``Q`` (12 x 12, symmetric positive semi-definite) and ``R`` (6 x 6, symmetric positive
definite) may be given instead, as matrices or as their diagonals.

References
----------
Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed., 1998, ch. 9
(discrete LQR, ZOH sampling); Bryson & Ho, *Applied Optimal Control*, 1975 (weights);
Hautus, 1969 (PBH test); Rauber et al., Eqs. 18 and 23.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .controller import state_feedback_law
from .exceptions import InputError, NotApplicableError, ParameterError
from .health import ThrusterHealth
from .thruster import thrust_bounds
from .vehicle import VehicleModel

if TYPE_CHECKING:
    from .allocation import Allocator
    from .params import Vehicle

__all__ = [
    "ReconfigurableLQR",
    "LQRDesign",
    "design_lqr",
    "default_weights",
    "check_weights",
    "hover_model",
    "effective_input_matrix",
    "DROP_ORDER",
    "POSE_TOLERANCE",
    "VELOCITY_TOLERANCE",
    "STATE_NAMES",
]

#: The 12 design states: NED pose error (body-frame position), then body velocity.
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")

#: Bryson tolerances of the pose [m, m, m, rad, rad, rad] (the gallery example's).
POSE_TOLERANCE = (0.1, 0.1, 0.1, 0.05, 0.05, 0.05)
#: Bryson tolerances of the body velocity [m/s, rad/s] (the gallery example's).
VELOCITY_TOLERANCE = (0.1, 0.1, 0.1, 0.1, 0.1, 0.1)

#: Pose states a design may drop, in the order it tries them: heading, then horizontal
#: position, then depth (the reverse of the prioritised allocation's levels). Their columns
#: of the hover model are zero, so dropping one is exact.
DROP_ORDER = ("psi", "x", "y", "z")

#: Step of the central differences of the hover Jacobian [m, rad, m/s, rad/s]: the error
#: of a central difference is O(h^2) on the smooth terms; the quadratic damping |nu| nu at
#: nu = 0 gives an O(h) error, d_quad h / m ~ 300 * 1e-6 / 400 ~ 1e-6 of the linear term.
_JACOBIAN_STEP = 1e-6

#: Relative tolerance of the PBH rank test (smallest singular value over largest of
#: [lambda I - A_d, B_d / |B_d|]): a direction with less is taken as unreachable. The
#: reachable directions of the paper's and the BlueROV2's plants give 1e-4 or more; the
#: integrator that two thrusters cannot reach gives 1e-16.
_PBH_RTOL = 1e-9


def hover_model(model: VehicleModel) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``A = df/dx`` (12, 12) and ``B = df/dtau`` (12, 6) of the vehicle at hover, level,
    zero heading, by central differences of :meth:`VehicleModel.rhs` (no current).

    Parameters
    ----------
    model : VehicleModel

    Returns
    -------
    A : (12, 12) ndarray
    B : (12, 6) ndarray
    """
    h = _JACOBIAN_STEP
    x0, tau0 = np.zeros(12), np.zeros(6)
    A = np.column_stack([(model.rhs(0.0, x0 + h * e, tau0) - model.rhs(0.0, x0 - h * e, tau0))
                         / (2 * h) for e in np.eye(12)])
    # The model is affine in tau: one unit step is exact.
    f0 = model.rhs(0.0, x0, tau0)
    B = np.column_stack([model.rhs(0.0, x0, tau0 + e) - f0 for e in np.eye(6)])
    return A, B


def effective_input_matrix(model: VehicleModel, allocator: Allocator,
                           health: ThrusterHealth) -> NDArray[np.float64]:
    """``E(h) = B diag(e_h) P(h)`` (6, 6): delivered force per unit demand, below the bounds.

    ``P(h)`` is the allocator's linear form where it has one (the pseudo-inverse, the closed
    forms); otherwise its Jacobian at zero demand by central differences of 1 N (N m) on a
    copy of the allocator (so a running allocator's memory is not touched). Every method is
    linear near zero demand while no bound is active.

    Parameters
    ----------
    model : VehicleModel
    allocator : Allocator
    health : ThrusterHealth
        The believed health (its effectiveness scales each thruster's column).

    Returns
    -------
    (6, 6) ndarray
        [N per N, N m per N m].
    """
    form = allocator.linear_form(health)
    if form is not None:
        P = np.asarray(form[0], dtype=float)
    else:
        alloc = copy.deepcopy(allocator)

        def thrust(tau: NDArray[np.float64]) -> NDArray[np.float64]:
            alloc.reset()
            return alloc.allocate(tau, health).thrust

        P = np.column_stack([(thrust(e) - thrust(-e)) / 2.0 for e in np.eye(6)])
    return model.B @ np.diag(health.effectiveness) @ P


def default_weights(vehicle: Vehicle, model: VehicleModel | None = None
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bryson's-rule weights ``Q`` (12, 12) and ``R`` (6, 6) (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    model : VehicleModel, optional

    Returns
    -------
    Q, R : ndarray
    """
    model = model or VehicleModel(vehicle)
    B = np.asarray(model.B, dtype=float)
    q = np.array(POSE_TOLERANCE + VELOCITY_TOLERANCE)
    Qd = 1.0 / q**2
    T_max = thrust_bounds(vehicle.thruster_params)[1]
    reach = np.abs(B) * T_max[None, :]           # what each thruster gives per channel
    r_max = 0.5 * reach.max(axis=1)
    if r_max[3] <= 1e-9 * max(1.0, float(r_max.max())):
        Qd[[3, 9]] = 0.0                         # no roll authority: roll left to restoring
        r_max[3] = 1.0                           # its channel delivers nothing; any weight
    # A channel no thruster reaches (none on the paper's vehicle but roll) keeps 1 N.
    r_max = np.where(r_max > 0, r_max, 1.0)
    return np.diag(Qd), np.diag(1.0 / r_max**2)


def _as_weight(value: ArrayLike, n: int, name: str, definite: bool) -> NDArray[np.float64]:
    what = (f"a symmetric positive-{'definite' if definite else 'semi-definite'} {n} x {n} "
            f"matrix, or its diagonal of {n} {'positive' if definite else 'non-negative'} "
            "numbers")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: expected {what}, got {value!r}") from None
    if arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise ParameterError(f"{name}: expected {what}, got an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name}: expected {what}, got non-finite entries")
    scale = max(1.0, float(np.abs(arr).max()))
    if np.abs(arr - arr.T).max() > 1e-12 * scale:
        raise ParameterError(f"{name}: expected {what}, got a matrix that is not symmetric")
    lam = float(np.linalg.eigvalsh(arr).min())
    if (lam <= 1e-12 * scale) if definite else (lam < -1e-12 * scale):
        raise ParameterError(f"{name}: expected {what}, got a smallest eigenvalue of {lam:g}")
    return arr


def check_weights(Q: ArrayLike | None, R: ArrayLike | None, vehicle: Vehicle,
                  model: VehicleModel | None = None, where: str = "controller"
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The LQR weights, checked; the defaults of :func:`default_weights` where None.

    Parameters
    ----------
    Q : (12, 12) or (12,) array_like, optional
        State weight (or its diagonal), symmetric positive semi-definite.
    R : (6, 6) or (6,) array_like, optional
        Input weight (or its diagonal), symmetric positive definite.
    vehicle : Vehicle
    model : VehicleModel, optional
    where : str
        Prefix of the error messages (``"controller"``: ``controller.Q``).

    Raises
    ------
    ParameterError
        Naming the weight, for a wrong shape, a non-finite entry, an asymmetric matrix or
        one that is not positive (semi-)definite.
    """
    Q0, R0 = default_weights(vehicle, model)
    Qm = Q0 if Q is None else _as_weight(Q, 12, f"{where}.Q", definite=False)
    Rm = R0 if R is None else _as_weight(R, 6, f"{where}.R", definite=True)
    return Qm, Rm


def _stabilisable(A: NDArray[np.float64], B: NDArray[np.float64]) -> bool:
    """Discrete PBH test: ``rank [lambda I - A, B] = n`` for every ``|lambda| >= 1``."""
    n = A.shape[0]
    Bn = B / max(float(np.linalg.norm(B, 2)), 1e-300)
    for lam in np.linalg.eigvals(A):
        if abs(lam) < 1.0 - 1e-9:
            continue
        if abs(lam - 1.0) < 1e-6:
            lam = 1.0  # the integrators: test exactly where they are
        s = np.linalg.svd(np.hstack([lam * np.eye(n) - A, Bn.astype(complex)]),
                          compute_uv=False)
        if s[-1] <= _PBH_RTOL * s[0]:
            return False
    return True


@dataclass(frozen=True)
class LQRDesign:
    """One health state's LQR.

    Attributes
    ----------
    health : ThrusterHealth
        The health state it was designed for.
    K : (6, 12) ndarray
        Gain on ``[e_b, angles, nu]``, zero in the columns of dropped states
        [N/m, N m/rad, N s/m, N m s/rad].
    regulated : tuple of str
        The design states (of :data:`STATE_NAMES`).
    dropped : tuple of str
        Pose states left out (not stabilisable with these thrusters), in
        :data:`DROP_ORDER`.
    A_d, B_d : ndarray
        The sampled design plant of the regulated states (``B_d`` through ``E(h)``).
    poles : ndarray
        Closed-loop poles ``eig(A_d - B_d K_r)`` of the regulated states [-] (z-plane).
    period : float
        Control period [s].
    E : (6, 6) ndarray
        :func:`effective_input_matrix` of the health state.
    """

    health: ThrusterHealth
    K: NDArray[np.float64]
    regulated: tuple[str, ...]
    dropped: tuple[str, ...]
    A_d: NDArray[np.float64]
    B_d: NDArray[np.float64]
    poles: NDArray[np.complex128]
    period: float
    E: NDArray[np.float64]

    @property
    def max_pole_magnitude(self) -> float:
        """``max |z|`` of the regulated closed loop (< 1: asymptotically stable)."""
        return float(np.abs(self.poles).max())


def design_lqr(vehicle: Vehicle, allocator: Allocator, health: ThrusterHealth,
               period: float, Q: ArrayLike | None = None, R: ArrayLike | None = None,
               model: VehicleModel | None = None) -> LQRDesign:
    """Design the LQR of one health state (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    allocator : Allocator
        The allocator the controller's demand goes through.
    health : ThrusterHealth
        The declared health state.
    period : float
        Control period [s] (ZOH sampling of the design plant).
    Q, R : array_like, optional
        Weights (:func:`check_weights`); Bryson's rule by default.
    model : VehicleModel, optional

    Returns
    -------
    LQRDesign

    Raises
    ------
    ParameterError
        For a weight of the wrong shape or not positive (semi-)definite.
    InputError
        For a period that is not a positive number.
    NotApplicableError
        For a plant that no subset of :data:`DROP_ORDER` makes stabilisable (a vehicle whose
        free dynamics are unstable).
    """
    if not (isinstance(period, int | float) and math.isfinite(period) and period > 0):
        raise InputError(f"LQR control period: expected a positive number of seconds, got "
                         f"{period!r}")
    model = model or VehicleModel(vehicle)
    Qm, Rm = check_weights(Q, R, vehicle, model)
    A, B = hover_model(model)
    E = effective_input_matrix(model, allocator, health)
    sys_d = ct.sample_system(ct.ss(A, B @ E, np.eye(12), np.zeros((12, 6))), period,
                             method="zoh")
    A_d, B_d = np.asarray(sys_d.A), np.asarray(sys_d.B)
    index = {s: i for i, s in enumerate(STATE_NAMES)}
    scale = max(1.0, float(np.abs(A).max()))
    for s in DROP_ORDER:  # dropping is exact only where the dynamics ignore the state
        if np.abs(A[:, index[s]]).max() > 1e-6 * scale:
            raise InputError(f"LQR design: the hover model depends on {s} "
                             f"(column max {np.abs(A[:, index[s]]).max():.3g}); expected "
                             "translation and yaw invariance")
    for dropped in _drop_candidates():
        keep = [i for i, s in enumerate(STATE_NAMES) if s not in dropped]
        Ar, Br = A_d[np.ix_(keep, keep)], B_d[keep]
        if _stabilisable(Ar, Br):
            break
    else:
        raise NotApplicableError(f"LQR design: the vehicle cannot be stabilised with "
                         f"{health.describe(vehicle.thruster_names)} even with "
                         f"{', '.join(DROP_ORDER)} left free")
    Qr = Qm[np.ix_(keep, keep)]
    # A channel E(h) cannot deliver gets a gain of zero in any case; the Riccati equation
    # of ct.dlqr (scipy's solver) handles the rank-deficient B_d E(h).
    Kr, _, poles = ct.dlqr(Ar, Br, Qr, Rm)
    K = np.zeros((6, 12))
    K[:, keep] = np.asarray(Kr)
    return LQRDesign(health=health, K=K, regulated=tuple(STATE_NAMES[i] for i in keep),
                     dropped=tuple(dropped), A_d=Ar, B_d=Br, poles=np.asarray(poles),
                     period=float(period), E=E)


def _drop_candidates() -> list[tuple[str, ...]]:
    """Subsets of :data:`DROP_ORDER`, fewest first, then in its order (lexicographic)."""
    from itertools import combinations

    out: list[tuple[str, ...]] = []
    for k in range(len(DROP_ORDER) + 1):
        out += list(combinations(DROP_ORDER, k))
    return out


class ReconfigurableLQR:
    """The reconfigurable LQR as a :class:`~auvctl.controller.Controller`.

    The closed loop calls :meth:`reconfigure` at the start and whenever the declared
    health changes (:class:`auvctl.controller.Controller`, Notes); each health state's
    design is computed once and kept.

    Parameters
    ----------
    vehicle : Vehicle
    allocator : Allocator
        The allocator of the run (its linear form gives ``E(h)``).
    period : float
        Control period [s], the loop's (``1 / simulation.control_rate``).
    Q, R : array_like, optional
        Weights (:func:`check_weights`).

    Raises
    ------
    ParameterError
        For a bad weight (the message names it).

    Examples
    --------
    >>> import numpy as np
    >>> from auvctl.allocation import make_allocator
    >>> from auvctl.params import load_vehicle
    >>> from auvctl.reconfigurable_lqr import ReconfigurableLQR
    >>> v = load_vehicle("paper-auv")
    >>> lqr = ReconfigurableLQR(v, make_allocator("pinv", v), period=0.1)
    >>> lqr.reset(v, 0.0)
    >>> tau = lqr.force(0.0, np.zeros(6), np.zeros(6), np.array([0.1, 0, 0, 0, 0, 0]))
    >>> bool(tau[0] > 0)   # pushed towards a reference 0.1 m ahead
    True
    """

    def __init__(self, vehicle: Vehicle, allocator: Allocator, period: float,
                 Q: ArrayLike | None = None, R: ArrayLike | None = None) -> None:
        self.vehicle = vehicle
        self.allocator = allocator
        self.period = float(period)
        self._model = VehicleModel(vehicle)
        self.Q, self.R = check_weights(Q, R, vehicle, self._model)
        self._designs: dict[bytes, LQRDesign] = {}
        self._active: LQRDesign | None = None
        #: ``(time [s], design)`` of each reconfiguration of the last run.
        self.history: list[tuple[float, LQRDesign]] = []

    def design(self, health: ThrusterHealth) -> LQRDesign:
        """The design of ``health`` (computed on first use, then kept)."""
        key = health.key()
        if key not in self._designs:
            self._designs[key] = design_lqr(self.vehicle, self.allocator, health,
                                            self.period, self.Q, self.R, self._model)
        return self._designs[key]

    def check_applies(self, health: ThrusterHealth) -> None:
        """Refuse a health state in which the controller cannot act: no design exists, or
        the design leaves both horizontal positions free (the working thrusters give no
        horizontal force, so nothing would keep the vehicle on the path).

        Parameters
        ----------
        health : ThrusterHealth

        Raises
        ------
        NotApplicableError
            Naming the vehicle, the fault set and why.
        """
        where = (f"strategy 'reconfigurable-lqr' does not apply to {self.vehicle.name!r} "
                 f"with {health.describe(self.vehicle.thruster_names)}")
        try:
            d = self.design(health)
        except NotApplicableError as exc:
            raise NotApplicableError(f"{where}: {exc}") from exc
        if "x" in d.dropped and "y" in d.dropped:
            raise NotApplicableError(
                f"{where}: the design on the faulted plant leaves x and y free (no "
                "horizontal position can be regulated with the working thrusters)")

    def reset(self, vehicle: Vehicle, t0: float) -> None:
        """Start a run: the healthy design until :meth:`reconfigure` says otherwise."""
        if vehicle.n_thrusters != self.vehicle.n_thrusters:
            raise InputError(f"ReconfigurableLQR: built for {self.vehicle.n_thrusters} "
                             f"thrusters, the run's vehicle has {vehicle.n_thrusters}")
        self.history = []
        self.reconfigure(t0, ThrusterHealth.healthy(self.vehicle))

    def reconfigure(self, t: float, health: ThrusterHealth) -> None:
        """Switch to the design of the declared ``health`` at time ``t`` [s].

        Raises
        ------
        NotApplicableError
            For a health state the controller cannot act in (:meth:`check_applies`).
        """
        self.check_applies(health)
        d = self.design(health)
        if d is not self._active:
            self._active = d
            self.history.append((float(t), d))

    @property
    def active(self) -> LQRDesign:
        """The design in use."""
        if self._active is None:
            raise InputError("ReconfigurableLQR: reset() has not been called")
        return self._active

    def force(self, t: float, eta: NDArray[np.float64], nu: NDArray[np.float64],
              eta_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """``tau_d = -K [J1^T (p - p_ref), phi, theta - theta_r, psi - psi_r, nu]``
        (:func:`auvctl.controller.state_feedback_law`, which the compiled closed loop runs
        too)."""
        x = np.empty(12)
        x[:6] = np.asarray(eta, dtype=float)
        x[6:] = np.asarray(nu, dtype=float)
        out = np.empty(6)
        state_feedback_law(x, np.ascontiguousarray(eta_ref, dtype=float),
                           np.ascontiguousarray(self.active.K, dtype=float), out)
        return out

    def feedback_gain(self) -> NDArray[np.float64]:
        """The active design's ``K`` (6, 12): the compiled closed loop runs
        :func:`~auvctl.controller.state_feedback_law` with it between health changes."""
        return np.ascontiguousarray(self.active.K, dtype=float)

    def describe(self) -> dict[str, Any]:
        """The designs used in the last run: time, health, dropped states, ``max |z|``."""
        names = self.vehicle.thruster_names
        return {"reconfigurations": [
            {"time_s": t, "health": d.health.describe(names), "dropped": list(d.dropped),
             "max_pole_magnitude": d.max_pole_magnitude} for t, d in self.history]}
