"""An allocator's options as one typed, frozen object, checked once where they enter.

:class:`AllocatorOptions` holds the constructor options of one named method (``weights``,
``dof_weights``, ``epsilon``, solver settings, ...). It is built where options enter --
a scenario's ``[allocator]`` table (:func:`read_allocator_options`), a campaign, or
:func:`~auvctl.allocation.make_allocator` for a plain dict from Python -- and rejects
there an option the method does not take (naming the method and its closest valid
option) or a value of the wrong type (:data:`OPTION_TYPES`). The method's constructor then
checks what only it can (a weight per thruster, positive, ...) when the allocator is
built, which a scenario does at load (:meth:`~auvctl.scenario.Scenario.check_allocator`).
The same table gives the JSON Schema of the ``[allocator]`` table (``auvctl schema``).
"""

from __future__ import annotations

import copy
import numbers
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ..config import TableReader, closest_names
from ..exceptions import InputError
from .registry import ALLOCATOR_NAMES, ALLOCATORS

__all__ = ["AllocatorOptions", "OptionType", "OPTION_TYPES", "read_allocator_options"]


def _number(v: Any) -> bool:
    # Python's and NumPy's real numbers (np.int64, np.float64), not booleans.
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


def _numbers(v: Any) -> bool:
    # A list or tuple from a file, or an array from Python: one dimension of real numbers.
    if isinstance(v, list | tuple):
        return all(_number(x) for x in v)
    return isinstance(v, np.ndarray) and v.ndim == 1 and v.dtype.kind in "iuf"


def _names(v: Any) -> bool:
    return isinstance(v, list | tuple) and all(isinstance(x, str) for x in v)


def _levels(v: Any) -> bool:
    return isinstance(v, list | tuple) and all(
        isinstance(lv, list | tuple) and all(isinstance(x, str | int) and not isinstance(
            x, bool) for x in lv) for lv in v)


@dataclass(frozen=True)
class OptionType:
    """What one allocator option's value must be.

    Attributes
    ----------
    expected : str
        Words for messages (``"a number"``).
    check : callable
        ``check(value) -> bool``.
    schema : dict
        The same as JSON Schema.
    """

    expected: str
    check: Callable[[Any], bool]
    schema: Mapping[str, Any]


_NUMBER = OptionType("a number", _number, {"type": "number"})
_NUMBERS = OptionType("a list of numbers", _numbers,
                      {"type": "array", "items": {"type": "number"}})
# The solver's own settings: their keys are the solver's, checked when it is built.
_TABLE = OptionType("a table of solver settings", lambda v: isinstance(v, Mapping),
                    {"type": "object", "additionalProperties": True})
_DAQP = OptionType("a table of DAQP settings", _TABLE.check, _TABLE.schema)
_BOOL = OptionType("true or false", lambda v: isinstance(v, bool), {"type": "boolean"})
_STRING = OptionType("a string", lambda v: isinstance(v, str), {"type": "string"})

#: Every option an allocator of :mod:`auvctl.allocation` takes, by name, with the type its
#: value must have (the constructors' keyword-only parameters; a test checks that each
#: method's options are here).
OPTION_TYPES: Mapping[str, OptionType] = MappingProxyType({
    "weights": _NUMBERS,
    "dof_weights": _NUMBERS,
    "epsilon": _NUMBER,
    "regularization": OptionType("'null' or 'full'", lambda v: v in ("null", "full"),
                                 {"type": "string", "enum": ["null", "full"]}),
    "solver": _STRING,
    "solver_options": _TABLE,
    "retry_options": _TABLE,
    "settings": _DAQP,
    "polish": _BOOL,
    "max_iter": OptionType("a whole number", lambda v: isinstance(v, numbers.Integral)
                           and not isinstance(v, bool | np.bool_), {"type": "integer"}),
    "tol": _NUMBER,
    "airmode": _STRING,
    "priority": OptionType("a list of row names", _names,
                           {"type": "array", "items": {"type": "string"}}),
    "period": _NUMBER,
    "change_weights": OptionType("a number or a list of numbers",
                                 lambda v: _number(v) or _numbers(v),
                                 {"type": ["number", "array"], "items": {"type": "number"}}),
    "rate_limit": _BOOL,
    "levels": OptionType("a list of lists of row names or numbers (a list a level)", _levels,
                         {"type": "array", "items": {"type": "array", "items": {
                             "type": ["string", "integer"]}}}),
})


