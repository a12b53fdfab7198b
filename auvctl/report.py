"""The report: run every study and write a self-contained HTML page of their results.

``auvctl report --out DIR`` calls :func:`build_report`. Each study writes into its own
subfolder ``DIR/<key>/``; ``DIR/index.html`` shows every figure with its caption and, where
the paper shows the same thing, the paper's statement beside ours, then every table. A study
that fails does not stop the others: its section says what went wrong, and
:func:`build_report` returns the failures so the CLI can exit non-zero.
"""

from __future__ import annotations

import datetime as _dt
import html
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ._version import __version__
from .studies import STUDIES, StudyResult, load_study

__all__ = ["ReportOutcome", "build_report", "write_index"]

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 70rem; margin: 2rem auto;
       padding: 0 1rem; color: #222; line-height: 1.45; }
h1 { font-size: 1.7rem; } h2 { margin-top: 2.5rem; border-bottom: 1px solid #ddd; }
figure { margin: 1.5rem 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.95rem; color: #333; }
figcaption .paper { display: block; color: #555; font-style: italic; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; }
caption { caption-side: top; text-align: left; font-weight: 600; padding-bottom: 0.3rem; }
caption .note { display: block; font-weight: normal; font-size: 0.85rem; color: #555; }
td, th { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: right; }
td:first-child, th:first-child { text-align: left; }
.table-wrap { overflow-x: auto; max-width: 100%; } .table-wrap td { white-space: nowrap; }
details { margin: 1rem 0; } summary { cursor: pointer; font-weight: 600; }
th { background: #f4f4f4; } .failed { color: #a00; } nav li { margin: 0.2rem 0; }
.meta { color: #666; font-size: 0.9rem; }
"""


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
    """

    index: Path
    results: list[StudyResult] = field(default_factory=list)
    failures: dict[str, str] = field(default_factory=dict)
    wall_time_s: float = 0.0


def build_report(out: Path, quick: bool = False, studies: list[str] | None = None,
                 progress: Callable[[str], None] | None = None) -> ReportOutcome:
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

    Returns
    -------
    ReportOutcome
    """
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    keys = list(STUDIES if studies is None else studies)
    outcome = ReportOutcome(index=out / "index.html")
    for key in keys:
        folder = out / key
        folder.mkdir(exist_ok=True)
        try:
            outcome.results.append(load_study(key).run(folder, quick=quick))
        except Exception as exc:  # a failing study must not lose the others' results
            outcome.failures[key] = f"{type(exc).__name__}: {exc}"
            (folder / "error.txt").write_text(traceback.format_exc())
        if progress is not None:
            progress(key)
    outcome.wall_time_s = time.perf_counter() - start
    write_index(outcome, quick)
    return outcome


def _figure_html(key: str, fig) -> str:
    paper = (f'<span class="paper">Paper: {html.escape(fig.paper)}</span>' if fig.paper
             else "")
    return (f'<figure id="{key}-{fig.stem}"><a href="{key}/{fig.stem}.svg">'
            f'<img src="{key}/{fig.stem}.png" alt="{html.escape(fig.caption)}"></a>'
            f"<figcaption>{html.escape(fig.caption)}{paper}</figcaption></figure>")


def write_index(outcome: ReportOutcome, quick: bool) -> Path:
    """Write the report's ``index.html`` from finished and failed studies.

    Parameters
    ----------
    outcome : ReportOutcome
        Results to show.
    quick : bool
        Whether the short versions ran (said at the top of the page).

    Returns
    -------
    pathlib.Path
        The page.
    """
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>auvctl report</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>auvctl report: thruster fault-tolerant control of the paper's AUV</h1>",
        f"<p class='meta'>auvctl {__version__}, "
        f"{_dt.datetime.now().strftime('%Y-%m-%d %H:%M')}, "
        f"{'quick version' if quick else 'full version'}, "
        f"{outcome.wall_time_s:.0f} s.</p>",
        "<p>Reproduces Rauber et al., <em>A Strategy for Thruster Fault-Tolerant Control "
        "applied to an AUV</em>, and our comparisons. Each figure links to its SVG; every "
        "table is also in its study's folder as CSV and Markdown.</p>",
        "<nav><ul>",
    ]
    for r in outcome.results:
        parts.append(f"<li><a href='#{r.key}'>{html.escape(r.title)}</a></li>")
    for key in outcome.failures:
        parts.append(f"<li class='failed'><a href='#{key}'>{key}: failed</a></li>")
    parts.append("</ul></nav>")
    for r in outcome.results:
        parts.append(f"<section id='{r.key}'><h2>{html.escape(r.title)}</h2>")
        parts.append(f"<p>{html.escape(r.intro)}</p>")
        if r.comparisons:
            rows = "".join(
                f"<tr><td style='text-align:left'>{html.escape(c.quantity)}</td>"
                f"<td>{html.escape(c.ours)}</td><td>{html.escape(c.paper)}</td>"
                f"<td style='text-align:left'>{html.escape(c.note)}</td></tr>"
                for c in r.comparisons)
            parts.append("<div class='table-wrap'><table><caption>Ours beside the paper"
                         "</caption><thead><tr><th>quantity</th><th>ours</th><th>paper</th>"
                         f"<th>note</th></tr></thead><tbody>{rows}</tbody></table></div>")
        parts.extend(_figure_html(r.key, f) for f in r.figures)
        for t in r.tables:
            block = f"<div class='table-wrap'>{t.table.to_html()}</div>"
            if len(t.table.rows) > _LONG_TABLE_ROWS:  # keep the page readable: fold long tables
                block = (f"<details><summary>{html.escape(t.table.caption or t.stem)} "
                         f"({len(t.table.rows)} rows)</summary>{block}</details>")
            parts.append(block)
            parts.append(f"<p class='meta'>Files: <a href='{r.key}/{t.stem}.csv'>CSV</a>, "
                         f"<a href='{r.key}/{t.stem}.md'>Markdown</a></p>")
        parts.append("</section>")
    for key, message in outcome.failures.items():
        parts.append(f"<section id='{key}'><h2 class='failed'>{key}: failed</h2>"
                     f"<p class='failed'>{html.escape(message)}</p>"
                     f"<p>Traceback: <a href='{key}/error.txt'>{key}/error.txt</a></p></section>")
    parts.append("</body></html>")
    outcome.index.write_text("\n".join(parts))
    return outcome.index
