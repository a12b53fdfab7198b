"""``auvctl schema``: JSON Schemas of the vehicle, scenario and campaign files.

The schemas are generated from the readers themselves: every shipped file of a kind is
read with :func:`auvctl.config.recording_keys` on, which records each key the reader asks
for (its type, bounds, choices, length, default, whether it is required), and the records
of all files are merged into one schema. So a schema says what auvctl reads -- a key the
reader rejects is not in it (``additionalProperties`` false), except in the tables whose
keys the reader passes on as they are (a method's or a fault kind's options). A key only
some readers ask for (a table present in one file) is in the schema when one shipped file
uses it; required means required by the reader wherever the table appears.

Editors complete and check a TOML file against its schema (Taplo and the Even Better TOML
extension: a first line ``#:schema ./scenario.schema.json``).
"""

from __future__ import annotations

import argparse
import re
from typing import Any

from ._common import known_name, print_json

#: File kind -> (data folder, loader of a built-in name).
KINDS = ("vehicle", "scenario", "campaign")

_SEGMENT = re.compile(r"^(?P<name>[^\[\]]+)(?P<index>\[\d+\])?$")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "schema",
        help="print the JSON Schema of the vehicle, scenario or campaign files",
        description="Print the JSON Schema (draft 2020-12) of a kind of configuration "
        "file, generated from auvctl's own readers over every shipped file: the keys, "
        "their types, bounds, choices and defaults. Save it beside your files and point "
        "your editor at it (Taplo / Even Better TOML: '#:schema ./scenario.schema.json' "
        "on the first line) to have keys completed and checked as you type.",
    )
    p.add_argument("kind", metavar="KIND", help="one of " + ", ".join(KINDS))
    p.set_defaults(func=run)


def _probes(kind: str) -> list[tuple[str, list[str]]]:
    """Readings beyond the shipped files as they are: a shipped file with overrides that
    take the reader down the branches no shipped file takes (every fault kind, whose
    options are read by kind, and a fault's end time)."""
    if kind != "scenario":
        return []
    from ..faults import FAULT_KINDS

    return ([("paper-case2", [f"faults.0.kind={k}"]) for k in FAULT_KINDS]
            + [("paper-case2", ["faults.0.end_time=150"])])


def _load(kind: str, name: str, overrides: list[str] = ()) -> None:
    if kind == "vehicle":
        from ..params import load_vehicle

        load_vehicle(name)
    elif kind == "scenario":
        from ..scenario import load_scenario

        load_scenario(name, list(overrides))
    else:
        from ..campaign import load_campaign

        load_campaign(name)


def _node() -> dict[str, Any]:
    return {"schema": None, "props": {}, "required": {}, "readings": set(), "open": False,
            "items": None}


def _path(prefix: str) -> list[tuple[str, bool]]:
    """``"faults[0].options"`` -> ``[("faults", True), ("options", False)]``."""
    out = []
    for part in prefix.split(".") if prefix else []:
        m = _SEGMENT.match(part)
        if m is None:  # a prefix of another shape: keep it whole
            out.append((part, False))
            continue
        out.append((m["name"], m["index"] is not None))
    return out


def _walk(root: dict[str, Any], prefix: str) -> dict[str, Any]:
    """The node of the table at ``prefix`` (created as needed)."""
    node = root
    for name, array in _path(prefix):
        child = node["props"].setdefault(name, _node())
        if array:
            child["items"] = child["items"] or _node()
            child = child["items"]
        node = child
    return node


def _render(node: dict[str, Any], description: str | None = None) -> dict[str, Any]:
    out: dict[str, Any] = dict(node["schema"] or {})
    if node["items"] is not None:
        items = _render(node["items"])
        out["type"] = "array"
        out["items"] = {**out.get("items", {}), **items}
    elif node["props"] or node["open"] or out.get("type") == "object":
        if node["props"]:
            out["properties"] = {k: _render(v) for k, v in sorted(node["props"].items())}
        if out.get("type") == "object" or node["props"] and not node["schema"]:
            # (a reader may say itself that a table is open: a solver's own settings)
            out.setdefault("additionalProperties", bool(node["open"]))
        # Required: asked for as required in every reading of the table (a key read only
        # for some values of another, like a method's options, is not).
        n = len(node["readings"])
        req = sorted(k for k, c in node["required"].items() if n and c == n)
        if req:
            out["required"] = req
    if description:
        out["description"] = description
    return out


def file_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of one kind of file (``"vehicle"``, ``"scenario"``,
    ``"campaign"``), merged over every shipped file of that kind."""
    from ..config import builtin_names, recording_keys

    root = _node()
    root["schema"] = {"type": "object"}
    files = builtin_names(f"{kind}s")
    readings = [(name, []) for name in files] + _probes(kind)
    for k, (file, overrides) in enumerate(readings):
        name = f"{file}#{k}"
        with recording_keys() as records:
            _load(kind, file, overrides)
        source = records[0]["source"]  # the file's own reader asks first (its name)
        for r in records:
            if r["source"] != source:  # a file it refers to (a scenario's vehicle)
                continue
            table = _walk(root, r["prefix"])
            table["readings"].add((name, r["prefix"]))
            if r["key"] is None:
                table["open"] = True
                continue
            node = table["props"].setdefault(r["key"], _node())
            schema = dict(r["schema"])
            if "default" in r:
                schema["default"] = r["default"]
            if node["schema"] is None:
                node["schema"] = schema
            elif ({k: v for k, v in node["schema"].items() if k != "default"}
                  == {k: v for k, v in schema.items() if k != "default"}):
                if node["schema"].get("default") != schema.get("default"):
                    node["schema"].pop("default", None)  # defaults that depend on a kind
            elif node["schema"] != schema:  # read in two ways: accept either
                known = node["schema"].get("anyOf", [node["schema"]])
                if schema not in known:
                    node["schema"] = {"anyOf": [*known, schema]}
            if r["required"]:
                seen = table.setdefault("required_in", set())
                if (name, r["prefix"], r["key"]) not in seen:
                    seen.add((name, r["prefix"], r["key"]))
                    table["required"][r["key"]] = table["required"].get(r["key"], 0) + 1
    schema = _render(root)
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": f"auvctl-{kind}.schema.json",
            "title": f"auvctl {kind} file",
            "description": f"Keys of an auvctl {kind} file (TOML), generated from auvctl's "
                           f"reader over the shipped files ({', '.join(files)})"
                           + (" and variants of them" if len(readings) > len(files) else "")
                           + ".",
            **{k: v for k, v in schema.items() if k != "description"}}


def run(args: argparse.Namespace) -> int:
    kind = known_name(args, "file kind", args.kind.removesuffix("s")
                      if args.kind.removesuffix("s") in KINDS else args.kind, list(KINDS))
    print_json(file_schema(kind))
    return 0
