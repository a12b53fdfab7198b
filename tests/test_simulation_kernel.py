"""The compiled closed loop of :mod:`auvctl.simulation.kernel`, piece by piece.

The model functions it calls are the library's own (each tested against an independent form
of its equation in tests/test_rotor.py, tests/test_vehicle.py and tests/test_controller.py);
here the kernel's own work is checked against the same steps written in numpy in this file:
the RK4 stepping with the thrust at each stage time and Simpson's rule for the energy, the
split of an interval where the plant changes, the open-loop series split at a fault, and
the compiled linear allocation against the allocators' Python code. The same operations in
the same order agree to round-off: 1e-12 relative (with a 1e-12 absolute floor for values
that are zero) is three orders of magnitude above the 1e-15 of one double operation and
leaves room for the few hundred operations of an RK4 step, and a bookkeeping difference (a
stage at the wrong time, a piece too many) shows as 1e-3 or more.

It also checks that the kernel's file records the sources it compiles in (Numba's cache).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvctl.allocation import make_allocator
from auvctl.faults import ThrusterCondition
from auvctl.health import ThrusterHealth
from auvctl.simulation import kernel as kern
from auvctl.simulation import kernel_layout
from auvctl.simulation.plant import Plant
from auvctl.thruster import rotor_speed_zoh
from auvctl.vehicle import VehicleModel

RTOL = ATOL = 1e-12  # see the module docstring


def _python_piece(model, current, pl, y, n0, V, dt, steps):
    """The plant over one piece in numpy, as the Python loop computed it before the kernel:
    exact rotors at the RK4 stage times (rotor_speed_zoh), RK4 on VehicleModel.rhs with the
    thrust of each stage time, Simpson's rule for the energy."""
    h = dt / steps
    nodes = np.arange(2 * steps + 1) * (0.5 * h)
    n_nodes = rotor_speed_zoh(n0, V, nodes, pl.a, pl.b, pl.c)
    n_nodes[pl.jammed] = 0.0
    taus = (model.B @ pl.thrust(n_nodes)).T
    P = np.sum(V[:, None] * pl.current(n_nodes, V), axis=0)
    energy = float(h / 6.0 * np.sum(P[0:-1:2] + 4.0 * P[1::2] + P[2::2]))
    cur = current if any(current) else None

    def f(x, tau):
        return model.rhs(0.0, x, tau, cur)

    y = np.array(y, dtype=float)
    for j in range(steps):
        t0, tm, t1 = taus[2 * j], taus[2 * j + 1], taus[2 * j + 2]
        k1 = f(y, t0)
        k2 = f(y + 0.5 * h * k1, tm)
        k3 = f(y + 0.5 * h * k2, tm)
        k4 = f(y + h * k3, t1)
        y = y + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
    return y, n_nodes[:, -1].copy(), energy


def _vp(model: VehicleModel, current=(0.0, 0.0, 0.0)) -> np.ndarray:
    return model.constants(np.asarray(current, float))


def _plant_row(pl: Plant) -> np.ndarray:
    return kernel_layout.plant_row(
        a=pl.a, b=pl.b, c=pl.c, jammed=pl.jammed, thrust_gain=pl.thrust_gain, Km2pi=pl.k_emf,
        Ra=pl.Ra, thrust_scale=pl.condition.thrust_scale, I_max=pl.I_max)


def _conditions(m: int) -> dict[str, ThrusterCondition]:
    nominal = ThrusterCondition.nominal(m)
    return {
        "nominal": nominal,
        # a lost propeller (c = 0), a jam, a fouled propeller and a resistive fault at once
        "mixed": ThrusterCondition(
            thrust_scale=np.array([0.0, 1.0, 1.0, 0.5, 1.0, 1.0])[:m],
            torque_scale=np.array([0.0, 1.0, 3.0, 1.0, 1.0, 1.0])[:m],
            resistance_scale=np.array([1.0, 1.0, 1.0, 1.0, 4.0, 1.0])[:m],
            jammed=np.array([False, True, False, False, False, False])[:m]),
    }


