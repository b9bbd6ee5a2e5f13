"""``simulate(case) -> Results``: prepare, march, reduce. Orchestration only.

:func:`~vbi.prepare.prepare` builds the models and checks the case;
:func:`~vbi.pipeline.run_prepared` marches it with a coupling method of
:data:`vbi.coupling.METHODS` and reduces the histories (:mod:`vbi.reduce`) into sensor
responses, DAF and wheel data.
"""

from __future__ import annotations

import sys
import types
from collections.abc import Callable

from vbi.case import Case
from vbi.pipeline import run_prepared
from vbi.prepare import Prepared, prepare
from vbi.reduce import reduce_results
from vbi.results import Results

__all__ = [
    "Prepared",
    "prepare",
    "reduce_results",
    "run_case_file",
    "run_prepared",
    "simulate",
]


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
    return run_prepared(prep, coupling, progress=progress)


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
