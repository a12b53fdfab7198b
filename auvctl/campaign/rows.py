"""The campaign result table: one typed record per run, and its files.

A run's outcome is a :class:`RunRow`; the table is a sequence of rows in index order, with
the columns :data:`COLUMNS` (the record's fields, in order). On disk the rows are the
resume log ``runs.jsonl`` (one JSON object per line, written as each run finishes), the
table ``campaign.csv`` (written with the :mod:`csv` module; floats at full precision), and
``campaign.parquet`` when pyarrow is installed. In Python the rows are handled as plain
dicts (:meth:`RunRow.to_dict`, the JSON form), so they pickle, compare and serialise
without conversion.
"""

from __future__ import annotations

import csv
import json
import math
import os
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from .._files import atomic_path, read_text_bounded
from ..exceptions import ParameterError
from ..tables import Table

__all__ = [
    "RunRow",
    "COLUMNS",
    "NONDETERMINISTIC",
    "JSONL",
    "TABLE",
    "LATER_COLUMNS",
    "STATUSES",
    "check_row",
    "read_rows",
    "read_table",
    "write_table",
]

#: File name of the resume log in a campaign's output folder.
JSONL = "runs.jsonl"
#: Stem of the result table (``campaign.csv``, ``campaign.parquet``).
TABLE = "campaign"
#: Columns added after the first tables were written (strategies, swept settings,
#: cross-track and per-axis errors); :func:`read_table` accepts a table without them.
LATER_COLUMNS: tuple[str, ...] = (
    "strategy", "setting", "max_cross_track_m", "max_heading_deviation_after_fault_rad",
    "max_abs_error_x_m", "max_abs_error_y_m", "max_abs_error_z_m", "path_kept",
    "heading_verdict", "finish_time_s", "max_heading_deviation_rad",
    "offset_heading_change_rad", "offset_max_cross_track_m", "max_abs_path_error_x_m",
    "max_abs_path_error_y_m", "max_abs_path_error_z_m", "max_abs_pitch_error_rad",
    "max_abs_roll_rad", "offset_heading_follow_rad")


