"""Fuzz: mutations of every built-in TOML file through the loaders, then a short run.

Each example takes one shipped vehicle, scenario or campaign file, changes one value (or
deletes a key, or adds one) to something a careless or hostile user could write, and feeds
the document to the loader. The property: the loader raises an auvctl exception whose
message names the file, or returns an object; for a scenario that loads, a run of at most
2 s either raises an auvctl exception or returns a result whose every recorded signal is
finite and whose thrusts and voltages are within their bounds. Any other exception (a
``KeyError``, ``OverflowError``, ``RecursionError``, or a numpy ``RuntimeWarning``, which the
test configuration turns into an error) fails the test.

Hypothesis runs derandomised (the same examples on every run) with a fixed number of
examples, so the suite stays fast and reproducible.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvctl.config import builtin_names, read_toml, resolve_file
from auvctl.exceptions import AuvctlError
from auvctl.params import parse_vehicle
from auvctl.scenario import parse_scenario

FUZZ = settings(derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow])

#: Values a careless or hostile user writes in place of a good one: huge, tiny, negative,
#: zero, a float where an integer is meant, the wrong type, empty or ragged lists, a
#: table where a value is meant, a very long string.
HOSTILE: list[Any] = [
    0, -1, 1, 4.9, -0.0, 1e-300, -1e-300, 1e12, 1e13, 1e164, 1e300, -1e300,
    2**63 - 1, -(2**63), True, False, "", "x", "T99", "é" * 3, "a" * 300,
    [], [0], [1e300, 0, 0], [[]], [0, 0, 0, 0, 0, 0, 0], ["a", "b"], [True, 1.0, 2.0],
    {}, {"a": 1}, {"kind": "partial", "effectiveness": 2.0},
]

#: The smaller set tried at every key of every file (the sweep); one of each kind above.
SWEEP: list[Any] = [-1, 4.9, 1e-300, 1e13, 1e300, True, "", "x", [], [1e300, 0, 0], {}]

_DELETE = object()
_ADD = object()


def _leaves(node: Any, path: tuple = (), first_only: bool = False) -> list[tuple]:
    """Every path to a value in a parsed TOML document (tables and lists included); with
    ``first_only``, only the first element of each list (the others are read alike)."""
    out = [path] if path else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _leaves(v, (*path, k), first_only)
    elif isinstance(node, list):
        for i, v in enumerate(node[:1] if first_only else node):
            out += _leaves(v, (*path, i), first_only)
    return out


def _mutate(doc: dict, path: tuple, value: Any) -> dict:
    doc = copy.deepcopy(doc)
    node = doc
    for k in path[:-1]:
        node = node[k]
    last = path[-1]
    if value is _DELETE:
        del node[last]
    elif value is _ADD:
        if isinstance(node, dict):
            node["unknown_key"] = 1
        else:
            node.append(1)
    else:
        node[last] = copy.deepcopy(value)
    return doc


def _documents(kind: str) -> list[tuple[str, dict]]:
    return [(name, read_toml(resolve_file(kind, name))) for name in builtin_names(kind)]


VEHICLES = _documents("vehicles")
SCENARIOS = _documents("scenarios")
CAMPAIGNS = _documents("campaigns")


def mutation(documents: list[tuple[str, dict]]) -> st.SearchStrategy:
    """A (file name, mutated document) pair."""
    @st.composite
    def build(draw: st.DrawFn) -> tuple[str, dict]:
        name, doc = draw(st.sampled_from(documents))
        path = draw(st.sampled_from(_leaves(doc)))
        value = draw(st.sampled_from([*HOSTILE, _DELETE, _ADD]))
        return name, _mutate(doc, path, value)
    return build()


def _check_error(exc: AuvctlError, source: str) -> None:
    text = str(exc)
    assert text.strip(), "an auvctl error must say what went wrong"
    assert source in text, f"the message should name the file {source!r}: {text}"


def _check_vehicle(v) -> None:
    assert v.n_thrusters >= 1
    for t in v.thrusters:
        # Directions are unit vectors (normalised on load) to round-off.
        assert math.isclose(float(np.linalg.norm(t.direction)), 1.0, rel_tol=1e-12)
        assert np.all(np.isfinite(t.position))


#: Keys whose value is a count or a 1-based thruster number: a non-integral float there
#: must be refused, never truncated.
INTEGER_KEYS = {"thruster", "substeps", "seed", "samples", "sizes"}


def _sweep(documents: list[tuple[str, dict]], parse, values: list[Any] = SWEEP) -> int:
    """Every leaf of every document x every value through ``parse``; returns loads."""
    loaded = 0
    for name, doc in documents:
        source = f"{name}.toml"
        for path in _leaves(doc, first_only=True):
            for value in [*values, _DELETE, _ADD]:
                mutated = _mutate(doc, path, value)
                try:
                    parse(mutated, source)
                except AuvctlError as exc:
                    _check_error(exc, source)
                    continue
                loaded += 1
                key = next((k for k in reversed(path) if isinstance(k, str)), "")
                if key in INTEGER_KEYS and isinstance(value, float) and value != int(value):
                    raise AssertionError(f"{source}: {path} = {value} loaded (truncated?)")
    return loaded


def test_every_vehicle_mutation_loads_or_fails_cleanly():
    loaded = _sweep(VEHICLES, lambda d, s: parse_vehicle(d, source_name=s))
    assert loaded > 0  # some mutations are harmless (a description, a position of 0)


def test_every_scenario_mutation_loads_or_fails_cleanly():
    loaded = _sweep(SCENARIOS, lambda d, s: parse_scenario(d, source_name=s))
    assert loaded > 0


def test_every_campaign_mutation_loads_or_fails_cleanly(monkeypatch):
    import auvctl.campaign.spec
    import auvctl.scenario
    from auvctl.campaign import parse_campaign

    # A campaign parse builds every run's scenario, each reading its scenario and vehicle
    # files again: most of the sweep's time. Only the campaign document is mutated here, so
    # each file is read once (a failed read is not kept, and a scenario document is handed
    # out as a copy: parse_scenario is then given exactly what it reads from the file).
    read_once = functools.cache(read_toml)
    monkeypatch.setattr(auvctl.campaign.spec, "read_toml",
                        lambda path: copy.deepcopy(read_once(path)))
    monkeypatch.setattr(auvctl.scenario, "load_vehicle",
                        functools.cache(auvctl.scenario.load_vehicle))  # frozen results
    # A campaign parse validates every run (about 40 ms for 100 runs): half the values.
    loaded = _sweep(CAMPAIGNS, lambda d, s: parse_campaign(d, source_name=s),
                    [-1, 4.9, 1e300, "x", [], {}])
    assert loaded > 0


@FUZZ
@given(mutation(VEHICLES))
def test_vehicle_mutations(case):
    name, doc = case
    source = f"{name}.toml"
    try:
        v = parse_vehicle(doc, source_name=source)
    except AuvctlError as exc:
        _check_error(exc, source)
        return
    _check_vehicle(v)


#: Seconds simulated for a scenario that loads: long enough to run the whole loop
#: (allocation, rotors, vehicle) through 20 control steps, short enough for a fuzz suite.
SHORT_RUN_S = 2.0


def _short(doc: dict) -> dict:
    """The scenario made short: duration 2 s, its faults at 0.5 s and 1 s."""
    doc = copy.deepcopy(doc)
    doc["duration"] = SHORT_RUN_S
    for i, f in enumerate(doc.get("faults", [])):
        f["time"] = 0.5 * (i + 1)
    return doc


SHORT_SCENARIOS = [(name, _short(doc)) for name, doc in SCENARIOS]


def _check_result(r, scenario) -> None:
    for name in ("eta", "nu", "n", "voltage", "thrust", "thrust_command", "tau_demand"):
        values = np.asarray(getattr(r, name))
        assert np.all(np.isfinite(values)), f"{name} has non-finite values"
    V_max = np.asarray(scenario.vehicle.thruster_params.V_max, float)
    # The held voltage is clipped to the supply limit exactly (np.clip), so no tolerance.
    assert np.all(np.abs(r.voltage) <= V_max)
    from auvctl.thruster import thrust_bounds

    T_max = thrust_bounds(scenario.vehicle.thruster_params)[1]
    # Commanded thrusts are clipped to the allocator's bounds, which are at most the
    # healthy bounds; 1e-9 relative covers the round-off of the steady-state map.
    assert np.all(np.abs(r.thrust_command) <= T_max * (1 + 1e-9))


@settings(FUZZ, max_examples=60)
@given(mutation(SHORT_SCENARIOS))
def test_scenario_mutations_load_and_run(case):
    name, doc = case
    source = f"{name}.toml"
    try:
        scenario = parse_scenario(doc, source_name=source)
    except AuvctlError as exc:
        _check_error(exc, source)
        return
    opts = scenario.options
    steps = scenario.duration * opts.control_rate * opts.substeps
    if steps > 20_000 or opts.integrator != "zoh-exact":
        # Too long to simulate in a fuzz suite; what matters here is that it loaded.
        return
    if scenario.duration > SHORT_RUN_S:
        faults = dataclasses.replace(scenario.faults, faults=tuple(
            f for f in scenario.faults.faults if f.time <= SHORT_RUN_S))
        scenario = dataclasses.replace(scenario, duration=SHORT_RUN_S, faults=faults)
    try:
        result = scenario.run()
    except AuvctlError as exc:
        assert str(exc).strip()
        return
    _check_result(result, scenario)


@settings(FUZZ, max_examples=60)
@given(mutation(CAMPAIGNS))
def test_campaign_mutations(case):
    from auvctl.campaign import parse_campaign

    name, doc = case
    source = f"{name}.toml"
    try:
        campaign = parse_campaign(doc, source_name=source)
    except AuvctlError as exc:
        _check_error(exc, source)
        return
    assert len(campaign) >= 1


@pytest.mark.parametrize("text", [
    b"name = \"caf\xe9\"\n",                               # Latin-1, not UTF-8
    "name = \"x\"\n".encode("utf-16"),                     # UTF-16 with its BOM
    b"a = " + b"[" * 5000 + b"]" * 5000 + b"\n",           # nested past Python's recursion
    b"a = " + b"{b = " * 3000 + b"1" + b"}" * 3000 + b"\n",
    b"a = " + b"[" * 40 + b"]" * 40 + b"\n",               # parses, but deeper than allowed
    b"\x00\x01\x02",
    b"x = 1e999\n",                                        # TOML's inf spelled as overflow
])
@pytest.mark.parametrize("kind", ["vehicles", "scenarios", "campaigns"])
def test_unreadable_files_are_one_parameter_error(tmp_path, text, kind):
    from auvctl.campaign import load_campaign
    from auvctl.params import load_vehicle
    from auvctl.scenario import load_scenario

    path = tmp_path / "bad.toml"
    path.write_bytes(text)
    loader = {"vehicles": load_vehicle, "scenarios": load_scenario,
              "campaigns": load_campaign}[kind]
    with pytest.raises(AuvctlError) as info:
        loader(path)
    assert "bad.toml" in str(info.value)

