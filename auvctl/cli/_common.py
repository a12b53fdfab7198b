"""Pieces shared by the CLI commands: output folders, output formats, JSON printing, signals."""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .._files import FolderLock, check_output_set, check_target, remove_leftovers
from .._json import to_jsonable
from ..exceptions import OutputExistsError

__all__ = ["add_format_arguments", "add_out_argument", "output_format", "prepare_out_dir",
           "check_out_file", "lock_out_dir", "release_locks", "print_json", "print_tables",
           "table_json", "terminal_width",
           "to_jsonable", "Terminated", "exit_status", "interrupt_name",
           "signals_as_interrupts", "note", "known_name", "add_vehicle_argument",
           "vehicle_arg", "add_failed_argument", "failed_text", "add_method_argument",
           "method_names", "add_out_argument_optional", "print_written", "Progress",
           "print_output"]


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP received: raised in the main thread, handled like Ctrl-C.

    A subclass of :class:`KeyboardInterrupt`, so every ``except KeyboardInterrupt`` that
    saves results so far (the campaign's log and table, the report's staging) serves both.

    Parameters
    ----------
    signum : int
        The signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def exit_status(exc: KeyboardInterrupt) -> int:
    """The conventional exit status of an interrupted command: 128 + the signal's number.

    130 for Ctrl-C (SIGINT = 2), 143 for SIGTERM (15), 129 for SIGHUP (1).
    """
    return 128 + getattr(exc, "signum", signal.SIGINT)


def interrupt_name(exc: KeyboardInterrupt) -> str:
    """``"interrupted"`` for Ctrl-C, ``"terminated (SIGTERM)"`` for a signal."""
    if isinstance(exc, Terminated):
        return f"terminated ({signal.Signals(exc.signum).name})"
    return "interrupted"


@contextlib.contextmanager
def signals_as_interrupts(stay_ignored: bool = False) -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP interrupt the command once.

    The first of them raises (``KeyboardInterrupt`` for SIGINT, :class:`Terminated` for
    the others) in the main thread; every later one is ignored while the command saves its
    results and stops (SIGKILL still stops it at once), so the exit status is that of the
    first signal and a burst of Ctrl-C cannot cut the save short. The previous handlers
    are restored on exit, unless a signal interrupted the block and ``stay_ignored`` is set
    (the process is on its way out: a later signal of the burst must not kill it while it
    prints its last line). Nothing is changed outside the main thread or where the signals
    do not exist.
    """
    names = [n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    fired = []

    def handler(signum: int, frame: object) -> None:
        for n in names:
            signal.signal(getattr(signal, n), signal.SIG_IGN)
        fired.append(signum)
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)

    for n in names:
        previous[n] = signal.signal(getattr(signal, n), handler)
    try:
        yield
    finally:
        if not (fired and stay_ignored):
            for n, h in previous.items():
                signal.signal(getattr(signal, n), h)


def add_out_argument(parser: argparse.ArgumentParser, default: str) -> None:
    """Add ``--out DIR`` and ``--overwrite`` to a command's parser."""
    parser.add_argument(
        "--out", metavar="DIR", default=default,
        help=f"folder for figures and tables (default: {default})",
    )
    parser.add_argument(
        "--overwrite", action="store_true",
        help="replace files that already exist in --out (otherwise the command refuses)",
    )


#: Output-folder locks held by this command until it ends (:func:`prepare_out_dir`).
_LOCKS: list[FolderLock] = []


def release_locks() -> None:
    """Drop the output-folder locks this command took (called when the command ends)."""
    while _LOCKS:
        _LOCKS.pop().release()


def lock_out_dir(folder: str | Path, what: str) -> Path:
    """Hold ``folder``'s :class:`~auvctl._files.FolderLock` until the command ends; remove
    the scratch folders of a killed earlier run (:func:`~auvctl._files.remove_leftovers`).

    Raises
    ------
    OutputExistsError
        If another process holds the lock.
    """
    path = Path(folder)
    _LOCKS.append(FolderLock(path, what).acquire())
    remove_leftovers(path)
    return path


