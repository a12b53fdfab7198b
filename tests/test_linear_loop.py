"""Linearised closed loop and controllability (auvctl.linear.loop, .controllability).

Hand references: the paper's gains k_rho = k_theta = 0.5, k_v = k_w = 1000 (paper
Eqs. 19-20), the mass and damping values of the paper's section IV (docs/model.rst), and
the thruster lag at rest tau(0) = Jp Ra / Km^2 = 0.0549434 s.
"""

from __future__ import annotations

import dataclasses
import warnings

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl.allocation_analysis.fault_table import fault_cases
from auvctl.controller import ControllerGains, linear_gains
from auvctl.exceptions import AllocationError, InputError, ParameterError
from auvctl.linear.controllability import controllability, controllable_subspace
from auvctl.linear.loop import allocation_matrix, controlled_channels, linearize_loop
from auvctl.linear.loop_tables import loop_step_comparison
from auvctl.linear.margins import margins_from_response, siso_response
from auvctl.linear.vehicle import cruise_point
from auvctl.linear.vehicle_modes import restoring_modes_table

TAU0 = 0.1 * 0.072 / 0.362**2  # thruster lag at rest [s]
K_V, K_RHO = 1000.0, 0.5


@pytest.fixture(scope="module")
def loop(paper_vehicle, paper_model):
    return linearize_loop(paper_vehicle, model=paper_model)


@pytest.fixture(scope="module")
def loop_nolag(paper_vehicle, paper_model):
    return linearize_loop(paper_vehicle, lag_scale=0.0, model=paper_model)


def _nearest(poles, targets):
    return np.array([poles[np.argmin(np.abs(poles - t))] for t in targets])


def test_controller_jacobian_is_the_linear_gains(loop):
    # Central differences of control_law at hover against the controller module's own
    # closed-form Jacobians (K_eta on the error, K_nu on the velocity); the law is linear
    # there, so only round-off (~1e-7 of k_v) separates them.
    K_eta, K_nu = linear_gains(ControllerGains())
    assert_allclose(loop.K_state[:, :6], -K_eta, atol=1e-4)
    assert_allclose(loop.K_state[:, 6:12], -K_nu, atol=1e-4)
    assert_allclose(loop.K_ref, K_eta, atol=1e-4)


def test_allocation_matrix_is_the_pseudo_inverse(paper_vehicle, paper_model):
    from auvctl.health import ThrusterHealth

    for failed in ([], ["T1"], ["T1", "T4"], ["T5", "T6"]):
        h = ThrusterHealth.from_failed(paper_vehicle, failed)
        P = allocation_matrix(paper_vehicle, h)
        w = np.flatnonzero(h.working)
        expected = np.zeros((6, 6))
        expected[w] = np.linalg.pinv(paper_model.B[:, w])
        assert_allclose(P, expected, atol=1e-12)


def test_closed_loop_poles_by_hand_without_lag(paper_model, loop_nolag):
    # Heave and yaw are decoupled at hover (r_G on the z axis): M s^2 + (d + k) s + k k_p = 0.
    # Heave: 701.52 s^2 + 1200 s + 500; yaw: 393.3 s^2 + 1200 s + 500. Round-off only.
    p = loop_nolag.poles()
    for M, d in ((701.52, 200.0), (393.3, 200.0)):
        hand = np.roots([M, d + K_V, K_V * K_RHO])
        assert_allclose(_nearest(p, hand), hand, atol=1e-9)


def test_closed_loop_poles_by_hand_with_lag(loop):
    # With the lag T = T_d / (tau s + 1) on both vertical thrusters (same tau at rest):
    # s (M s + d)(tau s + 1) + k_v (s + k_rho) = 0, a cubic.
    M, d = 701.52, 200.0
    hand = np.roots(np.polyadd(np.polymul([M, d, 0.0], [TAU0, 1.0]), [K_V, K_V * K_RHO]))
    assert_allclose(_nearest(loop.poles(), hand), hand, atol=1e-8)
    assert_allclose(loop.lag, TAU0, rtol=1e-12)  # every thruster at rest


