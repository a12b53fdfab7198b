"""Pieces shared by the CLI commands: output folders, JSON printing, signals."""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .._json import to_jsonable
from ..exceptions import OutputExistsError

__all__ = ["add_out_argument", "prepare_out_dir", "check_out_file", "print_json",
           "to_jsonable", "Terminated", "exit_status", "interrupt_name",
           "signals_as_interrupts"]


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
def signals_as_interrupts() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated` in the main thread.

    The first such signal raises; later ones are ignored while the command saves its
    results and stops (SIGKILL still stops it at once). The previous handlers are restored
    on exit. Nothing is changed outside the main thread or where the signals do not exist.
    """
    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}

    def handler(signum: int, frame: object) -> None:
        for n in names:
            signal.signal(getattr(signal, n), signal.SIG_IGN)
        raise Terminated(signum)

    for n in names:
        previous[n] = signal.signal(getattr(signal, n), handler)
    try:
        yield
    finally:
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


def prepare_out_dir(out: str | Path, files: list[str], overwrite: bool) -> Path:
    """Create ``out`` and check that none of ``files`` would be overwritten unasked.

    Parameters
    ----------
    out : str or pathlib.Path
        Output folder; created if missing.
    files : list of str
        Names of the files the command will write in it.
    overwrite : bool
        Whether replacing existing files was asked for.

    Raises
    ------
    OutputExistsError
        If any of ``files`` exists and ``overwrite`` is false; nothing is written then.
    """
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise OutputExistsError(f"{path} exists and is not a folder")
    existing = [f for f in files if (path / f).exists()]
    if existing and not overwrite:
        raise OutputExistsError(
            f"{path / existing[0]} already exists; pass --overwrite to replace it, "
            "or choose another --out"
        )
    path.mkdir(parents=True, exist_ok=True)
    return path


def check_out_file(file: str | Path, overwrite: bool) -> Path:
    """Check that the output file ``file`` may be written (before any work is done).

    Parameters
    ----------
    file : str or pathlib.Path
        The file a command will write (atomically, through ``auvctl._files``).
    overwrite : bool
        Whether replacing an existing file was asked for.

    Raises
    ------
    OutputExistsError
        If ``file`` exists and ``overwrite`` is false, or it is a folder, or its folder
        does not exist.
    """
    path = Path(file)
    if path.is_dir():
        raise OutputExistsError(f"{path} is a folder; expected a file name")
    if path.exists() and not overwrite:
        raise OutputExistsError(f"{path} already exists; pass --overwrite to replace it, "
                                "or choose another file")
    if not path.parent.is_dir():
        raise OutputExistsError(f"{path.parent} is not a folder; create it first, or choose "
                                "another file")
    return path


def print_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON on standard output."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")
