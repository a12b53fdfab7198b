"""Thrust allocation: the paper's pseudo-inverse family, QPs, fault cases, attainable sets.

One interface (:class:`Allocator`, :meth:`Allocator.allocate` returning an
:class:`AllocationResult`), one file per method:

========================  ==================================================================
name                      method
========================  ==================================================================
``"pinv"``                weighted pseudo-inverse (Eq. 18), faults by column removal, clipped
``"pinv-scaled"``         the same, scaled uniformly so the force keeps its direction
``"closed-form"``         the paper's closed forms (Eqs. 18, 21-23), paper layout only
``"qp"``                  bounded least-squares QP in cvxpy (DPP, Clarabel), the reference
``"fast-qp"``             the same QP with DAQP, set up once per health state
``"prioritized-qp"``      lexicographic: DOF priority levels, a DAQP solve per level
========================  ==================================================================

Build one with :func:`make_allocator`. Heavy solver libraries (cvxpy) are imported only when
their allocator is built.
"""

from __future__ import annotations

from typing import Any

from ..params import Vehicle
from .base import (
    MET_TOL,
    STATUSES,
    AllocationResult,
    AllocationSetup,
    Allocator,
    BatchAllocationResult,
)
from .pinv import PseudoInverseAllocator, weighted_pinv

__all__ = [
    "Allocator",
    "AllocationResult",
    "AllocationSetup",
    "BatchAllocationResult",
    "PseudoInverseAllocator",
    "ClosedFormAllocator",
    "QPAllocator",
    "FastQPAllocator",
    "PrioritizedAllocator",
    "ALLOCATOR_NAMES",
    "MET_TOL",
    "STATUSES",
    "make_allocator",
    "weighted_pinv",
]

#: Names accepted by :func:`make_allocator`.
ALLOCATOR_NAMES: tuple[str, ...] = ("pinv", "pinv-scaled", "closed-form", "qp", "fast-qp",
                                    "prioritized-qp")


def make_allocator(name: str, vehicle: Vehicle, **options: Any) -> Allocator:
    """Build an allocator by name.

    Parameters
    ----------
    name : {"pinv", "pinv-scaled", "closed-form", "qp", "fast-qp", "prioritized-qp"}
        The method (see the table in :mod:`auvctl.allocation`).
    vehicle : Vehicle
        The vehicle whose thrusters to allocate.
    **options
        Passed to the allocator's constructor (e.g. ``weights``, ``dof_weights``,
        ``regularization``).

    Returns
    -------
    Allocator

    Raises
    ------
    InputError
        If ``name`` is not one of :data:`ALLOCATOR_NAMES`.
    ParameterError
        From ``"closed-form"`` if the vehicle does not have the paper's layout.
    """
    from ..exceptions import InputError

    if name == "pinv":
        return PseudoInverseAllocator(vehicle, saturation="clip", **options)
    if name == "pinv-scaled":
        return PseudoInverseAllocator(vehicle, saturation="scale", **options)
    if name == "closed-form":
        from .closed_form import ClosedFormAllocator

        return ClosedFormAllocator(vehicle, **options)
    if name == "qp":
        from .qp import QPAllocator

        return QPAllocator(vehicle, **options)
    if name == "fast-qp":
        from .fast_qp import FastQPAllocator

        return FastQPAllocator(vehicle, **options)
    if name == "prioritized-qp":
        from .prioritized import PrioritizedAllocator

        return PrioritizedAllocator(vehicle, **options)
    raise InputError(
        f"unknown allocator {name!r}; expected one of {', '.join(ALLOCATOR_NAMES)}"
    )


def __getattr__(name: str) -> Any:
    # Lazy exports, so that importing auvctl.allocation does not import cvxpy.
    if name == "ClosedFormAllocator":
        from .closed_form import ClosedFormAllocator

        return ClosedFormAllocator
    if name == "QPAllocator":
        from .qp import QPAllocator

        return QPAllocator
    if name == "FastQPAllocator":
        from .fast_qp import FastQPAllocator

        return FastQPAllocator
    if name == "PrioritizedAllocator":
        from .prioritized import PrioritizedAllocator

        return PrioritizedAllocator
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
