"""Strict reading of TOML configuration files (vehicles, scenarios, campaigns).

A :class:`TableReader` wraps one TOML table. Each typed getter checks the value and records
the key as known; :meth:`TableReader.finish` then rejects every key that was not asked for,
so a misspelt key is an error instead of a silently ignored setting. Every message names the
file, the dotted key, what was expected and what came::

    paper-auv.toml: rigid_body.mass: expected a positive number, got -390.0
"""

from __future__ import annotations

import contextlib
import difflib
import math
import tomllib
from collections.abc import Iterable, Iterator
from contextvars import ContextVar
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._files import read_bounded
from .exceptions import ParameterError

__all__ = ["TableReader", "read_toml", "parse_toml_text", "MISSING", "MAX_NESTING",
           "MAX_MAGNITUDE",
           "builtin_names", "resolve_file", "closest_names", "nearest_names",
           "hyphenated", "recording_keys"]

#: Where :func:`recording_keys` collects what the readers ask for (None: not recording).
_RECORDER: ContextVar[list[dict[str, Any]] | None] = ContextVar("auvctl_config_recorder",
                                                                default=None)


@contextlib.contextmanager
def recording_keys() -> Iterator[list[dict[str, Any]]]:
    """Within the block, record every key a :class:`TableReader` is asked for.

    Each record is a dict: ``source`` (the file's name), ``prefix`` (the dotted path of the
    table, ``"faults[0]"`` inside an array of tables), ``key``, ``schema`` (what the getter
    accepts, as JSON Schema: type, bounds, choices, length), ``required`` and, where the
    reader has one, ``default``; a table whose keys the reader lists itself (options
    passed on as they are) gives a record with ``key`` None and ``open`` true. This is
    how the JSON Schemas of the configuration files are generated from the readers
    (``auvctl schema``): they say what the readers read, not a copy of it. Nothing else
    changes while recording.
    """
    records: list[dict[str, Any]] = []
    token = _RECORDER.set(records)
    try:
        yield records
    finally:
        _RECORDER.reset(token)


def _json_default(value: Any) -> Any:
    """A getter's default as JSON (None when it is not a plain value)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list | tuple) and all(isinstance(v, int | float | str)
                                               and not isinstance(v, bool) for v in value):
        return list(value)
    return None


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


#: Sentinel meaning "this key is required".
MISSING: Any = _Missing()


def _data_folder(kind: str) -> Path:
    from importlib import resources

    return Path(str(resources.files("auvctl") / "data" / kind))


def builtin_names(kind: str) -> list[str]:
    """Names of the TOML files of one kind shipped with auvctl (``auvctl/data/<kind>/``).

    Parameters
    ----------
    kind : str
        The data folder: ``"vehicles"``, ``"scenarios"``, ``"campaigns"`` or ``"problems"``.
    """
    folder = _data_folder(kind)
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def nearest_names(name: str, choices: Iterable[str], n: int = 3) -> list[str]:
    """The ``n`` names of ``choices`` most like ``name``, most alike first.

    Alike by :class:`difflib.SequenceMatcher` ratio on the lower-case names with ``_`` read
    as ``-`` (so ``paper_case2`` and ``Paper-Case2`` are next to ``paper-case2``); ties
    keep the order of ``choices``. Always ``min(n, len(choices))`` names, however far.

    Parameters
    ----------
    name : str
        The unknown name.
    choices : iterable of str
        The known names.
    n : int, default 3

    Returns
    -------
    list of str
    """
    known = list(dict.fromkeys(choices))

    def norm(text: str) -> str:
        return str(text).lower().replace("_", "-")

    key = norm(name)
    score = {c: difflib.SequenceMatcher(None, key, norm(c)).ratio() for c in known}
    return sorted(known, key=lambda c: -score[c])[:n]


def closest_names(name: str, choices: Iterable[str], n: int = 3) -> str:
    """``"; closest: 'a', 'b', 'c'"``: the tail of an unknown-name message.

    Parameters
    ----------
    name : str
        The unknown name.
    choices : iterable of str
        The known names.
    n : int, default 3
        How many to name.

    Returns
    -------
    str
        ``""`` when there are no choices. See :func:`nearest_names`.
    """
    near = nearest_names(name, choices, n)
    return "; closest: " + ", ".join(repr(c) for c in near) if near else ""


def hyphenated(name: str, choices: Iterable[str]) -> tuple[str, str | None]:
    """A name in the hyphenated spelling of ``choices``, and a note if it was respelt.

    Names are written with hyphens everywhere (``paper-cases``, ``fault-map``); an old
    spelling with underscores is accepted: ``hyphenated("paper_cases", [...])`` gives
    ``("paper-cases", "'paper_cases' is spelt 'paper-cases' now")``. A name already known,
    or unknown either way, comes back unchanged without a note.

    Parameters
    ----------
    name : str
    choices : iterable of str

    Returns
    -------
    name : str
    note : str or None
    """
    known = set(choices)
    if name in known:
        return name, None
    respelt = str(name).replace("_", "-")
    if respelt in known:
        return respelt, f"{name!r} is spelt {respelt!r} now"
    return name, None


def resolve_file(kind: str, name_or_path: str | Path) -> Path:
    """The file a built-in name or a user's path refers to.

    Parameters
    ----------
    kind : str
        The data folder: ``"vehicles"``, ``"scenarios"``, ``"campaigns"`` or ``"problems"``.
    name_or_path : str or pathlib.Path
        A built-in name (see :func:`builtin_names`) or the path of a TOML file.

    Raises
    ------
    ParameterError
        If it is neither a built-in name nor a ``.toml`` path nor an existing file.
    """
    text = str(name_or_path)
    names = builtin_names(kind)
    text_h, _ = hyphenated(text, names)
    if text_h in names and not Path(text).exists():
        return _data_folder(kind) / f"{text_h}.toml"
    path = Path(text)
    try:
        exists = path.exists()
    except OSError:  # e.g. a name longer than the file system allows
        exists = False
    if path.suffix != ".toml" and not exists or not text:
        what = kind.rstrip("s")
        raise ParameterError(f"unknown {what} {_short(text)!r}: not a built-in {what} "
                             f"and not a .toml file{closest_names(text, names)} "
                             f"('auvctl list {kind}' shows them all)")
    return path


def _short(text: str, limit: int = 80) -> str:
    """``text`` cut to ``limit`` characters for an error message."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


