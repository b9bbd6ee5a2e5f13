"""``simulate(case) -> Results``: prepare, march, reduce. Orchestration only.

:func:`~vbi.prepare.prepare` builds the models and checks the case, a coupling method of
:data:`vbi.coupling.METHODS` marches it, :func:`~vbi.reduce.reduce_results` turns the histories
into sensor responses, DAF and wheel data.
"""

from __future__ import annotations

import sys
import time
import types
from collections.abc import Callable

from vbi.case import Case
from vbi.coupling import MarchFailed, MethodNotApplicable, march, options_from
from vbi.errors import RunError
from vbi.prepare import Prepared, default_sensors, prepare
from vbi.reduce import reduce_results
from vbi.results import Results

__all__ = ["Prepared", "default_sensors", "prepare", "reduce_results", "run_case_file", "simulate"]


def simulate(
    case: Case,
    *,
    coupling: str | None = None,
    seed=None,
    progress: Callable[[int, int], None] | None = None,
) -> Results:
    """Run the crossing described by ``case``.

    Parameters
    ----------
    case : Case
    coupling : str, optional
        Overrides ``solver.coupling``.
    seed : int or SeedSequence, optional
        Overrides the road seed.
    progress : callable, optional
        ``progress(steps_done, n_steps)``.
    """
    prep = prepare(case, seed=seed)
    method = coupling or case.solver.coupling
    s = case.solver
    start = time.perf_counter()
    try:
        result = march(prep.system, method, progress=progress, **options_from(method, s))
    except MarchFailed as exc:
        raise RunError(f"{case.source}: {exc}") from None
    except MethodNotApplicable as exc:
        raise case.document.error(exc.key_path, str(exc)) from None
    except ValueError as exc:
        raise case.document.error(("solver", "coupling"), str(exc)) from None
    return reduce_results(prep, result, method, time.perf_counter() - start)


def run_case_file(path: str, overrides=(), **kwargs) -> Results:
    """Load and run a case file (convenience for scripts)."""
    from vbi.case import load_case

    return simulate(load_case(path, overrides), **kwargs)


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`simulate`.

    ``vbi.simulate`` is both this module and the function the package re-exports; once the
    module is imported, Python binds the package attribute to the module, so the module
    itself must run a case for ``vbi.simulate(case)`` to keep working.
    """

    def __call__(self, case: Case, **kwargs) -> Results:
        return simulate(case, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
