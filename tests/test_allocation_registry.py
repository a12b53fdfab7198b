"""The allocator registry is the one source of names, factory and lazy exports."""

import pytest

import auvctl.allocation as allocation
from auvctl import load_vehicle
from auvctl.allocation import ALLOCATOR_NAMES, ALLOCATORS, Allocator, make_allocator
from auvctl.exceptions import InputError

PAPER = load_vehicle("paper-auv")


@pytest.mark.parametrize("name", ALLOCATOR_NAMES)
def test_every_registered_name_builds_an_allocator_that_reports_that_name(name):
    alloc = make_allocator(name, PAPER)
    assert isinstance(alloc, Allocator)
    assert alloc.method == name  # the result's "allocator" field is this name
    assert type(alloc) is ALLOCATORS[name].load()


def test_names_and_lazy_exports_come_from_the_registry():
    assert ALLOCATOR_NAMES == tuple(ALLOCATORS)
    for entry in ALLOCATORS.values():
        assert getattr(allocation, entry.cls) is entry.load()
        assert entry.cls in allocation.__all__
        assert entry.description in allocation.__doc__  # the module's table is generated
    with pytest.raises(AttributeError):
        allocation.NoSuchAllocator  # noqa: B018


def test_unknown_name_and_fixed_option_are_input_errors():
    with pytest.raises(InputError, match="expected one of pinv, pinv-scaled"):
        make_allocator("pinv-sclaed", PAPER)
    with pytest.raises(InputError, match="fixes option"):
        make_allocator("pinv", PAPER, saturation="scale")
