"""Rules of a beam bridge that its input and its model share: restraints, position tolerance.

A support is a restraint name (``pinned``: w = 0, ``fixed``: w = θ = 0, ``free``) or any
object with ``vertical`` (N/m) and ``rotational`` (N m/rad) spring stiffnesses, ``inf`` for a
constraint. This module depends on nothing of vbi: the input layer validates supports with it
and the numeric models number their DOFs with it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["POSITION_TOLERANCE", "RESTRAINTS", "is_mechanism", "support_stiffness"]

#: Relative tolerance (times the bridge length) for positions that must coincide (m / m).
POSITION_TOLERANCE = 1e-9

#: (vertical N/m, rotational N m/rad) of each restraint name; ``inf`` is a constraint.
RESTRAINTS: dict[str, tuple[float, float]] = {
    "pinned": (math.inf, 0.0),
    "fixed": (math.inf, math.inf),
    "free": (0.0, 0.0),
}


def support_stiffness(support: Any) -> tuple[float, float]:
    """(vertical N/m, rotational N m/rad) of a support; ``inf`` marks a constraint.

    Parameters
    ----------
    support : str or object
        A name of :data:`RESTRAINTS`, or an object with ``vertical`` and ``rotational``.
    """
    if isinstance(support, str):
        return RESTRAINTS[support]
    return support.vertical, support.rotational


def is_mechanism(support_x: np.ndarray, supports: tuple) -> bool:
    """True if the beam can move as a rigid body (w = a + b x) without straining a support.

    A vertical restraint or spring at x removes the combination (1, x) of (a, b); a
    rotational one removes (0, 1). The beam is restrained when these span the plane.
    """
    rows = []
    for x, support in zip(support_x, supports, strict=True):
        vertical, rotational = support_stiffness(support)
        if vertical > 0:
            rows.append((1.0, float(x)))
        if rotational > 0:
            rows.append((0.0, 1.0))
    if not rows:
        return True
    a = np.array(rows) / np.array([1.0, max(float(support_x[-1]), 1.0)])
    return int(np.linalg.matrix_rank(a, tol=1e-9)) < 2
