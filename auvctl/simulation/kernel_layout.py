"""The data layout of the compiled closed loop (:mod:`auvctl.simulation.kernel`).

The plant in each epoch of constant true condition is one row of ``plant``
(``(n_epochs, PLANT_FIELDS, m)``, fields ``P_A ... P_T3_NEG``); the allocation data of one
health state are the rows ``A_*`` of ``alloc`` (:func:`allocation_data`); the log is one
``(K + 1, columns)`` array whose column blocks :func:`log_columns` names. Everything is
float64; thrusters are 0-based. The indices are module constants, which Numba compiles into
the loop; this file is one of the kernel's ``MODEL_SOURCES``, so changing it makes the loop
compile again.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "PLANT_FIELDS", "ALLOC_FIELDS", "log_columns", "plant_row", "allocation_data",
    "P_A", "P_B", "P_C", "P_JAM", "P_TGAIN", "P_KM2PI", "P_RA", "P_SCALE", "P_IMAX",
    "P_C_NEG", "P_TGAIN_NEG", "P_T3_POS", "P_T3_NEG",
    "A_LB", "A_UB", "A_INV_UB", "A_INV_E_TNN", "A_K1", "A_K2", "A_VCAP", "A_INV_E_TNN_NEG",
    "A_R_POS", "A_R_NEG", "A_K2_NEG",
]

# -- plant fields (second index of ``plant``) ----------------------------------------------
P_A = 0  # a = Km / (2 pi Jp Ra) [rps/(V s)]
P_B = 1  # b = Km^2 / (Jp Ra) [1/s]
P_C = 2  # c = s_Q Qnn / (2 pi Jp) [1/rps]
P_JAM = 3  # 1.0 if the rotor is jammed, else 0.0
P_TGAIN = 4  # s_T Tnn: delivered thrust per |n| n [N/rps^2]
P_KM2PI = 5  # 2 pi Km: back-EMF per speed [V/rps]
P_RA = 6  # armature resistance in this condition [Ohm]
P_SCALE = 7  # s_T, logged as the true thrust scale [-]
P_IMAX = 8  # the driver's current limit [A], inf for none
P_C_NEG = 9  # c for n < 0: s_Q Qnn_rev / (2 pi Jp) [1/rps] (P_C for a symmetric propeller)
P_TGAIN_NEG = 10  # s_T Tnn_rev [N/rps^2] (P_TGAIN for a symmetric propeller)
P_T3_POS = 11  # s_T Tn3: thrust per n^3 forward [N/rps^3] (0 for the paper's law)
P_T3_NEG = 12  # s_T Tn3_rev [N/rps^3]
PLANT_FIELDS = 13

# -- allocation data (rows of ``alloc``, each (m,)) ------------------------------------------
A_LB = 0  # lower thrust bound [N]
A_UB = 1  # upper thrust bound [N]
A_INV_UB = 2  # 1 / ub (0 for a failed thruster) [1/N]
A_INV_E_TNN = 3  # 1 / (e Tnn), 0 for a failed thruster [1/(N rps^-2)]
A_K1 = 4  # 2 pi Km [V/rps]
A_K2 = 5  # Ra Qnn / Km [V/rps^2]
A_VCAP = 6  # voltage limit min(V_limit, V_max) of the thruster's drive, 0 if failed [V]
A_INV_E_TNN_NEG = 7  # 1 / (e Tnn_rev), 0 for a failed thruster
A_R_POS = 8  # Tn3 / Tnn [1/rps] (0 for the paper's law)
A_R_NEG = 9  # Tn3_rev / Tnn_rev [1/rps]
A_K2_NEG = 10  # Ra Qnn_rev / Km [V/rps^2]
ALLOC_FIELDS = 11


def log_columns(m: int) -> dict[str, slice]:
    """Column blocks of the log array for ``m`` thrusters.

    Parameters
    ----------
    m : int
        Number of thrusters.

    Returns
    -------
    dict of str to slice
        ``eta`` (6) [m, rad], ``nu`` (6) [m/s, rad/s], ``n`` (m) [rps], ``voltage`` (m) [V],
        ``armature_current`` (m) [A], ``thrust`` (m) [N], ``thrust_command`` (m) [N],
        ``tau_demand`` (6) and ``tau_delivered`` (6) [N, N m], ``thrust_scale`` (m) [-],
        ``energy`` (1) [J], and ``measured_current`` (m) [A]: the current at ``t_k`` under
        the voltage held before it (what a health estimator measures).
    """
    sizes = (("eta", 6), ("nu", 6), ("n", m), ("voltage", m), ("armature_current", m),
             ("thrust", m), ("thrust_command", m), ("tau_demand", 6), ("tau_delivered", 6),
             ("thrust_scale", m), ("energy", 1), ("measured_current", m))
    out = {}
    start = 0
    for name, size in sizes:
        out[name] = slice(start, start + size)
        start += size
    return out


def plant_row(*, a: np.ndarray, b: np.ndarray, c: np.ndarray, jammed: np.ndarray,
              thrust_gain: np.ndarray, Km2pi: np.ndarray, Ra: np.ndarray,
              thrust_scale: np.ndarray, I_max: np.ndarray, c_neg: np.ndarray | None = None,
              thrust_gain_neg: np.ndarray | None = None, thrust3: np.ndarray | None = None,
              thrust3_neg: np.ndarray | None = None) -> np.ndarray:
    """One epoch's plant (a row of the ``plant`` table), from per-thruster arrays.

    Parameters
    ----------
    a, b, c : (m,) ndarray
        Rotor coefficients in this condition [rps/(V s)], [1/s], [1/rps]
        (:meth:`auvctl.faults.ThrusterCondition.rotor_coefficients`).
    jammed : (m,) bool ndarray
        Rotors held at rest.
    thrust_gain : (m,) ndarray
        ``s_T Tnn`` [N/rps^2].
    Km2pi : (m,) ndarray
        ``2 pi Km`` [V/rps].
    Ra : (m,) ndarray
        Armature resistance in this condition [Ohm].
    thrust_scale : (m,) ndarray
        ``s_T`` [-].
    I_max : (m,) ndarray
        The driver's current limit [A], ``inf`` for none.
    c_neg, thrust_gain_neg : (m,) ndarray, optional
        ``c`` and ``s_T Tnn`` for negative speed; default ``c`` and ``thrust_gain``.
    thrust3, thrust3_neg : (m,) ndarray, optional
        ``s_T Tn3`` forward and reverse [N/rps^3]; default 0.

    Returns
    -------
    (13, m) ndarray
    """
    row = np.empty((PLANT_FIELDS, np.size(a)))
    row[P_A], row[P_B], row[P_C] = a, b, c
    row[P_JAM] = np.asarray(jammed, dtype=bool).astype(float)
    row[P_TGAIN], row[P_KM2PI], row[P_RA], row[P_SCALE] = thrust_gain, Km2pi, Ra, thrust_scale
    row[P_IMAX] = I_max
    row[P_C_NEG] = c if c_neg is None else c_neg
    row[P_TGAIN_NEG] = thrust_gain if thrust_gain_neg is None else thrust_gain_neg
    row[P_T3_POS] = 0.0 if thrust3 is None else thrust3
    row[P_T3_NEG] = 0.0 if thrust3_neg is None else thrust3_neg
    return row


def allocation_data(*, lb: np.ndarray, ub: np.ndarray, inv_e_Tnn: np.ndarray, k1: np.ndarray,
                    k2: np.ndarray, V_cap: np.ndarray, inv_e_Tnn_neg: np.ndarray | None = None,
                    r_pos: np.ndarray | None = None, r_neg: np.ndarray | None = None,
                    k2_neg: np.ndarray | None = None) -> np.ndarray:
    """The ``alloc`` rows of :func:`linear_allocation` for one health state.

    Parameters
    ----------
    lb, ub : (m,) ndarray
        Thrust bounds [N] (both 0 for a failed thruster).
    inv_e_Tnn, k1, k2, V_cap : (m,) ndarray
        The voltage map (:meth:`auvctl.allocation.AllocationSetup.voltage_map`).
    inv_e_Tnn_neg, r_pos, r_neg, k2_neg : (m,) ndarray, optional
        Its reverse and cubic coefficients
        (:meth:`auvctl.allocation.AllocationSetup.voltage_map_directional`); default the
        symmetric map (``inv_e_Tnn``, 0, 0, ``k2``).

    Returns
    -------
    (11, m) ndarray
    """
    data = np.empty((ALLOC_FIELDS, np.size(ub)))
    data[A_LB], data[A_UB] = lb, ub
    data[A_INV_UB] = np.where(ub > 0, 1.0 / np.where(ub > 0, ub, 1.0), 0.0)
    data[A_INV_E_TNN], data[A_K1], data[A_K2], data[A_VCAP] = inv_e_Tnn, k1, k2, V_cap
    data[A_INV_E_TNN_NEG] = inv_e_Tnn if inv_e_Tnn_neg is None else inv_e_Tnn_neg
    data[A_R_POS] = 0.0 if r_pos is None else r_pos
    data[A_R_NEG] = 0.0 if r_neg is None else r_neg
    data[A_K2_NEG] = k2 if k2_neg is None else k2_neg
    return data


# ---------------------------------------------------------------------------------------
# Linear allocation: T = G tau, scaled or clipped, and the thrust-to-voltage map
# ---------------------------------------------------------------------------------------
