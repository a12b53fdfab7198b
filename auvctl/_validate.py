"""Input checks shared by the numerical modules (private).

They turn a wrong shape or a non-finite value into an :class:`~auvctl.exceptions.InputError`
that says what was expected and what came, instead of a numpy broadcasting error or a
silently wrong number further down.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InputError

#: Largest number of random samples (demands, draws) one call accepts. A sample of 6
#: numbers drawn by rejection costs about 1 kB of intermediate arrays, so 1e6 samples stay
#: near 1 GB; more is a mistake in a count rather than a study (the paper's tables use 1e3).
MAX_SAMPLES = 1_000_000


def as_count(value: object, name: str, maximum: int = MAX_SAMPLES) -> int:
    """Return ``value`` as an integer in ``[0, maximum]``.

    Parameters
    ----------
    value : object
        The count to check (an ``int``; a ``bool`` or a float is refused).
    name : str
        Name used in the error message, e.g. ``"n_samples"``.
    maximum : int, default MAX_SAMPLES
        Largest accepted value.

    Raises
    ------
    InputError
        If ``value`` is not an integer in range.
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(f"{name}: expected a whole number, got {value!r}")
    if not 0 <= int(value) <= maximum:
        shown = f"{float(value):.3g}" if abs(int(value)) > 10**12 else str(value)
        raise InputError(f"{name}: expected a count in [0, {maximum}], got {shown}")
    return int(value)


def make_rng(seed: object, name: str = "seed") -> np.random.Generator:
    """A :func:`numpy.random.default_rng` for ``seed``, a non-negative integer.

    Raises
    ------
    InputError
        If ``seed`` is not a non-negative integer (numpy refuses negative seeds).
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"{name}: expected a non-negative integer, got {seed!r}")
    return np.random.default_rng(int(seed))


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
