"""Numerical rank, range and left null space (auvctl._linalg) and pole quantities
(auvctl.linear.vehicle_modes.modes)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl._linalg import RANK_RTOL, range_and_left_null
from auvctl.linear.vehicle_modes import modes


def test_range_and_left_null_of_a_rank_two_matrix():
    # Columns a, b and a + b: rank 2 by construction; the left null space is a x b.
    a, b = np.array([1.0, 2.0, 0.0]), np.array([0.0, 1.0, 3.0])
    span, null = range_and_left_null(np.column_stack([a, b, a + b]))
    assert span.shape == (3, 2) and null.shape == (3, 1)
    n = np.cross(a, b) / np.linalg.norm(np.cross(a, b))
    assert_allclose(abs(null[:, 0] @ n), 1.0, atol=1e-12)  # unit vectors: round-off only
    assert_allclose(span.T @ span, np.eye(2), atol=1e-12)
    assert_allclose(null.T @ np.column_stack([a, b]), 0.0, atol=1e-12)


def test_range_and_left_null_tolerance_and_scale():
    # A singular value 10x below the tolerance counts as zero, 10x above as nonzero; an
    # absolute scale (as the controllability steps use) overrides the largest value.
    M = np.diag([1.0, 10 * RANK_RTOL, 0.1 * RANK_RTOL])
    assert range_and_left_null(M)[0].shape[1] == 2
    assert range_and_left_null(M, scale=1e3)[0].shape[1] == 1
    assert range_and_left_null(np.zeros((3, 2)))[0].shape[1] == 0
    assert range_and_left_null(np.zeros((3, 0)))[1].shape == (3, 3)


def test_modes_of_a_second_order_system():
    # s^2 + 2 zeta wn s + wn^2 with wn = 2 rad/s, zeta = 0.3: poles -0.6 +- 1.908j, time
    # constant 1 / (zeta wn) = 1/0.6 s. Exact up to round-off of the polynomial roots.
    wn, zeta = 2.0, 0.3
    s, w, z, tau = modes(ct.tf([wn**2], [1.0, 2 * zeta * wn, wn**2]))
    assert_allclose(w, [wn, wn], rtol=1e-12)
    assert_allclose(z, [zeta, zeta], rtol=1e-12)
    assert_allclose(tau, [1 / 0.6, 1 / 0.6], rtol=1e-12)
    assert_allclose(np.sort(s.imag), [-wn * np.sqrt(1 - zeta**2), wn * np.sqrt(1 - zeta**2)],
                    rtol=1e-12)


def test_modes_sampled_and_integrator():
    # A ZOH-sampled first-order lag 1/(s + 3) at 0.1 s has z = exp(-0.3): mapped back to
    # s = -3 exactly (log of exp), so tau = 1/3 s; an integrator (pole 0) has wn 0,
    # zeta undefined and tau infinite.
    d = ct.sample_system(ct.ss([[-3.0]], [[1.0]], [[1.0]], [[0.0]]), 0.1)
    s, w, z, tau = modes(d)
    assert s[0] == pytest.approx(-3.0, rel=1e-12) and tau[0] == pytest.approx(1 / 3)
    assert w[0] == pytest.approx(3.0) and z[0] == pytest.approx(1.0)
    s, w, z, tau = modes(ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]]))
    assert w[0] == 0.0 and np.isnan(z[0]) and np.isinf(tau[0])
