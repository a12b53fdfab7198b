"""Study: the Case 2 sweep as a grid -- which readings of what the paper leaves open put
the errors inside Fig. 12's ranges."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..campaign import parse_campaign, run_campaign
from ..config import read_toml, resolve_file
from ..envelopes import ERROR_MEASURES, PaperEnvelope, load_paper_envelopes
from ..exceptions import ParameterError
from ..plotting._style import save_figure
from ..plotting.fault_tolerance import sweep_grid_plot
from ..tables import Table
from . import FigureOut, Outcome, StudyResult, TableOut, count_runs

__all__ = ["TITLE", "run", "CAMPAIGN", "DOFS", "envelope_ratios", "inside", "grid_axes",
           "sweep_table", "conclusion", "sweep_outcome"]

TITLE = "Case 2 swept as a grid: which settings reach Fig. 12's ranges"

#: The built-in campaign of the sweep.
CAMPAIGN = "case2-sweep"

#: The panels of Fig. 12 the sweep judges: position and heading (the question is why the
#: paper's heading stays small). Pitch and roll are listed beside them: their 5e-4 rad
#: ranges are below our corner spikes in every run, Case 1 included (docs/fault_tolerance.rst).
DOFS = ("x", "y", "z", "psi")

#: One entry per axis of the quick grid: the first entry of each axis but the first
#: (reference motion, both kept), and v_max 0.1 with w_max 0.05 (the combination found
#: inside).
_QUICK = {1: "v_max 0.1", 2: "w_max 0.05", 3: "yaw weight 1"}


def _column(dof: str, measure: str) -> str:
    if dof == "psi":
        return "max_abs_heading_error_rad"
    return f"max_abs_{'path_' if measure == 'path' else ''}error_{dof}_m"


def envelope_ratios(row: Mapping[str, Any], envelope: PaperEnvelope, measure: str
                    ) -> dict[str, float]:
    """``max |error| / axis range`` of each of :data:`DOFS`, and of pitch and roll.

    Parameters
    ----------
    row : mapping
        A campaign row.
    envelope : PaperEnvelope
        Fig. 12's.
    measure : {"point", "path"}
        Position error from the reference point or from the path.

    Returns
    -------
    dict
        ``{"x", "y", "z", "psi", "theta", "phi"}`` -> ratio [-].
    """
    if measure not in ERROR_MEASURES:
        raise ParameterError(f"error measure: expected one of {', '.join(ERROR_MEASURES)}, "
                             f"got {measure!r}")
    out = {d: float(row[_column(d, measure)]) / envelope.bound(d) for d in DOFS}
    out["theta"] = float(row["max_abs_pitch_error_rad"]) / envelope.bound("theta")
    out["phi"] = float(row["max_abs_roll_rad"]) / envelope.bound("phi")
    return out


def inside(row: Mapping[str, Any], envelope: PaperEnvelope, measure: str) -> bool:
    """Whether the x, y, z and heading errors of ``row`` (measured by ``measure``, see
    :func:`envelope_ratios`) are all inside the ranges of ``envelope``."""
    r = envelope_ratios(row, envelope, measure)
    return all(r[d] <= 1.0 for d in DOFS)


def grid_axes(doc: Mapping[str, Any]) -> list[list[str]]:
    """The labels of each axis of the ``setting_axes`` of the campaign document ``doc``."""
    return [[e["label"] for e in axis] for axis in doc["axes"]["setting_axes"]]


def sweep_table(rows: Sequence[Mapping[str, Any]], envelope: PaperEnvelope) -> Table:
    """One row per run: its settings, errors from the point and from the path, and whether
    each measure is inside Fig. 12's x, y, z and heading ranges.

    Parameters
    ----------
    rows : sequence of mapping
        Finished campaign rows, ``setting`` labels ``"<reference>, v_max .., w_max ..,
        yaw weight .."``.
    envelope : PaperEnvelope
    """
    t = Table(["reference", "v_max [m/s]", "w_max [rad/s]", "yaw weight [-]",
               "max |x|, |y|, |z| from the point [m]", "max |x|, |y|, |z| from the path [m]",
               "max |heading| [rad]", "max |pitch|, |roll| / Fig. 12 range [-]",
               "max cross-track [m]", "final error [m]", "inside (point)", "inside (path)"],
              caption=f"Case 2 (paper's pseudo-inverse) over the grid; inside = x, y, z and "
                      f"heading within {envelope.figure}'s axis ranges (x +-"
                      f"{envelope.bound('x'):g}, y +-{envelope.bound('y'):g}, z +-"
                      f"{envelope.bound('z'):g} m, heading +-{envelope.bound('psi'):g} rad), "
                      "with the position error taken from the reference point or from the "
                      "path.")
    for r in rows:
        ref, vm, wm, yw = (p.split(" ")[-1] if k else p
                           for k, p in enumerate(r["setting"].split(", ")))
        ratios = envelope_ratios(r, envelope, "point")
        t.add_row([ref, float(vm), float(wm), float(yw),
                   ", ".join(f"{r[_column(a, 'point')]:.3f}" for a in "xyz"),
                   ", ".join(f"{r[_column(a, 'path')]:.3f}" for a in "xyz"),
                   r["max_abs_heading_error_rad"],
                   f"{ratios['theta']:.1f}, {ratios['phi']:.1f}",
                   r["max_cross_track_m"], r["final_position_error_m"],
                   "yes" if inside(r, envelope, "point") else "no",
                   "yes" if inside(r, envelope, "path") else "no"])
    return t


def conclusion(rows: Sequence[Mapping[str, Any]], envelope: PaperEnvelope) -> str:
    """The sweep's conclusion in words: which of ``rows`` are inside ``envelope``, by
    measure."""
    parts = []
    for measure in ERROR_MEASURES:
        ok = [r for r in rows if inside(r, envelope, measure)]
        what = "reference point" if measure == "point" else "path"
        if not ok:
            parts.append(f"Error from the {what}: no combination of the {len(rows)} is inside "
                         "the x, y, z and heading ranges together.")
            continue
        heads = [r["max_abs_heading_error_rad"] for r in ok]
        parts.append(f"Error from the {what}: {len(ok)} of {len(rows)} inside ("
                     + _describe([r["setting"] for r in ok])
                     + f"), heading {min(heads):.3f}-{max(heads):.3f} rad.")
    return " ".join(parts)


def sweep_outcome(table: Table, envelope: PaperEnvelope, figure: str = "") -> Outcome:
    """The summary row of the sweep: how many combinations of :func:`sweep_table`'s
    ``table`` are inside ``envelope`` by each error measure, and which, counted from its
    ``inside`` columns.

    Parameters
    ----------
    table : Table
        The sweep table.
    envelope : PaperEnvelope
        Fig. 12's.
    figure : str, default ""
        Stem of the grid figure, for the link.

    Returns
    -------
    Outcome
    """
    c = table.columns
    n = len(table.rows)

    def setting(r: list) -> str:
        return (f"{r[0]}, v_max {r[c.index('v_max [m/s]')]:g}, w_max "
                f"{r[c.index('w_max [rad/s]')]:g}, yaw weight {r[c.index('yaw weight [-]')]:g}")

    inside_by, why = {}, []
    for measure, what in (("point", "the reference point"), ("path", "the path")):
        ok = [r for r in table.rows if r[c.index(f"inside ({measure})")] == "yes"]
        inside_by[measure] = len(ok)
        if not ok:
            why.append(f"from {what}: none")
            continue
        refs = list(dict.fromkeys(r[0] for r in ok))
        heads = [r[c.index("max |heading| [rad]")] for r in ok]
        why.append(f"from {what}: " + "; ".join(
            _describe([setting(r) for r in ok if r[0] == ref]) for ref in refs)
            + f" (heading {min(heads):.3f}-{max(heads):.3f} rad)")
    k, j = inside_by["point"], inside_by["path"]
    either = sum("yes" in (r[c.index("inside (point)")], r[c.index("inside (path)")])
                 for r in table.rows)
    ranges = (f"x, y, z within ±{envelope.bound('x'):g}, ±{envelope.bound('y'):g}, "
              f"±{envelope.bound('z'):g} m, heading within ±{envelope.bound('psi'):g} rad")
    return Outcome(
        f"{envelope.figure} (Case 2): which settings of the grid sweep reach its ranges",
        f"{envelope.figure}: {ranges} (settings not all stated)",
        f"{k} of {n} with the error from the point, {j} of {n} from the path",
        f"reached by {either} of {n} settings" if either else f"reached by none of {n}",
        bool(either), "Inside: " + "; ".join(why) + ".", "case2_sweep", figure)


def horizontal_end(overrides: Sequence[str]) -> float:
    """When the vehicle of ``paper-case2`` with ``overrides`` arrives (within the stepping
    radius) at the last waypoint before the ascent: the end of its horizontal motion [s]
    (NaN if it never does)."""
    from ..guidance.stepping import DEFAULT_RADIUS
    from ..scenario import load_scenario

    res = load_scenario("paper-case2", list(overrides)).run()
    d = np.linalg.norm(res.eta[:, :3] - res.waypoints[-2], axis=1)
    k = np.flatnonzero(d <= DEFAULT_RADIUS)
    return float(res.t[k[0]]) if k.size else float("nan")


def _describe(settings: Sequence[str]) -> str:
    """The settings as one product of axis values where they form one (``"waypoint steps
    x v_max 0.1, 0.2 x ..."``), else listed."""
    if len(settings) == 1:
        return settings[0]
    split = [s.split(", ") for s in settings]
    values = [list(dict.fromkeys(p[k] for p in split)) for k in range(len(split[0]))]
    if len(settings) == int(np.prod([len(v) for v in values])):
        return "every combination of " + " x ".join(
            v[0] if len(v) == 1 else v[0].rsplit(" ", 1)[0] + " "
            + ", ".join(x.rsplit(" ", 1)[-1] for x in v) for v in values)
    return "; ".join(settings)


def run(out: Path, quick: bool = False,
        progress: Callable[[str], None] | None = None) -> StudyResult:
    """Run the grid (``case2-sweep``) and judge every combination against Fig. 12.

    Runs already recorded in ``out/case2-sweep`` by the same campaign are reused (remove
    the folder to redo them).

    Parameters
    ----------
    out : pathlib.Path
        Folder to write into (exists).
    quick : bool, default False
        Two runs (both reference motions at ``v_max`` 0.1, ``w_max`` 0.05, yaw weight 1)
        instead of 72.
    progress : callable, optional
        Called with ``"case2-sweep: done/total runs"`` after each run.

    Returns
    -------
    StudyResult
    """
    env = load_paper_envelopes()["case2"]
    path = resolve_file("campaigns", CAMPAIGN)
    doc = read_toml(path)
    if quick:
        doc["axes"]["setting_axes"] = [
            axis if k == 0 else [e for e in axis if e["label"] == _QUICK[k]]
            for k, axis in enumerate(doc["axes"]["setting_axes"])]
    camp = parse_campaign(doc, path.name + (" (quick)" if quick else ""), path.parent,
                          str(path))
    folder = out / CAMPAIGN
    on_row = count_runs(progress, CAMPAIGN, len(camp))
    try:
        res = run_campaign(camp, folder, resume=True, workers=1, on_row=on_row)
    except ParameterError:  # the folder holds another campaign's runs
        res = run_campaign(camp, folder, overwrite=True, workers=1, on_row=on_row)
    rows = [r for r in res.rows if r["status"] == "ok"]
    axes = grid_axes(doc)
    ratios = {}
    for measure in ERROR_MEASURES:
        for r in rows:
            rr = envelope_ratios(r, env, measure)
            ratios[(r["setting"], measure)] = max(rr[d] for d in DOFS)
    fig = sweep_grid_plot(axes, ratios, title=f"Case 2 against {env.figure}: worst of x, y, "
                                             "z and heading, each over its axis range")
    save_figure(fig, out / "case2_sweep_grid")
    text = conclusion(rows, env)
    steps = next(a for a in doc["axes"]["setting_axes"][0] if a["label"] == "waypoint steps")
    ends = {}
    for entry in doc["axes"]["setting_axes"][1]:
        if progress is not None:
            progress(f"end of the horizontal motion, waypoint steps, {entry['label']}")
        ends[entry["label"]] = horizontal_end([*steps["set"], *entry["set"]])
    text += (" With the stepping reference the vehicle ends its horizontal motion (arrives "
             "at the last waypoint before the ascent) at "
             + ", ".join(f"{t:.0f} s ({k})" for k, t in ends.items())
             + ": before T1 fails at 200 s, so T2 and T3 never have to push horizontally "
               "and the coupling N = 0.47 T2 + 0.8 T3 never acts while the vehicle moves.")
    result = StudyResult(
        key="case2_sweep", title=TITLE,
        intro="Case 2 (T4 fails at 100 s, T1 at 200 s, the paper's pseudo-inverse) flown over "
              "a grid of what the paper leaves open: how the reference moves (a point at "
              "0.06 m/s, or the next waypoint, stepping when the vehicle arrives within "
              "0.1 m), v_max, w_max and the yaw weight of the allocation; each run's "
              "position error is taken both from the reference point and from the path. "
              + text)
    result.figures.append(FigureOut(
        "case2_sweep_grid", "Worst ratio of max |error| to Fig. 12's axis range over x, y, z "
        "and heading, per combination (rows: v_max, w_max; columns: yaw weight), for each "
        "reference motion and error measure; framed cells (ratio <= 1) are inside every one "
        "of those panels. " + text,
        f"{env.figure}: heading within +-{env.bound('psi'):g} rad; x, y, z within "
        f"+-{env.bound('x'):g}, +-{env.bound('y'):g}, +-{env.bound('z'):g} m."))
    table = sweep_table(rows, env)
    table.save(out / "case2_sweep")
    result.tables.append(TableOut("case2_sweep", table))
    result.outcomes.append(sweep_outcome(table, env, "case2_sweep_grid"))
    return result
