"""Study: Case 2 done right -- the paper's envelopes, a strategy that keeps the mission
(prioritised allocation and fault-aware guidance), and Case 2 judged by the one success
criterion (:mod:`auvctl.success`). Why the paper's heading stays small is the grid sweep of
:mod:`auvctl.studies.case2_sweep`."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..allocation import make_allocator
from ..envelopes import compare_to_envelope, load_paper_envelopes
from ..exceptions import InputError
from ..guidance.fault_aware import FaultAwareGuidance, scale_damping
from ..health import ThrusterHealth
from ..kinematics import wrap_angle
from ..params import load_vehicle
from ..plotting._style import save_figure
from ..plotting.fault_tolerance import heading_profile_plot
from ..scenario import load_scenario
from ..simulation.result import SimulationResult
from ..success import (
    OFFSET_CROSS_TRACK_M,
    OFFSET_RAD,
    OFFSET_TOLERANCE_RAD,
    PAPER_AUV,
    SuccessCriterion,
    finish_time,
    heading_command,
    judge,
    run_offset,
)
from ..tables import Table, format_value
from . import (
    Comparison,
    FigureOut,
    Outcome,
    StudyResult,
    TableOut,
    outcome_words,
    table_cell,
    table_text,
)

__all__ = ["TITLE", "run", "settled_mask", "ROBUSTNESS", "criterion_outcome", "criterion_text"]

TITLE = "Case 2 done right: the paper's envelopes, a fault-tolerant strategy, one criterion"

#: Errors of the guidance's model damping tried in the robustness check: factor per DOF on
#: the linear and quadratic coefficients (X, Y, Z, K, M, N).
ROBUSTNESS = {
    "exact model": [1.0] * 6,
    "damping x 0.7": [0.7] * 6,
    "damping x 1.3": [1.3] * 6,
    "surge x 1.3, sway and yaw x 0.7": [1.3, 0.7, 1.0, 1.0, 1.0, 0.7],
    "surge x 0.7, sway and yaw x 1.3": [0.7, 1.3, 1.0, 1.0, 1.0, 1.3],
}

#: Case 2 flown by each strategy of the criterion table: label, scenario, overrides.
CRITERION_RUNS = [
    ("paper's pseudo-inverse (paper-case2)", "paper-case2", []),
    ("fault-aware strategy (paper-case2-ftc)", "paper-case2-ftc", []),
    ("reconfigurable LQR", "paper-case2", ["controller.law=reconfigurable-lqr"]),
]


def settled_mask(result: SimulationResult, guidance: FaultAwareGuidance,
                 t_declared: float, n_tau: float = 2.0) -> np.ndarray:
    """Instants at which the heading counts as *settled* after a turn.

    A turn starts when the fault is declared and at each waypoint after it where the course
    changes; it has settled ``n_tau`` time constants later, ``tau_psi = d_r |c_N| / g'``, the
    time constant of the guidance model's turning dynamics linearised at its moment-free
    direction (:class:`~auvctl.guidance.fault_aware.FaultAwareGuidance`, Notes), and stays
    settled until the next turn.

    Parameters
    ----------
    result : SimulationResult
    guidance : FaultAwareGuidance
        The guidance of the run (its model gives ``tau_psi``).
    t_declared : float
        When the under-actuating fault was declared [s].
    n_tau : float, default 2
        Settling time in time constants (2: 86 % of a linear step).

    Returns
    -------
    (K,) bool ndarray
    """
    failed = np.flatnonzero(result.effectiveness_estimate[-1] == 0.0)
    tau = guidance.turn_time_constant(ThrusterHealth.healthy(guidance.model).with_failed(failed))
    if tau is None:
        raise InputError("settled_mask: the run's final health state is not steered by "
                         "the fault-aware guidance (no coupled yaw)")
    arrivals = [float(a) for a in guidance.path.arrival_times if a > t_declared]
    events = [t_declared] + [a for a in arrivals[:-1]
                             if guidance.leg_course(a + 1e-6) is not None]
    mask = np.zeros(len(result.t), bool)
    for i, t0 in enumerate(events):
        t1 = events[i + 1] if i + 1 < len(events) else np.inf
        mask |= (result.t >= t0 + n_tau * tau) & (result.t < t1)
    return mask


def _criterion_table(out: Path) -> TableOut:
    """Case 2 by the one success criterion (auvctl.success), per strategy."""
    table = Table(["strategy", "max cross-track [m]", "final error [m]", "finished at [s]",
                   "offset test: heading change [rad]",
                   "offset test: change less its command's [rad]", "offset run cross-track [m]",
                   "max |heading - its command| from 260 s [rad]", "outcome"],
                  caption="Case 2 judged by the success criterion of auvctl.success (docs, "
                          "'The success criterion'; the paper's-AUV thresholds: cross-track "
                          "<= 0.1 m, final error <= 0.01 m, heading within 0.1 rad of its "
                          "command from 60 s after T1's fault, counted only if the heading "
                          "follows a +0.15 rad offset of its command from 260 s: median "
                          "heading change less the change of its own command over 330-450 s "
                          "within 0.15 +- 0.05 rad, cross-track <= 0.3 m).")
    faults = [100.0, 200.0]
    for label, name, overrides in CRITERION_RUNS:
        sc = load_scenario(name, overrides)
        guidance = sc.make_guidance()
        res = sc.run(guidance=guidance)
        command = heading_command(res, guidance)
        verdict = judge(res, PAPER_AUV, faults, command=command)
        if verdict.path_kept:
            verdict = judge(res, PAPER_AUV, faults, run_offset(sc, res, max(faults), command),
                            command=command)
        off = verdict.offset
        table.add_row([label, verdict.max_cross_track, verdict.final_error,
                       verdict.finish_time, None if off is None else off.median_change,
                       None if off is None else off.median_follow,
                       None if off is None else off.max_cross_track,
                       verdict.heading_deviation, verdict.label])
    table.save(out / "case2_criterion")
    return TableOut("case2_criterion", table)


def _prioritized_vs_weighted(out: Path, quick: bool) -> TableOut:
    """Level residuals and cost per call: prioritised QP against the weighted QPs."""
    rows = []
    for name in ("paper-auv", "bluerov2-heavy"):
        v = load_vehicle(name)
        prio = make_allocator("prioritized-qp", v)
        others = {"fast-qp (weights 1)": make_allocator("fast-qp", v),
                  "fast-qp (yaw weight 0.1)": make_allocator(
                      "fast-qp", v, dof_weights=[1, 1, 1, 1, 1, 0.1]),
                  "qp, cvxpy (weights 1)": make_allocator("qp", v)}
        rng = np.random.default_rng(11)
        n = 30 if quick else 300
        cases = []
        for _ in range(n):
            failed = [int(i) for i in rng.choice(v.n_thrusters, int(rng.integers(0, 3)),
                                                 replace=False)]
            tau = rng.normal(size=6) * rng.choice([30.0, 100.0, 300.0]) * np.array(
                [1, 1, 1, 0.3, 0.5, 0.5])
            cases.append((tau, ThrusterHealth.healthy(v).with_failed(failed)))
        for label, alloc in {"prioritized-qp": prio, **others}.items():
            worse = 0
            t_call = []
            for tau, h in cases:
                alloc.setup(h)
                t0 = time.perf_counter()
                r = alloc.allocate(tau, h)
                t_call.append(time.perf_counter() - t0)
                lp = prio.level_residuals(tau, prio.allocate(tau, h).thrust)
                lw = prio.level_residuals(tau, r.thrust)
                differ = np.flatnonzero(np.abs(lp - lw) > 1e-6)
                worse += bool(differ.size and lw[differ[0]] > lp[differ[0]])
            rows.append([name, label, n, worse, 1e6 * float(np.median(t_call)),
                         1e6 * float(np.percentile(t_call, 95))])
    table = Table(["vehicle", "allocator", "demands", "gives up a higher level [count]",
                   "median us per call", "95th pct us per call"],
                  caption="Prioritised vs weighted allocation on the same random demands and "
                          "fault sets (<= 2 failed): how often the weighted solution gives up "
                          "residual of a higher priority level (depth/pitch, then "
                          "position, then heading and roll) for a lower one, and the cost per call "
                          "(one process, 2-core machine shared with other jobs; the "
                          "benchmark table of docs/allocation.rst is the controlled one).",
                  rows=rows)
    table.save(out / "prioritized_vs_weighted")
    return TableOut("prioritized_vs_weighted", table)


def run(out: Path, quick: bool = False,
        progress: Callable[[str], None] | None = None) -> StudyResult:
    """Envelopes, the fault-aware strategy and its robustness, Case 2 by the criterion.

    Parameters
    ----------
    out : pathlib.Path
        Folder to write into (exists).
    quick : bool, default False
        One robustness case instead of four, fewer demands in the allocation comparison.
    progress : callable, optional
        Called with a short message as each part starts.

    Returns
    -------
    StudyResult
    """
    result = StudyResult(
        key="fault_tolerance", title=TITLE,
        intro="The paper's Figs. 9 and 12 give no numbers, only axis ranges; they are "
              "recorded in auvctl/data/reference/paper-envelopes.toml and compared with ours "
              "(an axis range bounds a curve, it is not its peak). Case 2 is then "
              "flown with a fault-tolerant strategy: an "
              "allocation that serves X, Y and N together and the fault-aware guidance, "
              "which chooses a heading the two remaining horizontal thrusters can hold "
              "while the vehicle follows the path, and which the heading loop holds.")
    env = load_paper_envelopes()

    # -- 1. envelopes --------------------------------------------------------------------
    if progress is not None:
        progress('envelopes: Cases 1, 2 and the fault-aware run')
    c1 = load_scenario("paper-case1").run()
    c2 = load_scenario("paper-case2").run()
    ftc_scenario = load_scenario("paper-case2-ftc")
    g_nom = ftc_scenario.make_guidance()
    ftc = ftc_scenario.run(guidance=g_nom)
    table = Table(["run", "paper figure", "DOF", "paper axis range", "ours max |error|",
                   "ours / paper bound", "inside"],
                  caption="Our largest error per DOF beside the paper's axis range "
                          "(max(|min|, |max|) of the panel; a curve inside the range may "
                          "peak anywhere below it). Heading error of the fault-aware run is "
                          "from the heading reference handed to the controller (the "
                          "guidance's command plus its heading-rate feed-forward).")
    for label, res, case in (("Case 1, pinv", c1, "case1"), ("Case 2, pinv (paper)", c2,
                                                               "case2"),
                             ("Case 2, fault-aware strategy", ftc, "case2")):
        for row in compare_to_envelope(res, env[case]):
            table.add_row([label, env[case].figure, row["dof"],
                           f"[{row['paper_min']:g}, {row['paper_max']:g}] {row['unit']}",
                           row["ours_max_abs"], row["ratio"], "yes" if row["fits"] else "no"])
    table.save(out / "envelopes")
    result.tables.append(TableOut("envelopes", table))
    psi2 = {r["dof"]: r for r in compare_to_envelope(c2, env["case2"])}["psi"]
    result.comparisons.append(Comparison(
        "Case 2 max heading error [rad]", f"{psi2['ours_max_abs']:.2f}",
        f"axis range of Fig. 12: ±{psi2['paper_bound']:g}",
        f"{psi2['ratio']:.0f} times the paper's axis range; see the case2_sweep study "
        "for why."))

    # -- 2. the fault-aware strategy, and its robustness -----------------------------------
    if progress is not None:
        progress('fault-aware strategy and its robustness')
    m = ftc.metrics()
    settled = settled_mask(ftc, g_nom, 200.0)
    # The heading is measured from the guidance's command psi_c (command_history(), without
    # the rate feed-forward that the reference handed to the controller adds).
    e_psi = wrap_angle(ftc.eta[:, 5] - heading_command(ftc, g_nom))
    after = ftc.t >= 200.0
    t_done = finish_time(ftc, PAPER_AUV.final_error)
    runs = {"exact model": ftc}
    commands = {"exact model": heading_command(ftc, g_nom)}
    cases = ROBUSTNESS if not quick else {k: ROBUSTNESS[k] for k in ("exact model",
                                                                      "damping x 1.3")}
    rob = Table(["guidance model", "max cross-track [m]", "final error [m]",
                 "finished (within 0.01 m) at [s]", "max |heading - guidance command| "
                 "after fault [rad]", "same, settled only [rad]", "settled within 0.08 rad"],
                caption="paper-case2-ftc with the guidance's model damping wrong (the plant "
                        "is always the paper's vehicle). The heading is measured from the "
                        "guidance's command (command_history(): without the heading-rate "
                        "feed-forward). Settled: from 2 time constants of the "
                        "model's turning dynamics after each turn (the fault declaration and "
                        "each waypoint where the course changes) until the next turn.")
    for label, factors in cases.items():
        if label == "exact model":
            r, g = ftc, g_nom
        else:
            g = FaultAwareGuidance(ftc_scenario.path,
                                   scale_damping(ftc_scenario.vehicle, factors))
            r = ftc_scenario.run(guidance=g)
            runs[label] = r
            commands[label] = heading_command(r, g)
        mr = r.metrics()
        er = np.abs(wrap_angle(r.eta[:, 5] - commands[label]))
        sm = settled_mask(r, g, 200.0)
        rob.add_row([label, mr["max_cross_track_m"], mr["final_position_error_m"],
                     finish_time(r, PAPER_AUV.final_error),
                     float(np.max(er[r.t >= 200.0])), float(np.max(er[sm])),
                     "yes" if np.max(er[sm]) <= 0.08 else "no"])
    rob.save(out / "ftc_robustness")
    result.tables.append(TableOut("ftc_robustness", rob))
    fig = heading_profile_plot({k: runs[k] for k in list(runs)[:3]}, fault_time=200.0,
                               commands=commands)
    save_figure(fig, out / "ftc_heading")
    result.figures.append(FigureOut(
        "ftc_heading", "paper-case2-ftc: heading (solid) and the guidance's command "
        "(dashed; command_history(), without the rate feed-forward), their "
        "difference (green band: ±0.08 rad) and the cross-track error (red: 0.1 m), with the "
        "guidance's model exact and 30 % off in damping. After T1 fails at 200 s (dotted) the "
        "command turns with the path: about 0.61 rad on the diagonal leg, then pi/2 + 0.07, "
        "then pi + 0.07 rad.",
        "Fig. 12: heading error within ±0.2 rad (with the heading reference held at 0)."))
    result.comparisons += [
        Comparison("Case 2, fault-aware: max cross-track error [m]",
                   f"{m['max_cross_track_m']:.3f}", "about 0.4 (position error)",
                   "target <= 0.1 m"),
        Comparison("Case 2, fault-aware: final position error [m]",
                   f"{m['final_position_error_m']:.1e}", "--",
                   f"within 0.01 m from {t_done:.0f} s on (mission time 500 s)"),
        Comparison("Case 2, fault-aware: max |heading - guidance command| after the fault "
                   "[rad]",
                   f"{float(np.max(np.abs(e_psi[after]))):.3f} (settled: "
                   f"{float(np.max(np.abs(e_psi[settled]))):.3f})",
                   "±0.2 (heading error, Fig. 12)", "target <= 0.08 rad after settling"),
    ]
    plain_c1 = c1
    ftc_c1 = load_scenario("paper-case1", ["allocator.name=prioritized-qp",
                                           "guidance.name=fault-aware"]).run()
    diff = float(np.max(np.abs(plain_c1.eta - ftc_c1.eta)))
    result.comparisons.append(Comparison(
        "Case 1 with the strategy vs without: max |difference of pose| [m, rad]",
        f"{diff:.1e}", "--", "target <= 1e-9: the strategy does nothing without a fault"))

    # -- 3. Case 2 judged by the one success criterion -----------------------------------
    if progress is not None:
        progress('Case 2: the success criterion, with the offset test of each strategy')
    result.tables.append(_criterion_table(out))
    _findings(result)

    # -- 4. prioritised vs weighted ---------------------------------------------------------
    if progress is not None:
        progress('prioritised vs weighted allocation')
    result.tables.append(_prioritized_vs_weighted(out, quick))
    return result


def criterion_text() -> str:
    """The success criterion on the paper's AUV (:data:`auvctl.success.PAPER_AUV`), in a
    sentence for the report's summary."""
    c = PAPER_AUV
    return (f"the path is kept (cross-track error at most {c.max_cross_track:g} m over the "
            f"mission, final position error at most {c.final_error:g} m) and the heading is "
            f"kept: it follows a {OFFSET_RAD:g} rad offset of its own command (the offset "
            f"test) and stays within {c.max_heading_deviation:g} rad of that command from "
            f"{c.heading_grace:g} s after the last fault (auvctl.success; docs, 'The success "
            "criterion')")


