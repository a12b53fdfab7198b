"""JSON Schemas of the configuration files, generated from the readers: every shipped file
passes, and the schema and the reader agree on files changed to be right or wrong."""

from __future__ import annotations

import copy
import json
import tomllib

import pytest

from auvctl.cli import main
from auvctl.cli.schema import KINDS, file_schema
from auvctl.config import builtin_names, resolve_file
from auvctl.exceptions import AuvctlError

jsonschema = pytest.importorskip("jsonschema")


@pytest.fixture(scope="module")
def schemas():
    return {k: file_schema(k) for k in KINDS}


def _files(kind):
    return {n: tomllib.loads(resolve_file(f"{kind}s", n).read_text(encoding="utf-8"))
            for n in builtin_names(f"{kind}s")}


def _reader_accepts(kind, data, tmp_path) -> bool:
    """Whether auvctl's own reader accepts ``data`` (written back as TOML)."""
    from auvctl.campaign.spec import parse_campaign
    from auvctl.params import parse_vehicle
    from auvctl.scenario import parse_scenario

    try:
        if kind == "vehicle":
            parse_vehicle(data, "test.toml")
        elif kind == "scenario":
            parse_scenario(data, "test.toml")
        else:
            parse_campaign(data, "test.toml")
    except AuvctlError:
        return False
    return True


@pytest.mark.parametrize("kind", KINDS)
def test_schema_is_valid_and_every_shipped_file_passes(schemas, kind):
    validator = jsonschema.Draft202012Validator(schemas[kind])
    jsonschema.Draft202012Validator.check_schema(schemas[kind])
    for name, data in _files(kind).items():
        errors = [e.message for e in validator.iter_errors(data)]
        assert not errors, (name, errors[:3])


def _scenario(**changes):
    data = copy.deepcopy(_files("scenario")["paper-case2"])
    for path, value in changes.items():
        node = data
        *parents, last = path.split("__")
        for p in parents:
            node = node[int(p)] if p.isdigit() else node.setdefault(p, {})
        if value is None:
            node.pop(last)
        else:
            node[last] = value
    return data


CASES = [
    # (what, data, valid): the reader decides; the schema must say the same.
    ("as shipped", _scenario(), True),
    ("misspelt top-level key", _scenario(duraton=10.0), False),
    ("gain of the wrong type", _scenario(controller__k_v="fast"), False),
    ("negative gain", _scenario(controller__k_v=-5.0), False),
    ("unknown controller key", _scenario(controller__k_q=5.0), False),
    ("unknown method", _scenario(allocator__name="pinv2"), False),
    ("allocator option", _scenario(allocator__weights=[1.0, 1, 1, 1, 1, 2]), True),
    ("unknown allocator option", _scenario(allocator__wieghts=[1.0] * 6), False),
    ("allocator option of the wrong type", _scenario(allocator__weights="ones"), False),
    ("solver settings, the solver's own keys", _scenario(
        allocator__name="fast-qp", allocator__settings={"iter_limit": 2000}), True),
    ("solver option of the wrong type", _scenario(allocator__name="qp",
                                                  allocator__polish="yes"), False),
    ("partial fault with its option", _scenario(faults__0__kind="partial",
                                                faults__0__effectiveness=0.3), True),
    ("unknown fault kind", _scenario(faults__0__kind="broken"), False),
    ("a fault without a time", _scenario(faults__0__time=None), False),
    ("a fault that ends", _scenario(faults__0__end_time=150.0), True),
]


@pytest.mark.parametrize(("what", "data", "valid"), CASES, ids=[c[0] for c in CASES])
def test_schema_and_reader_agree(schemas, tmp_path, what, data, valid):
    assert _reader_accepts("scenario", data, tmp_path) is valid, what
    ok = jsonschema.Draft202012Validator(schemas["scenario"]).is_valid(data)
    assert ok is valid, what


def test_vehicle_schema_requires_what_the_reader_requires(schemas, tmp_path):
    data = _files("vehicle")["paper-auv"]
    for key in schemas["vehicle"]["required"]:
        broken = {k: v for k, v in data.items() if k != key}
        assert not _reader_accepts("vehicle", broken, tmp_path), key
        assert not jsonschema.Draft202012Validator(schemas["vehicle"]).is_valid(broken), key


def test_cli_prints_the_schema(capsys):
    assert main(["schema", "campaign"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["$schema"].endswith("2020-12/schema") and "axes" in out["properties"]
    assert main(["schema", "scenarios"]) == 0  # the plural is the folder's name
    capsys.readouterr()
    assert main(["schema", "vehicel"]) == 2
    assert "closest: 'vehicle'" in capsys.readouterr().err
