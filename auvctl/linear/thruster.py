"""Linearised thruster: the DC-motor + propeller model about an operating voltage.

The rotor dynamics (paper Eq. 11, :func:`auvctl.thruster.thruster_rhs`)::

    2 pi Jp dn/dt = Km (V - 2 pi Km n) / Ra - Qnn |n| n

have, at the steady operating point ``(V0, n0 = steady_speed(V0))``, the small-signal
model::

    d(dn)/dt = a dn + b dV,     a = -(2 pi Km^2 / Ra + 2 Qnn |n0|) / (2 pi Jp),
                                b = Km / (2 pi Jp Ra),
    dT = c_T dn,                c_T = 2 Tnn |n0|,

a first-order lag from voltage to speed with time constant ``tau = -1/a`` (the same formula as
:func:`auvctl.thruster.time_constant`) and DC gain ``-b/a`` [rps/V]. The thrust map
``T = Tnn |n| n`` is quadratic, so its slope ``c_T`` vanishes at ``n0 = 0``: about rest, a
small voltage step changes the thrust only to second order, ``dT ~ Tnn (g dV)^2``, and the
linear model's V-to-T gain is zero there.

Units: voltage [V], speed [rps], thrust [N], time [s].

References
----------
Rauber et al., Eqs. 7-13 and Table I; docs/model.rst, section 'Thruster'.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ..exceptions import InputError
from ..tables import Table
from ..thruster import (
    ThrusterParams,
    rotor_coefficients,
    steady_speed,
    thrust,
    thruster_rhs,
    time_constant,
)

__all__ = [
    "ThrusterLinearization",
    "check_voltage",
    "thruster_nlsys",
    "linearize_thruster",
    "thruster_time_constant_table",
    "step_info_time_constant",
    "StepComparison",
    "thruster_step_comparison",
    "LN9",
    "LN50",
]

#: A first-order lag rises from 10 % to 90 % in ``tau ln 9``.
LN9 = float(np.log(9.0))
#: A first-order lag enters the 2 % band at ``tau ln 50``.
LN50 = float(np.log(50.0))


def _scalar_params(p: ThrusterParams) -> ThrusterParams:
    if p.size != 1:
        raise InputError(
            f"expected the parameters of one thruster, got {p.size}; "
            "use vehicle.thruster_params.take(i) to pick one"
        )
    return p.take(0) if np.ndim(p.Ra) else p


def check_voltage(V0: float, p: ThrusterParams) -> float:
    """Return ``V0`` as a float after checking it lies in the supply range ``[-V_max, V_max]``.

    Parameters
    ----------
    V0 : float
        Operating voltage [V].
    p : ThrusterParams
        One thruster's parameters.

    Raises
    ------
    InputError
        If ``V0`` is not a finite number or lies outside ``+-V_max``.
    """
    p = _scalar_params(p)
    try:
        V = float(V0)
    except (TypeError, ValueError) as exc:
        raise InputError(f"thruster operating point: expected a voltage [V], got {V0!r}") from exc
    V_max = float(np.squeeze(p.V_max))
    if not np.isfinite(V) or abs(V) > V_max * (1 + 1e-12):
        raise InputError(
            f"thruster operating point V0 = {V:g} V is outside the supply range "
            f"[-{V_max:g}, {V_max:g}] V; choose a voltage within +-{V_max:g} V"
        )
    return V


def thruster_nlsys(p: ThrusterParams, name: str = "thruster") -> ct.NonlinearIOSystem:
    """The nonlinear thruster as a python-control system, state ``n``, input ``V``,
    outputs ``n`` and ``T``.

    Its update function is :func:`auvctl.thruster.thruster_rhs`, the same right-hand side the
    simulator integrates, so :func:`control.linearize` of it is an independent check of the
    analytic linearisation.

    Parameters
    ----------
    p : ThrusterParams
        One thruster's parameters.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
    """
    p = _scalar_params(p)

    def updfcn(t, x, u, params):
        return np.atleast_1d(thruster_rhs(t, x[0], u[0], p))

    def outfcn(t, x, u, params):
        return np.array([x[0], float(thrust(x[0], p))])

    return ct.nlsys(updfcn, outfcn, states=["n"], inputs=["V"], outputs=["n", "T"], name=name)


@dataclass(frozen=True)
class ThrusterLinearization:
    """Small-signal thruster model about an operating voltage.

    Attributes
    ----------
    V0 : float
        Operating voltage [V].
    n0 : float
        Steady propeller speed at ``V0`` [rps].
    T0 : float
        Steady thrust at ``V0`` [N].
    a : float
        ``d(dn/dt)/dn`` [1/s] (negative: stable).
    b : float
        ``d(dn/dt)/dV`` [rps/(s V)].
    c_T : float
        ``dT/dn = 2 Tnn |n0|`` [N/rps].
    sys : control.StateSpace
        ``dV -> [dn, dT]``; input ``V``, outputs ``n`` and ``T``, state ``n``.
    """

    V0: float
    n0: float
    T0: float
    a: float
    b: float
    c_T: float
    sys: ct.StateSpace

    @property
    def time_constant(self) -> float:
        """``tau = -1/a`` [s], from the eigenvalue of the linear model."""
        return -1.0 / self.a

    @property
    def pole(self) -> float:
        """The single eigenvalue ``a`` [1/s]."""
        return self.a

    @property
    def speed_gain(self) -> float:
        """Steady-state ``dn/dV = -b/a`` [rps/V]."""
        return -self.b / self.a

    @property
    def thrust_gain(self) -> float:
        """Steady-state ``dT/dV = c_T dn/dV`` [N/V]; zero at ``V0 = 0``."""
        return self.c_T * self.speed_gain


def linearize_thruster(
    p: ThrusterParams, V0: float, method: str = "analytic"
) -> ThrusterLinearization:
    """Linearise one thruster about the steady state at voltage ``V0``.

    Parameters
    ----------
    p : ThrusterParams
        One thruster's parameters.
    V0 : float
        Operating voltage [V], within ``+-V_max``.
    method : {"analytic", "nlsys"}
        ``analytic`` uses the closed-form derivatives in the module docstring;
        ``nlsys`` applies :func:`control.linearize` (forward differences, step 1e-6) to
        :func:`thruster_nlsys` at the operating point. They agree to about 1e-6 relative.

    Returns
    -------
    ThrusterLinearization

    Raises
    ------
    InputError
        For ``V0`` outside ``+-V_max`` or an unknown method.
    """
    p = _scalar_params(p)
    V0 = check_voltage(V0, p)
    n0 = float(steady_speed(V0, p))
    T0 = float(thrust(n0, p))
    if method == "analytic":
        # dn/dt = a_V V - b_n n - c_n |n| n (Eq. 11): d/dn = -(b_n + 2 c_n |n0|), d/dV = a_V.
        a_V, b_n, c_n = (float(x[0]) for x in rotor_coefficients(p, 1))
        kT, k3 = float(np.squeeze(p.Tnn)), 0.0
        if p.directional:  # the coefficients of n0's direction; thrust slope with Tn3 n^3
            Tnn_rev, Qnn_rev, Tn3, Tn3_rev, _ = (float(x[0]) for x in p.reverse_coefficients(1))
            if n0 < 0:
                c_n *= Qnn_rev / float(np.squeeze(p.Qnn))
                kT, k3 = Tnn_rev, Tn3_rev
            else:
                k3 = Tn3
        a = -(b_n + 2.0 * c_n * abs(n0))
        b = a_V
        c_T = 2.0 * kT * abs(n0) + 3.0 * k3 * n0 * n0
    elif method == "nlsys":
        lin = ct.linearize(thruster_nlsys(p), [n0], [V0])
        a, b, c_T = float(lin.A[0, 0]), float(lin.B[0, 0]), float(lin.C[1, 0])
    else:
        raise InputError(f"linearisation method: expected 'analytic' or 'nlsys', got {method!r}")
    sys = ct.ss([[a]], [[b]], [[1.0], [c_T]], [[0.0], [0.0]],
                states=["n"], inputs=["V"], outputs=["n", "T"],
                name=f"thruster_at_{V0:g}V".replace(".", "p"))
    return ThrusterLinearization(V0=V0, n0=n0, T0=T0, a=a, b=b, c_T=c_T, sys=sys)


def step_info_time_constant(sys: ct.StateSpace | ct.TransferFunction, tau_guess: float,
                            output: int = 0, n_points: int = 20001) -> tuple[float, float]:
    """Time constant of a first-order-like step response from :func:`control.step_info`.

    ``step_info`` reports the 10-90 % rise time and the 2 % settling time; for a first-order
    lag they are ``tau ln 9`` and ``tau ln 50``. It does not interpolate between samples,
    so the step is simulated on ``n_points`` samples over ``10 tau_guess`` (a resolution of
    ``5e-4 tau``), which bounds the error of either estimate to about 0.05 %.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        A stable system whose step response from input 0 to ``output`` is to be measured.
    tau_guess : float
        Rough time constant [s], sets the time grid.
    output : int
        Output index.
    n_points : int
        Number of time samples.

    Returns
    -------
    tau_rise, tau_settle : float
        ``RiseTime / ln 9`` and ``SettlingTime / ln 50`` [s].
    """
    t = np.linspace(0.0, 10.0 * tau_guess, n_points)
    # The SISO channel only: on the full V -> [n, T] model step_info would also normalise
    # the thrust channel by its final value, which is zero at V0 = 0 (division by zero).
    info = ct.step_info(sys[output, 0], timepts=t)
    return float(info["RiseTime"]) / LN9, float(info["SettlingTime"]) / LN50


def thruster_time_constant_table(p: ThrusterParams, voltages: ArrayLike) -> Table:
    """Time constant and gains of the linearised thruster at each operating voltage.

    Columns: operating voltage, speed and thrust; the time constant three ways (analytic
    :func:`auvctl.thruster.time_constant`, the eigenvalue of the python-control linearisation
    of :func:`thruster_nlsys`, and :func:`control.step_info` on the V-to-n channel); the
    steady-state gains dn/dV and dT/dV. ``step_info`` is not applied to the V-to-T channel:
    it is the V-to-n response scaled by ``c_T``, identical in shape, and at ``V0 = 0`` its DC
    gain is zero, where ``step_info``'s normalisation by the final value breaks down.

    Parameters
    ----------
    p : ThrusterParams
        One thruster's parameters.
    voltages : array_like
        Operating voltages [V], each within ``+-V_max``.

    Returns
    -------
    Table
        ``thruster_time_constants``.
    """
    rows = []
    for V0 in np.atleast_1d(np.asarray(voltages, dtype=float)):
        lin = linearize_thruster(p, V0)  # analytic: exact gains (dT/dV = 0 at rest)
        lin_nl = linearize_thruster(p, V0, method="nlsys")  # python-control, for tau_eig
        tau_formula = float(time_constant(lin.n0, _scalar_params(p)))
        tau_rise, tau_settle = step_info_time_constant(lin.sys, tau_formula)
        rows.append((lin.V0, lin.n0, lin.T0, tau_formula, lin_nl.time_constant, tau_rise,
                     tau_settle, lin.speed_gain, lin.thrust_gain))
    return Table(
        name="thruster_time_constants",
        columns=("V0_V", "n0_rps", "T0_N", "tau_formula_s", "tau_eig_s", "tau_rise_s",
                 "tau_settle_s", "dn_dV_rps_per_V", "dT_dV_N_per_V"),
        rows=rows,
        caption="Linearised thruster: time constant and gains against the operating voltage",
        notes=(
            "tau_formula: 2 pi Jp / (2 pi Km^2/Ra + 2 Qnn |n0|) (auvctl.thruster.time_constant).",
            "tau_eig: -1/eigenvalue of control.linearize of the nonlinear model.",
            "tau_rise = RiseTime/ln 9 and tau_settle = SettlingTime/ln 50 from control.step_info "
            "on V -> n (10 tau simulated on 20001 samples).",
            "Gains from the analytic linearisation; dT/dV = 2 Tnn |n0| dn/dV vanishes at "
            "V0 = 0 because the thrust map is quadratic.",
        ),
    )


@dataclass(frozen=True)
class StepComparison:
    """Linear and nonlinear responses to the same small input step about an operating point.

    Attributes
    ----------
    label : str
        What was stepped about where, e.g. ``"thruster V0 = 12 V, dV = -0.1 V"``.
    t : (k,) ndarray
        Time [s].
    step : float
        Step size in the input's unit.
    outputs : tuple of str
        Output names with units, e.g. ``("n [rps]", "T [N]")``.
    nonlinear : (len(outputs), k) ndarray
        Deviation of each output from its operating value, nonlinear model.
    linear : (len(outputs), k) ndarray
        The same, linear model.
    """

    label: str
    t: NDArray[np.float64]
    step: float
    outputs: tuple[str, ...]
    nonlinear: NDArray[np.float64]
    linear: NDArray[np.float64]

    def relative_error(self) -> NDArray[np.float64]:
        """Per output, ``max |linear - nonlinear| / max |nonlinear|`` over the window [-].

        The denominator is the size of the output's response to the step; a value of 0.02
        is the "within 2 % of the step size" criterion.
        """
        size = np.max(np.abs(self.nonlinear), axis=1)
        err = np.max(np.abs(self.linear - self.nonlinear), axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(size > 0, err / np.where(size > 0, size, 1.0), np.inf)


def thruster_step_comparison(
    p: ThrusterParams, V0: float, dV: float = 0.1, duration: float | None = None,
    n_points: int = 801,
) -> StepComparison:
    """Step the voltage by ``dV`` at the steady state of ``V0``: nonlinear vs linear.

    Parameters
    ----------
    p : ThrusterParams
        One thruster's parameters.
    V0 : float
        Operating voltage [V].
    dV : float, default 0.1
        Voltage step [V]; ``V0 + dV`` must stay within ``+-V_max`` (step towards zero at
        the ends of the range).
    duration : float, optional
        Window [s]; default eight time constants.
    n_points : int
        Samples in the window.

    Returns
    -------
    StepComparison
        Outputs ``n [rps]`` and ``T [N]``, as deviations from the operating point.

    Raises
    ------
    InputError
        If ``V0`` or ``V0 + dV`` is outside the supply range.
    """
    p = _scalar_params(p)
    lin = linearize_thruster(p, V0)
    check_voltage(lin.V0 + dV, p)
    if duration is None:
        duration = 8.0 * lin.time_constant
    t = np.linspace(0.0, duration, n_points)
    V1 = lin.V0 + dV
    sol = solve_ivp(lambda _t, n: thruster_rhs(_t, n, V1, p), (0.0, duration), [lin.n0],
                    t_eval=t, rtol=1e-11, atol=1e-12, method="DOP853")
    n_nl = sol.y[0] - lin.n0
    T_nl = thrust(sol.y[0], p) - lin.T0
    resp = ct.forced_response(lin.sys, timepts=t, inputs=np.full_like(t, dV))
    return StepComparison(
        label=f"thruster V0 = {lin.V0:g} V, dV = {dV:+g} V",
        t=t, step=float(dV), outputs=("n [rps]", "T [N]"),
        nonlinear=np.vstack([n_nl, T_nl]), linear=np.asarray(resp.outputs),
    )
