"""Thrust allocation: the paper's pseudo-inverse family, QPs, fault cases, attainable sets.

One interface (:class:`Allocator`, :meth:`Allocator.allocate` returning an
:class:`AllocationResult`), one file per method:

{allocator_table}

Every method takes a vehicle or a raw :class:`AllocationProblem` (any ``n <= 6`` rows, any
number of actuators, asymmetric bounds). Build one with :func:`make_allocator`. The names,
the factory and the lazy class exports all come from one registry, :data:`ALLOCATORS` (an
:class:`AllocatorEntry` per name): adding an allocator is adding an entry. Heavy solver
libraries (cvxpy) are imported only when their allocator is built.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..exceptions import InputError
from ..params import Vehicle
from .base import Allocator
from .options import AllocatorOptions
from .pinv import PseudoInverseAllocator, weighted_pinv
from .problem import AllocationProblem, load_problem, parse_problem
from .registry import ALLOCATOR_NAMES, ALLOCATORS, AllocatorEntry
from .result import STATUSES, AllocationResult, BatchAllocationResult
from .setup import MET_TOL, AllocationSetup

__all__ = [
    "AllocationProblem",
    "load_problem",
    "parse_problem",
    "Allocator",
    "AllocationResult",
    "AllocationSetup",
    "AllocatorOptions",
    "BatchAllocationResult",
    "PseudoInverseAllocator",
    "ClosedFormAllocator",
    "QPAllocator",
    "FastQPAllocator",
    "RedistributedPinvAllocator",
    "DirectAllocator",
    "L1Allocator",
    "SequentialLSAllocator",
    "MinimalLSAllocator",
    "FixedPointAllocator",
    "PX4Allocator",
    "PX4Generic2019Allocator",
    "RateLimitedAllocator",
    "DynamicAllocator",
    "PrioritizedAllocator",
    "ALLOCATOR_NAMES",
    "ALLOCATORS",
    "AllocatorEntry",
    "MET_TOL",
    "STATUSES",
    "make_allocator",
    "weighted_pinv",
]


# Classes exported lazily (their modules import solver libraries), from the registry.
_LAZY_CLASSES = {e.cls: e for e in ALLOCATORS.values()}


def _table() -> str:
    rule = "=" * 24 + "  " + "=" * 66
    rows = [f"{'``' + repr(name).replace(chr(39), chr(34)) + '``':<24}  {e.description}"
            for name, e in ALLOCATORS.items()]
    return "\n".join([rule, f"{'name':<24}  method", rule, *rows, rule])


__doc__ = (__doc__ or "").replace("{allocator_table}", _table())


def make_allocator(name: str, vehicle: Vehicle | AllocationProblem,
                   options: AllocatorOptions | Mapping[str, Any] | None = None,
                   **kwargs: Any) -> Allocator:
    """Build an allocator by name.

    Parameters
    ----------
    name : str
        One of :data:`ALLOCATOR_NAMES` (see the table in :mod:`auvctl.allocation`).
    vehicle : Vehicle or AllocationProblem
        The vehicle whose thrusters to allocate (its problem is
        :meth:`AllocationProblem.from_vehicle`), or a raw allocation problem.
    options : AllocatorOptions or mapping, optional
        The constructor's options (e.g. ``weights``, ``dof_weights``,
        ``regularization``): the typed object a scenario or campaign built at load, or a
        plain dict, checked here once (:meth:`AllocatorOptions.build`).
    **kwargs
        More options, as keywords (added to ``options``).

    Returns
    -------
    Allocator

    Raises
    ------
    InputError
        If ``name`` is not one of :data:`ALLOCATOR_NAMES`, an option contradicts one the
        name fixes, the method does not take an option (the message lists those it
        takes) or an option's value has the wrong type.
    ParameterError
        From ``"closed-form"`` if the vehicle does not have the paper's layout.
    """
    if not isinstance(vehicle, Vehicle | AllocationProblem):
        raise InputError(f"make_allocator: expected a Vehicle or an AllocationProblem, got "
                         f"{type(vehicle).__name__}")
    if not (isinstance(options, AllocatorOptions) and options.method == name and not kwargs):
        if options is not None and not isinstance(options, Mapping):
            raise InputError(f"make_allocator: options: expected an AllocatorOptions or a "
                             f"mapping of option names to values, got "
                             f"{type(options).__name__}")
        options = AllocatorOptions.build(name, {**(options or {}), **kwargs})
    entry = ALLOCATORS[name]
    return entry.load()(vehicle, **entry.options, **options.as_kwargs())


def __getattr__(name: str) -> Any:
    # Lazy exports, so that importing auvctl.allocation does not import cvxpy.
    entry = _LAZY_CLASSES.get(name)
    if entry is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return entry.load()