# ---------------------------------------------------------------------------------------
# Linear allocation
# ---------------------------------------------------------------------------------------
def _health_states(vehicle):
    h = ThrusterHealth.healthy(vehicle)
    return [h, h.with_failed([3]), h.with_failed([0, 3]),
            h.with_fault(1, effectiveness=0.4).with_fault(4, effectiveness=1.0, V_limit=12.0)]


@pytest.mark.parametrize("method,key,scale", [("pinv", "P", False),
                                              ("pinv-scaled", "P", True),
                                              ("closed-form", "K", False)])
def test_linear_allocation_equals_the_allocator(paper_vehicle, method, key, scale):
    alloc = make_allocator(method, paper_vehicle)
    rng = np.random.default_rng(6)
    T = np.empty(6)
    V = np.empty(6)
    for health in _health_states(paper_vehicle):
        s = alloc.setup(health)
        inv_e_Tnn, k1, k2, V_cap = s.voltage_map()
        data = kernel_layout.allocation_data(lb=s.lb, ub=s.ub, inv_e_Tnn=inv_e_Tnn, k1=k1,
                                             k2=k2, V_cap=V_cap)
        G = s.data[key]
        # Demands from inside the bounds to ten times beyond them (clipping, scaling).
        for tau in rng.normal(size=(40, 6)) * np.geomspace(5, 500, 40)[:, None]:
            ref = alloc.allocate(tau, health)
            kern.linear_allocation(tau, G, data, scale, T, V)
            assert_allclose(T, ref.thrust, rtol=RTOL, atol=ATOL)
            assert_allclose(V, ref.voltage, rtol=RTOL, atol=ATOL)


# ---------------------------------------------------------------------------------------
# Plant over a piece and an interval
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("cond", ["nominal", "mixed"])
@pytest.mark.parametrize("steps", [1, 2, 5])
def test_piece_equals_the_python_piece(paper_vehicle, paper_model, cond, steps):
    pl = Plant(paper_vehicle, _conditions(6)[cond])
    vp = _vp(paper_model, (0.1, -0.05, 0.0))
    plant = _plant_row(pl)[None]
    Bm = np.ascontiguousarray(paper_model.B)
    rng = np.random.default_rng(steps)
    for _ in range(10):
        y0 = np.concatenate([rng.normal(size=3), rng.uniform(-0.3, 0.3, 3),
                             rng.normal(size=6) * 0.2])
        n0 = np.where(pl.jammed, 0.0, rng.uniform(-15, 15, 6))
        V = rng.uniform(-24, 24, 6)  # reverses some rotors inside the piece
        y_ref, n_ref, e_ref = _python_piece(paper_model, (0.1, -0.05, 0.0), pl, y0, n0, V,
                                            0.1, steps)
        y, n = y0.copy(), n0.copy()
        energy = kern.advance_piece(y, n, V, 0.1, steps, plant, 0, Bm, vp)
        assert_allclose(y, y_ref, rtol=RTOL, atol=ATOL)
        assert_allclose(n, n_ref, rtol=RTOL, atol=ATOL)
        assert_allclose(energy, e_ref, rtol=RTOL)


def test_interval_splits_at_plant_changes_like_the_python_loop(paper_vehicle, paper_model):
    # Two changes inside one 0.1 s interval (at 0.023 s and 0.061 s), the second jams T2:
    # the interval is three pieces of 1, 1 and 1 RK4 steps (ceil(2 * 0.023 / 0.1) ...).
    conds = _conditions(6)
    plants = [Plant(paper_vehicle, conds["nominal"]),
              Plant(paper_vehicle, conds["nominal"].with_modifiers(3, {"thrust_scale": 0.0})),
              Plant(paper_vehicle, conds["mixed"])]
    starts = np.array([0.0, 0.023, 0.061])
    table = np.stack([_plant_row(p) for p in plants])
    vp = _vp(paper_model)
    Bm = np.ascontiguousarray(paper_model.B)
    y0 = np.array([0.1, -0.2, 0.3, 0.01, -0.02, 0.5, 0.2, 0.05, -0.05, 0.01, 0.02, -0.03])
    n0 = np.array([10.0, -8.0, 5.0, 12.0, -3.0, 0.0])
    V = np.array([-24.0, 24.0, 10.0, -5.0, 24.0, -24.0])
    h, substeps = 0.1, 2
    # Python: the loop auvctl.simulation.simulate ran before the kernel, piece by piece.
    y_ref, n_ref, e_ref = y0.copy(), n0.copy(), 0.0
    cuts = [0.0, 0.023, 0.061, 0.1]
    for i, (t_a, t_b) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
        pl = plants[i]
        n_ref = np.where(pl.jammed, 0.0, n_ref)
        steps = max(1, math.ceil(substeps * (t_b - t_a) / h - 1e-9))
        y_ref, n_ref, de = _python_piece(paper_model, (0.0, 0.0, 0.0), pl, y_ref, n_ref, V,
                                         t_b - t_a, steps)
        e_ref += de
    y, n = y0.copy(), n0.copy()
    energy = kern.advance_interval(y, n, V, 0.0, 0.1, h, substeps, starts, table, Bm, vp)
    assert_allclose(y, y_ref, rtol=RTOL, atol=ATOL)
    assert_allclose(n, n_ref, rtol=RTOL, atol=ATOL)
    assert_allclose(energy, e_ref, rtol=RTOL)
    assert n[1] == 0.0  # jammed at 0.061 s: the rotor stops at once and stays at rest


