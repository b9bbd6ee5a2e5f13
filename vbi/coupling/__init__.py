"""Coupling methods: march a vehicle–bridge system in time.

A registry maps each method's name to its class (a :class:`~vbi.coupling.method.CouplingMethod`);
every method takes a :class:`~vbi.coupling.system.CoupledSystem`, its own declared options,
and returns a :class:`~vbi.coupling.march.March`.

=====================  ==========================================================
``lagrange``           contact forces as Lagrange multipliers; factor once (default)
``iterative``          staggered bridge/vehicle steps iterated to a tolerance (Aitken)
``coupled``            classical coupled matrices, re-assembled and re-factored every step
``iterative-history``  whole-history sweeps (vehicles alone, then the bridge alone) until
                       the contact-force histories stop changing (Aitken)
``moving-force``       no interaction: the vehicles on the rigid road load the bridge
=====================  ==========================================================

A new method subclasses :class:`CouplingMethod` and is added to :data:`METHODS`; nothing else
needs to change.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from threadpoolctl import ThreadpoolController

from vbi.coupling.coupled import CoupledMethod
from vbi.coupling.errors import (
    CouplingDidNotConverge,
    MarchFailed,
    MethodNotApplicable,
    MethodOptionError,
)
from vbi.coupling.history import HistoryMethod
from vbi.coupling.iterative import IterativeMethod
from vbi.coupling.lagrange import LagrangeMethod
from vbi.coupling.march import March
from vbi.coupling.method import CouplingMethod, Option, Work
from vbi.coupling.moving_force import MovingForceMethod
from vbi.coupling.stream import CHUNK, ChunkSink
from vbi.coupling.system import CoupledSystem, assemble_system

__all__ = [
    "METHODS",
    "CoupledSystem",
    "CouplingDidNotConverge",
    "CouplingMethod",
    "March",
    "MarchFailed",
    "MethodNotApplicable",
    "MethodOptionError",
    "Option",
    "Work",
    "assemble_system",
    "march",
    "method_options",
    "options_from",
]

#: Coupling methods by name.
METHODS: dict[str, type[CouplingMethod]] = {
    "lagrange": LagrangeMethod,
    "iterative": IterativeMethod,
    "coupled": CoupledMethod,
    "iterative-history": HistoryMethod,
    "moving-force": MovingForceMethod,
}


def _method(name: str) -> type[CouplingMethod]:
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f"unknown coupling method {name!r}; known: {', '.join(METHODS)}") from None


def method_options(method: str) -> tuple[str, ...]:
    """Names of the options ``method`` takes (``()`` for lagrange, coupled, moving-force)."""
    return _method(method).option_names()


def options_from(method: str, solver: Any) -> dict[str, Any]:
    """The options of ``method`` read from a case's solver spec (attributes or a mapping)."""
    names = method_options(method)
    if isinstance(solver, Mapping):
        return {k: solver[k] for k in names if k in solver}
    return {k: getattr(solver, k) for k in names if hasattr(solver, k)}


_BLAS: list = []
#: Parts of the file names of the BLAS libraries threadpoolctl controls (OpenBLAS, MKL, BLIS,
#: FlexiBLAS, Arm PL).
_BLAS_NAMES = ("blas", "mkl", "blis", "armpl")


def blas_pools() -> ThreadpoolController:
    """The process's BLAS thread pools, found once per process.

    ``ThreadpoolController()`` resolves the path of every loaded library (about 130 in a
    ``vbi run``: 5–15 ms, a third of a crossing's march). On Linux only the libraries whose
    file names look like a BLAS are handed to threadpoolctl; elsewhere, or if that finds
    none, the full scan."""
    if not _BLAS:
        _BLAS.append(_blas_pools())
    return _BLAS[0]


def _basename(path: str) -> str:
    return path.rsplit("/", 1)[-1].lower()


def _blas_pools() -> ThreadpoolController:
    try:
        with open("/proc/self/maps") as f:
            names = set(f.read().split())
        paths = {
            p
            for p in names
            if p[0] == "/" and ".so" in p and any(k in _basename(p) for k in _BLAS_NAMES)
        }
        found = ThreadpoolController.__new__(ThreadpoolController)
        found.lib_controllers = []
        for path in sorted(paths):
            found._make_controller_from_path(path)
        found = found.select(user_api="blas")
        if found.lib_controllers:
            return found
    except (OSError, AttributeError, TypeError, ValueError):  # not Linux, another threadpoolctl
        pass
    return ThreadpoolController().select(user_api="blas")


def march(
    system: CoupledSystem,
    method: str = "lagrange",
    progress=None,
    *,
    on_chunk: ChunkSink | None = None,
    chunk: int = CHUNK,
    **options,
) -> March:
    """March ``system`` with the coupling ``method`` (a key of :data:`METHODS`).

    With ``on_chunk(lo, states (m, 3, n), forces (m, n_wheels))`` the histories go to the sink
    chunk by chunk (at most ``chunk`` steps each, step 0 first) and the returned
    :class:`March` holds none: a streaming method then holds about ``chunk`` steps at once
    (:mod:`vbi.coupling.stream`). Without it the March holds the whole history.

    Raises
    ------
    ValueError
        An unknown method.
    MethodOptionError
        An option the method does not take (named, with those it takes).
    MethodNotApplicable
        The method cannot run this system (carries the case key path to blame).
    MarchFailed
        A numerical failure (a singular or indefinite matrix; :class:`CouplingDidNotConverge`).
    """
    impl = _method(method)(system, progress=progress, **options)
    # The per-step work is small matrix products: BLAS threads only contend for them. A vbi
    # process whose BLAS loaded single-threaded (the ``vbi`` command, its workers) needs no
    # limit, nor the 5-7 ms of finding its pools.
    limit = contextlib.nullcontext() if _blas_pinned() else blas_pools().limit(limits=1)
    with limit:
        try:
            return impl.run(on_chunk, chunk)
        except np.linalg.LinAlgError as exc:
            raise MarchFailed(f"coupling {method!r} failed numerically: {exc}") from exc


def _blas_pinned() -> bool:
    """Whether this process's BLAS loaded single-threaded (``VBI_BLAS_PINNED=1``, set by
    :func:`vbi.cli.single_threaded_blas` before numpy was first imported)."""
    return os.environ.get("VBI_BLAS_PINNED") == "1"
