"""Documents: YAML 1.2 text to plain data that remembers its lines, and back."""

from __future__ import annotations

import datetime
import io
import os
from collections.abc import Mapping
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq, TaggedScalar
from ruamel.yaml.error import MarkedYAMLError, YAMLError
from ruamel.yaml.events import AliasEvent, CollectionEndEvent, CollectionStartEvent
from ruamel.yaml.parser import RoundTripParser
from ruamel.yaml.reader import Reader, ReaderError
from ruamel.yaml.util import RegExp

from vbi.errors import InputError, Problem
from vbi.limits import LIMITS, limit, over_limit, read_input_text

__all__ = ["Document", "KeyPath", "dump_yaml", "parse_yaml", "read_yaml"]

KeyPath = tuple[str | int, ...]


@dataclass(frozen=True)
class Document:
    """Plain data read from YAML, with where it came from.

    Attributes
    ----------
    data : Any
        Plain Python data (dict, list, str, int, float, bool, None) of this (sub)document.
    source : str
        The file as the user named it, or a label such as ``"<inline>"``.
    path : pathlib.Path or None
        The resolved file, used to resolve relative references; None for in-memory data.
    lines : Mapping
        Key path (from the file's root) -> 1-based line number.
    prefix : tuple
        Key path of ``data`` inside the file (empty for the whole file).
    overridden : frozenset
        Key paths (from the file's root) whose values were set on the command line
        (``--set``): problems under them name that, not a line of the file.
    """

    data: Any
    source: str = "<input>"
    path: Path | None = None
    lines: Mapping[KeyPath, int] = field(default_factory=dict)
    prefix: KeyPath = ()
    overridden: frozenset = frozenset()

    @property
    def base_dir(self) -> Path:
        """Directory against which relative references in this document resolve."""
        return self.path.parent if self.path is not None else Path.cwd()

    def sub(self, *keys: str | int) -> Document:
        """The sub-document at ``keys`` (which must exist), keeping source and lines."""
        data = self.data
        for key in keys:
            data = data[key]
        return Document(
            data, self.source, self.path, self.lines, self.prefix + tuple(keys), self.overridden
        )

    def line(self, path: KeyPath) -> int | None:
        """Line of ``path`` (relative to this document), or of its nearest known ancestor."""
        full = self.prefix + tuple(path)
        while True:
            if full in self.lines:
                return self.lines[full]
            if not full:
                return None
            full = full[:-1]

    def problem(self, path: KeyPath, message: str) -> Problem:
        """A :class:`Problem` at ``path`` (relative to this document)."""
        full = self.prefix + tuple(path)
        if any(full[: len(o)] == o for o in self.overridden):
            return Problem(self.source, full, f"{message} (value from --set)")
        return Problem(self.source, full, message, self.line(path))

    def error(self, path: KeyPath, message: str) -> InputError:
        """An :class:`InputError` at ``path`` (relative to this document)."""
        return InputError(self.problem(path, message))


#: Tags a collection may carry: YAML's own (ruamel marks an untagged collection by None).
_PLAIN_TAGS = {
    None,
    "tag:yaml.org,2002:map",
    "tag:yaml.org,2002:seq",
    "tag:yaml.org,2002:omap",
}


class _Refused(Exception):
    """A value that input files may not hold, at ``path`` (raised by :func:`_plain`)."""

    def __init__(self, path: KeyPath, message: str):
        super().__init__(message)
        self.path, self.message = path, message


def _tag(node: Any) -> str | None:
    tag = getattr(node, "tag", None)
    return getattr(tag, "value", tag) if tag is not None else None


