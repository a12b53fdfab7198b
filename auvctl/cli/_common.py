"""Pieces shared by the CLI commands: output folders, JSON printing, numbers to JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .._json import to_jsonable
from ..exceptions import OutputExistsError

__all__ = ["add_out_argument", "prepare_out_dir", "check_out_file", "print_json",
           "to_jsonable"]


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
