"""Typed errors of the coupling methods: the case's fault, or a numerical failure.

* :class:`MethodNotApplicable` — a method cannot run this case (e.g. ``coupled`` with a moving
  mass); it carries the key path of the case to blame (``solver.coupling`` by default).
* :class:`MarchFailed` — the march failed numerically (a singular matrix, a divergence); not
  the input file's fault. :class:`CouplingDidNotConverge` is the iteration that did not meet
  its tolerance.
* :class:`MethodOptionError` — a method was given an option it does not take (a ``TypeError``,
  as for a function called with an unknown keyword).
"""

from __future__ import annotations

__all__ = ["CouplingDidNotConverge", "MarchFailed", "MethodNotApplicable", "MethodOptionError"]


class MethodNotApplicable(Exception):
    """A coupling method that cannot run a case; ``key_path`` is the case key to blame."""

    def __init__(self, message: str, key_path: tuple = ("solver", "coupling")):
        super().__init__(message)
        self.key_path = tuple(key_path)


class MarchFailed(RuntimeError):
    """A march that failed numerically (not the input file's fault)."""


class CouplingDidNotConverge(MarchFailed):
    """The coupling iteration did not meet its tolerance within ``max_iterations``."""


class MethodOptionError(TypeError):
    """An option a coupling method does not take, or a value it refuses."""
