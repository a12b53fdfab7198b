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

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import control as ct
import numpy as np
from numpy.typing import NDArray

from ..allocation import Allocator, PseudoInverseAllocator
from ..controller import ControllerGains, control_law, control_law_detailed
from ..exceptions import InputError
from ..health import ThrusterHealth
from ..params import Vehicle
from ..tables import Table
from ..thruster import thrust_to_speed, thrust_to_voltage, time_constant
from ..vehicle import DOF_NAMES, VehicleModel
from .thruster import StepComparison
from .vehicle import (
    DOF_LABELS,
    STATE_NAMES,
    STATE_UNITS,
    VehicleOperatingPoint,
    hover_point,
    linearize_vehicle,
)
from .vehicle_modes import clean_pole, dominant_dofs, match_poles, modes

__all__ = [
    "LoopModel",
    "linearize_loop",
    "allocation_matrix",
    "controlled_channels",
    "loop_poles_table",
    "loop_margins_table",
    "margin_sweep_table",
    "margins_from_response",
    "siso_response",
]

#: Generalised-force channels the paper's controller closes (roll is left free).
_CONTROLLED = (0, 1, 2, 4, 5)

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
        d = ct.sample_system(ct.ss(self.A_plant, self.B_plant, np.eye(self.n_states),
                                   np.zeros((self.n_states, 6))), period, method="zoh")
        return np.asarray(d.A), np.asarray(d.B)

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

    def loop_transfer(self, channel: int, period: float | None = None) -> ct.StateSpace:
        """Loop transfer ``L_i`` broken at the plant input of force channel ``channel``.

        The other channels stay closed; the negative-feedback convention is used, so the
        closed loop is ``feedback(L_i, 1)`` and :func:`control.stability_margins` applies.

        Parameters
        ----------
        channel : int
            0..5 for X, Y, Z, K, M, N.
        period : float, optional
            Control period [s] (ZOH); continuous if omitted.

        Returns
        -------
        control.StateSpace
            SISO.
        """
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
        channel : int
            Force channel 0..5.
        period : float, optional
            Control period [s].

        Returns
        -------
        dict
            ``gain_margin`` [-] (``inf`` if the phase never crosses -180 deg),
            ``gain_margin_dB``, ``phase_margin_deg``, ``w_gain_crossover_rad_s`` (where
            ``|L| = 1``), ``w_phase_crossover_rad_s``, ``delay_margin_s`` (phase margin over
            gain crossover frequency), ``stability_margin`` (``min |1 + L|``, the distance of
            the Nyquist curve from -1).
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
        }


def siso_response(sys: ct.StateSpace, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Frequency response of a SISO state-space system, ``C (zI - A)^-1 B + D``.

    The same quantity as :func:`control.frequency_response`, computed by one batched
    linear solve over all frequencies (about ten times faster for the 2000-point grids of
    the margin sweeps). ``z = j omega`` in continuous time, ``exp(j omega dt)`` when sampled.

    Parameters
    ----------
    sys : control.StateSpace
        SISO system.
    omega : (k,) ndarray
        Frequencies [rad/s].

    Returns
    -------
    (k,) ndarray
        Complex response.
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    z = np.exp(1j * omega * sys.dt) if sys.isdtime(strict=True) else 1j * omega
    n = A.shape[0]
    M = z[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (z.size, n, 1)))
    return (C @ X)[:, 0, 0] + D[0, 0]


