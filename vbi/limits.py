"""Resource limits on input: what a case, study or file may ask for before vbi refuses it.

Each limit has a default and an environment variable that raises (or lowers) it, e.g.
``VBI_MAX_HISTORY_BYTES=16GiB vbi run big.yaml``. Sizes accept a plain integer or a suffix
(``k``, ``M``, ``G``; ``KiB``, ``MiB``, ``GiB``). The table is :data:`LIMITS`; the README
("Limits") lists it. Every check runs before the memory it guards is allocated, and its error
names the limit, the size asked for and the variable that raises it.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import re
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from vbi.errors import InputError, Problem

__all__ = [
    "LIMITS",
    "Limit",
    "check_input_file",
    "check_output_path",
    "inputs_read",
    "limit",
    "note_input",
    "over_limit",
    "path_problem",
    "read_input_bytes",
    "recording_inputs",
]

#: The longest file name (one path component) and path the file systems vbi runs on take
#: (bytes): Linux's NAME_MAX and PATH_MAX.
NAME_MAX = 255
PATH_MAX = 4095

#: The input files accepted by :func:`check_input_file` while :func:`recording_inputs` runs.
_READ: contextvars.ContextVar[list[Path] | None] = contextvars.ContextVar(
    "vbi_inputs_read", default=None
)


@contextlib.contextmanager
def recording_inputs() -> Iterator[list[Path]]:
    """Collect the input files read inside the ``with`` block (every reader of vbi checks its
    file with :func:`check_input_file`): a list of resolved paths, in the order read, filled
    as the block runs (an enclosing block gets them too). A study digests them; commands
    refuse to overwrite them."""
    outer = _READ.get()
    seen: list[Path] = []
    token = _READ.set(seen)
    try:
        yield seen
    finally:
        _READ.reset(token)
        if outer is not None:  # an enclosing block records them too
            outer.extend(p for p in seen if p not in outer)


def note_input(path: str | os.PathLike) -> None:
    """Record ``path`` as an input file of the running :func:`recording_inputs` block (for
    readers that do not go through :func:`check_input_file`, such as those of results
    files)."""
    seen = _READ.get()
    if seen is not None:
        resolved = Path(path).resolve()
        if resolved not in seen:
            seen.append(resolved)


def inputs_read() -> tuple[Path, ...]:
    """The input files recorded so far by the running :func:`recording_inputs` block."""
    return tuple(_READ.get() or ())


@dataclass(frozen=True)
class Limit:
    """A documented resource limit.

    Attributes
    ----------
    name : str
        Short name (``history_bytes``).
    env : str
        Environment variable that overrides the default.
    default : int
    unit : str
        ``"bytes"`` or a count's noun.
    what : str
        What is limited, in a few words.
    """

    name: str
    env: str
    default: int
    unit: str
    what: str


LIMITS: dict[str, Limit] = {
    lim.name: lim
    for lim in (
        Limit("input_bytes", "VBI_MAX_INPUT_BYTES", 64 * 2**20, "bytes", "size of an input file"),
        Limit("yaml_depth", "VBI_MAX_YAML_DEPTH", 64, "levels", "nesting depth of a YAML document"),
        Limit("yaml_aliases", "VBI_MAX_YAML_ALIASES", 1000, "aliases", "YAML aliases (*name)"),
        Limit(
            "yaml_nodes",
            "VBI_MAX_YAML_NODES",
            200_000,
            "values",
            "values of a YAML document once its aliases are expanded",
        ),
        Limit(
            "history_bytes",
            "VBI_MAX_HISTORY_BYTES",
            4 * 2**30,
            "bytes",
            "memory of the histories a run holds (kept outputs and the march's window, float64)",
        ),
        Limit(
            "road_samples",
            "VBI_MAX_ROAD_SAMPLES",
            20_000_000,
            "samples",
            "samples of a generated road profile (all tracks)",
        ),
        Limit("study_runs", "VBI_MAX_STUDY_RUNS", 1_000_000, "runs", "runs of a study"),
    )
}

_SUFFIX = {
    "": 1,
    "k": 10**3,
    "m": 10**6,
    "g": 10**9,
    "t": 10**12,
    "kib": 2**10,
    "mib": 2**20,
    "gib": 2**30,
    "tib": 2**40,
}
_SIZE = re.compile(r"^\s*(\d+(?:\.\d*)?(?:[eE]\+?\d+)?)\s*([a-zA-Z]*)\s*$")


def limit(name: str) -> int:
    """The value of limit ``name``: its environment variable if set, else its default.

    Raises
    ------
    InputError
        The variable is set to something that is not a positive size.
    """
    lim = LIMITS[name]
    raw = os.environ.get(lim.env)
    if raw is None or not raw.strip():
        return lim.default
    m = _SIZE.match(raw)
    factor = _SUFFIX.get(m.group(2).lower()) if m else None
    value = int(float(m.group(1)) * factor) if m and factor is not None else 0
    if value <= 0:
        raise InputError(
            Problem(
                lim.env,
                (),
                f"expected a positive whole number (e.g. {lim.default}, or with a suffix "
                f"k, M, G, KiB, MiB, GiB), got {raw[:40]!r}",
            )
        )
    return value


def _show(value: float, unit: str) -> str:
    if unit == "bytes":
        for size, suffix in ((2**30, "GiB"), (2**20, "MiB"), (2**10, "KiB")):
            if value >= size:
                return f"{value / size:.3g} {suffix}"
        return f"{value:.0f} bytes"
    return f"{value:.4g} {unit}"


def over_limit(name: str, asked: float) -> str | None:
    """None when ``asked`` fits limit ``name``, else the message's tail: the size asked for,
    the limit and how to raise it."""
    allowed = limit(name)
    if asked <= allowed:
        return None
    lim = LIMITS[name]
    over = f"{_show(asked, lim.unit)}, over the limit of {_show(allowed, lim.unit)}"
    return f"{over} (set {lim.env} to raise it)"


def path_problem(path: str | os.PathLike) -> str | None:
    """Why ``path`` cannot name a file on any file system (a NUL character, a name over
    :data:`NAME_MAX` or a path over :data:`PATH_MAX` bytes, characters that cannot be
    encoded), or None. Checked before the file system is asked, which would raise."""
    text = os.fspath(path)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if "\x00" in text:
        return "a path with a NUL character"
    try:
        size = len(os.fsencode(text))
        longest = max((len(os.fsencode(part)) for part in Path(text).parts), default=0)
    except UnicodeError:
        return "a path with characters the file system cannot encode"
    if longest > NAME_MAX:
        return f"a file name of {longest} bytes, over the file system's limit of {NAME_MAX}"
    if size > PATH_MAX:
        return f"a path of {size} bytes, over the file system's limit of {PATH_MAX}"
    return None


def check_output_path(path: str | os.PathLike, what: str = "output file") -> None:
    """Refuse, before any work is done, an output ``path`` that cannot be written: a bad
    name (:func:`path_problem`), a directory, or a folder that does not exist.

    Raises
    ------
    InputError
        Naming the path and what is wrong with it.
    """
    source = str(path)
    problem = path_problem(path)
    if problem is not None:
        raise InputError(Problem(source, (), f"cannot write the {what}: {problem}"))
    p = Path(path)
    if p.is_dir():
        raise InputError(Problem(source, (), f"is a directory, expected an {what}"))
    parent = p.parent
    if not parent.is_dir():
        raise InputError(
            Problem(source, (), f"cannot write the {what}: folder '{parent}' does not exist")
        )


def check_input_file(
    path: str | os.PathLike, what: str = "file", *, size_limit: bool = True
) -> None:
    """Refuse ``path`` unless it is an existing regular file no larger than ``input_bytes``
    (for readers that open the file themselves, such as meshio); ``size_limit=False`` for
    files vbi wrote itself (results), which may be of any size.

    Raises
    ------
    InputError
        Missing, a directory, not a regular file, or too large.
    """
    source = str(path)
    problem = path_problem(path)
    if problem is not None:
        raise InputError(Problem(source, (), f"cannot read {what}: {problem}"))
    p = Path(path)
    try:
        info = p.stat()
    except FileNotFoundError:
        raise InputError(Problem(source, (), f"{what} not found")) from None
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise InputError(Problem(source, (), f"cannot read {what}: {reason}")) from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(Problem(source, (), f"is a directory, expected a {what}"))
    if not stat.S_ISREG(info.st_mode):
        raise InputError(
            Problem(source, (), f"not a regular file (a FIFO, device or socket); expected a {what}")
        )
    too_big = over_limit("input_bytes", info.st_size) if size_limit else None
    if too_big:
        raise InputError(Problem(source, (), f"{what} of {too_big}"))
    note_input(p)


def read_input_bytes(path: str | os.PathLike, what: str = "file") -> bytes:
    """The bytes of the input file ``path``: a regular file no larger than ``input_bytes``.

    A FIFO, device or socket is refused without opening it for a blocking read (a FIFO would
    wait for a writer, ``/dev/zero`` never ends); the size is checked before reading, and no
    more than the limit plus one byte is read in case the file grows.

    Raises
    ------
    InputError
        Missing, a directory, not a regular file, too large, or unreadable.
    """
    source = str(path)
    p = Path(path)
    check_input_file(p, what)
    allowed = limit("input_bytes")
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise InputError(Problem(source, (), f"cannot read {what}: {exc}")) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # replaced since the stat
            raise InputError(Problem(source, (), f"not a regular file; expected a {what}"))
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(allowed + 1)
    except OSError as exc:
        raise InputError(Problem(source, (), f"cannot read {what}: {exc}")) from None
    finally:
        os.close(fd)
    if len(data) > allowed:
        raise InputError(Problem(source, (), f"{what} of {over_limit('input_bytes', len(data))}"))
    return data


def read_input_text(path: str | os.PathLike, what: str = "file", encoding: str = "utf-8") -> str:
    """:func:`read_input_bytes` decoded; bytes that are not ``encoding`` are an
    :class:`InputError` ("cannot read ``what``: ...")."""
    data = read_input_bytes(path, what)
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise InputError(Problem(str(path), (), f"cannot read {what}: {exc}")) from None
