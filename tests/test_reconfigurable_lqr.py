"""The reconfigurable LQR: its model, its design per health state, its loop, its weights,
and what it does (and does not do) in the closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from auvctl.allocation import make_allocator
from auvctl.cli import main
from auvctl.exceptions import ParameterError
from auvctl.faults import FaultSchedule
from auvctl.health import ThrusterHealth
from auvctl.linear.loop import allocation_matrix
from auvctl.linear.lqr_loop import lqr_loop, lqr_margins_table
from auvctl.linear.vehicle import analytic_jacobian
from auvctl.reconfigurable_lqr import (
    ReconfigurableLQR,
    check_weights,
    design_lqr,
    effective_input_matrix,
    hover_model,
)
from auvctl.scenario import load_scenario
from auvctl.strategy import get_strategy
from auvctl.vehicle import VehicleModel


@pytest.fixture(scope="module")
def pinv(paper_vehicle):
    return make_allocator("pinv", paper_vehicle)


def health(vehicle, *failed):
    return ThrusterHealth.healthy(vehicle).with_failed(list(failed))


def test_hover_model_matches_the_analytic_jacobian(paper_vehicle):
    model = VehicleModel(paper_vehicle)
    A, B = hover_model(model)
    A_ref, B_ref = analytic_jacobian(model, np.zeros(12))
    # Central differences with h = 1e-6: the |nu| nu damping gives an O(h) error of
    # d_quad h / m <= 300 * 1e-6 / 35 ~ 1e-5 (roll, the lightest inertia); elsewhere O(h^2).
    assert np.abs(A - A_ref).max() <= 2e-5 * max(1.0, np.abs(A_ref).max())
    np.testing.assert_allclose(B, B_ref, rtol=0, atol=1e-12)  # affine in tau: exact


def test_effective_matrix_is_the_allocation_seen_through_B(paper_vehicle, pinv):
    model = VehicleModel(paper_vehicle)
    for failed in ((), (3,), (0, 3)):
        h = health(paper_vehicle, *failed)
        E = effective_input_matrix(model, pinv, h)
        # Second code path: the linear analysis' allocation matrix (Eq. 18 read off the
        # unsaturated pseudo-inverse), through B.
        P = allocation_matrix(paper_vehicle, h)
        np.testing.assert_allclose(E, model.B @ P, atol=1e-12)
        # The unweighted pseudo-inverse makes B P the orthogonal projector on the range of
        # the working thrusters' columns: symmetric and idempotent.
        np.testing.assert_allclose(E, E.T, atol=1e-12)
        np.testing.assert_allclose(E @ E, E, atol=1e-12)
    # A QP without active bounds is the same least-squares map: central differences of
    # fast-qp give it to the solver's tolerance (DAQP, 1e-9 N per N).
    h = health(paper_vehicle, 0, 3)
    qp = make_allocator("fast-qp", paper_vehicle)
    np.testing.assert_allclose(effective_input_matrix(model, qp, h),
                               effective_input_matrix(model, pinv, h), atol=1e-6)


def test_design_solves_the_riccati_equation_of_the_faulted_plant(paper_vehicle, pinv):
    d = design_lqr(paper_vehicle, pinv, health(paper_vehicle, 0, 3), 0.1)
    # T2 and T3 alone cannot reach the x-y-heading integrator at hover: the heading is left
    # out, first in the drop order; the rest is stabilised.
    assert d.dropped == ("psi",)
    assert d.max_pole_magnitude < 1.0
    # Independent check of the gain: scipy's DARE solution and K = (R + B'XB)^-1 B'XA.
    Q, R = check_weights(None, None, paper_vehicle)
    keep = [i for i, s in enumerate(("x", "y", "z", "phi", "theta", "psi", "u", "v", "w",
                                     "p", "q", "r")) if s in d.regulated]
    Qr = Q[np.ix_(keep, keep)]
    X = scipy.linalg.solve_discrete_are(d.A_d, d.B_d, Qr, R)
    K = np.linalg.solve(R + d.B_d.T @ X @ d.B_d, d.B_d.T @ X @ d.A_d)
    np.testing.assert_allclose(d.K[:, keep], K, rtol=1e-6, atol=1e-6 * np.abs(K).max())
    assert np.all(d.K[:, 5] == 0.0)  # the dropped heading is not fed back


def test_every_pair_of_faults_gets_a_stable_design_on_its_faulted_plant(paper_vehicle, pinv):
    # Drops follow the physics: both surge thrusters lost -> x; both sway -> y; both
    # heave -> z; a coupled horizontal pair -> heading; otherwise nothing.
    expect = {(0, 1): ("x",), (2, 3): ("y",), (4, 5): ("z",), (0, 2): ("psi",),
              (0, 3): ("psi",), (1, 2): ("psi",), (1, 3): ("psi",)}
    for i in range(6):
        for j in range(i + 1, 6):
            d = design_lqr(paper_vehicle, pinv, health(paper_vehicle, i, j), 0.1)
            assert d.dropped == expect.get((i, j), ()), (i, j)
            assert d.max_pole_magnitude < 1.0


def test_closed_loop_with_the_thruster_lag_is_stable_and_the_healthy_gain_is_not(
        paper_vehicle, pinv):
    h = health(paper_vehicle, 0, 3)
    faulted = design_lqr(paper_vehicle, pinv, h, 0.1)
    loop = lqr_loop(paper_vehicle, faulted)  # thrusters' lag + pseudo-inverse + vehicle
    A, B = loop._discrete(0.1)
    assert np.abs(np.linalg.eigvals(A + B @ loop.K_state)).max() < 0.99
    # The healthy design on the same faulted plant: the gallery example's pole on the unit
    # circle (the integrator it cannot reach), so a redesign is needed.
    healthy = design_lqr(paper_vehicle, pinv, health(paper_vehicle), 0.1)
    full = lqr_loop(paper_vehicle, dataclasses.replace(faulted, K=healthy.K, dropped=()))
    A, B = full._discrete(0.1)
    assert np.abs(np.linalg.eigvals(A + B @ full.K_state)).max() >= 1.0 - 1e-9


def test_margins_table_reports_no_inf(paper_vehicle):
    t = lqr_margins_table(paper_vehicle, [(), (0, 3)])
    gm = [r[4] for r in t.rows]
    assert not any(np.isinf(g) for g in gm if g is not None)
    # Roll has no thruster on this vehicle: no loop, said so.
    assert all(r[7] == "no loop: not actuated" for r in t.rows if r[3] == "roll")
    # Every other loop has a gain margin above 10 (measured 17.7-81.7 at 10 Hz with lag).
    assert all(g > 10 for r, g in zip(t.rows, gm, strict=True) if r[3] != "roll"
               and not np.isnan(g))


@pytest.fixture(scope="module")
def case2():
    return load_scenario("paper-case2")


class Static:
    """A fixed gain in the reconfigurable LQR's state convention (the healthy design)."""

    def __init__(self, lqr):
        self.lqr = lqr

    def reset(self, vehicle, t0):
        self.lqr.reset(vehicle, t0)

    def force(self, t, eta, nu, eta_ref):
        return self.lqr.force(t, eta, nu, eta_ref)  # never told of a health change


