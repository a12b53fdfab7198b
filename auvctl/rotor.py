"""The rotor equations in coefficient form, compiled (paper Eqs. 7-13; docs/model.rst).

Each equation of the DC-motor + propeller model is written here once, as a function
:mod:`auvctl._jit` compiles, taking the per-thruster coefficients rather than a
:class:`~auvctl.thruster.ThrusterParams` (``k_emf = 2 pi Km``, ``a, b, c`` of
:func:`auvctl.thruster.rotor_coefficients`):

- :func:`signed_square` -- thrust and load torque ``k |n| n`` (Eqs. 7-8);
- :func:`armature_current_coef` -- ``i_a = (V - 2 pi Km n) / Ra`` (Eq. 10);
- :func:`driver_voltage_coef` -- the voltage a current-limiting driver applies;
- :func:`steady_voltage_coef`, :func:`speed_for_thrust_coef` and
  :func:`thrust_voltage_coef` -- the steady state of Eq. 13 and the allocators' voltage map;
- :func:`directional_law`, :func:`speed_for_thrust_dir`, :func:`thrust_voltage_dir_coef` --
  the same for a propeller with coefficients per direction (an identified thruster);
- :func:`rotor_accel` -- ``dn/dt = a V - b n - c |n| n`` (Eq. 11 divided by ``2 pi Jp``);
- :func:`rotor_speed` -- its exact solution under a held voltage, with the zero crossing;
  :func:`rotor_speed_dir` with a torque coefficient per direction;
  :func:`rotor_speed_limited` the same behind a current-limiting driver; :func:`rotor_rk4`
  and :func:`rotor_series_rk4` integrate it by RK4 instead.

The compiled closed loop (:mod:`auvctl.simulation.kernel`) and the open-loop thruster runs
call them compiled; :mod:`auvctl.thruster` is the vectorised API over them (the pure
arithmetic ones as plain Python on arrays, :func:`auvctl._jit.python`). Units: speed [rps],
voltage [V], thrust [N], torque [N m], current [A].

References
----------
Rauber et al., Eqs. 7-13; Healey et al. (1995); Whitcomb & Yoerger (1995).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit, jit_inline

__all__ = [
    "signed_square",
    "armature_current_coef",
    "driver_voltage_coef",
    "steady_voltage_coef",
    "speed_for_thrust_coef",
    "thrust_voltage_coef",
    "thrust_voltages",
    "directional_law",
    "speed_for_thrust_dir",
    "thrust_voltage_dir_coef",
    "thrust_voltages_dir",
    "rotor_accel",
    "rotor_speed",
    "rotor_speed_dir",
    "rotor_speeds",
    "rotor_speed_grid",
    "rotor_speed_limited",
    "rotor_rk4",
    "rotor_series_rk4",
]


# ---------------------------------------------------------------------------------------
# The equations, compiled (coefficient form; every function below is built on these)
# ---------------------------------------------------------------------------------------
@jit_inline
def signed_square(n: float, k: float) -> float:
    """The propeller's quadratic law ``k |n| n``: thrust ``T = Tnn |n| n`` (paper Eq. 7) or
    load torque ``Q = Qnn |n| n`` (Eq. 8).

    Parameters
    ----------
    n : float or ndarray
        Propeller speed [rps].
    k : float or ndarray
        ``Tnn`` [N/rps^2] or ``Qnn`` [N m/rps^2] (times a fault's scale).

    Returns
    -------
    float or ndarray
        Thrust [N] or torque [N m].
    """
    return k * np.abs(n) * n


@jit_inline
def armature_current_coef(n: float, V: float, k_emf: float, Ra: float) -> float:
    """Armature current ``i_a = (V - 2 pi Km n) / Ra`` (paper Eq. 10) [A].

    Parameters
    ----------
    n : float or ndarray
        Propeller speed [rps].
    V : float or ndarray
        Armature voltage [V].
    k_emf : float or ndarray
        Back-EMF per speed, ``2 pi Km`` [V/rps].
    Ra : float or ndarray
        Armature resistance [ohm].
    """
    return (V - k_emf * n) / Ra


@jit_inline
def driver_voltage_coef(n: float, V: float, k_emf: float, Ra: float, I_max: float) -> float:
    """Voltage a current-limiting driver applies for the demand ``V`` [V].

    ``clip(V, 2 pi Km n - Ra I_max, 2 pi Km n + Ra I_max)``: the largest ``|V|`` toward the
    demand for which the armature current of Eq. 10 stays within ``+-I_max``. With
    ``I_max = inf`` (no limit) the result is ``V`` exactly.

    Parameters
    ----------
    n : float or ndarray
        Propeller speed [rps].
    V : float or ndarray
        Demanded voltage [V].
    k_emf : float or ndarray
        ``2 pi Km`` [V/rps].
    Ra : float or ndarray
        Armature resistance [ohm].
    I_max : float or ndarray
        Current limit [A], positive (``inf`` for none).
    """
    emf = k_emf * n
    return np.minimum(np.maximum(V, emf - Ra * I_max), emf + Ra * I_max)


@jit_inline
def steady_voltage_coef(n: float, k1: float, k2: float) -> float:
    """Voltage that holds speed ``n`` in steady state (paper Eq. 13 with ``dn/dt = 0``) [V].

    ``V = k1 n + k2 |n| n``, written ``n (k1 + k2 |n|)``.

    Parameters
    ----------
    n : float or ndarray
        Propeller speed [rps].
    k1 : float or ndarray
        ``2 pi Km`` [V/rps].
    k2 : float or ndarray
        ``Ra Qnn / Km`` [V/rps^2].
    """
    return n * (k1 + k2 * np.abs(n))


@jit_inline
def speed_for_thrust_coef(T: float, inv_Tnn: float) -> float:
    """Propeller speed that gives thrust ``T``, paper Eq. 7 inverted [rps].

    ``n = sign(x) sqrt(|x|)`` with ``x = T / Tnn``.

    Parameters
    ----------
    T : float or ndarray
        Thrust [N].
    inv_Tnn : float or ndarray
        ``1 / Tnn`` [rps^2/N] (``1 / (e Tnn)`` for a thruster of effectiveness ``e``).
    """
    x = T * inv_Tnn
    return np.copysign(np.sqrt(np.abs(x)), x)


@jit_inline
def thrust_voltage_coef(T: float, inv_Tnn: float, k1: float, k2: float,
                        V_cap: float) -> float:
    """The allocators' voltage map: the steady-state voltage for thrust ``T``, capped [V].

    :func:`steady_voltage_coef` of :func:`speed_for_thrust_coef`, clipped to
    ``+-V_cap`` (paper section IV-B, Fig. 6). This is the one clip of a commanded voltage:
    ``V_cap = min(V_limit, V_max)``, 0 for a failed thruster.

    Parameters
    ----------
    T : float
        Thrust [N].
    inv_Tnn, k1, k2 : float
        As in :func:`speed_for_thrust_coef` and :func:`steady_voltage_coef`.
    V_cap : float
        Voltage limit [V], ``>= 0``.
    """
    V = steady_voltage_coef(speed_for_thrust_coef(T, inv_Tnn), k1, k2)
    return min(max(V, -V_cap), V_cap)


@jit
def thrust_voltages(T: np.ndarray, inv_Tnn: np.ndarray, k1: np.ndarray, k2: np.ndarray,
                    V_cap: np.ndarray, out: np.ndarray) -> None:
    """:func:`thrust_voltage_coef` for ``N`` rows of ``m`` thrusts into ``out`` [V].

    Parameters
    ----------
    T : (N, m) ndarray
        Thrusts [N].
    inv_Tnn, k1, k2, V_cap : (m,) ndarray
        Coefficients of each thruster.
    out : (N, m) ndarray
        Filled with the voltages [V].
    """
    for r in range(T.shape[0]):
        for i in range(T.shape[1]):
            out[r, i] = thrust_voltage_coef(T[r, i], inv_Tnn[i], k1[i], k2[i], V_cap[i])


@jit_inline
def directional_law(n: float, k_pos: float, k_neg: float, k3_pos: float,
                    k3_neg: float) -> float:
    """A propeller law with a coefficient per direction: ``k_s |n| n + k3_s n^3`` [N or N m].

    ``s`` is the sign of ``n`` (``k_pos, k3_pos`` for ``n >= 0``). Thrust of an identified
    propeller ``T = Tnn_s n^2 + Tn3_s n^3`` signed by the direction (paper Eq. 7 with a
    speed-dependent, direction-dependent coefficient; docs/identification.rst), or its load
    torque with ``k3 = 0`` (Eq. 8). With ``k_pos = k_neg`` and ``k3 = 0`` it equals
    :func:`signed_square` bit for bit (``k_neg + 0 = k_neg``, ``x + 0 n^3 = x``).

    Parameters
    ----------
    n : float or ndarray
        Propeller speed [rps].
    k_pos, k_neg : float or ndarray
        ``Tnn`` [N/rps^2] (or ``Qnn`` [N m/rps^2]) forward and reverse.
    k3_pos, k3_neg : float or ndarray
        ``Tn3`` [N/rps^3] forward and reverse, ``>= 0`` (0 for a torque).
    """
    forward = n >= 0.0
    k = k_neg + (k_pos - k_neg) * forward
    k3 = k3_neg + (k3_pos - k3_neg) * forward
    return k * np.abs(n) * n + k3 * n * n * n


@jit
def speed_for_thrust_dir(T: float, inv_pos: float, inv_neg: float, r_pos: float,
                         r_neg: float) -> float:
    """Propeller speed for thrust ``T`` under :func:`directional_law` [rps].

    With ``x = T / Tnn_s`` and ``r_s = Tn3_s / Tnn_s`` the magnitude ``m = |n|`` solves
    ``m^2 + r_s m^3 = |x|``; for ``r_s = 0`` that is :func:`speed_for_thrust_coef`
    exactly. Otherwise Newton's method from ``sqrt(|x|)``, an upper bound since ``r_s >= 0``;
    the left side is convex and increasing for ``m > 0``, so the iterates fall monotonically
    to the root (stopped at a relative step of 1e-14 or after 40 steps).

    Parameters
    ----------
    T : float
        Thrust [N].
    inv_pos, inv_neg : float
        ``1 / (e Tnn)`` forward and reverse [rps^2/N].
    r_pos, r_neg : float
        ``Tn3 / Tnn`` forward and reverse [1/rps], ``>= 0``.
    """
    inv = inv_pos if T >= 0.0 else inv_neg
    r = r_pos if T >= 0.0 else r_neg
    x = T * inv
    m = math.sqrt(abs(x))
    if r != 0.0 and m > 0.0:
        target = abs(x)
        for _ in range(40):
            f = m * m * (1.0 + r * m) - target
            step = f / (m * (2.0 + 3.0 * r * m))
            m -= step
            if abs(step) <= 1e-14 * m:
                break
    return math.copysign(m, x)


@jit
def thrust_voltage_dir_coef(T: float, inv_pos: float, inv_neg: float, r_pos: float,
                            r_neg: float, k1: float, k2_pos: float, k2_neg: float,
                            V_cap: float) -> float:
    """:func:`thrust_voltage_coef` for a thruster with coefficients per direction [V].

    The steady voltage ``n (k1 + k2_s |n|)`` (:func:`steady_voltage_coef`) of
    :func:`speed_for_thrust_dir`, clipped to ``+-V_cap``; ``k1 = 2 pi Km + 2 pi B Ra / Km``
    with viscous friction ``B``, ``k2_s = Ra Qnn_s / Km``. With equal coefficients and
    ``r = 0`` it is :func:`thrust_voltage_coef` operation for operation.

    Parameters
    ----------
    T : float
        Thrust [N].
    inv_pos, inv_neg, r_pos, r_neg : float
        As in :func:`speed_for_thrust_dir`.
    k1 : float
        [V/rps].
    k2_pos, k2_neg : float
        [V/rps^2] forward and reverse.
    V_cap : float
        Voltage limit [V], ``>= 0``.
    """
    n = speed_for_thrust_dir(T, inv_pos, inv_neg, r_pos, r_neg)
    V = steady_voltage_coef(n, k1, k2_pos if n >= 0.0 else k2_neg)
    return min(max(V, -V_cap), V_cap)


@jit
def thrust_voltages_dir(T: np.ndarray, inv_pos: np.ndarray, inv_neg: np.ndarray,
                        r_pos: np.ndarray, r_neg: np.ndarray, k1: np.ndarray,
                        k2_pos: np.ndarray, k2_neg: np.ndarray, V_cap: np.ndarray,
                        out: np.ndarray) -> None:
    """:func:`thrust_voltage_dir_coef` for ``N`` rows of ``m`` thrusts into ``out`` [V]."""
    for r in range(T.shape[0]):
        for i in range(T.shape[1]):
            out[r, i] = thrust_voltage_dir_coef(T[r, i], inv_pos[i], inv_neg[i], r_pos[i],
                                                r_neg[i], k1[i], k2_pos[i], k2_neg[i],
                                                V_cap[i])


# ---------------------------------------------------------------------------------------
# The rotor over an interval of held voltage
# ---------------------------------------------------------------------------------------
@jit_inline
def rotor_accel(n: float, aV: float, b: float, c: float) -> float:
    """Rotor acceleration ``dn/dt = a V - b n - c |n| n`` [rps/s] (paper Eq. 11 divided by
    ``2 pi Jp``, with Eqs. 8, 10 and 12 substituted; coefficients of
    :func:`rotor_coefficients`).

    Parameters
    ----------
    n : float
        Propeller speed [rps].
    aV : float
        ``a V``: coefficient times held voltage [rps/s].
    b, c : float
        Coefficients [1/s], [1/rps].
    """
    return aV - b * n - signed_square(n, c)


@jit
def _m_branch(m0: float, u: float, b: float, c: float, t: float) -> float:
    """``m(t)`` for ``dm/dt = u - b m - c m^2``, ``m(0) = m0 >= 0``, while ``m >= 0``."""
    D = b * b + 4.0 * c * u
    if D > 0.0:
        k = math.sqrt(D)
        m1 = 2.0 * u / (b + k)  # equilibrium, written without cancellation (valid for c = 0)
        d0 = m0 - m1
        return m1 + d0 * k * math.exp(-k * t) / (k - c * d0 * math.expm1(-k * t))
    # D <= 0 (needs u < 0 and c > 0): y = m + b/2c obeys dy/dt = -c (y^2 + w^2).
    w = math.sqrt(-D) / (2.0 * c)
    y0 = m0 + b / (2.0 * c)
    if w == 0.0:
        y = y0 / (1.0 + c * y0 * t)
    else:
        y = w * math.tan(math.atan(y0 / w) - c * w * t)
    return y - b / (2.0 * c)


@jit
def _time_to(m0: float, u: float, b: float, c: float, mt: float) -> float:
    """Time at which ``m`` of :func:`_m_branch` reaches ``mt`` [s] (``mt`` between ``m0``
    and the branch's end: its equilibrium, or 0 when ``u < 0``); ``inf`` if it does not.

    Inverting the exponential form, ``e^{-kt} = d (k + c d0) / (d0 (k + c d))`` with
    ``d = mt - m1``; the tangent form, ``t = (atan(y0/w) - atan(yt/w)) / (c w)``.
    """
    if mt == m0:
        return 0.0
    if b == 0.0 and c == 0.0:  # dm/dt = u
        t = (mt - m0) / u if u != 0.0 else math.inf
    else:
        D = b * b + 4.0 * c * u
        if D > 0.0:
            k = math.sqrt(D)
            m1 = 2.0 * u / (b + k)
            d0 = m0 - m1
            d = mt - m1
            num = d * (k + c * d0)
            den = d0 * (k + c * d)
            if den == 0.0 or not num / den > 0.0:  # at or beyond the equilibrium
                return math.inf
            t = -math.log(num / den) / k
        else:
            w = math.sqrt(-D) / (2.0 * c)
            y0 = m0 + b / (2.0 * c)
            yt = mt + b / (2.0 * c)
            if w == 0.0:
                t = 1.0 / (c * yt) - 1.0 / (c * y0)
            else:
                t = (math.atan(y0 / w) - math.atan(yt / w)) / (c * w)
    if not t >= 0.0:  # NaN or negative: not reached on this branch
        return math.inf
    return t


@jit
def rotor_speed(n0: float, V: float, t: float, a: float, b: float, c: float) -> float:
    """Exact speed of one rotor ``t >= 0`` seconds into a hold at voltage ``V`` [rps].

    The solution of ``dn/dt = a V - b n - c |n| n`` (:func:`rotor_accel`). On a branch of
    constant sign ``s`` of ``n``, ``m = |n|`` obeys the Riccati equation
    ``dm/dt = u - b m - c m^2`` with ``u = s a V``. With ``D = b^2 + 4 c u > 0`` and
    ``k = sqrt(D)`` the distance to the equilibrium ``m1 = 2 u / (b + k)`` obeys a Bernoulli
    equation, so ``m(t) = m1 + d0 k e^{-kt} / (k + c d0 (1 - e^{-kt}))`` with
    ``d0 = m0 - m1``; for ``D <= 0`` the tangent form applies. When ``u < 0`` the speed
    reaches zero in finite time; the solution continues on the other branch from ``n = 0``.

    Parameters
    ----------
    n0 : float
        Speed at the start of the hold [rps].
    V : float
        Held voltage [V].
    t : float
        Time since the start of the hold [s].
    a, b, c : float
        Coefficients [rps/(V s)], [1/s], [1/rps]; ``b > 0``, ``c >= 0`` (or ``b = 0``,
        ``c > 0``).

    Returns
    -------
    float
        ``n(t)`` [rps].
    """
    return rotor_speed_dir(n0, V, t, a, b, c, c)


@jit
def rotor_speed_dir(n0: float, V: float, t: float, a: float, b: float, c_pos: float,
                    c_neg: float) -> float:
    """:func:`rotor_speed` with a load-torque coefficient for each direction of rotation [rps].

    The solution of ``dn/dt = a V - b n - c_s |n| n`` with ``c_s = c_pos`` while ``n > 0``
    and ``c_neg`` while ``n < 0`` (a propeller whose torque coefficient differs in reverse);
    each branch of constant sign is the Riccati solution of :func:`rotor_speed` with its
    own coefficient, joined at the zero crossing. With ``c_pos = c_neg`` it is
    :func:`rotor_speed` operation for operation.

    Parameters
    ----------
    n0, V, t, a, b : float
        As in :func:`rotor_speed`.
    c_pos, c_neg : float
        ``c`` [1/rps] for positive and for negative speed, ``>= 0``.

    Returns
    -------
    float
        ``n(t)`` [rps].
    """
    if n0 != 0.0:
        s = 1.0 if n0 > 0.0 else -1.0
    elif V > 0.0:
        s = 1.0
    elif V < 0.0:
        s = -1.0
    else:
        s = 0.0
    m0 = abs(n0)
    u = s * a * V
    c = c_neg if s < 0.0 else c_pos
    if u < 0.0 and m0 > 0.0:  # the voltage reverses the rotor
        tz = _time_to(m0, u, b, c, 0.0)
        if t <= tz:
            return s * _m_branch(m0, u, b, c, t)
        c_other = c_pos if s < 0.0 else c_neg
        return -s * _m_branch(0.0, -u, b, c_other, t - tz)
    k = math.sqrt(b * b + 4.0 * c * u)
    m1 = 2.0 * u / (b + k)
    d0 = m0 - m1
    kt = k * t
    m = m1 + d0 * k * math.exp(-kt) / (k - c * d0 * math.expm1(-kt))
    return s * m


@jit
def _speed_in(n0: float, u: float, b: float, c: float, t: float) -> float:
    """:func:`rotor_speed` for ``dn/dt = u - b n - c |n| n`` (``u = a V``), also for the
    constant drive ``b = c = 0`` of a current-limited rotor without load torque."""
    if b == 0.0 and c == 0.0:
        return n0 + u * t
    return rotor_speed(n0, u, t, 1.0, b, c)


@jit
def _time_to_speed(n0: float, nt: float, u: float, b: float, c: float) -> float:
    """Time at which ``dn/dt = u - b n - c |n| n`` from ``n0`` reaches ``nt`` [s] (``inf``
    if it does not), through ``n = 0`` when the two differ in sign."""
    if n0 >= 0.0 and nt >= 0.0 and not (n0 == 0.0 and u < 0.0):
        return _time_to(n0, u, b, c, nt)
    if n0 <= 0.0 and nt <= 0.0:
        return _time_to(-n0, -u, b, c, -nt)
    if n0 > 0.0:  # to 0 on the positive branch, then on the negative one
        return _time_to(n0, u, b, c, 0.0) + _time_to(0.0, -u, b, c, -nt)
    return _time_to(-n0, -u, b, c, 0.0) + _time_to(0.0, u, b, c, nt)


@jit
def rotor_speed_limited(n0: float, V: float, t: float, a: float, b: float, c: float,
                        k_emf: float, Ra: float, I_max: float) -> float:
    """Exact speed of one rotor ``t`` seconds into a hold at ``V`` behind a current-limiting
    driver (:func:`driver_voltage_coef`) [rps].

    While the limit acts, the current is ``+-I_max``, so the motor torque is constant and
    ``dn/dt = +-a Ra I_max - c |n| n`` (the back-EMF term cancels: ``b = a 2 pi Km``); else
    the rotor follows :func:`rotor_speed`. ``n`` moves monotonically toward the one
    equilibrium of this continuous field, so it passes each of the two speeds
    ``(V -+ Ra I_max) / (2 pi Km)`` where the limit starts or stops acting at most once:
    at most three pieces, each in closed form, joined at those speeds. With
    ``I_max = inf`` this is :func:`rotor_speed`.

    Parameters
    ----------
    n0, V, t, a, b, c : float
        As in :func:`rotor_speed`.
    k_emf : float
        ``2 pi Km`` [V/rps].
    Ra : float
        Armature resistance [ohm] (of the true condition; ``b = a k_emf``).
    I_max : float
        Current limit [A], positive (``inf`` for none).

    Returns
    -------
    float
        ``n(t)`` [rps].
    """
    if I_max == math.inf:
        return rotor_speed(n0, V, t, a, b, c)
    n_low = (V - Ra * I_max) / k_emf  # below it the current is above +I_max
    n_high = (V + Ra * I_max) / k_emf  # above it the current is below -I_max
    drive = a * Ra * I_max
    i0 = armature_current_coef(n0, V, k_emf, Ra)
    region = 1 if i0 > I_max else (-1 if i0 < -I_max else 0)
    n = n0
    left = t
    for _ in range(3):
        if region == 0:  # within the limit; leaves it only if its equilibrium lies outside
            n_eq = rotor_speed(n, V, math.inf, a, b, c)
            if n_eq < n_low:
                nb, next_region = n_low, 1
            elif n_eq > n_high:
                nb, next_region = n_high, -1
            else:
                return rotor_speed(n, V, left, a, b, c)
            tb = _time_to_speed(n, nb, a * V, b, c)
            if tb >= left:
                return rotor_speed(n, V, left, a, b, c)
        else:  # current at +-I_max: leaves the limit only if its equilibrium lies inside
            u = drive if region == 1 else -drive
            nb = n_low if region == 1 else n_high
            n_eq = _speed_in(n, u, 0.0, c, math.inf)
            if (n_eq <= nb) if region == 1 else (n_eq >= nb):
                return _speed_in(n, u, 0.0, c, left)
            tb = _time_to_speed(n, nb, u, 0.0, c)
            if tb >= left:
                return _speed_in(n, u, 0.0, c, left)
            next_region = 0
        n, left, region = nb, left - tb, next_region
    return n


@jit
def rotor_speeds(n0: np.ndarray, V: np.ndarray, t: float, a: np.ndarray, b: np.ndarray,
                 c: np.ndarray, out: np.ndarray) -> None:
    """:func:`rotor_speed` for ``m`` rotors at one time ``t`` [s] into ``out`` [rps].

    Parameters
    ----------
    n0, V : (m,) ndarray
        Speeds at the start of the hold [rps] and held voltages [V].
    t : float
        Time since the start of the hold [s].
    a, b, c : (m,) ndarray
        Coefficients [rps/(V s)], [1/s], [1/rps].
    out : (m,) ndarray
        Filled with the speeds (may be ``n0`` itself).
    """
    for i in range(n0.shape[0]):
        out[i] = rotor_speed(n0[i], V[i], t, a[i], b[i], c[i])


@jit
def rotor_speed_grid(n0: np.ndarray, V: np.ndarray, t: np.ndarray, a: np.ndarray,
                      b: np.ndarray, c: np.ndarray, out: np.ndarray) -> None:
    """:func:`rotor_speed` for ``m`` rotors at ``k`` times into ``out`` ``(m, k)``."""
    for i in range(n0.shape[0]):
        for j in range(t.shape[0]):
            out[i, j] = rotor_speed(n0[i], V[i], t[j], a[i], b[i], c[i])


@jit
def rotor_rk4(n: np.ndarray, V: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray,
              dt: float, max_step: float, jammed: np.ndarray, out: np.ndarray) -> None:
    """Rotor speeds after ``dt`` under held voltages, by classical RK4 sub-steps.

    Integrates :func:`rotor_accel` with ``max(1, ceil(dt / max_step))`` equal sub-steps; a
    jammed rotor is at 0 at the end. An integrator independent of the closed form, for
    open-loop runs that check a model built on the closed form.

    Parameters
    ----------
    n, V : (m,) ndarray
        Speeds at the start [rps] and held voltages [V].
    a, b, c : (m,) ndarray
        Coefficients [rps/(V s)], [1/s], [1/rps].
    dt : float
        Step [s].
    max_step : float
        Largest sub-step [s].
    jammed : (m,) bool ndarray
        Rotors held at rest.
    out : (m,) ndarray
        Filled with the speeds at the end [rps] (may be ``n`` itself).
    """
    k = max(1, math.ceil(dt / max_step - 1e-9))
    h = dt / k
    hh = 0.5 * h
    h6 = h / 6.0
    for i in range(n.shape[0]):
        aV = a[i] * V[i]
        bi = b[i]
        ci = c[i]
        x = n[i]
        for _ in range(k):
            k1 = rotor_accel(x, aV, bi, ci)
            k2 = rotor_accel(x + hh * k1, aV, bi, ci)
            k3 = rotor_accel(x + hh * k2, aV, bi, ci)
            k4 = rotor_accel(x + h * k3, aV, bi, ci)
            x = x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[i] = 0.0 if jammed[i] else x


@jit
def rotor_series_rk4(V: np.ndarray, dt: float, coef: np.ndarray, jammed: np.ndarray,
                     t_fault: float, max_step: float, n: np.ndarray,
                     faulty: np.ndarray) -> None:
    """Open-loop rotor speeds under sampled voltages, a fault switching the plant once.

    Sample ``k`` holds ``V[k]`` over ``(t_k-1, t_k]`` (``t_k = k dt``); each interval is
    integrated by :func:`rotor_rk4`, split at ``t_fault`` when it falls inside (to 1e-12 s),
    with the nominal coefficients before and the faulty ones after.

    Parameters
    ----------
    V : (N, m) ndarray
        Held voltages; row 0 is unused [V].
    dt : float
        Sample period [s].
    coef : (2, 3, m) ndarray
        ``a, b, c`` of the nominal (0) and faulty (1) condition.
    jammed : (2, m) bool ndarray
        Jammed rotors in each condition.
    t_fault : float
        Fault time [s]; ``inf`` for none.
    max_step : float
        Largest RK4 sub-step [s].
    n : (N, m) ndarray
        Row 0 holds the initial speeds [rps]; rows 1.. are filled.
    faulty : (N,) bool ndarray
        Filled: whether the plant at the end of interval ``k`` is the faulty one.
    """
    N, m = V.shape
    x = np.empty(m)
    faulty[0] = False
    for k in range(1, N):
        t0 = (k - 1) * dt
        t1 = k * dt
        for i in range(m):
            x[i] = n[k - 1, i]
        if t0 < t_fault < t1 - 1e-12:
            rotor_rk4(x, V[k], coef[0, 0], coef[0, 1], coef[0, 2], t_fault - t0, max_step,
                      jammed[0], x)
            rotor_rk4(x, V[k], coef[1, 0], coef[1, 1], coef[1, 2], t1 - t_fault, max_step,
                      jammed[1], x)
            faulty[k] = True
        else:
            c = 1 if t0 >= t_fault - 1e-12 else 0
            rotor_rk4(x, V[k], coef[c, 0], coef[c, 1], coef[c, 2], t1 - t0, max_step,
                      jammed[c], x)
            faulty[k] = c == 1
        for i in range(m):
            n[k, i] = x[i]
