"""Plate decks (``kind: plate``): an orthotropic Kirchhoff plate of Bogner–Fox–Schmit elements.

The deck is the rectangle x in [0, L], y in [−b/2, b/2] (m), meshed by a tensor grid of
rectangles. Each node carries the four DOFs of the conforming Bogner–Fox–Schmit element
(Bogner, Fox & Schmit 1965): w (m, up), w_x, w_y (rad) and w_xy (1/m); on an element the
deflection is the tensor product of Hermite cubics, w(x, y) = Σ X_I(x) Y_J(y) u_IJ, so that
the global matrices are Kronecker products of those of two Hermite lines
(:mod:`vbi.bridge.hermite_line`, A_pq = ∫ N^(p)ᵀ N^(q)):

    K = D_x A²²⊗B⁰⁰ + D_y A⁰⁰⊗B²² + D_1 (A²⁰⊗B⁰² + A⁰²⊗B²⁰) + 4 D_xy A¹¹⊗B¹¹,
    M = ρh A⁰⁰⊗B⁰⁰,

from the strain energy ½∫(D_x w_xx² + 2 D_1 w_xx w_yy + D_y w_yy² + 4 D_xy w_xy²) dA. The edge
conditions are tensor products too: a simply supported line x = x_k removes the line's w DOF
(so w and w_y along the line), a fixed one also w_x (so w_x and w_xy); the free DOFs are the
Cartesian product of the two lines' free DOFs. Interior span ends are line supports across the
deck (continuous decks). Damping is Rayleigh damping.

Fields: deflection and rotation (dw/dx) by the element's interpolation; the plate moments per
unit width (N m/m, sagging positive: w up) m_x = D_x w_xx + D_1 w_yy, m_y = D_1 w_xx +
D_y w_yy and the twisting moment m_xy = 2 D_xy w_xy, from the element's curvatures at the point
(evaluated in the element to the point's right and above it on element edges).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import scipy.sparse as sp

from vbi.bridge.damping import rayleigh_coefficients
from vbi.bridge.hermite_line import HermiteLine, line_nodes
from vbi.bridge.modes import Modes, natural_modes
from vbi.bridge.protocol import ContactRows, ExportMesh, Extent, OffDeck, as_points
from vbi.bridge.solvers import deck_solver

__all__ = ["PLATE_QUANTITIES", "PlateBridge", "build_plate"]

#: Fields a plate offers (quantity → unit).
PLATE_QUANTITIES = {
    "deflection": "m",
    "rotation": "rad",
    "m_x": "N m/m",
    "m_y": "N m/m",
    "m_xy": "N m/m",
}

_EDGE_FREE = {"simple": (False, True), "fixed": (False, False), "free": (True, True)}


def _free_line(n_nodes: int, where: dict[int, str]) -> np.ndarray:
    """Free 1-D DOFs (w, w') of a line with edge conditions ``{node: kind}``."""
    free = np.ones(2 * n_nodes, dtype=bool)
    for node, kind in where.items():
        free[2 * node], free[2 * node + 1] = _EDGE_FREE[kind]
    return free


@dataclass(frozen=True, eq=False)
class PlateBridge:
    """A BFS plate deck (protocol :class:`vbi.bridge.protocol.Bridge`).

    Attributes
    ----------
    name : str
    line_x, line_y : HermiteLine
        The mesh lines along x (m, from 0 to L) and y (m, from −b/2 to b/2).
    rigidities : tuple
        (D_x, D_y, D_1, D_xy) in N m, and the mass per area (kg/m²).
    dof_index : ndarray of int (ndof_x · ndof_y,)
        The reduced DOF of each tensor DOF (x-major), −1 where constrained.
    K, M, C : scipy.sparse.csc_matrix (ndof, ndof)
    lanes : tuple of (centre, width)
        Traffic lanes (m).
    """

    name: str
    line_x: HermiteLine
    line_y: HermiteLine
    rigidities: tuple
    dof_index: np.ndarray
    K: sp.csc_matrix
    M: sp.csc_matrix
    C: sp.csc_matrix
    rayleigh: tuple[float, float]
    support_x: np.ndarray
    lanes: tuple = ()
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __repr__(self) -> str:
        return (
            f"PlateBridge(name={self.name!r}, {self.line_x.n_elements} x "
            f"{self.line_y.n_elements} elements, {self.ndof} DOFs)"
        )

    @property
    def ndof(self) -> int:
        return int(self.K.shape[0])

    @property
    def extent(self) -> Extent:
        x, y = self.line_x.nodes, self.line_y.nodes
        return Extent(float(x[0]), float(x[-1]), float(y[0]), float(y[-1]))

    @property
    def length(self) -> float:
        e = self.extent
        return e.x_max - e.x_min

    @property
    def width(self) -> float:
        e = self.extent
        return e.y_max - e.y_min

    @property
    def quantities(self):
        return MappingProxyType(PLATE_QUANTITIES)

    def _names(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        if "names" not in self._cache:
            ny = self.line_y.nodes.size
            kinds = (("w", "m"), ("theta_y", "rad"), ("theta_x", "rad"), ("twist", "1/m"))
            names, units = [], []
            full = np.flatnonzero(self.dof_index >= 0)
            full = full[np.argsort(self.dof_index[full])]  # in the order of the DOFs
            dx, dy = np.divmod(full, 2 * ny)
            for a, b in zip(dx, dy, strict=True):
                kind = kinds[(a % 2) + 2 * (b % 2)]
                names.append(f"{kind[0]}_{a // 2}_{b // 2}")
                units.append(kind[1])
            self._cache["names"] = (tuple(names), tuple(units))
        return self._cache["names"]

    @property
    def dof_names(self) -> tuple[str, ...]:
        """``w_i_j`` (m), ``theta_y_i_j`` (w_x, rad: rotation about y), ``theta_x_i_j`` (w_y),
        ``twist_i_j`` (w_xy, 1/m) at node (i, j) of the grid (x index, y index)."""
        return self._names()[0]

    @property
    def dof_units(self) -> tuple[str, ...]:
        return self._names()[1]

    def on_deck(self, points) -> np.ndarray:
        """x within [0, L] (m); a wheel off the deck's width is an :class:`OffDeck` error."""
        x = as_points(points)[:, 0]
        e = self.extent
        tol = 1e-9 * self.length
        return (x >= e.x_min - tol) & (x <= e.x_max + tol)

    def _rows(self, points, dx: int, dy: int) -> tuple[np.ndarray, np.ndarray]:
        """(dofs (n, 16), weights (n, 16)) of ∂^(dx+dy) w / ∂x^dx ∂y^dy at the points."""
        p = as_points(points)
        e = self.extent
        tol = 1e-9 * max(self.length, self.width)
        off = (p[:, 1] < e.y_min - tol) | (p[:, 1] > e.y_max + tol)
        if off.any():
            raise OffDeck(
                f"the point y = {p[off][0, 1]:g} m lies off the plate's width "
                f"[{e.y_min:g}, {e.y_max:g}] m"
            )
        outside = (p[:, 0] < e.x_min - tol) | (p[:, 0] > e.x_max + tol)
        if outside.any():
            raise ValueError(f"points off the deck: x = {p[outside][0, 0]:g} m")
        ix, wx = self.line_x.interpolation(p[:, 0], dx)
        iy, wy = self.line_y.interpolation(p[:, 1], dy)
        full = ix[:, :, None] * self.line_y.ndof + iy[:, None, :]
        w = (wx[:, :, None] * wy[:, None, :]).reshape(len(p), 16)
        dofs = self.dof_index[full.reshape(len(p), 16)]
        w = np.where(dofs >= 0, w, 0.0)
        return np.where(dofs >= 0, dofs, 0), w

    def contact_rows(self, points) -> ContactRows:
        """16 DOFs per point: w and dw/dx weights of the element under the point."""
        dofs, w = self._rows(points, 0, 0)
        _, dw = self._rows(points, 1, 0)
        return ContactRows(dofs, w, dw)

    def _operator(self, points, parts) -> sp.csr_matrix:
        p = as_points(points)
        n = len(p)
        out = sp.csr_matrix((n, self.ndof))
        for (dx, dy), c in parts:
            if c == 0.0:
                continue
            dofs, w = self._rows(p, dx, dy)
            rows = np.repeat(np.arange(n), 16)
            out = out + sp.csr_matrix((c * w.ravel(), (rows, dofs.ravel())), shape=(n, self.ndof))
        return out

    def operator(self, points, quantity: str) -> sp.csr_matrix:
        """R (n, ndof): deflection (m), rotation dw/dx (rad), m_x, m_y, m_xy (N m/m)."""
        Dx, Dy, D1, Dxy, _ = self.rigidities
        parts = {
            "deflection": [((0, 0), 1.0)],
            "rotation": [((1, 0), 1.0)],
            "m_x": [((2, 0), Dx), ((0, 2), D1)],
            "m_y": [((2, 0), D1), ((0, 2), Dy)],
            "m_xy": [((1, 1), 2 * Dxy)],
        }
        if quantity not in parts:
            raise ValueError(f"quantity must be one of {sorted(parts)}, got {quantity!r}")
        return self._operator(points, parts[quantity])

    def default_sensors(self) -> tuple[tuple[str, tuple[float, float]], ...]:
        """Midspan of every span on the deck's centre line (y = 0)."""
        s = self.support_x
        y = 0.5 * (self.extent.y_min + self.extent.y_max)
        if s.size == 2:
            return (("midspan", (0.5 * (s[0] + s[1]), y)),)
        return tuple((f"span{i + 1}-mid", (0.5 * (s[i] + s[i + 1]), y)) for i in range(s.size - 1))

    def export_mesh(self) -> ExportMesh:
        """The grid's nodes at (x, y, 0), quad cells, deflection from the nodes' w DOFs."""
        x, y = self.line_x.nodes, self.line_y.nodes
        nx, ny = x.size, y.size
        X, Y = np.meshgrid(x, y, indexing="ij")
        points = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
        i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
        a = (i * ny + j).ravel()
        quads = np.stack([a, a + ny, a + ny + 1, a + 1], axis=1)
        full = (2 * np.arange(nx))[:, None] * (2 * ny) + (2 * np.arange(ny))[None, :]
        w = self.dof_index[full.ravel()]
        keep = np.flatnonzero(w >= 0)
        deflection = sp.csr_matrix(
            (np.ones(keep.size), (keep, w[keep])), shape=(nx * ny, self.ndof)
        )
        return ExportMesh(points, (("quad", quads),), deflection)

    def effective_solver(self, Khat):
        """The deck's measured rule (:func:`vbi.bridge.solvers.deck_solver`)."""
        return deck_solver(Khat)

    def w_dofs(self) -> np.ndarray:
        """The reduced indices of the nodes' w DOFs (those not constrained)."""
        nx, ny = self.line_x.nodes.size, self.line_y.nodes.size
        full = (2 * np.arange(nx))[:, None] * (2 * ny) + (2 * np.arange(ny))[None, :]
        w = self.dof_index[full.ravel()]
        return w[w >= 0]

    def modes(self, n: int) -> Modes:
        """The n lowest natural modes (Hz; shapes mass-normalised, largest w positive)."""
        key = ("modes", int(n))
        if key not in self._cache:
            self._cache[key] = natural_modes(self.K, self.M, int(n), self.w_dofs())
        return self._cache[key]


def _lines(spec, sensors) -> tuple[HermiteLine, HermiteLine]:
    breaks = np.concatenate([[0.0], np.cumsum(spec.spans)])
    b = spec.width
    px = py = ()
    if sensors is not None:
        p = as_points(sensors)
        px, py = p[:, 0], p[:, 1]
    nodes_x = line_nodes(breaks, spec.elements_per_span, px)
    nodes_y = line_nodes([-b / 2, b / 2], spec.elements_across, py)
    return HermiteLine(nodes_x), HermiteLine(nodes_y)


def plate_matrices(line_x, line_y, rigidities, keep) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """(K, M) of a BFS plate on the tensor DOFs ``keep`` (x-major indices, in the order of
    the reduced DOFs)."""
    Dx, Dy, D1, Dxy, mass = rigidities
    A, B = line_x.matrix, line_y.matrix
    K = (
        Dx * sp.kron(A(2, 2), B(0, 0))
        + Dy * sp.kron(A(0, 0), B(2, 2))
        + D1 * (sp.kron(A(2, 0), B(0, 2)) + sp.kron(A(0, 2), B(2, 0)))
        + 4 * Dxy * sp.kron(A(1, 1), B(1, 1))
    )
    M = mass * sp.kron(A(0, 0), B(0, 0))
    K = sp.csc_matrix(sp.csr_matrix(K)[keep][:, keep])
    M = sp.csc_matrix(sp.csr_matrix(M)[keep][:, keep])
    return 0.5 * (K + K.T), 0.5 * (M + M.T)


def _node_order(full: np.ndarray, nx: int, ny: int) -> np.ndarray:
    """The tensor DOFs ``full`` (x-major) numbered node by node, the four DOFs of a node
    together and the shorter grid direction fastest: K̂'s half-bandwidth is then about
    4 (n + 2) for n nodes across, against 6 n in the tensor order (benchmarks/decks.py)."""
    X, Y = np.divmod(full, 2 * ny)
    (ix, dx), (iy, dy) = np.divmod(X, 2), np.divmod(Y, 2)
    node = ix * ny + iy if ny <= nx else iy * nx + ix
    return full[np.argsort(4 * node + 2 * dx + dy, kind="stable")]


def build_plate(spec, sensors=None) -> PlateBridge:
    """The BFS plate of a ``kind: plate`` spec (:mod:`vbi.input.plate`).

    Parameters
    ----------
    spec : PlateSpec
    sensors : array_like (n, 2), optional
        Points (x, y) in m through which grid lines are drawn (sensors read nodal values).
    """
    line_x, line_y = _lines(spec, sensors)
    breaks = np.concatenate([[0.0], np.cumsum(spec.spans)])
    nearest = [int(np.argmin(np.abs(line_x.nodes - xb))) for xb in breaks]
    at_x = dict(zip(nearest, spec.supports, strict=True))
    at_y = {0: spec.sides[0], line_y.nodes.size - 1: spec.sides[1]}
    free_x = _free_line(line_x.nodes.size, at_x)
    free_y = _free_line(line_y.nodes.size, at_y)
    free = (free_x[:, None] & free_y[None, :]).ravel()
    keep = _node_order(np.flatnonzero(free), line_x.nodes.size, line_y.nodes.size)
    index = np.full(free.size, -1, dtype=np.intp)
    index[keep] = np.arange(keep.size)
    rig = spec.section.rigidities()
    K, M = plate_matrices(line_x, line_y, rig, keep)
    name = spec.name or "plate"
    lanes = tuple((lane.centre, lane.width) for lane in spec.lanes)
    bare = PlateBridge(
        name, line_x, line_y, rig, index, K, M, sp.csc_matrix(K.shape), (0.0, 0.0), breaks, lanes
    )
    alpha, beta = rayleigh_coefficients(spec.damping, lambda n: bare.modes(n).angular_frequencies)
    C = sp.csc_matrix(alpha * M + beta * K)
    return PlateBridge(name, line_x, line_y, rig, index, K, M, C, (alpha, beta), breaks, lanes)
