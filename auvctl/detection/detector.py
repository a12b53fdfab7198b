"""The online current-based fault detector: its settings, the nominal voltage-driven rotor
model it compares with, the :class:`Detection` record, and the health estimator that puts
it in the closed loop.

Each residual ``r = i - i_expected`` (channels ``"V"`` and ``"E"``, see :mod:`auvctl.detection`)
is low-pass filtered (two cascaded first-order filters of time constant ``filter_time``) and
compared with a band ``offset + relative |i_V|`` around zero: the offset is ``k_sigma``
standard deviations of the filtered residual under the stated sensor noise, the relative part
covers model error (an unknown +-10 % in ``Qnn`` moves the current by about 10 %). A thruster
whose filtered residual stays outside its band for ``hold_time`` seconds is declared faulty,
and its kind is isolated by :func:`auvctl.detection.signatures.classify_fault`.

Thrusters are 0-based in code and ``T1..Tm`` in every message.

References
----------
Rauber et al., Eqs. 10-13. PX4 User Guide, "Safety: Motor Failure Trigger" (parameters
``MOTFAIL_C2T``, ``MOTFAIL_OFF``, ``MOTFAIL_TIME``; earlier ``FD_ACT_MOT_THR``,
``FD_ACT_MOT_C2T``, ``FD_ACT_MOT_TOUT``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..config import MAX_MAGNITUDE
from ..exceptions import InputError, ParameterError
from ..faults import ThrusterCondition
from ..health import ThrusterHealth, ThrusterMeasurement
from ..identification import ThrusterModel, esc_supply_current
from ..params import Vehicle
from ..rotor import rotor_speed_dir, rotor_speeds
from ..thruster import (
    TWO_PI,
    ThrusterParams,
    armature_current,
    per_thruster,
    propeller_torque,
)
from .noise import SensorNoise
from .signatures import classify_fault

__all__ = [
    "VoltageDrivenModel",
    "DetectorSettings",
    "Detection",
    "cascade_gain",
    "CurrentFaultDetector",
    "DetectorHealthEstimator",
]


class VoltageDrivenModel:
    """The nominal rotor model driven by the applied voltage: the current given V alone.

    Parameters
    ----------
    p : ThrusterParams
        Nominal thruster parameters (scalars or ``(m,)`` arrays).
    m : int
        Number of thrusters.
    n0 : float or (m,) array_like, default 0
        Initial model speed [rps].

    Attributes
    ----------
    n : (m,) ndarray
        The model's speed [rps].
    """

    def __init__(self, p: ThrusterParams, m: int, n0: ArrayLike = 0.0) -> None:
        self.p = p
        self.m = m
        self._coef = tuple(np.array(per_thruster(x, m), dtype=float)  # writable, for Numba
                           for x in ThrusterCondition.nominal(m).rotor_coefficients(p))
        # An identified propeller's reverse load torque (auvctl.rotor.rotor_speed_dir).
        self._c_neg = (self._coef[2] * p.reverse_coefficients(m)[1] / per_thruster(p.Qnn, m)
                       if p.directional else None)
        self.n = np.array(per_thruster(n0, m))

    def reset(self, n0: ArrayLike = 0.0) -> None:
        """Set the model speed to ``n0`` [rps].

        Parameters
        ----------
        n0 : float or (m,) array_like
            Speed [rps].
        """
        self.n = np.array(per_thruster(n0, self.m))

    def step(self, V: ArrayLike, dt: float) -> NDArray[np.float64]:
        """Advance over ``dt`` [s] under voltages ``V`` [V]; return the expected current [A].

        Parameters
        ----------
        V : (m,) array_like
            Voltages applied over the step [V].
        dt : float
            Step [s].

        Returns
        -------
        (m,) ndarray
            ``(V - 2 pi Km n_model) / Ra`` at the end of the step [A].
        """
        V = np.array(per_thruster(V, self.m), dtype=float)
        a, b, c = self._coef
        # The held-voltage rotor equation has a closed-form solution (a Riccati equation;
        # auvctl.thruster.rotor_speed_zoh): exact, and 7 times cheaper than RK4 sub-steps.
        # Evaluated compiled, one call per step.
        n = np.empty(self.m)
        if self._c_neg is None:
            rotor_speeds(self.n, V, float(dt), a, b, c, n)
        else:
            for j in range(self.m):
                n[j] = rotor_speed_dir(self.n[j], V[j], float(dt), a[j], b[j], c[j],
                                       self._c_neg[j])
        self.n = n
        return armature_current(self.n, V, self.p)


@dataclass(frozen=True)
class DetectorSettings:
    """Settings of :class:`CurrentFaultDetector`.

    Attributes
    ----------
    sensors : {"current+speed", "current"}, default "current+speed"
        What the detector measures: the current and the propeller speed (channels ``V`` and
        ``E``), or the current alone (channel ``V`` only; kinds only in groups).
    filter_time : float, default 0.2
        Time constant of each of the two cascaded first-order low-pass filters on the
        residuals [s]. The cascade reaches half a step after ``1.68 filter_time``.
    k_sigma : float, default 5
        Threshold offset in standard deviations of the filtered residual under the design
        noise (``sigma_current``, ``sigma_speed``) [-]. 5 sigma: a single filtered sample
        exceeds it with probability 6e-7; with the hold time, false alarms from noise alone
        are not seen in 10^4 hours of 10 Hz samples.
    relative : float, default 0.15
        Threshold part proportional to the expected current ``|i_V|`` [-]: covers model
        error (a +-10 % error in ``Qnn`` or ``Ra`` moves the current by up to about 10 %).
    hold_time : float, default 0.5
        How long a residual must stay outside its band before the fault is declared [s]
        (PX4's ``MOTFAIL_TIME``).
    min_voltage : float, default 0
        Below this ``|V|`` [V] the check is suspended (PX4's ``FD_ACT_MOT_THR``). 0 checks
        always: the model-based band already widens nothing at low load, and a jammed rotor
        shows even at a small voltage.
    latch : bool, default True
        Keep a declared fault (PX4 clears it when the condition clears; see the module
        notes for why a reconfiguring allocator needs a latch).
    sigma_current : float, default 0.1
        Current-sensor noise the thresholds are designed for [A].
    sigma_speed : float, default 0.02
        Speed-sensor noise the thresholds are designed for [rps].
    policy : {"exclude", "estimate"}, default "exclude"
        What the allocator is told: ``"exclude"`` marks every declared thruster as failed
        (effectiveness 0, the paper's reconfiguration); ``"estimate"`` reports the estimated
        effectiveness of a damaged propeller and excludes the other kinds.
    """

    sensors: Literal["current+speed", "current"] = "current+speed"
    filter_time: float = 0.2
    k_sigma: float = 5.0
    relative: float = 0.15
    hold_time: float = 0.5
    min_voltage: float = 0.0
    latch: bool = True
    sigma_current: float = 0.1
    sigma_speed: float = 0.02
    policy: Literal["exclude", "estimate"] = "exclude"

    def __post_init__(self) -> None:
        if self.sensors not in ("current+speed", "current"):
            raise ParameterError(f"DetectorSettings: sensors: expected 'current+speed' or "
                                 f"'current', got {self.sensors!r}")
        if self.policy not in ("exclude", "estimate"):
            raise ParameterError(f"DetectorSettings: policy: expected 'exclude' or "
                                 f"'estimate', got {self.policy!r}")
        for f in fields(self):
            if f.name in ("sensors", "policy", "latch"):
                continue
            value = getattr(self, f.name)
            positive = f.name in ("filter_time",)
            if (isinstance(value, bool) or not isinstance(value, int | float)
                    or not math.isfinite(value) or value < 0 or (positive and value == 0)
                    or value > MAX_MAGNITUDE):
                raise ParameterError(
                    f"DetectorSettings: {f.name}: expected a "
                    f"{'positive' if positive else 'non-negative'} finite number "
                    f"<= {MAX_MAGNITUDE:g}, got {value!r}")
            object.__setattr__(self, f.name, float(value))


@dataclass(frozen=True)
class Detection:
    """A fault the detector declared.

    Attributes
    ----------
    thruster : int
        0-based thruster index (``T1`` is 0).
    time : float
        Declaration time [s].
    onset : float
        When the residual first left its band, ``time - hold_time`` [s].
    channel : str
        Which residual tripped first: ``"V"`` (given V alone) or ``"E"`` (given V and n).
    kind : str
        Isolated kind (a key of :data:`auvctl.faults.FAULT_KINDS`), or ``"unknown"`` when the
        signals leave more than one candidate.
    candidates : tuple of str
        The kinds consistent with the signals.
    estimates : dict
        Quantities estimated over the hold window: ``load_ratio`` (measured over nominal
        load torque [-]), ``current_ratio`` (measured over expected current [-]),
        ``resistance_scale`` [-] where meaningful.
    """

    thruster: int
    time: float
    onset: float
    channel: str
    kind: str
    candidates: tuple[str, ...]
    estimates: dict = field(default_factory=dict)

    def describe(self) -> str:
        """Text such as ``"T4 lost_propeller at 101.2 s (V channel)"``."""
        kind = self.kind if self.kind != "unknown" else "/".join(self.candidates)
        return f"T{self.thruster + 1} {kind} at {self.time:.3g} s ({self.channel} channel)"


def cascade_gain(alpha: float) -> float:
    """Noise gain (output sd over white-input sd) of the detector's residual filter.

    The filter is two cascaded first-order stages ``y_k = y_{k-1} + alpha (u_k - y_{k-1})``:
    the impulse response is ``alpha^2 (k+1) beta^k`` with ``beta = 1 - alpha``, so the sum of
    its squares is ``alpha^4 (1 + x) / (1 - x)^3`` with ``x = beta^2``.

    Parameters
    ----------
    alpha : float
        Filter gain per sample, ``dt / (filter_time + dt)``, in ``(0, 1]`` [-].

    Returns
    -------
    float
        Standard deviation of the filtered white noise per unit input deviation [-].
    """
    x = (1.0 - alpha) ** 2
    return math.sqrt(alpha**4 * (1.0 + x) / (1.0 - x) ** 3)


class CurrentFaultDetector:
    """Per-thruster filtered current residuals, thresholds with hold times, isolation.

    Parameters
    ----------
    p : ThrusterParams
        Nominal thruster parameters (what the designer knows; the plant may differ).
    m : int
        Number of thrusters.
    settings : DetectorSettings, optional
        Thresholds, filter, hold time, sensors.
    record : bool, default False
        Keep the time history of residuals and bands in :attr:`history` (for figures).
    esc : ThrusterModel, optional
        The identified thruster of an ESC-driven vehicle: the detector then compares the
        supply currents it is given with the identified model's (duty x motor current +
        the ESC's quiescent current, :meth:`expected`).
    supply_V : float, optional
        The ESC supply voltage [V] (with ``esc``).

    Attributes
    ----------
    detections : list of Detection
        Every fault declared so far, in time order.
    declared : (m,) bool ndarray
        Thrusters currently declared faulty.
    history : dict of list
        With ``record=True``: ``t``, ``i``, ``i_V``, ``r_V``, ``band_V``, ``r_E``,
        ``band_E`` (each entry an ``(m,)`` array) [s, A].
    """

    def __init__(self, p: ThrusterParams, m: int, settings: DetectorSettings | None = None,
                 record: bool = False, esc: ThrusterModel | None = None,
                 supply_V: float | None = None) -> None:
        self.p = p
        self.esc = esc
        self.supply_V = supply_V
        self.m = int(m)
        self.settings = settings or DetectorSettings()
        self.record = record
        self._Km = per_thruster(p.Km, self.m)
        self._Ra = per_thruster(p.Ra, self.m)
        self.model = VoltageDrivenModel(p, self.m)
        self.reset()

    # -- state -------------------------------------------------------------------------
    def reset(self, t0: float = 0.0, n0: ArrayLike = 0.0) -> None:
        """Start over at time ``t0`` [s] with the model speed ``n0`` [rps].

        Parameters
        ----------
        t0 : float
            Start time [s].
        n0 : float or (m,) array_like
            Initial speed of the voltage-driven model [rps] (0: thrusters at rest).
        """
        m = self.m
        self.model.reset(n0)
        self._t = float(t0)
        self._f = {k: np.zeros((2, m)) for k in ("V", "E", "scale")}
        self._flag_since = np.full(m, np.nan)
        self._n_first = np.zeros(m)
        self._flag_channel = np.array([""] * m, dtype=object)
        self._sums = np.zeros((9, m))
        self.declared = np.zeros(m, dtype=bool)
        self.detections: list[Detection] = []
        self._latest: dict[int, Detection] = {}
        self._gain: tuple[float, float] | None = None
        self.history: dict[str, list] = {k: [] for k in
                                          ("t", "i", "i_V", "r_V", "band_V", "r_E", "band_E")}

    @property
    def time(self) -> float:
        """Time of the latest sample (or of the reset) [s]."""
        return self._t

    @property
    def uses_speed(self) -> bool:
        """Whether the speed measurement is used (``sensors == "current+speed"``)."""
        return self.settings.sensors == "current+speed"

    def _filter(self, key: str, u: NDArray, alpha: float) -> NDArray:
        f = self._f[key]
        f[0] += alpha * (u - f[0])
        f[1] += alpha * (f[0] - f[1])
        return f[1]

    # -- one sample --------------------------------------------------------------------
    def expected(self, V: NDArray, motor_current: NDArray) -> NDArray:
        """The measured quantity the model predicts for motor voltages ``V`` [V] and motor
        currents ``motor_current`` [A]: the motor current itself, or for an ESC-driven
        thruster (``esc`` given) the ESC's supply current ``(V / V_s) i_m + I_0``
        (:func:`auvctl.identification.esc_supply_current`)."""
        if self.esc is None:
            return motor_current
        return esc_supply_current(V / self.supply_V, motor_current,
                                  self.esc.esc.quiescent_current_A)

    def update(self, t: float, V: ArrayLike, current: ArrayLike,
               n: ArrayLike | None = None, armed: bool = True) -> list[Detection]:
        """Process one sample; return the faults declared at this sample.

        Parameters
        ----------
        t : float
            Sample time [s]; later than the previous one.
        V : (m,) array_like
            Voltages applied since the previous sample [V].
        current : (m,) array_like
            Measured currents at ``t`` [A]: armature currents, or for an ESC-driven
            thruster (``esc`` given) the supply currents (:meth:`expected`).
        n : (m,) array_like, optional
            Measured propeller speeds at ``t`` [rps]; required when the settings use the
            speed.
        armed : bool, default True
            With False the filters and the model run but nothing is declared and the hold
            timers stay at zero (to warm a detector up before an evaluation window).

        Returns
        -------
        list of Detection
            Newly declared faults (empty most of the time).
        """
        s = self.settings
        dt = float(t) - self._t
        if not dt > 0:
            raise InputError(f"CurrentFaultDetector.update: time {t!r} s is not after the "
                             f"previous sample at {self._t!r} s")
        if self.uses_speed and n is None:
            raise InputError("CurrentFaultDetector.update: the settings use the speed "
                             "(sensors='current+speed') but no speed n was given")
        self._t = float(t)
        m = self.m
        V = np.array(per_thruster(V, m))
        i = np.array(per_thruster(current, m))
        i_V = self.expected(V, self.model.step(V, dt))
        alpha = dt / (s.filter_time + dt)
        if self._gain is None:
            g = cascade_gain(alpha)
            sd_E = math.hypot(s.sigma_current, float(np.max(
                TWO_PI * self._Km / self._Ra)) * s.sigma_speed)
            self._gain = (g * s.sigma_current, g * sd_E)
        off_V, off_E = (s.k_sigma * self._gain[0], s.k_sigma * self._gain[1])
        # The relative band covers model error in the motor current; an ESC's own draw
        # (quiescent, identified separately) is not scaled with it.
        quiescent = 0.0 if self.esc is None else self.esc.esc.quiescent_current_A
        scale = self._filter("scale", np.abs(i_V - quiescent), alpha)
        rV = self._filter("V", i - i_V, alpha)
        band_V = off_V + s.relative * scale
        out_V = np.abs(rV) > band_V
        if self.uses_speed:
            n = np.array(per_thruster(n, m))
            i_E = self.expected(V, armature_current(n, V, self.p))
            rE = self._filter("E", i - i_E, alpha)
            band_E = off_E + s.relative * scale
            out_E = np.abs(rE) > band_E
        else:
            n = None
            i_E = np.zeros(m)
            rE = np.zeros(m)
            band_E = np.full(m, np.inf)
            out_E = np.zeros(m, dtype=bool)
        active = np.abs(V) >= s.min_voltage
        flag = (out_V | out_E) & active & ~self.declared & armed
        if self.record:
            for key, val in (("t", float(t)), ("i", i), ("i_V", i_V), ("r_V", rV.copy()),
                             ("band_V", band_V), ("r_E", rE.copy()), ("band_E", band_E)):
                self.history[key].append(val)

        new: list[Detection] = []
        # Hold timers and window sums (reset whenever the flag drops).
        started = flag & np.isnan(self._flag_since)
        self._flag_since[started] = float(t)
        if n is not None:
            self._n_first[started] = n[started]
        self._flag_channel[started & out_E] = "E"
        self._flag_channel[started & ~out_E] = "V"
        stopped = ~flag & ~np.isnan(self._flag_since)
        self._flag_since[stopped] = np.nan
        self._sums[:, ~flag] = 0.0
        if np.any(flag):
            n_meas = n if n is not None else np.zeros(m)
            load = propeller_torque(n_meas, self.p) / self._Km
            elec = out_E.astype(float)
            self._sums[:, flag] += np.array([np.ones(m), V, i, i_V, n_meas, self.model.n,
                                             i_E, load, elec])[:, flag]
        due = flag & (float(t) - self._flag_since >= s.hold_time - 1e-9)
        for j in np.flatnonzero(due):
            mV, mi, miV, mn, mnV, miE, mload, melec = self._sums[1:, j] / self._sums[0, j]
            span = float(t) - float(self._flag_since[j])
            inertial = 0.0
            if self.uses_speed and span > 0:
                # Mean dn/dt over the window is exactly (n_end - n_start) / span.
                Jp = float(per_thruster(self.p.Jp, m)[j])
                inertial = (TWO_PI * Jp * (n[j] - self._n_first[j]) / span
                            / float(self._Km[j]))
            kind, cands, est = classify_fault(
                V=mV, i=mi, i_V=miV, n=mn if self.uses_speed else None, n_V=mnV,
                i_E=miE if self.uses_speed else None,
                load_current=mload if self.uses_speed else None,
                electrical_tripped=bool(melec > 0.5),
                tolerance=max(3.0 * s.sigma_current, 0.05 * abs(miV)),
                inertial_current=inertial,
            )
            det = Detection(thruster=int(j), time=float(t), onset=float(self._flag_since[j]),
                            channel=str(self._flag_channel[j]), kind=kind, candidates=cands,
                            estimates=est)
            new.append(det)
            self.detections.append(det)
            self._latest[int(j)] = det
            self.declared[j] = True
            self._flag_since[j] = np.nan
            self._sums[:, j] = 0.0
        if not s.latch:
            # Non-latching (PX4): a declared thruster whose residuals are back in band
            # is cleared.
            back = self.declared & ~(out_V | out_E)
            self.declared[back] = False
        return new

    def health(self, vehicle_or_V_max: Vehicle | ArrayLike) -> ThrusterHealth:
        """The allocator's belief implied by the faults declared so far.

        Parameters
        ----------
        vehicle_or_V_max : Vehicle or (m,) array_like
            The vehicle (for its ``V_max``), or the voltage limits [V] directly.

        Returns
        -------
        ThrusterHealth
            Declared thrusters at effectiveness 0 (policy ``"exclude"``), or at the
            estimated effectiveness of a damaged propeller (policy ``"estimate"``).
        """
        if isinstance(vehicle_or_V_max, Vehicle):
            V_max = vehicle_or_V_max.V_max
        else:
            V_max = per_thruster(vehicle_or_V_max, self.m)
        e = np.ones(self.m)
        for j in np.flatnonzero(self.declared):
            det = self._latest.get(int(j))
            if (self.settings.policy == "estimate" and det is not None
                    and det.kind == "damaged_propeller"):
                e[j] = det.estimates.get("effectiveness", 0.0)
            else:
                e[j] = 0.0
        return ThrusterHealth(e, np.array(V_max))


class DetectorHealthEstimator:
    """A :class:`~auvctl.faults.HealthEstimator` that runs :class:`CurrentFaultDetector`.

    In the closed loop it replaces the oracle: the allocator learns of a fault only when the
    detector declares it from the (noisy) motor currents and speeds.

    Parameters
    ----------
    settings : DetectorSettings, optional
        Detector settings.
    noise : SensorNoise, optional
        Measurement noise added to what the simulator measures (``None``: noise-free).
    params : ThrusterParams, optional
        The detector's model of the thrusters; defaults to the vehicle's nominal ones.
    record : bool, default False
        Keep the detector's residual history.

    Attributes
    ----------
    detector : CurrentFaultDetector or None
        The detector of the current run (set by :meth:`reset`).
    """

    def __init__(self, settings: DetectorSettings | None = None,
                 noise: SensorNoise | None = None, params: ThrusterParams | None = None,
                 record: bool = False) -> None:
        self.settings = settings or DetectorSettings()
        self.noise = noise
        self.params = params
        self.record = record
        self.detector: CurrentFaultDetector | None = None
        self._vehicle: Vehicle | None = None
        self._health: ThrusterHealth | None = None

    @property
    def detections(self) -> list[Detection]:
        """Faults the detector declared in the current run."""
        return [] if self.detector is None else list(self.detector.detections)

    def reset(self, vehicle: Vehicle, t0: float) -> ThrusterHealth:
        """Start a run at ``t0`` [s] for ``vehicle``; return the initial (healthy) belief.

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle.
        t0 : float
            Start time [s].
        """
        self._vehicle = vehicle
        p = self.params if self.params is not None else vehicle.thruster_params
        self.detector = CurrentFaultDetector(p, vehicle.n_thrusters, self.settings,
                                             record=self.record, esc=vehicle.thruster_model,
                                             supply_V=vehicle.supply_V)
        self.detector.reset(t0)
        if self.noise is not None:
            self.noise.reset()
        self._health = ThrusterHealth.healthy(vehicle)
        return self._health

    def update(self, t: float, measurement: ThrusterMeasurement) -> ThrusterHealth:
        """Feed one measurement to the detector; return the allocator's belief.

        Parameters
        ----------
        t : float
            Control instant [s].
        measurement : ThrusterMeasurement
            What the drives measured.
        """
        if self.detector is None or self._vehicle is None:
            raise InputError("DetectorHealthEstimator.update called before reset")
        i, n = measurement.current, measurement.n
        if self._vehicle.has_esc:  # an ESC's power module measures its supply current
            i = self.detector.expected(measurement.V, i)
        if self.noise is not None:
            i, n = self.noise.apply(i, n)
        if float(t) <= self.detector.time:
            return self._health  # the same instant again: nothing new
        new = self.detector.update(t, measurement.V, i, n)
        if new or not self.settings.latch:
            self._health = self.detector.health(self._vehicle)
        return self._health
