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
import gc
import importlib
import importlib.util
import os
import sys
from collections.abc import Sequence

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


#: The BLAS thread count of a ``vbi`` process, unless the environment sets its own.
BLAS_THREADS: dict[str, str] = {"OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: Set to "1" by :func:`single_threaded_blas` when the BLAS of this process (and of the workers
#: it starts) loads single-threaded: :func:`vbi.coupling.march` then skips its thread limit.
BLAS_PINNED = "VBI_BLAS_PINNED"


def single_threaded_blas() -> None:
    """One BLAS thread for this process (and the workers it starts), unless the user set it.

    vbi's dense algebra is small (element matrices, a few hundred DOFs; the march already runs
    under ``threadpool_limits(1)``), where BLAS threads only add their wake-up: on a busy
    2-core machine they made a ``vbi run`` of 1,936 steps 0.4 s slower. The variables are read
    when the BLAS library loads, so this acts only before numpy is first imported (the
    ``vbi`` command itself, not a Python session that imports vbi.cli).
    """
    if "numpy" in sys.modules:
        return
    for name, value in BLAS_THREADS.items():
        os.environ.setdefault(name, value)
    if all(os.environ[name] == "1" for name in BLAS_THREADS):
        os.environ[BLAS_PINNED] = "1"  # the march need not limit the pools (workers inherit it)


#: NumPy's submodules that no command uses. SciPy's bundled array-API layer reads every
#: public name of ``numpy`` when scipy.sparse or scipy.linalg is first imported, which
#: imports these (numpy.f2py alone is ~0.06 s of a 0.5 s ``vbi run``; the last four ~2 ms).
#: (numpy.random, numpy.ma and numpy.polynomial are not among them: SciPy, ``np.unique`` and
#: the beam's recovery use them at once.)
DEFERRED_NUMPY_MODULES: tuple[str, ...] = (
    "numpy.f2py",
    "numpy.testing",
    "numpy.ctypeslib",
    "numpy.strings",
    "numpy.char",
    "numpy.rec",
)


def defer_numpy_tools(names: Sequence[str] = DEFERRED_NUMPY_MODULES) -> None:
    """Make the NumPy submodules ``names`` load on first use instead of on first mention.

    Each not yet imported is entered in ``sys.modules`` and on ``numpy`` as a lazy module
    (:class:`importlib.util.LazyLoader`): reading any of its attributes executes it, so code
    that uses it sees the real module; merely listing ``numpy``'s attributes costs nothing.
    """
    import numpy  # noqa: F401  (the parent of every name)

    for name in names:
        parent, _, child = name.rpartition(".")
        if name in sys.modules or child in vars(sys.modules[parent]):
            continue
        try:
            spec = importlib.util.find_spec(name)
            if spec is None or spec.loader is None:
                continue
            spec.loader = importlib.util.LazyLoader(spec.loader)  # needs exec_module
            module = importlib.util.module_from_spec(spec)
        except (ImportError, TypeError, ValueError):  # a frozen or unusual install: as is
            continue
        sys.modules[name] = module
        spec.loader.exec_module(module)
        setattr(sys.modules[parent], child, module)


#: The environment a ``vbi`` process gives pydantic, unless the user set it: no search of every
#: installed distribution's entry points for pydantic plugins (~7 ms of a ``vbi run``), which
#: would only observe the validation of vbi's own input models.
PYDANTIC_ENVIRONMENT: dict[str, str] = {"PYDANTIC_DISABLE_PLUGINS": "__all__"}

_collector = {"paused": False}


def pause_collector() -> None:
    """Pause the cyclic garbage collector for the start-up of the ``vbi`` process.

    Start-up creates hundreds of thousands of long-lived objects (modules, classes, pydantic
    schemas) and almost no garbage: the collections their allocations trigger (~35 ms of a
    0.6 s ``vbi run``, most of it full collections over everything imported so far) find
    nothing to free. :func:`end_of_startup` resumes it.
    """
    if gc.isenabled():
        gc.disable()
        _collector["paused"] = True


def end_of_startup() -> None:
    """Resume the collector paused by :func:`pause_collector` (else nothing): what start-up
    made is moved to the collector's permanent generation (``gc.freeze``), so that later
    collections do not walk it again."""
    if _collector["paused"]:
        _collector["paused"] = False
        gc.freeze()
        gc.enable()


def build_parser(commands: Sequence[str] = COMMANDS) -> argparse.ArgumentParser:
    """The argument parser with the subcommands ``commands`` registered (default: all).

    A subcommand's module imports what its options need to describe themselves (the coupling
    methods, the figures); ``main`` registers only the command it runs (none for
    ``--version``), so that ``vbi run`` does not pay for the others' imports.
    """
    parser = argparse.ArgumentParser(
        prog="vbi",
        description="Vehicle-bridge interaction: bridge crossings, DAF, contact forces.",
    )
    parser.add_argument("--version", action="version", version=f"vbi {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in commands:
        importlib.import_module(f"vbi.commands.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Called without ``argv`` (the ``vbi`` command, ``python -m vbi``: this process is the
    command), it also pauses the garbage collector until the command's start-up is over
    (:func:`pause_collector`) and keeps pydantic from looking for plugins
    (:data:`PYDANTIC_ENVIRONMENT`). A command that sets ``starts_up=True`` on its parser calls
    :func:`end_of_startup` itself once it has read its input; for the others it ends here.
    """
    if argv is None:
        pause_collector()
        for name, value in PYDANTIC_ENVIRONMENT.items():
            os.environ.setdefault(name, value)
    try:
        return _main(argv)
    finally:
        end_of_startup()


def _main(argv: Sequence[str] | None) -> int:
    single_threaded_blas()
    defer_numpy_tools()
    import numpy as np

    argv = sys.argv[1:] if argv is None else list(argv)
    # the command is the first word (vbi's own options, -h and --version, stop the parse)
    first = argv[0] if argv else None
    parser = build_parser(
        (first,) if first in COMMANDS else () if first == "--version" else COMMANDS
    )
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    from vbi.limits import recording_inputs

    if not getattr(args, "starts_up", False):
        end_of_startup()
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