def _plain(
    node: Any,
    path: KeyPath,
    lines: dict[KeyPath, int],
    budget: list[int],
    inside: frozenset = frozenset(),
) -> Any:
    """Convert ruamel's round-trip nodes to plain Python, recording lines; ``budget[0]`` is
    how many more values may be made (aliases expand here), an ``OverflowError`` below 0.

    Only what a YAML 1.2 input may mean is kept: mappings, lists, strings, numbers, booleans
    and null; a date becomes its ISO text. An unknown tag (``!foo``), a set, binary data, a
    string with a NUL character or a collection that contains itself (``&a [*a]``) raise
    :class:`_Refused`.
    """
    budget[0] -= 1
    if budget[0] < 0:
        raise OverflowError
    if isinstance(node, CommentedMap | CommentedSeq):
        if _tag(node) not in _PLAIN_TAGS:
            raise _Refused(path, f"unknown YAML tag {_tag(node)!r:.60}; vbi files use no tags")
        if id(node) in inside:
            raise _Refused(path, "a YAML alias that contains itself")
        inside = inside | {id(node)}
    if isinstance(node, CommentedMap):
        out = {}
        for key, value in node.items():
            if isinstance(key, tuple | Mapping):  # ruamel's CommentedKeySeq, CommentedKeyMap
                raise _Refused(path, "a mapping or a list as a key")
            key = _plain(key, path, {}, budget) if not isinstance(key, str) else key
            key = str(key)
            if "\x00" in key:
                raise _Refused(path, "a key with a NUL character")
            try:
                lines[(*path, key)] = node.lc.key(key)[0] + 1
            except (KeyError, TypeError, AttributeError):
                pass
            out[key] = _plain(value, (*path, key), lines, budget, inside)
        return out
    if isinstance(node, CommentedSeq):
        out_list = []
        for i, value in enumerate(node):
            try:
                lines[(*path, i)] = node.lc.item(i)[0] + 1
            except (KeyError, TypeError, AttributeError, IndexError):
                pass
            out_list.append(_plain(value, (*path, i), lines, budget, inside))
        return out_list
    if isinstance(node, bool) or node is None:
        return node
    if isinstance(node, int):
        return int(node)
    if isinstance(node, float):
        return float(node)
    if isinstance(node, TaggedScalar):
        if _tag(node) == "tag:yaml.org,2002:str":
            node = str(node.value)
        else:
            raise _Refused(path, f"unknown YAML tag {_tag(node)!r:.60}; vbi files use no tags")
    if isinstance(node, str):
        if "\x00" in node:
            raise _Refused(path, "a string with a NUL character")
        return str(node)
    if isinstance(node, datetime.date):  # a datetime too: YAML's timestamps, read as text
        return node.isoformat()
    what = {AbstractSet: "a set", bytes: "binary data", tuple: "a mapping or a list as a key"}
    kind = next((w for t, w in what.items() if isinstance(node, t)), type(node).__name__)
    raise _Refused(path, f"{kind} is not a value vbi reads (YAML 1.2 scalars, lists, mappings)")


def _lim_value(lim) -> int:
    return limit(lim.name)


def _line(event) -> int | None:
    """1-based line of a parser event, where known."""
    return event.start_mark.line + 1 if event.start_mark is not None else None


class _OverLimit(Exception):
    """A YAML document past ``yaml_depth`` or ``yaml_aliases``: (message, line)."""


class _LimitedParser(RoundTripParser):
    """ruamel's round-trip parser, refusing nesting deeper than ``yaml_depth`` and more
    aliases than ``yaml_aliases`` (see :mod:`vbi.limits`) as its events reach the composer.

    The composer takes every event through :meth:`get_event`, so the document is refused at
    the event that passes a limit, before anything deeper is composed (aliases are expanded
    only later, by :func:`_plain`): one parse, instead of a checking pass and a loading pass.
    """

    def __init__(self, loader: Any) -> None:
        super().__init__(loader)
        self._max_depth, self._max_aliases = limit("yaml_depth"), limit("yaml_aliases")
        self._depth = self._aliases = 0

    def get_event(self) -> Any:
        event = super().get_event()
        if isinstance(event, CollectionStartEvent):
            self._depth += 1
            if self._depth > self._max_depth:
                too = over_limit("yaml_depth", self._depth)
                raise _OverLimit(f"YAML nesting of {too}", _line(event))
        elif isinstance(event, CollectionEndEvent):
            self._depth -= 1
        elif isinstance(event, AliasEvent):
            self._aliases += 1
            if self._aliases > self._max_aliases:
                too = over_limit("yaml_aliases", self._aliases)
                raise _OverLimit(f"YAML aliases: {too}", _line(event))
        return event


