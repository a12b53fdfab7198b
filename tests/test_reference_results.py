"""Numbers that a refactoring must leave unchanged.

``data/reference_results.json`` was written by ``data/make_reference_results.py`` from the
code as it stood before the modules were reorganised (one owner per concept): the paper's
Case 1 and Case 2 runs, the 64-row fault-case table and linear poles. The same script's
function recomputes them here. The tolerance, 1e-9 (absolute, and relative for large
values), is far above floating-point noise from a reordered but equivalent computation
(~1e-13 on these runs) and far below any modelling change (a change of the smallest model
parameter by 1e-6 moves the Case 2 pose by more than 1e-7 m).
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"


def _load_maker():
    spec = importlib.util.spec_from_file_location("make_reference_results",
                                                  DATA / "make_reference_results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _compare(new, old, path: str, problems: list[str]) -> None:
    if isinstance(old, dict):
        # New keys (a metric added since, such as the cross-track error) are allowed; every
        # old one must be there with its old value.
        if not isinstance(new, dict) or not set(old) <= set(new):
            problems.append(f"{path}: keys {sorted(new) if isinstance(new, dict) else new!r} "
                            f"!= {sorted(old)}")
            return
        for key in old:
            _compare(new[key], old[key], f"{path}.{key}", problems)
    elif isinstance(old, list):
        if not isinstance(new, list) or len(new) != len(old):
            problems.append(f"{path}: length differs")
            return
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            _compare(a, b, f"{path}[{i}]", problems)
    elif isinstance(old, float) and not isinstance(old, bool):
        if not np.isclose(new, old, rtol=1e-9, atol=1e-9):
            problems.append(f"{path}: {new!r} != {old!r}")
    elif new != old:
        problems.append(f"{path}: {new!r} != {old!r}")


@pytest.fixture(scope="module")
def results():
    return _load_maker().reference_results()


@pytest.mark.parametrize("section", ["paper-case1", "paper-case2", "fault_cases", "poles"])
def test_unchanged(results, section):
    reference = json.loads((DATA / "reference_results.json").read_text(encoding="utf-8"))
    # Round-trip through JSON so that tuples, numpy scalars and lists compare alike.
    new = json.loads(json.dumps(results[section]))
    problems: list[str] = []
    _compare(new, reference[section], section, problems)
    assert not problems, "\n".join(problems[:20])
