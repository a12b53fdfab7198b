"""The registry of allocation methods: each name, its class, what it fixes, its family.

:data:`ALLOCATORS` is the one list :func:`~auvctl.allocation.make_allocator`, the package's
lazy class exports, its documentation table and :class:`~auvctl.allocation.options.
AllocatorOptions` (which options a method takes) read.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from .base import Allocator

__all__ = ["AllocatorEntry", "ALLOCATORS", "ALLOCATOR_NAMES"]

_PACKAGE = __name__.rpartition(".")[0]


@dataclass(frozen=True)
class AllocatorEntry:
    """How to build one named allocator.

    Attributes
    ----------
    module : str
        Module of :mod:`auvctl.allocation` that defines the class, e.g. ``"qp"``; imported
        only when the allocator is built (or the class is asked for).
    cls : str
        Class name in that module, an :class:`Allocator` subclass.
    description : str
        One line for documentation and command-line help.
    options : Mapping[str, Any]
        Constructor options this name fixes (e.g. ``{"saturation": "scale"}``); the caller's
        options are added to them and may not override them.
    family : str
        ``"paper"`` (the paper's pseudo-inverse family), ``"qp"`` (the bounded QPs: weighted
        and prioritised) or
        ``"literature"`` (the standard methods compared in ``docs/allocation.rst``).
    """

    module: str
    cls: str
    description: str
    options: Mapping[str, Any] = field(default_factory=dict)
    family: str = "paper"

    def load(self) -> type[Allocator]:
        """Import the module and return the allocator class."""
        return getattr(importlib.import_module(f"{_PACKAGE}.{self.module}"), self.cls)

    def accepted(self) -> tuple[str, ...]:
        """Options a caller may give: the constructor's keyword-only ones, minus fixed ones."""
        import inspect

        sig = inspect.signature(self.load().__init__)
        return tuple(n for n, p in sig.parameters.items()
                     if p.kind is p.KEYWORD_ONLY and n not in self.options)


#: Every allocator :func:`make_allocator` builds, by name (the table of this module).
ALLOCATORS: Mapping[str, AllocatorEntry] = MappingProxyType({
    "pinv": AllocatorEntry(
        "pinv", "PseudoInverseAllocator",
        "weighted pseudo-inverse (Eq. 18), faults by column removal, clipped",
        MappingProxyType({"saturation": "clip"})),
    "pinv-scaled": AllocatorEntry(
        "pinv", "PseudoInverseAllocator",
        "the same, scaled uniformly so the force keeps its direction",
        MappingProxyType({"saturation": "scale"})),
    "closed-form": AllocatorEntry(
        "closed_form", "ClosedFormAllocator",
        "the paper's closed forms (Eqs. 18, 21-23), paper layout only"),
    "qp": AllocatorEntry(
        "qp", "QPAllocator",
        "bounded least-squares QP in cvxpy (DPP, Clarabel), the reference", family="qp"),
    "fast-qp": AllocatorEntry(
        "fast_qp", "FastQPAllocator",
        "the same QP with DAQP, set up once per health state", family="qp"),
    "rpi": AllocatorEntry(
        "redistributed", "RedistributedPinvAllocator",
        "redistributed pseudo-inverse: saturate, remove, re-solve", family="literature"),
    "direct": AllocatorEntry(
        "direct", "DirectAllocator",
        "direct allocation (Durham): largest scaling of the demand, by LP",
        family="literature"),
    "lp-error": AllocatorEntry(
        "l1", "L1Allocator", "l1: smallest l1 residual, then smallest total thrust (LP)",
        MappingProxyType({"objective": "error"}), family="literature"),
    "lp-thrust": AllocatorEntry(
        "l1", "L1Allocator", "l1: smallest total thrust, direction kept outside the set (LP)",
        MappingProxyType({"objective": "thrust"}), family="literature"),
    "sls": AllocatorEntry(
        "sequential", "SequentialLSAllocator",
        "sequential least squares: error first, then effort (BVLS + DAQP)",
        family="literature"),
    "mls": AllocatorEntry(
        "mls", "MinimalLSAllocator",
        "minimal least squares: the SLS problem in one active-set phase",
        family="literature"),
    "fixed-point": AllocatorEntry(
        "fixed_point", "FixedPointAllocator",
        "fixed-point iteration (Burken et al.), 100 iterations at most", family="literature"),
    "px4": AllocatorEntry(
        "px4", "PX4Allocator",
        "PX4's current sequential desaturation (airmode variants, yaw last with a margin)",
        family="literature"),
    "px4-2019": AllocatorEntry(
        "px4", "PX4Generic2019Allocator",
        "PX4's generic 2019 desaturation: rows in priority order, then clipped",
        family="literature"),
    "sls-rate": AllocatorEntry(
        "rate_limits", "RateLimitedAllocator",
        "SLS within the rotor's per-period thrust-change bounds", family="literature"),
    "dynamic": AllocatorEntry(
        "dynamic", "DynamicAllocator",
        "dynamic allocation (Härkegård): penalty on the thrust change", family="literature"),
    "prioritized-qp": AllocatorEntry(
        "prioritized", "PrioritizedAllocator",
        "lexicographic: DOF priority levels, a DAQP solve per level", family="qp"),
})

#: Names accepted by :func:`make_allocator`, in the order of :data:`ALLOCATORS`.
ALLOCATOR_NAMES: tuple[str, ...] = tuple(ALLOCATORS)
