"""The compiled closed loop: the plant and the log over consecutive control intervals.

This module holds the numeric core of :func:`auvctl.simulation.simulate`'s default
integrator (``"zoh-exact"``), compiled with Numba (:func:`auvctl._jit.jit`: compiled once
per install, then loaded from the cache), built on the compiled model functions themselves:
the rotor of :mod:`auvctl.rotor`, the vehicle's right-hand side of :mod:`auvctl.vehicle`,
the paper's law, the state feedback and the state-space controller of
:mod:`auvctl.controller` (so every equation the loop evaluates is the
one the Python API evaluates). Python calls it through :func:`run_intervals`:

- :func:`linear_allocation` -- ``T = G tau`` scaled or clipped to the bounds, and the
  voltage map (the pseudo-inverse and closed-form allocators of :mod:`auvctl.allocation`);
  the bounded least-squares QP (``fast-qp``) is :func:`auvctl.allocation.box_qp.qp_thrusts`,
  the prioritised QP (``prioritized-qp``)
  :func:`auvctl.allocation.priority_qp.prioritized_thrusts`;

- :func:`advance_piece` -- RK4 on the vehicle with the thrust taken at each stage time
  from the exact rotor solution, and the electrical energy by Simpson's rule;
- :func:`advance_interval` -- one control interval, split where the true condition of
  the thrusters changes;
- :func:`run_intervals` -- the closed loop over consecutive control intervals, logging
  into preallocated arrays and checking for divergence. Python calls it once per control
  interval when the allocator or controller is Python code, and once per stretch of
  constant health estimate when both are compiled.

``python -m auvctl.simulation.kernel`` compiles the loop into Numba's cache
(:func:`warm_up`). Numba checks a cached function against its own file only, so a loop
cached from this file would keep the old model after a change of a model module alone.
:data:`PRIMITIVES_SHA256` ties them: it is the hash of the sources of every module whose
compiled functions the loop compiles in (:data:`MODEL_SOURCES`), a test fails until it is
updated, and updating it changes this file, which makes Numba compile the loop again.

Data layout
-----------
The plant in each epoch of constant true condition is one row of ``plant``
(``(n_epochs, PLANT_FIELDS, m)``, fields ``P_A ... P_IMAX``); the vehicle's constants are
the flat vector ``vp`` (:func:`auvctl.vehicle.vehicle_vector`); the allocation data of one
health state are the rows ``A_*`` of ``alloc`` (:func:`allocation_data`); the log is one
``(K + 1, columns)`` array whose column blocks :func:`log_columns` names. Everything is
float64; thrusters are 0-based.

References
----------
Rauber et al., Eqs. 10-13, 18-20; Fossen 2021, sections 2.2, 3.3, 4.1, 10.3.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit, jit_inline
from ..allocation.box_qp import QP_FAILED, qp_thrusts
from ..allocation.priority_qp import PRIORITY_FAILED, prioritized_thrusts
from ..controller import LAW_OUTPUTS, lti_law, paper_law, state_feedback_law, tracking_error
from ..rotor import (
    armature_current_coef,
    directional_law,
    driver_voltage_coef,
    rotor_speed_dir,
    rotor_speed_grid,
    rotor_speed_limited,
    thrust_voltage_dir_coef,
    thrust_voltages,
    thrust_voltages_dir,
)
from ..vehicle import VP_M, VP_MINV, VP_SIZE, vehicle_rhs
from .kernel_layout import (  # the P_*/A_* indices are compiled in as constants
    A_INV_E_TNN,
    A_INV_E_TNN_NEG,
    A_INV_UB,
    A_K1,
    A_K2,
    A_K2_NEG,
    A_LB,
    A_R_NEG,
    A_R_POS,
    A_UB,
    A_VCAP,
    P_A,
    P_B,
    P_C,
    P_C_NEG,
    P_IMAX,
    P_JAM,
    P_KM2PI,
    P_RA,
    P_SCALE,
    P_T3_NEG,
    P_T3_POS,
    P_TGAIN,
    P_TGAIN_NEG,
    allocation_data,
    log_columns,
    plant_row,
)

#: The model modules whose compiled functions the loop below compiles in (directly or
#: through each other), relative to the package root.
MODEL_SOURCES = ("kinematics.py", "rotor.py", "vehicle.py", "controller.py",
                 "allocation/box_qp.py", "allocation/priority_qp.py",
                 "simulation/kernel_layout.py")

#: SHA-256 of the sources of :data:`MODEL_SOURCES` (:func:`auvctl._jit.source_digest`),
#: which the loop below compiles in (see the module docstring);
#: ``tests/test_simulation_kernel.py`` says when it no longer matches.
PRIMITIVES_SHA256 = "21ee7ea4bc4da8c95bbe8cd2a312c78b0073b5ec6aab14f3b42ced132ed114f8"

__all__ = [
    "PRIMITIVES_SHA256",
    "MODEL_SOURCES",
    "linear_allocation",
    "advance_piece",
    "advance_interval",
    "run_intervals",
    "warm_up",
]

# -- run flags ------------------------------------------------------------------------------
#: The controller is the paper's (compute tau_d in the kernel) ...
FLAG_PAPER_CONTROLLER = 1
#: ... and the allocator is linear with clipping (``T = clip(G tau)``) ...
FLAG_ALLOCATE_CLIP = 2
#: ... or linear with uniform scaling to the bounds.
FLAG_ALLOCATE_SCALE = 4
#: Write row ``k0`` of the log from the state first (the start of a run).
FLAG_START = 8
#: The allocator is Python's, its thrusts in ``T_in``: compute the voltages from them with
#: ``alloc`` (:func:`auvctl.rotor.thrust_voltage_coef`) instead of taking ``V_in``.
FLAG_VOLTAGE_FROM_THRUST = 16
#: The allocator is the bounded least-squares QP, solved by
#: :func:`auvctl.allocation.box_qp.qp_thrusts` on ``qp`` with the gain ``G``.
FLAG_ALLOCATE_QP = 32
#: The controller is the state feedback ``tau = -K s`` of
#: :func:`auvctl.controller.state_feedback_law` with the gain ``K_fb`` (the demand of row
#: ``k0`` is computed again at the start of the call, with this call's gain).
FLAG_STATE_FEEDBACK = 64
#: The allocator is the prioritised QP, solved by
#: :func:`auvctl.allocation.priority_qp.prioritized_thrusts` on ``qp`` (its
#: :func:`~auvctl.allocation.priority_qp.priority_data`).
FLAG_ALLOCATE_PRIORITY = 128
#: The controller is a discrete state-space system, :func:`auvctl.controller.lti_law` on
#: ``K_fb`` (its :func:`~auvctl.controller.lti_data`, whose state is updated; the demand of
#: row ``k0`` is computed at the start of the call unless an earlier call did).
FLAG_LTI_CONTROLLER = 256

# -- divergence codes returned by :func:`run_intervals` (0: none) ---------------------------
DIVERGED_NONFINITE = 1
DIVERGED_SPEED = 2
DIVERGED_RATE = 3
DIVERGED_PITCH = 4
#: Not a divergence: the QP solver (either) gave up at instant ``k`` (``state``'s last
#: entry), whose allocation is left to Python before the loop goes on from ``k``.
QP_STOPPED = 5


@jit
def _voltages(thrust: np.ndarray, alloc: np.ndarray, voltage: np.ndarray) -> None:
    for i in range(thrust.shape[0]):
        voltage[i] = thrust_voltage_dir_coef(
            thrust[i], alloc[A_INV_E_TNN, i], alloc[A_INV_E_TNN_NEG, i], alloc[A_R_POS, i],
            alloc[A_R_NEG, i], alloc[A_K1, i], alloc[A_K2, i], alloc[A_K2_NEG, i],
            alloc[A_VCAP, i])


@jit
def linear_allocation(tau: np.ndarray, G: np.ndarray, alloc: np.ndarray, scale: bool,
                      thrust: np.ndarray, voltage: np.ndarray) -> None:
    """Allocate ``tau`` with a precomputed gain and map the thrusts to voltages.

    ``T = G tau``; with ``scale`` all thrusts shrink by one factor so that the largest
    reaches its bound (method ``"pinv-scaled"``); then each is clipped to ``[lb, ub]`` (what
    :meth:`auvctl.allocation.Allocator.allocate` does for every method). The voltage is the
    allocators' map (:func:`auvctl.rotor.thrust_voltage_dir_coef`).

    Parameters
    ----------
    tau : (6,) ndarray
        Demand [N, N m].
    G : (m, 6) ndarray
        Allocation gain for the current health state (zero rows for failed thrusters).
    alloc : (11, m) ndarray
        Bounds and voltage-map coefficients (rows ``A_*``).
    scale : bool
        Scale instead of only clipping.
    thrust, voltage : (m,) ndarray
        Filled with the thrusts [N] and the voltages [V].
    """
    m = G.shape[0]
    for i in range(m):
        s = 0.0
        for j in range(6):
            s += G[i, j] * tau[j]
        thrust[i] = s
    if scale:
        peak = 0.0
        for i in range(m):
            peak = max(peak, abs(thrust[i]) * alloc[A_INV_UB, i])
        if peak > 1.0:
            f = 1.0 / peak
            for i in range(m):
                thrust[i] = thrust[i] * f
    for i in range(m):
        thrust[i] = min(max(thrust[i], alloc[A_LB, i]), alloc[A_UB, i])
    _voltages(thrust, alloc, voltage)


# ---------------------------------------------------------------------------------------
# The plant over one piece of a control interval
# ---------------------------------------------------------------------------------------
@jit_inline
def _thrust(n: float, plant: np.ndarray, e: int, i: int) -> float:
    """Delivered thrust [N] of thruster ``i`` at speed ``n`` (epoch ``e``):
    :func:`auvctl.rotor.directional_law` (``s_T Tnn |n| n`` for a symmetric propeller)."""
    return directional_law(n, plant[e, P_TGAIN, i], plant[e, P_TGAIN_NEG, i],
                           plant[e, P_T3_POS, i], plant[e, P_T3_NEG, i])


@jit
def _thrust_to_tau(n: np.ndarray, plant: np.ndarray, e: int, Bm: np.ndarray,
                   tau: np.ndarray) -> None:
    m = n.shape[0]
    for j in range(6):
        tau[j] = 0.0
    for i in range(m):
        T = _thrust(n[i], plant, e, i)
        for j in range(6):
            tau[j] += Bm[j, i] * T


@jit
def _rotor_nodes(n0: np.ndarray, V: np.ndarray, t: float, plant: np.ndarray, e: int,
                 nn: np.ndarray) -> float:
    """Rotor speeds ``t`` into the hold (into ``nn``); return the electrical power [W]."""
    power = 0.0
    for i in range(n0.shape[0]):
        k_emf = plant[e, P_KM2PI, i]
        Ra = plant[e, P_RA, i]
        I_max = plant[e, P_IMAX, i]
        if I_max == math.inf:  # the paper's driver (skipping the limit is faster)
            if plant[e, P_JAM, i] != 0.0:
                nn[i] = 0.0
            else:
                nn[i] = rotor_speed_dir(n0[i], V[i], t, plant[e, P_A, i], plant[e, P_B, i],
                                        plant[e, P_C, i], plant[e, P_C_NEG, i])
            Va = V[i]
        else:
            if plant[e, P_JAM, i] != 0.0:
                nn[i] = 0.0
            else:
                nn[i] = rotor_speed_limited(n0[i], V[i], t, plant[e, P_A, i],
                                            plant[e, P_B, i], plant[e, P_C, i], k_emf, Ra,
                                            I_max)
            Va = driver_voltage_coef(nn[i], V[i], k_emf, Ra, I_max)
        power += Va * armature_current_coef(nn[i], Va, k_emf, Ra)
    return power


@jit_inline
def _current(n: float, V: float, plant: np.ndarray, e: int, i: int) -> float:
    """Armature current [A] of thruster ``i`` at speed ``n`` under the demand ``V``, behind
    its driver (epoch ``e``)."""
    k_emf = plant[e, P_KM2PI, i]
    Ra = plant[e, P_RA, i]
    I_max = plant[e, P_IMAX, i]
    Va = V if I_max == math.inf else driver_voltage_coef(n, V, k_emf, Ra, I_max)
    return armature_current_coef(n, Va, k_emf, Ra)


@jit
def advance_piece(y: np.ndarray, n: np.ndarray, V: np.ndarray, dt: float, steps: int,
                  plant: np.ndarray, e: int, Bm: np.ndarray, vp: np.ndarray) -> float:
    """Advance the vehicle and rotors over ``dt`` under held voltages; return the energy.

    The rotors follow :func:`auvctl.rotor.rotor_speed_limited` exactly (a jammed one stays
    at 0); the vehicle takes ``steps`` classical RK4 steps, each stage with the
    thrust ``B s_T Tnn |n| n`` at its own time. The electrical energy ``sum V i`` is
    integrated by Simpson's rule on the same nodes (RK4 on a pure quadrature).

    Parameters
    ----------
    y : (12,) ndarray
        Vehicle state ``[eta, nu]``, advanced in place.
    n : (m,) ndarray
        Rotor speeds [rps], advanced in place.
    V : (m,) ndarray
        Held voltages [V].
    dt : float
        Length of the piece [s].
    steps : int
        RK4 steps.
    plant : (n_epochs, 13, m) ndarray
        Plant table; row ``e`` is used.
    e : int
        Epoch (true condition) of this piece.
    Bm : (6, m) ndarray
        Configuration matrix.
    vp : (91,) ndarray
        Vehicle constants.

    Returns
    -------
    float
        Electrical energy drawn over the piece [J].
    """
    m = n.shape[0]
    h = dt / steps
    hh = 0.5 * h
    h6 = h / 6.0
    n0 = n.copy()
    nn = np.empty(m)
    k1 = np.empty(12)
    k2 = np.empty(12)
    k3 = np.empty(12)
    k4 = np.empty(12)
    tmp = np.empty(12)
    tau0 = np.empty(6)
    taum = np.empty(6)
    tau1 = np.empty(6)
    # Node 0 (t = 0) is the start state itself; Simpson's rule over each RK4 step.
    p_start = _rotor_nodes(n0, V, 0.0, plant, e, nn)
    _thrust_to_tau(nn, plant, e, Bm, tau0)
    acc = 0.0
    for j in range(steps):
        p_mid = _rotor_nodes(n0, V, (2 * j + 1) * hh, plant, e, nn)
        _thrust_to_tau(nn, plant, e, Bm, taum)
        p_end = _rotor_nodes(n0, V, (2 * j + 2) * hh, plant, e, nn)
        _thrust_to_tau(nn, plant, e, Bm, tau1)
        acc += p_start + 4.0 * p_mid + p_end
        p_start = p_end
        vehicle_rhs(y, tau0, vp, k1)
        for i in range(12):
            tmp[i] = y[i] + hh * k1[i]
        vehicle_rhs(tmp, taum, vp, k2)
        for i in range(12):
            tmp[i] = y[i] + hh * k2[i]
        vehicle_rhs(tmp, taum, vp, k3)
        for i in range(12):
            tmp[i] = y[i] + h * k3[i]
        vehicle_rhs(tmp, tau1, vp, k4)
        for i in range(12):
            y[i] = y[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        for i in range(6):
            tau0[i] = tau1[i]
    for i in range(m):
        n[i] = nn[i]
    return h6 * acc


@jit
def _epoch(t: float, epoch_starts: np.ndarray) -> int:
    """Index of the last epoch that starts at or before ``t`` (``searchsorted`` right - 1)."""
    e = 0
    for i in range(1, epoch_starts.shape[0]):
        if epoch_starts[i] <= t:
            e = i
    return e


@jit
def advance_interval(y: np.ndarray, n: np.ndarray, V: np.ndarray, t: float, t_next: float,
                     h: float, substeps: int, epoch_starts: np.ndarray, plant: np.ndarray,
                     Bm: np.ndarray, vp: np.ndarray) -> float:
    """Advance over one control interval ``[t, t_next]``, split at changes of the plant.

    A change of the true condition inside the interval (a fault's onset or end) ends one
    piece and starts the next, so it acts exactly when it happens; a jam stops its rotor at
    once. Each piece gets ``max(1, ceil(substeps * length / h))`` RK4 steps.

    Parameters
    ----------
    y : (12,) ndarray
        Vehicle state, advanced in place.
    n : (m,) ndarray
        Rotor speeds [rps], advanced in place.
    V : (m,) ndarray
        Held voltages [V].
    t, t_next : float
        Start and end of the interval [s].
    h : float
        Nominal control period [s].
    substeps : int
        RK4 steps per full control period.
    epoch_starts : (n_epochs,) ndarray
        Start times of the epochs of constant true condition [s], increasing.
    plant, Bm, vp : ndarray
        As in :func:`advance_piece`.

    Returns
    -------
    float
        Electrical energy drawn over the interval [J].
    """
    energy = 0.0
    t_a = t
    n_ep = epoch_starts.shape[0]
    while True:
        t_b = t_next
        for i in range(1, n_ep):
            tc = epoch_starts[i]
            if t_a < tc < t_b:
                t_b = tc
        e = _epoch(t_a, epoch_starts)
        for i in range(n.shape[0]):
            if plant[e, P_JAM, i] != 0.0:
                n[i] = 0.0  # a jam stops the rotor at once
        steps = max(1, math.ceil(substeps * (t_b - t_a) / h - 1e-9))
        energy += advance_piece(y, n, V, t_b - t_a, steps, plant, e, Bm, vp)
        if t_b >= t_next:
            break
        t_a = t_b
    return energy


@jit
def _diverged(y: np.ndarray, n: np.ndarray, limits: np.ndarray) -> int:
    for i in range(12):
        if not math.isfinite(y[i]):
            return DIVERGED_NONFINITE
    for i in range(n.shape[0]):
        if not math.isfinite(n[i]):
            return DIVERGED_NONFINITE
    if max(abs(y[6]), abs(y[7]), abs(y[8])) > limits[0]:
        return DIVERGED_SPEED
    if max(abs(y[9]), abs(y[10]), abs(y[11])) > limits[1]:
        return DIVERGED_RATE
    if abs(y[4]) > limits[2]:
        return DIVERGED_PITCH
    return 0


@jit
def _log_state(log: np.ndarray, k: int, y: np.ndarray, n: np.ndarray, V_prev: np.ndarray,
               energy: float, plant: np.ndarray, e: int, Bm: np.ndarray, m: int) -> None:
    """Row ``k``'s entries known when the state reaches ``t_k`` (before allocation)."""
    c_eta = 0
    c_n = 12
    c_thrust = 12 + 3 * m
    c_deliv = 12 + 5 * m + 6
    c_scale = 12 + 5 * m + 12
    c_energy = 12 + 6 * m + 12
    c_meas = c_energy + 1
    for i in range(12):
        log[k, c_eta + i] = y[i]
    for j in range(6):
        log[k, c_deliv + j] = 0.0
    for i in range(m):
        log[k, c_n + i] = n[i]
        T = _thrust(n[i], plant, e, i)
        log[k, c_thrust + i] = T
        for j in range(6):
            log[k, c_deliv + j] += Bm[j, i] * T
        log[k, c_scale + i] = plant[e, P_SCALE, i]
        log[k, c_meas + i] = _current(n[i], V_prev[i], plant, e, i)
    log[k, c_energy] = energy


@jit
def run_intervals(k0: int, k1: int, flags: int, state: np.ndarray, V_in: np.ndarray,
                  T_in: np.ndarray, G: np.ndarray, alloc: np.ndarray, t_grid: np.ndarray,
                  eta_ref: np.ndarray, gains: np.ndarray, h: float, substeps: int,
                  epoch_starts: np.ndarray, plant: np.ndarray, Bm: np.ndarray,
                  vp: np.ndarray, limits: np.ndarray, log: np.ndarray, qp: np.ndarray,
                  K_fb: np.ndarray) -> int:
    """Run the closed loop from control instant ``k0`` up to (not including) ``k1``.

    At each instant ``t_k`` row ``k`` of ``log`` already holds the state, the delivered
    thrust and, with the paper controller, the demand ``tau_d`` (with ``FLAG_START`` the
    call first writes them for row ``k0`` from ``state``, with the held voltage taken as 0;
    ``k1 = k0`` then only does that). Then, for ``k0 <= k < k1``:

    1. with ``FLAG_ALLOCATE_CLIP``/``_SCALE`` the demand is allocated by
       :func:`linear_allocation`, with ``FLAG_ALLOCATE_QP`` by
       :func:`~auvctl.allocation.box_qp.qp_thrusts` and the voltage map, with
       ``FLAG_ALLOCATE_PRIORITY`` by
       :func:`~auvctl.allocation.priority_qp.prioritized_thrusts`; otherwise the thrust
       commands come from ``T_in`` (Python's allocator, one instant per call) and the
       voltages from ``V_in`` or, with ``FLAG_VOLTAGE_FROM_THRUST``, from the thrusts
       through ``alloc``'s voltage map;
    2. the voltages, currents and thrust commands of row ``k`` are logged;
    3. unless ``k`` is the last instant, the plant advances to ``t_k+1``
       (:func:`advance_interval`), is checked for divergence, and row ``k + 1``'s state
       entries (and, with ``FLAG_PAPER_CONTROLLER``, its demand) are written.

    Parameters
    ----------
    k0, k1 : int
        First instant and one past the last.
    flags : int
        Sum of ``FLAG_*``.
    state : (12 + m + 2,) ndarray
        ``[eta, nu, n, energy, t_diverged]`` at ``t_k0``, advanced in place.
    V_in, T_in : (m,) ndarray
        Voltages [V] and thrust commands [N] for instant ``k0`` when the allocator is
        Python's.
    G, alloc : ndarray
        Gain and data of :func:`linear_allocation` (ignored
        otherwise).
    t_grid : (K + 1,) ndarray
        Control instants [s].
    eta_ref : (K + 1, 6) ndarray
        Pose reference at each instant [m, rad].
    gains : (6,) ndarray
        Controller gains (:func:`auvctl.controller.paper_law`).
    h : float
        Control period [s].
    substeps : int
        RK4 steps per period.
    epoch_starts, plant, Bm, vp : ndarray
        Plant (see :func:`advance_interval`).
    limits : (3,) ndarray
        Divergence guards: max speed [m/s], max rate [rad/s], max ``|pitch|`` [rad].
    log : (K + 1, columns) ndarray
        The log (:func:`log_columns`).
    qp : (m + 4, m) or (1, L) ndarray
        The QP of ``FLAG_ALLOCATE_QP`` (:func:`auvctl.allocation.box_qp.qp_data`) or of
        ``FLAG_ALLOCATE_PRIORITY`` (:func:`auvctl.allocation.priority_qp.priority_data`);
        its working set is updated; else ignored.
    K_fb : (6, 12) or (nc + 8, w) ndarray
        The gain of ``FLAG_STATE_FEEDBACK``, or the packed controller of
        ``FLAG_LTI_CONTROLLER`` (:func:`auvctl.controller.lti_data`; its state is updated),
        else ignored.

    Returns
    -------
    int
        ``0``, or ``DIVERGED_*`` when the state after interval ``k`` fails a guard; ``state``
        then holds it, its last entry the time ``t_k+1``, and the loop stops; or
        ``QP_STOPPED`` with ``k`` as that entry and row ``k`` not yet allocated.
    """
    m = Bm.shape[1]
    K = t_grid.shape[0] - 1
    y = state[:12]
    n = state[12:12 + m]
    c_V = 12 + m
    c_cur = 12 + 2 * m
    c_cmd = 12 + 4 * m
    c_tau = 12 + 5 * m
    V = np.empty(m)
    T = np.empty(m)
    tau = np.empty(6)
    law = np.empty(LAW_OUTPUTS)
    scale = (flags & FLAG_ALLOCATE_SCALE) != 0
    compiled_alloc = (flags & (FLAG_ALLOCATE_CLIP | FLAG_ALLOCATE_SCALE)) != 0
    qp_alloc = (flags & FLAG_ALLOCATE_QP) != 0
    prio_alloc = (flags & FLAG_ALLOCATE_PRIORITY) != 0
    paper = (flags & FLAG_PAPER_CONTROLLER) != 0
    feedback = (flags & FLAG_STATE_FEEDBACK) != 0
    lti = (flags & FLAG_LTI_CONTROLLER) != 0
    start = (flags & FLAG_START) != 0
    if start:
        for i in range(m):
            V[i] = 0.0
        _log_state(log, k0, y, n, V, state[12 + m], plant, _epoch(t_grid[k0], epoch_starts),
                   Bm, m)
    if lti:
        if lti_law(y, eta_ref[k0], K_fb, k0, law):
            for j in range(6):
                log[k0, c_tau + j] = law[j]
    elif (paper and start) or feedback:
        if paper:
            paper_law(y, eta_ref[k0], gains, law)
        else:
            state_feedback_law(y, eta_ref[k0], K_fb, law)
        for j in range(6):
            log[k0, c_tau + j] = law[j]
    for k in range(k0, k1):
        t = t_grid[k]
        e = _epoch(t, epoch_starts)
        if compiled_alloc:
            for j in range(6):
                tau[j] = log[k, c_tau + j]
            linear_allocation(tau, G, alloc, scale, T, V)
        elif qp_alloc:
            for j in range(6):
                tau[j] = log[k, c_tau + j]
            if qp_thrusts(tau, G, qp, alloc[A_LB], alloc[A_UB], T) == QP_FAILED:
                state[12 + m + 1] = k
                return QP_STOPPED
            _voltages(T, alloc, V)
        elif prio_alloc:
            for j in range(6):
                tau[j] = log[k, c_tau + j]
            if prioritized_thrusts(tau, qp, alloc[A_LB], alloc[A_UB], T) == PRIORITY_FAILED:
                state[12 + m + 1] = k
                return QP_STOPPED
            _voltages(T, alloc, V)
        else:
            for i in range(m):
                V[i] = V_in[i]
                T[i] = T_in[i]
            if (flags & FLAG_VOLTAGE_FROM_THRUST) != 0:
                _voltages(T, alloc, V)
        for i in range(m):
            log[k, c_V + i] = V[i]
            log[k, c_cur + i] = _current(n[i], V[i], plant, e, i)
            log[k, c_cmd + i] = T[i]
        if k == K:
            break
        t_next = t_grid[k + 1]
        state[12 + m] += advance_interval(y, n, V, t, t_next, h, substeps, epoch_starts,
                                          plant, Bm, vp)
        code = _diverged(y, n, limits)
        if code != 0:
            state[12 + m + 1] = t_next
            return code
        e = _epoch(t_next, epoch_starts)
        _log_state(log, k + 1, y, n, V, state[12 + m], plant, e, Bm, m)
        if paper or feedback or lti:
            if paper:
                paper_law(y, eta_ref[k + 1], gains, law)
            elif feedback:
                state_feedback_law(y, eta_ref[k + 1], K_fb, law)
            else:
                lti_law(y, eta_ref[k + 1], K_fb, k + 1, law)
            for j in range(6):
                log[k + 1, c_tau + j] = law[j]
    return 0


def warm_up() -> None:
    """Compile :func:`run_intervals` for the argument types the simulator passes (or load it
    from Numba's cache) by running a two-interval loop of a one-thruster plant, and the
    compiled model functions the Python API calls (the vehicle's right-hand side, the
    paper's law, a state-space controller's input, the voltage map, the rotor over a time
    grid) for the types it passes."""
    m, K = 1, 2
    vp = np.zeros(VP_SIZE)
    vp[VP_M:VP_M + 36:7] = 1.0  # identity mass matrix
    vp[VP_MINV:VP_MINV + 36:7] = 1.0
    plant = plant_row(a=np.ones(m), b=np.ones(m), c=np.ones(m), jammed=np.zeros(m, bool),
                      thrust_gain=np.ones(m), Km2pi=np.ones(m), Ra=np.ones(m),
                      thrust_scale=np.ones(m), I_max=np.full(m, np.inf))[None]
    alloc = allocation_data(lb=-np.ones(m), ub=np.ones(m), inv_e_Tnn=np.ones(m),
                            k1=np.ones(m), k2=np.ones(m), V_cap=np.ones(m))
    cols = log_columns(m)
    log = np.zeros((K + 1, max(s.stop for s in cols.values())))
    state = np.zeros(12 + m + 2)
    t_grid = np.arange(K + 1) * 0.1
    zeros = np.zeros(m)
    qp = np.zeros((m + 4, m))
    qp[0, 0] = 1.0  # H = 1
    for flags in (FLAG_START | FLAG_PAPER_CONTROLLER | FLAG_ALLOCATE_CLIP,
                  FLAG_PAPER_CONTROLLER | FLAG_ALLOCATE_QP):
        run_intervals(0, K + 1, flags, state, zeros, zeros, np.zeros((m, 6)), alloc, t_grid,
                      np.zeros((K + 1, 6)), np.ones(6), 0.1, 2, np.zeros(1), plant,
                      np.ones((6, m)), vp, np.full(3, 10.0), log, qp, np.zeros((6, 12)))
    vehicle_rhs(np.zeros(12), np.zeros(6), vp, np.empty(12))
    paper_law(np.zeros(12), np.zeros(6), np.ones(6), np.empty(LAW_OUTPUTS))
    for inputs in (6, 12):  # LTIController.inputs
        tracking_error(np.zeros(12), np.zeros(6), np.empty(inputs))
    ones = np.ones(m)
    thrust_voltages(np.zeros((1, m)), ones, ones, ones, ones, np.empty((1, m)))
    thrust_voltages_dir(np.zeros((1, m)), ones, ones, ones, ones, ones, ones, ones, ones,
                        np.empty((1, m)))
    rotor_speed_grid(ones, ones, np.zeros(2), ones, ones, ones, np.empty((m, 2)))


if __name__ == "__main__":  # python -m auvctl.simulation.kernel: fill the compile cache
    warm_up()
