"""Thruster rotor physics: the DC-motor + propeller model (docs/model.rst; paper Eqs. 4-13).

This module is the one place where the rotor equations are written: armature current,
the driver's current limit, torques, thrust, power, the rotor right-hand side, its
steady-state maps and bounds, its coefficients under a fault condition, and its solution
over an interval of held voltage (exact, :func:`rotor_speed_zoh`; or by RK4,
:func:`rotor_step`).

Each equation is written once, compiled, in coefficient form in :mod:`auvctl.rotor`
(which the compiled closed loop calls); the functions here take a :class:`ThrusterParams`
and are the vectorised API over them.

Every function is vectorised over thrusters: the parameters in :class:`ThrusterParams` may be
scalars or ``(m,)`` arrays, and ``n`` and ``V`` broadcast against them. Units: propeller speed
``n`` in revolutions per second [rps], voltage ``V`` in volts [V], thrust in newtons [N],
torque in newton metres [N m], current in amperes [A], power in watts [W].

Model, with armature inductance neglected and the advance speed of the water neglected
(``sigma = 0``):

- thrust ``T = Tnn |n| n`` (Eq. 7) and propeller torque ``Q = Qnn |n| n`` (Eq. 8);
- armature current ``i_a = (V - 2 pi Km n) / Ra`` (Eq. 10), motor torque ``Tm = Km i_a`` (Eq. 12);
- rotor dynamics ``2 pi Jp dn/dt = Tm - Q`` (Eq. 11), i.e. ``dn/dt = a V - b n - c |n| n``
  with the coefficients of :func:`rotor_coefficients`.

References
----------
Rauber, dos Santos, Chiella, Motta, "A Strategy for Thruster Fault-Tolerant Control applied to
an AUV", Eqs. 4-13 and Table I. Healey et al. (1995); Whitcomb & Yoerger (1995).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._jit import python
from .exceptions import InputError, ParameterError
from .rotor import (
    armature_current_coef,
    directional_law,
    driver_voltage_coef,
    rotor_rk4,
    rotor_speed_grid,
    signed_square,
    speed_for_thrust_coef,
    speed_for_thrust_dir,
    steady_voltage_coef,
)
from .thruster_params import ThrusterParams, per_thruster

__all__ = [
    "ThrusterParams",
    "thruster_rhs",
    "armature_current",
    "current_limited_voltage",
    "motor_torque",
    "thrust",
    "propeller_torque",
    "electrical_power",
    "steady_speed",
    "steady_voltage",
    "thrust_to_speed",
    "thrust_to_voltage",
    "voltage_to_thrust",
    "thrust_bounds",
    "time_constant",
    "rotor_coefficients",
    "rotor_speed_zoh",
    "rotor_step",
    "voltage_coefficients",
    "voltage_coefficient_rev",
    "friction_torque",
    "per_thruster",
    "TWO_PI",
]

def _given(value: ArrayLike | None, default: ArrayLike) -> ArrayLike:
    return default if value is None else value


#: ``2 pi`` [rad/rev]: speeds are in rev/s, the motor equations in rad/s.
TWO_PI = 2.0 * np.pi



def armature_current(n: ArrayLike, V: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Armature current ``i_a = (V - 2 pi Km n) / Ra`` (Eq. 10) [A].

    Parameters
    ----------
    n : float or (m,) array_like
        Propeller speed [rps].
    V : float or (m,) array_like
        Armature voltage [V].
    p : ThrusterParams
        Thruster parameters.
    """
    return python(armature_current_coef)(np.asarray(n, dtype=float), np.asarray(V, dtype=float),
                                         TWO_PI * p.Km, p.Ra)


