"""Study: fault campaigns over the paper's mission.

Three built-in campaigns: every single and double horizontal fault at five times with the
pseudo-inverse and the QP (``horizontal-faults``); the same fault sets with the allocator
learning of the fault 0-20 s late (``detection-delay``); and the library's physical fault
kinds with the current-based detector against the oracle (``detector-closed-loop``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..campaign import (
    Campaign,
    errors_by_fault_set,
    parse_campaign,
    run_campaign,
    success_by_delay,
    summarize,
)
from ..config import read_toml, resolve_file
from ..plotting._style import save_figure
from ..plotting.campaign import campaign_error_plot, success_delay_plot
from ..tables import Table
from . import FigureOut, StudyResult, TableOut, count_runs

__all__ = ["TITLE", "run", "detector_summary"]

TITLE = "Fault campaigns: every horizontal fault set, fault time and detection delay"

#: What the quick version keeps of each built-in campaign (``[section, key] = values``).
_QUICK = {
    "horizontal-faults": {("faults", "times"): [200.0]},
    "detection-delay": {("faults", "times"): [125.0],
                        ("axes", "detection_delays"): [0.0, 10.0]},
    "detector-closed-loop": {("faults", "thrusters"): ["T1", "T4"],
                             ("faults", "kinds"): ["dead", "lost_propeller", "fouled"]},
}


def _load(name: str, quick: bool) -> Campaign:
    path = resolve_file("campaigns", name)
    doc = read_toml(path)
    if quick:
        for (section, key), value in _QUICK[name].items():
            doc.setdefault(section, {})[key] = value
    return parse_campaign(doc, path.name + (" (quick)" if quick else ""), path.parent,
                          str(path))


def detector_summary(rows: list[dict]) -> Table:
    """Per fault kind and health estimate: success, errors and detection.

    Parameters
    ----------
    rows : list of dict
        Campaign rows with ``health`` in {"oracle", "detector"}.

    Returns
    -------
    Table
    """
    table = Table(["fault kind", "health estimate", "runs", "success rate [-]",
                   "max error after fault, max [m]", "detected [-]",
                   "detection delay, median [s]", "detection delay, max [s]",
                   "false alarms"],
                  caption="Physical fault kinds on T1-T4: the allocator's health from the "
                          "oracle (perfect and instant) or from the current-based detector. "
                          "A delay counts from the fault; a fault on a thruster that the "
                          "mission does not load is seen only once the thruster is asked "
                          "for thrust.")
    keys = sorted({(r["fault_kind"], r["health"]) for r in rows})
    for kind, health in keys:
        g = [r for r in rows if r["fault_kind"] == kind and r["health"] == health]
        ok = [r for r in g if r["status"] == "ok"]
        errs = [r["max_position_error_after_fault_m"] for r in ok]
        if health == "detector":
            det = [r for r in ok if not r["missed_detections"]]
            delays = [r["first_detection_delay_s"] for r in det
                      if r["first_detection_delay_s"] is not None]
            detected = len(det) / len(g) if g else math.nan
            dmed = float(np.median(delays)) if delays else math.nan
            dmax = max(delays) if delays else math.nan
            fa = sum(r["false_alarms"] or 0 for r in ok)
        else:
            detected, dmed, dmax, fa = 1.0, 0.0, 0.0, 0
        table.add_row([kind, health, len(g), sum(bool(r["success"]) for r in g) / len(g),
                       max(errs) if errs else math.nan, detected, dmed, dmax, fa])
    return table


def run(out: Path, quick: bool = False,
        progress: Callable[[str], None] | None = None) -> StudyResult:
    """Run the three campaigns into subfolders of ``out`` and summarise them.

    Parameters
    ----------
    out : pathlib.Path
        Folder to write into (exists).
    quick : bool, default False
        Fewer fault times, delays and kinds (about 40 runs instead of 268).
    progress : callable, optional
        Called with the campaign and its count of finished runs.

    Returns
    -------
    StudyResult
    """
    out = Path(out)
    res = StudyResult(
        key="campaign", title=TITLE,
        intro="Each run is the paper's 500 s mission (scenario paper-case1) with one set of "
              "failed horizontal thrusters from a fault time on. A run succeeds when the "
              "vehicle ends within 0.5 m of the end of the path and never strays more than "
              "2 m after the fault. The runs execute in parallel over local processes; "
              "each campaign's full table is campaign.csv in its subfolder.")

    # 1. Every single and double horizontal fault, pinv against the QP.
    hf = _load("horizontal-faults", quick)
    r1 = run_campaign(hf, out / hf.name, overwrite=True,
                      on_row=count_runs(progress, hf.name, len(hf)))
    ax = campaign_error_plot(errors_by_fault_set(r1.rows), limit=hf.runs[0].success["max_error"])
    save_figure(ax.figure, out / "max_error_by_fault_set")
    allocs = sorted({r["allocator"] for r in r1.rows})
    same = all(
        abs(a["max_position_error_after_fault_m"] - b["max_position_error_after_fault_m"])
        < 1e-6 for a, b in zip(
            sorted((r for r in r1.rows if r["allocator"] == allocs[0]),
                   key=lambda r: (r["fault_set"], r["fault_time_s"])),
            sorted((r for r in r1.rows if r["allocator"] == allocs[-1]),
                   key=lambda r: (r["fault_set"], r["fault_time_s"])), strict=True))
    res.figures.append(FigureOut(
        "max_error_by_fault_set",
        f"Largest position error after the fault, per set of failed thrusters, "
        f"{len(hf)} runs ({' and '.join(allocs)}). One failed thruster costs nothing on "
        "this path; losing both surge (T1+T2) or both sway (T3+T4) thrusters loses the "
        "path unless the fault comes after the last leg that needs that axis; a mixed pair "
        "(paper Eq. 23) tracks with up to about 0.7 m of error."
        + (" The two allocators give the same errors: the paper's slow mission never "
           "saturates a thruster, so the QP's bounds never act." if same else "")))
    t1 = summarize(r1.rows)
    t1.save(out / "horizontal_faults_summary")
    res.tables.append(TableOut("horizontal_faults_summary", t1))

    # 2. Success rate against the detection delay.
    dd = _load("detection-delay", quick)
    r2 = run_campaign(dd, out / dd.name, overwrite=True,
                      on_row=count_runs(progress, dd.name, len(dd)))
    save_figure(success_delay_plot(success_by_delay(r2.rows)), out / "success_vs_delay")
    res.figures.append(FigureOut(
        "success_vs_delay",
        "Share of runs reaching the end of the path (left) and the worst position error "
        "after the fault (right) against the delay between the fault and the allocator's "
        "reconfiguration (the failed thruster is allocated, and gives nothing, until "
        "then). On the paper's slow mission the delay costs centimetres: whether a double "
        "fault is survived depends on which axis it takes, not on when it is known."))
    t2 = Table(["failed thrusters [count]", "detection delay [s]", "runs", "success rate [-]",
                "max error after fault, max [m]"],
               caption="Detection-delay campaign, per number of failed thrusters.")
    for nf in sorted({r["n_faults"] for r in r2.rows}):
        for d in sorted({r["detection_delay_s"] for r in r2.rows}):
            g = [r for r in r2.rows if r["n_faults"] == nf and r["detection_delay_s"] == d]
            errs = [r["max_position_error_after_fault_m"] for r in g if r["status"] == "ok"]
            t2.add_row([nf, d, len(g), sum(bool(r["success"]) for r in g) / len(g),
                        max(errs) if errs else math.nan])
    t2.save(out / "detection_delay_summary")
    res.tables.append(TableOut("detection_delay_summary", t2))

    # 3. The detector in the loop against the oracle.
    dc = _load("detector-closed-loop", quick)
    r3 = run_campaign(dc, out / dc.name, overwrite=True,
                      on_row=count_runs(progress, dc.name, len(dc)))
    t3 = detector_summary(r3.rows)
    t3.save(out / "detector_closed_loop_summary")
    res.tables.append(TableOut("detector_closed_loop_summary", t3))
    return res
