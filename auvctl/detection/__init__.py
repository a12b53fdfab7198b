"""Thruster fault detection and isolation from the motor current.

Every thruster's drive measures its armature current ``i`` [A] (and, optionally, its
propeller speed ``n`` [rps]); the drive also knows the voltage ``V`` [V] it applies. The
detector compares the measured current with the current the **nominal** thruster model of
:mod:`auvctl.thruster` expects, in two ways:

- **given V alone** (channel ``"V"``): a copy of the nominal rotor model (Eq. 11),
  ``2 pi Jp dn/dt = Km (V - 2 pi Km n) / Ra - Qnn |n| n``, is driven by the applied voltage,
  and its current ``i_V = (V - 2 pi Km n_model) / Ra`` (Eq. 10) is the expectation. Needs no
  speed sensor. Every fault that changes the load or the winding changes the current, so
  this channel sees them all -- but a winding fault changes the steady current little, since
  with ``Ra = 0.072 ohm`` the speed is set almost wholly by the back-EMF.
- **given V and the measured n** (channel ``"E"``, electrical): Eq. 10 with the measured
  speed, ``i_E = (V - 2 pi Km n) / Ra``. A mechanical fault (lost or fouled propeller,
  jammed rotor) does not change the electrical equation, so this residual stays at zero for
  them; it responds only to a changed armature circuit (flooded electronics, a dead drive).
  Together the two channels separate electrical from mechanical faults.

Each residual is filtered and compared with a band for a hold time
(:mod:`auvctl.detection.detector`). This is the scheme PX4's motor-failure detector
documents -- ESC current outside ``MOTFAIL_C2T * command +- MOTFAIL_OFF`` for longer than
``MOTFAIL_TIME`` -- with the linear current-to-throttle map replaced by the thruster model.
Unlike PX4's, the declaration latches (by default): once the allocator stops using a
thruster its command and so its residual go to zero, and a non-latching detector would hand
the thruster back.

**Isolation.** *Which* thruster is immediate: each has its own current sensor and residual.
The *kind* of fault is read from the signals averaged over the hold window (see
:func:`classify_fault` for the rules and the signatures they rely on). With the speed
measured, the kinds of :data:`SIGNATURES` are told apart; with the current alone, only
groups of them are (a dead drive and a lost propeller both draw no current).

**What no current-based detector can see**: the paper's ``"total"`` fault and the
``"partial"`` loss of effectiveness scale only the thrust that reaches the vehicle and leave
the motor's load unchanged, so the current is exactly the nominal one. They are the paper's
abstraction; the physical faults behind them show in the current (``"dead"``,
``"lost_propeller"``, ``"damaged_propeller"``).

Measurement noise is added by :class:`SensorNoise` (Gaussian, seeded through
``numpy.random.default_rng(seed)``). :class:`DetectorHealthEstimator` puts the detector in the
closed loop in place of the oracle (:class:`auvctl.faults.OracleHealthEstimator`).

The package, one concept per module:

- :mod:`~auvctl.detection.signatures`: what each fault kind does to current and speed, and
  the isolation rules that read it back;
- :mod:`~auvctl.detection.noise`: the drives' measurement noise;
- :mod:`~auvctl.detection.detector`: the online detector, its settings, its
  :class:`Detection` record and its health estimator for the closed loop;
- :mod:`~auvctl.detection.evaluation`: detection statistics on the thruster alone (delays,
  misses, false alarms, smallest detectable loss, ROC, operating points).

The open-loop thruster plant they are evaluated on is :mod:`auvctl.thruster_runs`; the rotor
physics (Eq. 10 current, the rotor step) is :mod:`auvctl.thruster`. Both are re-exported
here (``condition_for``, ``rotor_step``, ``ThrusterRun``, ``simulate_thrusters``) so that
``from auvctl.detection import ...`` keeps working.

Thrusters are 0-based in code and ``T1..Tm`` in every message.

References
----------
Rauber et al., Eqs. 10-13. PX4 User Guide, "Safety: Motor Failure Trigger" (parameters
``MOTFAIL_C2T``, ``MOTFAIL_OFF``, ``MOTFAIL_TIME``; earlier ``FD_ACT_MOT_THR``,
``FD_ACT_MOT_C2T``, ``FD_ACT_MOT_TOUT``).
"""

from __future__ import annotations

from ..faults import condition_for
from ..thruster import rotor_step
from ..thruster_runs import ThrusterRun, simulate_thrusters
from .detector import (
    CurrentFaultDetector,
    Detection,
    DetectorHealthEstimator,
    DetectorSettings,
    VoltageDrivenModel,
)
from .evaluation import (
    DetectionStats,
    RocPoint,
    evaluate_detector,
    operating_points,
    roc_curve,
    run_detector,
    simulate_evaluation_run,
    smallest_detectable_loss,
)
from .noise import SensorNoise
from .signatures import SIGNATURES, classify_fault, steady_signature

__all__ = [
    "SIGNATURES",
    "condition_for",
    "rotor_step",
    "VoltageDrivenModel",
    "steady_signature",
    "SensorNoise",
    "DetectorSettings",
    "Detection",
    "classify_fault",
    "CurrentFaultDetector",
    "DetectorHealthEstimator",
    "ThrusterRun",
    "simulate_thrusters",
    "run_detector",
    "DetectionStats",
    "operating_points",
    "evaluate_detector",
    "simulate_evaluation_run",
    "smallest_detectable_loss",
    "RocPoint",
    "roc_curve",
]
