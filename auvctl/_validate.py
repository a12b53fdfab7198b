"""Input checks shared by the numerical modules (private).

They turn a wrong shape or a non-finite value into an :class:`~auvctl.exceptions.InputError`
that says what was expected and what came, instead of a numpy broadcasting error or a
silently wrong number further down.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InputError


def as_vector(value: ArrayLike, length: int | None, name: str) -> NDArray[np.float64]:
    """Return ``value`` as a finite 1-D float array of ``length`` elements.

    Parameters
    ----------
    value : array_like
        The value to check.
    length : int or None
        Required number of elements; ``None`` accepts any length.
    name : str
        Name used in the error message, with its unit, e.g. ``"tau [N, N m]"``.

    Raises
    ------
    InputError
        If the value is not numeric, not 1-D, has the wrong length or is not finite.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers, got {value!r}") from exc
    if arr.ndim != 1:
        raise InputError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if length is not None and arr.shape[0] != length:
        raise InputError(f"{name}: expected {length} elements, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected finite values, got {arr.tolist()}")
    return arr