def margins_from_response(
    omega: NDArray[np.float64], H: NDArray[np.complex128], nyquist_end: bool = False
) -> tuple[float, float, float, float, float]:
    """Gain and phase margins from a sampled frequency response of a loop transfer ``L``.

    Crossings are located between grid points by linear interpolation of ``L``: gain
    crossover where ``|L|`` passes 1 (interpolated in ``log |L|``), phase crossover where
    ``Im L`` changes sign with ``Re L < 0``. The conventions are python-control's
    (:func:`control.stability_margins`): at each gain crossover the phase margin is
    ``(angle(L) mod 360) - 180`` deg and the one smallest in magnitude is reported; of the
    phase crossovers, the gain margin ``1/|L|`` closest to 1 (smallest ``|log|``). For a
    sampled loop ``L`` is real at the Nyquist
    frequency, so with ``nyquist_end`` the last point counts as a phase crossover if
    ``Re L < 0`` there; a grid that merely ends near it would make the gain margin flip
    between finite and infinite. (python-control's default ``"poly"`` method solves
    high-order polynomial equations and was unreliable for these 18-state sampled loops:
    it reported a phase margin of 11 deg where the frequency response shows 66 deg.)

    :func:`control.stability_margins` given the same data as :func:`control.frd` agrees
    with this function where the crossings lie inside the grid (on the paper's loops,
    continuous and at 10 Hz: within 4e-4 deg and 3.3e-5 relative), but it never counts
    the Nyquist end as a phase crossover: at a 0.3 s period, where the loops' phase
    reaches -180 deg exactly at the Nyquist frequency, it reports an infinite gain margin
    where the closed loop goes unstable at a gain of 4.6 (and a stability margin that
    ignores the end point). That is why this function is kept; both facts are tested in
    ``tests/test_linear_loop.py``.

    Parameters
    ----------
    omega : (k,) ndarray
        Increasing frequencies [rad/s].
    H : (k,) ndarray
        ``L(j omega)`` (or ``L(exp(j omega dt))``).
    nyquist_end : bool
        Whether ``omega[-1]`` is the Nyquist frequency of a sampled loop.

    Returns
    -------
    gm : float
        Gain margin [-], ``inf`` without a phase crossover.
    pm : float
        Phase margin [deg], ``inf`` without a gain crossover.
    w_pc, w_gc : float
        Phase- and gain-crossover frequencies [rad/s] (``nan`` when absent).
    sm : float
        Stability margin ``min |1 + L|`` over the grid [-].
    """
    mag = np.abs(H)
    gm, w_pc = np.inf, np.nan
    im, re = H.imag, H.real
    for k in np.flatnonzero((im[:-1] * im[1:] <= 0) & ((im[:-1] != 0) | (im[1:] != 0))):
        t = im[k] / (im[k] - im[k + 1])
        r = re[k] + t * (re[k + 1] - re[k])
        if r < 0 and abs(np.log(-1.0 / r)) < abs(np.log(gm)):
            gm, w_pc = -1.0 / r, omega[k] + t * (omega[k + 1] - omega[k])
    if nyquist_end and re[-1] < 0 and abs(np.log(-1.0 / re[-1])) < abs(np.log(gm)):
        gm, w_pc = -1.0 / re[-1], omega[-1]
    pm, w_gc = np.inf, np.nan
    lm = np.log(np.maximum(mag, 1e-300))
    for k in np.flatnonzero(lm[:-1] * lm[1:] <= 0):
        if lm[k] == lm[k + 1]:
            continue
        t = lm[k] / (lm[k] - lm[k + 1])
        Hc = H[k] + t * (H[k + 1] - H[k])
        p = np.remainder(np.degrees(np.angle(Hc)), 360.0) - 180.0
        if abs(p) < abs(pm):
            pm, w_gc = p, omega[k] + t * (omega[k + 1] - omega[k])
    return float(gm), float(pm), float(w_pc), float(w_gc), float(np.min(np.abs(1.0 + H)))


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
    for i in _CONTROLLED:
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
    op: VehicleOperatingPoint | None = None,
    gains: ControllerGains | None = None,
    failed: Iterable[str | int] = (),
    lag_scale: float = 1.0,
    model: VehicleModel | None = None,
    allocator: Allocator | None = None,
) -> LoopModel:
    """Linearise the closed loop about an operating point for a set of failed thrusters.

    Parameters
    ----------
    vehicle : Vehicle
    op : VehicleOperatingPoint, optional
        Default hover at the origin. A cruise must be slow enough for the controller to hold
        it without its velocity limit (``|v_r| < v_max``).
    gains : ControllerGains, optional
        Default: the paper's gains.
    failed : iterable of str or int
        Failed thrusters, by name or 1-based number.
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
    op = op or hover_point(vehicle)
    health = ThrusterHealth.from_failed(vehicle, list(failed))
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
    V_max = np.broadcast_to(np.asarray(p.V_max, float), V0.shape)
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


def loop_poles_table(loop: LoopModel, period: float | None = None,
                     name: str = "loop_poles") -> Table:
    """Closed-loop poles with natural frequency, damping, time constant and dominant DOF.

    Parameters
    ----------
    loop : LoopModel
    period : float, optional
        Control period [s]: discrete poles mapped to ``s = ln(z)/period``.
    name : str
        Table name.

    Returns
    -------
    Table
    """
    lam_c, labels_c = dominant_dofs(np.asarray(loop.closed_loop(None).A))
    lam, wn, zeta, tau = modes(loop.closed_loop(period))
    if period is None:
        labels = [labels_c[i] for i in match_poles(lam_c, lam)]
    else:
        # Each discrete pole takes the label of the continuous one it moved from (nearest
        # neighbour: sampling moves the poles, so a one-to-one match is not meaningful).
        labels = [labels_c[int(np.argmin(np.abs(lam_c - z)))] for z in lam]
    idx = np.lexsort((lam.imag, -lam.real))
    rows = []
    for k in idx:
        if lam[k].imag < -1e-9:
            continue
        rows.append((clean_pole(lam[k]), wn[k], zeta[k], tau[k], labels[k]))
    rate = "continuous control" if period is None else f"ZOH at {period:g} s"
    return Table(
        name=name, columns=("pole_1_s", "omega_n_rad_s", "zeta", "tau_s", "dof"), rows=rows,
        caption=f"Closed-loop poles ({loop.label}; {rate}; thruster lag x{loop.lag_scale:g})",
        notes=("tau = -1/Re(pole); dof by participation factor ('thrusters': lag states).",
               "One row per complex pair."),
    )


def loop_margins_table(loop: LoopModel, period: float | None = None,
                       name: str = "loop_margins") -> Table:
    """Margins of each loop broken at the plant input, the others closed.

    Parameters
    ----------
    loop : LoopModel
    period : float, optional
        Control period [s] (ZOH).
    name : str

    Returns
    -------
    Table
        One row per controlled force channel (X, Y, Z, M, N); a channel the working
        thrusters cannot act on has no loop and is listed with empty margins.
    """
    rows = []
    active = controlled_channels(loop)
    for i in _CONTROLLED:
        dof = DOF_LABELS[i]
        if i not in active:
            rows.append((dof, DOF_NAMES[i], np.nan, np.nan, np.nan, np.nan, np.nan, np.nan,
                         "no loop: not actuated"))
            continue
        m = loop.margins(i, period)
        rows.append((dof, DOF_NAMES[i], m["gain_margin"], m["gain_margin_dB"],
                     m["phase_margin_deg"], m["w_gain_crossover_rad_s"],
                     m["w_phase_crossover_rad_s"], m["delay_margin_s"], ""))
    rate = "continuous control" if period is None else f"ZOH at {period:g} s"
    return Table(
        name=name,
        columns=("dof", "channel", "gain_margin", "gain_margin_dB", "phase_margin_deg",
                 "w_gc_rad_s", "w_pc_rad_s", "delay_margin_s", "note"),
        rows=rows,
        caption=f"Loop-at-a-time margins at the plant input ({loop.label}; {rate}; "
                f"thruster lag x{loop.lag_scale:g})",
        notes=("gain_margin inf: the phase never reaches -180 deg.",
               "delay_margin = phase margin / gain-crossover frequency: the extra pure delay "
               "the loop tolerates."),
    )


def margin_sweep_table(
    vehicle: Vehicle, periods: Sequence[float | None], lag_scales: Sequence[float],
    op: VehicleOperatingPoint | None = None, gains: ControllerGains | None = None,
    failed: Iterable[str | int] = (), name: str = "margin_sweep",
) -> Table:
    """Margins of every controlled loop against the control period and the thruster lag.

    Parameters
    ----------
    vehicle : Vehicle
    periods : sequence of float or None
        Control periods [s]; ``None`` is continuous control.
    lag_scales : sequence of float
        Multipliers on the thruster time constants (0: none, 1: the model's).
    op, gains, failed
        As :func:`linearize_loop`.
    name : str

    Returns
    -------
    Table
        Columns ``period_s`` (0 for continuous), ``lag_scale``, ``dof``, margins.
    """
    failed = list(failed)
    model = VehicleModel(vehicle)
    rows = []
    for s in lag_scales:
        loop = linearize_loop(vehicle, op, gains, failed, lag_scale=s, model=model)
        for h in periods:
            stable = bool(np.all(np.abs(np.linalg.eigvals(np.asarray(
                loop.closed_loop(h).A))) < 1.0) if h is not None else np.all(
                loop.poles().real < 1e-9))
            for i in controlled_channels(loop):
                m = loop.margins(i, h)
                rows.append((0.0 if h is None else float(h), float(s), DOF_LABELS[i],
                             m["gain_margin"], m["gain_margin_dB"], m["phase_margin_deg"],
                             m["w_gain_crossover_rad_s"], m["delay_margin_s"], stable))
    return Table(
        name=name,
        columns=("period_s", "lag_scale", "dof", "gain_margin", "gain_margin_dB",
                 "phase_margin_deg", "w_gc_rad_s", "delay_margin_s", "closed_loop_stable"),
        rows=rows,
        caption="Margins against the control period (ZOH) and the thruster lag",
        notes=("period_s = 0: continuous-time control.",
               "lag_scale multiplies every thruster time constant (0: no thruster dynamics).",
               "closed_loop_stable: all closed-loop poles in the open left half-plane (unit "
               "disc when sampled); the position and heading integrators are closed by the "
               "controller, so a marginal pole counts as unstable."),
    )


def loop_step_comparison(
    vehicle: Vehicle,
    dof: int,
    step: float,
    duration: float = 20.0,
    op: VehicleOperatingPoint | None = None,
    gains: ControllerGains | None = None,
    failed: Iterable[str | int] = (),
    n_points: int = 401,
    model: VehicleModel | None = None,
) -> StepComparison:
    """Step one reference coordinate: nonlinear closed loop against the linearised one.

    The nonlinear loop is assembled from the library's own blocks, in continuous time:
    :func:`auvctl.controller.control_law` -> pseudo-inverse allocation
    (:func:`allocation_matrix`) -> steady-state voltage map
    (:func:`auvctl.thruster.thrust_to_voltage`) saturated at ``+-V_max`` -> rotor dynamics
    (:func:`auvctl.thruster.thruster_rhs`) -> ``T = Tnn |n| n`` -> ``tau = B T`` ->
    :meth:`auvctl.vehicle.VehicleModel.rhs`; integrated with
    :func:`scipy.integrate.solve_ivp` (LSODA, rtol 1e-9). The linear loop is
    :meth:`LoopModel.closed_loop`.

    Parameters
    ----------
    vehicle : Vehicle
    dof : int
        Reference coordinate stepped: 0..5 for x, y, z, phi (ignored by the law), theta, psi.
    step : float
        Step size [m or rad].
    duration : float, default 20
        Window [s].
    op : VehicleOperatingPoint, optional
        Default hover.
    gains : ControllerGains, optional
    failed : iterable of str or int
        Failed thrusters.
    n_points : int
        Samples.
    model : VehicleModel, optional

    Returns
    -------
    StepComparison
        Outputs: the six pose deviations and the six velocity deviations.
    """
    from scipy.integrate import solve_ivp

    from ..thruster import thrust, thruster_rhs

    if not 0 <= int(dof) < 6:
        raise InputError(f"dof: expected 0..5 (x, y, z, phi, theta, psi), got {dof!r}")
    model = model or VehicleModel(vehicle)
    gains = gains or ControllerGains()
    loop = linearize_loop(vehicle, op, gains, failed, model=model)
    op = loop.op
    p = vehicle.thruster_params
    V_max = np.broadcast_to(np.asarray(p.V_max, float), (vehicle.n_thrusters,))
    P = loop.P_alloc
    B = model.B
    v_ned = model.rhs(0.0, op.x, op.tau)[:6]  # drift of the operating trajectory

    def rhs(t, z):
        x, n = z[:12], z[12:]
        ref = loop.eta_ref + v_ned * t
        ref[dof] += step
        T_d = P @ control_law(x[:6], x[6:], ref, gains)
        V = np.clip(thrust_to_voltage(T_d, p), -V_max, V_max)
        n_dot = thruster_rhs(t, n, V, p)
        return np.concatenate([model.rhs(t, x, B @ thrust(n, p)), n_dot])

    n0 = thrust_to_speed(loop.thrust0, p)
    t = np.linspace(0.0, float(duration), n_points)
    sol = solve_ivp(rhs, (0.0, t[-1]), np.concatenate([op.x, n0]), t_eval=t, method="LSODA",
                    rtol=1e-9, atol=1e-11)
    x_op = op.x[None, :] + np.outer(t, v_ned if v_ned.size == 12 else np.concatenate(
        [v_ned, np.zeros(6)]))
    dx_nl = sol.y[:12].T - x_op
    R = np.zeros((6, t.size))
    R[dof] = step
    dx_lin = np.asarray(ct.forced_response(loop.closed_loop(), timepts=t, inputs=R).outputs).T
    names = tuple(f"{s} [{u}]" for s, u in zip(STATE_NAMES, STATE_UNITS, strict=True))
    return StepComparison(
        label=f"closed loop ({loop.label}): reference step {STATE_NAMES[dof]} {step:+g}",
        t=t, step=float(step), outputs=names, nonlinear=dx_nl.T, linear=dx_lin.T,
    )


__all__ += ["loop_step_comparison"]