def test_heave_margin_against_hand_loop_transfer(loop):
    # L_Z = k_v (s + k_rho) / (s (M s + d)(tau s + 1)) built by hand as a transfer function;
    # python-control's analytic margins of it against our loop broken in the full model.
    L = ct.tf([K_V, K_V * K_RHO], np.polymul([701.52, 200.0, 0.0], [TAU0, 1.0]))
    gm, pm, _, _, wgc, _ = ct.stability_margins(L)
    m = loop.margins(2)
    # No phase crossover (the phase only tends to -180 deg): ours is inf, python-control's
    # inf or a crossing found in rounding noise (NO_CROSSOVER_GM).
    assert np.isinf(m["gain_margin"]) and _same_gain_margin(m["gain_margin"], gm)
    # 2000 log-spaced frequencies and linear interpolation of L: 0.01 deg, 1e-3 relative.
    assert m["phase_margin_deg"] == pytest.approx(pm, abs=0.01)
    assert m["w_gain_crossover_rad_s"] == pytest.approx(wgc, rel=1e-3)


@pytest.mark.parametrize("channel", [0, 1, 2, 4, 5])
def test_margins_match_python_control_continuous(loop, channel):
    # Our frequency-response margins use python-control's conventions; in continuous time
    # its polynomial method is reliable and must agree (same 0.01 deg grid tolerance).
    gm, pm, *_ = ct.stability_margins(loop.loop_transfer(channel))
    m = loop.margins(channel)
    assert m["phase_margin_deg"] == pytest.approx(pm, abs=0.01)
    assert _same_gain_margin(m["gain_margin"], gm)


#: A gain margin above this (240 dB) is "no phase crossover": the loop's phase only tends to
#: -180 deg at high frequency, and python-control's polynomial method can find a crossing in
#: rounding noise there (on the pitch loop: 4.3e14 at 1.4e8 rad/s, where |L| = 2e-15 and the
#: phase is -179.99999 deg), where our frequency-response search reports inf.
NO_CROSSOVER_GM = 1e12


def _same_gain_margin(ours, theirs):
    """Both "no phase crossover" (inf or above NO_CROSSOVER_GM), or the same within 1e-3
    (the relative accuracy of the 2000-point frequency grid, as for the crossover frequency
    above)."""
    if ours > NO_CROSSOVER_GM or theirs > NO_CROSSOVER_GM:
        return ours > NO_CROSSOVER_GM and theirs > NO_CROSSOVER_GM
    return ours == pytest.approx(theirs, rel=1e-3)


def test_zoh_costs_half_a_period_of_phase(loop):
    # A zero-order hold behaves like a delay h/2 at low frequency: phase loss omega_c h / 2.
    # At h = 10 ms the heave loop (omega_c = 1.473 rad/s) loses 0.42 deg; the approximation
    # and the shift of omega_c are good to 0.1 deg there.
    cont = loop.margins(2)
    h = 0.01
    samp = loop.margins(2, h)
    loss = np.degrees(cont["w_gain_crossover_rad_s"] * h / 2)
    assert cont["phase_margin_deg"] - samp["phase_margin_deg"] == pytest.approx(loss, abs=0.1)
    assert np.isfinite(samp["gain_margin"])  # the hold makes the phase cross -180 deg


def test_margins_fall_with_period_and_lag(paper_vehicle, paper_model):
    pms = []
    for s in (0.0, 1.0, 5.0):
        lp = linearize_loop(paper_vehicle, lag_scale=s, model=paper_model)
        pm = [lp.margins(0, h)["phase_margin_deg"] for h in (None, 0.02, 0.1, 0.3)]
        assert np.all(np.diff(pm) < 0), pm
        pms.append(pm[0])
    assert np.all(np.diff(pms) < 0), pms


def test_default_rate_keeps_margins(loop):
    # The simulator's default 10 Hz: every loop keeps > 60 deg and > 20 dB at hover.
    from auvctl.simulation import DEFAULT_CONTROL_RATE

    h = 1 / DEFAULT_CONTROL_RATE
    for i in controlled_channels(loop):
        m = loop.margins(i, h)
        assert m["phase_margin_deg"] > 60 and m["gain_margin_dB"] > 20
    assert np.all(np.abs(np.linalg.eigvals(loop.closed_loop(h).A)) < 1)


