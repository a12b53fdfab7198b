"""Current signature of each fault kind against hand derivations from the motor equations.

The motor (paper Eqs. 10-13, Table I: Ra = 0.072 ohm, Km = 0.362 N m/A, Jp = 0.1 kg m^2,
Qnn = 0.0604 N m/rps^2) in steady state at a fixed voltage V:

    V = 2 pi Km n + Ra i,      Km i = s_Q Qnn |n| n   (armature resistance s_R Ra if changed)

so ``i = s_Q Qnn n^2 / Km`` with ``n`` the positive root of
``(s_R Ra s_Q Qnn / Km) n^2 + 2 pi Km n - V = 0``. Each test solves that by hand (with
``numpy.roots``, independent of :func:`auvctl.thruster.steady_speed`) and compares with the
time-domain plant of :func:`auvctl.thruster_runs.simulate_thrusters` run to steady state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl.detection import steady_signature
from auvctl.thruster_runs import simulate_thrusters

RA, KM, QNN = 0.072, 0.362, 0.0604  # paper Table I
V24 = 24.0


def hand_speed(V, s_R=1.0, s_Q=1.0):
    """Positive root of (s_R Ra s_Q Qnn / Km) n^2 + 2 pi Km n - V = 0 [rps]."""
    a = s_R * RA * s_Q * QNN / KM
    roots = np.roots([a, 2 * math.pi * KM, -V]) if a > 0 else [V / (2 * math.pi * KM)]
    return float(max(r.real for r in np.atleast_1d(roots)))


def hand_current(V, s_R=1.0, s_Q=1.0):
    return s_Q * QNN * hand_speed(V, s_R, s_Q) ** 2 / KM


@pytest.fixture(scope="module")
def p1(paper_vehicle):
    return paper_vehicle.thruster_params.take(0)


def settled(p1, kind, options, V, duration=6.0):
    """Current and speed 4 s after a fault at 2 s, under a constant V (rotor tau ~ 0.05 s;
    a dead drive's coasting rotor needs longer and is checked separately)."""
    N = int(round(duration / 0.1)) + 1
    run = simulate_thrusters(p1, np.full((N, 1), V), 0.1, duration, fault=(kind, options),
                             t_fault=2.0)
    before = int(round(1.9 / 0.1))
    return run.current[before, 0], run.current[-1, 0], run.n[before, 0], run.n[-1, 0]


def test_nominal_steady_current(p1):
    # i0 = Qnn n0^2 / Km at 24 V: n0 = 10.021 rps, i0 = 16.756 A (hand: the quadratic above).
    i0, _, n0, _ = settled(p1, "partial", {"effectiveness": 1.0}, V24)
    assert_allclose(n0, hand_speed(V24), rtol=1e-6)
    assert_allclose(i0, hand_current(V24), rtol=1e-6)
    assert_allclose(i0, 16.756, atol=1e-3)  # literal, from the hand formula; 1 mA rounding


@pytest.mark.parametrize("V", [24.0, 12.0])
def test_lost_propeller_current_drops_to_no_load(p1, V):
    # No load torque: Km i = 0 in steady state, so i -> 0 (the model has no friction, so the
    # no-load current is zero), and the speed rises to the no-load speed V / (2 pi Km)
    # (10.55 rps at 24 V, from 10.02).
    i0, i1, n0, n1 = settled(p1, "lost_propeller", {}, V)
    assert i1 - i0 < 0
    assert_allclose(i1 - i0, -hand_current(V), atol=1e-6)
    assert_allclose(n1, V / (2 * math.pi * KM), rtol=1e-6)
    assert n1 > n0


@pytest.mark.parametrize("V", [24.0, 12.0])
def test_jammed_current_rises_to_stall(p1, V):
    # n = 0: i = V / Ra = 333.3 A at 24 V (166.7 A at 12 V); the change is + V/Ra - i0.
    i0, i1, _, n1 = settled(p1, "jammed", {}, V)
    assert n1 == 0.0
    assert_allclose(i1, V / RA, rtol=1e-12)
    assert_allclose(i1 - i0, V / RA - hand_current(V), rtol=1e-6)
    if V == 24.0:
        assert_allclose(i1 - i0, 316.58, atol=0.01)  # literal: 333.333 - 16.756


@pytest.mark.parametrize("V", [24.0, 12.0])
def test_fouled_current_rises(p1, V):
    # Load torque x1.5 (default), thrust x0.7: the speed falls, the current rises to
    # 1.5 Qnn n^2 / Km at the new root -- 24.00 A from 16.76 A at 24 V (+43 %).
    i0, i1, n0, n1 = settled(p1, "fouled", {}, V)
    assert i1 > i0 and n1 < n0
    assert_allclose(i1, hand_current(V, s_Q=1.5), rtol=1e-6)
    if V == 24.0:
        assert_allclose(i1, 24.00, atol=0.01)


@pytest.mark.parametrize("e", [0.9, 0.75, 0.5])
def test_damaged_propeller_current_falls(p1, e):
    # Thrust and torque x e: current e Qnn n^2 / Km at the new root; -23 % at e = 0.75.
    i0, i1, n0, n1 = settled(p1, "damaged_propeller", {"effectiveness": e}, V24)
    assert i1 < i0 and n1 > n0
    assert_allclose(i1, hand_current(V24, s_Q=e), rtol=1e-6)
    if e == 0.75:
        assert_allclose((i1 - i0) / i0, -0.232, atol=1e-3)


@pytest.mark.parametrize("s_R", [0.5, 2.0])
def test_flooded_current_changes_little_but_electrical_residual_is_large(p1, s_R):
    # Ra -> s_R Ra: steady current Qnn n^2 / Km at the root with s_R; the speed is set
    # almost wholly by the back-EMF, so the change is small (+5.1 % at s_R = 0.5, -8.6 % at
    # s_R = 2), while the residual against (V - 2 pi Km n)/Ra with the measured n is
    # (1 - s_R) i: +8.80 A and -15.32 A at 24 V.
    i0, i1, _, n1 = settled(p1, "flooded", {"resistance_scale": s_R}, V24)
    assert_allclose(i1, hand_current(V24, s_R=s_R), rtol=1e-6)
    rE = i1 - (V24 - 2 * math.pi * KM * n1) / RA
    # Hand: (V - 2 pi Km n) = s_R Ra i, so rE = i - s_R i = (1 - s_R) i.
    assert_allclose(rE, (1 - s_R) * i1, rtol=1e-6)
    assert abs(i1 - i0) / i0 < 0.1
    assert abs(rE) / i1 >= 0.5


def test_dead_drive_current_vanishes_at_once(p1):
    # Open circuit (resistance x1e6): i = V / (1e6 Ra) = 0.33 mA from the next sample on; the
    # rotor, with no motor torque, coasts down under Qnn n^2: dn/dt = -Qnn n^2 / (2 pi Jp),
    # so n(t) = n0 / (1 + n0 Qnn t / (2 pi Jp)) -- 3.1 rps after 4 s from 10.02 rps.
    i0, i1, n0, n1 = settled(p1, "dead", {}, V24)
    assert i0 > 16 and abs(i1) < 1e-3
    assert_allclose(n1, n0 / (1 + n0 * QNN * 4.0 / (2 * math.pi * 0.1)), rtol=2e-3)


@pytest.mark.parametrize("kind", ["total", "partial"])
def test_thrust_only_faults_have_no_current_signature(p1, kind):
    # The paper's faults scale the thrust only: the motor's load is unchanged, so the
    # current is exactly nominal -- no current-based detector can see them.
    i0, i1, n0, n1 = settled(p1, kind, {}, V24)
    assert i1 == pytest.approx(i0, abs=1e-9) and n1 == pytest.approx(n0, abs=1e-9)


@pytest.mark.parametrize("kind, options, sign", [
    ("dead", {}, -1), ("lost_propeller", {}, -1), ("jammed", {}, +1), ("fouled", {}, +1),
    ("damaged_propeller", {"effectiveness": 0.6}, -1), ("flooded", {"resistance_scale": 0.5}, +1),
    ("flooded", {"resistance_scale": 2.0}, -1), ("total", {}, 0), ("partial", {}, 0),
])
def test_steady_signature_closed_form_matches_simulation(p1, kind, options, sign):
    sig = steady_signature(kind, options, V24, p1)
    i0, i1, _, n1 = settled(p1, kind, options, V24, duration=12.0 if kind == "dead" else 6.0)
    assert np.sign(round(sig["di"], 9)) == sign
    if kind != "dead":  # a dead drive's rotor coasts for minutes before it stops
        assert_allclose(sig["i"], i1, atol=1e-6)
        assert_allclose(sig["n"], n1, atol=1e-6)