def test_it_does_nothing_different_from_the_healthy_design_before_a_fault(case2):
    lqr_sc = dataclasses.replace(case2, controller="reconfigurable-lqr")
    alloc = lqr_sc.make_allocator()
    reconf = lqr_sc.make_controller(alloc)
    r1 = lqr_sc.run(allocator=alloc, controller=reconf)
    alloc2 = lqr_sc.make_allocator()
    r2 = lqr_sc.run(allocator=alloc2, controller=Static(lqr_sc.make_controller(alloc2)))
    before = r1.t < 100.0
    # The same arithmetic until T4's fault: identical to the last bit.
    assert np.array_equal(r1.eta[before], r2.eta[before])
    # Reconfigured at 0 (healthy), 100 s (T4) and 200 s (T1 and T4), each once.
    assert [round(t, 6) for t, _ in reconf.history] == [0.0, 100.0, 200.0]
    assert [d.dropped for _, d in reconf.history] == [(), (), ("psi",)]
    # After T1 fails the two differ: the redesign is what acts.
    assert np.abs(r1.eta[r1.t > 250, :3] - r2.eta[r2.t > 250, :3]).max() > 0.01
    m = r1.metrics()
    # Measured 0.034 m and 1.4e-11 m: the path kept; the heading is free (not regulated).
    assert m["max_cross_track_m"] < 0.05 and m["final_position_error_m"] < 1e-3