def current_limited_voltage(n: ArrayLike, V: ArrayLike, p: ThrusterParams,
                            I_max: ArrayLike | None = None) -> NDArray[np.float64]:
    """Voltage a current-limiting driver applies so that ``|i_a| <= I_max`` [V].

    The paper's driver has no current limit (``I_max = None`` and ``p.I_max = None``: ``V``
    is returned unchanged). With one, the driver lowers the magnitude of its output so that
    the armature current of Eq. 10 stays within the limit (:func:`driver_voltage_coef`):
    ``V_out = clip(V, 2 pi Km n - Ra I_max, 2 pi Km n + Ra I_max)``. It only ever reduces
    ``|V|`` toward the back-EMF, so at a voltage reversal the current, which Eq. 10 would put
    at about ``-2 V_max / Ra``, is held at ``-I_max`` while the rotor slows.

    Parameters
    ----------
    n : (m,) array_like
        Propeller speeds [rps].
    V : (m,) array_like
        Demanded voltages, already within ``+-V_max`` [V].
    p : ThrusterParams
        Thruster parameters.
    I_max : float or (m,) array_like, optional
        Current limit [A], positive (``inf``: none); by default the driver's, ``p.I_max``
        (``None``: no limit, the paper's model).

    Returns
    -------
    (m,) ndarray
        Applied voltages [V].

    Raises
    ------
    ParameterError
        For a limit that is not positive and finite.
    """
    V = np.asarray(V, dtype=float)
    if I_max is None:
        I_max = p.I_max
    if I_max is None:
        return V
    I_max = np.asarray(I_max, dtype=float)
    if np.any(np.isnan(I_max)) or np.any(I_max <= 0):
        raise ParameterError(
            f"current limit I_max: expected positive values [A] (inf for none), got "
            f"{I_max.tolist()}")
    return python(driver_voltage_coef)(np.asarray(n, dtype=float), V, TWO_PI * p.Km, p.Ra,
                                       I_max)


