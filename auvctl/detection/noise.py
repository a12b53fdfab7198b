"""Measurement noise of the thruster drives: Gaussian noise on current and speed, seeded."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import make_rng
from ..config import MAX_MAGNITUDE
from ..exceptions import InputError

__all__ = ["SensorNoise"]


class SensorNoise:
    """Gaussian measurement noise on current and speed, reproducible from a seed.

    Parameters
    ----------
    sigma_current : float, default 0.1
        Standard deviation of the current noise [A] (0.6 % of the 16.8 A full-load
        current; a typical hall-effect drive sensor). An assumption, not from the paper.
    sigma_speed : float, default 0.02
        Standard deviation of the speed noise [rps] (0.2 % of the 10 rps full speed; an
        encoder of a few hundred counts per turn read at 10 Hz). An assumption.
    seed : int or None, default 0
        Seed of ``numpy.random.default_rng``; :meth:`reset` restarts the sequence.
    """

    def __init__(self, sigma_current: float = 0.1, sigma_speed: float = 0.02,
                 seed: int | None = 0) -> None:
        for name, value in (("sigma_current", sigma_current), ("sigma_speed", sigma_speed)):
            if (isinstance(value, bool) or not isinstance(value, int | float)
                    or not math.isfinite(value) or not 0 <= value <= MAX_MAGNITUDE):
                raise InputError(f"SensorNoise: {name}: expected a non-negative finite "
                                 f"number <= {MAX_MAGNITUDE:g}, got {value!r}")
        self.sigma_current = float(sigma_current)
        self.sigma_speed = float(sigma_speed)
        self.seed = seed
        self.reset()  # checks the seed

    def reset(self) -> None:
        """Restart the random sequence from the seed."""
        self._rng = (np.random.default_rng() if self.seed is None
                     else make_rng(self.seed, "SensorNoise: seed"))

    def apply(self, current: ArrayLike, n: ArrayLike) -> tuple[NDArray, NDArray]:
        """Return noisy copies of ``current`` [A] and ``n`` [rps].

        Parameters
        ----------
        current : (m,) array_like
            True currents [A].
        n : (m,) array_like
            True speeds [rps].

        Returns
        -------
        current, n : (m,) ndarray
        """
        i = np.asarray(current, dtype=float)
        n = np.asarray(n, dtype=float)
        # Draw both every time so that the sequence does not depend on which sigma is 0.
        e_i = self._rng.standard_normal(i.shape)
        e_n = self._rng.standard_normal(n.shape)
        return i + self.sigma_current * e_i, n + self.sigma_speed * e_n
