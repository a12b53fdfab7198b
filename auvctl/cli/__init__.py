"""The ``auvctl`` command line: one entry point, one module per command.

Each command module in :data:`COMMANDS` has ``register(subparsers)``, which adds its parser
and sets ``func`` to the handler. Heavy libraries (cvxpy, python-control, matplotlib) are
imported inside the handlers so that ``auvctl --help`` stays fast. Every
:class:`~auvctl.exceptions.AuvctlError` (and any ``OSError``) becomes one line on standard
error and exit status 2 (as does running out of memory); any other exception is a bug in
auvctl and becomes one line and exit status 3. Nothing prints a traceback unless
``AUVCTL_DEBUG=1`` is set.
SIGTERM and SIGHUP are handled like Ctrl-C: the command saves what it has, says so in one
line, and exits with 128 + the signal's number (130 for Ctrl-C, 143 for SIGTERM).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys
from collections.abc import Sequence

from ..exceptions import AuvctlError
from ._common import exit_status, interrupt_name, release_locks, signals_as_interrupts

__all__ = ["main", "build_parser", "COMMANDS"]

#: Command modules (``auvctl.cli.<name>``), in the order ``--help`` lists them.
COMMANDS: list[str] = [
    "report",
    "list",
    "info",
    "thruster",
    "identify",
    "simulate",
    "linearize",
    "scenarios",
    "allocate",
    "methods",
    "faults",
    "attainable",
    "campaign",
    "detect",
    "plot",
    "compare",
    "schema",
    "completion",
]

#: Exit status for an error in the input or the run (one line on standard error).
EXIT_ERROR = 2
#: Exit status for an unexpected exception, which is a bug (one line on standard error).
EXIT_INTERNAL = 3
#: Allocations between two collections of the youngest generation in the command-line
#: process (:func:`main`; Python's default is 700). Garbage in cycles then waits for at
#: most this many new objects (a few MB), which no command notices.
GC_THRESHOLD = 10_000


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every registered subcommand."""
    from .._version import __version__

    parser = argparse.ArgumentParser(
        prog="auvctl",
        description="Thruster fault-tolerant control analysis for underwater vehicles.",
        epilog="Run 'auvctl COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--version", action="version", version=f"auvctl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 on success).

    Without ``argv`` it runs as the process itself (the ``auvctl`` script,
    ``python -m auvctl``), and tunes Python's cyclic garbage collector for a process that
    builds a large, long-lived heap once (Numba's registries of implementations, which a
    compiled run loads: over 100,000 objects) and then exits:

    - the collection of the youngest generation waits for :data:`GC_THRESHOLD`
      allocations instead of Python's 700, so the collector does not walk the growing
      heap some 270 times while Numba loads (0.12 s of a fresh ``auvctl simulate``; 0.05 s
      with it);
    - when the command returns, every object is frozen (:func:`gc.freeze`), so the
      interpreter's last collection at exit does not walk them (0.2 s). Nothing is lost
      by it: the process ends next, its files are closed by then, and ``atexit`` handlers
      run as before.
    """
    young, *older = gc.get_threshold()
    if argv is None and 0 < young < GC_THRESHOLD:  # 0: collection switched off, kept so
        gc.set_threshold(GC_THRESHOLD, *older)
    try:
        return _run(argv)
    finally:
        if argv is None:
            gc.freeze()


def _run(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        # Run as the process itself (no argv given), an interrupted command keeps later
        # signals ignored until it exits; called from Python, the caller's handlers return.
        with signals_as_interrupts(stay_ignored=argv is None):
            try:
                return int(args.func(args) or 0)
            finally:
                release_locks()
    except BrokenPipeError:
        # The reader of our output went away (``auvctl ... | head``): not an error of ours.
        # Point stdout at devnull so the interpreter's final flush does not complain.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (AuvctlError, OSError) as exc:
        if os.environ.get("AUVCTL_DEBUG"):
            raise
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"auvctl {args.command}: error: {message}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt as exc:
        print(f"auvctl {args.command}: {interrupt_name(exc)}", file=sys.stderr)
        return exit_status(exc)
    except MemoryError:
        if os.environ.get("AUVCTL_DEBUG"):
            raise
        print(f"auvctl {args.command}: error: out of memory; the run is too large for this "
              "machine (reduce its duration, rate or number of samples)", file=sys.stderr)
        return EXIT_ERROR
    except Exception as exc:  # noqa: BLE001 - last resort: never a traceback for a user
        if os.environ.get("AUVCTL_DEBUG"):
            raise
        broken = _broken_compile_cache(exc)
        if broken is not None:
            print(f"auvctl {args.command}: error: Numba's compile cache in {broken} is "
                  f"damaged ({type(exc).__name__}); delete that folder (it is rebuilt on the "
                  "next run)", file=sys.stderr)
            return EXIT_ERROR
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        print(f"auvctl {args.command}: internal error: {type(exc).__name__}: {text} (a bug "
              "in auvctl; AUVCTL_DEBUG=1 shows the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


def _broken_compile_cache(exc: BaseException) -> str | None:
    """The folder of Numba's cache if ``exc`` came from reading a damaged cache file there.

    Numba unpickles its index and data files (``*.nbi``, ``*.nbc``) without checking
    them; a truncated one raises ``UnpicklingError``, ``EOFError`` or ``ValueError`` from
    inside ``numba/core/caching.py``.
    """
    import pickle

    if not isinstance(exc, pickle.UnpicklingError | EOFError | ValueError | TypeError):
        return None
    tb = exc.__traceback__
    found = None
    while tb is not None:
        code = tb.tb_frame.f_code
        if "numba" in code.co_filename and "caching" in code.co_filename:
            owner = tb.tb_frame.f_locals.get("self")
            found = getattr(owner, "_cache_path", None) or found or "Numba's cache folder"
        tb = tb.tb_next
    return None if found is None else str(found)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