def test_case1_unchanged_by_the_strategy():
    # Without a fault the strategy is its healthy design throughout: the run through the
    # strategy registry (as a campaign applies it) equals the fixed healthy gain to 1e-9 m.
    strat = get_strategy("reconfigurable-lqr")
    c1 = load_scenario("paper-case1")
    sc = dataclasses.replace(c1, allocator=strat.allocator["name"],
                             controller=strat.controller["name"])
    a = sc.make_allocator()
    ctrl = sc.make_controller(a)
    r = sc.run(allocator=a, controller=ctrl)
    a2 = sc.make_allocator()
    r_static = sc.run(allocator=a2, controller=Static(sc.make_controller(a2)))
    assert np.abs(r.eta - r_static.eta).max() <= 1e-9
    assert len(ctrl.history) == 1
    # And the paper's Case 1 itself is untouched by the registry entry (its own law).
    assert load_scenario("paper-case1").controller == "paper"


@pytest.mark.parametrize("weight, value, match", [
    ("R", [1, 1, 1, 1, 1, 0], r"controller\.R: expected a symmetric positive-definite 6 x 6"),
    ("R", [1, 1, 1, 1, 1, -1], r"controller\.R: .*smallest eigenvalue of -1"),
    ("R", [1, 1, 1], r"controller\.R: .*shape \(3,\)"),
    ("Q", [float("nan")] * 12, r"controller\.Q: .*non-finite"),
    ("Q", [[1, 2], [0, 1]], r"controller\.Q: .*shape \(2, 2\)"),
    ("Q", [-1.0] + [1.0] * 11, r"controller\.Q: expected a symmetric positive-semi-definite"),
])
def test_bad_weight_is_a_parameter_error_naming_it(paper_vehicle, pinv, weight, value, match):
    with pytest.raises(ParameterError, match=match):
        ReconfigurableLQR(paper_vehicle, pinv, 0.1, **{weight: value})
    asym = np.eye(6)
    asym[0, 1] = 0.5
    with pytest.raises(ParameterError, match="controller.R: .*not symmetric"):
        check_weights(None, asym, paper_vehicle)


def test_bad_weight_in_a_scenario_names_file_and_key():
    with pytest.raises(ParameterError, match=r"paper-case2.toml.*\): controller\.R: expected"):
        load_scenario("paper-case2", ["controller.law=reconfigurable-lqr",
                                      "controller.R=[1, 1, 1, 1, 1, 0]"])
    with pytest.raises(ParameterError, match=r"controller\.Q: the LQR weight Q is an option"):
        load_scenario("paper-case2", ["controller.Q=[1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"])


def test_bad_weight_is_one_line_in_the_cli(tmp_path, capsys):
    code = main(["simulate", "paper-case2", "--set", "controller.law=reconfigurable-lqr",
                 "--set", "controller.R=[1, 1, 1, 1, 1, -2]", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "controller.R" in err
    assert "Traceback" not in err


def test_t4_only_keeps_every_pose_regulated(case2):
    t4 = dataclasses.replace(case2, controller="reconfigurable-lqr",
                             faults=FaultSchedule(case2.faults.faults[:1]))
    r = t4.run()
    m = r.metrics()
    # With T4 lost, T1-T3 still give X, Y, N independently: nothing dropped, heading held.
    # Measured 0.0015 rad of heading and 0.035 m cross-track.
    assert m["max_abs_heading_error_rad"] < 0.01
    assert m["max_cross_track_m"] < 0.05


def test_the_compiled_loop_runs_it_with_the_answers_of_the_python_loop(case2):
    # The compiled loop runs the LQR's law (controller.state_feedback_law) with the gain of
    # each declared health state; the Python loop asks force() at every instant, which calls
    # the same function. Same arithmetic in the same order: equal to the last bit (1e-9 m is
    # the stated bound).
    lqr_sc = dataclasses.replace(case2, controller="reconfigurable-lqr")
    alloc = lqr_sc.make_allocator()
    compiled = lqr_sc.make_controller(alloc)
    r1 = lqr_sc.run(allocator=alloc, controller=compiled)
    alloc2 = lqr_sc.make_allocator()
    python = lqr_sc.make_controller(alloc2)
    python.feedback_gain = None  # no compiled form: force() from Python at each instant
    r2 = lqr_sc.run(allocator=alloc2, controller=python)
    assert np.isnan(r1.solve_time).all() and np.isfinite(r2.solve_time).all()
    assert np.max(np.abs(r1.eta - r2.eta)) <= 1e-9
    assert np.max(np.abs(r1.tau_demand - r2.tau_demand)) <= 1e-9
    assert ([(round(t, 6), d.dropped) for t, d in compiled.history]
            == [(round(t, 6), d.dropped) for t, d in python.history]
            == [(0.0, ()), (100.0, ()), (200.0, ("psi",))])
