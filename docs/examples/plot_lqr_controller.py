"""
Your own controller: an LQR designed on auvctl's linear model, flown with a thruster fault
==========================================================================================

The closed loop of :func:`auvctl.simulation.simulate` accepts any object with the two methods
of :class:`auvctl.controller.Controller`: ``reset(vehicle, t0)`` and
``force(t, eta, nu, eta_ref) -> tau_d``. Here we design a discrete-time LQR with
python-control on the vehicle linearised about hover, check it on the linear loop that also
holds the thrusters' lag and the allocation, and then fly it through the full nonlinear
simulation of the paper's Case 2 (T4 fails at 100 s, T1 at 200 s), beside the paper's law.
"""

# %%
# The linear model
# ----------------
# :func:`auvctl.linear.linearize_vehicle` returns a :class:`control.StateSpace` with named
# signals: 12 states ``x, y, z, phi, theta, psi, u, v, w, p, q, r`` (NED pose [m, rad], body
# velocity [m/s, rad/s]) and the 6 generalised forces ``X .. N`` [N, N m] as inputs.
import dataclasses

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from auvctl.faults import FaultSchedule
from auvctl.kinematics import wrap_angle
from auvctl.linear import linearize_loop, linearize_vehicle
from auvctl.params import load_vehicle
from auvctl.scenario import load_scenario

vehicle = load_vehicle("paper-auv")
lin = linearize_vehicle(vehicle)
sys = lin.sys
print(sys.state_labels)
print(sys.input_labels)

# %%
# Design: Bryson's rule, sampled at the simulator's 10 Hz
# -------------------------------------------------------
# Weights from the largest deviation we accept: 0.1 m of position, 0.05 rad of pitch and
# heading, 0.1 m/s and 0.1 rad/s of velocity; forces up to 40 N (half the 79 N a thruster
# gives at 24 V) and moments up to 25 N m. Roll is not actuated on this vehicle (no thruster
# gives a K moment): its weight is zero and its mode stays the open loop's, stable through
# the restoring moment. The plant is sampled with a zero-order hold, as the simulator holds
# the demand between control instants, and :func:`control.dlqr` gives the gain.
h = 0.1  # control period [s] (10 Hz, auvctl.simulation.DEFAULT_CONTROL_RATE)
q_max = np.array([0.1, 0.1, 0.1, np.inf, 0.05, 0.05, 0.1, 0.1, 0.1, np.inf, 0.1, 0.1])
r_max = np.array([40.0, 40.0, 40.0, 25.0, 25.0, 25.0])
Q = np.diag(1.0 / q_max**2)
R = np.diag(1.0 / r_max**2)
sys_d = ct.sample_system(ct.ss(sys.A, sys.B, np.eye(12), 0), h, method="zoh")
K, _, poles_design = ct.dlqr(sys_d, Q, R)
print("sampled design poles |z|:", np.round(np.sort(np.abs(poles_design))[-4:], 4))

# %%
# Check on the loop with thrusters and allocation
# -----------------------------------------------
# The design model takes the force as delivered at once. The thrusters add a first-order lag
# of about 55 ms, and the pseudo-inverse allocation (Eq. 18) sits in between:
# :meth:`auvctl.linear.LoopModel.plant` is that chain, from the demand ``X_d .. N_d`` to the
# vehicle states and the thrusts. Closing it with the LQR through the same ZOH tells whether
# the lag matters, per health state.


def lqr_on_plant(failed):
    plant = linearize_loop(vehicle, failed=failed).plant()
    P = ct.sample_system(plant, h, method="zoh")
    n = P.nstates
    K_full = np.zeros((6, n))
    K_full[:, :12] = K
    z = np.linalg.eigvals(np.asarray(P.A) - np.asarray(P.B) @ K_full)
    return float(np.abs(z).max())


for failed in [(), ("T4",), ("T1", "T4")]:
    print(f"failed {failed or 'none'}: max |z| of the sampled loop = {lqr_on_plant(failed):.4f}")