def prepare_out_dir(out: str | Path, files: list[str], overwrite: bool,
                    what: str = "an auvctl command") -> Path:
    """Create ``out``, lock it, and check the exact set of entries the command writes there.

    Parameters
    ----------
    out : str or pathlib.Path
        Output folder; created if missing.
    files : list of str
        Names of the files (and folders, written with a trailing ``/``) the command will
        write in it: all of them, nothing else is ever touched.
    overwrite : bool
        Whether replacing existing files was asked for.
    what : str
        What holds the lock, for the message a second process gets.

    Raises
    ------
    OutputExistsError
        If any of ``files`` exists and ``overwrite`` is false, if one is a symlink, FIFO or
        device, or if another process writes into ``out``; nothing is written then.
    """
    path = check_output_set(out, files, overwrite)
    path.mkdir(parents=True, exist_ok=True)
    lock_out_dir(path, what)
    check_output_set(path, files, overwrite)  # again, now that nobody else writes there
    return path


def check_out_file(file: str | Path, overwrite: bool) -> Path:
    """Check that the output file ``file`` may be written (before any work is done).

    Locks the file's folder for the rest of the command (a second process writing there
    is refused).

    Parameters
    ----------
    file : str or pathlib.Path
        The file a command will write (atomically, through ``auvctl._files``).
    overwrite : bool
        Whether replacing an existing file was asked for.

    Raises
    ------
    OutputExistsError
        If ``file`` exists and ``overwrite`` is false, or it is a folder, symlink, FIFO or
        device, or its folder does not exist.
    """
    path = Path(file)
    if path.is_dir() and not path.is_symlink():
        raise OutputExistsError(f"{path} is a folder; expected a file name")
    check_target(path)
    if os.path.lexists(path) and not overwrite:
        raise OutputExistsError(f"{path} already exists; pass --overwrite to replace it, "
                                "or choose another file")
    if not path.parent.is_dir():
        raise OutputExistsError(f"{path.parent} is not a folder; create it first, or choose "
                                "another file")
    lock_out_dir(path.parent, "an auvctl command")
    return path


def print_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON on standard output."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


#: Output formats of the commands that print tables.
FORMATS = ("text", "markdown", "csv", "json")


def add_format_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--format``, its shorthand ``--json`` and ``--width`` to a command's parser."""
    parser.add_argument(
        "--format", choices=FORMATS, default=None,
        help="text: aligned tables that fit the terminal (default); markdown: pipe tables; "
             "csv: the tables as CSV at full precision; json: snake_case keys with units")
    parser.add_argument("--json", action="store_true", help="same as --format json")
    parser.add_argument(
        "--width", type=int, default=None, metavar="COLS",
        help="line width of the text format (default: the terminal's, 100 when not a "
             "terminal)")


def output_format(args: argparse.Namespace) -> str:
    """The format asked for: ``--format``, else ``json`` with ``--json``, else ``text``."""
    if getattr(args, "json", False):
        if args.format not in (None, "json"):
            from ..exceptions import InputError

            raise InputError(f"--json and --format {args.format} ask for two formats; "
                             "give one")
        return "json"
    return args.format or "text"


def terminal_width(args: argparse.Namespace | None = None) -> int:
    """``--width``, else the terminal's width (``COLUMNS`` honoured), else 100."""
    width = getattr(args, "width", None)
    if width is not None:
        if width < 20:
            from ..exceptions import InputError

            raise InputError(f"--width: expected at least 20 columns, got {width}")
        return width
    return shutil.get_terminal_size((100, 24)).columns


def table_json(table: Any) -> dict[str, Any]:
    """A :class:`~auvctl.tables.Table` in the JSON convention of every command.

    ``{"title", "columns": {key: column as shown}, "rows": [{key: value}], "notes"}``
    with snake_case keys carrying their unit (:func:`~auvctl.tables.json_key`).
    """
    return {"title": table.caption, "columns": table.json_columns(),
            "rows": table.json_records(), "notes": list(table.notes)}


