"""auvctl: thruster fault-tolerant control analysis for underwater vehicles.

The modules follow the data flow: parameters (:mod:`auvctl.params`) feed the thruster
(:mod:`auvctl.thruster`) and vehicle (:mod:`auvctl.vehicle`) models; allocation, guidance,
control and simulation build on them; analysis and reports come last.
"""

from ._version import __version__ as __version__
from .exceptions import (
    AllocationError,
    AuvctlError,
    InputError,
    OutputExistsError,
    ParameterError,
    SimulationError,
    SingularityError,
)
from .params import Thruster, Vehicle, builtin_vehicles, load_vehicle
from .thruster import ThrusterParams
from .vehicle import VehicleModel, configuration_matrix

__all__ = [
    "AllocationError",
    "AuvctlError",
    "InputError",
    "OutputExistsError",
    "ParameterError",
    "SimulationError",
    "SingularityError",
    "Thruster",
    "ThrusterParams",
    "Vehicle",
    "VehicleModel",
    "builtin_vehicles",
    "configuration_matrix",
    "load_vehicle",
]
