"""Closed-loop nonlinear simulation (paper Fig. 6) and its result.

The modules, in the order the data flows through them:

- :mod:`~auvctl.simulation.options` -- :class:`SimulationOptions`: how the loop is sampled
  and integrated, and how large a run may be;
- :mod:`~auvctl.simulation.plant` -- the plant of each epoch of constant true condition and
  the :class:`~auvctl.simulation.plant.Run` both loops step;
- :mod:`~auvctl.simulation.closed_loop` -- :func:`simulate`: checks the inputs, builds the
  run and hands it to a loop;
- :mod:`~auvctl.simulation.compiled` -- the default loop (``"zoh-exact"``), on the
  Numba-compiled interval loop of :mod:`~auvctl.simulation.kernel` on the compiled model
  functions themselves (:mod:`auvctl.rotor`, :mod:`auvctl.vehicle`,
  :mod:`auvctl.controller`);
- :mod:`~auvctl.simulation.reference` -- the ``solve_ivp`` reference loop;
- :mod:`~auvctl.simulation.result` -- :class:`SimulationResult`, named signals with units;
- :mod:`~auvctl.simulation.diagnostics` -- :func:`run_warnings`: is a finished run
  obviously broken.
"""

from .closed_loop import simulate
from .diagnostics import run_warnings
from .options import (
    DEFAULT_CONTROL_RATE,
    DEFAULT_MAX_STEPS,
    INTEGRATORS,
    MAX_RK4_STEP,
    SimulationOptions,
    check_run_size,
)
from .result import SIGNALS, Signal, SimulationResult

__all__ = [
    "simulate",
    "SimulationOptions",
    "INTEGRATORS",
    "DEFAULT_CONTROL_RATE",
    "DEFAULT_MAX_STEPS",
    "MAX_RK4_STEP",
    "check_run_size",
    "SimulationResult",
    "SIGNALS",
    "Signal",
    "run_warnings",
]