# %%
# With T1 and T4 failed the three remaining horizontal thrusters cannot give X, Y and N
# independently (Eq. 23), and the allocation leaves one direction open: one pole sits on
# the unit circle, none outside.
#
# The controller
# --------------
# A class with ``reset`` and ``force``: the state error is the pose error (angles wrapped to
# (-pi, pi]) and the body velocity; roll has no reference and is not fed back.


class LQRController:
    """Discrete LQR state feedback ``tau_d = -K [eta - eta_ref; nu]`` [N, N m]."""

    def __init__(self, gain):
        self.K = np.asarray(gain, dtype=float)

    def reset(self, vehicle, t0):
        """Static law: nothing to reset."""

    def force(self, t, eta, nu, eta_ref):
        e = np.asarray(eta, dtype=float) - np.asarray(eta_ref, dtype=float)
        e[3:] = wrap_angle(e[3:])
        e[3] = 0.0  # roll: no reference, not fed back (its weight is zero)
        x = np.concatenate([e, nu])
        x[9] = 0.0  # roll rate, likewise
        return -self.K @ x


# %%
# Validation in the nonlinear simulation with a thruster fault
# -------------------------------------------------------------
# Case 2's path and its first fault: T4 (a sway thruster) fails at 100 s and the allocator
# knows at once; the remaining three horizontal thrusters still give X, Y and N
# independently. The same run with the paper's law (Eqs. 19-20, the scenario's own gains)
# is the baseline; only the controller differs.
case2 = load_scenario("paper-case2")
t4_only = dataclasses.replace(case2, faults=FaultSchedule(case2.faults.faults[:1]))
paper = t4_only.run()
lqr = t4_only.run(controller=LQRController(K))


def summary(name, res):
    m = res.metrics()
    me = m["max_abs_error_m"]
    print(f"{name:>22}: max |error| x {me['x']:.3f} y {me['y']:.3f} z {me['z']:.3f} m, "
          f"final {m['final_position_error_m']:.3f} m, saturated {m['saturated_time_s']:g} s")


summary("paper law, T4 failed", paper)
summary("LQR, T4 failed", lqr)

# %%
# The position errors over time; the dashed line marks the fault.
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6), layout="constrained")
for res, label, ls in ((paper, "paper law (Eqs. 19-20)", "-"), (lqr, "LQR (this example)", "--")):
    err = res.error()
    for j, ax in enumerate(axes):
        ax.plot(res.t, err[:, j], ls=ls, label=label)
for ax, axis in zip(axes, "xyz", strict=True):
    ax.set_ylabel(f"e_{axis} [m]")
    for f in paper.faults:
        ax.axvline(f.time, color="0.5", ls=":", lw=0.8, label=f"{f.thruster} fails")
# One legend under the panels, clear of the curves.
fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=3,
           fontsize=8, frameon=False)
axes[-1].set_xlabel("t [s]")
fig.suptitle("Case 2 path, T4 fails at 100 s: position error")

# %%
# The second fault
# ----------------
# In the full Case 2, T1 fails too at 200 s. Then X, Y and N are coupled (Eq. 23): the
# allocation meets a demand only in the least-squares sense, and the linear check above
# shows the open direction. A gain designed for the healthy vehicle carries no guarantee
# there; the run says what happens (how long the thrusters sit at their bounds is the
# telling number).
summary("paper law, T4 then T1", case2.run())
summary("LQR, T4 then T1", case2.run(controller=LQRController(K)))

# %%
# With one sway thruster lost, the LQR keeps the vehicle on the path and, tuned for 0.1 m
# errors, follows the moving reference slightly more tightly than the paper's law, whose position
# loop (k_rho = 0.5 1/s) lags the reference by speed / k_rho. Once the horizontal DOFs are
# coupled, compare the two lines above before trusting a healthy-vehicle design: a
# controller for that case has to be designed on the faulted plant
# (``linearize_loop(vehicle, failed=("T1", "T4")).plant()``). auvctl builds one: the
# ``reconfigurable-lqr`` strategy (``[controller] law = "reconfigurable-lqr"``,
# :mod:`auvctl.reconfigurable_lqr`) redesigns this LQR on the faulted plant at every declared
# health change, leaving out what the working thrusters cannot stabilise
# (:doc:`/fault_tolerance`). To choose gains for your own vehicle, see :doc:`/tuning`.
