"""Steady-state model of an ESC-driven thruster: command and supply voltage to speed, current
and thrust, and its inverse (thrust to command) for allocation.

The chain, at steady state (no acceleration; docs/identification.rst writes it out):

1. **ESC** (open-loop duty cycle). With ``u = pwm - neutral`` and ``a = |u|``, the dead band
   ``a <= b`` gives duty 0; beyond it ``x = (a - b) / (span - b)`` in ``[0, 1]`` and the duty
   ``d = g (x + q x (1 - x))`` (gain ``g``: the duty at full command; curvature ``q``, with
   ``|q| <= 1`` so that ``d`` rises with ``x``); ``b``, ``g``, ``q`` forward and reverse.
   The mean motor voltage is ``V_m = d V_s`` for supply voltage ``V_s``.
2. **DC motor** (the paper's Eqs. 10 and 12 with friction): ``i_m = (V_m - 2 pi Km n) / Ra``,
   motor torque ``Km i_m``, and at steady state (Eq. 11 with ``dn/dt = 0``)
   ``Km i_m = Qnn n^2 + 2 pi B n + tau_c`` for ``n > 0`` (viscous ``B``, Coulomb ``tau_c``).
   Where ``Km V_m / Ra <= tau_c`` the rotor stands still.
3. **Propeller**: thrust ``T = Tnn n^2 + Tn3 n^3`` (Eq. 7 with a speed-dependent thrust
   coefficient ``Tnn + Tn3 |n|``) and torque ``Q = Qnn n^2``; ``Tnn``, ``Tn3``, ``Qnn``
   forward and reverse.
4. **Supply current**: power balance through the ESC, ``I_s = d i_m + I_0`` (the motor current
   flows from the supply during the fraction ``d`` of each PWM period; ``I_0`` is the ESC's
   own draw). ``Ra`` is the resistance of motor, ESC switches and cable together.

Everything is written for the magnitude ``n = |speed| >= 0`` and signed by the direction of
the command. Speeds ``n`` in rev/s [rps], voltages [V], currents [A], thrust [N], commands [us].
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError, ParameterError
from ..thruster import TWO_PI

__all__ = ["EscParams", "MotorParams", "PropellerParams", "ThrusterModel", "SteadyState",
           "duty_cycle", "duty_to_pwm", "esc_supply_current", "steady_state", "bench_curve",
           "pwm_to_thrust", "thrust_to_pwm", "thrust_limits", "BENCH_PWM_US"]

#: The bench's command grid: 1100 to 1900 us in 4 us steps (201 commands).
BENCH_PWM_US = np.arange(1100.0, 1900.0 + 1e-9, 4.0)


@dataclass(frozen=True)
class EscParams:
    """The ESC: command and supply voltage to mean motor voltage (an open-loop duty cycle).

    Attributes
    ----------
    neutral_us : float
        Neutral command [us] (1500 for the T200's ESC).
    span_us : float
        Command from neutral to full duty [us] (400: full forward at 1900, reverse at 1100).
    dead_band_fwd_us, dead_band_rev_us : float
        Half-width of the dead band on each side of neutral [us]; duty 0 inside.
    duty_gain_fwd, duty_gain_rev : float
        Duty at full command [-], in (0, 1].
    duty_curvature_fwd, duty_curvature_rev : float
        Curvature ``q`` of the duty curve ``d = g (x + q x (1 - x))`` [-], ``|q| <= 1``
        (0: linear).
    quiescent_current_A : float
        Supply current of the ESC itself [A].
    supply_current : bool
        True: the modelled current is the supply current ``d i_m + I_0``; False: it is the
        motor current ``i_m`` (the plain model, for comparison).
    """

    neutral_us: float = 1500.0
    span_us: float = 400.0
    dead_band_fwd_us: float = 25.0
    dead_band_rev_us: float = 25.0
    duty_gain_fwd: float = 1.0
    duty_gain_rev: float = 1.0
    duty_curvature_fwd: float = 0.0
    duty_curvature_rev: float = 0.0
    quiescent_current_A: float = 0.0
    supply_current: bool = True

    def __post_init__(self) -> None:
        _check(self, "span_us", self.span_us > 0)
        for side in ("fwd", "rev"):
            db = getattr(self, f"dead_band_{side}_us")
            _check(self, f"dead_band_{side}_us", 0 <= db < self.span_us)
            _check(self, f"duty_gain_{side}", 0 < getattr(self, f"duty_gain_{side}") <= 1)
            _check(self, f"duty_curvature_{side}",
                   abs(getattr(self, f"duty_curvature_{side}")) <= 1)
        _check(self, "quiescent_current_A", self.quiescent_current_A >= 0)


@dataclass(frozen=True)
class MotorParams:
    """The DC motor (brushless motor with its ESC seen as a DC machine; paper Eqs. 10-12).

    Attributes
    ----------
    resistance_ohm : float
        Resistance of windings, ESC switches and cable, ``Ra`` [ohm].
    torque_constant_Nm_per_A : float
        Torque per current and back-EMF per rad/s, ``Km`` [N m/A].
    viscous_friction_Nm_s_per_rad : float
        Viscous friction ``B`` [N m s/rad], torque ``2 pi B n``.
    coulomb_friction_Nm : float
        Coulomb friction ``tau_c`` [N m].
    """

    resistance_ohm: float
    torque_constant_Nm_per_A: float
    viscous_friction_Nm_s_per_rad: float = 0.0
    coulomb_friction_Nm: float = 0.0

    def __post_init__(self) -> None:
        _check(self, "resistance_ohm", self.resistance_ohm > 0)
        _check(self, "torque_constant_Nm_per_A", self.torque_constant_Nm_per_A > 0)
        _check(self, "viscous_friction_Nm_s_per_rad", self.viscous_friction_Nm_s_per_rad >= 0)
        _check(self, "coulomb_friction_Nm", self.coulomb_friction_Nm >= 0)


@dataclass(frozen=True)
class PropellerParams:
    """The propeller at zero inflow (bollard): thrust and torque against speed (Eqs. 7-8).

    Attributes
    ----------
    thrust_fwd_N_per_rps2, thrust_rev_N_per_rps2 : float
        ``Tnn`` in ``T = Tnn n^2 + Tn3 n^3`` [N/rps^2], forward and reverse.
    thrust_speed_fwd_N_per_rps3, thrust_speed_rev_N_per_rps3 : float
        ``Tn3`` [N/rps^3], >= 0: how the thrust coefficient grows with speed.
    torque_fwd_Nm_per_rps2, torque_rev_Nm_per_rps2 : float
        ``Qnn`` in ``Q = Qnn n^2`` [N m/rps^2], forward and reverse.
    """

    thrust_fwd_N_per_rps2: float
    thrust_rev_N_per_rps2: float
    torque_fwd_Nm_per_rps2: float
    torque_rev_Nm_per_rps2: float
    thrust_speed_fwd_N_per_rps3: float = 0.0
    thrust_speed_rev_N_per_rps3: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            _check(self, f.name, value >= 0 if "speed" in f.name else value > 0)


def _check(obj: object, name: str, ok: bool) -> None:
    value = getattr(obj, name)
    if not (isinstance(value, bool) or np.isfinite(value)) or not ok:
        raise ParameterError(f"{type(obj).__name__}.{name}: value {value!r} is outside its "
                             "range (see the class's documentation)")


@dataclass(frozen=True)
class ThrusterModel:
    """An identified thruster: ESC, motor and propeller, with where the numbers come from.

    Attributes
    ----------
    name : str
        Short name, e.g. ``"t200"``.
    source : str
        Where the parameters come from (data and fit).
    esc : EscParams
    motor : MotorParams
    propeller : PropellerParams
    fitted_supply_V : tuple of float
        Supply voltages of the data the model was fitted to [V] (empty if none); outside
        their range the model extrapolates.
    description : str
        Free text.
    """

    name: str
    source: str
    esc: EscParams
    motor: MotorParams
    propeller: PropellerParams
    fitted_supply_V: tuple[float, ...] = field(default=())
    description: str = ""

    @property
    def pwm_min_us(self) -> float:
        """Full reverse command [us]."""
        return self.esc.neutral_us - self.esc.span_us

    @property
    def pwm_max_us(self) -> float:
        """Full forward command [us]."""
        return self.esc.neutral_us + self.esc.span_us


@dataclass(frozen=True)
class SteadyState:
    """The model's steady state at each command (arrays of one shape ``(k,)``).

    Attributes
    ----------
    pwm_us : ndarray
        Command [us].
    supply_V : ndarray
        Supply voltage [V].
    duty : ndarray
        Signed ESC duty cycle [-] (negative in reverse).
    motor_voltage_V : ndarray
        Signed mean motor voltage ``d V_s`` [V].
    speed_rps : ndarray
        Signed propeller speed [rps].
    motor_current_A : ndarray
        Signed motor current [A].
    current_A : ndarray
        Modelled current [A]: the supply current (or the motor current's magnitude for a
        plain model, ``EscParams.supply_current = False``).
    thrust_N : ndarray
        Thrust, positive forward [N].
    """

    pwm_us: NDArray[np.float64]
    supply_V: NDArray[np.float64]
    duty: NDArray[np.float64]
    motor_voltage_V: NDArray[np.float64]
    speed_rps: NDArray[np.float64]
    motor_current_A: NDArray[np.float64]
    current_A: NDArray[np.float64]
    thrust_N: NDArray[np.float64]

    @property
    def rpm(self) -> NDArray[np.float64]:
        """Speed magnitude [rev/min], as the bench reports it."""
        return np.abs(self.speed_rps) * 60.0

    def rows(self) -> list[dict[str, float]]:
        """One dict per command: ``pwm_us``, ``rpm``, ``current_A``, ``thrust_N``."""
        return [{"pwm_us": float(p), "rpm": float(r), "current_A": float(i),
                 "thrust_N": float(t)}
                for p, r, i, t in zip(self.pwm_us.ravel(), self.rpm.ravel(),
                                      self.current_A.ravel(), self.thrust_N.ravel(),
                                      strict=True)]


def _side(forward: NDArray[np.bool_], fwd: float, rev: float) -> NDArray[np.float64]:
    return np.where(forward, fwd, rev)


def _supply(supply_V: ArrayLike) -> NDArray[np.float64]:
    V = np.asarray(supply_V, dtype=float)
    if not np.all(np.isfinite(V)) or np.any(V <= 0):
        raise InputError(f"supply_V: expected positive finite voltages [V], got "
                         f"{np.ravel(V)[:5].tolist()}")
    return V


def _commands(pwm_us: ArrayLike) -> NDArray[np.float64]:
    u = np.asarray(pwm_us, dtype=float)
    if not np.all(np.isfinite(u)):
        raise InputError("pwm_us: expected finite commands [us]")
    return u


def duty_cycle(esc: EscParams, pwm_us: ArrayLike) -> NDArray[np.float64]:
    """Signed ESC duty cycle for a command (step 1 of the module docstring) [-].

    Parameters
    ----------
    esc : EscParams
        The ESC.
    pwm_us : array_like
        Commands [us]; beyond full command the duty stays at its full-command value.
    """
    u = _commands(pwm_us) - esc.neutral_us
    forward = u > 0
    db = _side(forward, esc.dead_band_fwd_us, esc.dead_band_rev_us)
    x = np.clip((np.abs(u) - db) / (esc.span_us - db), 0.0, 1.0)
    g = _side(forward, esc.duty_gain_fwd, esc.duty_gain_rev)
    q = _side(forward, esc.duty_curvature_fwd, esc.duty_curvature_rev)
    return np.sign(u) * g * (x + q * x * (1.0 - x))


def steady_state(model: ThrusterModel, pwm_us: ArrayLike, supply_V: ArrayLike) -> SteadyState:
    """Steady speed, current and thrust for commands at supply voltages (module docstring).

    Parameters
    ----------
    model : ThrusterModel
        The thruster.
    pwm_us : array_like
        Commands [us].
    supply_V : float or array_like
        Supply voltage(s) [V], broadcast against ``pwm_us``.

    Returns
    -------
    SteadyState
    """
    u, V_s = np.broadcast_arrays(_commands(pwm_us), _supply(supply_V))
    m, p = model.motor, model.propeller
    d = duty_cycle(model.esc, u)
    forward = d > 0
    V_m = np.abs(d) * V_s
    Ra, Km = m.resistance_ohm, m.torque_constant_Nm_per_A
    # Torque balance a n^2 + b n + c = 0 for n >= 0 (stable root of the quadratic).
    a = _side(forward, p.torque_fwd_Nm_per_rps2, p.torque_rev_Nm_per_rps2)
    b = TWO_PI * (m.viscous_friction_Nm_s_per_rad + Km * Km / Ra)
    c = m.coulomb_friction_Nm - Km * V_m / Ra
    n = np.where(c < 0, -2.0 * c / (b + np.sqrt(b * b - 4.0 * a * np.minimum(c, 0.0))), 0.0)
    i_m = (V_m - TWO_PI * Km * n) / Ra
    kT = _side(forward, p.thrust_fwd_N_per_rps2, p.thrust_rev_N_per_rps2)
    kT3 = _side(forward, p.thrust_speed_fwd_N_per_rps3, p.thrust_speed_rev_N_per_rps3)
    sign = np.sign(d)
    if model.esc.supply_current:
        current = esc_supply_current(np.abs(d), i_m, model.esc.quiescent_current_A)
    else:
        current = i_m
    return SteadyState(pwm_us=u.astype(float), supply_V=V_s.astype(float), duty=d,
                       motor_voltage_V=sign * V_m, speed_rps=sign * n,
                       motor_current_A=sign * i_m, current_A=current,
                       thrust_N=sign * (kT * n * n + kT3 * n ** 3))


def esc_supply_current(duty: ArrayLike, motor_current: ArrayLike,
                       quiescent_current_A: float) -> NDArray[np.float64]:
    """Current drawn from the supply by an ESC, ``I_s = d i_m + I_0`` [A] (step 4 of the
    module docstring: the power balance ``V_s I_s = d V_s i_m`` plus the ESC's own draw).

    Parameters
    ----------
    duty : array_like
        Duty cycle ``d`` [-], signed (with a signed motor current; negative products are
        regeneration) or its magnitude (with the current's magnitude).
    motor_current : array_like
        Motor current ``i_m`` [A].
    quiescent_current_A : float
        ``I_0`` [A] (:attr:`EscParams.quiescent_current_A`).
    """
    return (np.asarray(duty, dtype=float) * np.asarray(motor_current, dtype=float)
            + quiescent_current_A)


def bench_curve(model: ThrusterModel, supply_V: float,
                pwm_us: ArrayLike | None = None) -> SteadyState:
    """The steady bench curve the model predicts at one supply voltage.

    Parameters
    ----------
    model : ThrusterModel
        The thruster.
    supply_V : float
        Supply voltage [V].
    pwm_us : array_like, optional
        Commands [us]; default :data:`BENCH_PWM_US` (1100 to 1900 us in 4 us steps).

    Returns
    -------
    SteadyState
        ``.rows()`` gives ``pwm_us``, ``rpm``, ``current_A``, ``thrust_N`` per command.

    Examples
    --------
    >>> from auvctl.identification import bench_curve, load_thruster_model
    >>> curve = bench_curve(load_thruster_model("t200"), 14.0)
    >>> len(curve.rows())
    201
    """
    V = float(_supply(supply_V))
    grid = BENCH_PWM_US if pwm_us is None else pwm_us
    return steady_state(model, grid, V)


def pwm_to_thrust(model: ThrusterModel, pwm_us: ArrayLike,
                  supply_V: ArrayLike) -> NDArray[np.float64]:
    """Steady thrust [N] for commands ``pwm_us`` [us] at supply voltage ``supply_V`` [V].

    Parameters
    ----------
    model : ThrusterModel
        The thruster.
    pwm_us : array_like
        Commands [us].
    supply_V : float or array_like
        Supply voltage(s) [V].
    """
    return steady_state(model, pwm_us, supply_V).thrust_N


def thrust_limits(model: ThrusterModel, supply_V: ArrayLike
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Reverse and forward steady thrust at full command (1100 and 1900 us for the T200).

    Parameters
    ----------
    model : ThrusterModel
        The thruster.
    supply_V : float or array_like
        Supply voltage(s) [V].

    Returns
    -------
    (T_min, T_max) : ndarrays
        ``T_min < 0`` at full reverse, ``T_max > 0`` at full forward [N].
    """
    V = _supply(supply_V)
    return (pwm_to_thrust(model, np.full(V.shape, model.pwm_min_us), V),
            pwm_to_thrust(model, np.full(V.shape, model.pwm_max_us), V))


def _speed_for_thrust(kT: NDArray, kT3: NDArray, T: NDArray) -> NDArray:
    """``n >= 0`` with ``kT n^2 + kT3 n^3 = T`` (``T >= 0``), by Newton's method from above."""
    n = np.sqrt(T / kT)  # the root without the cubic term, an upper bound since kT3 >= 0
    for _ in range(30):
        f = kT * n * n + kT3 * n ** 3 - T
        fp = 2.0 * kT * n + 3.0 * kT3 * n * n
        step = np.divide(f, fp, out=np.zeros_like(n), where=fp > 0)
        n = np.maximum(n - step, 0.0)
        if np.all(np.abs(step) <= 1e-12 * np.maximum(n, 1.0)):
            break
    return n


def thrust_to_pwm(model: ThrusterModel, thrust_N: ArrayLike,
                  supply_V: ArrayLike) -> NDArray[np.float64]:
    """Command [us] that gives a steady thrust: the inverse of :func:`pwm_to_thrust`.

    Monotone through the dead band: zero thrust gives the neutral command (1500 us), a
    positive thrust a command above the dead band (the smallest ones just outside it, where
    the rotor starts), a negative one below it. Thrust beyond :func:`thrust_limits` is
    clipped to them (full command).

    Parameters
    ----------
    model : ThrusterModel
        The thruster.
    thrust_N : array_like
        Thrust demands, positive forward [N].
    supply_V : float or array_like
        Supply voltage(s) [V], broadcast against ``thrust_N``.

    Returns
    -------
    ndarray
        Commands [us].
    """
    T_in = np.asarray(thrust_N, dtype=float)
    if not np.all(np.isfinite(T_in)):
        raise InputError("thrust_N: expected finite thrusts [N]")
    T, V_s = np.broadcast_arrays(T_in, _supply(supply_V))
    T_min, T_max = thrust_limits(model, V_s)
    T = np.clip(T, T_min, T_max)
    forward = T > 0
    esc, m, p = model.esc, model.motor, model.propeller
    kT = _side(forward, p.thrust_fwd_N_per_rps2, p.thrust_rev_N_per_rps2)
    kT3 = _side(forward, p.thrust_speed_fwd_N_per_rps3, p.thrust_speed_rev_N_per_rps3)
    n = _speed_for_thrust(kT, kT3, np.abs(T))
    kQ = _side(forward, p.torque_fwd_Nm_per_rps2, p.torque_rev_Nm_per_rps2)
    Ra, Km = m.resistance_ohm, m.torque_constant_Nm_per_A
    torque = kQ * n * n + TWO_PI * m.viscous_friction_Nm_s_per_rad * n + m.coulomb_friction_Nm
    V_m = Ra * torque / Km + TWO_PI * Km * n
    g = _side(forward, esc.duty_gain_fwd, esc.duty_gain_rev)
    return np.where(T == 0, esc.neutral_us,
                    duty_to_pwm(esc, np.sign(T) * np.minimum(V_m / V_s, g)))


def duty_to_pwm(esc: EscParams, duty: ArrayLike) -> NDArray[np.float64]:
    """Command [us] for a signed duty cycle: the inverse of :func:`duty_cycle`.

    Duty 0 gives the neutral command; a duty of either sign the command just outside the
    dead band on its side (``x = 0``) up to full command at the duty gain, solving
    ``x + q x (1 - x) = |d| / g`` for ``x`` in ``[0, 1]``. Duties beyond the gain give
    full command.

    Parameters
    ----------
    esc : EscParams
        The ESC.
    duty : array_like
        Signed duty cycles [-] (``motor voltage / supply voltage``).

    Returns
    -------
    ndarray
        Commands [us].
    """
    d = np.asarray(duty, dtype=float)
    if not np.all(np.isfinite(d)):
        raise InputError("duty: expected finite duty cycles")
    forward = d > 0
    g = _side(forward, esc.duty_gain_fwd, esc.duty_gain_rev)
    q = _side(forward, esc.duty_curvature_fwd, esc.duty_curvature_rev)
    r = np.clip(np.abs(d) / g, 0.0, 1.0)  # x + q x (1 - x) = r, solved for x in [0, 1]
    x = 2.0 * r / ((1.0 + q) + np.sqrt(np.maximum((1.0 + q) ** 2 - 4.0 * q * r, 0.0)))
    db = _side(forward, esc.dead_band_fwd_us, esc.dead_band_rev_us)
    offset = db + np.clip(x, 0.0, 1.0) * (esc.span_us - db)
    return np.where(d == 0, esc.neutral_us, esc.neutral_us + np.sign(d) * offset)
