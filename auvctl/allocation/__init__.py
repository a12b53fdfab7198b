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
``"rpi"``                 redistributed pseudo-inverse (cascaded generalised inverse)
``"direct"``              direct allocation (Durham): the demand scaled into the set, by LP
``"lp-error"``            ℓ1: smallest ℓ1 residual, then smallest total thrust (two LPs)
``"lp-thrust"``           ℓ1: smallest total thrust, the demand's direction kept (two LPs)
``"sls"``                 sequential least squares: error, then effort (BVLS + DAQP)
``"mls"``                 minimal least squares: the same problem, one active-set phase
``"fixed-point"``         Burken et al.'s fixed-point iteration on a weighted QP
``"px4"``                 PX4's sequential desaturation of the pseudo-inverse
``"sls-rate"``            SLS within per-period thrust-change bounds from the rotor model
``"dynamic"``             Härkegård's dynamic allocation (penalty on the change), rate-limited
========================  ==================================================================

:data:`METHODS` describes each; the options a method takes are its constructor's keyword
arguments, and :func:`make_allocator` refuses others with an
:class:`~auvctl.exceptions.InputError` naming the ones it accepts.

Build one with :func:`make_allocator`. Heavy solver libraries (cvxpy) are imported only when
their allocator is built.
"""

from __future__ import annotations

from dataclasses import dataclass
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
    "ALLOCATOR_NAMES",
    "METHODS",
    "MethodEntry",
    "MET_TOL",
    "STATUSES",
    "make_allocator",
    "weighted_pinv",
]

@dataclass(frozen=True)
class MethodEntry:
    """One allocation method of :func:`make_allocator`.

    Attributes
    ----------
    module : str
        Module of :mod:`auvctl.allocation` that holds the class.
    cls : str
        Class name.
    fixed : dict
        Keyword arguments the name fixes (e.g. ``saturation="scale"``).
    family : str
        ``"paper"`` (the paper's pseudo-inverse family), ``"qp"`` (the weighted QP) or
        ``"literature"`` (the standard methods compared in ``docs/allocation.rst``).
    description : str
        One line, for listings and ``--help``.
    """

    module: str
    cls: str
    fixed: dict[str, Any]
    family: str
    description: str

    def load(self) -> type:
        """The allocator class (imported on first use)."""
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{self.module}"), self.cls)

    def options(self) -> tuple[str, ...]:
        """Keyword options the method accepts (its constructor's, minus the fixed ones)."""
        import inspect

        sig = inspect.signature(self.load().__init__)
        return tuple(n for n, p in sig.parameters.items()
                     if p.kind is p.KEYWORD_ONLY and n not in self.fixed)


#: Every method of :func:`make_allocator`, by name.
METHODS: dict[str, MethodEntry] = {
    "pinv": MethodEntry("pinv", "PseudoInverseAllocator", {"saturation": "clip"}, "paper",
                        "weighted pseudo-inverse (Eq. 18), faults by column removal, clipped"),
    "pinv-scaled": MethodEntry("pinv", "PseudoInverseAllocator", {"saturation": "scale"},
                               "paper", "the pseudo-inverse scaled uniformly into the bounds"),
    "closed-form": MethodEntry("closed_form", "ClosedFormAllocator", {}, "paper",
                               "the paper's closed forms (Eqs. 18, 21-23), paper layout only"),
    "qp": MethodEntry("qp", "QPAllocator", {}, "qp",
                      "bounded weighted least-squares QP in cvxpy/Clarabel (the reference)"),
    "fast-qp": MethodEntry("fast_qp", "FastQPAllocator", {}, "qp",
                           "the same weighted QP solved by DAQP"),
    "rpi": MethodEntry("redistributed", "RedistributedPinvAllocator", {}, "literature",
                       "redistributed pseudo-inverse: saturate, remove, re-solve"),
    "direct": MethodEntry("direct", "DirectAllocator", {}, "literature",
                          "direct allocation (Durham): largest scaling of the demand, by LP"),
    "lp-error": MethodEntry("l1", "L1Allocator", {"objective": "error"}, "literature",
                            "l1: smallest l1 residual, then smallest total thrust (LP)"),
    "lp-thrust": MethodEntry("l1", "L1Allocator", {"objective": "thrust"}, "literature",
                             "l1: smallest total thrust, direction kept outside the set (LP)"),
    "sls": MethodEntry("sequential", "SequentialLSAllocator", {}, "literature",
                       "sequential least squares: error first, then effort (BVLS + DAQP)"),
    "mls": MethodEntry("mls", "MinimalLSAllocator", {}, "literature",
                       "minimal least squares: the SLS problem in one active-set phase"),
    "fixed-point": MethodEntry("fixed_point", "FixedPointAllocator", {}, "literature",
                               "fixed-point iteration (Burken et al.), 100 iterations at most"),
    "px4": MethodEntry("px4", "PX4Allocator", {}, "literature",
                       "PX4 autopilot's sequential desaturation of the pseudo-inverse"),
    "sls-rate": MethodEntry("rate_limits", "RateLimitedAllocator", {}, "literature",
                            "SLS within the rotor's per-period thrust-change bounds"),
    "dynamic": MethodEntry("dynamic", "DynamicAllocator", {}, "literature",
                           "dynamic allocation (Härkegård): penalty on the thrust change"),
}

#: Names accepted by :func:`make_allocator`.
ALLOCATOR_NAMES: tuple[str, ...] = tuple(METHODS)


def make_allocator(name: str, vehicle: Vehicle, **options: Any) -> Allocator:
    """Build an allocator by name.

    Parameters
    ----------
    name : str
        The method, one of :data:`ALLOCATOR_NAMES` (see the table in
        :mod:`auvctl.allocation`).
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
        If ``name`` is not one of :data:`ALLOCATOR_NAMES`, or the method does not take one
        of the ``options`` (the message lists those it takes).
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
    entry = METHODS.get(name)
    if entry is None:
        raise InputError(
            f"unknown allocator {name!r}; expected one of {', '.join(ALLOCATOR_NAMES)}"
        )
    accepted = entry.options()
    refused = [k for k in options if k not in accepted]
    if refused:
        raise InputError(
            f"allocator {name!r} does not support the option{'s' if len(refused) > 1 else ''} "
            f"{', '.join(map(repr, refused))}; it accepts "
            f"{', '.join(map(repr, accepted)) if accepted else 'no options'}"
        )
    return entry.load()(vehicle, **entry.fixed, **options)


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
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
