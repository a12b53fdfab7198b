"""Fuzz: the allocator API with random vehicles, health states, demands and shapes.

The property, for every method: :meth:`Allocator.allocate` (and ``allocate_batch``) either
raises an auvctl exception with a message, or returns thrusts that are finite, within the
bounds of the health state (failed thrusters exactly zero), voltages that are finite and
within the voltage limit, a finite residual and a known status. A numpy ``RuntimeWarning``
(overflow, invalid value) is turned into an error by the test configuration, so a silent
``inf``/``nan`` on the way also fails.

Vehicles are built through :func:`auvctl.params.parse_vehicle` from random geometry and
thruster parameters spanning several orders of magnitude around the shipped vehicles'.
Derandomised, fixed example counts: the same cases on every run.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvctl.allocation import ALLOCATOR_NAMES, STATUSES, make_allocator
from auvctl.exceptions import AuvctlError
from auvctl.health import ThrusterHealth
from auvctl.params import load_vehicle, parse_vehicle

FUZZ = settings(derandomize=True, deadline=None, database=None, max_examples=50,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

#: Finite floats over the whole double range, with the awkward ones made likely.
ANY_FLOAT = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, -0.0, 1e-320, 1e-300, 1e150, 1e164, 1e300, 1.7e308, -1.7e308]),
    st.floats(-1e4, 1e4),
)


def _log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(np.log10(lo), np.log10(hi)).map(lambda e: float(10.0 ** e))


@st.composite
def vehicles(draw: st.DrawFn):
    """A random vehicle file: 1-8 thrusters anywhere, pointing anywhere."""
    m = draw(st.integers(1, 8))
    coord = st.floats(-3.0, 3.0)
    thrusters = []
    for i in range(m):
        direction = draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)
                         .filter(lambda d: max(abs(x) for x in d) > 1e-3))
        thrusters.append({"name": f"T{i + 1}",
                          "position": draw(st.lists(coord, min_size=3, max_size=3)),
                          "direction": direction})
    doc = {
        "name": "fuzz", "source": "random",
        "rigid_body": {"mass": draw(_log_uniform(1.0, 1e4)),
                       "inertia": [draw(_log_uniform(0.1, 1e4)) for _ in range(3)],
                       "r_G": [0.0, 0.0, 0.1], "r_B": [0.0, 0.0, 0.0]},
        "hydrodynamics": {"added_mass": [0.0] * 6, "linear_damping": [-10.0] * 6,
                          "quadratic_damping": [-10.0] * 6},
        # Around Table I of the paper and the BlueROV2's T200, two decades either way.
        "thruster_model": {"Ra": draw(_log_uniform(1e-3, 10.0)),
                           "Km": draw(_log_uniform(1e-3, 10.0)),
                           "Jp": draw(_log_uniform(1e-6, 1.0)),
                           "Tnn": draw(_log_uniform(1e-3, 10.0)),
                           "Qnn": draw(_log_uniform(1e-5, 1.0)),
                           "V_max": draw(_log_uniform(1.0, 400.0))},
        "thrusters": thrusters,
    }
    try:
        return parse_vehicle(doc, source_name="fuzz.toml")
    except AuvctlError:
        # A random vehicle the loader refuses (e.g. a thrust bound below 1e-6 N); that
        # refusal is the loaders' fuzz; here a refused one is replaced by the paper's.
        return load_vehicle("paper-auv")


@st.composite
def healths(draw: st.DrawFn, vehicle) -> ThrusterHealth:
    """Any valid health state: effectiveness in [0, 1], voltage limit in [0, V_max]."""
    m = vehicle.n_thrusters
    V_max = np.broadcast_to(np.asarray(vehicle.thruster_params.V_max, float), (m,))
    e = [draw(st.one_of(st.sampled_from([0.0, 1.0, 1e-300, 1e-9]), st.floats(0.0, 1.0)))
         for _ in range(m)]
    V = [draw(st.one_of(st.sampled_from([0.0, 1e-300, 1e-6, float(V_max[i])]),
                        st.floats(0.0, float(V_max[i])))) for i in range(m)]
    return ThrusterHealth(np.array(e), np.array(V))


def _check(result, health, V_max) -> None:
    s = result.setup
    T = result.thrust
    assert np.all(np.isfinite(T))
    # Thrusts are clipped to the bounds with np.minimum/np.maximum: exact, no tolerance.
    assert np.all(T >= s.lb) and np.all(T <= s.ub)
    assert np.all(T[~s.working] == 0.0)
    V = result.voltage
    assert np.all(np.isfinite(V))
    # The voltage map is clipped to min(V_limit, V_max) exactly.
    assert np.all(np.abs(V) <= np.minimum(health.V_limit, V_max))
    assert np.all(np.isfinite(result.residual))
    assert result.status in STATUSES


#: Every registered method but the closed forms (the paper's layout only) and the cvxpy
#: ones (a compile per random vehicle; they are fuzzed on the paper's vehicle below).
METHODS = [n for n in ALLOCATOR_NAMES if n not in ("closed-form", "qp", "lp-error",
                                                    "lp-thrust")]


@pytest.mark.parametrize("method", METHODS)
@settings(FUZZ, max_examples=25)  # x 11 methods
@given(data=st.data())
def test_random_vehicles_health_and_demands(method, data):
    vehicle = data.draw(vehicles())
    health = data.draw(healths(vehicle))
    tau = data.draw(st.lists(ANY_FLOAT, min_size=6, max_size=6))
    V_max = np.broadcast_to(np.asarray(vehicle.thruster_params.V_max, float),
                            (vehicle.n_thrusters,))
    try:
        alloc = make_allocator(method, vehicle)
        r = alloc.allocate(tau, health)
    except AuvctlError as exc:
        assert str(exc).strip()
        return
    _check(r, health, V_max)


PAPER = load_vehicle("paper-auv")
PAPER_ALLOCATORS = {name: make_allocator(name, PAPER) for name in ALLOCATOR_NAMES}


@settings(FUZZ, max_examples=60)
@given(health=healths(PAPER), tau=st.lists(ANY_FLOAT, min_size=6, max_size=6),
       method=st.sampled_from(sorted(PAPER_ALLOCATORS)))
def test_paper_vehicle_every_method(health, tau, method):
    V_max = np.asarray(PAPER.thruster_params.V_max, float)
    try:
        r = PAPER_ALLOCATORS[method].allocate(tau, health)
    except AuvctlError as exc:
        assert str(exc).strip()
        return
    _check(r, health, V_max)


@settings(FUZZ, max_examples=40)
@given(health=healths(PAPER),
       taus=st.lists(st.lists(ANY_FLOAT, min_size=6, max_size=6), min_size=1, max_size=5),
       method=st.sampled_from(METHODS))
def test_batches(health, taus, method):
    try:
        b = PAPER_ALLOCATORS[method].allocate_batch(taus, health)
    except AuvctlError as exc:
        assert str(exc).strip()
        return
    assert np.all(np.isfinite(b.thrust)) and np.all(np.isfinite(b.voltage))
    assert np.all(b.thrust >= b.setup.lb) and np.all(b.thrust <= b.setup.ub)
    assert set(b.status) <= set(STATUSES)


#: Things passed where a demand, a health state or an option belongs.
JUNK = st.one_of(
    st.none(), st.booleans(), st.text(max_size=5), st.integers(), ANY_FLOAT,
    st.lists(ANY_FLOAT, max_size=8),
    st.lists(st.lists(ANY_FLOAT, max_size=7), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.just([float("nan")] * 6), st.just([float("inf")] * 6),
)


@settings(FUZZ, max_examples=60)
@given(tau=JUNK, health=st.one_of(st.none(), JUNK), method=st.sampled_from(METHODS))
def test_wrong_shapes_and_types_are_input_errors(tau, health, method):
    try:
        PAPER_ALLOCATORS[method].allocate(tau, health)
    except AuvctlError as exc:
        assert str(exc).strip()


@settings(FUZZ, max_examples=80)
@given(option=st.sampled_from(["weights", "dof_weights", "epsilon", "regularization",
                               "settings", "saturation"]),
       value=JUNK, method=st.sampled_from(["pinv", "fast-qp"]))
def test_bad_options_are_refused_or_work(option, value, method):
    try:
        alloc = make_allocator(method, PAPER, **{option: value})
        alloc.check()
        r = alloc.allocate([100.0, 0, 0, 0, 0, 10.0])
    except AuvctlError as exc:
        assert str(exc).strip()
        return
    except TypeError:
        # An option the method does not take at all: Python's own error for a keyword
        # argument, which the scenario loader turns into a ParameterError naming the file.
        assert option in ("epsilon", "regularization", "settings", "saturation")
        return
    _check(r, alloc.healthy_state, np.asarray(PAPER.thruster_params.V_max, float))
