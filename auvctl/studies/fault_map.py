"""Study: the fault-tolerance map -- every set of at most two failed thrusters of the paper's
AUV and of the BlueROV2 Heavy, flown with each strategy."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..campaign import parse_campaign, run_campaign
from ..config import read_toml, resolve_file
from ..controller import ControllerGains
from ..exceptions import ParameterError
from ..linear.loop import linearize_loop
from ..linear.loop_tables import loop_margins_table
from ..linear.lqr_loop import lqr_margins_table, lqr_stability_table
from ..params import load_vehicle
from ..plotting._style import save_figure
from ..plotting.fault_tolerance import fault_map_plot
from ..scenario import load_scenario
from ..strategy import STRATEGIES
from ..success import OUTCOMES, row_outcome
from ..tables import Table
from . import FigureOut, StudyResult, TableOut, Tally, count_runs, outcome_words

__all__ = ["TITLE", "run", "CAMPAIGNS", "map_table", "outcome_tally"]

TITLE = "Fault-tolerance map: which faults each strategy survives"

#: The built-in campaigns of the map, one per vehicle.
CAMPAIGNS = ("fault-map-paper", "fault-map-bluerov2")

#: Fault sets of the quick version (per campaign).
_QUICK_SETS = {"fault-map-paper": [["T1", "T4"]],
               "fault-map-bluerov2": [["T1", "T4"]]}


def map_table(rows: list[dict], strategies: list[str], caption: str) -> Table:
    """One row per fault set and strategy: the numbers of the success criterion and the
    outcome (:mod:`auvctl.success`).

    Long format (the heat map is the matrix view of the same numbers), so the table stays
    the same width whatever the number of strategies.

    Parameters
    ----------
    rows : list of dict
        Campaign rows.
    strategies : list of str
        Order of the strategies within each fault set.
    caption : str
    """
    index = {(r["fault_set"], r["strategy"]): r for r in rows}
    sets = list(dict.fromkeys(r["fault_set"] for r in rows))
    table = Table(["fault set", "strategy", "max cross-track [m]", "final error [m]",
                   "finished at [s]", "offset test: heading change [rad]",
                   "offset test: change less its command's [rad]",
                   "max |heading - its command| from 60 s after the fault [rad]",
                   "outcome"], caption=caption)
    for fs in sets:
        for s in strategies:
            r = index.get((fs, s))
            if r is None:
                continue
            if r["status"] != "ok":
                table.add_row([fs, s, None, None, None, None, None, None, row_outcome(r)])
                continue
            table.add_row([fs, s, r["max_cross_track_m"], r["final_position_error_m"],
                           r.get("finish_time_s"), r.get("offset_heading_change_rad"),
                           r.get("offset_heading_follow_rad"),
                           r.get("max_heading_deviation_rad"), row_outcome(r)])
    return table


def outcome_tally(table: Table, strategies: list[str] | None = None) -> Table:
    """How many fault sets end in each outcome, per strategy, counted from the ``outcome``
    column of a :func:`map_table`.

    One column per outcome of :data:`auvctl.success.OUTCOMES` in its order (an outcome the
    criterion adds gets its column), the ``error`` column only where a run stopped with
    one, and any outcome found in the table but not in that list after them, so no run
    goes uncounted; then, apart, ``not run``: fault sets in which the campaign did not fly
    the strategy (shown only where there are some).

    Parameters
    ----------
    table : Table
        The map table.
    strategies : list of str, optional
        The strategies to count, in order (default: those of the table); one the table
        does not have counts every fault set as not run.

    Returns
    -------
    Table
    """
    i_f, i_s = table.columns.index("fault set"), table.columns.index("strategy")
    i_o = table.columns.index("outcome")
    found = [r[i_o] for r in table.rows]
    outcomes = [o for o in OUTCOMES if o != "error" or "error" in found]
    outcomes += [o for o in dict.fromkeys(found) if o not in outcomes]
    if strategies is None:
        strategies = list(dict.fromkeys(r[i_s] for r in table.rows))
    n_sets = len({r[i_f] for r in table.rows})
    mine = {s: [r[i_o] for r in table.rows if r[i_s] == s] for s in strategies}
    missing = any(len(m) < n_sets for m in mine.values())
    counts = Table(["strategy", *(f"{outcome_words(o)} [count]" for o in outcomes),
                    *(["not run [count]"] if missing else []), "fault sets [count]"])
    for s in strategies:
        counts.add_row([s, *(mine[s].count(o) for o in outcomes),
                        *([n_sets - len(mine[s])] if missing else []), n_sets])
    return counts


def _gains_table() -> Table:
    """The BlueROV2 mission's gains against the paper's: margins at 10 Hz (linear loop)."""
    v = load_vehicle("bluerov2-heavy")
    mission = load_scenario("bluerov2-mission").gains
    rows = []
    for label, g in (("paper's (k_v = k_w = 1000)", ControllerGains()),
                     (f"mission's (k_v = {mission.k_v:g}, k_w = {mission.k_w:g})", mission)):
        loop = linearize_loop(v, gains=g)
        t = loop_margins_table(loop, period=0.1)
        for r in t.rows:
            rows.append([label, r[0], r[2], r[4], r[7]])
    return Table(["gains", "loop", "gain margin [-]", "phase margin [deg]",
                  "delay margin [s]"],
                 caption="BlueROV2 Heavy at hover, each loop broken at the plant input with "
                         "the others closed, 10 Hz zero-order hold and thruster lag "
                         "(auvctl.linear): the paper's gains are unstable on this 13.5 kg "
                         "vehicle (gain margins below 1); the mission's are chosen for gain "
                         "margin >= 2.5 and phase margin >= 60 deg in every loop.",
                 rows=rows)


def _lqr_sets(m: int, quick: bool) -> list[tuple[int, ...]]:
    """Health states of the LQR tables: healthy, every single and pair of failed thrusters
    (quick: healthy and the first pair)."""
    from itertools import combinations

    if quick:
        return [(), (0, 3)]
    return [()] + [(i,) for i in range(m)] + list(combinations(range(m), 2))


def run(out: Path, quick: bool = False,
        progress: Callable[[str], None] | None = None) -> StudyResult:
    """Run both map campaigns and draw the heat maps.

    Runs already recorded in ``out/<campaign>`` by the same campaign are reused (remove the
    folder to redo them).

    Parameters
    ----------
    out : pathlib.Path
        Folder to write into (exists).
    quick : bool, default False
        One fault set per vehicle (T1 and T4) instead of 21 and 36.
    progress : callable, optional
        Called with ``"<campaign>: done/total runs"`` after each run.

    Returns
    -------
    StudyResult
    """
    strategies = list(STRATEGIES)
    result = StudyResult(
        key="fault_map", title=TITLE,
        intro="Every set of at most two failed thrusters (21 for the paper's AUV, 36 for the "
              f"BlueROV2 Heavy), each flown with {len(strategies)} strategies "
              f"({', '.join(strategies)}; auvctl.strategy). Outcome: the one success "
              "criterion (auvctl.success; docs, 'The success criterion'): the path kept "
              "(paper's AUV: cross-track <= 0.1 m over the mission, final error <= 0.01 m, "
              "inside it by the end; BlueROV2: 0.3 m, 0.1 m) and the heading kept within "
              "0.1 rad of the strategy's own command from 60 s after the fault -- counted "
              "only where the offset test shows that the strategy controls its heading in "
              "that fault set (with its heading command raised by 0.15 rad from 60 s after "
              "the fault, the heading follows the offset: its change less the change of "
              "the strategy's own command is 0.15 +- 0.05 rad, median over the 70-190 s "
              "after, with cross-track <= 0.3 m); otherwise 'heading not controlled'. A "
              "strategy "
              "that cannot act for a fault set refuses it: 'not applicable'.")
    gains = _gains_table()
    gains.save(out / "bluerov2_gains")
    result.tables.append(TableOut("bluerov2_gains", gains))
    if progress is not None:
        progress("reconfigurable LQR: margins per health state")
    for vname, sets in (("paper-auv", _lqr_sets(6, quick)), ("bluerov2-heavy",
                                                            _lqr_sets(8, quick))):
        v = load_vehicle(vname)
        key = f"lqr_stability_{vname.split('-')[0]}"
        t = lqr_stability_table(v, sets, name=key)
        t.save(out / key)
        result.tables.append(TableOut(key, t))
    margins = lqr_margins_table(load_vehicle("paper-auv"), [(), (3,), (0, 3)],
                                name="lqr_margins_case2")
    margins.caption = ("Case 2's health states (none, T4, T1+T4): " + margins.caption)
    margins.save(out / "lqr_margins_case2")
    result.tables.append(TableOut("lqr_margins_case2", margins))
    for name in CAMPAIGNS:
        path = resolve_file("campaigns", name)
        doc = read_toml(path)
        if quick:
            doc["faults"] = {"sets": _QUICK_SETS[name], "times": doc["faults"]["times"],
                             "kinds": doc["faults"]["kinds"]}
        camp = parse_campaign(doc, path.name + (" (quick)" if quick else ""), path.parent,
                              str(path))
        on_row = count_runs(progress, name, len(camp))
        try:  # runs already recorded in out/<campaign> by the same campaign are reused
            res = run_campaign(camp, out / name, resume=True, on_row=on_row)
        except ParameterError:  # the folder holds another campaign's runs
            res = run_campaign(camp, out / name, overwrite=True, on_row=on_row)
        rows = list(res.rows)
        vehicle = "paper's AUV" if name.endswith("paper") else "BlueROV2 Heavy"
        n_sets = len({r["fault_set"] for r in rows})
        fig = fault_map_plot(rows, strategies, title=f"{vehicle}: {n_sets} set"
                             f"{'s' * (n_sets != 1)} of failed thrusters × "
                             f"{len(strategies)} strategies")
        save_figure(fig, out / f"{name}_heatmap")
        result.figures.append(FigureOut(
            f"{name}_heatmap", f"{vehicle}, {n_sets} fault sets: max cross-track, final error "
            "and max heading deviation from the strategy's own command from 60 s after the "
            "fault (colour: log scale; n.c.: the heading is not controlled, offset test; "
            "'not run': the campaign does not fly that strategy), and the outcome. The "
            "summary counts the outcomes per strategy."))
        table = map_table(rows, strategies, f"{vehicle}: per fault set and strategy")
        table.save(out / f"{name}_table")
        result.tables.append(TableOut(f"{name}_table", table))
        bounds = camp.runs[0].success if len(camp) else {}
        path = (f" (path: cross-track ≤ {bounds['max_cross_track']:g} m, final error ≤ "
                f"{bounds['final_error']:g} m)"
                if bounds.get("max_cross_track") is not None and "final_error" in bounds
                else "")
        result.tallies.append(Tally(
            f"Fault-tolerance map, {vehicle}: outcomes of the {n_sets} fault set"
            f"{'s' * (n_sets != 1)} per strategy{path}", outcome_tally(table, strategies),
            f"{name}_heatmap"))
        failed = [r for r in rows if r["status"] not in ("ok", "not applicable")]
        if failed:
            result.intro += (f" {vehicle}: {len(failed)} runs stopped with an error (listed "
                             "in the table as 'error').")
    return result
