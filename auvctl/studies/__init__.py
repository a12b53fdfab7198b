"""Studies: the analyses behind the report, one module per study.

Each study module has a ``TITLE`` and a function
``run(out, quick=False, progress=None) -> StudyResult`` that reports its inner work (runs,
cases, parts) through ``progress(message)`` if given, writes its figures (PNG and SVG) and
tables (CSV and Markdown) into the folder ``out`` and returns what it wrote, each figure with
a caption and, where the paper shows the same thing, the paper's number beside ours.
:mod:`auvctl.report` runs them all; the scripts in ``analysis/`` run one each from the
command line.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from ..exceptions import InputError
from ..tables import Table, format_value

__all__ = ["FigureOut", "TableOut", "Comparison", "Finding", "Outcome", "Tally",
           "StudyResult", "STUDIES", "load_study", "count_runs", "table_cell", "table_text",
           "add_finding", "outcome_words", "Study"]


@dataclass(frozen=True)
class FigureOut:
    """A figure a study wrote.

    Attributes
    ----------
    stem : str
        File name without extension, relative to the study's folder; ``stem.png`` exists
        (and ``stem.svg``).
    caption : str
        What the figure shows, in a sentence or two.
    paper : str
        What the paper shows for the same thing (e.g. "Fig. 5: about 80 N"), or "".
    """

    stem: str
    caption: str
    paper: str = ""


@dataclass(frozen=True)
class TableOut:
    """A table a study wrote (``stem.csv`` and ``stem.md``).

    Attributes
    ----------
    stem : str
        File name without extension, relative to the study's folder.
    table : Table
        The table itself, for rendering in the report.
    """

    stem: str
    table: Table


@dataclass(frozen=True)
class Comparison:
    """One number of ours beside the paper's.

    Attributes
    ----------
    quantity : str
        What is compared, with its unit.
    ours : str
        Our value, formatted.
    paper : str
        The paper's value as it states it.
    note : str
        Why they differ, where they do.
    """

    quantity: str
    ours: str
    paper: str
    note: str = ""


@dataclass(frozen=True)
class Finding:
    """One row of the report's summary: a claim of the paper, our number, the verdict.

    The number is read from one cell of one of the study's tables (:func:`add_finding`), so
    the summary and the tables cannot disagree; the verdict is whether it lies in the range
    the paper's claim allows.

    Attributes
    ----------
    question : str
        What is asked, naming the paper's figure or table (``"Fig. 5: peak thrust at 24 V"``).
    paper : str
        The paper's claim as it states it.
    value : float
        Our number, in ``unit``.
    unit : str
        Unit of ``value`` (``"N"``, ``"rad"``, ``"-"``).
    low, high : float
        The range of values the paper's claim allows (its own words turned into numbers:
        "around 80 N" is 76-84 N, "within ±0.4 m" is 0-0.4 m).
    why : str
        One line: why ours is what it is (what reproduces, or what differs and why).
    table : str
        Stem of the study's table that holds ``value``.
    row : tuple of str
        The leading cells of its row, as the table prints them.
    column : str
        Its column.
    figure : str, default ""
        Stem of the study's figure that shows it ("" : the table is the evidence).
    """

    question: str
    paper: str
    value: float
    unit: str
    low: float
    high: float
    why: str
    table: str
    row: tuple[str, ...]
    column: str
    figure: str = ""

    @property
    def reproduced(self) -> bool:
        """Whether ``value`` lies in ``[low, high]``."""
        return bool(self.low <= self.value <= self.high)

    @property
    def ours(self) -> str:
        """``value`` with its unit, as the summary prints it."""
        unit = "" if self.unit in ("", "-") else f" {self.unit}"
        return f"{format_value(self.value, 3)}{unit}"


@dataclass(frozen=True)
class Outcome:
    """One row of the report's summary whose verdict is words, not a range: a strategy's
    outcome by the success criterion (:mod:`auvctl.success`), or how many settings of a
    sweep reach the paper's ranges.

    The study builds it from its own tables when it runs (never from text typed in), so a
    re-run after a change of the strategies or of the criterion gives the new words.

    Attributes
    ----------
    question : str
        What is asked (``"Strategies (Case 2): fault-aware strategy"``).
    paper : str
        The paper's claim, as it states it.
    ours : str
        Our numbers, with units, in a few words.
    verdict : str
        The verdict in the criterion's words (``"path kept, heading not controlled"``).
    good : bool or None
        True: as the paper claims (or the run passes); False: not; None: in part.
    why : str
        One line: the numbers behind the verdict.
    table : str
        Stem of the study's table the numbers come from.
    figure : str, default ""
        Stem of the study's figure that shows it ("" : the table is the evidence).
    """

    question: str
    paper: str
    ours: str
    verdict: str
    good: bool | None
    why: str
    table: str
    figure: str = ""


@dataclass(frozen=True)
class Tally:
    """A count table of the report's summary (the fault map's outcomes per vehicle and
    strategy), computed by the study from its tables.

    Attributes
    ----------
    title : str
        Heading of the table in the summary.
    table : Table
        The counts (labelled columns).
    link : str
        Anchor on the study's page the title links to (a figure or ``table-<stem>``).
    """

    title: str
    table: Table
    link: str


#: How the summary writes each outcome of :data:`auvctl.success.OUTCOMES`; an outcome not
#: listed (a new one) is written as the criterion names it.
_OUTCOME_WORDS = {
    "pass": "path and heading kept",
    "heading not controlled": "path kept, heading not controlled",
    "fail: heading": "path kept, heading lost",
    "fail: path": "path lost",
    "error": "run stopped with an error",
}


def outcome_words(outcome: str) -> str:
    """The summary's words for an outcome of the success criterion (``"pass"`` ->
    ``"path and heading kept"``, ``"fail: path"`` -> ``"path lost"``, ...).

    Parameters
    ----------
    outcome : str
        One of :data:`auvctl.success.OUTCOMES` (or an outcome added to it later, written
        as it is).
    """
    return _OUTCOME_WORDS.get(outcome, outcome)


@dataclass
class StudyResult:
    """What a study produced.

    Attributes
    ----------
    key : str
        Short name (the folder name in the report).
    title : str
        Section title.
    intro : str
        One paragraph on what the study does.
    figures, tables, comparisons : list
        Outputs in the order the report shows them.
    findings : list of Finding
        The study's rows of the report's summary (paper claim, our number, verdict).
    outcomes : list of Outcome
        Further rows of the summary whose verdict is words (after the findings).
    tallies : list of Tally
        Count tables of the summary (after the verdict table).
    criterion : str
        The success criterion the study judges fault tolerance by, in a sentence ("" : none);
        the summary states it.
    """

    key: str
    title: str
    intro: str
    figures: list[FigureOut] = field(default_factory=list)
    tables: list[TableOut] = field(default_factory=list)
    comparisons: list[Comparison] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)
    outcomes: list[Outcome] = field(default_factory=list)
    tallies: list[Tally] = field(default_factory=list)
    criterion: str = ""


class Study(Protocol):
    """The shape of a study module."""

    TITLE: str

    def run(self, out: Path, quick: bool = False,
            progress: Callable[[str], None] | None = None) -> StudyResult:
        """Run the study into ``out``.

        Parameters
        ----------
        out : pathlib.Path
            Folder to write into (exists).
        quick : bool
            Shorter version for CI.
        progress : callable, optional
            Called with a short message (``"case 2 of 4"``, ``"37/100 runs"``) as the study
            moves on, at least every few seconds of work.
        """
        ...


#: Study keys in report order, each the name of a module in this package.
STUDIES: list[str] = [
    "thruster",
    "linear",
    "allocation",
    "allocation_methods",
    "paper_cases",
    "detection",
    "campaign",
    "fault_tolerance",
    "case2_sweep",
    "fault_map",
    "bluerov2_t200",
]


def load_study(key: str) -> Study:
    """Import the study module ``auvctl.studies.<key>``.

    Parameters
    ----------
    key : str
        One of :data:`STUDIES`.
    """
    if key not in STUDIES:
        raise KeyError(f"unknown study {key!r}; known: {', '.join(STUDIES)}")
    return importlib.import_module(f"{__name__}.{key}")  # type: ignore[return-value]


def count_runs(progress: Callable[[str], None] | None, name: str, total: int
               ) -> Callable[[dict], None] | None:
    """An ``on_row`` callback for a campaign that reports ``"name: done/total runs"``.

    Parameters
    ----------
    progress : callable or None
        A study's ``progress`` argument; ``None`` gives ``None`` (no reporting).
    name : str
        What to call the campaign in the message.
    total : int
        Number of runs in it.
    """
    if progress is None:
        return None
    done = [0]

    def on_row(_row: dict) -> None:
        done[0] += 1
        progress(f"{name}: {done[0]}/{total} runs")

    return on_row


def _cell(tables: list[TableOut], stem: str, row: tuple[str, ...] | str,
          column: str) -> object:
    """The cell of :func:`table_cell`, whatever its type."""
    row = (row,) if isinstance(row, str) else tuple(row)
    found = [t.table for t in tables if t.stem == stem]
    if not found:
        raise InputError(f"table_cell: no table {stem!r}; the study has "
                         f"{', '.join(t.stem for t in tables) or 'none'}")
    table = found[0]
    if column not in table.columns:
        raise InputError(f"table_cell: table {stem!r} has no column {column!r}; its columns: "
                         f"{', '.join(table.columns)}")
    rows = [r for r in table.rows
            if tuple(format_value(c) for c in r[:len(row)]) == row]
    if len(rows) != 1:
        raise InputError(f"table_cell: expected one row of {stem!r} starting {row}, found "
                         f"{len(rows)}")
    return rows[0][table.columns.index(column)]


def table_cell(tables: list[TableOut], stem: str, row: tuple[str, ...] | str,
               column: str) -> float:
    """The number in one cell of a study's table.

    Parameters
    ----------
    tables : list of TableOut
        A study's tables (``StudyResult.tables``).
    stem : str
        The table's stem.
    row : tuple of str, or str
        The row's leading cells as the table prints them (``("Case 2, pinv",)``,
        ``("24",)``); a string is one cell.
    column : str
        The column's name.

    Returns
    -------
    float

    Raises
    ------
    InputError
        If no table, row or column matches, more than one row matches, or the cell is not
        a number.
    """
    value = _cell(tables, stem, row, column)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"table_cell: {stem!r} [{row}, {column!r}] is {value!r}, expected "
                         "a number")
    return float(value)


def table_text(tables: list[TableOut], stem: str, row: tuple[str, ...] | str,
               column: str) -> str:
    """The text in one cell of a study's table (as :func:`table_cell`, for a word such as
    an outcome).

    Parameters
    ----------
    tables : list of TableOut
        A study's tables.
    stem : str
        The table's stem.
    row : tuple of str, or str
        The row's leading cells as the table prints them.
    column : str
        The column's name.

    Returns
    -------
    str

    Raises
    ------
    InputError
        As :func:`table_cell`, and if the cell is not text.
    """
    value = _cell(tables, stem, row, column)
    if not isinstance(value, str):
        raise InputError(f"table_text: {stem!r} [{row}, {column!r}] is {value!r}, expected "
                         "text")
    return value


def add_finding(result: StudyResult, question: str, paper: str, *, table: str,
                row: tuple[str, ...] | str, column: str, unit: str, low: float, high: float,
                why: str, figure: str = "") -> Finding:
    """Append a :class:`Finding` to ``result`` whose number is read from one of its tables.

    Parameters
    ----------
    result : StudyResult
        The study's result; the table must already be in ``result.tables``.
    question, paper, unit, low, high, why, figure
        As :class:`Finding`.
    table, row, column
        The cell (:func:`table_cell`).

    Returns
    -------
    Finding
    """
    row = (row,) if isinstance(row, str) else tuple(row)
    f = Finding(question, paper, table_cell(result.tables, table, row, column), unit,
                float(low), float(high), why, table, row, column, figure)
    result.findings.append(f)
    return f