@dataclass
class RunRow:
    """The record of one campaign run: its inputs, then its outcome and metrics.

    Every field but ``run_id`` and ``index`` may be None where it does not apply (a
    fault-free run has no fault time; a run that raised has no metrics; an oracle run has no
    detections).

    Attributes
    ----------
    run_id : str
        ``"<index>-<hash of the inputs>"``, the key of the row in ``runs.jsonl``.
    index : int
        Position of the run in the campaign (0-based).
    seed : int
        The run's seed (plant-parameter draws, sensor noise).
    fault_set : str
        Failed thrusters joined by ``+`` (``"T1+T3"``); ``""`` for a fault-free run.
    n_faults : int
        Number of failed thrusters.
    fault_time_s : float
        Time of the first fault [s].
    fault_kind : str
        Fault kind with its options, e.g. ``"partial(effectiveness=0.3)"``.
    allocator : str
        Allocator name (:data:`auvctl.allocation.ALLOCATOR_NAMES`).
    health : str
        ``"oracle"`` or ``"detector"``.
    detection_delay_s : float
        Oracle delay from the fault to the allocator's reconfiguration [s]; None for
        detector and fault-free runs.
    current_north_m_s, current_east_m_s, current_down_m_s : float
        Constant ocean current, NED [m/s].
    parameter_uncertainty : float
        Relative sd of the plant's coefficients about the model [-].
    strategy : str
        Fault-tolerance strategy (:data:`auvctl.strategy.STRATEGIES`), ``""`` when the
        campaign varies allocators instead.
    setting : str
        Label of the swept setting (``[axes] settings``), ``""`` without one.
    status : str
        ``"ok"``, ``"stopped"`` (the run ended early: every thruster lost), ``"not
        applicable"`` (the strategy cannot act for this vehicle and fault set:
        :class:`~auvctl.exceptions.NotApplicableError`, whose message is in ``error``) or
        ``"error"``.
    error : str
        ``"<exception class>: <first line of its message>"`` of a failed run, why and when
        a stopped run stopped, else ``""``.
    success : bool
        The run passes the success criterion (:func:`auvctl.success.judge`) with the
        campaign's thresholds: the path kept, and the heading kept where judged.
    path_kept : bool
        The path part of the criterion.
    heading_verdict : str
        ``"kept"``, ``"lost"``, ``"not controlled"`` or ``"not judged"``
        (:data:`auvctl.success.HEADING_VERDICTS`).
    finish_time_s : float
        From when the vehicle stays within the final-error bound of the last waypoint [s]
        (None if it is outside at the end).
    max_heading_deviation_rad : float
        Largest heading deviation from its command from the grace time after the last
        fault on [rad].
    offset_heading_change_rad : float
        Median heading change of the offset test [rad] (None where it was not run).
    offset_heading_follow_rad : float
        Median heading change of the offset test less the change of the strategy's own
        command [rad]: how much of the offset the heading follows, the test's verdict
        (:mod:`auvctl.success`; None where it was not run).
    offset_max_cross_track_m : float
        Largest cross-track error of the offset run [m] (None where it was not run).
    final_position_error_m : float
        Position error at the end of the run [m].
    max_position_error_m : float
        Largest position error over the run [m].
    max_position_error_after_fault_m : float
        Largest position error from the first fault on [m] (the whole run without faults).
    rms_position_error_m : float
        Norm of the per-axis RMS position errors [m].
    max_abs_heading_error_rad : float
        Largest absolute heading error [rad], from the heading reference (which a
        fault-aware guidance commands).
    max_cross_track_m : float
        Largest distance from the vehicle to the geometric path [m].
    max_heading_deviation_after_fault_rad : float
        Largest absolute heading error from the first fault on [rad] (the whole run
        without faults).
    max_abs_error_x_m, max_abs_error_y_m, max_abs_error_z_m : float
        Largest absolute position error per axis [m].
    max_abs_path_error_x_m, max_abs_path_error_y_m, max_abs_path_error_z_m : float
        Largest absolute component of the error from the nearest point of the path, per
        axis [m] (:func:`auvctl.envelopes.path_error`).
    max_abs_pitch_error_rad, max_abs_roll_rad : float
        Largest absolute pitch error and roll angle [rad].
    saturated_time_s : float
        Time with at least one thruster saturated [s].
    energy_J : float
        Electrical energy drawn by the thrusters [J].
    detections : str
        Detector declarations, ``"T1 dead at 5.6 s; ..."`` (``""`` for oracle runs).
    first_detection_delay_s : float
        Delay from the fault to its first true declaration [s] (detector runs).
    missed_detections : int
        Failed thrusters never declared (detector runs).
    false_alarms : int
        Declarations on a thruster that had not failed (yet) (detector runs).
    wall_time_s : float
        Wall time of the run [s] (machine-dependent: see :data:`NONDETERMINISTIC`).
    """

    run_id: str
    index: int
    seed: int | None = None
    fault_set: str | None = None
    n_faults: int | None = None
    fault_time_s: float | None = None
    fault_kind: str | None = None
    allocator: str | None = None
    health: str | None = None
    detection_delay_s: float | None = None
    current_north_m_s: float | None = None
    current_east_m_s: float | None = None
    current_down_m_s: float | None = None
    parameter_uncertainty: float | None = None
    strategy: str | None = None
    setting: str | None = None
    status: str | None = None
    error: str | None = None
    success: bool | None = None
    path_kept: bool | None = None
    heading_verdict: str | None = None
    finish_time_s: float | None = None
    max_heading_deviation_rad: float | None = None
    offset_heading_change_rad: float | None = None
    offset_heading_follow_rad: float | None = None
    offset_max_cross_track_m: float | None = None
    final_position_error_m: float | None = None
    max_position_error_m: float | None = None
    max_position_error_after_fault_m: float | None = None
    rms_position_error_m: float | None = None
    max_abs_heading_error_rad: float | None = None
    max_cross_track_m: float | None = None
    max_heading_deviation_after_fault_rad: float | None = None
    max_abs_error_x_m: float | None = None
    max_abs_error_y_m: float | None = None
    max_abs_error_z_m: float | None = None
    max_abs_path_error_x_m: float | None = None
    max_abs_path_error_y_m: float | None = None
    max_abs_path_error_z_m: float | None = None
    max_abs_pitch_error_rad: float | None = None
    max_abs_roll_rad: float | None = None
    saturated_time_s: float | None = None
    energy_J: float | None = None
    detections: str | None = None
    first_detection_delay_s: float | None = None
    missed_detections: int | None = None
    false_alarms: int | None = None
    wall_time_s: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The row as a JSON-able dict, keys :data:`COLUMNS` in order.

        NumPy scalars become Python numbers and non-finite floats None (JSON has no NaN).
        """
        out = {}
        for k in COLUMNS:
            v = getattr(self, k)
            if isinstance(v, np.generic):
                v = v.item()
            if isinstance(v, float) and not math.isfinite(v):
                v = None
            out[k] = v
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<row>") -> RunRow:
        """The record of a row read back (a line of ``runs.jsonl``, or a dict of strings).

        Parameters
        ----------
        data : mapping
            Keys :data:`COLUMNS` (missing ones are None). Strings are converted to the
            field's type (``""`` is None for numbers, ``"True"`` is True), so a row of
            ``campaign.csv`` reads back typed.
        source : str
            Named in error messages.

        Returns
        -------
        RunRow

        Raises
        ------
        ParameterError
            For a key that is not a column, a missing ``run_id`` or ``index``, or a cell
            that does not convert to its column's type.
        """
        unknown = set(data) - set(COLUMNS)
        if unknown:
            raise ParameterError(f"{source}: not a campaign row: unknown columns "
                                 f"{', '.join(sorted(unknown))}; expected {', '.join(COLUMNS)}")
        values: dict[str, Any] = {}
        for name in COLUMNS:
            raw = data.get(name)
            if isinstance(raw, str) and _TYPES[name] is not str:
                try:
                    raw = _from_text(raw, _TYPES[name])
                except ValueError as exc:
                    raise ParameterError(f"{source}: {name}: expected "
                                         f"{_TYPE_WORDS[_TYPES[name]]}, got {raw!r}") from exc
            values[name] = raw
        if values["run_id"] is None or values["index"] is None:
            raise ParameterError(f"{source}: a campaign row needs run_id and index, got "
                                 f"{values['run_id']!r}, {values['index']!r}")
        return cls(**values)


def _scalar_type(annotation: Any) -> type:
    """``int`` of ``int | None`` (the non-None member of a field's annotation)."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    return args[0] if isinstance(annotation, types.UnionType) else annotation


def _from_text(cell: str, kind: type) -> Any:
    if cell == "":
        return None
    if kind is bool:
        if cell not in ("True", "False"):
            raise ValueError(cell)
        return cell == "True"
    return kind(cell)


_HINTS = typing.get_type_hints(RunRow)
#: Columns of the result table, in order: the run's inputs, then its outcome and metrics.
COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(RunRow))
_TYPES: dict[str, type] = {name: _scalar_type(_HINTS[name]) for name in COLUMNS}
_TYPE_WORDS = {int: "an integer", float: "a number", bool: "True or False", str: "text"}