def test_margins_from_response_nyquist_end():
    # A sampled loop is real at the Nyquist frequency; round-off leaves Im L = -1e-3 there, so
    # no sign change of Im L is seen, yet Re L = -0.5 gives a gain margin of 2.
    w = np.array([0.1, 1.0, 3.0])
    H = np.array([-0.1 - 2.0j, -0.3 - 0.5j, -0.5 - 1e-3j])
    gm, pm, wpc, wgc, sm = margins_from_response(w, H, nyquist_end=True)
    assert gm == pytest.approx(2.0) and wpc == 3.0
    assert np.isfinite(pm) and 0.1 < wgc < 1.0
    gm2, *_ = margins_from_response(w, H, nyquist_end=False)
    assert np.isinf(gm2)


def _frd_and_ours(loop, channel, period):
    # The grid LoopModel.margins uses, evaluated once, given to both margin routines.
    L = loop.loop_transfer(channel, period)
    w_top = np.pi / period if period is not None else 1e3
    omega = np.logspace(-4, np.log10(w_top), 2000)
    omega[-1] = w_top
    H = siso_response(L, omega)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # FRD spline extrapolation warnings
        frd = ct.stability_margins(ct.frd(H, omega, dt=L.dt) if period else ct.frd(H, omega))
    return margins_from_response(omega, H, period is not None), frd, L


@pytest.mark.parametrize("period", [None, 0.1])
def test_margins_agree_with_python_control_frd(loop, period):
    # control.stability_margins on the same frequency-response data (ct.frd, spline
    # interpolated) finds the same crossings on the paper's loops, continuous and at 10 Hz.
    # Measured: |d pm| <= 4.0e-4 deg, gain margin <= 3.3e-5 relative (our crossings are
    # linear interpolations on the 2000-point grid; the spline is closer to the exact
    # crossings, found by root finding, by 1e-8 deg); 1e-3 deg and 1e-4 leave a margin.
    for i in controlled_channels(loop):
        (gm, pm, wpc, wgc, sm), frd, _ = _frd_and_ours(loop, i, period)
        assert pm == pytest.approx(frd[1], abs=1e-3)
        assert wgc == pytest.approx(frd[4], rel=1e-4)
        assert sm == pytest.approx(frd[2], rel=1e-4)
        if period is None:
            # The phase never reaches -180 deg on the grid (ours inf, python-control's
            # spline no crossing: inf, or above NO_CROSSOVER_GM).
            assert np.isinf(gm) and _same_gain_margin(gm, frd[0])
        else:
            assert gm == pytest.approx(frd[0], rel=1e-4)
            assert wpc == pytest.approx(frd[3], rel=1e-4)


def test_frd_margins_miss_the_nyquist_phase_crossover(loop):
    # Why margins_from_response is kept: at a 0.3 s period the surge loop's phase reaches
    # -180 deg exactly at the Nyquist frequency (L is real there, Re L = -0.218), the end of
    # the data. control.stability_margins on that FRD sees no crossing and reports an
    # infinite gain margin; ours reports 1/0.218 = 4.586. The closed loop decides: scaling L
    # by 0.95 gm keeps it stable, by 1.05 gm makes it unstable (poles inside/outside the
    # unit circle), so the finite margin is the right one. 5 % brackets the margin well
    # beyond its grid error (3e-5 relative, test above).
    (gm, _, wpc, _, _), frd, L = _frd_and_ours(loop, 0, 0.3)
    assert np.isinf(frd[0])
    assert wpc == pytest.approx(np.pi / 0.3, rel=1e-12)  # the last grid point
    assert gm == pytest.approx(4.586, rel=1e-3)  # measured 4.58615
    for k, stable in ((0.95, True), (1.05, False)):
        poles = ct.feedback(k * gm * L, 1).poles()
        assert bool(np.all(np.abs(poles) < 1)) is stable


# -- controllability ---------------------------------------------------------------------

def test_controllable_subspace_simple():
    # Double integrator with force input: controllable; second copy without input: not.
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    B = np.array([[0.0], [1.0], [0.0], [0.0]])
    assert controllable_subspace(A, B).shape[1] == 2
    assert controllable_subspace(A, np.zeros((4, 1))).shape[1] == 0


