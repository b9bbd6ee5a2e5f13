"""A line of Hermite cubic elements: the 1-D factor of tensor-product deck meshes.

Nodes ``x_0 < x_1 < … < x_n`` (m) carry the DOFs (w_i, w'_i), global index ``2 i`` and
``2 i + 1``. The global matrices ``A[p, q] = ∫ N^(p)ᵀ N^(q) dx`` (p, q derivative orders 0–2)
are assembled by five-point Gauss quadrature, exact for the cubic products. A rectangular
Bogner–Fox–Schmit plate mesh is the tensor product of two such lines
(:mod:`vbi.bridge.plate`); a grillage girder is one line (:mod:`vbi.bridge.grillage`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from vbi.bridge.element import shape_functions

__all__ = ["HermiteLine", "line_nodes"]

_GAUSS = np.polynomial.legendre.leggauss(5)


def line_nodes(breaks, elements_per_interval: int, extra=()) -> np.ndarray:
    """Nodes (m): each interval between consecutive ``breaks`` divided into
    ``elements_per_interval`` equal elements, plus the ``extra`` points inside (duplicates
    within 1e-9 of the length dropped)."""
    breaks = np.asarray(breaks, float)
    parts = [
        np.linspace(a, b, elements_per_interval + 1)[:-1] for a, b in itertools.pairwise(breaks)
    ]
    nodes = np.concatenate([*parts, breaks[-1:]])
    extra = np.asarray([e for e in extra if breaks[0] < e < breaks[-1]], float)
    nodes = np.sort(np.concatenate([nodes, extra]))
    tol = 1e-9 * (breaks[-1] - breaks[0])
    return nodes[np.concatenate([[True], np.diff(nodes) > tol])]


@dataclass(frozen=True, eq=False)
class HermiteLine:
    """Hermite cubic elements on ``nodes`` (m), DOFs (w, w') per node.

    Attributes
    ----------
    nodes : ndarray (n + 1,)
        Node coordinates, strictly increasing (m).
    """

    nodes: np.ndarray
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_elements(self) -> int:
        return self.nodes.size - 1

    @property
    def ndof(self) -> int:
        return 2 * self.nodes.size

    @property
    def h(self) -> np.ndarray:
        return np.diff(self.nodes)

    def element_dofs(self) -> np.ndarray:
        """(n_elements, 4) global DOFs (w1, w'1, w2, w'2) of each element."""
        e = np.arange(self.n_elements)
        return np.stack([2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3], axis=1)

    def matrix(self, p: int, q: int, weight: np.ndarray | None = None) -> sp.csr_matrix:
        """``∫ c(x) N^(p)ᵀ N^(q) dx`` (ndof × ndof) with c constant per element (``weight``,
        default 1)."""
        key = (p, q) if weight is None else None
        if key is not None and key in self._cache:
            return self._cache[key]
        xg, wg = _GAUSS
        xi = 0.5 * (xg + 1.0)
        h = self.h
        ne = self.n_elements
        c = np.ones(ne) if weight is None else np.asarray(weight, float)
        hh = np.repeat(h, xi.size)
        xx = np.tile(xi, ne)
        Np = shape_functions(xx, hh, p).reshape(ne, xi.size, 4)
        Nq = shape_functions(xx, hh, q).reshape(ne, xi.size, 4)
        blocks = np.einsum("g,egi,egj->eij", 0.5 * wg, Np, Nq) * (c * h)[:, None, None]
        dofs = self.element_dofs()
        rows = np.repeat(dofs, 4, axis=1).ravel()
        cols = np.tile(dofs, (1, 4)).ravel()
        out = sp.csr_matrix((blocks.ravel(), (rows, cols)), shape=(self.ndof, self.ndof))
        if key is not None:
            self._cache[key] = out
        return out

    def locate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(element index, local coordinate ξ in [0, 1]) of points x inside the line."""
        x = np.asarray(x, float)
        e = np.clip(np.searchsorted(self.nodes, x, side="right") - 1, 0, self.n_elements - 1)
        xi = (x - self.nodes[e]) / self.h[e]
        return e, np.clip(xi, 0.0, 1.0)

    def interpolation(self, x: np.ndarray, derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(dofs (n, 4), weights (n, 4)) of the ``derivative``-th x-derivative at x."""
        e, xi = self.locate(x)
        return self.element_dofs()[e], shape_functions(xi, self.h[e], derivative)