#: Largest magnitude of a number in a configuration file (SI units). Nothing auvctl reads
#: is meant to be larger (1e12 s is 30,000 years; 1e12 N or kg is beyond any vehicle), and
#: a value such as 1e200 is a mistyped exponent that would overflow the arithmetic built on
#: it (squares, products of gains and states) instead of giving an error.
MAX_MAGNITUDE = 1e12

#: Deepest nesting of tables and arrays accepted in a configuration file. The shipped files
#: nest at most 3 deep (``path.waypoints``: a table holding a list of lists); 32 leaves room
#: for any real file and keeps recursive readers (copying, JSON) far from Python's limit.
MAX_NESTING = 32

#: Largest TOML file read [bytes]: a vehicle, scenario or campaign file is a few kB.
MAX_TOML_BYTES = 4 * 2**20


def _nesting_depth(value: Any) -> int:
    """Deepest nesting of dicts and lists in ``value`` (0 for a scalar), without recursion."""
    deepest = 0
    stack = [(value, 0)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, dict):
            children = node.values()
        elif isinstance(node, list):
            children = node
        else:
            deepest = max(deepest, depth)
            continue
        deepest = max(deepest, depth + 1)
        if depth + 1 <= MAX_NESTING:
            stack.extend((child, depth + 1) for child in children)
    return deepest


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning I/O, encoding and syntax errors into :class:`ParameterError`.

    Parameters
    ----------
    path : str or pathlib.Path
        File to read: UTF-8 text, as the TOML specification requires.

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    ParameterError
        If the file is missing, unreadable, not a regular file (a FIFO or device is refused
        without blocking), larger than :data:`MAX_TOML_BYTES`, not UTF-8, not valid TOML, or
        nested more than :data:`MAX_NESTING` deep.
    """
    path = Path(path)
    raw = read_bounded(path, MAX_TOML_BYTES, what="TOML file")
    return parse_toml_text(raw, str(path))


def parse_toml_text(raw: bytes | str, source: str) -> dict[str, Any]:
    """Parse TOML text (bytes must be UTF-8), with the checks of :func:`read_toml`.

    Parameters
    ----------
    raw : bytes or str
        The document.
    source : str
        Name used in error messages (usually the file name).

    Returns
    -------
    dict
        The parsed document.
    """
    if isinstance(raw, bytes):
        if raw[:2] in (b"\xff\xfe", b"\xfe\xff") or raw[:4] in (b"\xff\xfe\x00\x00",
                                                            b"\x00\x00\xfe\xff"):
            raise ParameterError(f"{source}: the file is UTF-16 or UTF-32 text; expected "
                                 "UTF-8 (TOML files are UTF-8; re-save it as UTF-8)")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = raw[: exc.start].count(b"\n") + 1
            raise ParameterError(
                f"{source}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at line {line}); "
                "expected a UTF-8 TOML file (re-save it as UTF-8)") from exc
    else:
        text = raw
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark is harmless
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{source}: not valid TOML: {exc}") from exc
    except RecursionError as exc:
        raise ParameterError(f"{source}: tables or arrays nested too deeply; expected at "
                             f"most {MAX_NESTING} levels") from exc
    if _nesting_depth(data) > MAX_NESTING:
        raise ParameterError(f"{source}: tables or arrays nested too deeply; expected at "
                             f"most {MAX_NESTING} levels")
    return data


def _describe(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"a list of {len(value)} items {value!r}" if len(value) < 8 else "a long list"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {_short(value)!r}"
    return repr(value)


class TableReader:
    """Typed, strict access to one TOML table.

    Parameters
    ----------
    data : dict
        The table.
    source : str
        Name of the file, used as the prefix of every error message.
    prefix : str, optional
        Dotted path of this table inside the file (``""`` for the top level).
    """

    def __init__(self, data: dict[str, Any], source: str, prefix: str = "") -> None:
        if not isinstance(data, dict):
            raise ParameterError(f"{source}: {prefix or 'top level'}: expected a table, "
                                 f"got {_describe(data)}")
        self.data = data
        self.source = source
        self.prefix = prefix
        self._seen: set[str] = set()

    # -- helpers -------------------------------------------------------------------------
    def where(self, key: str) -> str:
        """Dotted name of ``key`` with the file prefix, for error messages."""
        return f"{self.source}: {self.prefix + '.' if self.prefix else ''}{key}"

    def error(self, key: str, expected: str, got: Any) -> ParameterError:
        """Build the standard error for ``key``."""
        return ParameterError(f"{self.where(key)}: expected {expected}, got {_describe(got)}")

    def has(self, key: str) -> bool:
        """True if ``key`` is present (does not mark it as read)."""
        return key in self.data

    def _record(self, key: str, schema: dict[str, Any], default: Any) -> None:
        """Note what ``key`` accepts while :func:`recording_keys` is on."""
        records = _RECORDER.get()
        if records is None:
            return
        entry = {"source": self.source, "prefix": self.prefix, "key": key, "schema": schema,
                 "required": default is MISSING}
        if default is not MISSING and _json_default(default) is not None:
            entry["default"] = _json_default(default)
        records.append(entry)

    def _get(self, key: str, default: Any) -> Any:
        self._seen.add(key)
        if key in self.data:
            return self.data[key]
        if default is MISSING:
            close = difflib.get_close_matches(key, [k for k in self.data if k not in self._seen],
                                              n=1)
            hint = f" (found {close[0]!r}: a misspelling?)" if close else ""
            raise ParameterError(f"{self.where(key)}: missing required key{hint}")
        return default

    # -- typed getters -------------------------------------------------------------------
    def number(
        self,
        key: str,
        default: Any = MISSING,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        nonpositive: bool = False,
        minimum: float | None = None,
        maximum: float | None = None,
    ) -> float:
        """A finite real number, optionally constrained in sign or range."""
        schema: dict[str, Any] = {"type": "number"}
        if positive:
            schema["exclusiveMinimum"] = 0
        if nonnegative:
            schema["minimum"] = 0
        if nonpositive:
            schema["maximum"] = 0
        if minimum is not None:
            schema["minimum"] = max(minimum, schema.get("minimum", minimum))
        if maximum is not None:
            schema["maximum"] = min(maximum, schema.get("maximum", maximum))
        self._record(key, schema, default)
        value = self._get(key, default)
        if value is default and default is not MISSING and key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, "a number", value)
        try:
            value = float(value)
        except OverflowError:  # an integer beyond the float range
            raise self.error(key, f"a number of magnitude <= {MAX_MAGNITUDE:g}", value) from None
        if not math.isfinite(value):
            raise self.error(key, "a finite number", value)
        if abs(value) > MAX_MAGNITUDE:
            raise self.error(key, f"a number of magnitude <= {MAX_MAGNITUDE:g}", value)
        if positive and value <= 0:
            raise self.error(key, "a positive number", value)
        if nonnegative and value < 0:
            raise self.error(key, "a non-negative number", value)
        if nonpositive and value > 0:
            raise self.error(key, "a number <= 0 (Fossen's sign convention)", value)
        if minimum is not None and value < minimum:
            raise self.error(key, f"a number >= {minimum:g}", value)
        if maximum is not None and value > maximum:
            raise self.error(key, f"a number <= {maximum:g}", value)
        return value

    def integer(self, key: str, default: Any = MISSING, *, minimum: int | None = None) -> int:
        """An integer, optionally at least ``minimum``."""
        self._record(key, {"type": "integer"} | ({} if minimum is None
                                                 else {"minimum": minimum}), default)
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, "an integer", value)
        if minimum is not None and value < minimum:
            raise self.error(key, f"an integer >= {minimum}", value)
        return value

    def string(self, key: str, default: Any = MISSING, *, choices: tuple[str, ...] = ()) -> str:
        """A string, optionally one of ``choices``."""
        self._record(key, {"type": "string"} | ({"enum": list(choices)} if choices else {}),
                     default)
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, str):
            raise self.error(key, "a string", value)
        if choices and value not in choices:
            raise self.error(key, "one of " + ", ".join(repr(c) for c in choices), value)
        return value

    def boolean(self, key: str, default: Any = MISSING) -> bool:
        """A boolean."""
        self._record(key, {"type": "boolean"}, default)
        value = self._get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, "true or false", value)
        return value

    def vector(
        self,
        key: str,
        length: int | None,
        default: Any = MISSING,
        *,
        nonpositive: bool = False,
        positive: bool = False,
    ) -> NDArray[np.float64]:
        """A list of ``length`` finite numbers (any length if ``None``) as a float array."""
        items: dict[str, Any] = {"type": "number"}
        if positive:
            items["exclusiveMinimum"] = 0
        if nonpositive:
            items["maximum"] = 0
        schema: dict[str, Any] = {"type": "array", "items": items}
        if length is not None:
            schema["minItems"] = schema["maxItems"] = length
        self._record(key, schema, default)
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value if value is None else np.asarray(value, dtype=float)
        what = f"a list of {length} numbers" if length else "a list of numbers"
        if not isinstance(value, list) or (length is not None and len(value) != length):
            raise self.error(key, what, value)
        if any(isinstance(v, bool) or not isinstance(v, int | float) for v in value):
            raise self.error(key, what, value)
        try:
            arr = np.asarray(value, dtype=float)
        except OverflowError:  # an integer beyond the float range
            raise self.error(key, "finite numbers", value) from None
        if not np.all(np.isfinite(arr)):
            raise self.error(key, "finite numbers", value)
        if np.any(abs(arr) > MAX_MAGNITUDE):
            raise self.error(key, f"numbers of magnitude <= {MAX_MAGNITUDE:g}", value)
        if nonpositive and np.any(arr > 0):
            raise self.error(key, "numbers <= 0 (Fossen's sign convention)", value)
        if positive and np.any(arr <= 0):
            raise self.error(key, "positive numbers", value)
        return arr

    def table(self, key: str, default: Any = MISSING) -> TableReader:
        """A sub-table, as a :class:`TableReader` (an empty one if absent and defaulted)."""
        self._record(key, {"type": "object"}, default)
        value = self._get(key, default)
        name = f"{self.prefix}.{key}" if self.prefix else key
        if not isinstance(value, dict):
            raise self.error(key, "a table", value)
        return TableReader(value, self.source, name)

    def tables(self, key: str, default: Any = MISSING) -> list[TableReader]:
        """An array of tables (``[[key]]``), each as a :class:`TableReader`."""
        self._record(key, {"type": "array", "items": {"type": "object"}}, default)
        value = self._get(key, default)
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, "an array of tables ([[" + key + "]])", value)
        name = f"{self.prefix}.{key}" if self.prefix else key
        return [TableReader(v, self.source, f"{name}[{i}]") for i, v in enumerate(value)]

    def raw(self, key: str, default: Any = MISSING,
            schema: dict[str, Any] | None = None) -> Any:
        """The value as parsed, for callers that check it themselves (``schema``: what
        they accept, as JSON Schema, for :func:`recording_keys`; anything if omitted)."""
        self._record(key, schema or {}, default)
        return self._get(key, default)

    def keys(self) -> Iterator[str]:
        """The keys present in this table."""
        records = _RECORDER.get()
        if records is not None:  # the caller reads keys it does not name: an open table
            records.append({"source": self.source, "prefix": self.prefix, "key": None,
                            "open": True})
        return iter(self.data)

    def finish(self) -> None:
        """Reject keys that no getter asked for, suggesting the nearest known key."""
        unknown = [k for k in self.data if k not in self._seen]
        if unknown:
            key = unknown[0]
            close = difflib.get_close_matches(key, sorted(self._seen), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            known = ", ".join(sorted(self._seen)) or "none"
            raise ParameterError(f"{self.where(key)}: unknown key (known keys: {known}){hint}")