def print_output(args: argparse.Namespace, tables: list[Any], extra: dict | None = None,
                 before: list[str] = ()) -> None:
    """Print a command's tables in the format asked for (``--format``/``--json``).

    JSON: ``extra`` (the command's own keys) and ``"tables"``, a list of
    :func:`table_json`; text: the lines of ``before`` (wrapped to the width), then the
    tables; Markdown and CSV: the tables only.
    """
    import textwrap

    fmt = output_format(args)
    if fmt == "json":
        print_json({**(extra or {}), "tables": [table_json(t) for t in tables]})
        return
    width = terminal_width(args)
    if fmt == "text":
        for line in before:
            print(textwrap.fill(line, width, subsequent_indent="  ") if line else "")
    print_tables(tables, fmt, width)


def print_tables(tables: list[Any], fmt: str, width: int) -> None:
    """Print tables in ``fmt`` (``text``, ``markdown`` or ``csv``), separated by a blank line."""
    for k, table in enumerate(tables):
        if k:
            sys.stdout.write("\n")
        if fmt == "markdown":
            sys.stdout.write(table.to_markdown())
        elif fmt == "csv":
            buf = io.StringIO()
            table.write_csv(buf)
            sys.stdout.write(buf.getvalue())
        else:
            sys.stdout.write(table.to_text(width))


# -- one vocabulary: names, notes, shared options -----------------------------------------

def note(args: argparse.Namespace, text: str) -> None:
    """One line ``auvctl COMMAND: note: TEXT`` on standard error (an accepted old spelling,
    an option renamed); never on standard output, so ``--json`` stays parseable."""
    print(f"auvctl {getattr(args, 'command', '') or ''}: note: {text}", file=sys.stderr)


def known_name(args: argparse.Namespace, what: str, name: str, choices: list[str]) -> str:
    """``name`` if it is one of ``choices`` (an old underscore spelling respelt, with a
    note), else :class:`~auvctl.exceptions.InputError` naming the three closest.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments (for the note's prefix).
    what : str
        What the name names (``"method"``, ``"study"``), for the message.
    name : str
        The name given.
    choices : list of str
        The known names.
    """
    from ..config import closest_names, hyphenated
    from ..exceptions import InputError

    respelt, why = hyphenated(name, choices)
    if why:
        note(args, why)
    if respelt not in choices:
        raise InputError(f"unknown {what} {name!r}{closest_names(name, choices)}")
    return respelt


def add_vehicle_argument(parser: argparse.ArgumentParser, default: str | None = "paper-auv",
                         positional: bool = False) -> None:
    """``--vehicle NAME`` (a built-in name or a TOML file), as every command spells it.

    With ``positional``, the command's old positional vehicle is still read (with a note,
    see :func:`vehicle_arg`) but not shown in the usage.
    """
    shown = default if default is not None else "the scenario's, else paper-auv"
    parser.add_argument("--vehicle", metavar="NAME", default=None,
                        help=f"built-in vehicle name or vehicle TOML file (default {shown}; "
                             "'auvctl list vehicles')")
    parser.set_defaults(vehicle_default=default)
    if positional:
        parser.add_argument("vehicle_positional", nargs="?", default=None,
                            help=argparse.SUPPRESS)


def add_problem_argument(parser: argparse.ArgumentParser) -> None:
    """``--problem NAME|FILE``: a raw allocation problem instead of a vehicle."""
    parser.add_argument("--problem", default=None, metavar="NAME|FILE",
                        help="a raw allocation problem instead of a vehicle: a built-in one "
                             "(admire, px4-quad-x, paparazzi-4x6; 'auvctl list problems') or "
                             "a TOML file with B (a list of rows), lower, upper and optional "
                             "names, dof_names, weights, unit, name, source")


