"""Fault signatures in the motor current: what each fault kind does to a thruster's current
and speed, and the rules that read the kind back from them (isolation).

In steady state at a fixed voltage ``V`` the faulty motor obeys Eq. 13 with ``dn/dt = 0``
and its fault condition (:class:`auvctl.faults.ThrusterCondition`); :func:`steady_signature`
gives the resulting speed, current and thrust, :data:`SIGNATURES` states them in words, and
:func:`classify_fault` inverts them from signals averaged over a detector's hold window.

References
----------
Rauber et al., Eqs. 10-13.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..faults import condition_for
from ..thruster import TWO_PI, ThrusterParams, armature_current, steady_speed, thrust

__all__ = ["SIGNATURES", "steady_signature", "classify_fault"]

#: Current signature of each fault kind in steady state at a fixed voltage, as the motor
#: equations give it (see :func:`steady_signature` for the numbers).
SIGNATURES = {
    "total": "none: the current is the nominal one (only the thrust is gone)",
    "partial": "none: the current is the nominal one (only the thrust is scaled)",
    "dead": "current drops to zero at once; residual given V and n (E) negative",
    "lost_propeller": "current drops towards the no-load value (zero here); speed rises to "
                      "V / (2 pi Km); E residual zero",
    "jammed": "current rises towards the stall value V / Ra; speed zero; E residual zero",
    "fouled": "current rises (load torque up), speed falls; E residual zero",
    "damaged_propeller": "current falls (load torque down), speed rises slightly; E residual "
                         "zero",
    "flooded": "current changes little (speed is set by the back-EMF), but the E residual "
               "is large: i differs from (V - 2 pi Km n) / Ra",
}


def steady_signature(kind: str, options: dict | None, V: float,
                     p: ThrusterParams) -> dict[str, float]:
    """Steady-state speed, current and thrust of one thruster with a fault, at voltage ``V``.

    Solves Eq. 13 with ``dn/dt = 0`` for the faulty motor in closed form -- ``V = 2 pi Km n +
    (s_R Ra / Km) s_Q Qnn |n| n`` -- and compares with the nominal thruster.

    Parameters
    ----------
    kind : str
        A key of :data:`auvctl.faults.FAULT_KINDS`.
    options : dict or None
        The kind's options.
    V : float
        Applied voltage [V].
    p : ThrusterParams
        Nominal parameters of one thruster (scalars).

    Returns
    -------
    dict
        ``n0, i0, T0`` (nominal speed [rps], current [A], thrust [N]), ``n, i, T`` (faulty)
        and ``di = i - i0`` [A], ``di_rel = di / i0`` [-], ``rE`` (the electrical residual
        ``i - (V - 2 pi Km n) / Ra`` [A]).
    """
    cond = condition_for(1, {0: (kind, options or {})})
    s_T, s_Q = float(cond.thrust_scale[0]), float(cond.torque_scale[0])
    s_R, jam = float(cond.resistance_scale[0]), bool(cond.jammed[0])
    Ra, Km, Qnn = float(p.Ra), float(p.Km), float(p.Qnn)
    n0 = float(steady_speed(V, p))
    i0 = float(armature_current(n0, V, p))
    if jam:
        n = 0.0
    elif s_Q == 0.0:
        n = V / (TWO_PI * Km)
    else:
        n = float(steady_speed(V, replace(p, Ra=s_R * Ra, Qnn=s_Q * Qnn)))
    i = float(armature_current(n, V, replace(p, Ra=s_R * Ra)))
    return {"n0": n0, "i0": i0, "T0": float(thrust(n0, p)), "n": n, "i": i,
            "T": s_T * float(thrust(n, p)), "di": i - i0,
            "di_rel": (i - i0) / i0 if i0 else 0.0,
            "rE": i - float(armature_current(n, V, p))}


def classify_fault(
    *, V: float, i: float, i_V: float, n: float | None, n_V: float, i_E: float | None,
    load_current: float | None, electrical_tripped: bool, tolerance: float,
    inertial_current: float = 0.0,
) -> tuple[str, tuple[str, ...], dict]:
    """Isolate the kind of a fault from window-averaged signals.

    Rules, each following from the motor equations (steady state at a fixed voltage):

    With the speed measured (``n`` given):

    1. rotor stopped while the model turns -- ``|n| < 0.1 |n_V|`` and ``|i| > |i_V|``:
       ``"jammed"`` (``n = 0`` gives ``i = V/Ra``);
    2. the electrical residual tripped (``i`` differs from ``(V - 2 pi Km n)/Ra``): an
       armature fault -- ``"dead"`` if the current is gone (``|i| <= tolerance``), else
       ``"flooded"`` with ``resistance_scale = (V - 2 pi Km n) / (Ra i)``;
    3. otherwise a load fault, read from the load ratio
       ``lambda = (i - 2 pi Jp dn/dt / Km) / (Qnn |n| n / Km)`` (measured over nominal load
       torque, Eq. 11 solved for the load): ``lambda < 0.25`` ``"lost_propeller"``,
       ``< 1`` ``"damaged_propeller"`` (effectiveness about ``lambda``), ``> 1`` ``"fouled"``.

    With the current alone, from the ratio ``iota = i / i_V``: ``iota > 10`` ``jammed`` (the
    stall current is at least 20 times the load current at any voltage up to 24 V);
    ``iota < 0.25`` dead or lost propeller; ``iota < 1`` damaged propeller or flooded;
    otherwise fouled or flooded.

    Parameters
    ----------
    V : float
        Mean applied voltage [V].
    i : float
        Mean measured current [A].
    i_V : float
        Mean current expected given V alone [A].
    n : float or None
        Mean measured speed [rps]; ``None`` without a speed sensor.
    n_V : float
        Mean speed of the voltage-driven model [rps].
    i_E : float or None
        Mean current expected given V and the measured n [A].
    load_current : float or None
        Mean ``Qnn |n| n / Km`` at the measured speed [A].
    electrical_tripped : bool
        Whether the electrical (``E``) residual was outside its band.
    tolerance : float
        Current below which it counts as gone [A].
    inertial_current : float, default 0
        Mean current that accelerated the rotor, ``2 pi Jp mean(dn/dt) / Km`` [A] (from the
        speed change over the window; subtracted before the load ratio is formed).

    Returns
    -------
    kind : str
        The isolated kind, or ``"unknown"``.
    candidates : tuple of str
        Kinds consistent with the signals.
    estimates : dict
        ``current_ratio``, and with speed ``load_ratio`` and (armature faults)
        ``resistance_scale``.
    """
    est: dict[str, float] = {"current_ratio": i / i_V if abs(i_V) > 1e-12 else math.inf}
    if n is not None:
        if abs(n) < 0.1 * abs(n_V) and abs(i) > abs(i_V):
            return "jammed", ("jammed",), est
        if electrical_tripped:
            if abs(i) <= tolerance:
                return "dead", ("dead",), est
            if i_E is not None and abs(i) > 1e-12:
                est["resistance_scale"] = i_E / i
            return "flooded", ("flooded",), est
        i_load = i - inertial_current
        lam = (i_load / load_current if load_current and abs(load_current) > 1e-12
               else math.inf)
        est["load_ratio"] = lam
        if lam < 0.25:
            return "lost_propeller", ("lost_propeller",), est
        if lam < 1.0:
            est["effectiveness"] = max(0.0, min(1.0, lam))
            return "damaged_propeller", ("damaged_propeller",), est
        est["torque_scale"] = lam
        return "fouled", ("fouled",), est
    iota = est["current_ratio"]
    if iota > 10.0:
        return "jammed", ("jammed",), est
    if iota < 0.25:
        cands: tuple[str, ...] = ("dead", "lost_propeller")
    elif iota < 1.0:
        cands = ("damaged_propeller", "flooded")
    else:
        cands = ("fouled", "flooded")
    return "unknown", cands, est
