"""The closed loop, linearised: thrusters -> allocation -> vehicle -> the paper's controller.

Blocks, as deviations from an operating point (hover, or a steady cruise held by the
controller):

- **controller** (:func:`auvctl.controller.control_law`, Eqs. 19-20): its Jacobian with
  respect to the state and the reference, by central differences of the very function the
  simulator calls; about hover without active limits it is
  ``tau_d = K_eta (eta_ref - eta) - K_nu nu`` (:func:`auvctl.controller.linear_gains`);
- **allocation**: the pseudo-inverse of ``B`` restricted to the working thrusters (paper
  Eq. 18, :class:`auvctl.allocation.PseudoInverseAllocator`), a linear map while no thrust
  bound is active;
- **thrusters**: the thrust demand becomes a voltage through the steady-state map (paper
  section IV-B), the rotor follows with the lag of :mod:`auvctl.linear.thruster`, and
  ``T = Tnn |n| n``. Linearised about a thruster's operating speed ``n0`` the chain
  ``T_d -> V -> n -> T`` is exactly a first-order lag ``dT = dT_d / (tau(n0) s + 1)``, the
  square root of the inverse map and the square of the thrust map cancelling in the slopes;
  at ``n0 = 0`` the individual slopes are infinite and zero, and the lag is the limit
  ``n0 -> 0`` (``tau(0) = 54.9 ms`` for the paper's thruster);
- **vehicle**: :mod:`auvctl.linear.vehicle`.

Loops are broken one at a time at the plant input (the generalised-force demand of one DOF,
the others closed); margins come from the dense frequency response
(:func:`margins_from_response`, in the conventions of :func:`control.stability_margins`).
Sampling is a zero-order hold on the demand: the plant (thrusters and vehicle) is
discretised with :func:`control.sample_system` (``method="zoh"``) and the controller acts
on the sampled state.

References
----------
Rauber et al., Eqs. 18-20 and section IV-B; Skogestad & Postlethwaite, *Multivariable
Feedback Control*, 2005, section 4.9 (loop-at-a-time margins at the plant input).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from ..allocation import Allocator, PseudoInverseAllocator
from ..controller import ControllerGains, control_law, control_law_detailed
from ..exceptions import InputError
from ..health import ThrusterHealth
from ..params import Vehicle
from ..thruster import thrust_to_speed, thrust_to_voltage, time_constant
from ..vehicle import DOF_NAMES, VehicleModel
from .margins import margins_from_response, siso_response
from .vehicle import (
    STATE_NAMES,
    VehicleOperatingPoint,
    hover_point,
    linearize_vehicle,
    operating_point_from_text,
)

__all__ = [
    "LoopModel",
    "linearize_loop",
    "allocation_matrix",
    "controlled_channels",
    "channel_index",
    "CONTROLLED",
    "PERIOD_RANGE",
    "STABILITY_WORDS",
    "STABILITY_TOL",
    "stability_of",
]

#: The one vocabulary of closed-loop stability, in every table and message: ``"stable"``
#: (every pole in the open left half-plane, or inside the unit circle when sampled),
#: ``"marginal"`` (none outside, some on the boundary: an integrator the loop leaves open,
#: such as the drift of a lost DOF), ``"unstable"`` (some pole outside).
STABILITY_WORDS: tuple[str, str, str] = ("stable", "marginal", "unstable")

#: Distance from the stability boundary within which a pole counts as on it: ``|Re s|``
#: [1/s] for a continuous loop, ``||z| - 1|`` [-] for a sampled one. Round-off moves the
#: exact integrators of a loop that leaves a direction open by about 1e-13; the slowest
#: physical pole of the shipped vehicles is above 0.1 1/s.
STABILITY_TOL = 1e-9


def stability_of(poles: NDArray[np.complex128], discrete: bool = False) -> str:
    """``"stable"``, ``"marginal"`` or ``"unstable"`` (:data:`STABILITY_WORDS`).

    Parameters
    ----------
    poles : (n,) complex ndarray
        Continuous poles ``s`` [1/s], or with ``discrete`` the sampled poles ``z`` [-].
    discrete : bool, default False
        Whether ``poles`` are ``z`` (unit-circle test) rather than ``s``.

    Returns
    -------
    str
    """
    p = np.asarray(poles, dtype=complex)
    if p.size == 0:
        return "stable"
    edge = np.abs(p) - 1.0 if discrete else p.real  # > 0 outside, 0 on the boundary
    if np.any(edge > STABILITY_TOL):
        return "unstable"
    if np.any(np.abs(edge) <= STABILITY_TOL):
        return "marginal"
    return "stable"

#: Generalised-force channels the paper's controller closes (roll is left free).
CONTROLLED = (0, 1, 2, 4, 5)

#: Control periods accepted by the sampled-data (ZOH) analysis [s]. Below 1e-6 s the
#: discrete poles ``z = exp(lambda h)`` of the fastest modes (about 20 1/s) differ from 1 by
#: less than 2e-5 and ``ln(z) / h`` keeps too few digits; above 100 s the slow ones round to
#: ``z = 0`` and their logarithm is infinite.
PERIOD_RANGE: tuple[float, float] = (1e-6, 100.0)


def allocation_matrix(vehicle: Vehicle, health: ThrusterHealth,
                      allocator: Allocator | None = None,
                      tau0: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """The allocation as a matrix ``P`` (m, 6): ``dT = P d tau``.

    Without ``allocator``: read off
    :meth:`auvctl.allocation.PseudoInverseAllocator.unsaturated` (unweighted, Eq. 18, failed
    thrusters' rows zero) by applying it to the six unit demands, so it is the allocator the
    simulator uses, before any clipping. With ``allocator`` (any method, e.g. a scenario's
    QP): its Jacobian at ``tau0`` by central differences of 1 N (N m) on
    :meth:`~auvctl.allocation.Allocator.allocate`. Every method is piecewise linear in the
    demand (linear while the same bounds are active), so the differences are exact up to
    the solver's tolerance when no bound changes within 1 N of ``tau0``.

    Parameters
    ----------
    vehicle : Vehicle
    health : ThrusterHealth
    allocator : Allocator, optional
        The allocator to linearise; the unweighted pseudo-inverse if omitted.
    tau0 : (6,) ndarray, optional
        Operating demand [N, N m] (default zero).

    Returns
    -------
    (m, 6) ndarray
        [N per N or N m].
    """
    if allocator is None:
        alloc = PseudoInverseAllocator(vehicle)
        return np.column_stack([alloc.unsaturated(e, health) for e in np.eye(6)])
    tau0 = np.zeros(6) if tau0 is None else np.asarray(tau0, dtype=float)

    def thrust(tau):
        allocator.reset()  # an allocator with memory answers each demand from a clean state
        return allocator.allocate(tau, health).thrust

    return np.column_stack([(thrust(tau0 + e) - thrust(tau0 - e)) / 2.0 for e in np.eye(6)])


def _jacobian(f, x0: NDArray[np.float64], h: float = 1e-6) -> NDArray[np.float64]:
    cols = []
    for k in range(x0.size):
        dx = np.zeros_like(x0)
        dx[k] = h
        cols.append((f(x0 + dx) - f(x0 - dx)) / (2 * h))
    return np.column_stack(cols)


@dataclass(frozen=True)
class LoopModel:
    """The linearised closed loop about one operating point and health state.

    State ``x_e = [d eta (6), d nu (6), d T_w (k)]``: vehicle deviations, then the thrust of
    each working thruster (absent when the lag is switched off).

    Attributes
    ----------
    vehicle_name : str
    op : VehicleOperatingPoint
    eta_ref : (6,) ndarray
        Reference pose that makes the controller output ``op.tau`` at ``op`` [m, rad].
    gains : ControllerGains
    failed : tuple of str
        Failed thrusters.
    working : (k,) ndarray of int
        0-based indices of the working thrusters.
    thrust0 : (m,) ndarray
        Operating thrust of every thruster [N].
    lag : (k,) ndarray
        Thruster time constant of each working thruster [s] (scaled by ``lag_scale``).
    lag_scale : float
        Multiplier on the physical lag (0: no thruster dynamics).
    A_plant, B_plant : ndarray
        ``d x_e/dt = A_plant x_e + B_plant d tau_d``.
    K_state : (6, n_e) ndarray
        ``d tau_d = K_state x_e + K_ref d eta_ref``.
    K_ref : (6, 6) ndarray
    P_alloc : (m, 6) ndarray
        Allocation matrix (rows of failed thrusters zero).
    state_names : tuple of str
    """

    vehicle_name: str
    op: VehicleOperatingPoint
    eta_ref: NDArray[np.float64]
    gains: ControllerGains
    failed: tuple[str, ...]
    working: NDArray[np.int_]
    thrust0: NDArray[np.float64]
    lag: NDArray[np.float64]
    lag_scale: float
    A_plant: NDArray[np.float64]
    B_plant: NDArray[np.float64]
    K_state: NDArray[np.float64]
    K_ref: NDArray[np.float64]
    P_alloc: NDArray[np.float64]
    state_names: tuple[str, ...] = field(default=())
    #: What :meth:`_discrete` and :meth:`stability` computed, by period: the margins of
    #: every channel at one period share one ZOH sampling (a matrix exponential) and one
    #: eigenvalue problem. The fields above are frozen; a copy made with
    #: :func:`dataclasses.replace` starts with an empty cache.
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def n_states(self) -> int:
        """Number of states of the loop (12 + number of lag states)."""
        return self.A_plant.shape[0]

    @property
    def label(self) -> str:
        """``"hover, no fault"``-style description."""
        faults = "no fault" if not self.failed else "failed " + "+".join(self.failed)
        return f"{self.op.name}, {faults}"

    # -- systems ---------------------------------------------------------------------------
    def plant(self) -> ct.StateSpace:
        """Thrusters + vehicle from the force demand ``tau_d`` (6) to the state ``x_e``."""
        return ct.ss(self.A_plant, self.B_plant, np.eye(self.n_states),
                     np.zeros((self.n_states, 6)), inputs=[f"{d}_d" for d in DOF_NAMES],
                     states=list(self.state_names), outputs=list(self.state_names),
                     name="plant")

    def _discrete(self, period: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if not np.isfinite(period) or not PERIOD_RANGE[0] <= period <= PERIOD_RANGE[1]:
            raise InputError(
                f"control period [s]: expected a positive number in [{PERIOD_RANGE[0]:g}, "
                f"{PERIOD_RANGE[1]:g}] s, got {period!r}")
        key = ("zoh", float(period))
        if key not in self._cache:
            d = ct.sample_system(ct.ss(self.A_plant, self.B_plant, np.eye(self.n_states),
                                       np.zeros((self.n_states, 6))), period, method="zoh")
            A, B = np.array(d.A, dtype=float), np.array(d.B, dtype=float)
            A.flags.writeable = B.flags.writeable = False  # shared by every later call
            self._cache[key] = (A, B)
        return self._cache[key]

    def closed_loop(self, period: float | None = None) -> ct.StateSpace:
        """Closed loop from the reference deviation ``d eta_ref`` (6) to the 12 vehicle
        states; discrete-time with sample time ``period`` [s] if given (ZOH on ``tau_d``).

        Parameters
        ----------
        period : float, optional
            Control period [s]; continuous-time control if omitted.

        Returns
        -------
        control.StateSpace
        """
        n = self.n_states
        C = np.eye(n)[:12]
        if period is None:
            A, B, dt = self.A_plant, self.B_plant, 0
        else:
            (A, B), dt = self._discrete(period), period
        return ct.ss(A + B @ self.K_state, B @ self.K_ref, C, np.zeros((12, 6)), dt,
                     inputs=[f"{s}_ref" for s in STATE_NAMES[:6]],
                     outputs=list(STATE_NAMES), states=list(self.state_names) or None,
                     name="closed_loop")

    def poles(self, period: float | None = None) -> NDArray[np.complex128]:
        """Closed-loop poles [1/s]; with ``period``, the discrete poles mapped back by
        ``s = ln(z) / period`` so they compare with the continuous ones."""
        sys = self.closed_loop(period)
        lam = np.linalg.eigvals(np.asarray(sys.A))
        if period is not None:
            with np.errstate(divide="ignore"):
                lam = np.log(lam.astype(complex)) / period
        return lam

    def stability(self, period: float | None = None) -> str:
        """The closed loop's stability: ``"stable"``, ``"marginal"`` or ``"unstable"``.

        See :func:`stability_of`; with ``period`` the sampled (ZOH) loop's poles ``z``.
        """
        key = ("stability", None if period is None else float(period))
        if key not in self._cache:
            A = np.asarray(self.closed_loop(period).A)
            self._cache[key] = stability_of(np.linalg.eigvals(A), discrete=period is not None)
        return self._cache[key]

    def loop_transfer(self, channel: int | str, period: float | None = None) -> ct.StateSpace:
        """Loop transfer ``L_i`` broken at the plant input of force channel ``channel``.

        The other channels stay closed; the negative-feedback convention is used, so the
        closed loop is ``feedback(L_i, 1)`` and :func:`control.stability_margins` applies.

        Parameters
        ----------
        channel : int or str
            0..5, or the DOF's force name ``"X"`` .. ``"N"`` or its name ``"surge"`` ..
            ``"yaw"``.
        period : float, optional
            Control period [s] (ZOH); continuous if omitted.

        Returns
        -------
        control.StateSpace
            SISO.

        Raises
        ------
        InputError
            If ``channel`` names no DOF.
        """
        channel = channel_index(channel)
        if period is None:
            A, B, dt = self.A_plant, self.B_plant, 0
        else:
            (A, B), dt = self._discrete(period), period
        E = np.eye(6)
        E[channel, channel] = 0.0
        K = self.K_state
        return ct.ss(A + B @ E @ K, B[:, [channel]], -K[[channel], :], [[0.0]], dt,
                     inputs=[f"{DOF_NAMES[channel]}_d"], outputs=[f"{DOF_NAMES[channel]}_c"],
                     states=list(self.state_names) or None, name=f"L_{DOF_NAMES[channel]}")

    def margins(self, channel: int, period: float | None = None) -> dict[str, float]:
        """Gain and phase margin of :meth:`loop_transfer`.

        Parameters
        ----------
        channel : int or str
            Force channel 0..5, ``"X"`` .. ``"N"`` or ``"surge"`` .. ``"yaw"``.
        period : float, optional
            Control period [s].

        Returns
        -------
        dict
            ``gain_margin`` [-] (``inf`` if the phase never crosses -180 deg),
            ``gain_margin_dB``, ``phase_margin_deg``, ``w_gain_crossover_rad_s`` (where
            ``|L| = 1``), ``w_phase_crossover_rad_s``, ``delay_margin_s`` (phase margin over
            gain crossover frequency), ``stability_margin`` (``min |1 + L|``, the distance of
            the Nyquist curve from -1), ``closed_loop_stability`` (:meth:`stability` of the
            whole loop: with ``"unstable"`` the margins say how far the loop is from the
            boundary, not that it is robust).
        """
        L = self.loop_transfer(channel, period)
        w_top = np.pi / period if period is not None else 1e3
        omega = np.logspace(-4, np.log10(w_top), 2000)
        omega[-1] = w_top
        H = siso_response(L, omega)
        gm, pm, wpc, wgc, sm = margins_from_response(omega, H, period is not None)
        delay = np.deg2rad(pm) / wgc if np.isfinite(wgc) and wgc > 0 else np.inf
        return {
            "gain_margin": gm,
            "gain_margin_dB": 20 * np.log10(gm) if gm > 0 else -np.inf,
            "phase_margin_deg": pm,
            "w_gain_crossover_rad_s": wgc,
            "w_phase_crossover_rad_s": wpc,
            "delay_margin_s": float(delay),
            "stability_margin": sm,
            "closed_loop_stability": self.stability(period),
        }


def channel_index(channel: int | str) -> int:
    """0-based index of a force channel given as 0..5, ``"X"`` .. ``"N"`` or a DOF name.

    Parameters
    ----------
    channel : int or str
        ``0`` .. ``5``, ``"X"`` .. ``"N"`` or ``"surge"`` .. ``"yaw"``.

    Returns
    -------
    int

    Raises
    ------
    InputError
        With the accepted names, for anything else.
    """
    from ..config import closest_names
    from .vehicle import DOF_LABELS

    if isinstance(channel, str):
        key = channel.strip()
        if key in DOF_NAMES:
            return DOF_NAMES.index(key)
        if key.lower() in DOF_LABELS:
            return DOF_LABELS.index(key.lower())
        raise InputError(f"channel: expected one of {', '.join(DOF_NAMES)} or "
                         f"{', '.join(DOF_LABELS)}, got {channel!r}"
                         + closest_names(key, [*DOF_NAMES, *DOF_LABELS]))
    if isinstance(channel, bool) or not isinstance(channel, int | np.integer) \
            or not 0 <= int(channel) < 6:
        raise InputError(f"channel: expected 0..5 or a DOF name ({', '.join(DOF_NAMES)}), "
                         f"got {channel!r}")
    return int(channel)


def controlled_channels(loop: LoopModel) -> list[int]:
    """Force channels the controller closes *and* the working thrusters can act on
    (``K`` row nonzero and allocation column nonzero).

    Parameters
    ----------
    loop : LoopModel

    Returns
    -------
    list of int
        Channel indices among 0, 1, 2, 4, 5 (X, Y, Z, M, N).
    """
    out = []
    for i in CONTROLLED:
        if np.any(loop.K_state[i] != 0) and np.any(np.abs(loop.P_alloc[:, i]) > 1e-12):
            out.append(i)
    return out


def _reference_for(op: VehicleOperatingPoint, gains: ControllerGains) -> NDArray[np.float64]:
    """The reference pose that makes the unsaturated law output ``op.tau`` at ``op``."""
    from ..kinematics import rotation_matrix

    R = rotation_matrix(*op.eta[3:])
    v_r = R @ op.tau[:3] / gains.k_v + R @ op.nu[:3]  # Eq. 19 solved for v_r
    w_r = op.tau[4:6] / gains.k_w + op.nu[4:6]        # Eq. 20 solved for w_r
    ref = op.eta.copy()
    ref[:3] += v_r / gains.k_rho
    ref[4:6] += w_r / gains.k_theta
    return ref


def linearize_loop(
    vehicle: Vehicle,
    op: VehicleOperatingPoint | str | None = None,
    gains: ControllerGains | None = None,
    failed: str | Iterable[str | int] = (),
    lag_scale: float = 1.0,
    model: VehicleModel | None = None,
    allocator: Allocator | None = None,
) -> LoopModel:
    """Linearise the closed loop about an operating point for a set of failed thrusters.

    Parameters
    ----------
    vehicle : Vehicle
    op : VehicleOperatingPoint or str, optional
        Default hover at the origin; text as :func:`~auvctl.linear.vehicle.linearize_vehicle`
        takes it (``"u=0.2"``). A cruise must be slow enough for the controller to hold
        it without its velocity limit (``|v_r| < v_max``).
    gains : ControllerGains, optional
        Default: the paper's gains.
    failed : str or iterable of str or int
        Failed thrusters, by name or 1-based number (``"T1,T4"``, ``[1, 4]``).
    lag_scale : float, default 1
        Multiplier on the thruster time constants; 0 removes the thruster dynamics (the
        thrust follows its demand at once).
    model : VehicleModel, optional
    allocator : Allocator, optional
        The allocator, linearised about the operating force (:func:`allocation_matrix`);
        default the unweighted pseudo-inverse (Eq. 18).

    Returns
    -------
    LoopModel

    Raises
    ------
    ParameterError
        For an unknown thruster.
    InputError
        If the working thrusters cannot produce the operating force, a thruster would need
        more than its supply voltage, the controller's limits are active at the operating
        point, or ``lag_scale`` is negative.
    """
    gains = gains or ControllerGains()
    model = model or VehicleModel(vehicle)
    if isinstance(op, str):
        op = operating_point_from_text(vehicle, op, model)
    op = op or hover_point(vehicle)
    health = ThrusterHealth.from_failed(vehicle, failed)
    if not np.isfinite(lag_scale) or not 0 <= lag_scale <= 1e6:
        # 1e6: thrusters a million times slower than modelled are no longer this vehicle.
        raise InputError(f"lag_scale: expected a non-negative number <= 1e6, got {lag_scale!r}")
    names = vehicle.thruster_names
    failed_names = tuple(names[i] for i in np.flatnonzero(health.failed))
    P = allocation_matrix(vehicle, health, allocator, op.tau)
    working = np.flatnonzero(health.working)
    B_w = model.B[:, working]
    if allocator is None:
        T0 = P @ op.tau
    else:
        allocator.reset()
        T0 = allocator.allocate(op.tau, health).thrust
    miss = model.B @ T0 - op.tau
    if np.abs(miss).max() > 1e-6 * max(1.0, np.abs(op.tau).max()):
        raise InputError(
            f"operating point {op.name!r}: the working thrusters "
            f"({', '.join(names[i] for i in working)}) cannot produce the force that holds it "
            f"(tau = {np.round(op.tau, 4).tolist()} N, N m; residual "
            f"{np.round(miss, 4).tolist()})"
        )
    p = vehicle.thruster_params
    V0 = thrust_to_voltage(T0, p)
    V_max = vehicle.V_max
    if np.any(np.abs(V0) > V_max):
        k = int(np.argmax(np.abs(V0) / V_max))
        raise InputError(
            f"operating point {op.name!r}: thruster {names[k]} would need {V0[k]:.3g} V, "
            f"beyond its +-{V_max[k]:g} V supply"
        )
    # Controller: reference that holds the operating point, limits inactive there.
    ref = _reference_for(op, gains)
    out = control_law_detailed(op.eta, op.nu, ref, gains)
    if out.velocity_limited or np.any(out.rate_limited):
        need_v = gains.k_rho * float(np.linalg.norm(ref[:3] - op.eta[:3]))
        need_w = gains.k_theta * float(np.abs(ref[4:6] - op.eta[4:6]).max())
        raise InputError(
            f"operating point {op.name!r}: the controller cannot hold it unsaturated; it "
            f"needs a desired speed |v_r| = {need_v:.3g} m/s (limit v_max = {gains.v_max:g} "
            f"m/s) and a desired rate {need_w:.3g} rad/s (limit w_max = {gains.w_max:g} "
            "rad/s). Choose a slower cruise or a level attitude"
        )
    x0 = op.x

    def law_x(x):
        return control_law(x[:6], x[6:], ref, gains)

    def law_r(r):
        return control_law(op.eta, op.nu, r, gains)

    K_x = _jacobian(law_x, x0)
    K_r = _jacobian(law_r, ref)
    # Thruster lag at each working thruster's operating speed.
    n0 = thrust_to_speed(T0, p)
    tau_all = np.broadcast_to(time_constant(n0, p), (vehicle.n_thrusters,))
    lag = lag_scale * tau_all[working]
    lin = linearize_vehicle(vehicle, op, model)
    A_v, B_v = lin.A_analytic, lin.B_analytic
    k = working.size
    P_w = P[working]
    if lag_scale > 0:
        n = 12 + k
        A = np.zeros((n, n))
        A[:12, :12] = A_v
        A[:12, 12:] = B_v @ B_w
        A[12:, 12:] = -np.diag(1.0 / lag)
        B = np.zeros((n, 6))
        B[12:, :] = np.diag(1.0 / lag) @ P_w
        state_names = STATE_NAMES + tuple(f"T{i + 1}" if names[i] == f"T{i + 1}"
                                          else names[i] for i in working)
    else:
        n = 12
        A = A_v.copy()
        B = B_v @ B_w @ P_w
        state_names = STATE_NAMES
    K_state = np.zeros((6, n))
    K_state[:, :12] = K_x
    return LoopModel(
        vehicle_name=vehicle.name, op=op, eta_ref=ref, gains=gains, failed=failed_names,
        working=working, thrust0=T0, lag=lag, lag_scale=float(lag_scale), A_plant=A,
        B_plant=B, K_state=K_state, K_ref=K_r, P_alloc=P, state_names=tuple(state_names),
    )
