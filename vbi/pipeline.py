"""One run sequence: a prepared case, marched by a coupling method, reduced to results.

``simulate``, ``vbi compare`` and the batch worker all run a prepared case through
:func:`run_prepared`: the options each method declares are taken from the case's ``solver``
section (a method receives only its own), the march runs with BLAS at one thread, and its
failures are told apart:

- a method that cannot run the case (:class:`~vbi.coupling.errors.MethodNotApplicable`) is an
  input error at the key path it names (``solver.coupling``), with the case file and line;
- a march that failed numerically (:class:`~vbi.coupling.errors.MarchFailed`, among them a
  coupling iteration that did not converge, or a singular matrix) is a failed run
  (:class:`~vbi.errors.RunError`, exit 1), never blamed on the file.

Either error has the method's own exception as its ``__cause__`` (``vbi compare`` reports
that reason for a method it leaves out).

The march is streamed into the reducer (:class:`~vbi.reduce.Reducer`, the sink of
:func:`vbi.coupling.march`): chunk by chunk, so that a streaming method holds only a bounded
window of steps and the results keep what the case asks for (the bridge's DOFs every
``output.every`` steps, the sensors, wheels and vehicles at every step).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from typing import Any

from vbi.coupling import march, options_from
from vbi.coupling.errors import MarchFailed, MethodNotApplicable
from vbi.coupling.stream import CHUNK
from vbi.errors import RunError
from vbi.reduce import MarchRecord, Reducer
from vbi.results import Results

__all__ = ["run_prepared"]


def run_prepared(
    prep,
    method: str | None = None,
    options: Mapping[str, Any] | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    chunk: int = CHUNK,
) -> Results:
    """March a prepared case with a coupling method and reduce it.

    Parameters
    ----------
    prep : vbi.prepare.Prepared
    method : str, optional
        Coupling method (default the case's ``solver.coupling``).
    options : mapping, optional
        Method options; default those of the case's ``solver`` section.
    progress : callable, optional
        ``progress(steps_done, n_steps)``.
    chunk : int
        Steps per chunk streamed from the march to the reducer.

    Raises
    ------
    InputError
        The method cannot run this case (at the key path it names).
    RunError
        The march failed numerically.
    """
    case = prep.case
    method = method or case.solver.coupling
    if options is None:
        options = options_from(method, case.solver)
    reducer = Reducer([prep], histories=True)
    start = time.perf_counter()
    try:
        result = march(
            prep.system, method, progress=progress, on_chunk=reducer.solo, chunk=chunk, **options
        )
    except MethodNotApplicable as exc:
        raise case.document.error(exc.key_path, str(exc)) from exc
    except MarchFailed as exc:  # a singular matrix, a coupling that did not converge
        raise RunError(f"{case.source}: {exc}") from exc
    record = MarchRecord.of(result)
    if method != record.method:
        record = dataclasses.replace(record, method=method)
    return reducer.results(0, record, time.perf_counter() - start)
