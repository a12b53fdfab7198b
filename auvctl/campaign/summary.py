"""Campaign statistics: the summary table and the numbers the campaign figures draw.

Everything here is computed from the rows of a campaign table (dicts with the keys
:data:`~auvctl.campaign.rows.COLUMNS`); :mod:`auvctl.plotting.campaign` only draws it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..tables import Table

__all__ = [
    "FaultSetErrors",
    "DelayCurve",
    "fault_set_label",
    "fault_set_order",
    "summarize",
    "errors_by_fault_set",
    "success_by_delay",
]

Row = Mapping[str, Any]


def fault_set_label(row: Row) -> str:
    """The row's fault set as shown in tables and figures: ``"T1+T3"``, or ``"none"``.

    Parameters
    ----------
    row : mapping
        A campaign row.
    """
    return row["fault_set"] or "none"


def fault_set_order(labels: Iterable[str]) -> list[str]:
    """Fault-set labels sorted by number of failed thrusters, then by name (``none`` first).

    Parameters
    ----------
    labels : iterable of str
        Labels of :func:`fault_set_label` (repeats are dropped).

    Returns
    -------
    list of str
    """
    return sorted(set(labels), key=lambda s: (0 if s == "none" else len(s.split("+")), s))


def summarize(rows: Iterable[Row]) -> Table:
    """Summary per fault set and allocator (or strategy): runs, failures, success rate,
    worst errors.

    Success is the one criterion of :func:`auvctl.success.judge` (docs/fault_tolerance.rst,
    "The success criterion") with the campaign's thresholds, as in the rows.

    Parameters
    ----------
    rows : iterable of dict
        Campaign rows.

    Returns
    -------
    Table
        Columns: fault set, allocator (``strategy`` when the campaign varies strategies),
        runs, failed, runs where the strategy does not apply (refused the vehicle or the
        fault set; neither failed nor successful), success rate [-] (of all runs), runs
        whose heading was not controlled (offset test; 0 where the criterion does not
        judge the heading), max and median of the max
        position error after the fault [m], max final error [m].
    """
    rows = list(rows)
    by = "strategy" if any(r.get("strategy") for r in rows) else "allocator"
    groups: dict[tuple[str, str], list[Row]] = {}
    for r in rows:
        groups.setdefault((fault_set_label(r), r[by]), []).append(r)
    table = Table(["fault set", by, "runs", "failed", "not applicable", "success rate [-]",
                   "heading not controlled", "max error after fault, max [m]",
                   "max error after fault, median [m]", "final error, max [m]"],
                  caption="Per fault set and " + by + ", over the other varied inputs: "
                          "share of runs that pass the success criterion (auvctl.success: "
                          "the path kept -- cross-track, final error, finish time, error "
                          "after the fault within the campaign's limits -- and, where the "
                          "campaign judges it, the heading kept; a heading that fails the "
                          "offset test is 'not controlled'; a strategy that cannot act for "
                          "the vehicle or fault set is 'not applicable', counted apart), and "
                          "the position errors.")
    rank = {fs: k for k, fs in enumerate(fault_set_order(fs for fs, _ in groups))}
    for key in sorted(groups, key=lambda k: (rank[k[0]], k[1])):
        g = groups[key]
        ok = [r for r in g if r["status"] == "ok"]
        errs = [r["max_position_error_after_fault_m"] for r in ok]
        finals = [r["final_position_error_m"] for r in ok]
        refused = sum(r["status"] == "not applicable" for r in g)
        table.add_row([key[0], key[1], len(g), len(g) - len(ok) - refused, refused,
                       sum(bool(r["success"]) for r in g) / len(g),
                       sum(r.get("heading_verdict") == "not controlled" for r in g),
                       max(errs) if errs else math.nan,
                       float(np.median(errs)) if errs else math.nan,
                       max(finals) if finals else math.nan])
    return table


@dataclass(frozen=True)
class FaultSetErrors:
    """One error metric of every finished run, per fault set and allocator.

    Attributes
    ----------
    metric : str
        The column, e.g. ``"max_position_error_after_fault_m"`` [m].
    fault_sets : tuple of str
        Fault-set labels in :func:`fault_set_order`.
    allocators : tuple of str
        Allocator names, sorted.
    values : dict
        ``{(allocator, fault set): [metric of each run with status "ok"]}`` [m]; only
        pairs with at least one value.
    failed : frozenset of (str, str)
        ``(allocator, fault set)`` pairs with at least one failed run.
    """

    metric: str
    fault_sets: tuple[str, ...]
    allocators: tuple[str, ...]
    values: dict[tuple[str, str], list[float]]
    failed: frozenset[tuple[str, str]]


def errors_by_fault_set(rows: Sequence[Row],
                        metric: str = "max_position_error_after_fault_m") -> FaultSetErrors:
    """Group a metric of the finished runs by allocator and fault set.

    Parameters
    ----------
    rows : sequence of dict
        Campaign rows.
    metric : str, default "max_position_error_after_fault_m"
        The column to collect.

    Returns
    -------
    FaultSetErrors
    """
    values: dict[tuple[str, str], list[float]] = {}
    failed = set()
    for r in rows:
        key = (r["allocator"], fault_set_label(r))
        if r["status"] != "ok":
            failed.add(key)
        elif r[metric] is not None:
            values.setdefault(key, []).append(r[metric])
    return FaultSetErrors(metric=metric,
                          fault_sets=tuple(fault_set_order(fault_set_label(r) for r in rows)),
                          allocators=tuple(sorted({r["allocator"] for r in rows})),
                          values=values, failed=frozenset(failed))


@dataclass(frozen=True)
class DelayCurve:
    """Success against the oracle's detection delay, for one number of failed thrusters and
    one allocator.

    Attributes
    ----------
    n_faults : int
        Number of failed thrusters.
    allocator : str
        Allocator name.
    delays : tuple of float
        Detection delays, increasing [s].
    success_rate : tuple of float
        Share of the runs at each delay that succeed [%].
    worst_error : tuple of float
        Largest max position error after the fault of the finished runs at each delay [m]
        (NaN if none finished).
    runs : int
        Runs at the first delay.
    """

    n_faults: int
    allocator: str
    delays: tuple[float, ...]
    success_rate: tuple[float, ...]
    worst_error: tuple[float, ...]
    runs: int


def success_by_delay(rows: Sequence[Row]) -> list[DelayCurve]:
    """Success rate and worst error after the fault per detection delay.

    Parameters
    ----------
    rows : sequence of dict
        Campaign rows; those without a ``detection_delay_s`` (detector and fault-free runs)
        are left out.

    Returns
    -------
    list of DelayCurve
        One per (number of failed thrusters, allocator), in that order.
    """
    groups: dict[tuple[int, str], dict[float, list[Row]]] = {}
    for r in rows:
        if r["detection_delay_s"] is None:
            continue
        g = groups.setdefault((r["n_faults"], r["allocator"]), {})
        g.setdefault(float(r["detection_delay_s"]), []).append(r)
    curves = []
    for (nf, alloc), g in sorted(groups.items()):
        d = sorted(g)
        curves.append(DelayCurve(
            n_faults=nf, allocator=alloc, delays=tuple(d),
            success_rate=tuple(100 * np.mean([bool(r["success"]) for r in g[x]]) for x in d),
            worst_error=tuple(max((r["max_position_error_after_fault_m"] for r in g[x]
                                   if r["status"] == "ok"), default=np.nan) for x in d),
            runs=len(g[d[0]])))
    return curves