@pytest.mark.parametrize("failed", [(), ("T1",), ("T2",), ("T3",), ("T4",), ("T5",)])
def test_no_fault_or_single_fault_is_controllable(paper_vehicle, paper_model, failed):
    # docs/model.rst, 'Allocation': one horizontal fault leaves three thrusters for three DOFs; one
    # vertical fault couples Z and M, but pitch has restoring stiffness and heave has none,
    # so one input still reaches both.
    r = controllability(paper_vehicle, failed, model=paper_model)
    assert r.rank == 12 and r.lost_dofs == ()


def test_surge_lost_without_t1_t2(paper_vehicle, paper_model):
    # Paper Eq. 22: surge is lost. Kalman: one uncontrollable mode, the x
    # integrator at s = 0. The pitch moment still accelerates surge through m z_G, but
    # integrating the surge equation from rest to rest gives
    # M_uu du + M_uq dq + d_u dx = 0, so the net displacement cannot be changed.
    r = controllability(paper_vehicle, ("T1", "T2"), model=paper_model)
    assert r.rank == 11 and r.lost_dofs == ("surge",)
    assert abs(r.uncontrollable_poles[0]) < 1e-9
    w = r.uncontrollable_basis[:, 0]
    hand = np.zeros(12)
    hand[0], hand[6], hand[10] = 20.0, 439.12, 58.5  # d_u x + M_uu u + M_uq q
    assert abs(w @ hand) / np.linalg.norm(hand) == pytest.approx(1.0, abs=1e-9)


def test_sway_and_roll_lost_without_t3_t4(paper_vehicle, paper_model, ):
    # Paper Eq. 21: sway is lost, and with it roll, which no thruster moves
    # directly (K = 0) and is reached only through the sway-roll mass coupling. The four
    # uncontrollable modes are the free sway-roll subsystem: the y integrator and the roots
    # of the cubic (M_vv s + d_v)(I s^2 + d s + k) - M_vp^2 s^3 of restoring_modes_table.
    r = controllability(paper_vehicle, ("T3", "T4"), model=paper_model)
    assert r.rank == 8 and set(r.lost_dofs) == {"sway", "roll"}
    M = paper_model.M
    cubic = np.polysub(np.polymul([M[1, 1], 200.0], [M[3, 3], 10.0, 0.30 * 390 * 9.8]),
                       [M[1, 3] ** 2, 0, 0, 0])
    hand = np.sort_complex(np.concatenate([np.roots(cubic), [0.0]]))
    assert_allclose(np.sort_complex(r.uncontrollable_poles), hand, atol=1e-9)
    # Consistent with the roll row of the restoring-mode table.
    roll = restoring_modes_table(paper_vehicle).records()[0]
    assert abs(hand).max() == pytest.approx(roll["omega_n_coupled_rad_s"], rel=1e-9)


@pytest.mark.parametrize("failed", [("T1", "T3"), ("T1", "T4"), ("T2", "T3"), ("T2", "T4")])
def test_eq23_loses_one_combination(paper_vehicle, paper_model, failed):
    # Eq. 23: two thrusters for X, Y, N. With c the left null vector of the working B
    # (c^T B_w = 0), c^T (M nu + D_L eta) is conserved at hover: one uncontrollable mode at
    # s = 0, made of surge, sway and yaw, plus the pitch and roll rates that c^T M picks up
    # through m z_G (shares 0.4 % and 0.1 %; 1 % bounds them).
    r = controllability(paper_vehicle, failed, model=paper_model)
    assert r.rank == 11 and abs(r.uncontrollable_poles[0]) < 1e-9
    assert r.dof_share["heave"] + r.dof_share["pitch"] + r.dof_share["roll"] < 0.01
    working = [i for i in range(6) if paper_vehicle.thruster_names[i] not in failed]
    Bw = paper_model.B[:, working]
    # The null direction inside (X, Y, N) of the two horizontal thrusters left.
    c = np.zeros(6)
    c[[0, 1, 5]] = np.linalg.svd(Bw[[0, 1, 5]].T)[2][-1]
    assert_allclose(c @ Bw, 0.0, atol=1e-12)
    D_L = np.diag([20.0, 200.0, 200.0, 10.0, 200.0, 200.0])
    w = np.concatenate([c @ D_L, c @ paper_model.M])
    w /= np.linalg.norm(w)
    assert abs(w @ r.uncontrollable_basis[:, 0]) == pytest.approx(1.0, abs=1e-9)


