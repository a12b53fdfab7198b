"""Output files that are never half-written (private): atomic writes, folder swaps, locks.

Every file auvctl writes goes through :func:`atomic_write` (or :func:`atomic_path` for a
library that writes by file name: NumPy, Matplotlib, pyarrow): the content goes to a
temporary file in the same folder, is flushed to disk, and only then renamed over the
target with :func:`os.replace`, which POSIX and Windows perform atomically on one file
system. A reader, or the next run after a kill, sees either the old file whole or the new
one whole, never a mix or an empty file; an exception (``KeyboardInterrupt`` included)
removes the temporary file and leaves the target as it was.

A folder of several files (the report) is written into a staging folder first and swapped
into place at the end (:func:`swap_into`), with SIGINT and SIGTERM held back during the
few renames (:func:`deferred_signals`). :class:`FolderLock` keeps two processes from
writing into one folder at once; the operating system releases it when its process ends,
however it ends, so a killed run never leaves a stale lock behind.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from .exceptions import OutputExistsError

__all__ = [
    "atomic_write",
    "atomic_path",
    "write_text",
    "deferred_signals",
    "swap_into",
    "FolderLock",
    "replace_file",
]


def replace_file(src: str | Path, dst: str | Path) -> None:
    """Rename ``src`` over ``dst`` atomically (:func:`os.replace`; one place to inject faults).

    Parameters
    ----------
    src, dst : str or pathlib.Path
        Paths in the same folder (or at least on the same file system).
    """
    os.replace(src, dst)


def _fsync_folder(folder: Path) -> None:
    """Flush a folder's entries (the rename) to disk where the platform allows it."""
    if os.name != "posix":  # pragma: no cover - Windows has no directory fsync
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse it; the data is synced
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write instead of ``path``; renamed over ``path`` on success.

    The temporary name sits in the same folder and keeps ``path``'s suffix, so a writer that
    chooses its format from the suffix (``savefig``, ``np.savez``) writes the right one.

    Parameters
    ----------
    path : str or pathlib.Path
        The final file.

    Yields
    ------
    pathlib.Path
        Where to write. After the ``with`` block it is renamed over ``path``; if the block
        raises, it is deleted and ``path`` is left as it was.
    """
    path = Path(path)
    for _ in range(100):
        tmp = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.tmp{path.suffix}")
        try:
            # 0o666 less the umask: the file gets the permissions a plain open() gives it.
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            break
        except FileExistsError:  # pragma: no cover - a 32-bit random name taken
            continue
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        replace_file(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", **open_kwargs: Any) -> Iterator[IO]:
    """Open a file for writing that replaces ``path`` only once it is complete.

    Parameters
    ----------
    path : str or pathlib.Path
        The final file.
    mode : {"w", "wb"}, default "w"
        Text or binary.
    **open_kwargs
        Passed to :func:`open` (``newline=""``, ``encoding=...``); text defaults to UTF-8.

    Yields
    ------
    file object
        Write to it inside the ``with`` block.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write: mode must be 'w' or 'wb', got {mode!r}")
    if mode == "w":
        open_kwargs.setdefault("encoding", "utf-8")
    with atomic_path(path) as tmp, open(tmp, mode, **open_kwargs) as fh:
        yield fh


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically and return the path.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    text : str
        Its content.
    """
    with atomic_write(path) as fh:
        fh.write(text)
    return Path(path)


_HELD = tuple(s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None),
                          getattr(signal, "SIGHUP", None)) if s is not None)


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold back SIGINT, SIGTERM and SIGHUP for the ``with`` block; deliver them after it.

    Used around a few renames that must all happen or none. Does nothing where signals
    cannot be blocked (Windows, a thread other than the main one).
    """
    can_block = (hasattr(signal, "pthread_sigmask")
                 and threading.current_thread() is threading.main_thread())
    if not can_block:  # pragma: no cover - Windows
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def swap_into(staging: str | Path, target: str | Path, names: list[str]) -> None:
    """Move the entries ``names`` of folder ``staging`` into ``target``, replacing old ones.

    Old entries are first moved aside, then the new ones renamed in, then the old ones
    deleted; signals are held back meanwhile (:func:`deferred_signals`), so an interruption
    cannot leave a mix of old and new entries. ``staging`` is removed afterwards.

    Parameters
    ----------
    staging : str or pathlib.Path
        Folder holding the new entries (on the same file system as ``target``).
    target : str or pathlib.Path
        Folder to put them in.
    names : list of str
        Entry names (files or folders) to move; the last one is moved last (put the file
        that points at the others, such as an index page, there).
    """
    staging, target = Path(staging), Path(target)
    old = Path(tempfile.mkdtemp(prefix=".old.", dir=target))
    with deferred_signals():
        for name in names:
            if (target / name).exists() and not (target / name).is_file():
                replace_file(target / name, old / name)
        for name in names:
            replace_file(staging / name, target / name)
    _fsync_folder(target)
    shutil.rmtree(old, ignore_errors=True)
    shutil.rmtree(staging, ignore_errors=True)


class FolderLock:
    """An exclusive lock on a folder, held by this process until :meth:`release`.

    POSIX: an ``flock`` on the folder itself (no file is created). Elsewhere: a lock on the
    file ``.auvctl.lock`` inside it. Either way the operating system drops the lock when the
    process ends, so a killed process leaves no stale lock. Usable as a context manager.

    Parameters
    ----------
    folder : str or pathlib.Path
        An existing folder.
    what : str, default "a run"
        What holds the lock, for the error message.

    Raises
    ------
    OutputExistsError
        From :meth:`acquire`, if another process holds the lock.
    """

    def __init__(self, folder: str | Path, what: str = "a run") -> None:
        self.folder = Path(folder)
        self.what = what
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the lock, or raise :class:`OutputExistsError` at once if it is held."""
        if self._fd is not None:
            return self
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows
            fcntl = None
        if fcntl is not None:
            fd = os.open(self.folder, os.O_RDONLY)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise OutputExistsError(
                    f"{self.folder} is in use by {self.what} of another process (it holds the "
                    "folder's lock); wait for it to finish, or use another output folder"
                ) from None
        else:  # pragma: no cover - Windows
            import msvcrt

            fd = os.open(self.folder / ".auvctl.lock", os.O_RDWR | os.O_CREAT)
            try:
                msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
            except OSError:
                os.close(fd)
                raise OutputExistsError(
                    f"{self.folder} is in use by {self.what} of another process; wait for it "
                    "to finish, or use another output folder") from None
        self._fd = fd
        return self

    def release(self) -> None:
        """Drop the lock (closing the descriptor releases it)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