@dataclass(frozen=True)
class AllocatorOptions(Mapping[str, Any]):
    """The constructor options of one named allocator, checked (read-only).

    A read-only mapping of option name to value, so ``dict(options)`` and ``**options``
    work; build it with :meth:`build`.

    Attributes
    ----------
    method : str
        A key of :data:`~auvctl.allocation.ALLOCATORS`.
    given : Mapping[str, Any]
        The options given (not the method's defaults), as given. (Not ``values``: that is
        the mapping's own method.)
    """

    method: str
    given: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "given", MappingProxyType(dict(self.given)))

    @classmethod
    def build(cls, method: str, options: Mapping[str, Any] | None = None,
              where: str = "") -> AllocatorOptions:
        """Check ``options`` for ``method`` and return them typed.

        Parameters
        ----------
        method : str
            An allocator name (:data:`~auvctl.allocation.ALLOCATOR_NAMES`).
        options : mapping, optional
            Option name to value; an :class:`AllocatorOptions` of another method is
            checked again for this one.
        where : str
            Prefix of the messages (a file and table, ``"case.toml: allocator"``).

        Raises
        ------
        InputError
            For an unknown method, an option the method fixes or does not take (the
            message names the method and the closest option it takes) or a value of the
            wrong type.
        """
        at = f"{where}: " if where else ""
        dot = f"{where}." if where else ""
        entry = ALLOCATORS.get(method)
        if entry is None:
            raise InputError(f"{at}unknown allocator {method!r}; expected one of "
                             f"{', '.join(ALLOCATOR_NAMES)}")
        given = dict(options or {})
        fixed = sorted(set(entry.options) & set(given))
        if fixed:
            raise InputError(f"{at}allocator {method!r} fixes option(s) {', '.join(fixed)}; "
                             "expected them not to be given")
        accepted = entry.accepted()
        for key, value in given.items():
            if key not in accepted:
                takes = (f"it takes {', '.join(map(repr, accepted))}"
                         + closest_names(str(key), accepted, 1)) if accepted else \
                    "it takes no options"
                raise InputError(f"{dot}{key}: not an option of allocator {method!r}; "
                                 + takes)
            kind = OPTION_TYPES[key]
            # None (from Python; a file has none) asks for the constructor's default.
            if value is not None and not kind.check(value):
                raise InputError(f"{dot}{key}: expected {kind.expected} (an option of "
                                 f"allocator {method!r}), got {value!r}")
        return cls(method, given)

    def as_kwargs(self) -> dict[str, Any]:
        """A fresh copy of the options, for the constructor (which may keep what it gets)."""
        return copy.deepcopy(dict(self.given))

    def __getitem__(self, key: str) -> Any:
        return self.given[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.given)

    def __len__(self) -> int:
        return len(self.given)

    def __reduce__(self) -> tuple:
        # A read-only mapping does not pickle; rebuild from a plain dict (checked already).
        return (type(self), (self.method, dict(self.given)))

    def __repr__(self) -> str:
        return f"AllocatorOptions({self.method!r}, {dict(self.given)!r})"


def read_allocator_options(table: TableReader, method: str) -> AllocatorOptions:
    """The options of an ``[allocator]`` table (every key but ``name``), for ``method``.

    Each option of :data:`OPTION_TYPES` is read with its JSON Schema recorded (so
    ``auvctl schema`` describes the table); then :meth:`AllocatorOptions.build` checks
    them for the method. Call ``table.finish()`` afterwards.

    Parameters
    ----------
    table : TableReader
        The ``[allocator]`` table, its ``name`` already read.
    method : str
        That name.

    Raises
    ------
    ParameterError
        Naming the file and table, the method and the closest option it takes.
    """
    from ..exceptions import ParameterError

    given = {k: v for k, v in table.data.items() if k != "name"}
    for key, kind in OPTION_TYPES.items():
        table.raw(key, None, schema=dict(kind.schema))
    where = f"{table.source}: {table.prefix or 'allocator'}"
    try:
        return AllocatorOptions.build(method, given, where)
    except InputError as exc:
        raise ParameterError(str(exc)) from exc
