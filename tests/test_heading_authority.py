"""The fault-aware strategy acts on the heading after a coupling fault (paper Case 2):
its trajectory is not the plain path's, its heading follows an offset of its own command,
and a heading disturbance decays back to the command. Plus Case 1 unchanged by every
strategy, and the strategy refused where it cannot apply."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from auvctl.exceptions import ParameterError
from auvctl.faults import FaultSchedule, ThrusterFault
from auvctl.kinematics import wrap_angle
from auvctl.scenario import load_scenario
from auvctl.simulation import simulate
from auvctl.strategy import STRATEGIES, get_strategy


def with_strategy(sc, name):
    """The scenario flown with a strategy (as a campaign applies it)."""
    st = get_strategy(name)
    return replace(sc, allocator=st.allocator["name"],
                   allocator_options={k: v for k, v in st.allocator.items() if k != "name"},
                   guidance=st.guidance["name"],
                   guidance_options={k: v for k, v in st.guidance.items() if k != "name"})


class Offset:
    """A guidance whose heading command is ``offset`` higher from ``t_on`` on."""

    def __init__(self, inner, offset, t_on):
        self.inner, self.offset, self.t_on = inner, offset, t_on
        self.waypoints = inner.waypoints

    def reset(self, vehicle, t0):
        self.inner.reset(vehicle, t0)

    def reference(self, t, eta, nu, health):
        ref = np.array(self.inner.reference(t, eta, nu, health), dtype=float)
        if t >= self.t_on:
            ref[5] += self.offset
        return ref


class Continue:
    """A guidance that keeps its state across two runs: reset only the first time, and the
    loop's extra call for a default initial pose (made with a healthy estimate before the
    run starts) answered from the path without touching the guidance."""

    def __init__(self, inner):
        self.inner, self.started = inner, False
        self.waypoints = inner.waypoints

    def reset(self, vehicle, t0):
        if not self.started:
            self.inner.reset(vehicle, t0)
            self.started = True

    def reference(self, t, eta, nu, health):
        if self.inner.mode == "steered" and health.working.all():
            return self.inner.path.eta_ref(t)
        return self.inner.reference(t, eta, nu, health)


@pytest.fixture(scope="module")
def case2():
    sc = load_scenario("paper-case2-ftc")
    return sc, sc.run()


def test_the_strategy_differs_from_the_plain_path_with_the_same_allocator(case2):
    sc, r = case2
    plain = sc.run(guidance=sc.path)
    after = r.t >= 200.0
    # The position-first strategy gave trajectories identical to ~1e-15 m; here the
    # heading loop acts, so the plain path (heading 0) and the strategy part after T1 fails.
    dpsi = np.abs(wrap_angle(r.eta[after, 5] - plain.eta[after, 5]))
    assert dpsi.max() > 0.1
    assert np.max(np.linalg.norm(r.eta[after, :2] - plain.eta[after, :2], axis=1)) > 0.01


def test_the_heading_follows_an_offset_of_its_own_command(case2):
    sc, r = case2
    moved = sc.run(guidance=Offset(sc.make_guidance(), 0.15, 260.0))
    t = r.t
    window = (t >= 330.0) & (t <= 450.0)
    change = wrap_angle(moved.eta[:, 5] - r.eta[:, 5])
    # The must-show: median change 0.15 +- 0.05 rad over 330-450 s, cross-track <= 0.3 m.
    # While the reference moves (to 380.5 s) no heading but the moment-free one lets the
    # vehicle follow the path, and the cross-track correction turns the command back; on
    # the vertical leg after it the heading takes F = 0.86 of the offset (auvctl.strategy),
    # the rest costing position along the conserved J.
    assert abs(np.median(change[window]) - 0.15) <= 0.05
    assert moved.cross_track_error()[t >= 260.0].max() <= 0.3
    rest = (t >= 400.0) & (t <= 450.0)
    assert np.all(np.abs(change[rest] - 0.15 * 0.856) < 0.03)


def test_a_heading_disturbance_decays_back_to_the_command():
    sc = load_scenario("paper-case2-ftc", ["duration=240"])
    g = sc.make_guidance()
    held = Continue(g)
    first = sc.run(guidance=held)
    # At 240 s (on the diagonal leg, T1 and T4 lost) the heading is knocked 0.2 rad off and
    # the run continues with the same guidance state.
    eta0 = first.eta[-1].copy()
    eta0[5] += 0.2
    faults = FaultSchedule(tuple(ThrusterFault(i, 240.0, "total", {}, 0.0, None)
                                 for i in (3, 0)))
    second = simulate(sc.vehicle, held, sc.make_allocator(), duration=40.0, t0=240.0,
                      gains=sc.gains, faults=faults, options=sc.options, eta0=eta0,
                      nu0=first.nu[-1], n0=first.n[-1])
    hist = g.command_history()
    cmd = np.interp(second.t, hist[:, 0], hist[:, 1])
    err = np.abs(wrap_angle(second.eta[:, 5] - cmd))
    assert err[0] == pytest.approx(0.2, abs=0.02)
    # Measured: 0.031 rad 5 s later, 0.003 rad at 260 s, at most 0.016 rad from 270 s (the
    # turn after the course change at 263.9 s); the heading's return slides the vehicle
    # about the pivot, 0.11 m of cross-track at most.
    assert err[(second.t >= 245.0) & (second.t < 250.0)].max() < 0.05
    assert err[second.t >= 270.0].max() < 0.03
    assert second.cross_track_error().max() < 0.3


def test_case1_is_unchanged_by_every_strategy():
    base = load_scenario("paper-case1")
    plain = base.run()
    for name in STRATEGIES:
        r = with_strategy(base, name).run()
        # No fault: every guidance returns the path's reference, and every allocator meets
        # Case 1's demand within the bounds with the same least-norm thrusts.
        assert np.max(np.abs(plain.eta - r.eta)) <= 1e-9, name


def test_a_strategy_that_cannot_apply_is_refused():
    from auvctl.guidance.registry import make_guidance

    sc = load_scenario("paper-case2-ftc")
    vertical = replace(sc.vehicle, thrusters=sc.vehicle.thrusters[4:])
    with pytest.raises(ParameterError, match="fault-aware guidance does not apply"):
        make_guidance("fault-aware", sc.path, vertical)
    with pytest.raises(ParameterError, match="damping_scale: expected 6 positive"):
        make_guidance("fault-aware", sc.path, sc.vehicle, damping_scale=[1, 1, -1, 1, 1, 1])
    with pytest.raises(ParameterError, match="added_mass_scale: expected 6 positive"):
        make_guidance("fault-aware", sc.path, sc.vehicle, added_mass_scale=[1, 1])
    with pytest.raises(ParameterError, match="k_theta"):
        make_guidance("fault-aware", sc.path, sc.vehicle, k_theta=0.0)
    with pytest.raises(ParameterError, match="guidance.damping_scale"):
        load_scenario("paper-case2-ftc", ["guidance.damping_scale=[1, 1, 1]"])


def test_on_moving_legs_the_heading_follows_its_offset_while_the_path_loop_moves_it():
    # The map's T2+T4 (faults at 100 s on the -x leg): the offset window (230-350 s) lies
    # on legs where the reference moves. The fault-aware heading follows the +0.15 rad
    # offset (measured 0.150 rad) while its cross-track correction moves its own command by
    # about -0.15 rad to keep the path, so the heading itself ends where it was (measured
    # change 0.000 rad); the plain path guidance with the same prioritised QP follows
    # nothing (0.000 rad). The offset test judges the first: heading controlled; the
    # second: not. Tolerance 0.05 rad, the criterion's own (auvctl.success).
    from auvctl.success import OFFSET_RAD, heading_command, run_offset

    base = load_scenario("paper-case1")
    faults = FaultSchedule(tuple(ThrusterFault(i, 100.0, "total", {}, 0.0, None)
                                 for i in (1, 3)))
    follows = {}
    for name in ("fault-aware", "prioritized-qp"):
        sc = replace(with_strategy(base, name), faults=faults)
        g = sc.make_guidance()
        res = sc.run(guidance=g)
        off = run_offset(sc, res, 100.0, heading_command(res, g))
        follows[name] = off
    fa, pq = follows["fault-aware"], follows["prioritized-qp"]
    assert abs(fa.median_change) < OFFSET_RAD / 3  # the path loop took the offset back ...
    assert abs(fa.median_follow - OFFSET_RAD) < 0.05 and fa.controlled  # ... the heading obeyed
    assert fa.max_cross_track < 0.3
    assert abs(pq.median_follow) < 0.05 and not pq.controlled