#: Columns that depend on the machine, not on the inputs (left out when comparing tables).
NONDETERMINISTIC = ("wall_time_s",)


#: Largest ``runs.jsonl`` read back [bytes]: a row is about 1 kB, a campaign at most
#: :data:`~auvctl.campaign.spec.DEFAULT_MAX_RUNS`-ish rows (raised by ``max_runs``).
MAX_LOG_BYTES = 1 * 2**30

#: Statuses a row can have.
STATUSES = ("ok", "stopped", "not applicable", "error")


def check_row(row: Any, where: str) -> dict:
    """A row read back, checked: a JSON object with every column, a text run id, an integer
    index and a known status.

    Parameters
    ----------
    row : object
        What a line of ``runs.jsonl`` parsed to.
    where : str
        File and line, for the message.

    Raises
    ------
    ParameterError
        If it is not such a row (``5``, ``null``, a list, a row with missing keys...).
    """
    if not isinstance(row, dict):
        raise ParameterError(f"{where}: expected a campaign row (a JSON object), got "
                             f"{type(row).__name__} {json.dumps(row)[:40]}")
    missing = [c for c in COLUMNS if c not in row]
    if missing:
        raise ParameterError(f"{where}: not a campaign row: missing {', '.join(missing[:5])}"
                             f"{' ...' if len(missing) > 5 else ''}")
    RunRow.from_dict(row, where)  # unknown columns, cells of the wrong type
    if not isinstance(row["run_id"], str) or isinstance(row["index"], bool) or not isinstance(
            row["index"], int) or row["status"] not in STATUSES:
        raise ParameterError(f"{where}: expected a text run_id, an integer index and a "
                             f"status in {STATUSES}, got {row['run_id']!r}, {row['index']!r}, "
                             f"{row['status']!r}")
    return row