# ---------------------------------------------------------------------------------------
# The loop: compiled allocation against the allocator called from Python
# ---------------------------------------------------------------------------------------
class _PassThrough:
    """The oracle's estimate, but not recognisable as the oracle: the loop then calls the
    allocator from Python at every control instant."""

    def __init__(self, schedule):
        from auvctl.health import OracleHealthEstimator

        self.inner = OracleHealthEstimator(schedule)
        self.measurements = 0

    def reset(self, vehicle, t0):
        return self.inner.reset(vehicle, t0)

    def update(self, t, measurement):
        self.measurements += measurement is not None
        return self.inner.update(t, measurement)


@pytest.mark.parametrize("method", ["pinv", "pinv-scaled", "closed-form"])
def test_compiled_allocation_gives_the_run_of_the_python_allocation(paper_vehicle, method):
    from auvctl.faults import FaultSchedule, ThrusterFault
    from auvctl.guidance import WaypointPath
    from auvctl.simulation import simulate

    # The short aggressive mission of tests/test_simulation.py: thrusters saturate and
    # reverse, faults fall inside control intervals, one detected 0.42 s late.
    path = WaypointPath([[0, 0, 0], [0, 0, 1], [-1, 0, 1], [0, 1, 1]], speed=0.3)
    faults = FaultSchedule((ThrusterFault(3, 3.03), ThrusterFault(0, 7.57, detection_delay=0.42)))
    alloc = make_allocator(method, paper_vehicle)
    fast = simulate(paper_vehicle, path, alloc, duration=12.0, faults=faults)
    est = _PassThrough(faults)
    slow = simulate(paper_vehicle, path, alloc, duration=12.0, faults=faults,
                    health_estimator=est)
    assert est.measurements == len(slow.t)  # the Python path measured every instant
    for name in ("eta", "nu", "n", "voltage", "thrust_command", "tau_allocated",
                 "allocation_residual", "energy", "effectiveness_estimate"):
        assert_allclose(getattr(fast, name), getattr(slow, name), rtol=RTOL, atol=ATOL,
                        err_msg=name)
    assert np.array_equal(fast.saturated, slow.saturated)
    assert np.array_equal(fast.allocation_status, slow.allocation_status)
    assert {"ok", "saturated"} <= set(fast.allocation_status.tolist())
    # Only the Python path times each allocation.
    assert np.all(np.isnan(fast.solve_time)) and np.all(slow.solve_time > 0)


def test_batch_statuses_equal_the_classification(paper_vehicle):
    # Demands from small to far beyond the bounds, for full rank (healthy), rank 5 with a
    # lost roll row (the paper's vehicle always), and two failed horizontal thrusters.
    alloc = make_allocator("pinv", paper_vehicle)
    rng = np.random.default_rng(11)
    taus = rng.normal(size=(300, 6)) * np.geomspace(1, 1000, 300)[:, None]
    taus[::3, 3] = 0.0  # no roll demand: these can be "ok" or "saturated"
    seen = set()
    for health in _health_states(paper_vehicle):
        s = alloc.setup(health)
        res = alloc.allocate_batch(taus, health)
        got = s.statuses(taus, res.residual)
        ref = [s.classify(t, r, sat)[0] for t, r, sat in zip(taus, res.residual, res.saturated,
                                                             strict=True)]
        assert got.tolist() == ref
        seen |= set(ref)
    assert seen == {"ok", "saturated", "dof_lost"}


