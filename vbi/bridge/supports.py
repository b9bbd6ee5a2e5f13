"""Bridge supports in the beam model: the free-DOF numbering they imply and their springs.

Every support reduces to a pair of stiffnesses (vertical, rotational) with ``inf`` for a
constraint (:func:`vbi.beam_rules.support_stiffness`). Constrained DOFs are eliminated from the
system (never kept with dummy unit diagonals, which would add spurious modes); the free DOFs
are numbered in node order, w before θ, which keeps the matrices banded. The input form of a
support is :mod:`vbi.input.supports`.
"""

from __future__ import annotations

import math

import numpy as np

from vbi.beam_rules import is_mechanism, support_stiffness

__all__ = ["free_dof_map", "is_mechanism", "support_springs", "support_stiffness"]


def free_dof_map(n_nodes: int, support_nodes: np.ndarray, supports: tuple) -> np.ndarray:
    """Free-DOF index of (w, θ) at every node, or −1 where restrained.

    Parameters
    ----------
    n_nodes : int
        Number of nodes.
    support_nodes : ndarray of int
        Node of each support.
    supports : tuple
        The supports (``"pinned"``, ``"fixed"``, ``"free"`` or
        an elastic support), one per support node.

    Returns
    -------
    ndarray of int, shape (n_nodes, 2)
    """
    free = np.ones((n_nodes, 2), dtype=bool)
    for node, support in zip(support_nodes, supports, strict=True):
        stiffness = support_stiffness(support)
        free[node] &= [k != math.inf for k in stiffness]
    dof_map = np.full((n_nodes, 2), -1, dtype=np.int64)
    dof_map[free] = np.arange(int(free.sum()))
    return dof_map


def support_springs(dof_map: np.ndarray, support_nodes: np.ndarray, supports: tuple):
    """(free DOF indices, stiffnesses N/m or N m/rad) of the finite support springs."""
    dofs, values = [], []
    for node, support in zip(support_nodes, supports, strict=True):
        for direction, k in enumerate(support_stiffness(support)):
            if 0 < k < math.inf:
                dofs.append(dof_map[node, direction])
                values.append(k)
    return np.array(dofs, dtype=np.int64), np.array(values, dtype=float)
