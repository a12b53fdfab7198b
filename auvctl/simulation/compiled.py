"""The compiled closed loop: the plant, the log and the linear allocation in Numba code.

:func:`loop_compiled` (``integrator="zoh-exact"``, the default) runs the plant, the log and,
where they are compiled, the controller and the allocation in
:mod:`auvctl.simulation.kernel`, calling any Python estimator, guidance, controller and
allocator between compiled control intervals.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..allocation import AllocationSetup
from ..controller import ControllerGains, PaperController
from ..exceptions import AllocationError, SimulationError
from ..health import OracleHealthEstimator, ThrusterMeasurement
from . import kernel, kernel_layout
from .plant import Plant, Run, check_state, six_floats, state_text, stop_reason

__all__ = ["loop_compiled"]


def _plant_row(plant: Plant) -> NDArray:
    return kernel_layout.plant_row(
        a=plant.a, b=plant.b, c=plant.c, jammed=plant.jammed, thrust_gain=plant.thrust_gain,
        Km2pi=plant.k_emf, Ra=plant.Ra, thrust_scale=plant.condition.thrust_scale,
        I_max=plant.I_max, c_neg=plant.c_neg, thrust_gain_neg=plant.thrust_gain_neg,
        thrust3=plant.thrust3, thrust3_neg=plant.thrust3_neg)


def _allocation_data(setup: AllocationSetup) -> NDArray:
    inv_e_Tnn, inv_neg, r_pos, r_neg, k1, k2, k2_neg, V_cap = setup.voltage_map_directional()
    return kernel_layout.allocation_data(
        lb=setup.lb, ub=setup.ub, inv_e_Tnn=inv_e_Tnn, k1=k1, k2=k2, V_cap=V_cap,
        inv_e_Tnn_neg=inv_neg, r_pos=r_pos, r_neg=r_neg, k2_neg=k2_neg)


def loop_compiled(run: Run, y: list[float], n: NDArray
                  ) -> tuple[dict, NDArray, tuple[int, str] | None]:
    """The closed loop in compiled code (:mod:`auvctl.simulation.kernel`).

    The plant and the log always run compiled. On a precomputed
    :class:`~auvctl.guidance.WaypointPath` reference with the oracle's health estimate,
    the paper's controller (:class:`~auvctl.controller.PaperController`), a static state
    feedback (``feedback_gain()``: the reconfigurable LQR, its gain taken anew at each
    declared health change) or a state-space controller (``compiled_form()``:
    :class:`~auvctl.linear.adapters.LTIController`, its discrete update) and a linear allocator
    (:meth:`~auvctl.allocation.Allocator.linear_form`) or the bounded least-squares QP
    (``qp_form()``: ``fast-qp``, solved by :mod:`auvctl.allocation.box_qp`) or the
    prioritised QP (``priority_form()``: ``prioritized-qp``, solved by
    :mod:`auvctl.allocation.priority_qp`) run compiled,
    one call per stretch of constant estimate (cut about 200 times for the progress
    report); an instant the QP solver gives up on is allocated from Python. Otherwise the
    estimator, guidance, controller and allocator that are Python objects are called from
    Python once per control instant, between compiled control intervals (every guidance
    but the precomputed path, e.g. ``paper-case2-ftc``'s fault-aware guidance, runs so).
    Only the thrusts and voltages are taken from the allocation in the loop; the achieved
    force, residual, saturation flags and status are computed afterwards, per health
    state, for the whole run at once.

    Parameters
    ----------
    run : Run
        Models, time grid and plants.
    y : list of float
        Initial ``[eta, nu]`` [m, rad, m/s, rad/s].
    n : (m,) ndarray
        Initial rotor speeds [rps].

    Returns
    -------
    record, statuses, stopped
        As :func:`loop_reference`.

    Raises
    ------
    SimulationError
        If the run diverges (the compiled guards, then :func:`check_state` for the message).
    AllocationError
        If no thruster can be allocated at the first instant.
    """
    vehicle, model, t_grid, options = run.vehicle, run.model, run.t_grid, run.options
    m = vehicle.n_thrusters
    K = len(t_grid) - 1
    vp = model.constants(run.current)
    Bm = np.ascontiguousarray(model.B, dtype=float)
    plant = np.ascontiguousarray(np.stack([_plant_row(p) for p in run.plants]))
    starts = np.asarray(run.epoch_starts, dtype=float)
    # The paper's controller on the precomputed reference runs compiled; any other controller
    # or guidance is asked from Python at each instant (then so is the allocator).
    paper = run.time_only and type(run.controller) is PaperController
    # A static state feedback (the reconfigurable LQR) runs compiled too, with its gain of
    # each declared health state (auvctl.controller.state_feedback_law).
    feedback_gain = None if paper or not run.time_only else getattr(
        run.controller, "feedback_gain", None)
    # A state-space controller (auvctl.linear.adapters.LTIController) runs compiled too, as
    # its discrete update (auvctl.controller.lti_law), when it has one for these intervals.
    lti_form = None if paper or feedback_gain is not None or not run.time_only else getattr(
        run.controller, "compiled_form", None)
    ctrl = lti_form(np.diff(t_grid)) if lti_form is not None else None
    g = run.controller.gains if paper else ControllerGains()
    gains = g.vector()
    limits = np.array([options.max_speed, options.max_rate, options.max_pitch])
    eta_ref = run.eta_ref  # (K + 1, 6) float, C order; filled here for a Python guidance
    t_grid = np.ascontiguousarray(t_grid, dtype=float)
    cols = kernel_layout.log_columns(m)
    log = np.zeros((K + 1, max(c.stop for c in cols.values())))
    state = np.zeros(12 + m + 2)
    state[:12] = y
    state[12:12 + m] = n
    no_gain, zeros = np.zeros((m, 6)), np.zeros(m)
    no_data = np.zeros((kernel_layout.ALLOC_FIELDS, m))
    flags = kernel.FLAG_PAPER_CONTROLLER if paper else 0

    no_qp = np.zeros((m + 4, m))
    K_fb = np.zeros((6, 12)) if ctrl is None else ctrl

    def advance(k0: int, k1: int, fl: int, V: NDArray, T: NDArray, G: NDArray,
                data: NDArray, qp: NDArray = no_qp) -> int:
        """Run instants ``[k0, k1)``; return -1, or the instant where the QP solver gave
        up (left for Python to allocate)."""
        code = kernel.run_intervals(k0, k1, fl, state, V, T, G, data, t_grid, eta_ref, gains,
                                    run.h, options.substeps, starts, plant, Bm, vp, limits,
                                    log, qp, K_fb)
        if code == kernel.QP_STOPPED:
            return int(state[-1])
        if code:
            t_bad = float(state[-1])
            check_state(state[:12].tolist(), state[12:12 + m], t_bad, options)
            raise SimulationError(f"simulation diverged at t = {t_bad:.4f} s; state "
                                  f"{state_text(state[:12], state[12:12 + m])}")
        return -1

    advance(0, 0, flags | kernel.FLAG_START, zeros, zeros, no_gain, no_data)
    report_every = max(1, K // 200)
    reported = [float(t_grid[0])]

    def report(k_next: int) -> None:
        if run.progress is not None:
            t = float(t_grid[min(k_next, K)])
            run.progress(t - reported[0])
            reported[0] = t

    solve_time = np.full(K + 1, np.nan)
    stopped: tuple[int, str] | None = None  # (first instant not run, why)
    preset: dict[int, str] = {}
    spans: list[tuple[int, int, AllocationSetup]] = []  # rows [a, b) allocated with a setup
    linear_form = getattr(run.allocator, "linear_form", None)  # duck-typed allocators lack it
    qp_form = getattr(run.allocator, "qp_form", None)
    priority_form = getattr(run.allocator, "priority_form", None)
    compiled = ((paper or feedback_gain is not None or ctrl is not None)
                and isinstance(run.estimator, OracleHealthEstimator))
    form = linear_form() if linear_form is not None and compiled else None
    use_prio = (form is None and compiled and priority_form is not None
                and priority_form() is not None)
    use_qp = (form is None and not use_prio and compiled and qp_form is not None
              and qp_form() is not None)
    c_tau = cols["tau_demand"]
    if form is not None or use_qp or use_prio:
        fl = flags | (kernel.FLAG_ALLOCATE_QP if use_qp else kernel.FLAG_ALLOCATE_PRIORITY
                      if use_prio else kernel.FLAG_ALLOCATE_SCALE
                      if form[1] else kernel.FLAG_ALLOCATE_CLIP)
        if feedback_gain is not None:
            fl |= kernel.FLAG_STATE_FEEDBACK
        if ctrl is not None:
            fl |= kernel.FLAG_LTI_CONTROLLER
        told = None  # the health the state feedback was last redesigned for
        cuts = {0, K + 1} | set(range(report_every, K + 1, report_every))
        cuts |= {int(np.searchsorted(t_grid, tc, side="left"))
                 for tc in run.estimator.change_times() if t_grid[0] < tc <= t_grid[-1]}
        edges = sorted(cuts)
        for k0, k1 in zip(edges[:-1], edges[1:], strict=True):
            health = run.estimator.update(float(t_grid[k0]), None)
            try:
                setup = run.allocator.setup(health)
            except AllocationError as exc:  # every thruster lost: keep the run up to here
                if k0 == 0:
                    raise
                stopped = (k0, stop_reason(float(t_grid[k0]), exc))
                break
            if feedback_gain is not None:  # redesigned at each declared health change
                if told is None or health != told:
                    run.controller.reconfigure(float(t_grid[k0]), health)
                    told = health
                K_fb[:] = feedback_gain()
            data = _allocation_data(setup)
            if use_qp:
                G, qp = qp_form(health)
            elif use_prio:
                G, qp = no_gain, priority_form(health)
            else:
                G, qp = np.ascontiguousarray(linear_form(health)[0], dtype=float), no_qp
            k = advance(k0, k1, fl, zeros, zeros, G, data, qp)
            while k >= 0:  # the QP solver gave up at k: Python's allocator, then on
                alloc = run.allocator.allocate(log[k, c_tau], health)
                solve_time[k] = alloc.solve_time_s
                if alloc.preset_status is not None:
                    preset[k] = alloc.preset_status
                advance(k, k + 1, flags | kernel.FLAG_VOLTAGE_FROM_THRUST, zeros,
                        alloc.thrust, no_gain, data)
                k = advance(k + 1, k1, fl, zeros, zeros, G, data, qp) if k + 1 < k1 else -1
            spans.append((k0, k1, setup))
            if k1 % report_every == 0 or k1 == K + 1:
                report(k1)
        if ctrl is not None:  # the controller's state as its force() would have left it
            last = int(ctrl[0, 2])
            if last >= 0:
                run.controller.take_compiled_state(ctrl, float(t_grid[last]))
    else:
        c_n, c_meas, c_V = cols["n"], cols["measured_current"], cols["voltage"]
        oracle = isinstance(run.estimator, OracleHealthEstimator)
        reconfigure = getattr(run.controller, "reconfigure", None)
        believed = None  # the health the controller was last told of
        T_prev = zeros
        setups: list[AllocationSetup] = []
        data_of: dict[int, NDArray] = {}  # voltage map per setup (id -> alloc rows)
        fl = flags | kernel.FLAG_VOLTAGE_FROM_THRUST
        for k in range(K + 1):
            t = float(t_grid[k])
            meas = None if oracle else ThrusterMeasurement(
                t=t, n=log[k, c_n].copy(), V=log[k - 1, c_V].copy() if k else zeros,
                current=log[k, c_meas].copy(), thrust_command=T_prev)
            health = run.estimator.update(t, meas)
            if reconfigure is not None and (believed is None or health != believed):
                reconfigure(t, health)
                believed = health
            if not paper:
                eta, nu = log[k, cols["eta"]].copy(), log[k, cols["nu"]].copy()
                if not run.time_only:
                    eta_ref[k] = six_floats(run.guidance.reference(t, eta, nu, health),
                                            "guidance", t)
                log[k, c_tau] = six_floats(run.controller.force(t, eta, nu, eta_ref[k]),
                                           "controller", t)
            try:
                alloc = run.allocator.allocate(log[k, c_tau], health)
            except AllocationError as exc:  # every thruster lost: keep the run up to here
                if k == 0:
                    raise
                stopped = (k, stop_reason(t, exc))
                break
            setup = alloc.setup
            data = data_of.get(id(setup))
            if data is None:
                data = data_of[id(setup)] = _allocation_data(setup)
            solve_time[k] = alloc.solve_time_s
            if alloc.preset_status is not None:
                preset[k] = alloc.preset_status
            setups.append(setup)
            T_prev = alloc.thrust
            advance(k, k + 1, fl, zeros, T_prev, no_gain, data)
            if (k + 1) % report_every == 0:
                report(k + 1)
        start = 0
        for k in range(1, len(setups) + 1):
            if k == len(setups) or setups[k] is not setups[start]:
                spans.append((start, k, setups[start]))
                start = k
    if run.progress is not None and reported[0] < t_grid[-1]:
        report(K)

    if stopped is not None:  # only the instants before the stop were logged
        K = stopped[0] - 1
        log, solve_time = log[:K + 1], solve_time[:K + 1]
    rec = {name: np.ascontiguousarray(log[:, cols[name]]) for name in (
        "eta", "nu", "n", "voltage", "armature_current", "thrust", "thrust_command",
        "tau_demand", "tau_delivered", "thrust_scale")}
    rec["energy"] = np.ascontiguousarray(log[:, cols["energy"]][:, 0])
    rec["solve_time"] = solve_time
    rec["tau_allocated"] = rec["thrust_command"] @ Bm.T
    rec["allocation_residual"] = rec["tau_allocated"] - rec["tau_demand"]
    rec["saturated"] = np.empty((K + 1, m), dtype=bool)
    rec["effectiveness_estimate"] = np.empty((K + 1, m))
    statuses = np.empty(K + 1, dtype="<U10")
    for k0, k1, setup in spans:
        rows = slice(k0, k1)
        rec["saturated"][rows] = setup.at_bound(rec["thrust_command"][rows])
        rec["effectiveness_estimate"][rows] = setup.health.effectiveness
        statuses[rows] = setup.statuses(rec["tau_demand"][rows],
                                        rec["allocation_residual"][rows])
    for k, st in preset.items():
        if k <= K:
            statuses[k] = st
    return rec, statuses, stopped