def allocation_target(args: argparse.Namespace):
    """The vehicle (``--vehicle``) or raw problem (``--problem``) a command works on, and
    whether it is a raw problem; both given is refused in one line."""
    from ..exceptions import InputError

    if getattr(args, "problem", None) is not None:
        if args.vehicle is not None or getattr(args, "vehicle_positional", None) is not None:
            raise InputError("give --vehicle or --problem, not both")
        from ..allocation import load_problem

        return load_problem(args.problem), True
    from ..params import load_vehicle

    return load_vehicle(vehicle_arg(args)), False


def vehicle_arg(args: argparse.Namespace) -> str | None:
    """The vehicle asked for: ``--vehicle``, else an old positional one (with a note),
    else the command's default."""
    from ..exceptions import InputError

    old = getattr(args, "vehicle_positional", None)
    if old is not None:
        if args.vehicle is not None:
            raise InputError(f"the vehicle is given twice ({old!r} and --vehicle "
                             f"{args.vehicle!r}); give --vehicle only")
        note(args, f"the vehicle is an option now: --vehicle {old}")
        return old
    return args.vehicle if args.vehicle is not None else getattr(args, "vehicle_default",
                                                                 None)


def add_failed_argument(parser: argparse.ArgumentParser, help_tail: str = "default none"
                        ) -> None:
    """``--failed T1,T4`` (names or 1-based numbers; also ``1,4`` or ``T1 T4``)."""
    parser.add_argument("--failed", nargs="+", default=None, metavar="T",
                        help="failed thrusters by name or 1-based number, comma- or "
                             f"space-separated: T1,T4 or 1,4 or T1 T4 ({help_tail})")


def failed_text(args: argparse.Namespace) -> str | None:
    """``--failed`` as one comma-separated string (None when not given)."""
    items = getattr(args, "failed", None)
    return None if items is None else ",".join(items)


def add_method_argument(parser: argparse.ArgumentParser, default: str | None,
                        many: bool = False, old: tuple[str, ...] = (),
                        extra: tuple[str, ...] = ()) -> None:
    """``--method NAME`` (``many``: ``--method a,b``), the one option naming an allocation
    method; the old option names in ``old`` still work, with a note."""
    what = ("allocation methods, comma-separated" if many else "allocation method")
    shown = "" if default is None else f" (default {default})"
    parser.add_argument("--method", metavar="LIST" if many else "NAME", default=None,
                        help=f"{what}{shown}; 'auvctl list methods' shows them"
                             + (f"; also {', '.join(extra)}" if extra else ""))
    parser.set_defaults(method_default=default, method_old=(), method_extra=extra)
    for flag in old:
        parser.add_argument(flag, dest=f"old_{flag.strip('-').replace('-', '_')}",
                            default=None, help=argparse.SUPPRESS)
    parser.set_defaults(method_old=old)


def method_names(args: argparse.Namespace) -> list[str]:
    """The method names asked for (validated, hyphenated), or ``[]`` for the default."""
    from ..allocation import ALLOCATOR_NAMES

    text = args.method
    for flag in getattr(args, "method_old", ()):
        value = getattr(args, f"old_{flag.strip('-').replace('-', '_')}", None)
        if value is not None:
            if text is not None:
                from ..exceptions import InputError

                raise InputError(f"--method and {flag} name the method twice; give --method")
            note(args, f"{flag} is spelt --method now")
            text = value
    if text is None:
        text = args.method_default or ""
    choices = [*ALLOCATOR_NAMES, *getattr(args, "method_extra", ())]
    return [known_name(args, "method", m.strip(), choices)
            for m in text.split(",") if m.strip()]


def add_out_argument_optional(parser: argparse.ArgumentParser, what: str) -> None:
    """``--out DIR`` for a query command: files are written only when it is given."""
    parser.add_argument("--out", metavar="DIR", default=None,
                        help=f"also write {what} into DIR (nothing is written without it)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace files that already exist in --out (otherwise the "
                             "command refuses)")