class _Reader(Reader):
    """ruamel's reader, with its check for characters YAML does not allow written as the set
    it refuses instead of the complement of the set it allows.

    The two match the same characters (the C0 controls but tab, line feed and carriage
    return; DEL and the C1 controls but NEL; surrogates; U+FFFE and U+FFFF), but ruamel's
    pattern takes ~10 ms to compile, once in every process that reads a file with a
    character beyond ASCII (a bundled vehicle's source: "González"); this one ~1 ms.
    """

    NON_PRINTABLE = RegExp(
        "[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x84\x86-\x9f\ud800-\udfff\ufffe\uffff]"
    )


def parse_yaml(text: str, source: str = "<input>", path: Path | None = None) -> Document:
    """Parse YAML 1.2 text into a :class:`Document`; syntax errors become :class:`InputError`.

    Nesting depth, the number of aliases and the number of values once aliases are expanded
    are limited (:mod:`vbi.limits`: ``yaml_depth``, ``yaml_aliases``, ``yaml_nodes``), so a
    "billion laughs" document is refused before it is expanded.
    """
    yaml = YAML(typ="rt")
    yaml.Reader = _Reader
    yaml.Parser = _LimitedParser
    yaml.allow_duplicate_keys = False
    try:
        node = yaml.load(text)
    except _OverLimit as exc:
        message, line = exc.args
        raise InputError(Problem(source, (), message, line)) from None
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = exc.problem or exc.context or "invalid YAML"
        raise InputError(Problem(source, (), f"YAML syntax error: {what}", line)) from None
    except ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1 if isinstance(exc.position, int) else None
        char = chr(exc.character) if isinstance(exc.character, int) else exc.character
        what = f"unacceptable character {char!r} ({exc.reason})"
        raise InputError(Problem(source, (), f"YAML syntax error: {what}", line)) from None
    except YAMLError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "invalid YAML"
        raise InputError(Problem(source, (), f"YAML syntax error: {first}")) from None
    except (ValueError, TypeError, AttributeError, KeyError, IndexError) as exc:
        # a constructor that cannot make the value a tag asks for (``!!int x``)
        what = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(Problem(source, (), f"YAML value cannot be read: {what}")) from None
    except RecursionError:
        lim = LIMITS["yaml_depth"]
        raise InputError(
            Problem(
                source,
                (),
                f"YAML nested too deeply for the parser (within the {lim.env} limit of "
                f"{_lim_value(lim)} levels, beyond Python's recursion limit); nest less",
            )
        ) from None
    lines: dict[KeyPath, int] = {}
    try:
        data = _plain(node, (), lines, [limit("yaml_nodes")])
    except _Refused as exc:
        line = None
        probe = exc.path
        while line is None:
            line = lines.get(probe)
            if not probe:
                break
            probe = probe[:-1]
        raise InputError(Problem(source, exc.path, exc.message, line)) from None
    except RecursionError:
        raise InputError(Problem(source, (), "YAML nested too deeply to read")) from None
    except OverflowError:
        lim = LIMITS["yaml_nodes"]
        raise InputError(
            Problem(
                source,
                (),
                f"YAML with aliases expanded has more than {_lim_value(lim):g} values "
                f"(set {lim.env} to raise the limit)",
            )
        ) from None
    return Document(data, source, path, lines)


def read_yaml(path: str | os.PathLike) -> Document:
    """Read a YAML file; a missing, unreadable, non-regular or too large file (limit
    ``input_bytes`` of :mod:`vbi.limits`) is an :class:`InputError`."""
    source = str(path)
    p = Path(path)
    return parse_yaml(read_input_text(p, "file"), source, p.resolve())


def _builtin(data: Any) -> Any:
    """Plain Python containers and scalars (numpy scalars and tuples converted)."""
    if isinstance(data, Mapping):
        return {str(k): _builtin(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_builtin(v) for v in data]
    if isinstance(data, bool) or data is None or isinstance(data, str):
        return data
    if hasattr(data, "item") and callable(data.item):  # numpy scalar
        return data.item()
    return data


def dump_yaml(data: Any) -> str:
    """Plain data as YAML 1.2 text (round-trips through :func:`parse_yaml`)."""
    yaml = YAML(typ="safe", pure=True)
    yaml.default_flow_style = False
    stream = io.StringIO()
    yaml.dump(_builtin(data), stream)
    return stream.getvalue()
