"""Atomic file replacement: write to a temporary file beside the target, then rename.

An interrupted write (an exception, Ctrl-C, a crash) never leaves a half-written file at the
target path and never destroys a file that was already there: the new content becomes
visible only through ``os.replace``, which is atomic on POSIX and Windows when source and
destination are on the same file system — hence the temporary file lives in the target's
directory.

The temporary file is named ``.<target name>.<host>-<pid>.<random>.tmp<suffix>``, so that one
left behind by a writer that was killed (SIGKILL, a power cut) is recognisable:
:func:`stale_temporaries` removes those whose writer is gone (a dead pid on this host) and
reports the others. :func:`write_bytes` checks the free space before it writes (a full disk
is one :class:`OSError`, ``ENOSPC``, before anything is written) and :class:`InterruptGuard`
holds Ctrl-C back while a file is written, so that an interrupt ends the write cleanly —
the temporary file removed, the old target kept — instead of being swallowed inside a
library callback.

Example
-------
>>> with atomic_path("results.h5") as tmp:       # doctest: +SKIP
...     h5py.File(tmp, "w").close()               # write anything to tmp
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import signal
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "SPACE_MARGIN",
    "InterruptGuard",
    "atomic_path",
    "ensure_space",
    "fsync_path",
    "pid_alive",
    "stale_temporaries",
    "write_bytes",
]

#: Bytes that must stay free beyond what a write needs (file system metadata, the journal).
SPACE_MARGIN = 1 << 20

#: Environment variable (seconds) that slows :func:`write_bytes` between its blocks, so that
#: tests can interrupt or kill a writer while its temporary file exists.
SLOW_WRITE_ENV = "VBI_TEST_SLOW_WRITE"

_BLOCK = 1 << 20


def _host() -> str:
    """This host's name, made safe for a file name."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", socket.gethostname()) or "host"


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


def stale_temporaries(target: str | os.PathLike, *, every_name: bool = False) -> list[str]:
    """Remove the temporary files that writers of ``target`` left behind when killed.

    Parameters
    ----------
    every_name : bool
        Those of every file in ``target``'s directory, not only of ``target``.

    Returns
    -------
    list of str
        One line for each temporary file that was kept because its writer may still run
        (a live pid on this host, or another host); empty when none remain.
    """
    target = Path(target)
    directory = target.parent if str(target.parent) else Path(".")
    name_part = r"\..+\." if every_name else re.escape(f".{target.name}.")
    pattern = re.compile(name_part + r"(?P<host>[A-Za-z0-9_-]+)-(?P<pid>\d+)\.[0-9a-f]+\.tmp")
    kept = []
    try:
        names = os.listdir(directory)
    except OSError:
        return []
    host = _host()
    for name in names:
        match = pattern.match(name)
        if match is None:
            continue
        pid = int(match["pid"])
        if match["host"] == host and not pid_alive(pid):
            with contextlib.suppress(OSError):
                (directory / name).unlink()
            continue
        kept.append(
            f"{directory / name}: a temporary file of a writer (pid {pid} on "
            f"{match['host']}) that may still run; not removed"
        )
    return kept


def ensure_space(directory: str | os.PathLike, needed: int, what: str | os.PathLike) -> None:
    """Raise ``OSError(ENOSPC)`` naming ``what`` unless ``directory``'s file system has
    ``needed`` bytes plus :data:`SPACE_MARGIN` free.

    HDF5 handles a full disk badly (a crash, or a file that no longer opens), so writers
    check before they start; a file system that cannot tell its free space passes.
    """
    try:
        free = shutil.disk_usage(directory).free
    except OSError:
        return
    if free < needed + SPACE_MARGIN:
        raise OSError(
            errno.ENOSPC,
            f"No space left on device: {_size(needed)} to write, {_size(free)} free in {directory}",
            str(what),
        )


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} GB"  # pragma: no cover