def test_heave_lost_without_t5_t6_pitch_recovered(paper_vehicle, paper_model):
    # Z and M both lost to the allocator; linearly, heave is lost (z integrator and heave
    # velocity), but pitch is still reached by the surge force, whose line of action is
    # z_G = 0.15 m above the centre of gravity.
    r = controllability(paper_vehicle, ("T5", "T6"), model=paper_model)
    assert r.rank == 10 and r.lost_dofs == ("heave",)
    assert_allclose(np.sort(r.uncontrollable_poles.real), [-200 / 701.52, 0.0], atol=1e-9)


def test_controllability_agrees_with_fault_case_table(paper_vehicle, paper_model):
    # Against every case of the allocation's fault-case table (auvctl.allocation_analysis.fault_table):
    # a force DOF it lists as lost is lost linearly; roll is lost exactly when sway is;
    # pitch exactly when both M and X are (surge recovers pitch through z_G); and every
    # further loss lies in a group the table lists as coupled among X, Y, N (a conserved
    # combination of horizontal momenta and positions).
    label = {"X": "surge", "Y": "sway", "Z": "heave", "N": "yaw"}
    for case in fault_cases(paper_vehicle, n_samples=0):
        if len(case.failed) == 6:
            continue
        r = controllability(paper_vehicle, case.failed, model=paper_model)
        mine = set(r.lost_dofs)
        lost = set(case.lost)
        expected = {label[d] for d in lost if d in label}
        assert expected <= mine, (case.failed, mine, lost)
        assert ("roll" in mine) == ("Y" in lost), case.failed
        assert ("pitch" in mine) == ({"X", "M"} <= lost), case.failed
        coupled_h = {label[d] for d in case.coupled if d in ("X", "Y", "N")}
        assert mine - expected - {"roll", "pitch"} <= coupled_h, (case.failed, mine)
        assert (r.rank < 12) == bool(expected or len(coupled_h) >= 2), case.failed


# -- under faults, and against the nonlinear loop ------------------------------------------

def test_single_horizontal_fault_leaves_loop_unchanged(paper_vehicle, paper_model, loop):
    # At hover the three remaining horizontal thrusters meet every demand exactly and share
    # the lag tau(0), so the loop seen at the plant input is the same.
    l4 = linearize_loop(paper_vehicle, failed=["T4"], model=paper_model)
    for i in controlled_channels(loop):
        assert l4.margins(i)["phase_margin_deg"] == pytest.approx(
            loop.margins(i)["phase_margin_deg"], abs=1e-6)


def test_lost_dof_has_no_loop_and_a_marginal_pole(paper_vehicle, paper_model):
    l12 = linearize_loop(paper_vehicle, failed=["T1", "T2"], model=paper_model)
    assert 0 not in controlled_channels(l12)
    p = l12.poles()
    assert np.sum(np.abs(p) < 1e-7) == 1  # the x integrator, uncontrollable
    assert p[np.abs(p) >= 1e-7].real.max() < 0


def test_loop_small_signal_with_spinning_thrusters(paper_vehicle, paper_model):
    # 40 N heavy vehicle in a 0.15 m/s diagonal cruise: every thruster has n0 != 0, so the
    # chain T_d -> V -> n -> T is linearisable. A 2 cm depth step: the linear loop follows
    # the nonlinear one within 2 % (measured 0.02 % in depth, 0.13 % in heave velocity).
    heavy = dataclasses.replace(paper_vehicle, buoyancy=paper_vehicle.weight - 40.0)
    op = cruise_point(heavy, 0.15, (1.0, 1.0, 0.0))
    c = loop_step_comparison(heavy, 2, 0.02, 10.0, op=op, n_points=201)
    err = c.relative_error()
    assert err[2] < 0.02 and err[8] < 0.02


