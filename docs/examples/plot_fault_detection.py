"""
Fault detection from the motor current
======================================

The fault library of :mod:`auvctl.faults` and the detector of :mod:`auvctl.detection` on
thruster T1 of the paper's vehicle. :doc:`/faults` explains the detector and discusses the
numbers; the study behind the report (``auvctl.studies.detection``) runs the same with more
seeds. The same from the command line, in the closed loop::

    auvctl detect paper-case2 --set faults.0.kind=dead --set faults.1.kind=jammed
"""

# %%
# Current signatures
# ------------------
# The steady motor current of each fault kind at the cruise load (25 N, 13.2 V), from the
# motor equations (Eq. 13 with dn/dt = 0 for the faulty motor).
from dataclasses import replace

from auvctl.allocation import make_allocator
from auvctl.detection import (
    DetectorHealthEstimator,
    DetectorSettings,
    SensorNoise,
    evaluate_detector,
    operating_points,
    roc_curve,
    smallest_detectable_loss,
    steady_signature,
)
from auvctl.faults import FaultSchedule, ThrusterFault
from auvctl.guidance import WaypointPath
from auvctl.params import load_vehicle
from auvctl.plotting.detection import (
    detectability_plot,
    detection_delay_plot,
    residual_plot,
    roc_plot,
    signature_plot,
)
from auvctl.simulation import simulate
from auvctl.studies.detection import KINDS, kind_label
from auvctl.thruster import thrust_to_voltage

vehicle = load_vehicle("paper-auv")
p = vehicle.thruster_params.take(0)
ops = operating_points(vehicle)
V = float(thrust_to_voltage(ops["cruise"], p))
signature_plot({kind_label(k, o): steady_signature(k, o, V, p) for k, o in KINDS}, V)

# %%
# A dead drive in the closed loop
# -------------------------------
# T4's drive dies 4 s into a sway manoeuvre. The current drops to zero at once; the
# filtered residual leaves its band within two samples and, after the 0.5 s hold, the
# detector declares the fault and the allocator stops using T4.
path = WaypointPath([[0, 0, 2], [0, 3, 2], [-2, 3, 2]], speed=0.2)
est = DetectorHealthEstimator(DetectorSettings(), SensorNoise(0.1, 0.02, seed=1), record=True)
run = simulate(vehicle, path, make_allocator("pinv", vehicle), duration=12.0,
               faults=FaultSchedule((ThrusterFault(3, 4.0, "dead"),)), health_estimator=est)
print([d.describe() for d in est.detections])
residual_plot(est.detector.history, 3, 4.0, est.detections, t_range=(2.0, 7.0))

# %%
# Detection delay over noise seeds
# --------------------------------
# 30 seeds per kind at hover (19.1 N) and cruise (25 N); the paper's thrust-only faults
# ("total", "partial") do not change the current and are never detected.
stats = {f"{op} ({ops[op]:.1f} N)": [
    replace(evaluate_detector(p, k, o, thrust=ops[op], seeds=range(30), variation=0.1),
            kind=kind_label(k, o)) for k, o in KINDS] for op in ("hover", "cruise")}
detection_delay_plot(stats)

# %%
# Smallest detectable loss of effectiveness
# -----------------------------------------
# A damaged propeller (thrust and load torque scaled by e), detected in 95 % of 20 seeds
# within 10 s, against the operating thrust.
thrusts = [2.0, 5.0, 10.0, ops["hover"], ops["cruise"], 79.0]
losses = {label: [smallest_detectable_loss(p, T, seeds=range(20), noise=noise,
                                           settings=DetectorSettings(sigma_current=noise[0]))
                  for T in thrusts]
          for label, noise in (("noise 0.1 A (design)", (0.1, 0.02)),
                               ("noise 0.3 A, thresholds for it", (0.3, 0.02)))}
detectability_plot(thrusts, losses, marks={"hover": ops["hover"], "cruise": ops["cruise"]})

# %%
# ROC over the threshold
# ----------------------
# Both threshold parts scaled together; 5 % model error in the plant's Qnn and Ra so that
# low thresholds raise false alarms; 10 s windows; 40 seeds.
scales = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.85, 1.0, 1.3]
roc_plot({f"cruise, loss {100 * (1 - e):.0f} %": roc_curve(
    p, "damaged_propeller", {"effectiveness": e}, thrust=ops["cruise"], scales=scales,
    seeds=range(40)) for e in (0.85, 0.75)})
