"""The ``vbi`` command line: argparse subcommands, ``main(argv) -> int``.

Each subcommand lives in its own module under :mod:`vbi.commands` and provides
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.
Results and paths go to stdout, logs and progress to stderr. Exit status: 0 ok,
1 bad input or a failed run, 2 usage error (argparse's own, and every
:class:`~vbi.errors.UsageError` a command raises: an unknown ``--coupling``, ``--methods``,
``--what``, ``--scheduler``, a malformed ``--set``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

import numpy as np

from vbi import __version__
from vbi.errors import InputError, RunError, UsageError, one_line

#: Subcommand modules under vbi.commands, in the order ``vbi --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "run",
    "compare",
    "batch",
    "traffic",
    "plot",
    "export",
    "modes",
    "influence",
    "vehicle",
    "validate",
    "profile",
    "list",
    "schema",
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="vbi",
        description="Vehicle-bridge interaction: bridge crossings, DAF, contact forces.",
    )
    parser.add_argument("--version", action="version", version=f"vbi {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"vbi.commands.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    from vbi.limits import recording_inputs

    try:
        # what a command reads it never writes (vbi.io.atomic); a non-finite result is an
        # error of its own, once
        with recording_inputs(), np.errstate(all="ignore"):
            return int(args.func(args) or 0)
    except UsageError as exc:
        for problem in exc.problems:
            print(f"error: {problem}", file=sys.stderr)
        return 2
    except InputError as exc:
        for problem in exc.problems:
            print(f"error: {problem}", file=sys.stderr)
        return 1
    except RunError as exc:
        print(f"error: {one_line(str(exc))}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
