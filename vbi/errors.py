"""Errors about user input: every one names the file, the key path and what was expected."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

Path = tuple[str | int, ...]

#: The distribution's name on PyPI (``pip install vbi-sim``); the import package and the
#: command stay ``vbi`` (the name ``vbi`` on PyPI belongs to an unrelated project).
DISTRIBUTION = "vbi-sim"


def install_hint(extra: str) -> str:
    """The command that installs an optional extra: ``pip install 'vbi-sim[plot]'``."""
    return f"pip install '{DISTRIBUTION}[{extra}]'"


#: Longest error line the command line prints (characters); longer ones end in an ellipsis.
MAX_LINE = 400

#: Longest excerpt of a value (or a key) quoted in an error (characters).
MAX_EXCERPT = 80


def excerpt(value: object, limit: int = MAX_EXCERPT) -> str:
    """``repr(value)`` on one line, cut to ``limit`` characters with an ellipsis: how an
    error quotes what it found (a whole file read where a name was expected stays short)."""
    text = repr(value)
    text = " ".join(text.split()) if "\n" in text or "\r" in text else text
    return text if len(text) <= limit else text[: limit - 1] + "…"


def one_line(text: str, limit: int = MAX_LINE) -> str:
    """``text`` as one line (line breaks become spaces) of at most ``limit`` characters."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


def format_path(path: Sequence[str | int]) -> str:
    """Render a key path the way a user writes it: ``vehicles[0].axles[2].tyre.k``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            part = excerpt(part)[1:-1] if len(str(part)) > MAX_EXCERPT else str(part)
            out += f".{part}" if out else part
    return out


def _shorten(name: str) -> str:
    """A long file name as its start and its end, an ellipsis between."""
    return name[:MAX_EXCERPT] + "…" + name[-MAX_EXCERPT // 2 :]


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input file.

    Attributes
    ----------
    source : str
        The file (as the user named it), or ``"<input>"`` for data not read from a file.
    path : tuple
        Key path inside the file, e.g. ``("vehicles", 0, "speed")``; empty for the whole file.
    message : str
        What was expected, with units, and what was found.
    line : int or None
        1-based line in the file, where known.
    """

    source: str
    path: Path
    message: str
    line: int | None = None

    def __str__(self) -> str:
        where = self.source if len(self.source) <= 2 * MAX_EXCERPT else _shorten(self.source)
        if self.path:
            where += f": {format_path(self.path)}"
        tail = f" (line {self.line})" if self.line is not None else ""
        room = MAX_LINE - len("error: ") - len(tail)  # the line the command line prints
        return one_line(f"{where}: {self.message}", room) + tail


class InputError(Exception):
    """Bad user input: one or more :class:`Problem` s. The CLI prints one line each, exit 1."""

    def __init__(self, problems: Problem | Iterable[Problem]):
        if isinstance(problems, Problem):
            problems = [problems]
        self.problems: tuple[Problem, ...] = tuple(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    @classmethod
    def at(
        cls, source: str, path: Sequence[str | int], message: str, line: int | None = None
    ) -> InputError:
        """Shorthand for an error with one problem."""
        return cls(Problem(source, tuple(path), message, line))


class UsageError(InputError):
    """A command-line option used wrongly (an unknown ``--coupling``, a malformed ``--set``).

    An :class:`InputError` (the API raises it to the same callers), but the CLI exits with
    status 2, the status of a usage error, instead of 1.
    """


class RunError(Exception):
    """A run that could not be completed (e.g. a coupling iteration that did not converge).

    The CLI prints its message as one line and exits with status 1.
    """
