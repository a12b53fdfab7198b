"""Result tables: named, unit-carrying columns written as CSV, Markdown, HTML, rst and JSON.

Every table the library produces (allocation fault cases and comparisons, linear-analysis
poles and margins, study summaries) is a :class:`Table`: column names carry their unit
(``"residual max [N]"``, ``tau_s``, ``omega_n_rad_s``), rows hold numbers, strings, booleans,
complex numbers (poles [1/s]) or lists of them, and the same object writes CSV (full
precision), Markdown, HTML, rst and JSON-ready records, so the CLI, the report and the docs
show the same numbers. No pandas needed.
"""

from __future__ import annotations

import csv
import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._files import atomic_write, write_text
from ._json import to_jsonable
from .exceptions import InputError

__all__ = ["Table", "format_value", "pole_pair"]


def pole_pair(p: complex) -> list[float]:
    """A pole as the JSON-friendly pair ``[real, imaginary]`` [1/s].

    Parameters
    ----------
    p : complex
        The pole [1/s].

    Returns
    -------
    list of float
        ``[p.real, p.imag]``.
    """
    p = complex(p)
    return [float(p.real), float(p.imag)]


def format_value(value: Any, digits: int = 4) -> str:
    """Format one cell for Markdown, HTML and rst.

    Numbers to ``digits`` significant figures (integers in full, zero as ``0``), complex
    numbers as ``a ± bj`` (``a`` alone when the imaginary part is zero), infinity as ``inf``,
    NaN and None as an em dash, booleans as ``yes``/``no``, lists, tuples and arrays as their
    formatted items separated by commas, anything else with ``str``.

    Parameters
    ----------
    value : Any
        The cell.
    digits : int, default 4
        Significant digits for floats.

    Returns
    -------
    str
    """
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, complex | np.complexfloating):
        z = complex(value)
        if z.imag == 0:
            return format_value(z.real, digits)
        sign = "+" if z.imag >= 0 else "-"
        return f"{format_value(z.real, digits)} {sign} {format_value(abs(z.imag), digits)}j"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        if math.isnan(v):
            return "—"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if v == 0:
            return "0"
        return f"{v:.{digits}g}"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return ", ".join(format_value(v, digits) for v in value)
    return str(value)



