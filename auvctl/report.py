"""The report: run every study and write a self-contained folder of their results.

``auvctl report --out DIR`` calls :func:`build_report`. Each study writes into its own
subfolder ``DIR/<key>/``. ``DIR/index.html`` opens with the verdict: one row per claim of
the paper (Fig. 5's thrust, Figs. 9 and 12, the fault table, the fault-tolerant strategies)
with the paper's claim, our number (read from the study's table, never typed in), whether
it is reproduced and why in one line, each linked to its evidence; then the success
criterion of the fault-tolerance work, and the list of studies. Each study has its own page
``DIR/<key>/index.html`` (figures with captions and, where the paper shows the same thing,
the paper's statement beside ours, then every table with labelled headers), with
navigation back to the summary and to the other studies. The folder is self-contained:
the pages link only to files inside it (relative links, no script, no font or style from
the network), so ``DIR`` can be copied or zipped and opened offline. A study
that fails does not stop the others: its section says what went wrong, and
:func:`build_report` returns the failures so the CLI can exit non-zero.

The report is written into a staging folder of ours (``DIR/.auvctl/staging-*``) and
swapped into place at the end (:func:`auvctl._files.swap_into`): an interrupted run, or
one killed, leaves the previous report in ``DIR`` whole. A study that fails keeps the
previous run's good folder of that study (and the page says so); when every study fails,
nothing of the previous report is replaced. ``DIR`` is locked while a report is written
into it (a second report on the same folder is refused), and only the study folders and
``index.html`` are ever replaced.
"""

from __future__ import annotations

import datetime as _dt
import html
import inspect
import re
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ._files import (
    FolderLock,
    discard_scratch,
    remove_leftovers,
    scratch_folder,
    swap_into,
    write_text,
)
from ._version import __version__
from .studies import STUDIES, Finding, Outcome, StudyResult, TableOut, Tally, load_study
from .tables import Table

__all__ = ["ReportOutcome", "build_report", "write_index", "column_label", "table_labels"]

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 70rem; margin: 2rem auto;
       padding: 0 1rem; color: #222; line-height: 1.45; }
