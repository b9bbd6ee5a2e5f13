"""Why a march did not produce a result (TEMPORARY in branch pipeline; core's version wins)."""

from __future__ import annotations

__all__ = ["MarchFailed", "MethodNotApplicable"]


class MethodNotApplicable(Exception):
    """A coupling method that cannot run this case; ``key_path`` names the input to change."""

    def __init__(self, message: str, key_path: tuple = ("solver", "coupling")):
        super().__init__(message)
        self.key_path = tuple(key_path)


class MarchFailed(RuntimeError):
    """A march that failed numerically."""
