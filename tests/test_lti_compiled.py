"""A state-space controller (LTIController) in the compiled closed loop against its Python
path (the loop asking ``force`` at each instant)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from auvctl.controller import lti_data, lti_law, tracking_error
from auvctl.exceptions import SimulationError
from auvctl.kinematics import rotation_matrix, wrap_angle
from auvctl.linear.adapters import LTIController
from auvctl.scenario import load_scenario


def _pi_controller(g, ki: float = 5.0) -> ct.StateSpace:
    """The paper's law about hover as a static gain on ``[e, nu]`` plus an integral of the
    body-axes position and heading errors: 4 states, 12 inputs, 6 outputs."""
    D = np.zeros((6, 12))
    D[:3, :3] = g.k_v * g.k_rho * np.eye(3)
    D[4, 4] = D[5, 5] = g.k_w * g.k_theta
    D[:, 6:] = -np.diag([g.k_v, g.k_v, g.k_v, 0.0, g.k_w, g.k_w])
    B = np.zeros((4, 12))
    B[0, 0] = B[1, 1] = B[2, 2] = B[3, 5] = 1.0
    C = np.zeros((6, 4))
    C[0, 0] = C[1, 1] = C[2, 2] = ki
    C[5, 3] = ki
    # A slow leak (0.01 1/s) so the integral stays bounded over the saturated stretches.
    return ct.ss(-0.01 * np.eye(4), B, C, D)


def _python_path(controller: LTIController) -> LTIController:
    controller.compiled_form = lambda periods: None  # no compiled form: force() each instant
    return controller


def _compare(scen, make):
    compiled_ctrl, python_ctrl = make(), _python_path(make())
    compiled = scen.run(controller=compiled_ctrl)
    reference = scen.run(controller=python_ctrl)
    assert np.isnan(compiled.solve_time).all()  # controller and allocation ran compiled
    assert np.isfinite(reference.solve_time).all()
    # 1e-9 m: the same update in two codes (a BLAS product against a loop) differs by
    # round-off, ~1e-16 of the forces (up to 2.8e3 N at the start of Case 2), and the QP
    # allocators' two solvers by theirs; the vehicle filters it. Measured over the whole
    # 500 s of Case 2: 6.6e-14 m (pinv, prioritized-qp) and 7.5e-12 m (fast-qp); the
    # demands differ by up to 1.9e-8 N, hence 1e-7 N (5e-11 of the largest demand).
    assert np.max(np.abs(compiled.eta - reference.eta)) <= 1e-9
    np.testing.assert_allclose(compiled.tau_demand, reference.tau_demand, rtol=0, atol=1e-7)
    # The compiled run leaves the controller where force() would have.
    np.testing.assert_allclose(compiled_ctrl.x, python_ctrl.x, rtol=1e-9, atol=1e-12)
    return compiled


@pytest.mark.parametrize("allocator", ["pinv", "fast-qp", "prioritized-qp"])
def test_continuous_dynamic_controller_compiled_equals_python(allocator):
    scen = load_scenario("paper-case2", [f"allocator.name={allocator}", "duration=250"])
    sys = _pi_controller(scen.gains)
    compiled = _compare(scen, lambda: LTIController(sys))
    assert np.max(np.abs(compiled.tau_demand[:, :3])) > 1.0  # the loop did work


def test_discrete_controller_compiled_equals_python():
    scen = load_scenario("paper-case1", ["duration=120"])
    h = 1.0 / scen.options.control_rate
    sysd = ct.sample_system(_pi_controller(scen.gains), h, method="zoh")
    _compare(scen, lambda: LTIController(sysd, x0=[0.01, 0.0, -0.02, 0.0]))


def test_grids_the_update_is_not_for_stay_in_python():
    scen = load_scenario("paper-case1", ["duration=2.05"])  # a shorter last interval
    c = LTIController(_pi_controller(scen.gains))
    r = scen.run(controller=c)
    assert np.isfinite(r.solve_time).all()  # force() from Python, the hold per interval
    ref = scen.run(controller=_python_path(LTIController(_pi_controller(scen.gains))))
    np.testing.assert_array_equal(r.eta, ref.eta)
    # A discrete system at another period still fails as it does from Python.
    wrong = ct.sample_system(_pi_controller(scen.gains), 0.2)
    with pytest.raises(SimulationError, match="sampled at dt = 0.2 s"):
        scen.run(controller=LTIController(wrong))


def test_compiled_law_is_the_adapter_update():
    """lti_law steps the packed system as LTIController.force steps its own (second code
    path: numpy matrix products), and tracking_error is the adapter's input."""
    rng = np.random.default_rng(4)
    sys = ct.ss(0.3 * rng.normal(size=(3, 3)), rng.normal(size=(3, 12)),
                rng.normal(size=(6, 3)), rng.normal(size=(6, 12)), 0.1)
    c = LTIController(sys)
    ctrl = lti_data(c.A, c.B, c.C, c.D, c.x0)
    out = np.empty(6)
    x_ref = c.x0.copy()
    u_prev = None
    for k in range(6):
        x = np.concatenate([rng.normal(0, 3, 3), rng.normal(0, 0.4, 3), rng.normal(0, 1, 6)])
        eta_ref = np.concatenate([rng.normal(0, 3, 3), rng.normal(0, 3.5, 3)])
        u = np.empty(12)
        tracking_error(x, eta_ref, u)
        R = rotation_matrix(*x[3:6])  # J1, Fossen 2021 Eq. 2.18
        e = np.concatenate([R.T @ (eta_ref[:3] - x[:3]), eta_ref[3:5] - x[3:5],
                            [wrap_angle(eta_ref[5] - x[5])], x[6:]])
        np.testing.assert_allclose(u, e, rtol=0, atol=1e-13)
        if u_prev is not None:
            x_ref = c.A @ x_ref + c.B @ u_prev
        assert lti_law(x, eta_ref, ctrl, k, out)
        assert not lti_law(x, eta_ref, ctrl, k, out)  # one update per instant
        np.testing.assert_allclose(out, c.C @ x_ref + c.D @ e, rtol=1e-12, atol=1e-12)
        u_prev = e
