"""Conversion of results to JSON types (private), shared by tables, results and the CLI."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["to_jsonable"]


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars and arrays, nested in dicts, lists and tuples, to JSON types.

    Complex numbers (poles) become ``[real, imag]`` pairs and non-finite floats ``None``
    (JSON has no NaN or infinity).

    Parameters
    ----------
    value : Any
        The value to convert.
    """
    import numpy as np  # here, not at the top: the CLI's parser imports this module

    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, complex | np.complexfloating):
        z = complex(value)
        return [float(z.real), float(z.imag)]
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    return value
