"""Values made once per model object of a process (models are immutable).

A run of a study or a traffic event builds what depends on its bridge model alone (its
matrices as CSC blocks, its export mesh) once per model: :class:`ByModel` keeps the last few,
keyed by the model's identity and holding the model, so that an identity is never reused
while its value is kept. What it keeps is shared by every run on that model: make its arrays
read-only (:func:`read_only`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["ByModel", "read_only"]


class ByModel:
    """The values of the last ``size`` model objects, built by ``build(model)`` on a miss."""

    def __init__(self, build: Callable[[Any], Any], size: int = 8):
        self._build = build
        self._size = int(size)
        self._items: dict[int, tuple[Any, Any]] = {}

    def __call__(self, model) -> Any:
        hit = self._items.get(id(model))
        if hit is None or hit[0] is not model:
            if len(self._items) >= self._size:
                del self._items[next(iter(self._items))]
            hit = self._items[id(model)] = (model, self._build(model))
        return hit[1]


def read_only(*arrays) -> None:
    """Make every numpy array among ``arrays`` read-only (others are left alone)."""
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
