"""Allocator options: one typed object, checked once where the options enter (a file, a
campaign, or make_allocator's door for a plain dict), and passed down as it is."""

from __future__ import annotations

import dataclasses
import inspect
import pickle

import numpy as np
import pytest

from auvctl.allocation import ALLOCATORS, AllocatorOptions, make_allocator
from auvctl.allocation.options import OPTION_TYPES
from auvctl.exceptions import InputError, ParameterError
from auvctl.params import load_vehicle
from auvctl.scenario import load_scenario

PAPER = load_vehicle("paper-auv")


def test_every_constructor_option_has_a_type():
    # The table is the constructors' keyword-only parameters, no more and no fewer.
    taken = set()
    for entry in ALLOCATORS.values():
        sig = inspect.signature(entry.load().__init__)
        taken |= {n for n, p in sig.parameters.items() if p.kind is p.KEYWORD_ONLY}
        assert set(entry.accepted()) <= set(OPTION_TYPES)
    fixed = {k for e in ALLOCATORS.values() for k in e.options}
    assert taken - fixed == set(OPTION_TYPES)


@pytest.mark.parametrize(("method", "options", "match"), [
    ("fast-qp", {"epsilonn": 1e-6}, r"epsilonn: not an option of allocator 'fast-qp'; it "
                                    r"takes .*; closest: 'epsilon'"),
    ("pinv", {"weight": [1.0] * 6}, r"closest: 'weights'"),
    ("direct", {"weights": [1.0] * 6}, r"it takes no options"),
    ("fast-qp", {"epsilon": "small"}, r"epsilon: expected a number \(an option of allocator "
                                      r"'fast-qp'\), got 'small'"),
    ("qp", {"polish": 1}, r"polish: expected true or false"),
    ("qp", {"regularization": "half"}, r"expected 'null' or 'full'"),
    ("mls", {"max_iter": 2.5}, r"max_iter: expected a whole number"),
    ("pinv", {"weights": "ones"}, r"expected a list of numbers"),
    ("prioritized-qp", {"levels": ["Z", "X"]}, r"levels: expected a list of lists"),
    ("pinv", {"saturation": "scale"}, r"fixes option"),
    ("pinv2", {}, r"unknown allocator 'pinv2'"),
])
def test_bad_options_are_refused_when_built(method, options, match):
    with pytest.raises(InputError, match=match):
        AllocatorOptions.build(method, options)
    with pytest.raises(InputError, match=match):  # the same at make_allocator's door
        make_allocator(method, PAPER, options)


def test_the_typed_object_is_read_only_picklable_and_passed_down():
    opts = AllocatorOptions.build("fast-qp", {"weights": [1, 1, 1, 1, 1, 2.0],
                                              "settings": {"eps_prox": 0.0}})
    assert dict(opts) == {"weights": [1, 1, 1, 1, 1, 2.0], "settings": {"eps_prox": 0.0}}
    with pytest.raises(TypeError):
        opts.given["epsilon"] = 1.0  # type: ignore[index]
    back = pickle.loads(pickle.dumps(opts))
    assert back == opts and back.method == "fast-qp"
    # The constructor gets a copy: what it keeps cannot change the options.
    kw = opts.as_kwargs()
    kw["settings"]["eps_prox"] = 1.0
    assert opts["settings"] == {"eps_prox": 0.0}
    # Typed object, plain dict and keywords build the same allocator (same thrust, bit for
    # bit: one path behind the door).
    tau = np.array([40.0, -10.0, 20.0, 0.0, 0.0, 5.0])
    t1 = make_allocator("fast-qp", PAPER, opts).allocate(tau).thrust
    t2 = make_allocator("fast-qp", PAPER, dict(opts)).allocate(tau).thrust
    t3 = make_allocator("fast-qp", PAPER, **dict(opts)).allocate(tau).thrust
    assert np.array_equal(t1, t2) and np.array_equal(t1, t3)
    # Options of another method are checked again for the one asked for.
    with pytest.raises(InputError, match="not an option of allocator 'sls'"):
        make_allocator("sls", PAPER, opts)


def test_a_scenario_holds_typed_options_and_checks_them_again_for_another_method():
    sc = load_scenario("paper-case2-ftc")
    assert isinstance(sc.allocator_options, AllocatorOptions)
    assert sc.allocator_options.method == sc.allocator == "prioritized-qp"
    # A plain dict given in Python is converted once, on construction.
    plain = dataclasses.replace(sc, allocator="qp", allocator_options={"epsilon": 1e-5})
    assert plain.allocator_options == AllocatorOptions.build("qp", {"epsilon": 1e-5})
    # Changing the method re-checks the options: levels are not an option of "qp".
    with pytest.raises(ParameterError, match="allocator.levels: not an option of allocator "
                                             "'qp'"):
        dataclasses.replace(sc, allocator="qp")


def test_a_file_with_a_wrong_option_fails_at_load_in_one_line():
    with pytest.raises(ParameterError) as info:
        load_scenario("paper-case2", ["allocator.name=fast-qp", "allocator.epsilom=1e-6"])
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith("paper-case2.toml") and "allocator.epsilom" in text
    assert "'fast-qp'" in text and "closest: 'epsilon'" in text


def test_the_options_are_a_mapping_whose_methods_work():
    from auvctl.allocation.options import AllocatorOptions

    opts = AllocatorOptions.build("fast-qp", {"epsilon": 1e-3})
    assert list(opts.keys()) == ["epsilon"] and list(opts.values()) == [1e-3]
    assert dict(opts.items()) == {"epsilon": 1e-3} == dict(opts)
