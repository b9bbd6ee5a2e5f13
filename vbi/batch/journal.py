"""The write-ahead journal beside a study file: append-only, fsynced JSON lines.

HDF5 is not crash-safe: a writer killed while it appends may leave chunk indices, object
headers or the global heap of variable-length strings half written, so that the file no
longer opens or its rows no longer read. The study store therefore writes every completed run
twice: first as one JSON line appended to ``<study file>.journal`` and fsynced, then into the
HDF5 table. The journal is the record of what was completed; the HDF5 table is rebuilt from
it whenever it may be damaged (see :mod:`vbi.batch.store`).

Lines (UTF-8 JSON, one object each, ``NaN``/``Infinity`` allowed)::

    {"journal": "vbi.study", "version": 1, "study_digest": ..., "seed": "...",
     "keep": ..., "numeric": {...}, "created": ...}      the first line
    {"row": {...}}       one completed run: its table row, written before the HDF5 row
    {"opened": N}        the HDF5 file was opened for writing holding N rows
    {"closed": N}        the HDF5 file was closed cleanly holding N rows

A line cut short (a kill during the write) is dropped, as is any line that does not parse,
and a run journalled twice counts once (the first line).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vbi.io.atomic import atomic_path, fsync_path

__all__ = ["FORMAT", "Journal", "JournalScan", "journal_path", "read_rows", "scan"]

FORMAT = "vbi.study"
VERSION = 1


def journal_path(path: Path) -> Path:
    """The journal of the study file ``path``: ``<name>.journal`` beside it."""
    return path.with_name(f"{path.name}.journal")


def _line(entry: dict) -> bytes:
    return (json.dumps(entry, separators=(",", ":")) + "\n").encode()


def _entries(path: Path) -> Iterator[dict]:
    """The parsed lines of a journal; torn or unparsable lines skipped."""
    with open(path, "rb") as f:
        for raw in f:
            if not raw.endswith(b"\n"):
                return  # the last line, cut short
            try:
                entry = json.loads(raw)
            except ValueError:
                continue
            if isinstance(entry, dict):
                yield entry


@dataclass
class JournalScan:
    """What a journal holds.

    Attributes
    ----------
    header : dict
        The first line (study digest, seed, keep, numeric parameters, created).
    indices : list of int
        The journalled runs, in the order they were completed (each once).
    closed : int or None
        Rows of the HDF5 file if its last event was a clean close, else None.
    """

    header: dict
    indices: list[int] = field(default_factory=list)
    closed: int | None = None


def scan(path: Path) -> JournalScan | None:
    """The journal at ``path`` summarised; None if it is missing or has no valid header."""
    if not path.is_file():
        return None
    it = _entries(path)
    header = next(it, None)
    if header is None or header.get("journal") != FORMAT or header.get("version") != VERSION:
        return None
    out = JournalScan(header)
    seen: set[int] = set()
    for entry in it:
        if "row" in entry:
            i = int(entry["row"]["index"])
            if i not in seen:
                seen.add(i)
                out.indices.append(i)
            out.closed = None
        elif "closed" in entry:
            out.closed = int(entry["closed"])
        elif "opened" in entry:
            out.closed = None
    return out


def read_rows(path: Path) -> Iterator[dict]:
    """The journalled rows, in completion order, each run once."""
    seen: set[int] = set()
    it = _entries(path)
    next(it, None)  # the header
    for entry in it:
        row = entry.get("row")
        if isinstance(row, dict) and int(row["index"]) not in seen:
            seen.add(int(row["index"]))
            yield row


def _drop_torn_tail(fd: int) -> None:
    """Truncate a last line that lacks its newline (a write cut short)."""
    size = os.lseek(fd, 0, os.SEEK_END)
    end = size
    block = 1 << 16
    while end > 0:
        start = max(0, end - block)
        chunk = os.pread(fd, end - start, start)
        if end == size and chunk.endswith(b"\n"):
            return
        k = chunk.rfind(b"\n")
        if k >= 0:
            os.ftruncate(fd, start + k + 1)
            return
        end = start
    os.ftruncate(fd, 0)


class Journal:
    """An open journal, appended to by :meth:`write` (each call one write and an fsync)."""

    def __init__(self, path: Path):
        self.path = path
        self._fd: int | None = os.open(path, os.O_RDWR | os.O_APPEND)
        _drop_torn_tail(self._fd)

    @classmethod
    def create(cls, path: Path, header: dict, rows: Iterable[dict] = (), **event) -> Journal:
        """A new journal (atomically replacing any other): the header, ``rows``, an event."""
        header = {"journal": FORMAT, "version": VERSION, **header}
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            f.write(_line(header))
            for row in rows:
                f.write(_line({"row": row}))
            if event:
                f.write(_line(event))
        return cls(path)

    def write(self, entries: Iterable[dict]) -> int:
        """Append ``entries`` (``{"row": ...}`` or an event) and make them durable; the bytes
        written."""
        if self._fd is None:
            raise ValueError("the journal is closed")
        data = b"".join(_line(e) for e in entries)
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view) :]
        os.fsync(self._fd)
        return len(data)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def remove(self) -> None:
        """Close and delete the journal (its study file is complete and closed cleanly)."""
        self.close()
        self.path.unlink(missing_ok=True)
        fsync_path(self.path.parent, directory=True)


def header_of(
    digest: str,
    entropy: int,
    keep: str,
    numeric: dict,
    created: str,
    inputs: dict | None = None,
) -> dict[str, Any]:
    """The identity a journal and its study file share (``inputs``: the SHA-256 of every
    file the study reads, see :attr:`vbi.batch.study.Study.inputs`)."""
    out = {
        "study_digest": digest,
        "seed": str(int(entropy)),
        "keep": keep,
        "numeric": {k: bool(v) for k, v in numeric.items()},
        "created": created,
    }
    if inputs is not None:
        out["inputs"] = dict(inputs)
    return out
