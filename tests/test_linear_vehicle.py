"""Linearised vehicle (auvctl.linear.vehicle): two linearisations against each other, hand
derivations from the paper's parameters, and small-signal steps against the nonlinear model.

Hand numbers (paper section IV): m = 390 kg, X_udot = -49.12, Y_vdot = Z_wdot = -311.52,
M_qdot = N_rdot = -87.63, Ix = 26.34, Iy = Iz = 305.67, z_G = 0.15 m, z_B = -0.15 m,
W = B = 390 * 9.8 N; Xu = -20, Yv = Zw = -200, Kp = -10, Mq = Nr = -200; Xuu = -30.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from auvctl.exceptions import InputError, SingularityError
from auvctl.linear.vehicle import (
    analytic_jacobian,
    cruise_point,
    hover_point,
    linearize_vehicle,
    operating_point,
    vehicle_step_comparison,
)
from auvctl.linear.vehicle_modes import (
    modes_table,
    munk_critical_speed,
    per_dof_table,
    restoring_modes_table,
)

W = 390 * 9.8  # weight = buoyancy [N]


@pytest.fixture(scope="module")
def hover_lin(paper_vehicle, paper_model):
    return linearize_vehicle(paper_vehicle, "hover", paper_model)


@pytest.mark.parametrize("op_kind", ["hover", "surge", "oblique", "tilted"])
def test_linearize_matches_analytic_jacobian(paper_vehicle, paper_model, op_kind):
    ops = {
        "hover": lambda: hover_point(paper_vehicle),
        "surge": lambda: cruise_point(paper_vehicle, 1.0),
        "oblique": lambda: cruise_point(paper_vehicle, 0.4, (1, -2, 0.5), (0, 0, 2.0)),
        # A non-level pose at rest: restoring and kinematic Jacobians at phi, theta != 0.
        "tilted": lambda: operating_point(paper_vehicle, [1, 2, 3, 0.2, -0.3, 1.0],
                                          np.zeros(6)),
    }
    lin = linearize_vehicle(paper_vehicle, ops[op_kind](), paper_model)
    # Forward differences with step 1e-6 on terms of size up to ~40 (restoring stiffness
    # over inertia): truncation error ~1e-6 * second derivative; 1e-6 relative to max|A|.
    assert lin.jacobian_mismatch() < 1e-6


def test_hover_matrices_by_hand(hover_lin, paper_model):
    A = hover_lin.A_analytic
    M = paper_model.M
    # Kinematics at level attitude: eta_dot = nu.
    assert_allclose(A[:6, 6:], np.eye(6), atol=1e-15)
    # Quadratic damping has zero slope at rest: only the linear damping remains.
    D_L = np.diag([20.0, 200.0, 200.0, 10.0, 200.0, 200.0])
    assert_allclose(A[6:, 6:], -np.linalg.solve(M, D_L), rtol=1e-12)
    # Restoring: roll and pitch stiffness (z_G W - z_B B) = 0.30 W = 1146.6 N m/rad.
    G = np.zeros((6, 6))
    G[3, 3] = G[4, 4] = 0.30 * W
    assert_allclose(hover_lin.stiffness, G, atol=1e-9)
    assert_allclose(A[6:, :6], -np.linalg.solve(M, G), rtol=1e-12, atol=1e-15)


def test_cruise_operating_force_and_damping(paper_vehicle, paper_model):
    op = cruise_point(paper_vehicle, 0.25)
    # X = -Xu u - Xuu u|u| = 20 * 0.25 + 30 * 0.0625 = 6.875 N; nothing else for pure surge.
    assert_allclose(op.tau, [6.875, 0, 0, 0, 0, 0], atol=1e-9)
    assert op.realisable and op.residual < 1e-9
    lin = linearize_vehicle(paper_vehicle, op, paper_model)
    # d(20 u + 30 u|u|)/du = 20 + 60 |u0| = 35 N s/m.
    assert lin.damping[0, 0] == pytest.approx(35.0)


def test_oblique_cruise_has_munk_moments(paper_vehicle):
    # u = v = U/sqrt(2). The lower half of C(nu) nu is nu_1 x (M_11 nu_1) (Fossen 2021,
    # Eq. 6.43 with nu_2 = 0), whose z-component is (M_vv - M_uu) u v = (701.52 - 439.12) u v:
    # the Munk moment the thrusters must cancel. w = 0, so no pitch moment. Plus drag.
    U = 0.3
    op = cruise_point(paper_vehicle, U, (1.0, 1.0, 0.0))
    u = v = U / np.sqrt(2)
    assert_allclose(op.tau[5], (701.52 - 439.12) * u * v, rtol=1e-9)
    assert_allclose(op.tau[:2], [20 * u + 30 * u * u, 200 * v + 300 * v * v], rtol=1e-9)
    assert abs(op.tau[3]) < 1e-9  # no roll moment: Y_vdot = Z_wdot


def test_per_dof_time_constants_by_hand(hover_lin):
    t = per_dof_table(hover_lin)
    tau = dict(zip(t.column("dof"), t.column("tau_decoupled_s"), strict=True))
    # M_ii / (-X_u): surge (390 + 49.12) / 20 = 21.956 s; sway, heave (390 + 311.52) / 200
    # = 3.5076 s; yaw (305.67 + 87.63) / 200 = 1.9665 s. Exact arithmetic.
    assert_allclose(tau["surge"], 439.12 / 20, rtol=1e-12)
    assert_allclose([tau["sway"], tau["heave"]], 701.52 / 200, rtol=1e-12)
    assert_allclose(tau["yaw"], 393.3 / 200, rtol=1e-12)
    # The coupled 12-state eigenvalues: heave and yaw are exactly decoupled; surge and sway
    # couple weakly to pitch and roll through m z_G = 58.5 kg m (< 0.1 % shift).
    coupled = dict(zip(t.column("dof"), t.column("tau_coupled_s"), strict=True))
    assert_allclose(coupled["heave"], tau["heave"], rtol=1e-9)
    assert_allclose(coupled["yaw"], tau["yaw"], rtol=1e-9)
    assert_allclose(coupled["surge"], tau["surge"], rtol=1e-3)
    assert_allclose(coupled["sway"], tau["sway"], rtol=1e-3)


def test_roll_pitch_restoring_modes_by_hand(paper_vehicle, hover_lin):
    t = restoring_modes_table(paper_vehicle, hover_lin)
    roll, pitch = t.records()
    # Decoupled: k = 0.30 W; I_roll = Ix + m z_G^2 - K_pdot = 26.34 + 8.775 = 35.115;
    # I_pitch = Iy + m z_G^2 - M_qdot = 305.67 + 8.775 + 87.63 = 402.075 kg m^2.
    assert_allclose(roll["omega_n_decoupled_rad_s"], np.sqrt(0.3 * W / 35.115), rtol=1e-12)
    assert_allclose(roll["zeta_decoupled"], 10 / (2 * np.sqrt(0.3 * W * 35.115)), rtol=1e-12)
    assert_allclose(pitch["omega_n_decoupled_rad_s"], np.sqrt(0.3 * W / 402.075), rtol=1e-12)
    assert_allclose(roll["omega_n_decoupled_rad_s"], 5.7143, atol=1e-4)
    # Coupled (cubic of the sway-roll / surge-pitch pair) against the 12-state eigenvalues:
    # the same physics, two computations; round-off only.
    for r in (roll, pitch):
        assert_allclose(r["omega_n_eig_rad_s"], r["omega_n_coupled_rad_s"], rtol=1e-9)
        assert_allclose(r["zeta_eig"], r["zeta_coupled"], rtol=1e-9)
    # The coupling raises the roll frequency by 7.7 %: with sway free, the effective roll
    # inertia is 35.115 - 58.5^2 / 701.52 = 30.237 kg m^2, and sqrt(1146.6 / 30.237) = 6.158.
    assert_allclose(roll["omega_n_eig_rad_s"], np.sqrt(0.3 * W / (35.115 - 58.5**2 / 701.52)),
                    rtol=2e-3)


def test_modes_table_labels_and_integrators(hover_lin):
    t = modes_table(hover_lin)
    zero = [r for r in t.records() if r["omega_n_rad_s"] == 0]
    # x, y, z and psi are pure integrators at hover (nothing restores them).
    assert sorted(r["dof"] for r in zero) == ["heave", "surge", "sway", "yaw"]
    assert all(r["tau_s"] is None for r in zero)  # infinite -> JSON null
    roll = next(r for r in t.records() if r["dof"] == "roll")
    assert roll["pole_1_s"][1] > 0  # one row per pair, positive imaginary part


def test_munk_critical_speed(paper_vehicle, paper_model):
    u_c = munk_critical_speed(paper_vehicle)
    # sqrt(Yv Nr / (M_uu (M_vv - M_uu))) = sqrt(200 * 200 / (439.12 * 262.4)) = 0.58919 m/s.
    assert_allclose(u_c, np.sqrt(40000 / (439.12 * 262.4)), rtol=1e-12)

    def worst(u):
        return linearize_vehicle(paper_vehicle, cruise_point(paper_vehicle, u),
                                 paper_model).poles().real.max()

    # The 12-state model (with the sway-roll coupling the hand formula leaves out) turns
    # unstable within 1 % of it.
    assert worst(0.99 * u_c) < 1e-10
    assert worst(1.01 * u_c) > 1e-4


PRIMARY = {0: 0, 1: 1, 2: 2, 3: 6, 4: 7, 5: 5}  # X->u, Y->v, Z->w, K->phi, M->theta, N->r


@pytest.mark.parametrize("op_kind, window", [("hover", 40.0), ("surge", 30.0),
                                             ("oblique", 30.0), ("fast", 10.0)])
def test_small_signal_steps_within_2_percent(paper_vehicle, paper_model, op_kind, window):
    ops = {
        "hover": lambda: hover_point(paper_vehicle),
        "surge": lambda: cruise_point(paper_vehicle, 0.25),
        "oblique": lambda: cruise_point(paper_vehicle, 0.25, (1, 1, 0.5), (0, 0, 0.5)),
        # Open-loop unstable (1 m/s > u_c): 10 s is 2.6 doubling times of the sway-yaw mode.
        "fast": lambda: cruise_point(paper_vehicle, 1.0),
    }
    op = ops[op_kind]()
    for dof in range(6):
        # 0.1 N (N m) steps: at hover the neglected quadratic damping is 30 u^2 vs 20 u at
        # u = 5 mm/s, 0.75 %; measured errors are 0.01-0.9 %.
        c = vehicle_step_comparison(paper_vehicle, op, dof, 0.1, window, n_points=201,
                                    model=paper_model)
        err = c.relative_error()[PRIMARY[dof]]
        assert err < 0.02, f"{op.name}, force {dof}: {100 * err:.2f} %"


def test_singular_attitude_is_refused(paper_vehicle):
    with pytest.raises(SingularityError, match="singular at pitch theta = 90.0000 deg"):
        hover_point(paper_vehicle, [0, 0, 0, 0, np.pi / 2, 0])
    with pytest.raises(SingularityError, match="singular"):
        cruise_point(paper_vehicle, 0.2, attitude=(0, -np.pi / 2, 0))


def test_bad_operating_points(paper_vehicle):
    with pytest.raises(InputError, match="cruise speed .* non-negative"):
        cruise_point(paper_vehicle, -1.0)
    with pytest.raises(InputError, match="cruise direction: expected a non-zero vector"):
        cruise_point(paper_vehicle, 1.0, (0, 0, 0))
    with pytest.raises(InputError, match="zero angular velocity"):
        operating_point(paper_vehicle, np.zeros(6), [0, 0, 0, 0, 0, 0.1])
    with pytest.raises(InputError, match="expected 6 elements, got 5"):
        operating_point(paper_vehicle, np.zeros(5), np.zeros(6))


def test_analytic_jacobian_input_matrix(paper_model):
    _, B = analytic_jacobian(paper_model, np.zeros(12))
    assert_allclose(B[6:], paper_model.M_inv)
    assert not B[:6].any()


def test_a_speed_whose_force_overflows_is_refused(paper_vehicle):
    # quadratic drag at 1e200 m/s is about 1e401 N: beyond the float range
    with pytest.raises(InputError, match="overflows the float range"):
        operating_point(paper_vehicle, np.zeros(6), [1e200, 0, 0, 0, 0, 0])


def test_a_step_that_flips_the_vehicle_says_so(paper_vehicle, paper_model):
    # at 1e5 m/s the Munk moment turns the vehicle over within a millisecond: the
    # Euler-angle model reaches pitch +-90 deg, and the comparison explains why it cannot go on
    op = operating_point(paper_vehicle, np.zeros(6), [1e5, 0, 0, 0, 0, 0])
    with pytest.raises(SingularityError, match=r"X step pitched to \+-90 deg within 10 s") as exc:
        vehicle_step_comparison(paper_vehicle, op, 0, 0.1, 10.0, 101)
    t_cross = float(re.search(r"crossed \+-90 deg at t = (\S+) s", str(exc.value)).group(1))
    assert 0.0 < t_cross < 10.0
    # The crossing it reports, checked without the event: the same integration (no event,
    # same tolerances) has |theta| below 90 deg at 0.99 t_cross and above it at 1.01 t_cross.
    # theta turns through about 90 deg in t_cross, so 1 % of t_cross is about 1 deg away from
    # the crossing, far more than the integration error at rtol 1e-10.
    tau1 = op.tau + 0.1 * np.eye(6)[0]
    sol = solve_ivp(lambda _t, x: paper_model.rhs(_t, x, tau1), (0.0, 1.01 * t_cross), op.x,
                    t_eval=[0.99 * t_cross, 1.01 * t_cross], rtol=1e-10, atol=1e-13,
                    method="DOP853")
    assert sol.success
    assert np.cos(sol.y[4, 0]) > 0 > np.cos(sol.y[4, 1])