class InterruptGuard:
    """Hold SIGINT (Ctrl-C) and SIGTERM back while a file is written.

    Inside the ``with`` block a signal is only recorded; :meth:`check` raises
    ``KeyboardInterrupt`` if one came, and leaving the block raises it too (when the block
    itself did not raise). In a thread other than the main one the guard does nothing.
    """

    _SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.caught: int | None = None
        self._old: dict[int, object] = {}

    def __enter__(self) -> InterruptGuard:
        if threading.current_thread() is threading.main_thread():
            for sig in self._SIGNALS:
                try:
                    self._old[sig] = signal.signal(sig, self._record)
                except (ValueError, OSError):  # pragma: no cover
                    pass
        return self

    def _record(self, signum, frame) -> None:
        self.caught = signum

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if a signal came."""
        if self.caught is not None:
            raise KeyboardInterrupt

    def __exit__(self, kind, value, tb) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()
        if kind is None:
            self.check()


def write_bytes(target: str | os.PathLike, data: bytes, guard: InterruptGuard | None = None):
    """Write ``data`` to ``target`` atomically, checking the free space first.

    Parameters
    ----------
    guard : InterruptGuard, optional
        Checked between blocks and before the rename: an interrupt removes the temporary
        file and keeps the old target.

    Raises
    ------
    OSError
        ``ENOSPC`` (before anything is written, or from the write), or any other error of
        the write; the temporary file is removed and ``target`` is untouched.
    KeyboardInterrupt
        Through ``guard``.
    """
    target = Path(target)
    directory = target.parent if str(target.parent) else Path(".")
    ensure_space(directory, len(data), target)
    delay = float(os.environ.get(SLOW_WRITE_ENV, "0") or 0)
    view = memoryview(data)
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as f:
            for start in range(0, max(len(view), 1), _BLOCK):
                f.write(view[start : start + _BLOCK])
                if delay:
                    f.flush()
                    time.sleep(delay)
                if guard is not None:
                    guard.check()
        if guard is not None:
            guard.check()
    return target


def fsync_path(path: str | os.PathLike, *, directory: bool = False) -> None:
    """Flush ``path`` (a file, or a directory with ``directory=True``) to disk.

    Directory fsync makes a rename durable; platforms that cannot open a directory
    (Windows) skip it silently.
    """
    flags = os.O_RDONLY
    if directory:
        flags |= getattr(os, "O_DIRECTORY", 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        if directory:
            return
        raise
    try:
        os.fsync(fd)
    except OSError:
        if not directory:
            raise
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, *, suffix: str | None = None) -> Iterator[Path]:
    """A temporary path to write ``target``'s new content to; renamed over it on success.

    Parameters
    ----------
    target : path
        The file to create or replace. Its directory must exist.
    suffix : str, optional
        Suffix of the temporary file (default: the target's), for writers that look at it.

    Yields
    ------
    pathlib.Path
        A path in the target's directory. The file does not exist yet; the caller creates
        it (any writer, any number of times). When the ``with`` block ends normally the file
        is fsynced and atomically renamed to ``target`` (keeping an existing target's
        permission bits), and the directory is fsynced. When it raises — including
        ``KeyboardInterrupt`` — the temporary file is removed and ``target`` is untouched.

    Raises
    ------
    FileNotFoundError
        If the block ends without having created the temporary file.
    """
    target = Path(target)
    directory = target.parent if str(target.parent) else Path(".")
    suffix = target.suffix if suffix is None else suffix
    _refuse_input(target)
    if not directory.is_dir():
        raise FileNotFoundError(2, "no such directory", str(directory))
    try:
        tmp = _reserve(directory, target, suffix)
    except OSError as exc:  # name the target, not the temporary file
        raise type(exc)(exc.errno, exc.strerror, str(target)) from None
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"nothing was written to {tmp} for {target}")
        _keep_mode(target, tmp)
        fsync_path(tmp)
        os.replace(tmp, target)
        fsync_path(directory, directory=True)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _refuse_input(target: Path) -> None:
    """No command overwrites one of its own input files (see
    :func:`vbi.limits.recording_inputs`; ``vbi.cli.main`` records every command's)."""
    from vbi.limits import inputs_read

    read = inputs_read()
    if read and target.resolve() in read:
        from vbi.errors import InputError, Problem

        raise InputError(
            Problem(str(target), (), "is an input of this command; refusing to overwrite it")
        )


def _reserve(directory: Path, target: Path, suffix: str) -> Path:
    """A unique temporary name beside ``target`` that says which process writes it."""
    stem = f".{target.name}.{_host()}-{os.getpid()}"
    for _ in range(100):
        tmp = directory / f"{stem}.{secrets.token_hex(4)}.tmp{suffix}"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            continue
        os.close(fd)
        tmp.unlink()  # the writer creates it; this only checked that the name was free
        return tmp
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(target))  # pragma: no cover


def _keep_mode(target: Path, tmp: Path) -> None:
    """Give ``tmp`` the permission bits of an existing ``target``.

    A new target keeps the bits its writer created the file with (the umask default).
    """
    try:
        mode = target.stat().st_mode & 0o7777
    except FileNotFoundError:
        return
    os.chmod(tmp, mode)