def read_rows(path: str | Path) -> list[dict]:
    """Rows of a ``runs.jsonl`` file; a truncated last line (an interrupted write) is skipped.

    Parameters
    ----------
    path : str or pathlib.Path
        The file (a regular file of at most :data:`MAX_LOG_BYTES`).

    Returns
    -------
    list of dict
        One dict per line, as written (:meth:`RunRow.to_dict`); none if the file is missing.

    Raises
    ------
    ParameterError
        If a line other than the last is not valid JSON, or any line is not a campaign row
        (:func:`check_row`); the message names the file and the line.
    """
    rows: list[dict] = []
    path = Path(path)
    if not os.path.lexists(path):
        return rows
    lines = read_text_bounded(path, MAX_LOG_BYTES, what="campaign log").splitlines()
    hint = "the file is damaged -- discard it (overwrite=True) to start over"
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except (json.JSONDecodeError, RecursionError) as exc:
            if k == len(lines) - 1:
                continue  # cut off mid-write by an interruption: that run is redone
            raise ParameterError(f"{path}: line {k + 1} is not valid JSON ({exc}); "
                                 f"{hint}") from exc
        try:
            rows.append(check_row(row, f"{path}: line {k + 1}"))
        except ParameterError as exc:
            raise ParameterError(f"{exc}; {hint}") from exc
    return rows


def write_table(rows: Sequence[Mapping[str, Any]], stem: str | Path) -> list[Path]:
    """Write the result table as ``stem.csv`` (and ``stem.parquet`` if pyarrow is present).

    Parameters
    ----------
    rows : sequence of dict
        Rows with the keys :data:`COLUMNS` (:meth:`RunRow.to_dict`).
    stem : str or pathlib.Path
        Path without extension.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    stem = Path(stem)
    plain = [RunRow(**dict(r)).to_dict() for r in rows]
    table = Table(list(COLUMNS), [[r[c] for c in COLUMNS] for r in plain])
    paths = [table.to_csv(stem.with_suffix(".csv"))]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    with atomic_path(stem.with_suffix(".parquet")) as tmp:
        pq.write_table(pa.Table.from_pylist(plain), tmp)
    paths.append(stem.with_suffix(".parquet"))
    return paths


def read_table(path: str | Path) -> list[dict]:
    """Read a ``campaign.csv`` back into rows with typed values (numbers, booleans, None).

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file written by :func:`write_table`.

    Returns
    -------
    list of dict
        One dict per row, keys :data:`COLUMNS` (:meth:`RunRow.to_dict`).

    Raises
    ------
    ParameterError
        If the header is not the campaign table's, or a cell is not of its column's type.
    """
    path = Path(path)
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        header = tuple(reader.fieldnames or ())
        # A table written before the columns of LATER_COLUMNS existed reads back with
        # them None; any other difference is not a campaign table.
        if header != COLUMNS and header != tuple(c for c in COLUMNS
                                                 if c not in LATER_COLUMNS):
            raise ParameterError(f"{path}: not a campaign table (expected the columns "
                                 f"{', '.join(COLUMNS[:4])}, ...; got "
                                 f"{', '.join(header[:4])}, ...)")
        return [RunRow.from_dict(cells, f"{path}: line {k + 2}").to_dict()
                for k, cells in enumerate(reader)]
