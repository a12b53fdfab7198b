"""Evaluation of the current-based detector on the thruster alone (open loop): detection
delay, misses, false alarms and isolation over noise seeds, the smallest detectable loss,
ROC-style curves, and the operating points they are run at.

The plant is :func:`auvctl.thruster_runs.simulate_thrusters` (RK4, independent of the
detector's closed-form model); the detector is :class:`auvctl.detection.CurrentFaultDetector`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import make_rng
from ..exceptions import ParameterError
from ..params import Vehicle
from ..thruster import TWO_PI, ThrusterParams, thrust_to_voltage
from ..thruster_runs import ThrusterRun, simulate_thrusters
from .detector import CurrentFaultDetector, Detection, DetectorSettings

__all__ = [
    "run_detector",
    "DetectionStats",
    "operating_points",
    "evaluate_detector",
    "simulate_evaluation_run",
    "smallest_detectable_loss",
    "RocPoint",
    "roc_curve",
]


def run_detector(
    run: ThrusterRun,
    p: ThrusterParams,
    settings: DetectorSettings,
    noise: tuple[float, float] = (0.1, 0.02),
    seeds: ArrayLike | None = None,
    arm_time: float | None = None,
) -> list[Detection | None]:
    """Run :class:`CurrentFaultDetector` over a :class:`ThrusterRun`; first detection per lane.

    Parameters
    ----------
    run : ThrusterRun
        The thrusters' true signals.
    p : ThrusterParams
        The detector's nominal model (scalars).
    settings : DetectorSettings
        Detector settings.
    noise : (float, float), default (0.1, 0.02)
        Standard deviations of the current [A] and speed [rps] noise.
    seeds : (m,) array_like of int, optional
        One seed per lane for ``numpy.random.default_rng`` (default ``0..m-1``).
    arm_time : float, optional
        Declare nothing before this time [s] (the filters and the model still run).

    Returns
    -------
    list
        Per lane, the first :class:`Detection` or ``None``.
    """
    N, m = run.current.shape
    seeds = np.arange(m) if seeds is None else np.asarray(seeds)
    e_i = np.empty((N, m))
    e_n = np.empty((N, m))
    for j, seed in enumerate(seeds):
        rng = make_rng(int(seed), "noise seed")
        e = rng.standard_normal((N, 2))
        e_i[:, j], e_n[:, j] = e[:, 0], e[:, 1]
    i_meas = run.current + noise[0] * e_i
    n_meas = run.n + noise[1] * e_n
    det = CurrentFaultDetector(p, m, settings)
    det.reset(run.t[0])
    first: list[Detection | None] = [None] * m
    for k in range(1, N):
        armed = arm_time is None or run.t[k] >= arm_time - 1e-9
        for d in det.update(run.t[k], run.V[k], i_meas[k], n_meas[k], armed=armed):
            if first[d.thruster] is None:
                first[d.thruster] = d
    return first


@dataclass(frozen=True)
class DetectionStats:
    """Detector performance over noise seeds at one operating point.

    Attributes
    ----------
    kind : str or None
        Fault kind (``None``: fault-free runs, for false alarms).
    options : dict
        The kind's options.
    thrust : float
        Operating thrust of the thruster before the fault [N].
    voltage : float
        Its operating voltage [V].
    runs : int
        Number of seeds.
    detected : int
        Runs in which the fault was declared after it happened and within the window.
    missed : int
        Runs with a fault and no declaration within the window.
    false_alarms : int
        Runs with a declaration before the fault (or at all, for fault-free runs).
    isolated : int
        Detected runs whose isolated kind (or candidate set) contains the true kind.
    delays : (k,) ndarray
        Detection delays of the detected runs [s].
    window : float
        Time after the fault within which a declaration counts [s].
    """

    kind: str | None
    options: dict
    thrust: float
    voltage: float
    runs: int
    detected: int
    missed: int
    false_alarms: int
    isolated: int
    delays: NDArray[np.float64]
    window: float

    @property
    def detection_rate(self) -> float:
        """Share of runs with the fault declared in the window [-]."""
        return self.detected / self.runs if self.runs else math.nan

    @property
    def false_alarm_rate(self) -> float:
        """Share of runs with a false alarm [-]."""
        return self.false_alarms / self.runs if self.runs else math.nan

    @property
    def median_delay(self) -> float:
        """Median detection delay [s] (nan if nothing was detected)."""
        return float(np.median(self.delays)) if self.delays.size else math.nan

    @property
    def max_delay(self) -> float:
        """Largest detection delay [s] (nan if nothing was detected)."""
        return float(np.max(self.delays)) if self.delays.size else math.nan


def operating_points(vehicle: Vehicle, reserve_buoyancy: float = 0.01,
                     cruise_speed: float = 1.0) -> dict[str, float]:
    """Per-thruster thrust at the two operating points of the detector evaluation [N].

    Neither is in the paper, whose vehicle is neutrally buoyant and whose mission moves at
    about 0.06 m/s (a load at which a thruster draws well under 1 A).

    - ``"hover"``: holding depth with ``reserve_buoyancy`` of the weight as positive
      buoyancy (the usual trim, so that a vehicle without power surfaces), shared by the
      vertical thrusters: ``reserve W / 2 = 19.1 N`` each on the paper's vehicle.
    - ``"cruise"``: surging at ``cruise_speed`` against the surge damping, shared by the
      surge thrusters: ``(-Xu u - Xuu u^2) / 2 = 25 N`` each at 1 m/s.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    reserve_buoyancy : float, default 0.01
        Positive buoyancy as a share of the weight [-].
    cruise_speed : float, default 1.0
        Surge speed [m/s] (a typical survey speed for an AUV of this size).

    Returns
    -------
    dict
        ``{"hover": T_hover, "cruise": T_cruise}`` [N].
    """
    d = np.array([t.direction for t in vehicle.thrusters])
    n_vert = int(np.sum(np.abs(d[:, 2]) > 0.9))
    n_surge = int(np.sum(np.abs(d[:, 0]) > 0.9))
    if n_vert == 0 or n_surge == 0:
        raise ParameterError(f"operating_points: vehicle {vehicle.name!r} needs vertical and "
                             "surge thrusters")
    u = cruise_speed
    drag = -vehicle.linear_damping[0] * u - vehicle.quadratic_damping[0] * u * abs(u)
    return {"hover": reserve_buoyancy * vehicle.weight / n_vert, "cruise": drag / n_surge}


def _voltage_series(V0: float, N: int, dt: float, m: int, variation: float,
                    seeds: NDArray) -> NDArray:
    """``V0 (1 + variation sin(2 pi 0.1 t + phase_j))`` with a random phase per lane."""
    t = np.arange(N) * dt
    phases = np.array([np.random.default_rng(int(s) + 10_000).uniform(0, TWO_PI)
                       for s in seeds])
    return V0 * (1.0 + variation * np.sin(TWO_PI * 0.1 * t[:, None] + phases[None, :]))


def _plant_params(p: ThrusterParams, seeds: NDArray, spread: float) -> ThrusterParams:
    """Per-lane plant: ``Qnn`` and ``Ra`` scaled by ``1 + spread N(0, 1)`` (clipped)."""
    if spread == 0:
        return p
    m = seeds.size
    q = np.empty(m)
    r = np.empty(m)
    for j, s in enumerate(seeds):
        rng = np.random.default_rng(int(s) + 20_000)
        q[j], r[j] = np.clip(1.0 + spread * rng.standard_normal(2), 0.5, 1.5)
    return ThrusterParams(Ra=float(p.Ra) * r, Km=np.full(m, float(p.Km)),
                          Jp=np.full(m, float(p.Jp)), Tnn=np.full(m, float(p.Tnn)),
                          Qnn=float(p.Qnn) * q, V_max=np.full(m, float(p.V_max)))


def evaluate_detector(
    p: ThrusterParams,
    kind: str | None,
    options: dict | None = None,
    *,
    thrust: float,
    seeds: ArrayLike = range(50),
    settings: DetectorSettings | None = None,
    noise: tuple[float, float] = (0.1, 0.02),
    param_spread: float = 0.0,
    variation: float = 0.0,
    t_fault: float = 5.0,
    window: float = 10.0,
    dt: float = 0.1,
    runs: tuple[ThrusterRun, ThrusterParams] | None = None,
    arm_time: float | None = None,
) -> DetectionStats:
    """Detection delay, misses, false alarms and isolation over noise seeds.

    One thruster at a steady operating thrust (plus an optional slow sinusoidal variation
    of the voltage, as a controller's demand varies) is simulated once per seed; the fault
    happens at ``t_fault`` and a declaration within ``window`` seconds counts as detected.
    With ``kind=None`` the runs are fault-free and every declaration is a false alarm.

    Parameters
    ----------
    p : ThrusterParams
        Nominal parameters of one thruster (scalars): the detector's model.
    kind : str or None
        Fault kind of :data:`auvctl.faults.FAULT_KINDS`, or ``None``.
    options : dict, optional
        The kind's options.
    thrust : float
        Operating thrust before the fault [N]; the voltage is the nominal steady-state one.
    seeds : iterable of int, default range(50)
        Noise seeds, one run each.
    settings : DetectorSettings, optional
        Detector settings.
    noise : (float, float), default (0.1, 0.02)
        Current [A] and speed [rps] noise standard deviations.
    param_spread : float, default 0
        Relative standard deviation of the plant's ``Qnn`` and ``Ra`` about the detector's
        model, drawn per seed [-] (model error).
    variation : float, default 0
        Relative amplitude of a 0.1 Hz sinusoidal variation of the voltage [-].
    t_fault : float, default 5
        Fault time [s].
    window : float, default 10
        Detection window after the fault [s]; the run lasts ``t_fault + window``.
    dt : float, default 0.1
        Sample period [s] (the simulation's default control rate is 10 Hz).
    runs : (ThrusterRun, ThrusterParams), optional
        A run already simulated with these arguments (to try several settings on one).
    arm_time : float, optional
        Declare nothing before this time [s]: a ROC compares faulty and fault-free runs
        over the same window ``[arm_time, t_fault + window]``.

    Returns
    -------
    DetectionStats
    """
    settings = settings or DetectorSettings()
    seeds = np.asarray(list(seeds))
    V0 = float(thrust_to_voltage(thrust, p))
    run = runs[0] if runs is not None else simulate_evaluation_run(
        p, kind, options, thrust=thrust, seeds=seeds, param_spread=param_spread,
        variation=variation, t_fault=t_fault, window=window, dt=dt)[0]
    first = run_detector(run, p, settings, noise, seeds, arm_time=arm_time)
    delays, detected, missed, false, isolated = [], 0, 0, 0, 0
    for d in first:
        if kind is None:
            false += d is not None
            continue
        if d is not None and d.time < t_fault:
            false += 1
        elif d is not None and d.time <= t_fault + window:
            detected += 1
            delays.append(d.time - t_fault)
            isolated += (d.kind == kind) or (d.kind == "unknown" and kind in d.candidates)
        else:
            missed += 1
    return DetectionStats(kind=kind, options=dict(options or {}), thrust=float(thrust),
                          voltage=V0, runs=int(seeds.size), detected=detected, missed=missed,
                          false_alarms=false, isolated=int(isolated),
                          delays=np.asarray(delays), window=float(window))


def simulate_evaluation_run(
    p: ThrusterParams,
    kind: str | None,
    options: dict | None = None,
    *,
    thrust: float,
    seeds: ArrayLike = range(50),
    param_spread: float = 0.0,
    variation: float = 0.0,
    t_fault: float = 5.0,
    window: float = 10.0,
    dt: float = 0.1,
) -> tuple[ThrusterRun, ThrusterParams]:
    """The plant runs behind :func:`evaluate_detector` (same arguments), for reuse.

    Parameters
    ----------
    p : ThrusterParams
        Nominal parameters of one thruster (scalars).
    kind : str or None
        Fault kind, or ``None`` for fault-free runs.
    options : dict, optional
        The kind's options.
    thrust : float
        Operating thrust [N].
    seeds : iterable of int, default range(50)
        One lane per seed.
    param_spread : float, default 0
        Relative spread of the plant's ``Qnn`` and ``Ra`` [-].
    variation : float, default 0
        Relative amplitude of the voltage variation [-].
    t_fault : float, default 5
        Fault time [s].
    window : float, default 10
        Time simulated after the fault [s].
    dt : float, default 0.1
        Sample period [s].

    Returns
    -------
    run : ThrusterRun
    plant : ThrusterParams
        The per-lane plant parameters.
    """
    seeds = np.asarray(list(seeds))
    V0 = float(thrust_to_voltage(thrust, p))
    duration = t_fault + window
    N = int(round(duration / dt)) + 1
    Vs = np.clip(_voltage_series(V0, N, dt, seeds.size, variation, seeds),
                 -float(p.V_max), float(p.V_max))
    plant = _plant_params(p, seeds, param_spread)
    run = simulate_thrusters(plant, Vs, dt, duration,
                             fault=(kind, dict(options or {})) if kind else None,
                             t_fault=t_fault if kind else None)
    return run, plant


def smallest_detectable_loss(
    p: ThrusterParams,
    thrust: float,
    *,
    settings: DetectorSettings | None = None,
    seeds: ArrayLike = range(40),
    rate: float = 0.95,
    noise: tuple[float, float] = (0.1, 0.02),
    param_spread: float = 0.0,
    variation: float = 0.0,
    window: float = 10.0,
    tol: float = 0.005,
) -> float:
    """Smallest loss of effectiveness ``1 - e`` of a damaged propeller detected reliably.

    Bisection on ``e`` for the ``"damaged_propeller"`` kind (thrust and load torque scaled
    by ``e``): the detection rate over ``seeds`` within ``window`` grows as ``e`` falls.
    The ``"partial"`` kind (thrust only) is never detected, whatever its size.

    Parameters
    ----------
    p : ThrusterParams
        Nominal parameters of one thruster (scalars).
    thrust : float
        Operating thrust before the fault [N].
    settings : DetectorSettings, optional
        Detector settings.
    seeds : iterable of int, default range(40)
        Noise seeds.
    rate : float, default 0.95
        Required share of seeds detected [-].
    noise : (float, float), default (0.1, 0.02)
        Current [A] and speed [rps] noise standard deviations.
    param_spread : float, default 0
        Plant-model spread of ``Qnn`` and ``Ra`` [-].
    variation : float, default 0
        Relative voltage variation [-].
    window : float, default 10
        Detection window after the fault [s].
    tol : float, default 0.005
        Bisection tolerance on the loss [-].

    Returns
    -------
    float
        The loss ``1 - e`` [-]; 1.0 if even a complete blade loss (``e = 0``) is not
        detected at this rate.
    """
    seeds = list(seeds)

    def detected(e: float) -> bool:
        s = evaluate_detector(p, "damaged_propeller", {"effectiveness": e}, thrust=thrust,
                              seeds=seeds, settings=settings, noise=noise,
                              param_spread=param_spread, variation=variation, window=window)
        return s.detected >= rate * s.runs

    lo, hi = 0.0, 1.0  # loss: detected at hi (to be checked), not at lo
    if not detected(1e-6):
        return 1.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if detected(1.0 - mid):
            hi = mid
        else:
            lo = mid
    return hi


@dataclass(frozen=True)
class RocPoint:
    """One point of a ROC-style curve.

    Attributes
    ----------
    scale : float
        Factor on both threshold parts (``k_sigma`` and ``relative``) [-].
    detection_rate : float
        Share of faulty runs detected within the window [-].
    false_alarm_rate : float
        Share of fault-free runs of the same length with any alarm [-].
    median_delay : float
        Median detection delay of the detected runs [s].
    """

    scale: float
    detection_rate: float
    false_alarm_rate: float
    median_delay: float


def roc_curve(
    p: ThrusterParams,
    kind: str,
    options: dict | None,
    *,
    thrust: float,
    scales: ArrayLike,
    base: DetectorSettings | None = None,
    seeds: ArrayLike = range(60),
    noise: tuple[float, float] = (0.1, 0.02),
    param_spread: float = 0.05,
    variation: float = 0.1,
    t_fault: float = 5.0,
    window: float = 10.0,
) -> list[RocPoint]:
    """Detection rate against false-alarm rate as the threshold is scaled.

    The same plant runs (one faulty and one fault-free lane per seed, with a plant-model
    spread so that false alarms exist) are processed by detectors whose ``k_sigma`` and
    ``relative`` are both multiplied by each scale. Both are scored over the same window
    after ``t_fault`` (the detectors run from the start but declare nothing before it), so
    the detection rate is ``P(alarm | fault)`` and the false-alarm rate
    ``P(alarm | no fault)`` over ``window`` seconds.

    Parameters
    ----------
    p : ThrusterParams
        Nominal parameters of one thruster (scalars).
    kind : str
        Fault kind.
    options : dict or None
        The kind's options.
    thrust : float
        Operating thrust [N].
    scales : array_like
        Threshold factors [-].
    base : DetectorSettings, optional
        Settings at scale 1.
    seeds : iterable of int, default range(60)
        Seeds.
    noise : (float, float), default (0.1, 0.02)
        Current [A] and speed [rps] noise standard deviations.
    param_spread : float, default 0.05
        Plant-model spread of ``Qnn`` and ``Ra`` [-].
    variation : float, default 0.1
        Relative voltage variation [-].
    t_fault : float, default 5
        Fault time [s].
    window : float, default 10
        Detection window [s]; the fault-free runs last ``t_fault + window``.

    Returns
    -------
    list of RocPoint
    """
    base = base or DetectorSettings()
    seeds = list(seeds)
    common = dict(thrust=thrust, seeds=seeds, param_spread=param_spread, variation=variation,
                  t_fault=t_fault, window=window)
    faulty = simulate_evaluation_run(p, kind, options, **common)
    healthy = simulate_evaluation_run(p, None, None, **common)
    points = []
    for s in np.asarray(scales, dtype=float):
        settings = replace(base, k_sigma=base.k_sigma * s, relative=base.relative * s)
        f = evaluate_detector(p, kind, options, settings=settings, noise=noise, runs=faulty,
                              arm_time=t_fault, **common)
        h = evaluate_detector(p, None, None, settings=settings, noise=noise, runs=healthy,
                              arm_time=t_fault, **common)
        points.append(RocPoint(float(s), f.detection_rate, h.false_alarm_rate,
                               f.median_delay))
    return points