h1 { font-size: 1.7rem; } h2 { margin-top: 2.5rem; border-bottom: 1px solid #ddd; }
figure { margin: 1.5rem 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.95rem; color: #333; }
figcaption .paper { display: block; color: #555; font-style: italic; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; max-width: 100%; }
caption { caption-side: top; text-align: left; font-weight: 600; padding-bottom: 0.3rem; }
caption .note { display: block; font-weight: normal; font-size: 0.85rem; color: #555; }
td, th { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: right;
         vertical-align: top; }
th { overflow-wrap: break-word; }
td:first-child, th:first-child, td.text, th.text { text-align: left; }
.table-wrap { max-width: 100%; overflow-x: auto; }
.table-wrap.wide table { font-size: 0.75rem; }
table.comparisons { width: 100%; }
table.comparisons td, table.comparisons th { text-align: left; }
table.comparisons td.num { text-align: right; white-space: nowrap; }
table.comparisons td.note { width: 45%; }
details { margin: 1rem 0; } summary { cursor: pointer; font-weight: 600; }
th { background: #f4f4f4; } .failed { color: #a00; } nav li { margin: 0.2rem 0; }
.meta { color: #666; font-size: 0.9rem; }
nav.top { display: flex; flex-wrap: wrap; gap: 0.3rem 1rem; padding: 0.4rem 0;
          border-bottom: 1px solid #ddd; font-size: 0.9rem; }
nav.top a.here { font-weight: 700; color: #222; text-decoration: none; }
table.summary { width: 100%; font-size: 0.92rem; }
table.summary td, table.summary th { text-align: left; }
table.summary td.num { text-align: right; white-space: nowrap; }
table.summary td.text { min-width: 12rem; }
.verdict { font-weight: 700; padding: 0 0.3rem; border-radius: 3px; }
.verdict.yes { color: #fff; background: #0072B2; }
.verdict.no { color: #fff; background: #D55E00; }
.verdict.part { color: #222; background: #F0E442; }
h3 { font-size: 1.05rem; margin: 1.5rem 0 0.3rem; }
.criterion { border-left: 4px solid #0072B2; padding: 0.3rem 0.8rem; background: #f4f8fb; }
"""


#: Tables with more columns than this are set in a smaller font.
_WIDE_TABLE_COLUMNS = 10

#: Tables longer than this are folded (HTML ``<details>``) so the page stays readable.
_LONG_TABLE_ROWS = 20


@dataclass
class ReportOutcome:
    """What :func:`build_report` did.

    Attributes
    ----------
    index : pathlib.Path
        The HTML page.
    results : list of StudyResult
        The studies that finished.
    failures : dict
        Study key to error message, for those that did not.
    wall_time_s : float
        Total time [s].
    kept : list of str
        Failed studies whose folder from the previous report was kept.
    replaced : bool
        Whether anything was written into the report folder (False when every study
        failed over an existing report: the previous one is kept whole).
    """

    index: Path
    results: list[StudyResult] = field(default_factory=list)
    failures: dict[str, str] = field(default_factory=dict)
    wall_time_s: float = 0.0
    kept: list[str] = field(default_factory=list)
    replaced: bool = True


def build_report(out: Path, quick: bool = False, studies: list[str] | None = None,
                 progress: Callable[[str], None] | None = None,
                 on_step: Callable[[str, str], None] | None = None,
                 workers: int = 1) -> ReportOutcome:
    """Run the studies and write ``out/index.html``.

    Parameters
    ----------
    out : pathlib.Path
        Report folder (created if missing).
    quick : bool, default False
        Ask each study for its short version (used in CI).
    studies : list of str, optional
        Keys of the studies to run (default: all of :data:`auvctl.studies.STUDIES`).
    progress : callable, optional
        Called with each study's key when it has finished (the CLI advances a progress bar).
    on_step : callable, optional
        Called as ``on_step(key, message)`` when a study starts (message ``"started"``) and
        whenever it reports inner progress (e.g. ``"horizontal-faults: 37/100 runs"``); the
        study receives it as its ``progress`` argument.
    workers : int, default 1
        Studies run at once, each in its own process (1: one after the other in this
        process). The page lists them in the order of ``studies`` either way.

    Returns
    -------
    ReportOutcome

    Notes
    -----
    Everything is written into a staging folder ``out/.auvctl/staging-*`` first; only when
    every study has run are the study folders and ``index.html`` swapped into ``out``. If
    the call is interrupted (``KeyboardInterrupt``, SIGTERM through the CLI) or killed,
    ``out`` keeps the previous report whole; staging left over by a kill is removed by the
    next call (only folders of ours, which carry a marker file). A failed study's previous
    good folder is kept; if every study fails and ``out`` holds a report, nothing in it is
    replaced. ``out`` is locked meanwhile (:class:`~auvctl._files.FolderLock`).
    """
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with FolderLock(out, "a report"):
        remove_leftovers(out)  # from a killed run: ours only, and nobody else writes here
        return _build_locked(out, start, quick, studies, progress, on_step, workers)


def _good_study_folder(folder: Path) -> bool:
    """Whether ``folder`` holds a study's results from an earlier report (not its failure)."""
    return folder.is_dir() and not folder.is_symlink() and not (folder / "error.txt").exists()


def _build_locked(out: Path, start: float, quick: bool, studies: list[str] | None,
                  progress: Callable[[str], None] | None,
                  on_step: Callable[[str, str], None] | None, workers: int) -> ReportOutcome:
    keys = list(dict.fromkeys(STUDIES if studies is None else studies))
    staging = scratch_folder(out, "staging")
    outcome = ReportOutcome(index=staging / "index.html")
    done: dict[str, StudyResult] = {}

    def record(key: str, result: StudyResult | None, error: str, tb: str) -> None:
        if result is not None:
            done[key] = result
        else:  # a failing study must not lose the others' results
            outcome.failures[key] = error
            try:
                write_text(staging / key / "error.txt", tb)
            except OSError:  # a full disk: the message is in the page and the outcome
                pass
        if progress is not None:
            progress(key)

    try:
        for key in keys:
            (staging / key).mkdir()
        if workers <= 1 or len(keys) <= 1:
            for key in keys:
                record(key, *_run_study(key, staging / key, quick, on_step))
        else:
            _run_parallel(keys, staging, quick, on_step, workers, record)
        outcome.results = [done[key] for key in keys if key in done]
        outcome.kept = [k for k in keys if k in outcome.failures
                        and _good_study_folder(out / k)]
        outcome.wall_time_s = time.perf_counter() - start
        if not outcome.results and outcome.kept:
            # Every study failed (a full disk, a broken install) over a report with good
            # studies: keep that report whole rather than a page of failures.
            outcome.replaced = False
            outcome.kept = [k for k in keys if _good_study_folder(out / k)]
            discard_scratch(staging)
            outcome.index = out / "index.html"
            return outcome
        write_index(outcome, quick)
        swap_into(staging, out, [*(k for k in keys if k not in outcome.kept), "index.html"])
    except BaseException:
        discard_scratch(staging)
        raise
    outcome.index = out / "index.html"
    return outcome


#: Studies in the order their findings appear in the summary (others follow, in report
#: order): the paper's figures, then the fault table, then the strategies.
_FINDINGS_ORDER = ("thruster", "paper_cases", "allocation", "fault_tolerance", "case2_sweep",
                   "fault_map")

#: Labels of table columns whose names are identifiers (the linear analysis writes them so,
#: for its JSON output), where the rule of :func:`column_label` would read badly.
_LABELS = {
    "M_ii": "M_ii: mass, inertia [kg, kg m²]",
    "N_ii": "N_ii: linear damping [N s/m, N m s/rad]",
    "G_ii": "G_ii: restoring stiffness [N/m, N m/rad]",
    "dT_dV_N_per_V": "dT/dV [N/V]",
    "dn_dV_rps_per_V": "dn/dV [rps/V]",
    "n_uncontrollable": "uncontrollable modes [count]",
    "closed_loop_stable": "closed loop stable",
    "dof": "DOF",
    "actuated_dofs": "actuated DOFs",
    "d_ii": "d_ii: linear damping [N s/m, N m s/rad]",
    "tau0": "τ0: demand at the operating point [N, N m]",
    "n_marginal_poles": "marginal poles [count]",
    "max_rel_mismatch": "max relative mismatch [-]",
    "pm_continuous_deg": "phase margin, continuous [deg]",
    # Columns that are labels already but lack their unit.
    "us per call": "time per call [µs]",
    "median us per call": "median time per call [µs]",
    "95th pct us per call": "95th percentile time per call [µs]",
    "runs": "runs [count]",
    "detected": "detected [count]",
    "missed": "missed [count]",
    "isolated": "isolated [count]",
    "false alarms": "false alarms [count]",
    "demands": "demands [count]",
    "fallbacks": "fallbacks [count]",
    "threshold scale": "threshold scale [-]",
    "ours / paper bound": "ours / paper bound [-]",
    "ours max |error|": "ours max |error| [m or rad]",
    "max |z| closed loop": "max |z| closed loop [-]",
    "max |z| design": "max |z| design [-]",
    "max |z| with lag": "max |z| with lag [-]",
    "in": "in channel",
}

#: Margins of a sampled loop named for JSON (``pm_zoh_0.1s_deg``): the kind, the period,
#: the unit.
_ZOH_MARGIN = re.compile(r"(pm|gm)_zoh_([0-9.]+)s_(deg|dB)")

#: Unit suffixes of identifier column names, longest first, and how a label writes them.
_UNIT_SUFFIXES = (
    ("_N_m_per_rad", "N m/rad"), ("_rps_per_V", "rps/V"), ("_N_per_V", "N/V"),
    ("_kg_m2", "kg m²"), ("_N_m_s", "N m s"), ("_rad_s", "rad/s"), ("_1_s", "1/s"),
    ("_m_s", "m/s"), ("_Nm", "N m"), ("_dB", "dB"), ("_deg", "deg"), ("_rps", "rps"),
    ("_rad", "rad"), ("_pct", "%"), ("_s", "s"), ("_N", "N"), ("_V", "V"), ("_m", "m"),
    ("_J", "J"), ("_A", "A"),
)

#: Dimensionless identifier columns (labelled ``[-]``).
_DIMENSIONLESS = {"gain_margin", "zeta", "zeta_eig", "zeta_coupled", "zeta_decoupled",
                  "lag_scale", "dof_share"}

#: Words of identifier names written as the docs write them.
_WORDS = {"tau": "τ", "omega_n": "ω_n", "zeta": "ζ", "w_gc": "ω_gc", "w_pc": "ω_pc",
          "eig": "eigenvalue", "dofs": "DOFs", "dof": "DOF"}


def column_label(name: str) -> str:
    """The label a reader sees for a table column: words and a unit in brackets.

    Column names that are already labels (``"max |x| [m]"``) are kept; identifiers
    (``tau_formula_s``, ``omega_n_rad_s``, ``V0_V``), as the linear analysis names its
    columns for JSON, become ``"τ formula [s]"``, ``"ω_n [rad/s]"``, ``"V0 [V]"``.

    Parameters
    ----------
    name : str
        A column name of a :class:`~auvctl.tables.Table`.

    Returns
    -------
    str
    """
    if name in _LABELS:
        return _LABELS[name]
    zoh = _ZOH_MARGIN.fullmatch(name)
    if zoh:
        kind = "phase margin" if zoh.group(1) == "pm" else "gain margin"
        return f"{kind}, ZOH {zoh.group(2)} s [{zoh.group(3)}]"
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)+|zeta", name):
        return name  # a label already (or a one-word name: "mode", "rank")
    unit = "-" if name in _DIMENSIONLESS else ""
    stem = name
    if not unit:
        for suffix, written in _UNIT_SUFFIXES:
            if stem.endswith(suffix) and len(stem) > len(suffix):
                stem, unit = stem[:-len(suffix)], written
                break
    for word, written in sorted(_WORDS.items(), key=lambda kv: -len(kv[0])):
        stem = re.sub(rf"(?<![A-Za-z0-9]){word}(?![A-Za-z0-9])", written, stem)
    words = " ".join(w for w in re.split(r"(?<!ω)_", stem) if w)
    return f"{words} [{unit}]" if unit else words


def _breakable_headers(table_html: str) -> str:
    """Let column names such as ``omega_n_coupled_rad_s`` wrap after each underscore."""
    return re.sub(r"<th>([^<]*)</th>",
                  lambda m: "<th>" + m.group(1).replace("_", "_<wbr>") + "</th>", table_html)


#: How long each study takes, in seconds, as measured by ``auvctl report --quick
#: --workers 1`` on 2 cores (2026-12-18, load average 4-14, so the absolute values are
#: slow; the full report's order is about the same: allocation_methods, fault_map, linear
#: and campaign are its longest). Only the order is used: :func:`longest_first`.
STUDY_SECONDS: dict[str, float] = {
    "fault_map": 205.0, "fault_tolerance": 135.0, "campaign": 70.0, "linear": 64.0,
    "allocation_methods": 63.0, "detection": 62.0, "paper_cases": 54.0, "thruster": 24.0,
    "allocation": 11.0, "case2_sweep": 11.0, "bluerov2_t200": 10.0,
}


def longest_first(keys: list[str]) -> list[str]:
    """The studies in the order to start them on parallel workers: the longest first
    (:data:`STUDY_SECONDS`; a study without a recorded time first of all, as it may be
    long), so that no long study starts last and leaves the other workers idle (the
    longest-processing-time rule of list scheduling, Graham 1969)."""
    longest = max(STUDY_SECONDS.values())
    return sorted(keys, key=lambda k: -STUDY_SECONDS.get(k, 2.0 * longest))


def _run_study(key: str, folder: Path, quick: bool,
               on_step: Callable[[str, str], None] | None
               ) -> tuple[StudyResult | None, str, str]:
    """Run one study; return ``(result, "", "")`` or ``(None, error, traceback)``."""
    try:
        study = load_study(key)
        if on_step is None:
            return study.run(folder, quick=quick), "", ""
        on_step(key, "started")
        if "progress" not in inspect.signature(study.run).parameters:
            return study.run(folder, quick=quick), "", ""  # a study without inner progress
        return study.run(folder, quick=quick,
                         progress=lambda message: on_step(key, message)), "", ""
    except Exception as exc:  # noqa: BLE001 - reported as the study's failure
        return None, f"{type(exc).__name__}: {exc}", traceback.format_exc()


def _run_parallel(keys: list[str], out: Path, quick: bool,
                  on_step: Callable[[str, str], None] | None, workers: int,
                  record: Callable[[str, StudyResult | None, str, str], None]) -> None:
    """Run the studies over ``workers`` processes, the longest first (:func:`longest_first`);
    their progress comes back by a queue."""
    import multiprocessing
    import os
    import queue as queue_module
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from multiprocessing.managers import SyncManager

    from .campaign.runner import watch_parent

    ctx = multiprocessing.get_context("forkserver")
    # The workers fork from a server that has imported the studies' common code and loaded
    # the compiled closed loop once.
    ctx.set_forkserver_preload(["auvctl.report", "auvctl.campaign.preload"])
    # The queue's server and the workers watch this process: killed with SIGKILL, it
    # leaves none of them behind (auvctl.campaign.runner.watch_parent).
    manager = SyncManager(ctx=ctx)
    manager.start(watch_parent, (os.getpid(),))
    with manager:
        messages = manager.Queue() if on_step is not None else None
        put = None if messages is None else _Forward(messages)

        def drain() -> None:
            while messages is not None:
                try:
                    key, message = messages.get_nowait()
                except queue_module.Empty:
                    return
                on_step(key, message)  # type: ignore[misc]

        with ProcessPoolExecutor(max_workers=min(workers, len(keys)), mp_context=ctx,
                                 initializer=watch_parent, initargs=(os.getpid(),)) as pool:
            futures = {pool.submit(_run_study, key, out / key, quick, put): key
                       for key in longest_first(keys)}
            pending = set(futures)
            while pending:
                finished, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                drain()
                for fut in finished:
                    key = futures[fut]
                    try:
                        result = fut.result()
                    except Exception as exc:  # noqa: BLE001 - the worker process died
                        result = (None, f"{type(exc).__name__}: {exc}", repr(exc))
                    record(key, *result)
            drain()


class _Forward:
    """``on_step`` for a study in another process: puts ``(key, message)`` on a queue."""

    def __init__(self, messages: object) -> None:
        self.messages = messages

    def __call__(self, key: str, message: str) -> None:
        self.messages.put((key, message))  # type: ignore[attr-defined]


def _figure_html(fig, prefix: str = "") -> str:
    """A figure with its caption; ``prefix`` is the path from the page to the study folder."""
    paper = (f'<span class="paper">Paper: {html.escape(fig.paper)}</span>' if fig.paper
             else "")
    return (f'<figure id="{fig.stem}"><a href="{prefix}{fig.stem}.svg">'
            f'<img src="{prefix}{fig.stem}.png" alt="{html.escape(fig.caption)}"></a>'
            f"<figcaption>{html.escape(fig.caption)}{paper}</figcaption></figure>")


def _page(title: str, body: list[str]) -> str:
    return "\n".join(["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
                      "<meta name='viewport' content='width=device-width, initial-scale=1'>",
                      f"<title>{html.escape(title)}</title>", f"<style>{_CSS}</style>",
                      "</head><body>", *body, "</body></html>"])


def _nav(keys: list[str], titles: dict[str, str], here: str | None) -> str:
    """The bar at the top of every page: the summary, then each study by its key."""
    up = "" if here is None else "../"
    items = [f"<a href='{up}index.html'{' class=here' if here is None else ''}>"
             "Summary</a>"]
    for key in keys:
        cls = " class='here'" if key == here else ""
        items.append(f"<a href='{up}{key}/index.html'{cls} title='{html.escape(titles[key])}'>"
                     f"{html.escape(key.replace('_', ' '))}</a>")
    return "<nav class='top' aria-label='pages'>" + "".join(items) + "</nav>"


def _findings_table(findings: list[tuple[str, Finding | Outcome]], from_summary: bool) -> str:
    """The verdict table: claim, our number, verdict and why, each row linked."""
    rows = []
    for key, f in findings:
        target = f"#{f.figure}" if f.figure else f"#table-{f.table}"
        href = (f"{key}/index.html" if from_summary else "") + target
        if isinstance(f, Finding):
            verdict = ("<span class='verdict yes'>reproduced</span>" if f.reproduced
                       else "<span class='verdict no'>differs</span>")
        else:  # words of the success criterion, or a count
            cls = {True: "yes", False: "no", None: "part"}[f.good]
            verdict = f"<span class='verdict {cls}'>{html.escape(f.verdict)}</span>"
        ours = "num" if isinstance(f, Finding) else "text"  # a number, or words with them
        rows.append(f"<tr><td><a href='{href}'>{html.escape(f.question)}</a></td>"
                    f"<td>{html.escape(f.paper)}</td>"
                    f"<td class='{ours}'>{html.escape(f.ours)}</td>"
                    f"<td>{verdict}</td><td>{html.escape(f.why)}</td></tr>")
    return ("<div class='table-wrap'><table class='summary'><thead><tr><th>question</th>"
            "<th>the paper</th><th>auvctl</th><th>verdict</th><th>why</th></tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table></div>")


def _tally_html(key: str, t: Tally, from_summary: bool) -> str:
    """A count table of the summary under its linked title."""
    href = (f"{key}/index.html" if from_summary else "") + f"#{t.link}"
    table = replace(t.table, columns=[column_label(c) for c in t.table.columns], caption="")
    return (f"<h3><a href='{href}'>{html.escape(t.title)}</a></h3>"
            f"<div class='table-wrap'>{_breakable_headers(table.to_html())}</div>")


#: Labels of columns whose unit depends on the table (one name, two meanings).
_TABLE_LABELS = {
    ("vehicle_small_signal", "step"): "step [N or N m]",
    ("loop_small_signal", "step"): "step [m or rad]",
}


def table_labels(stem: str, table: Table) -> list[str]:
    """The labels of ``table``'s columns as the report shows them: :func:`column_label`
    of each, the table's own where a name means different things in different tables, and
    ``[count]`` after a label without a unit whose cells are all whole numbers (how many
    runs, detections, failures).

    Parameters
    ----------
    stem : str
        The table's stem (its file name).
    table : Table

    Returns
    -------
    list of str
    """
    labels = []
    for k, c in enumerate(table.columns):
        label = _TABLE_LABELS.get((stem, c)) or column_label(c)
        cells = [r[k] for r in table.rows if r[k] is not None]
        if (cells and "[" not in label and label not in ("rank", "DOF")
                and all(isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)
                        for v in cells)):
            label += " [count]"
        labels.append(label)
    return labels


def _table_html(t: TableOut) -> str:
    table = replace(t.table, columns=table_labels(t.stem, t.table))
    # Text wraps at spaces, numbers never break; a table of many columns is set smaller so
    # it fits a page, and only scrolls on its own on a narrow screen.
    wide = " wide" if len(table.columns) > _WIDE_TABLE_COLUMNS else ""
    block = (f"<div class='table-wrap{wide}' id='table-{t.stem}'>"
             f"{_breakable_headers(table.to_html())}</div>")
    if len(table.rows) > _LONG_TABLE_ROWS:  # keep the page readable: fold long tables
        block = (f"<details><summary>{html.escape(table.caption or t.stem)} "
                 f"({len(table.rows)} rows)</summary>{block}</details>")
    return block + (f"<p class='meta'>Files: <a href='{t.stem}.csv'>CSV</a>, "
                    f"<a href='{t.stem}.md'>Markdown</a></p>")


def _study_page(r: StudyResult, keys: list[str], titles: dict[str, str]) -> str:
    parts = [_nav(keys, titles, r.key), f"<h1>{html.escape(r.title)}</h1>",
             f"<p>{html.escape(r.intro)}</p>"]
    if r.findings or r.outcomes:
        parts += ["<h2>Verdict</h2>",
                  _findings_table([(r.key, f) for f in [*r.findings, *r.outcomes]], False)]
    parts.extend(_tally_html(r.key, t, False) for t in r.tallies)
    if r.comparisons:
        rows = "".join(
            f"<tr><td>{html.escape(c.quantity)}</td>"
            f"<td class='num'>{html.escape(c.ours)}</td><td>{html.escape(c.paper)}</td>"
            f"<td class='note'>{html.escape(c.note)}</td></tr>"
            for c in r.comparisons)
        parts.append("<div class='table-wrap'><table class='comparisons'><caption>"
                     "Ours beside the paper"
                     "</caption><thead><tr><th>quantity</th><th>ours</th><th>paper</th>"
                     f"<th>note</th></tr></thead><tbody>{rows}</tbody></table></div>")
    if r.figures:
        parts.append("<h2>Figures</h2>")
        parts.extend(_figure_html(f) for f in r.figures)
    if r.tables:
        parts.append("<h2>Tables</h2>")
        parts.extend(_table_html(t) for t in r.tables)
    parts.append("<p><a href='../index.html'>Back to the summary</a></p>")
    return _page(f"auvctl report: {r.title}", parts)


def _failed_page(key: str, message: str, keys: list[str], titles: dict[str, str]) -> str:
    return _page(f"auvctl report: {key} failed", [
        _nav(keys, titles, key), f"<h1 class='failed'>{key}: failed</h1>",
        f"<p class='failed'>{html.escape(message)}</p>",
        "<p>Traceback: <a href='error.txt'>error.txt</a></p>",
        "<p><a href='../index.html'>Back to the summary</a></p>"])


def write_index(outcome: ReportOutcome, quick: bool) -> Path:
    """Write the report's summary ``index.html`` and each study's page beside it.

    The summary opens with the verdict table (every :class:`~auvctl.studies.Finding` of
    the studies, in report order), then the success criterion the studies judge fault
    tolerance by, then the list of studies (failed ones with their error). Each study's
    page is ``<key>/index.html`` in the study's folder.

    Parameters
    ----------
    outcome : ReportOutcome
        Results to show.
    quick : bool
        Whether the short versions ran (said at the top of the page).

    Returns
    -------
    pathlib.Path
        The summary page.
    """
    root = outcome.index.parent
    titles = {r.key: r.title for r in outcome.results}
    titles.update({key: f"{key}: failed" for key in outcome.failures})
    keys = [r.key for r in outcome.results] + list(outcome.failures)
    parts = [
        _nav(keys, titles, None),
        "<h1>auvctl report: thruster fault-tolerant control of the paper's AUV</h1>",
        f"<p class='meta'>Rauber et al., <em>A Strategy for Thruster Fault-Tolerant Control "
        f"applied to an AUV</em>, reproduced by auvctl {__version__}, "
        f"{_dt.datetime.now().strftime('%Y-%m-%d %H:%M')}, "
        f"{'quick version' if quick else 'full version'}, "
        f"{outcome.wall_time_s:.0f} s.</p>",
        "<section id='summary'><h2>Summary: the paper's claims against auvctl</h2>",
    ]
    # The paper's figures in its order, then the fault table, then the strategies.
    order = {key: i for i, key in enumerate(_FINDINGS_ORDER)}
    ordered = sorted(outcome.results, key=lambda r: order.get(r.key, len(order)))
    findings = [(r.key, f) for r in ordered for f in r.findings]
    rows = findings + [(r.key, o) for r in ordered for o in r.outcomes]
    if rows:
        n_yes = sum(f.reproduced for _, f in findings)
        said = [f"{n_yes} of {len(findings)} numbered claims of the paper reproduced"
                if findings else "",
                "the strategies judged by the success criterion below"
                if len(rows) > len(findings) else ""]
        text = "; then ".join(p for p in said if p)
        parts.append("<p>" + text[0].upper() + text[1:]
                     + ". Each number is read from its study's table when the report runs; "
                       "each question links to its evidence.</p>")
        parts.append(_findings_table(rows, True))
    else:
        parts.append("<p>No study that judges a claim of the paper ran.</p>")
    criteria = list(dict.fromkeys(r.criterion for r in outcome.results if r.criterion))
    if criteria:
        parts.append("<p class='criterion'><strong>Success criterion</strong> of the "
                     "fault-tolerance work: a run passes when " + html.escape(criteria[0])
                     + ".</p>")
    parts.extend(_tally_html(r.key, t, True) for r in ordered for t in r.tallies)
    parts.append("</section>")
    parts.append("<section id='studies'><h2>Studies</h2><ul>")
    for r in outcome.results:
        nf, nt = len(r.figures), len(r.tables)
        n = f"{nf} figure{'s' * (nf != 1)}, {nt} table{'s' * (nt != 1)}"
        parts.append(f"<li><a href='{r.key}/index.html'>{html.escape(r.title)}</a> "
                     f"<span class='meta'>({n})</span></li>")
    for key, message in outcome.failures.items():
        if key in outcome.kept:  # the previous report's folder of this study stays
            parts.append(f"<li class='failed'>{key}: failed: {html.escape(message)}. The "
                         f"folder <a href='{key}/'>{key}/</a> keeps this study's results "
                         "from the previous report.</li>")
        else:
            parts.append(f"<li class='failed'><a href='{key}/index.html'>{key}: failed</a>: "
                         f"{html.escape(message)} (traceback: <a href='{key}/error.txt'>"
                         f"{key}/error.txt</a>)</li>")
    parts.append("</ul><p class='meta'>Each figure links to its SVG; every table is also in "
                 "its study's folder as CSV and Markdown.</p></section>")
    for r in outcome.results:
        write_text(root / r.key / "index.html", _study_page(r, keys, titles))
    for key, message in outcome.failures.items():
        if key not in outcome.kept:  # a kept folder is not swapped in: no page for it
            write_text(root / key / "index.html", _failed_page(key, message, keys, titles))
    write_text(outcome.index, _page("auvctl report", parts))
    return outcome.index
