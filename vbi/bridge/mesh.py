"""The finite-element mesh of a bridge: node positions and per-element properties.

Nodes are placed at every support, every segment and damage boundary and every extra
position asked for (sensors). Each stretch between two such points is divided into equal
elements no longer than the target length of its span (``span / elements_per_span`` or
``element_length``), so a single span without extra points gets exactly
``elements_per_span`` elements. Points closer than ``1e-9 × length`` merge (supports win).
Section properties and damage are evaluated at element midpoints; since every boundary is a
node, each element lies inside one segment and one damage zone.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vbi.beam_rules import POSITION_TOLERANCE

if TYPE_CHECKING:
    from vbi.input.bridge import BeamSpec as BridgeSpec

__all__ = ["Mesh", "build_mesh"]


@dataclass(frozen=True, eq=False)
class Mesh:
    """Nodes and elements of a beam along x.

    Attributes
    ----------
    node_x : ndarray, shape (n_nodes,)
        Node positions from the left end, increasing (m).
    support_nodes : ndarray of int, shape (n_supports,)
        Node index of each support, left to right.
    EI : ndarray, shape (n_elements,)
        Flexural rigidity of each element, damage included (N m²).
    mass_per_length : ndarray, shape (n_elements,)
        Mass per unit length of each element (kg/m).
    """

    node_x: np.ndarray
    support_nodes: np.ndarray
    EI: np.ndarray
    mass_per_length: np.ndarray

    @property
    def n_nodes(self) -> int:
        return int(self.node_x.size)

    @property
    def n_elements(self) -> int:
        return int(self.node_x.size - 1)

    @property
    def element_length(self) -> np.ndarray:
        """Element lengths (m)."""
        return np.diff(self.node_x)

    @property
    def midpoints(self) -> np.ndarray:
        """Element midpoints (m)."""
        return 0.5 * (self.node_x[:-1] + self.node_x[1:])


def _break_points(spec: BridgeSpec, extra: np.ndarray) -> np.ndarray:
    """Positions that must be nodes, sorted; points within ``tol`` of another merge."""
    supports = spec.support_x
    length = spec.length
    tol = POSITION_TOLERANCE * length
    others = [extra]
    if isinstance(spec.section, tuple | list):  # segments
        others.append([s.start for s in spec.section] + [s.end for s in spec.section])
    others.append([d.start for d in spec.damage] + [d.end for d in spec.damage])
    points = np.clip(np.concatenate([np.asarray(p, dtype=float) for p in others]), 0.0, length)
    if points.size:
        gap = np.abs(points[:, None] - supports[None, :]).min(axis=1)
        points = points[gap > tol]  # a point at a support is that support
    points = np.unique(np.concatenate([supports, points]))
    return points[np.concatenate([[True], np.diff(points) > tol])]


def _subdivide(points: np.ndarray, spec: BridgeSpec) -> np.ndarray:
    """Node positions: each interval of ``points`` cut into equal elements."""
    a, b = points[:-1], points[1:]
    span = np.clip(np.searchsorted(spec.support_x, 0.5 * (a + b)) - 1, 0, len(spec.spans) - 1)
    target = spec.target_element_lengths()[span]
    n = np.maximum(1, np.ceil((b - a) / target - 1e-9).astype(int))
    interval = np.repeat(np.arange(a.size), n)
    j = np.arange(interval.size) - np.repeat(np.cumsum(n) - n, n)
    x = a[interval] + (b - a)[interval] * j / n[interval]
    return np.concatenate([x, [points[-1]]])


def _properties(spec: BridgeSpec, xm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(EI N m², mass kg/m) at element midpoints ``xm``, damage applied."""
    if not isinstance(spec.section, tuple | list):  # one section
        E = np.full(xm.shape, spec.section.E)
        I = np.full(xm.shape, spec.section.I)
        m = np.full(xm.shape, spec.section.mass_per_length)
    else:
        ends = np.array([s.end for s in spec.section])
        k = np.clip(np.searchsorted(ends, xm), 0, ends.size - 1)
        E = np.array([s.E for s in spec.section])[k]
        I = np.array([s.I for s in spec.section])[k]
        m = np.array([s.mass_per_length for s in spec.section])[k]
    factor = np.ones_like(xm)
    for zone in spec.damage:
        inside = (xm > zone.start) & (xm < zone.end)
        factor[inside] *= 1.0 - zone.stiffness_loss
    return E * I * factor, m


def build_mesh(spec: BridgeSpec, extra_nodes: Iterable[float] = ()) -> Mesh:
    """Mesh a bridge.

    Parameters
    ----------
    spec : BridgeSpec
        The bridge.
    extra_nodes : iterable of float
        Positions (m, in [0, length]) that must be nodes, e.g. sensors.

    Returns
    -------
    Mesh

    Raises
    ------
    ValueError
        If an extra node is not a finite position on the bridge.
    """
    extra = np.atleast_1d(np.asarray(list(extra_nodes), dtype=float))
    length = spec.length
    tol = POSITION_TOLERANCE * length
    bad = ~np.isfinite(extra) | (extra < -tol) | (extra > length + tol)
    if bad.any():
        raise ValueError(
            f"extra nodes must lie on the bridge [0, {length:g}] m, got {extra[bad].tolist()}"
        )
    node_x = _subdivide(_break_points(spec, extra), spec)
    support_nodes = np.searchsorted(node_x, spec.support_x - tol)
    EI, m = _properties(spec, 0.5 * (node_x[:-1] + node_x[1:]))
    return Mesh(node_x, support_nodes, EI, m)
