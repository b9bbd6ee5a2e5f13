"""One writer per output: an exclusive lock file of vbi's own beside the output.

``vbi run -o``, ``vbi batch`` and ``vbi export`` hold :func:`output_lock` on each file they
write for as long as they write it. The lock is ``<output>.lock``: an advisory ``flock`` on
it (released by the kernel when its holder dies, however it dies) plus its content, one JSON
line naming the holder (host, pid, command, since when), so that a second writer is refused
with a message that says who holds the output. HDF5's own file locking is not relied on (it
can be switched off with ``HDF5_USE_FILE_LOCKING=FALSE`` and does not stop a replacement by
rename).

Where ``flock`` is not available (some network file systems), the content decides: a lock
file naming a live process on this host, or any process on another host, is held; one naming
a dead process on this host is stale and taken over.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import os
import socket
import sys
from collections.abc import Iterator
from pathlib import Path

from vbi.errors import InputError, Problem
from vbi.io.atomic import pid_alive

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["lock_path", "output_lock"]


def lock_path(path: str | os.PathLike) -> Path:
    """The lock file of the output ``path``: ``<name>.lock`` beside it."""
    path = Path(path)
    return path.with_name(f"{path.name}.lock")


def _holder_text(raw: bytes) -> str:
    try:
        holder = json.loads(raw.decode())
        return (
            f"vbi (pid {holder['pid']} on {holder['host']}, since {holder['since']}: "
            f"{holder['command']})"
        )
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        return "another vbi process"


def _holder(raw: bytes) -> tuple[str | None, int | None]:
    try:
        holder = json.loads(raw.decode())
        return str(holder["host"]), int(holder["pid"])
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        return None, None


def _refuse(path: Path, raw: bytes) -> InputError:
    return InputError(
        Problem(
            str(path),
            (),
            f"is being written by {_holder_text(raw)}; wait for it to finish or stop it "
            f"(lock {lock_path(path)})",
        )
    )


def _read(fd: int) -> bytes:
    return os.pread(fd, 4096, 0)


@contextlib.contextmanager
def output_lock(path: str | os.PathLike) -> Iterator[Path]:
    """Hold the exclusive write lock of the output ``path`` for the ``with`` block.

    Raises
    ------
    InputError
        If another process holds it (the message names it), or the lock file cannot be
        created.
    """
    path = Path(path)
    lock = lock_path(path)
    me = {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "since": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "command": " ".join(["vbi", *sys.argv[1:]])[:500],
    }
    fd = _acquire(path, lock)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
        yield lock
    finally:
        with contextlib.suppress(OSError):
            if _same_file(fd, lock):
                lock.unlink()
        os.close(fd)


def _same_file(fd: int, lock: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(lock)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _acquire(path: Path, lock: Path) -> int:
    """An open descriptor of ``lock``, locked by this process (missing directories are
    created: the writer would create them anyway)."""
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            Problem(str(path), (), f"cannot create the directory {lock.parent}: {exc.strerror}")
        ) from None
    for _ in range(20):
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise InputError(
                Problem(str(path), (), f"cannot create the lock file {lock}: {exc.strerror}")
            ) from None
        try:
            if not _lock_fd(fd):
                raise _refuse(path, _read(fd))
            if not _same_file(fd, lock):  # the holder removed it as we opened it: again
                os.close(fd)
                continue
            host, pid = _holder(_read(fd))
            if (
                fcntl is None
                and pid is not None
                and (host != socket.gethostname() or (pid != os.getpid() and pid_alive(pid)))
            ):
                raise _refuse(path, _read(fd))
            return fd
        except BaseException:
            with contextlib.suppress(OSError):
                os.close(fd)
            raise
    raise InputError(Problem(str(path), (), f"cannot take the lock {lock}"))  # pragma: no cover


def _lock_fd(fd: int) -> bool:
    """Take the flock of ``fd`` without waiting; False if another process holds it."""
    if fcntl is None:  # pragma: no cover
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        if exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS):  # no flock here
            host, pid = _holder(_read(fd))
            if pid is None:
                return True
            mine = host == socket.gethostname()
            return mine and (pid == os.getpid() or not pid_alive(pid))
        raise
    return True