#: The paper's claim for Case 2 (Figs. 10-12), beside each strategy's outcome.
_PAPER_CASE2 = "path still tracked, errors about 0.4 m at most, a slight disorientation " \
    "(Figs. 10-12)"


def criterion_outcome(result: StudyResult, stem: str, row: tuple[str, ...] | str,
                      question: str, paper: str, figure: str = "",
                      criterion: SuccessCriterion = PAPER_AUV) -> Outcome:
    """A summary row for one run judged by the success criterion, read from a table with
    the columns of the Case 2 criterion table (``max cross-track [m]``, ``final error
    [m]``, ``offset test: heading change [rad]``, ``offset test: change less its
    command's [rad]``, ``offset run cross-track [m]``, the
    heading deviation column and ``outcome``).

    Parameters
    ----------
    result : StudyResult
        The study; the table must be in ``result.tables``.
    stem : str
        The table.
    row : tuple of str, or str
        The run's leading cells.
    question, paper, figure : str
        As :class:`~auvctl.studies.Outcome`.
    criterion : SuccessCriterion, default PAPER_AUV
        The thresholds the run was judged by (written beside the numbers).

    Returns
    -------
    Outcome
    """
    tables = result.tables

    def cell(column: str) -> float | None:
        (t,) = [t.table for t in tables if t.stem == stem]
        col = next(c for c in t.columns if c.startswith(column))
        try:
            return table_cell(tables, stem, row, col)
        except InputError:  # an em dash: not run (the path was lost first)
            return None

    outcome = table_text(tables, stem, row, "outcome")
    xt, fe = cell("max cross-track"), cell("final error")
    change, off_xt = cell("offset test: heading change"), cell("offset run cross-track")
    follow = cell("offset test: change less")
    dev = cell("max |heading - its command|")
    ours = f"cross-track {format_value(xt, 3)} m"
    parts = [f"path: cross-track {format_value(xt, 3)} m (bound {criterion.max_cross_track:g}"
             f"), final error {format_value(fe, 2)} m (bound {criterion.final_error:g})"]
    if change is None:
        parts.append("heading: offset test not run (path lost)")
    else:
        lo, hi = OFFSET_RAD - OFFSET_TOLERANCE_RAD, OFFSET_RAD + OFFSET_TOLERANCE_RAD
        ours += (f"; heading followed {format_value(follow, 2)} rad of a {OFFSET_RAD:g} rad "
                 "offset of its command")
        heading = (f"heading: followed {format_value(follow, 2)} rad of a {OFFSET_RAD:g} rad "
                   f"offset of its command (controlled: {lo:g}-{hi:g}; it moved "
                   f"{format_value(change, 2)} rad, the rest is its own command's change; "
                   f"offset run cross-track {format_value(off_xt, 2)} m, bound "
                   f"{OFFSET_CROSS_TRACK_M:g})")
        if dev is not None and criterion.max_heading_deviation is not None:
            heading += (f", at most {format_value(dev, 2)} rad from its command (bound "
                        f"{criterion.max_heading_deviation:g})")
        parts.append(heading)
    return Outcome(question, paper, ours, outcome_words(outcome), outcome == "pass",
                   "; ".join(parts) + ".", stem, figure)


def _findings(result: StudyResult) -> None:
    """The strategies' rows of the report's summary, from the criterion table."""
    result.criterion = criterion_text()
    for label, name, overrides in CRITERION_RUNS:
        paper = (_PAPER_CASE2 if name == "paper-case2" and not overrides  # the paper's own
                 else "not in the paper (a strategy auvctl adds)")
        result.outcomes.append(criterion_outcome(
            result, "case2_criterion", label, f"Strategies (Case 2): {label}", paper,
            figure="ftc_heading" if name == "paper-case2-ftc" else ""))
