"""Exceptions raised by auvctl.

Every class subclasses a builtin as well as :class:`AuvctlError`, so a caller can catch
either the toolbox's own family or the builtin it is a kind of (``ValueError`` for bad
input, ``RuntimeError`` for a computation that could not finish). The command-line
interface turns any :class:`AuvctlError` into one line on standard error and a non-zero
exit status.

Which one to raise:

- :class:`ParameterError` -- the *configuration* is wrong: a vehicle, scenario or campaign
  file, an override of one, or a value that describes the vehicle or the run (parameter
  sets, fault schedules, gains, options). The message names the file or the object and the
  key.
- :class:`InputError` -- the *arguments of a call* are wrong: an array of the wrong shape or
  not finite, a name not in a registry, a value outside what the function accepts.
- :class:`DataError` -- a *measurement file* (bench data) cannot be used: missing, missing
  columns, cells that are not numbers, or too little of it for what was asked. The message
  names the file, the row or column.
- :class:`IdentificationError` -- a model fit to data did not converge or gave parameters
  that are not finite.
- :class:`NotApplicableError` -- a fault-tolerance strategy cannot act for this vehicle or
  fault set (a kind of :class:`ParameterError`: the configuration asks for something the
  thrusters left cannot do). The message names the strategy, the vehicle, the fault set
  and why.

Messages say what was expected and what came, in the library's terms (argument, key or
file names); they never name a command-line flag -- the command-line interface adds that.
"""

from __future__ import annotations

__all__ = [
    "AuvctlError",
    "ParameterError",
    "InputError",
    "SingularityError",
    "AllocationError",
    "SimulationError",
    "OutputExistsError",
    "DataError",
    "IdentificationError",
    "NotApplicableError",
]


class AuvctlError(Exception):
    """Base class of every error that auvctl raises on purpose."""


class ParameterError(AuvctlError, ValueError):
    """A parameter, vehicle, scenario or campaign file is invalid.

    The message names the file (when there is one), the key, what was expected and what
    came, for example ``paper-auv.toml: rigid_body.mass: expected a positive number, got -1``.
    """


class InputError(AuvctlError, ValueError):
    """An array or value passed to a function has the wrong shape, is not finite, or is
    outside the range the function accepts."""


class NotApplicableError(ParameterError):
    """A fault-tolerance strategy cannot act for a vehicle or a fault set.

    For example ``strategy 'fault-aware' does not apply to 'paper-auv' with T1, T2, T3
    failed: ...``. A campaign records such a run as "not applicable"
    (:data:`auvctl.success.OUTCOMES`), neither a pass nor a crash.
    """


class SingularityError(AuvctlError, ValueError):
    """The Euler-angle kinematics are singular (pitch at +-90 degrees)."""


class AllocationError(AuvctlError, RuntimeError):
    """A thrust allocation could not be computed (for example every thruster has failed)."""


class SimulationError(AuvctlError, RuntimeError):
    """A simulation diverged or could not continue; the message names the time and state."""


class OutputExistsError(AuvctlError, FileExistsError):
    """An output file already exists and overwriting it was not asked for."""


class DataError(AuvctlError, ValueError):
    """A measurement data file is missing, malformed, or not enough for what was asked.

    The message names the file and, where there is one, the row and column, for example
    ``T200_12V.csv: row 7, column rpm: expected a number, got 'abc'``.
    """


class IdentificationError(AuvctlError, RuntimeError):
    """A model fit to measured data did not converge, or converged to unusable parameters."""
