"""auvctl: thruster fault-tolerant control analysis for underwater vehicles.

The everyday names are here, at the top level; each lives in the module that owns it and is
imported only when first used, so ``import auvctl`` stays fast::

    import auvctl as ac

    result = ac.load_scenario("paper-case2").run()   # the paper's Case 2, closed loop
    result.plot()                                     # its figures
    result.to_pandas()                                # its signals as a DataFrame

The modules follow the data flow: parameters (:mod:`auvctl.params`) feed the thruster
(:mod:`auvctl.thruster`) and vehicle (:mod:`auvctl.vehicle`) models; the true faults
(:mod:`auvctl.faults`) and the allocator's belief about them (:mod:`auvctl.health`) feed
allocation (:mod:`auvctl.allocation`); guidance (:mod:`auvctl.guidance`) and the controller
(:mod:`auvctl.controller`) close the loop in :mod:`auvctl.simulation`; scenarios
(:mod:`auvctl.scenario`), linear analysis (:mod:`auvctl.linear`), campaigns
(:mod:`auvctl.campaign`), plots and the report come last.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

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

#: Top-level names imported on first use: name -> module that defines it.
_LAZY: dict[str, str] = {
    # parameters and models
    "Thruster": "auvctl.params",
    "Vehicle": "auvctl.params",
    "builtin_vehicles": "auvctl.params",
    "load_vehicle": "auvctl.params",
    "ThrusterParams": "auvctl.thruster",
    "VehicleModel": "auvctl.vehicle",
    "configuration_matrix": "auvctl.vehicle",
    # allocation
    "make_allocator": "auvctl.allocation",
    "AllocationProblem": "auvctl.allocation",
    "load_problem": "auvctl.allocation",
    "Allocator": "auvctl.allocation",
    "AllocationResult": "auvctl.allocation",
    "ALLOCATOR_NAMES": "auvctl.allocation",
    # faults and the allocator's belief
    "ThrusterHealth": "auvctl.health",
    "FaultSchedule": "auvctl.faults",
    "ThrusterFault": "auvctl.faults",
    # guidance, control, simulation
    "WaypointPath": "auvctl.guidance",
    "ControllerGains": "auvctl.controller",
    "simulate": "auvctl.simulation",
    "SimulationOptions": "auvctl.simulation",
    "SimulationResult": "auvctl.simulation",
    # scenarios and campaigns
    "load_scenario": "auvctl.scenario",
    "Scenario": "auvctl.scenario",
    "load_campaign": "auvctl.campaign",
    "run_campaign": "auvctl.campaign",
    "CampaignResult": "auvctl.campaign",
    # linear analysis
    "linearize_thruster": "auvctl.linear",
    "linearize_vehicle": "auvctl.linear",
    "linearize_loop": "auvctl.linear",
}

#: Subpackages and modules reachable as attributes (``auvctl.allocation``) without an import.
_SUBMODULES = ("allocation", "allocation_analysis", "campaign", "config", "controller",
               "detection", "faults", "guidance", "health", "identification", "kinematics",
               "linear", "mass", "params", "plotting", "report", "rotor", "scenario",
               "simulation", "strategy", "studies", "tables", "thruster", "thruster_params",
               "thruster_runs", "vehicle")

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
    "make_allocator",
    "Allocator",
    "AllocationProblem",
    "load_problem",
    "AllocationResult",
    "ALLOCATOR_NAMES",
    "ThrusterHealth",
    "FaultSchedule",
    "ThrusterFault",
    "WaypointPath",
    "ControllerGains",
    "simulate",
    "SimulationOptions",
    "SimulationResult",
    "load_scenario",
    "Scenario",
    "load_campaign",
    "run_campaign",
    "CampaignResult",
    "linearize_thruster",
    "linearize_vehicle",
    "linearize_loop",
]


def __getattr__(name: str) -> Any:
    # PEP 562: load a top-level name or subpackage the first time it is asked for.
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"auvctl.{name}")
    raise AttributeError(f"module 'auvctl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | set(_SUBMODULES))


if TYPE_CHECKING:  # for type checkers and editors: the lazy names, as if imported here
    from .allocation import (
        ALLOCATOR_NAMES,
        AllocationProblem,
        AllocationResult,
        Allocator,
        load_problem,
        make_allocator,
    )
    from .campaign import CampaignResult, load_campaign, run_campaign
    from .controller import ControllerGains
    from .faults import FaultSchedule, ThrusterFault
    from .guidance import WaypointPath
    from .health import ThrusterHealth
    from .linear import linearize_loop, linearize_thruster, linearize_vehicle
    from .params import Thruster, Vehicle, builtin_vehicles, load_vehicle
    from .scenario import Scenario, load_scenario
    from .simulation import SimulationOptions, SimulationResult, simulate
    from .thruster import ThrusterParams
    from .vehicle import VehicleModel, configuration_matrix