def motor_torque(n: ArrayLike, V: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Motor torque ``Tm = Km i_a`` (Eq. 12) [N m].

    Parameters
    ----------
    n : float or (m,) array_like
        Propeller speed [rps].
    V : float or (m,) array_like
        Armature voltage [V].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Motor torque [N m].
    """
    return p.Km * armature_current(n, V, p)


def thrust(n: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Propeller thrust ``T = Tnn |n| n`` (Eq. 7) [N] for speed ``n`` [rps].

    Parameters
    ----------
    n : float or (m,) array_like
        Propeller speed [rps].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Thrust [N].
    """
    if p.directional:
        return python(directional_law)(np.asarray(n, dtype=float), p.Tnn, _given(p.Tnn_rev, p.Tnn),
                                       _given(p.Tn3, 0.0), _given(p.Tn3_rev, 0.0))
    return python(signed_square)(np.asarray(n, dtype=float), p.Tnn)


def propeller_torque(n: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Propeller load torque ``Q = Qnn |n| n`` (Eq. 8) [N m] for speed ``n`` [rps].

    Parameters
    ----------
    n : float or (m,) array_like
        Propeller speed [rps].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Load torque [N m].
    """
    if p.Qnn_rev is not None:
        return python(directional_law)(np.asarray(n, dtype=float), p.Qnn, p.Qnn_rev, 0.0, 0.0)
    return python(signed_square)(np.asarray(n, dtype=float), p.Qnn)


def friction_torque(n: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Viscous friction torque of the motor ``2 pi B_visc n`` [N m] (0 without
    ``B_visc``) for speed ``n`` [rps].

    Parameters
    ----------
    n : float or (m,) array_like
        Propeller speed [rps].
    p : ThrusterParams
        Thruster parameters.
    """
    n = np.asarray(n, dtype=float)
    if p.B_visc is None:
        return np.zeros_like(n)
    return TWO_PI * p.B_visc * n


def electrical_power(n: ArrayLike, V: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Electrical power drawn from the supply, ``V i_a`` [W] (negative when regenerating).

    Parameters
    ----------
    n : float or (m,) array_like
        Propeller speed [rps].
    V : float or (m,) array_like
        Armature voltage [V].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Power [W].
    """
    return np.asarray(V, dtype=float) * armature_current(n, V, p)


def thruster_rhs(t: float, n: ArrayLike, V: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Right-hand side of the rotor dynamics, ``dn/dt`` [rps/s] (Eq. 11).

    ``2 pi Jp dn/dt = Km (V - 2 pi Km n) / Ra - Qnn |n| n``. Pure: no saturation is applied
    here; the caller saturates ``V`` (see :func:`numpy.clip` with ``p.V_max``).

    Parameters
    ----------
    t : float
        Time [s] (unused; kept for the ``f(t, x, u)`` signature shared with scipy and
        python-control).
    n : (m,) array_like
        Propeller speeds [rps].
    V : (m,) array_like
        Armature voltages [V].
    p : ThrusterParams
        Thruster parameters.

    Returns
    -------
    (m,) ndarray
        ``dn/dt`` [rps/s].
    """
    if p.B_visc is not None:
        return ((motor_torque(n, V, p) - propeller_torque(n, p) - friction_torque(n, p))
                / (TWO_PI * p.Jp))
    return (motor_torque(n, V, p) - propeller_torque(n, p)) / (TWO_PI * p.Jp)


def steady_voltage(n: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Voltage that holds speed ``n`` [rps] in steady state, Eq. 13 with ``dn/dt = 0`` [V].

    ``V = 2 pi Km n + (Ra / Km) Qnn |n| n`` (:func:`steady_voltage_coef` with the
    coefficients of :func:`voltage_coefficients`).

    Parameters
    ----------
    n : float or (m,) array_like
        Propeller speed [rps].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Voltage [V].
    """
    n = np.asarray(n, dtype=float)
    k1, k2 = voltage_coefficients(p)
    if p.directional:
        k2 = np.where(n >= 0, k2, voltage_coefficient_rev(p))
    return python(steady_voltage_coef)(n, k1, k2)


def voltage_coefficients(p: ThrusterParams) -> tuple[ArrayLike, ArrayLike]:
    """Coefficients ``k1 = 2 pi Km`` [V/rps] and ``k2 = Ra Qnn / Km`` [V/rps^2] of the
    steady-state voltage ``V = k1 n + k2 |n| n`` (:func:`steady_voltage_coef`).

    Parameters
    ----------
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    k1, k2 : float or (m,) ndarray
    """
    if p.B_visc is not None:  # viscous friction adds Ra (2 pi B n) / Km to the voltage
        return TWO_PI * p.Km + TWO_PI * p.B_visc * p.Ra / p.Km, p.Ra * p.Qnn / p.Km
    return TWO_PI * p.Km, p.Ra * p.Qnn / p.Km


def voltage_coefficient_rev(p: ThrusterParams) -> ArrayLike:
    """``k2`` of :func:`voltage_coefficients` in reverse, ``Ra Qnn_rev / Km`` [V/rps^2]
    (``k2`` itself without ``Qnn_rev``).

    Parameters
    ----------
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).
    """
    return p.Ra * _given(p.Qnn_rev, p.Qnn) / p.Km


def steady_speed(V: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Steady-state propeller speed for voltage ``V`` [V], the inverse of
    :func:`steady_voltage` [rps].

    Solves ``a |n| n + b n = V`` with ``a = Ra Qnn / Km`` and ``b = 2 pi Km``; the map is odd
    and strictly increasing, so the root is unique. The form ``2|V| / (b + sqrt(b^2 + 4 a |V|))``
    avoids cancellation at small ``V``.

    Parameters
    ----------
    V : float or (m,) array_like
        Armature voltage [V].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Speed [rps].
    """
    V = np.asarray(V, dtype=float)
    if p.directional:  # k2 of the direction of V, k1 with friction
        b, a = voltage_coefficients(p)
        a = np.where(V >= 0, a, voltage_coefficient_rev(p))
        return np.sign(V) * 2.0 * np.abs(V) / (b + np.sqrt(b * b + 4.0 * a * np.abs(V)))
    a = p.Ra * p.Qnn / p.Km
    b = TWO_PI * p.Km
    return np.sign(V) * 2.0 * np.abs(V) / (b + np.sqrt(b * b + 4.0 * a * np.abs(V)))


def thrust_to_speed(T: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Propeller speed that gives thrust ``T`` [N], inverse of :func:`thrust` [rps].

    Parameters
    ----------
    T : float or (m,) array_like
        Thrust [N].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Speed [rps].
    """
    if p.directional:  # the cubic of auvctl.rotor.speed_for_thrust_dir, element by element
        Tnn_rev = _given(p.Tnn_rev, p.Tnn)
        T, inv_p, inv_n, r_p, r_n = np.broadcast_arrays(
            np.asarray(T, dtype=float), 1.0 / np.asarray(p.Tnn), 1.0 / np.asarray(Tnn_rev),
            np.asarray(_given(p.Tn3, 0.0)) / p.Tnn,
            np.asarray(_given(p.Tn3_rev, 0.0)) / np.asarray(Tnn_rev))
        out = np.empty(T.shape)
        flat = out.reshape(-1)
        for j, args in enumerate(zip(T.ravel(), inv_p.ravel(), inv_n.ravel(), r_p.ravel(),
                                     r_n.ravel(), strict=True)):
            flat[j] = python(speed_for_thrust_dir)(*args)
        return out
    return python(speed_for_thrust_coef)(np.asarray(T, dtype=float), 1.0 / p.Tnn)


def thrust_to_voltage(T: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Steady-state voltage for thrust ``T`` [N] (paper section IV-B, Fig. 6) [V].

    Not saturated: a demand beyond the thrust bounds gives a voltage beyond ``+-V_max``.

    Parameters
    ----------
    T : float or (m,) array_like
        Thrust [N].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Voltage [V].
    """
    return steady_voltage(thrust_to_speed(T, p), p)


def voltage_to_thrust(V: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Steady-state thrust for voltage ``V`` [V] [N].

    Parameters
    ----------
    V : float or (m,) array_like
        Armature voltage [V].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Thrust [N].
    """
    return thrust(steady_speed(V, p), p)


def thrust_bounds(
    p: ThrusterParams, V_limit: ArrayLike | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Steady-state thrust bounds implied by the voltage limit.

    Parameters
    ----------
    p : ThrusterParams
        Thruster parameters.
    V_limit : float or (m,) array_like, optional
        Voltage limit [V]; defaults to ``p.V_max``. A lower value models a thruster whose
        drive can no longer reach the full supply voltage.

    Returns
    -------
    T_min, T_max : (m,) ndarray
        Lower and upper thrust bounds [N]; symmetric because the model is odd in ``n``,
        except for a propeller with coefficients per direction.
    """
    V_limit = per_thruster(p.V_max if V_limit is None else V_limit, p.size)
    if np.any(V_limit < 0) or not np.all(np.isfinite(V_limit)):
        raise InputError(f"V_limit [V]: expected non-negative finite values, got "
                         f"{V_limit.tolist()}")
    T_max = voltage_to_thrust(V_limit, p) * np.ones(p.size)
    if p.directional:  # a propeller weaker (or stronger) in reverse: its own reverse bound
        return voltage_to_thrust(-V_limit, p) * np.ones(p.size), T_max
    return -T_max, T_max


def time_constant(n0: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Small-signal time constant of the rotor speed about speed ``n0`` [rps] [s].

    Linearising Eq. 11 gives ``2 pi Jp d(dn)/dt = -(2 pi Km^2/Ra + 2 Qnn |n0|) dn + (Km/Ra) dV``,
    so ``tau = 2 pi Jp / (2 pi Km^2 / Ra + 2 Qnn |n0|)``; with viscous friction ``B_visc``
    the denominator gains ``2 pi B_visc``, and ``Qnn`` is that of the direction of ``n0``.

    Parameters
    ----------
    n0 : float or (m,) array_like
        Operating-point speed [rps].
    p : ThrusterParams
        Thruster parameters (scalars or ``(m,)`` arrays).

    Returns
    -------
    ndarray
        Time constant [s].
    """
    n0 = np.asarray(n0, dtype=float)
    if p.directional:
        Qnn = np.where(n0 >= 0, p.Qnn, _given(p.Qnn_rev, p.Qnn))
        friction = TWO_PI * np.asarray(_given(p.B_visc, 0.0))
        return TWO_PI * p.Jp / (TWO_PI * p.Km**2 / p.Ra + friction + 2.0 * Qnn * np.abs(n0))
    return TWO_PI * p.Jp / (TWO_PI * p.Km**2 / p.Ra + 2.0 * p.Qnn * np.abs(n0))


def rotor_coefficients(
    p: ThrusterParams, m: int, resistance_scale: ArrayLike = 1.0, torque_scale: ArrayLike = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Coefficients of the rotor ODE ``dn/dt = a V - b n - c |n| n`` per thruster.

    Eq. 11 divided by ``2 pi Jp``, with Eqs. 8, 10 and 12 substituted and the armature
    resistance scaled by ``s_R`` and the load torque by ``s_Q`` (a fault condition,
    :class:`auvctl.faults.ThrusterCondition`): ``a = Km / (2 pi Jp s_R Ra)`` [rps/(s V)],
    ``b = Km^2 / (Jp s_R Ra)`` [1/s], ``c = s_Q Qnn / (2 pi Jp)`` [1/rps].

    Parameters
    ----------
    p : ThrusterParams
        Nominal thruster parameters (scalars or ``(m,)`` arrays).
    m : int
        Number of thrusters.
    resistance_scale, torque_scale : float or (m,) array_like, default 1
        Factors ``s_R`` on ``Ra`` and ``s_Q`` on ``Qnn`` [-].

    Returns
    -------
    a, b, c : (m,) ndarray
    """
    Ra = per_thruster(p.Ra, m) * resistance_scale
    Km, Jp, Qnn = per_thruster(p.Km, m), per_thruster(p.Jp, m), per_thruster(p.Qnn, m)
    a = Km / (TWO_PI * Jp * Ra)
    b = Km**2 / (Jp * Ra)
    if p.B_visc is not None:  # viscous friction 2 pi B n adds B / Jp
        b = b + per_thruster(p.B_visc, m) / Jp
    c = torque_scale * Qnn / (TWO_PI * Jp)
    return a, b, c


# ---------------------------------------------------------------------------------------
# Rotor speed over an interval of held voltage (rotor.rotor_speed, rotor.rotor_rk4)
# ---------------------------------------------------------------------------------------
def rotor_speed_zoh(
    n0: ArrayLike, V: ArrayLike, t: ArrayLike, a: ArrayLike, b: ArrayLike, c: ArrayLike
) -> NDArray[np.float64]:
    """Exact rotor speeds under held voltages (:func:`auvctl.rotor.rotor_speed` of each rotor
    at each time).

    The solution of ``dn/dt = a V - b n - c |n| n``, Eq. 11 of the paper with Eqs. 8, 10
    and 12 substituted (``a = Km / (2 pi Jp Ra)``, ``b = Km^2 / (Jp Ra)``,
    ``c = Qnn / (2 pi Jp)``; see :func:`rotor_coefficients`).

    Parameters
    ----------
    n0 : (m,) array_like
        Speeds at ``t = 0`` [rps].
    V : (m,) array_like
        Held voltages [V].
    t : (k,) array_like
        Times since the start of the hold, ``>= 0`` [s].
    a, b, c : (m,) array_like
        Coefficients [rps/(V s)], [1/s], [1/rps]; ``b > 0``, ``c >= 0``.

    Returns
    -------
    (m, k) ndarray
        ``n(t)`` [rps].
    """
    n0 = np.atleast_1d(np.asarray(n0, dtype=float))
    m = n0.shape[0]
    t = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=float)))
    args = [np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (m,)))
            for x in (n0, V, a, b, c)]
    out = np.empty((m, t.shape[0]))
    rotor_speed_grid(args[0], args[1], t, args[2], args[3], args[4], out)
    return out


def rotor_step(
    n: NDArray[np.float64],
    V: NDArray[np.float64],
    coefficients: tuple[NDArray, NDArray, NDArray],
    dt: float,
    jammed: NDArray[np.bool_] | None = None,
    max_step: float = 0.005,
) -> NDArray[np.float64]:
    """Advance the rotor speeds over ``dt`` under constant voltages (RK4 sub-steps,
    :func:`auvctl.rotor.rotor_rk4`).

    Parameters
    ----------
    n : (m,) ndarray
        Speeds at the start [rps].
    V : (m,) ndarray
        Voltages held over the step [V].
    coefficients : tuple of three (m,) ndarray
        ``a`` [rps/(s V)], ``b`` [1/s], ``c`` [1/rps] (:func:`rotor_coefficients`).
    dt : float
        Step [s].
    jammed : (m,) bool ndarray, optional
        Rotors held at ``n = 0``.
    max_step : float, default 0.005
        Largest RK4 sub-step [s]; the nominal rotor's time constant at rest is
        ``Jp Ra / Km^2 = 0.055 s``, so 5 ms keeps the RK4 error below 1e-6 of the speed.

    Returns
    -------
    (m,) ndarray
        Speeds at the end [rps].
    """
    x = np.array(n, dtype=float, ndmin=1)
    m = x.shape[0]
    a, b, c = (np.ascontiguousarray(np.broadcast_to(np.asarray(k, dtype=float), (m,)))
               for k in coefficients)
    Vm = np.ascontiguousarray(np.broadcast_to(np.asarray(V, dtype=float), (m,)))
    jam = np.zeros(m, dtype=bool) if jammed is None else np.ascontiguousarray(
        np.broadcast_to(np.asarray(jammed, dtype=bool), (m,)))
    out = np.empty(m)
    rotor_rk4(x, Vm, a, b, c, float(dt), float(max_step), jam, out)
    return out