def print_written(paths: list[Any], width: int | None = None,
                  stream: Any = None) -> None:
    """Say which files were written: ``wrote N files in DIR:`` and their names wrapped to
    the width (one line for a single file), never one endless line."""
    import os
    import textwrap

    stream = stream or sys.stdout
    width = width or shutil.get_terminal_size((100, 24)).columns
    paths = [str(p) for p in paths]
    if not paths:
        return
    if len(paths) == 1:
        print(textwrap.fill(f"wrote {paths[0]}", width, break_long_words=True,
                            subsequent_indent="  "), file=stream)
        return
    folder = os.path.commonpath(paths) if len({os.path.dirname(p) for p in paths}) else ""
    if folder in paths:
        folder = os.path.dirname(folder)
    names = [os.path.relpath(p, folder) if folder else p for p in paths]
    print(textwrap.fill(f"wrote {len(paths)} files in {folder or '.'}:", width,
                        break_long_words=True, subsequent_indent="  "), file=stream)
    print(textwrap.fill(", ".join(names), width, initial_indent="  ",
                        subsequent_indent="  ", break_long_words=True,
                        break_on_hyphens=False), file=stream)


class Progress:
    """Progress of a long command on standard error: a bar on a terminal, else plain lines.

    Plain lines (a log file, a CI job, a pipe) say ``label: done/total unit (elapsed s)``
    at most every ``interval`` seconds and at the end, so a redirected stderr shows that
    the command is alive without filling with bar redraws. ``enabled=False`` shows nothing.

    Parameters
    ----------
    label : str
        What is running (``"methods"``, the scenario's name).
    total : float
        Amount of work (runs, simulated seconds, cases).
    unit : str
        Its unit, for the lines (``"runs"``, ``"s simulated"``).
    enabled : bool
        Whether to show anything (off with ``--json``/``--no-progress``).
    interval : float, default 5
        Least time between two plain lines [s].
    """

    def __init__(self, label: str, total: float, unit: str, enabled: bool = True,
                 interval: float = 5.0, stream: Any = None) -> None:
        import time

        self.stream = stream or sys.stderr
        self.label, self.total, self.unit = label, float(total), unit
        self.enabled = enabled
        self.interval = interval
        self.done = 0.0
        self.t0 = time.perf_counter()
        self.last = -float("inf")  # the first line at once
        self.bar = None
        if enabled and self.stream.isatty():
            from tqdm import tqdm

            fmt = ("{l_bar}{bar}| {n:.0f}/{total:.0f} " + unit + " [{elapsed}{postfix}]"
                   if total else "{desc}: [{elapsed}{postfix}]")
            self.bar = tqdm(total=total or None, desc=label, file=self.stream,
                            unit=(unit.split() or ["it"])[0], bar_format=fmt)

    def update(self, amount: float = 1.0, message: str = "") -> None:
        """``amount`` more work done (``message``: what, for the plain line)."""
        import time

        self.done += amount
        if not self.enabled:
            return
        if self.bar is not None:
            if amount:
                self.bar.update(amount)
            if message:
                self.bar.set_postfix_str(message, refresh=not amount)
            return
        now = time.perf_counter()
        if now - self.last >= self.interval:
            self._line(message)
            self.last = now

    def _line(self, message: str = "") -> None:
        import time

        count = f" {self.done:.0f}/{self.total:.0f} {self.unit}," if self.total else ""
        tail = f": {message}" if message else ""
        print(f"{self.label} ({count.lstrip()} {time.perf_counter() - self.t0:.0f} s){tail}"
              .replace("( ", "("), file=self.stream, flush=True)

    def step(self, message: str) -> None:
        """Say what is running now (a phase without a count), as :meth:`update` does."""
        self.update(0.0, message)

    def close(self) -> None:
        """End the bar, or write the last plain line."""
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            self._line("done" if self.done >= self.total else "stopped")

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