def _csv_cell(value: Any) -> Any:
    """A cell for :mod:`csv` at full precision: floats as ``repr`` (they read back exactly),
    complex as ``a+bj`` (readable by :class:`complex`), None as empty, sequences joined by
    spaces."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, complex | np.complexfloating):
        z = complex(value)
        im = repr(z.imag)
        return f"{z.real!r}{'' if im.startswith('-') else '+'}{im}j"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Sequence) and not isinstance(value, str):
        return " ".join(str(_csv_cell(v)) for v in value)
    return value


@dataclass
class Table:
    """Rows of results under named columns.

    Attributes
    ----------
    columns : list of str
        Column names, each with its unit (``"thrust [N]"``, ``tau_s``, ``_rad_s``,
        ``_N_per_V``) or dimensionless. A tuple is accepted and stored as a list.
    rows : list of sequence
        One sequence of cells per row, in column order. Cells are numbers, strings,
        booleans, None, complex numbers (poles [1/s]) or lists of these.
    caption : str
        One-line description of what the table shows (Markdown heading, HTML caption,
        rst title, ``"title"`` in :meth:`to_json`).
    name : str
        Short identifier, keyword only; the file stem of :meth:`write`
        (``thruster_time_constants``).
    notes : tuple of str
        Footnotes, keyword only (where a number comes from, why a cell is empty).
    """

    columns: list[str]
    rows: list[Sequence[Any]] = field(default_factory=list)
    caption: str = ""
    name: str = field(default="", kw_only=True)
    notes: tuple[str, ...] = field(default=(), kw_only=True)

    def __post_init__(self) -> None:
        if isinstance(self.notes, str):
            raise InputError(f"Table notes: expected a sequence of strings, got the string "
                             f"{self.notes!r}; wrap it as ({self.notes!r},)")
        self.columns = list(self.columns)
        self.notes = tuple(self.notes)
        for k, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise InputError(f"Table {self.name or self.caption!r}: row {k} has "
                                 f"{len(row)} cells, expected {len(self.columns)}")

    def add_row(self, row: Sequence[Any]) -> None:
        """Append a row; its length must match the columns.

        Parameters
        ----------
        row : sequence
            The cells, in column order.
        """
        if len(row) != len(self.columns):
            raise InputError(f"row has {len(row)} cells, expected {len(self.columns)}")
        self.rows.append(list(row))

    def column(self, name: str) -> list[Any]:
        """The cells of column ``name``, one per row.

        Parameters
        ----------
        name : str
            Column name.

        Returns
        -------
        list
        """
        k = self.columns.index(name)
        return [row[k] for row in self.rows]

    def records(self) -> list[dict[str, Any]]:
        """The rows as dicts ``{column: value}``, JSON-ready.

        Poles (complex cells) become ``[real, imag]`` pairs (:func:`pole_pair`), infinities
        and NaN become None, numpy scalars Python scalars.

        Returns
        -------
        list of dict
        """
        return [{c: to_jsonable(v) for c, v in zip(self.columns, row, strict=True)}
                for row in self.rows]

    def to_json(self) -> dict[str, Any]:
        """The table for :func:`json.dump`.

        Returns
        -------
        dict
            ``{"title": caption, "columns": [...], "rows": records(), "notes": [...]}``.
        """
        return {"title": self.caption, "columns": list(self.columns), "rows": self.records(),
                "notes": list(self.notes)}

    def to_markdown(self, digits: int = 4) -> str:
        """The table as GitHub-flavoured Markdown: bold caption, table, notes as a list.

        Parameters
        ----------
        digits : int, default 4
            Significant digits for floats (see :func:`format_value`).

        Returns
        -------
        str
        """
        lines = []
        if self.caption:
            lines += [f"**{self.caption}**", ""]
        lines.append("| " + " | ".join(self.columns) + " |")
        lines.append("|" + "|".join("---" for _ in self.columns) + "|")
        for row in self.rows:
            lines.append("| " + " | ".join(format_value(v, digits) for v in row) + " |")
        if self.notes:
            lines.append("")
            lines += [f"- {n}" for n in self.notes]
        return "\n".join(lines) + "\n"

    def to_rst(self, digits: int = 4) -> str:
        """The table as an rst ``list-table`` titled with the caption (for the docs).

        Parameters
        ----------
        digits : int, default 4
            Significant digits for floats.

        Returns
        -------
        str
        """
        lines = [f".. list-table:: {self.caption}".rstrip(), "   :header-rows: 1", ""]
        for row in [self.columns, *[[format_value(v, digits) for v in r] for r in self.rows]]:
            lines.append("   * - " + str(row[0]))
            lines += [f"     - {v}" for v in row[1:]]
        return "\n".join(lines) + "\n"

    def to_html(self, digits: int = 4) -> str:
        """The table as an HTML ``<table>``; the caption and notes go in its ``<caption>``,
        each note in a ``<span class="note">``.

        Parameters
        ----------
        digits : int, default 4
            Significant digits for floats.

        Returns
        -------
        str
        """
        head = "".join(f"<th>{html.escape(c)}</th>" for c in self.columns)
        body = "".join(
            "<tr>" + "".join(f"<td>{html.escape(format_value(c, digits))}</td>" for c in r)
            + "</tr>" for r in self.rows
        )
        cap = ""
        if self.caption or self.notes:
            notes = "".join(f'<span class="note">{html.escape(n)}</span>' for n in self.notes)
            cap = f"<caption>{html.escape(self.caption)}{notes}</caption>"
        return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"

    def to_csv(self, path: str | Path) -> Path:
        """Write the table as CSV at full precision and return the path.

        Floats are written with ``repr`` (they read back exactly), complex numbers as
        ``a+bj`` (readable by :class:`complex`), None as an empty cell, lists as their items
        separated by spaces. Caption and notes are not written.

        Parameters
        ----------
        path : str or pathlib.Path
            Output file.

        Returns
        -------
        pathlib.Path
        """
        path = Path(path)
        with atomic_write(path, newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(self.columns)
            writer.writerows([_csv_cell(v) for v in row] for row in self.rows)
        return path

    def save(self, stem: str | Path, digits: int = 4) -> list[Path]:
        """Write ``stem.csv`` and ``stem.md`` (:meth:`to_markdown`); return both paths.

        Parameters
        ----------
        stem : str or pathlib.Path
            Path without extension.
        digits : int, default 4
            Significant digits in the Markdown copy.

        Returns
        -------
        list of pathlib.Path
            ``[stem.csv, stem.md]``.
        """
        stem = Path(stem)
        md = stem.parent / f"{stem.name}.md"
        write_text(md, self.to_markdown(digits))
        return [self.to_csv(stem.parent / f"{stem.name}.csv"), md]

    def write(self, folder: str | Path, digits: int = 4) -> list[Path]:
        """Write ``<name>.csv`` and ``<name>.md`` in ``folder``; return both paths.

        Parameters
        ----------
        folder : str or pathlib.Path
            Existing folder.
        digits : int, default 4
            Significant digits in the Markdown copy.

        Returns
        -------
        list of pathlib.Path
        """
        if not self.name:
            raise InputError("Table.write needs the table's name (the file stem); set "
                             "name=... or call save(stem)")
        return self.save(Path(folder) / self.name, digits)
