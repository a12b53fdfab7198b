"""Thruster rotor physics: the DC-motor + propeller model (docs/model.rst; paper Eqs. 4-13).

This module is the one place where the rotor equations are written: armature current,
torques, thrust, power, the rotor right-hand side, its steady-state maps and bounds, its
coefficients under a fault condition, and its solution over an interval of held voltage
(exact, :func:`rotor_speed_zoh`; or by RK4, :func:`rotor_step`).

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

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InputError, ParameterError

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
    "per_thruster",
    "TWO_PI",
]

#: ``2 pi`` [rad/rev]: speeds are in rev/s, the motor equations in rad/s.
TWO_PI = 2.0 * np.pi


def per_thruster(x: ArrayLike, m: int) -> NDArray[np.float64]:
    """A scalar or ``(m,)`` parameter as a read-only ``(m,)`` float array (one per thruster).

    Parameters
    ----------
    x : float or (m,) array_like
        A parameter such as a field of :class:`ThrusterParams`.
    m : int
        Number of thrusters.

    Returns
    -------
    (m,) ndarray
        A broadcast view; copy it (``np.array``) before writing.
    """
    a = np.asarray(x, dtype=float)
    if a.shape == (m,):  # already one per thruster: a read-only view, without broadcasting
        view = a.view()
        view.flags.writeable = False
        return view
    return np.broadcast_to(a, (m,))


@dataclass(frozen=True)
class ThrusterParams:
    """Parameters of a DC-motor + propeller thruster (paper Table I).

    Each field is a float, or an ``(m,)`` array holding one value per thruster.

    Attributes
    ----------
    Ra : float or (m,) ndarray
        Armature resistance [ohm].
    Km : float or (m,) ndarray
        Motor constant (torque per current, and back-EMF per rad/s) [N m/A].
    Jp : float or (m,) ndarray
        Moment of inertia of rotor and propeller [kg m^2].
    Tnn : float or (m,) ndarray
        Thrust coefficient in ``T = Tnn |n| n`` [N/rps^2].
    Qnn : float or (m,) ndarray
        Torque coefficient in ``Q = Qnn |n| n`` [N m/rps^2].
    V_max : float or (m,) ndarray
        Supply voltage limit; the input saturates at ``+-V_max`` [V].
    """

    Ra: ArrayLike
    Km: ArrayLike
    Jp: ArrayLike
    Tnn: ArrayLike
    Qnn: ArrayLike
    V_max: ArrayLike

    def __post_init__(self) -> None:
        for f in fields(self):
            value = np.asarray(getattr(self, f.name), dtype=float)
            if not np.all(np.isfinite(value)) or np.any(value <= 0):
                raise ParameterError(
                    f"thruster parameter {f.name}: expected positive finite values, "
                    f"got {value.tolist()}"
                )
            object.__setattr__(self, f.name, value if value.ndim else float(value))

    @property
    def size(self) -> int:
        """Number of thrusters the arrays describe (1 when every field is a scalar)."""
        return int(max(np.size(getattr(self, f.name)) for f in fields(self)))

    def take(self, index: ArrayLike) -> ThrusterParams:
        """Return the parameters of the thrusters selected by ``index`` (0-based)."""
        idx = np.asarray(index)
        return ThrusterParams(
            **{
                f.name: per_thruster(getattr(self, f.name), self.size)[idx]
                for f in fields(self)
            }
        )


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
    return (np.asarray(V, dtype=float) - TWO_PI * p.Km * np.asarray(n, dtype=float)) / p.Ra


def current_limited_voltage(n: ArrayLike, V: ArrayLike, p: ThrusterParams,
                            I_max: ArrayLike | None = None) -> NDArray[np.float64]:
    """Voltage a current-limiting driver applies so that ``|i_a| <= I_max`` [V].

    The paper's driver has no current limit (``I_max = None``, the default: ``V`` is
    returned unchanged). With one, the driver lowers the magnitude of its output so that the
    armature current of Eq. 10 stays within the limit:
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
        Current limit [A], positive; ``None`` for no limit (the paper's model).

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
        return V
    I_max = np.asarray(I_max, dtype=float)
    if not np.all(np.isfinite(I_max)) or np.any(I_max <= 0):
        raise ParameterError(
            f"current limit I_max: expected positive finite values [A], got {I_max.tolist()}")
    emf = TWO_PI * p.Km * np.asarray(n, dtype=float)
    return np.clip(V, emf - p.Ra * I_max, emf + p.Ra * I_max)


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
    n = np.asarray(n, dtype=float)
    return p.Tnn * np.abs(n) * n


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
    n = np.asarray(n, dtype=float)
    return p.Qnn * np.abs(n) * n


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
    return (motor_torque(n, V, p) - propeller_torque(n, p)) / (TWO_PI * p.Jp)


def steady_voltage(n: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Voltage that holds speed ``n`` [rps] in steady state, Eq. 13 with ``dn/dt = 0`` [V].

    ``V = 2 pi Km n + (Ra / Km) Qnn |n| n``.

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
    return TWO_PI * p.Km * n + (p.Ra / p.Km) * p.Qnn * np.abs(n) * n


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
    T = np.asarray(T, dtype=float)
    return np.sign(T) * np.sqrt(np.abs(T) / p.Tnn)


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
        Lower and upper thrust bounds [N]; symmetric because the model is odd in ``n``.
    """
    V_limit = per_thruster(p.V_max if V_limit is None else V_limit, p.size)
    if np.any(V_limit < 0) or not np.all(np.isfinite(V_limit)):
        raise InputError(f"V_limit [V]: expected non-negative finite values, got "
                         f"{V_limit.tolist()}")
    T_max = voltage_to_thrust(V_limit, p) * np.ones(p.size)
    return -T_max, T_max


def time_constant(n0: ArrayLike, p: ThrusterParams) -> NDArray[np.float64]:
    """Small-signal time constant of the rotor speed about speed ``n0`` [rps] [s].

    Linearising Eq. 11 gives ``2 pi Jp d(dn)/dt = -(2 pi Km^2/Ra + 2 Qnn |n0|) dn + (Km/Ra) dV``,
    so ``tau = 2 pi Jp / (2 pi Km^2 / Ra + 2 Qnn |n0|)``.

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
    c = torque_scale * Qnn / (TWO_PI * Jp)
    return a, b, c


# ---------------------------------------------------------------------------------------
# Rotor speed over an interval of held voltage
# ---------------------------------------------------------------------------------------
def _m_branch(m0: float, u: float, b: float, c: float, t: NDArray) -> NDArray:
    """``m(t)`` for ``dm/dt = u - b m - c m^2``, ``m(0) = m0 >= 0``, while ``m >= 0``."""
    D = b * b + 4.0 * c * u
    if D > 0.0:
        k = math.sqrt(D)
        m1 = 2.0 * u / (b + k)  # equilibrium, written without cancellation (valid for c = 0)
        d0 = m0 - m1
        return m1 + d0 * k * np.exp(-k * t) / (k - c * d0 * np.expm1(-k * t))
    # D <= 0 (needs u < 0 and c > 0): y = m + b/2c obeys dy/dt = -c (y^2 + w^2).
    w = math.sqrt(-D) / (2.0 * c)
    y0 = m0 + b / (2.0 * c)
    y = y0 / (1.0 + c * y0 * t) if w == 0.0 else w * np.tan(math.atan(y0 / w) - c * w * t)
    return y - b / (2.0 * c)


def _time_to_zero(m0: float, u: float, b: float, c: float) -> float:
    """Time at which ``m`` of :func:`_m_branch` reaches 0 (needs ``u < 0 < m0``) [s]."""
    D = b * b + 4.0 * c * u
    if D > 0.0:
        k = math.sqrt(D)
        m1 = 2.0 * u / (b + k)  # < 0
        d0 = m0 - m1
        return -math.log(-m1 * (k + c * d0) / (d0 * (k - c * m1))) / k
    w = math.sqrt(-D) / (2.0 * c)
    y0 = m0 + b / (2.0 * c)
    yz = b / (2.0 * c)
    if w == 0.0:
        return 1.0 / (c * yz) - 1.0 / (c * y0)
    return (math.atan(y0 / w) - math.atan(yz / w)) / (c * w)


def rotor_speed_zoh(
    n0: ArrayLike, V: ArrayLike, t: ArrayLike, a: ArrayLike, b: ArrayLike, c: ArrayLike
) -> NDArray[np.float64]:
    """Exact rotor speeds under held voltages: the solution of ``dn/dt = a V - b n - c |n| n``.

    This is Eq. 11 of the paper with Eqs. 8, 10 and 12 substituted
    (``a = Km / (2 pi Jp Ra)``, ``b = Km^2 / (Jp Ra)``, ``c = Qnn / (2 pi Jp)``; see
    :func:`rotor_coefficients`). On a branch of constant
    sign ``s`` of ``n``, ``m = |n|`` obeys the Riccati equation ``dm/dt = u - b m - c m^2``
    with ``u = s a V``. With ``D = b^2 + 4 c u > 0`` and ``k = sqrt(D)`` the distance to the
    equilibrium ``m1 = 2 u / (b + k)`` obeys a Bernoulli equation, so
    ``m(t) = m1 + d0 k e^{-kt} / (k + c d0 (1 - e^{-kt}))`` with ``d0 = m0 - m1``; for
    ``D <= 0`` the tangent form applies. When ``u < 0`` the speed reaches zero in finite
    time; the solution continues on the other branch from ``n = 0``.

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
    n0 = np.asarray(n0, dtype=float)
    V = np.asarray(V, dtype=float)
    t = np.asarray(t, dtype=float)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c = np.asarray(c, dtype=float)
    s = np.where(n0 != 0.0, np.sign(n0), np.sign(V))
    m0 = np.abs(n0)
    u = s * a * V
    cross = (u < 0.0) & (m0 > 0.0)
    # Vectorised common case: no zero crossing, so D = b^2 + 4 c u >= b^2 > 0.
    u_safe = np.where(cross, 0.0, u)
    k = np.sqrt(b * b + 4.0 * c * u_safe)
    m1 = 2.0 * u_safe / (b + k)
    d0 = m0 - m1
    kt = k[:, None] * t[None, :]
    m = m1[:, None] + (d0 * k)[:, None] * np.exp(-kt) / (
        k[:, None] - (c * d0)[:, None] * np.expm1(-kt))
    out = s[:, None] * m
    for i in np.flatnonzero(cross):  # rare: the voltage reverses the rotor
        tz = _time_to_zero(m0[i], u[i], b[i], c[i])
        before = t <= tz
        out[i, before] = s[i] * _m_branch(m0[i], u[i], b[i], c[i], t[before])
        if not np.all(before):
            out[i, ~before] = -s[i] * _m_branch(0.0, -u[i], b[i], c[i], t[~before] - tz)
    return out


def rotor_step(
    n: NDArray[np.float64],
    V: NDArray[np.float64],
    coefficients: tuple[NDArray, NDArray, NDArray],
    dt: float,
    jammed: NDArray[np.bool_] | None = None,
    max_step: float = 0.005,
) -> NDArray[np.float64]:
    """Advance the rotor speeds over ``dt`` under constant voltages (RK4 sub-steps).

    Integrates ``dn/dt = a V - b n - c |n| n`` (Eq. 11 divided by ``2 pi Jp``), with the
    coefficients of :func:`rotor_coefficients`.

    Parameters
    ----------
    n : (m,) ndarray
        Speeds at the start [rps].
    V : (m,) ndarray
        Voltages held over the step [V].
    coefficients : tuple of three (m,) ndarray
        ``a`` [rps/(s V)], ``b`` [1/s], ``c`` [1/rps].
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
    a, b, c = coefficients
    aV = a * V
    k = max(1, math.ceil(dt / max_step - 1e-9))
    h = dt / k
    x = np.array(n, dtype=float)

    def f(y: NDArray) -> NDArray:
        return aV - b * y - c * np.abs(y) * y

    for _ in range(k):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    if jammed is not None:
        x = np.where(jammed, 0.0, x)
    return x
