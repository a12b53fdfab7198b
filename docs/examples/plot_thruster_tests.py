"""
Thruster tests: the paper's Figs. 4 and 5
=========================================

The DC-motor + propeller model of one thruster driven by a slow triangular ±24 V voltage
(period 80 s, the paper's Fig. 4) and by a square ±24 V voltage (period 8 s, Fig. 5). The
thrust reaches ±79.2 N, the paper's "around 80 N".
"""

# %%
# Load the paper's vehicle and take thruster T1's parameters.
from auvctl import load_vehicle
from auvctl.plotting.thruster import thruster_test_plot
from auvctl.thruster_runs import run_thruster_test

vehicle = load_vehicle("paper-auv")
p = vehicle.thruster_params.take(0)

# %%
# Triangular input: slow enough that the thrust follows the steady-state map.
triangle = run_thruster_test(p, "triangle", amplitude=24.0, period=80.0)
thruster_test_plot(triangle)

# %%
# Square input: the fast, first-order-like transient after each voltage jump.
square = run_thruster_test(p, "square", amplitude=24.0, period=8.0)
thruster_test_plot(square)
print(f"peak thrust: {abs(square.thrust).max():.2f} N")