def _python_thruster_series(plant, V, dt, duration, fault, t_fault):
    """The open-loop series as auvctl.thruster_runs.simulate_thrusters computed it in Python
    (rotor_step per interval, split at the fault)."""
    from auvctl.faults import condition_for
    from auvctl.thruster import armature_current, rotor_step

    N = int(round(duration / dt)) + 1
    m = V.shape[1]
    t = np.arange(N) * dt
    nominal = ThrusterCondition.nominal(m)
    faulty = condition_for(m, {j: fault for j in range(m)}) if fault else nominal
    n = np.zeros((N, m))
    cur = np.zeros((N, m))
    for k in range(1, N):
        t0, t1 = t[k - 1], t[k]
        x = n[k - 1]
        pieces = [(t0, t1, nominal if t_fault is None or t0 < t_fault - 1e-12 else faulty)]
        if fault and t_fault is not None and t0 < t_fault < t1 - 1e-12:
            pieces = [(t0, t_fault, nominal), (t_fault, t1, faulty)]
        elif fault and t_fault is not None and t0 >= t_fault - 1e-12:
            pieces = [(t0, t1, faulty)]
        for a_, b_, cond in pieces:
            x = rotor_step(x, V[k], cond.rotor_coefficients(plant), b_ - a_,
                           jammed=cond.jammed, max_step=0.0025)
        n[k] = x
        cur[k] = armature_current(x, V[k], pieces[-1][2].resistance_params(plant))
    cur[0] = armature_current(n[0], V[0], nominal.resistance_params(plant))
    return n, cur


@pytest.mark.parametrize("fault,t_fault", [(None, None), (("jammed", {}), 0.4037),
                                           (("fouled", {"effectiveness": 0.7, "torque_scale": 3.0}), 0.4),
                                           (("lost_propeller", {}), 0.0)])
def test_open_loop_thruster_series_equals_the_python_loop(paper_vehicle, fault, t_fault):
    from auvctl.thruster_runs import simulate_thrusters

    rng = np.random.default_rng(12)
    plant = paper_vehicle.thruster_params
    dt, duration = 0.01, 1.0  # a mid-interval fault at 0.4037 s, one on a sample at 0.4 s
    V = rng.uniform(-24, 24, (101, 6))
    run = simulate_thrusters(plant, V, dt, duration, fault=fault, t_fault=t_fault)
    n_ref, cur_ref = _python_thruster_series(plant, V, dt, duration, fault, t_fault)
    assert_allclose(run.n, n_ref, rtol=RTOL, atol=ATOL)
    assert_allclose(run.current, cur_ref, rtol=RTOL, atol=ATOL)


def test_the_cached_functions_record_the_sources_they_compile_in():
    # Numba checks a cached function against its own file only: a hash in each file whose
    # compiled functions call those of other files makes every change of those a change of
    # this file too (recompiled). The kernel compiles in the rotor, vehicle, controller and
    # (through them) kinematics; the vehicle's right-hand side and the controller's law
    # compile in kinematics.
    from pathlib import Path

    import auvctl
    from auvctl import controller, vehicle
    from auvctl._jit import source_digest

    root = Path(auvctl.__file__).parent
    records = [("auvctl/simulation/kernel.py", "PRIMITIVES_SHA256", kern.PRIMITIVES_SHA256,
                kern.MODEL_SOURCES),
               ("auvctl/vehicle.py", "KINEMATICS_SHA256", vehicle.KINEMATICS_SHA256,
                ("kinematics.py",)),
               ("auvctl/controller.py", "KINEMATICS_SHA256", controller.KINEMATICS_SHA256,
                ("kinematics.py",))]
    for where, name, value, sources in records:
        digest = source_digest(*(root / src for src in sources))
        assert value == digest, (
            f"{', '.join(sources)} changed: set {name} in {where} to {digest!r} (so that "
            "Numba recompiles what it compiled in); update vehicle.py and controller.py "
            "before the kernel, whose hash covers them")
