"""Tables and responses of the linearised closed loop: poles, margins, a margin sweep, and
the linear step response compared with the nonlinear one.

Built from a :class:`~auvctl.linear.loop.LoopModel` (:func:`~auvctl.linear.loop.linearize_loop`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import control as ct
import numpy as np

from ..allocation import PseudoInverseAllocator
from ..controller import ControllerGains, control_law
from ..exceptions import InputError
from ..health import ThrusterHealth, split_thrusters
from ..params import Vehicle
from ..tables import Table
from ..thruster import thrust_to_speed
from ..vehicle import DOF_NAMES, VehicleModel
from .loop import CONTROLLED, LoopModel, controlled_channels, linearize_loop
from .thruster import StepComparison
from .vehicle import (
    DOF_LABELS,
    STATE_NAMES,
    STATE_UNITS,
    VehicleOperatingPoint,
)
from .vehicle_modes import clean_pole, match_modes, match_poles, mode_label, modes, participation

__all__ = ["loop_poles_table", "loop_pole_labels", "conjugate_labels", "loop_margins_table",
           "margin_sweep_table",
           "loop_step_comparison"]


def loop_pole_labels(loop: LoopModel, period: float | None = None) -> list[str]:
    """The dominant DOF of each closed-loop pole, in the order of :func:`modes`.

    Continuous control: each pole's own participation factors (:func:`dominant_dofs`).
    Sampled (ZOH at ``period``): each discrete mode is paired one-to-one with the
    continuous mode it came from (:func:`match_modes`, on the participation shares of the
    discrete ``A_d`` and the poles ``ln(z) / period``) and takes that mode's label, so the
    sampled table names the same modes as the continuous one.

    Parameters
    ----------
    loop : LoopModel
    period : float, optional
        Control period [s].

    Returns
    -------
    list of str
    """
    lam_c, shares_c = participation(np.asarray(loop.closed_loop(None).A))
    labels_c = [mode_label(shares_c[:, k], 6) for k in range(len(lam_c))]
    lam = modes(loop.closed_loop(period))[0]
    if period is None:
        return [labels_c[i] for i in match_poles(lam_c, lam)]
    z, shares_d = participation(np.asarray(loop.closed_loop(period).A))
    with np.errstate(divide="ignore"):
        s = np.log(z.astype(complex)) / period
    to_ref = match_modes(lam_c, shares_c, s, shares_d)  # eig order of A_d -> continuous
    return conjugate_labels(lam, [labels_c[to_ref[k]] for k in match_poles(s, lam)])


def conjugate_labels(lam: np.ndarray, labels: list[str]) -> list[str]:
    """Labels with both poles of a complex pair named alike.

    Sampling can join two real modes into a complex pair (on the BlueROV2 at 10 Hz, the
    pitch mode and a thruster lag); the pair's two poles came from different modes, so
    each is named by both: ``"pitch+thrusters"`` (DOFs in the order surge .. yaw, then
    ``thrusters``).

    Parameters
    ----------
    lam : (n,) complex ndarray
        Poles [1/s].
    labels : list of str
        One label per pole.

    Returns
    -------
    list of str
    """
    from .vehicle import DOF_LABELS

    order = {name: k for k, name in enumerate((*DOF_LABELS, "thrusters"))}
    out = list(labels)
    for k in np.flatnonzero(lam.imag > 1e-9):
        j = int(np.argmin(np.abs(lam - np.conj(lam[k]))))
        if out[j] != out[k]:
            parts = set(labels[k].split("+")) | set(labels[j].split("+"))
            out[k] = out[j] = "+".join(sorted(parts, key=lambda p: order.get(p, len(order))))
    return out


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
    labels = loop_pole_labels(loop, period)
    lam, wn, zeta, tau = modes(loop.closed_loop(period))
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
    closed = loop.stability(period)
    for i in CONTROLLED:
        dof = DOF_LABELS[i]
        if i not in active:
            rows.append((dof, DOF_NAMES[i], np.nan, np.nan, np.nan, np.nan, np.nan, np.nan,
                         closed, "no loop: not actuated"))
            continue
        m = loop.margins(i, period)
        pm, delay = _if_not_unstable(closed, m["phase_margin_deg"], m["delay_margin_s"])
        rows.append((dof, DOF_NAMES[i], m["gain_margin"], m["gain_margin_dB"],
                     pm, m["w_gain_crossover_rad_s"],
                     m["w_phase_crossover_rad_s"], delay, closed, ""))
    rate = "continuous control" if period is None else f"ZOH at {period:g} s"
    return Table(
        name=name,
        columns=("dof", "channel", "gain_margin", "gain_margin_dB", "phase_margin_deg",
                 "w_gc_rad_s", "w_pc_rad_s", "delay_margin_s", "closed_loop", "note"),
        rows=rows,
        caption=f"Loop-at-a-time margins at the plant input ({loop.label}; {rate}; "
                f"thruster lag x{loop.lag_scale:g})",
        notes=("gain_margin inf: the phase never reaches -180 deg; below 1 (negative dB): "
               "the loop is unstable at its nominal gain.",
               "delay_margin = phase margin / gain-crossover frequency: the extra pure delay "
               "the loop tolerates.",
               _STABILITY_NOTE),
    )


#: What the ``closed_loop`` column of the margin tables means (one vocabulary).
_STABILITY_NOTE = ("closed_loop: stable (every pole inside the left half-plane, or the unit "
                   "circle when sampled), marginal (some on the boundary: a direction the "
                   "loop leaves open, such as a lost DOF's drift) or unstable; the phase and "
                   "delay margins of an unstable loop are not robustness and are left out "
                   "(—).")


def _if_not_unstable(closed: str, *values: float) -> tuple[float, ...]:
    """``values``, or NaN for each when the closed loop is unstable (no margin to speak of)."""
    return tuple(np.nan if closed == "unstable" else v for v in values)


def margin_sweep_table(
    vehicle: Vehicle, periods: Sequence[float | None], lag_scales: Sequence[float],
    op: VehicleOperatingPoint | None = None, gains: ControllerGains | None = None,
    failed: str | Iterable[str | int] = (), name: str = "margin_sweep",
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
    failed = split_thrusters(failed)
    model = VehicleModel(vehicle)
    rows = []
    for s in lag_scales:
        loop = linearize_loop(vehicle, op, gains, failed, lag_scale=s, model=model)
        for h in periods:
            closed = loop.stability(h)
            for i in controlled_channels(loop):
                m = loop.margins(i, h)
                pm, delay = _if_not_unstable(closed, m["phase_margin_deg"],
                                             m["delay_margin_s"])
                rows.append((0.0 if h is None else float(h), float(s), DOF_LABELS[i],
                             m["gain_margin"], m["gain_margin_dB"], pm,
                             m["w_gain_crossover_rad_s"], delay, closed))
    return Table(
        name=name,
        columns=("period_s", "lag_scale", "dof", "gain_margin", "gain_margin_dB",
                 "phase_margin_deg", "w_gc_rad_s", "delay_margin_s", "closed_loop"),
        rows=rows,
        caption="Margins against the control period (ZOH) and the thruster lag",
        notes=("period_s = 0: continuous-time control.",
               "lag_scale multiplies every thruster time constant (0: no thruster dynamics).",
               _STABILITY_NOTE),
        keys=3,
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
    (:func:`allocation_matrix`) -> the allocators' steady-state voltage map, capped at
    ``+-V_max`` (:meth:`auvctl.allocation.setup.AllocationSetup.voltage`) -> rotor dynamics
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
    # The allocators' one voltage map, capped at +-V_max (the failed thrusters' at 0).
    voltage = PseudoInverseAllocator(vehicle).setup(
        ThrusterHealth.from_failed(vehicle, loop.failed)).voltage
    P = loop.P_alloc
    B = model.B
    v_ned = model.rhs(0.0, op.x, op.tau)[:6]  # drift of the operating trajectory

    def rhs(t, z):
        x, n = z[:12], z[12:]
        ref = loop.eta_ref + v_ned * t
        ref[dof] += step
        T_d = P @ control_law(x[:6], x[6:], ref, gains)
        V = voltage(T_d)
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
