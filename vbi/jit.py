"""Compiled kernels, where numba is installed (the ``fast`` extra).

A kernel module decorates its plain Python functions of numpy arrays and scalars with
:func:`njit`: compiled by ``numba.njit`` (cached on disk, so a process after the first loads
them instead of compiling) where numba is installed, left as they are elsewhere. Its callers
ask :func:`wanted` first and take their numpy path when it says no: the same arithmetic,
results equal to round-off. Kernel modules are imported where a kernel is first needed,
never at start-up.

Loading numba and the cached kernels costs about 0.45 s in a fresh process, more than a
short march saves, so by default (``VBI_JIT`` unset or ``auto``) kernels are used for work
large enough to repay the loading (:data:`WORK`); ``VBI_JIT=1`` uses them wherever numba is
installed (a study of many large-mesh runs, each below :data:`WORK`), ``VBI_JIT=0`` never.
Compiled and numpy paths agree to round-off, not bit for bit; which one a case takes depends
on the case and the setting only, never on what ran before in the process.
"""

from __future__ import annotations

import importlib.util
import os
from functools import cache

__all__ = ["WORK", "available", "enabled", "njit", "wanted"]

#: Work (in the caller's unit; the banded march: bridge DOFs × steps) from which loading numba
#: pays in a process that has not loaded it (about 40 ns saved per DOF-step on a banded
#: bridge against 0.4 s of loading; benchmarks/crossing.py).
WORK = 1.0e7


@cache
def available() -> bool:
    """Whether numba is installed (found without importing it)."""
    return importlib.util.find_spec("numba") is not None


def _mode() -> str:
    """``VBI_JIT``: "off", "on" or "auto" (unset or empty).

    Raises
    ------
    InputError
        The variable is set to anything else.
    """
    raw = os.environ.get("VBI_JIT", "")
    value = raw.strip().lower()
    if value in {"0", "false", "no", "off"}:
        return "off"
    if value in {"1", "true", "yes", "on"}:
        return "on"
    if value in {"", "auto"}:
        return "auto"
    from vbi.errors import InputError, Problem

    raise InputError(
        Problem("VBI_JIT", (), f"expected 0 (never), 1 (always) or auto, got {raw[:40]!r}")
    )


def enabled() -> bool:
    """Whether compiled kernels may be used: numba importable and ``VBI_JIT`` not ``0``."""
    return _mode() != "off" and available()


def wanted(work: float = 0.0) -> bool:
    """Whether to take the compiled path for ``work`` (see :data:`WORK`): never with
    ``VBI_JIT=0`` or without numba; always with ``VBI_JIT=1``; else when ``work`` ≥
    :data:`WORK`. The answer depends on the case and the setting only, never on what ran
    before, so a case gives the same bits every time it runs."""
    mode = _mode()
    if mode == "off" or not available():
        return False
    return mode == "on" or work >= WORK


def njit(function):
    """``function`` compiled in nopython mode (cached on disk, no GIL held), or as it is
    without numba. Kernel modules call it at import, so import them only where a kernel
    runs."""
    if not available():
        return function
    import numba

    return numba.njit(cache=True, nogil=True)(function)