def test_loop_small_signal_at_hover(paper_vehicle, paper_model):
    # At hover every thruster rests: the chain T_d -> sqrt -> lag -> square is homogeneous of
    # degree one, not linear (a thrust step rises as (1 - exp(-t/tau))^2, not
    # 1 - exp(-t/tau)). The position still follows within 2 % (measured 0.9 %) because the
    # 55 ms lag is fast beside the loop; the error does not shrink with the step (the chain
    # is scale-invariant): 5 mm and 5 cm give the same error to 0.1 %.
    big = loop_step_comparison(paper_vehicle, 2, 0.05, 10.0, n_points=201, model=paper_model)
    small = loop_step_comparison(paper_vehicle, 2, 0.005, 10.0, n_points=201,
                                 model=paper_model)
    assert big.relative_error()[2] < 0.02
    assert small.relative_error()[2] == pytest.approx(big.relative_error()[2], abs=1e-3)


# -- bad input ------------------------------------------------------------------------------

def test_unknown_thruster(paper_vehicle):
    with pytest.raises(ParameterError) as exc:
        linearize_loop(paper_vehicle, failed=["T9"])
    assert str(exc.value) == ("vehicle 'paper-auv' has no thruster 'T9'; it has T1, T2, T3, "
                              "T4, T5, T6 (numbers 1..6)")
    with pytest.raises(ParameterError, match="no thruster 'T7'"):
        controllability(paper_vehicle, ["T7"])


def test_every_thruster_failed(paper_vehicle):
    with pytest.raises(AllocationError, match="every thruster"):
        linearize_loop(paper_vehicle, failed=[1, 2, 3, 4, 5, 6])


def test_cruise_too_fast_for_the_controller(paper_vehicle):
    op = cruise_point(paper_vehicle, 1.0)
    with pytest.raises(InputError, match=r"needs a desired speed \|v_r\| = 1.05 m/s "
                                         r"\(limit v_max = 0.3 m/s\)"):
        linearize_loop(paper_vehicle, op)


def test_operating_force_the_faulty_vehicle_cannot_make(paper_vehicle):
    op = cruise_point(paper_vehicle, 0.1)  # needs X = 2.3 N
    with pytest.raises(InputError, match="working thrusters .* cannot produce the force"):
        linearize_loop(paper_vehicle, op, failed=["T1", "T2"])


def test_bad_lag_and_period(paper_vehicle, loop):
    with pytest.raises(InputError, match="lag_scale: expected a non-negative number"):
        linearize_loop(paper_vehicle, lag_scale=-1.0)
    with pytest.raises(InputError, match=r"control period \[s\]: expected a positive"):
        loop.closed_loop(0.0)


def test_sampled_plant_and_stability_are_computed_once_per_period(paper_vehicle, paper_model):
    # LoopModel keeps its ZOH sampling and stability per period: the margins of every
    # channel at one period share them. What it keeps must be what a fresh computation
    # gives (bit for bit: the same call on the same matrices), read-only, and not carried
    # into a copy with another plant.
    loop = linearize_loop(paper_vehicle, model=paper_model)
    fresh = ct.sample_system(ct.ss(loop.A_plant, loop.B_plant, np.eye(loop.n_states),
                                   np.zeros((loop.n_states, 6))), 0.1, method="zoh")
    A, B = loop._discrete(0.1)
    assert np.array_equal(A, fresh.A) and np.array_equal(B, fresh.B)
    assert loop._discrete(0.1)[0] is A  # kept
    with pytest.raises(ValueError):
        A[0, 0] = 1.0  # shared by later calls: read-only
    m1 = loop.margins(0, 0.1)
    again = linearize_loop(paper_vehicle, model=paper_model)
    assert again.margins(0, 0.1) == m1 == loop.margins(0, 0.1)
    slow = dataclasses.replace(loop, A_plant=0.5 * loop.A_plant)
    assert not np.array_equal(slow._discrete(0.1)[0], A)
    assert slow.stability(0.1) == stability_from_scratch(slow, 0.1)
    with pytest.raises(InputError, match="control period"):
        loop.stability(-1.0)  # checked before anything is kept


def stability_from_scratch(loop, period):
    from auvctl.linear.loop import stability_of

    d = ct.sample_system(ct.ss(loop.A_plant, loop.B_plant, np.eye(loop.n_states),
                               np.zeros((loop.n_states, 6))), period, method="zoh")
    return stability_of(np.linalg.eigvals(np.asarray(d.A) + np.asarray(d.B) @ loop.K_state),
                        discrete=True)
