"""The closed loop: exact rotor solution, fast vehicle RHS, agreement with solve_ivp,
step-size independence, faults and their detection, divergence, results on disk.

Reference runs are short (12-60 s) wherever the property does not need the whole mission;
the step-halving test runs the paper's full 500 s Case 2 because that is what it claims.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from auvctl.allocation import make_allocator
from auvctl.exceptions import ParameterError, SimulationError
from auvctl.faults import FAULT_KINDS, FaultKind, FaultSchedule, ThrusterCondition, ThrusterFault
from auvctl.guidance import PAPER_WAYPOINTS, WaypointPath
from auvctl.health import OracleHealthEstimator
from auvctl.simulation import (
    SimulationOptions,
    simulate,
)
from auvctl.simulation.result import SIGNALS, SimulationResult
from auvctl.thruster import rotor_speed_zoh, steady_speed, thruster_rhs
from auvctl.vehicle import configuration_matrix

PAPER_FAULTS = FaultSchedule((ThrusterFault(3, 100.0), ThrusterFault(0, 200.0)))


@pytest.fixture(scope="module")
def pinv(paper_vehicle):
    return make_allocator("pinv", paper_vehicle)


@pytest.fixture(scope="module")
def paper_path():
    return WaypointPath(PAPER_WAYPOINTS, speed=0.06)


# A short, aggressive mission: 0.3 m/s along three legs, so thrusters saturate and reverse,
# with faults in mid-interval (3.03 s, 7.57 s) that leave the Eq. 23 case (T2, T3).
SHORT_PATH = WaypointPath([[0, 0, 0], [0, 0, 1], [-1, 0, 1], [0, 1, 1]], speed=0.3)
SHORT_FAULTS = FaultSchedule((ThrusterFault(3, 3.03), ThrusterFault(0, 7.57)))


@pytest.fixture(scope="module")
def short_runs(paper_vehicle, pinv):
    runs = {S: simulate(paper_vehicle, SHORT_PATH, pinv, duration=12.0, faults=SHORT_FAULTS,
                        options=SimulationOptions(substeps=S)) for S in (2, 8)}
    runs["ivp"] = simulate(paper_vehicle, SHORT_PATH, pinv, duration=12.0, faults=SHORT_FAULTS,
                           options=SimulationOptions(integrator="solve_ivp"))
    return runs


# ---------------------------------------------------------------------------------------
# Rotor under a held voltage
# ---------------------------------------------------------------------------------------
def _ivp_rotor(n0, V, t, a, b, c):
    def f(_, n):
        return a * V - b * n - c * np.abs(n) * n
    # Split at the zero crossings would need events; instead integrate with a tight
    # tolerance and a small max_step so the kink of |n| n at n = 0 is resolved.
    sol = solve_ivp(f, (0, t[-1]), n0, t_eval=t, rtol=1e-12, atol=1e-12, method="DOP853",
                    max_step=1e-3)
    return sol.y


@pytest.mark.parametrize("seed", range(6))
def test_rotor_closed_form_matches_numerical_integration(seed):
    rng = np.random.default_rng(seed)
    m = 8
    a = rng.uniform(1, 10, m)
    b = rng.uniform(1, 30, m)
    # c = 0 (propeller lost), small, and large enough that D = b^2 + 4 c u < 0 (tan form).
    c = np.array([0.0, 0.05, 0.1, 1.0, 5.0, 10.0, 20.0, 0.1]) * rng.uniform(0.5, 1.5, m)
    n0 = rng.uniform(-12, 12, m)
    n0[-1] = 0.0                                   # start at rest
    V = rng.uniform(-200, 200, m)                  # many reverse the rotor (zero crossing)
    t = np.linspace(0, 0.4, 17)
    assert_allclose(rotor_speed_zoh(n0, V, t, a, b, c), _ivp_rotor(n0, V, t, a, b, c),
                    rtol=1e-7, atol=1e-8)


def test_rotor_closed_form_on_the_paper_thruster(paper_vehicle):
    p = paper_vehicle.thruster_params
    a, b, c = ThrusterCondition.nominal(6).rotor_coefficients(p)
    n0 = np.array([0.0, 5.0, -5.0, 10.0, -10.0, 0.0])
    V = np.array([24.0, -24.0, 24.0, 3.0, -3.0, 0.0])
    t = np.linspace(0.0, 0.3, 31)
    # Against solve_ivp on the owner's thruster_rhs (independent of the coefficients).
    sol = solve_ivp(lambda tt, n: thruster_rhs(tt, n, V, p), (0, 0.3), n0, t_eval=t,
                    rtol=1e-12, atol=1e-12, method="DOP853", max_step=1e-3)
    assert_allclose(rotor_speed_zoh(n0, V, t, a, b, c), sol.y, rtol=1e-8, atol=1e-8)
    # After 40 time constants (0.055 s each) the speed is the steady speed of the voltage.
    assert_allclose(rotor_speed_zoh(n0, V, np.array([2.2]), a, b, c)[:, 0],
                    steady_speed(V, p), rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------------------
# Integration accuracy
# ---------------------------------------------------------------------------------------
def test_closed_loop_agrees_with_solve_ivp(short_runs):
    ref = short_runs["ivp"]
    # Both runs saw the same allocator decisions (saturated, dof_lost, ok) at every instant.
    assert short_runs[2].allocation_status.tolist() == ref.allocation_status.tolist()
    assert {"saturated", "dof_lost"} <= set(ref.allocation_status.tolist())
    # Default step (0.05 s): the only error is RK4's quadrature of the thrust transients
    # (rotor time constant 0.055 s), O(h^4). Measured 5.2e-5 m here at 0.3 m/s with
    # saturation; 1e-4 m bounds it.
    err2 = np.max(np.abs(short_runs[2].eta[:, :3] - ref.eta[:, :3]))
    assert err2 < 1e-4
    # Four times finer: measured 4.2e-7 m, i.e. converging to solve_ivp at ~h^4 (256x
    # would be exact 4th order; 124x measured); 2e-6 m bounds it.
    err8 = np.max(np.abs(short_runs[8].eta[:, :3] - ref.eta[:, :3]))
    assert err8 < 2e-6
    assert err8 < err2 / 30
    assert_allclose(short_runs[8].eta[:, 3:], ref.eta[:, 3:], atol=1e-6)
    assert_allclose(short_runs[8].n, ref.n, atol=2e-3)
    # Energy: Simpson's rule on the electrical power vs solve_ivp's integral of it.
    assert_allclose(short_runs[2].energy[-1], ref.energy[-1], rtol=1e-3)
    assert_allclose(short_runs[8].energy[-1], ref.energy[-1], rtol=1e-5)


def test_halving_the_step_changes_the_paper_mission_by_less_than_a_millimetre(
        paper_vehicle, pinv, paper_path):
    runs = [simulate(paper_vehicle, paper_path, pinv, duration=500.0, faults=PAPER_FAULTS,
                     options=SimulationOptions(substeps=S)) for S in (2, 4)]
    diff = np.max(np.abs(runs[0].eta[:, :3] - runs[1].eta[:, :3]))
    # The requirement is < 1 mm over the whole mission; measured 2.0e-6 m.
    assert diff < 1e-3
    assert diff < 1e-5
    assert np.max(np.abs(runs[0].eta[:, 3:] - runs[1].eta[:, 3:])) < 1e-5   # [rad]


# ---------------------------------------------------------------------------------------
# Behaviour against hand results
# ---------------------------------------------------------------------------------------
def test_steady_lag_on_a_straight_leg_matches_the_hand_formula(paper_vehicle, pinv):
    # Descending at U = 0.06 m/s, the loop settles where the heave force balances drag:
    # k_v (k_rho e - U) = Zw U + Zww U^2 -> e = U/k_rho + (200 U + 300 U^2)/(k_v k_rho)
    # = 0.12 + 13.08/500 = 0.14616 m behind the reference (paper section IV damping).
    path = WaypointPath([[0, 0, 0], [0, 0, 5]], speed=0.06)
    r = simulate(paper_vehicle, path, pinv, duration=60.0)
    e = r.error()
    late = r.t > 40.0
    assert_allclose(e[late, 2], -0.14616, atol=1e-5)
    assert np.max(np.abs(e[late][:, [0, 1]])) < 1e-9


def test_a_failed_thruster_delivers_exactly_zero_and_the_oracle_knows_at_once(
        paper_vehicle, pinv):
    path = WaypointPath([[0, 0, 0], [-1, 1, 0]], speed=0.2)
    faults = FaultSchedule((ThrusterFault(3, 2.0),))
    r = simulate(paper_vehicle, path, pinv, duration=6.0, faults=faults)
    after = r.t >= 2.0
    assert np.all(r.thrust[after, 3] == 0.0)
    assert np.all(r.thrust_scale[after, 3] == 0.0) and np.all(r.thrust_scale[~after] == 1.0)
    assert np.all(r.effectiveness_estimate[after, 3] == 0.0)
    assert np.all(r.thrust_command[after, 3] == 0.0)
    assert np.any(np.abs(r.thrust[~after, 3]) > 0.1)


def test_detection_delay_leaves_the_allocator_unaware(paper_vehicle, pinv):
    path = WaypointPath([[0, 0, 0], [-1, 1, 0]], speed=0.2)
    faults = FaultSchedule((ThrusterFault(3, 2.0, detection_delay=1.5),
                            ThrusterFault(2, 2.5, "partial", {"effectiveness": 0.5})))
    r = simulate(paper_vehicle, path, pinv, duration=6.0, faults=faults)
    unaware = (r.t >= 2.0) & (r.t < 3.5)
    # Between the fault and its detection the plant gives nothing but the allocator still
    # commands T4; after the detection it commands nothing.
    assert np.all(r.thrust[r.t >= 2.0, 3] == 0.0)
    assert np.all(r.effectiveness_estimate[unaware, 3] == 1.0)
    assert np.any(np.abs(r.thrust_command[unaware, 3]) > 0.1)
    assert np.all(r.effectiveness_estimate[r.t >= 3.5, 3] == 0.0)
    assert np.all(r.thrust_command[r.t >= 3.5, 3] == 0.0)
    # The partial fault is known at once and halves the delivered thrust of T3.
    assert np.all(r.effectiveness_estimate[r.t >= 2.5, 2] == 0.5)
    assert np.all(r.thrust_scale[r.t >= 2.5, 2] == 0.5)


def test_oracle_estimator_follows_the_schedule(paper_vehicle):
    sched = FaultSchedule((ThrusterFault(0, 5.0, detection_delay=1.0),
                           ThrusterFault(0, 8.0, "partial", {"effectiveness": 0.4})))
    est = OracleHealthEstimator(sched)
    assert np.all(est.reset(paper_vehicle, 0.0).effectiveness == 1.0)
    assert est.update(5.5, None).effectiveness[0] == 1.0
    assert est.update(6.0, None).effectiveness[0] == 0.0
    # A later fault replaces the earlier one (same rule as the plant).
    assert est.update(8.0, None).effectiveness[0] == 0.4
    assert sched.condition_at(9.0, 6).thrust_scale[0] == 0.4
    assert est.update(9.0, None) is est.update(10.0, None)   # cached: same object


def test_new_fault_kinds_reach_both_integrators(paper_vehicle, pinv, monkeypatch):
    # The modifiers of ThrusterCondition (jammed rotor; lost propeller: no thrust, no load;
    # doubled resistance) must act the same in the exact-ZOH plant and the solve_ivp plant.
    kinds = {
        "test-jam": {"jammed": True, "thrust_scale": 0.0},
        "test-lost-propeller": {"thrust_scale": 0.0, "torque_scale": 0.0},
        "test-resistance": {"resistance_scale": 2.0},
    }
    for name, mods in kinds.items():
        monkeypatch.setitem(FAULT_KINDS, name, FaultKind(
            name, "test", {}, modifiers=lambda o, mods=mods: dict(mods),
            belief=lambda o: (1.0, None)))
    faults = FaultSchedule((ThrusterFault(0, 1.02, "test-jam"),
                            ThrusterFault(2, 1.5, "test-lost-propeller"),
                            ThrusterFault(4, 2.0, "test-resistance")))
    path = WaypointPath([[0, 0, 0], [1, 1, 1]], speed=0.3)
    runs = [simulate(paper_vehicle, path, pinv, duration=4.0, faults=faults,
                     options=SimulationOptions(integrator=i, substeps=8))
            for i in ("zoh-exact", "solve_ivp")]
    assert_allclose(runs[0].eta, runs[1].eta, atol=1e-6)
    assert_allclose(runs[0].n, runs[1].n, atol=1e-4)
    assert_allclose(runs[0].energy[-1], runs[1].energy[-1], rtol=1e-5)
    r = runs[0]
    assert np.all(r.n[r.t >= 1.1, 0] == 0.0)                  # jammed rotor stands still
    assert np.all(r.thrust[r.t >= 1.5, 2] == 0.0)
    # Propeller lost: no load, so the rotor runs towards the no-load speed V / (2 pi Km),
    # above the loaded steady speed at the same voltage (10.55 vs 10.02 rps at 24 V).
    p = paper_vehicle.thruster_params
    V_end = r.voltage[-2, 2]
    assert abs(V_end) > 5.0
    assert abs(r.n[-1, 2]) > 1.01 * abs(steady_speed(V_end, p.take(2)))


# ---------------------------------------------------------------------------------------
# Bad input and divergence
# ---------------------------------------------------------------------------------------
def test_divergence_stops_with_the_time_and_the_state(paper_vehicle, pinv):
    # A surge damping of 1e5 N s/m on 439 kg gives lambda = -228 1/s: RK4 at 0.05 s is
    # unstable (|lambda h| = 11 > 2.8) and the state blows up within a few steps.
    lin = paper_vehicle.linear_damping.copy()
    lin[0] = -1e5
    stiff = dataclasses.replace(paper_vehicle, linear_damping=lin)
    path = WaypointPath([[0, 0, 0], [1, 0, 0]], speed=0.2)
    with pytest.raises(SimulationError, match=r"diverged at t = \d+\.\d+ s.*eta = .*nu = "):
        simulate(stiff, path, make_allocator("pinv", stiff), duration=20.0,
                 nu0=[0.1, 0, 0, 0, 0, 0])


def test_bad_arguments(paper_vehicle, pinv, paper_path):
    with pytest.raises(ParameterError, match="duration"):
        simulate(paper_vehicle, paper_path, pinv, duration=float("nan"))
    with pytest.raises(ParameterError, match="no thruster number 7"):
        simulate(paper_vehicle, paper_path, pinv, duration=10.0,
                 faults=FaultSchedule((ThrusterFault(6, 1.0),)))
    with pytest.raises(ParameterError, match="after the end"):
        simulate(paper_vehicle, paper_path, pinv, duration=10.0,
                 faults=FaultSchedule((ThrusterFault(1, 11.0),)))
    with pytest.raises(ParameterError, match="initial eta"):
        simulate(paper_vehicle, paper_path, pinv, duration=10.0, eta0=[0, 0, 0])
    with pytest.raises(ParameterError, match="effectiveness"):
        ThrusterFault(1, 1.0, "partial", {"effectiveness": 1.5})
    with pytest.raises(ParameterError, match="unknown"):
        ThrusterFault(1, 1.0, "melted")
    with pytest.raises(ParameterError, match="substeps"):
        SimulationOptions(substeps=0)
    with pytest.raises(ParameterError, match="integrator"):
        SimulationOptions(integrator="euler")


# ---------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------
def test_result_signals_metrics_and_files(short_runs, paper_vehicle, tmp_path):
    r = short_runs[2]
    K = len(r.t)
    for name, sig in SIGNALS.items():
        arr = getattr(r, name)
        assert arr.shape[0] == K, name
        if sig.per == "dof":
            assert arr.shape == (K, 6), name
        elif sig.per == "thruster":
            assert arr.shape == (K, 6), name
    assert_allclose(np.diff(r.t), 0.1, rtol=1e-9)
    assert np.all(np.abs(r.voltage) <= 24.0)
    # tau_allocated is B T_command; tau_delivered is B T (true).
    B = configuration_matrix(paper_vehicle.thrusters)
    assert_allclose(r.tau_delivered, r.thrust @ B.T, atol=1e-9)
    assert_allclose(r.tau_allocated, r.thrust_command @ B.T, atol=1e-9)
    m = r.metrics()
    for key in ("max_abs_error_m", "rms_error_m", "max_abs_heading_error_rad",
                "max_abs_pitch_error_rad", "saturated_time_s", "energy_J",
                "final_position_error_m", "wall_time_s", "real_time_factor"):
        assert key in m
    assert set(m["max_abs_error_m"]) == {"x", "y", "z"}
    # Saturation happened on whole control intervals: a multiple of 0.1 s.
    assert m["saturated_time_s"] > 0
    assert_allclose(m["saturated_time_s"] / 0.1, round(m["saturated_time_s"] / 0.1), atol=1e-9)
    assert m["energy_J"] == r.energy[-1] > 0

    files = r.save(tmp_path / "run")
    assert [f.name for f in files] == ["run.npz", "run.json"]
    back = SimulationResult.load(tmp_path / "run.json")
    for name in SIGNALS:
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    assert back.faults[0].thruster == "T4"
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["signals"]["n"]["unit"] == "rps"
    assert doc["signals"]["n"]["columns"] == ["T1", "T2", "T3", "T4", "T5", "T6"]
    assert doc["metrics"]["max_abs_error_m"] == pytest.approx(m["max_abs_error_m"])

    csv_path = r.to_csv(tmp_path / "run.csv")
    lines = csv_path.read_text().splitlines()
    header = lines[0].split(",")
    assert len(lines) == K + 1
    for col in ("t_s", "x_m", "psi_rad", "u_m_s", "n_T1_rps", "V_T4_V", "T_T2_N",
                "X_demand_N", "N_delivered_Nm", "energy_J", "allocation_status"):
        assert col in header
    assert len(set(header)) == len(header)
    row = dict(zip(header, lines[-1].split(","), strict=True))
    assert float(row["x_m"]) == pytest.approx(r.eta[-1, 0], rel=1e-8)


def test_load_rejects_foreign_files(tmp_path):
    (tmp_path / "x.json").write_text('{"format": "something-else"}')
    np.savez(tmp_path / "x.npz", t=np.zeros(2))
    with pytest.raises(ParameterError, match="not an auvctl simulation result"):
        SimulationResult.load(tmp_path / "x")
    with pytest.raises(ParameterError, match="no such file"):
        SimulationResult.load(tmp_path / "missing")


def test_typed_run_facts_round_trip_and_version_1_files_load(short_runs, paper_vehicle,
                                                             tmp_path):
    r = short_runs[2]
    # What the plots and the CLI read are fields, not metadata keys.
    assert r.vehicle == "paper-auv" and r.allocator == "pinv"
    assert r.thruster_names == ("T1", "T2", "T3", "T4", "T5", "T6")
    assert r.V_max.tolist() == [24.0] * 6  # paper Table 1: V_max = 24 V on every thruster
    assert r.thrust_max.shape == (6,) and np.all(r.thrust_max > 0)
    assert [(f.thruster, f.kind) for f in r.faults] == [
        (paper_vehicle.thruster_names[fl.thruster], fl.kind) for fl in SHORT_FAULTS.faults]
    assert_allclose(r.waypoints, SHORT_PATH.waypoints, rtol=0, atol=0)
    assert "faults" not in r.metadata and "allocator" not in r.metadata
    r.save(tmp_path / "run")
    back = SimulationResult.load(tmp_path / "run")
    assert back.run_info() == r.run_info()
    # A version-1 file kept the same facts in "metadata" under the old keys.
    doc = json.loads((tmp_path / "run.json").read_text())
    run = doc.pop("run")
    doc["version"] = 1
    doc["metadata"].update({
        "vehicle": run["vehicle"], "thruster_names": run["thruster_names"],
        "thrust_max_N": run["thrust_max"], "V_max_V": run["V_max"],
        "allocator": run["allocator"], "faults": run["faults"],
        "health_estimator": run["health_estimator"], "wall_time_s": run["wall_time_s"]})
    doc["metadata"]["path"]["waypoints_m"] = run["waypoints"]
    (tmp_path / "run.json").write_text(json.dumps(doc))
    old = SimulationResult.load(tmp_path / "run")
    assert old.run_info() == r.run_info()
    assert "faults" not in old.metadata


def test_progress_reports_add_up_to_the_duration(paper_vehicle, pinv):
    steps = []
    simulate(paper_vehicle, SHORT_PATH, pinv, duration=7.25, progress=steps.append)
    assert math.isclose(sum(steps), 7.25, rel_tol=1e-12)
    assert len(steps) > 10


def test_window_restarts_the_energy_and_keeps_the_rows(short_runs):
    r = short_runs[2]
    w = r.window(5.0, 10.0)
    assert w.t[0] == pytest.approx(5.0) and w.t[-1] == pytest.approx(10.0)
    assert w.energy[0] == 0.0
    assert_allclose(w.energy[-1], r.energy[100] - r.energy[50], rtol=1e-12)
    with pytest.raises(Exception, match="holds no sample"):
        r.window(50.0, 60.0)


def test_figures_are_labelled_and_mark_the_faults(short_runs):
    import matplotlib.pyplot as plt

    from auvctl.plotting.simulation import (
        error_comparison_plot,
        error_plot,
        path_plot,
        plan_plot,
        thrust_plot,
    )

    r = short_runs[2]
    ax = path_plot(r)
    assert ax.get_zlabel() == "z (down) [m]"
    lo, hi = ax.get_zlim()
    assert lo > hi                                   # depth drawn downwards
    fig = thrust_plot(r)
    panels = [a for a in fig.axes if a.get_visible()]
    # One panel per thruster; a faulty thruster's title names its fault.
    assert [a.get_title(loc="left").split(":")[0] for a in panels] == [
        "T1", "T2", "T3", "T4", "T5", "T6"]
    faulty = {f.thruster for f in r.faults}
    assert {a.get_title(loc="left").split(":")[0] for a in panels
            if "fault at" in a.get_title(loc="left")} == faulty
    assert all(a.get_ylabel().endswith("[N]") for a in panels)
    # One thrust scale for all panels (a failed thruster's panel is not blown up), and it
    # holds every thruster's largest delivered and commanded thrust.
    assert len({a.get_ylim() for a in panels}) == 1
    assert panels[0].get_ylim()[1] >= max(np.abs(r.thrust).max(), np.abs(r.thrust_command).max())
    # The commanded thrust is drawn over the delivered one (else it hides beneath it).
    for a in panels:
        by_label = {ln.get_label(): ln for ln in a.get_lines()}
        assert by_label["commanded"].get_zorder() > by_label["delivered"].get_zorder()
    # Two fault lines (3.03 s, 7.57 s) on every panel.
    for a in panels:
        xs = sorted(ln.get_xdata()[0] for ln in a.get_lines() if ln.get_gid() == "fault")
        assert_allclose(xs, [3.03, 7.57])
    # Plan view: one heading arrow per mark, pointing along the body x axis (north for
    # psi = 0, so (east, north) components (sin psi, cos psi)).
    ax_plan = plan_plot(r, n_marks=10)
    q = next(c for c in ax_plan.collections if c.__class__.__name__ == "Quiver")
    k = np.linspace(0, len(r.t) - 1, 10).round().astype(int)
    assert_allclose(q.U, np.sin(r.eta[k, 5]), atol=1e-12)
    assert_allclose(q.V, np.cos(r.eta[k, 5]), atol=1e-12)
    assert ax_plan.get_xlabel() == "y (east) [m]"
    fig2 = error_plot(r)
    assert sorted(a.get_ylabel().split(" ")[0] for a in fig2.axes) == sorted([
        "x", "y", "z", "roll", "pitch", "heading"])
    fig3 = error_comparison_plot({"a": r, "b": short_runs[8]})
    assert fig3.axes[0].get_legend() is not None
    plt.close("all")


def test_a_capped_vehicle_records_and_draws_the_bounds_the_allocator_used(tmp_path):
    """The result's bounds are the allocator's (the file's caps, both sides), not the
    symmetric thruster-model bound at V_max; the thrust figure draws both."""
    import matplotlib.pyplot as plt

    from auvctl.config import read_toml, resolve_file
    from auvctl.params import parse_vehicle
    from auvctl.plotting.simulation import thrust_plot

    data = read_toml(resolve_file("vehicles", "paper-auv"))
    for t in data["thrusters"]:
        # Both caps below the model's +-79.2 N at 24 V (paper Table 1), so they bind.
        t["thrust_min_N"], t["thrust_max_N"] = -20.0, 45.0
    vehicle = parse_vehicle(data, "paper-auv-capped.toml")
    r = simulate(vehicle, SHORT_PATH, make_allocator("pinv", vehicle), duration=12.0,
                 faults=SHORT_FAULTS)
    # Hand values: the caps themselves, exactly.
    assert r.thrust_min.tolist() == [-20.0] * 6 and r.thrust_max.tolist() == [45.0] * 6
    # The allocator kept every command within them (1e-9 N: round-off of the clip only),
    # and this mission reaches both (else the test would not show the figure's bounds).
    assert np.all(r.thrust_command >= -20.0 - 1e-9) and np.all(r.thrust_command <= 45.0 + 1e-9)
    assert r.thrust_command.min() < -19.9 and r.thrust_command.max() > 44.9
    r.save(tmp_path / "run")
    back = SimulationResult.load(tmp_path / "run")
    assert back.thrust_min.tolist() == [-20.0] * 6 and back.run_info() == r.run_info()
    fig = thrust_plot(r)
    panels = [a for a in fig.axes if a.get_visible()]
    for a in panels:
        dashed = sorted(float(ln.get_ydata()[0]) for ln in a.get_lines()
                        if ln.get_linestyle() == "--" and ln.get_gid() != "fault")
        assert dashed == [-20.0, 45.0]
    plt.close("all")
    # A result without a lower bound (an older file) reads it as the symmetric one.
    old = dataclasses.replace(r, thrust_min=np.zeros(0))
    assert old.thrust_min.tolist() == [-45.0] * 6
    with pytest.raises(Exception, match="thrust_min <= 0 <= thrust_max"):
        dataclasses.replace(r, thrust_min=np.full(6, 1.0))
