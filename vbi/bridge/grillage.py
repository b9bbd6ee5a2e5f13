"""Grillage decks (``kind: grillage``): longitudinal girders joined by transverse members.

Nodes lie where the girders (at y_g, m) cross the stations x_i (the span mesh, the diaphragm
stations and the sensors). Each node carries three DOFs (Hambly 1991, *Bridge Deck
Behaviour*, ch. 5): the deflection w (m, up), the bending slope θ = ∂w/∂x (rad, rotation about
y) and the twist ψ = ∂w/∂y (rad, rotation about x). Every member is a Hermite beam in bending
(w and the slope along it; consistent mass) with linear torsion on the slope across it:

* a girder element (length h): EI on (w₁, θ₁, w₂, θ₂), GJ/h and the rotary inertia (kg m²/m,
  consistent) on (ψ₁, ψ₂);
* a transverse member (between neighbouring girders, length s): EI on (w₁, ψ₁, w₂, ψ₂), GJ/s
  on (θ₁, θ₂). A slab strip sits at every station with I, J per metre times the station's
  tributary length; diaphragms at their stations.

Supports per girder end: ``pinned`` (w = ψ = 0, a fork), ``fixed`` (w = θ = ψ = 0), ``free``
or a bearing (vertical and rotational springs, twist free). Rayleigh damping.

A wheel at (x, y) between girders g and g+1 reads w = N₁(η) W_g(x) + N₂(η) Ψ_g(x) +
N₃(η) W_{g+1}(x) + N₄(η) Ψ_{g+1}(x): the Hermite cubic across (η = (y − y_g)/s) of the
girders' Hermite deflections W(x) and linear twists Ψ(x); outside the outer girders (or with
one girder) the section turns rigidly, w = W_g + (y − y_g) Ψ_g. On a girder line this is the
beam's interpolation, so one girder alone is the beam model. Girder moment and shear at a
sensor on a girder are EI W″ and EI W‴ of its element (NaN off the girder lines).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import scipy.sparse as sp

from vbi.beam_rules import support_stiffness
from vbi.bridge.damping import rayleigh_coefficients
from vbi.bridge.element import mass_matrices, shape_functions, stiffness_matrices
from vbi.bridge.hermite_line import line_nodes
from vbi.bridge.modes import Modes, natural_modes
from vbi.bridge.protocol import ContactRows, ExportMesh, Extent, FieldRecovery, OffDeck, as_points
from vbi.bridge.solvers import deck_solver

__all__ = ["GRILLAGE_QUANTITIES", "GrillageBridge", "build_grillage", "grillage_problems"]

#: Fields a grillage offers (quantity → unit); moment and shear on girder lines only.
GRILLAGE_QUANTITIES = {"deflection": "m", "rotation": "rad", "moment": "N m", "shear": "N"}

WIDTH = 12  # DOFs per contact row: two girders × (w, θ at two nodes; ψ at two nodes)


@dataclass(frozen=True, eq=False)
class GrillageBridge:
    """A grillage deck (protocol :class:`vbi.bridge.protocol.Bridge`).

    Attributes
    ----------
    name : str
    x : ndarray (n_x,)
        Stations (m).
    girder_y : ndarray (n_g,)
        Girder positions (m, positive left).
    girder_EI : ndarray (n_g,)
        Flexural rigidities of the girders (N m²).
    dof_index : ndarray of int (3 n_x n_g,)
        Reduced DOF of each node DOF (node i · n_g + g, then w, θ, ψ), −1 where constrained.
    K, M, C : scipy.sparse.csc_matrix (ndof, ndof)
    y_range : (float, float)
        The deck's edges (m).
    """

    name: str
    x: np.ndarray
    girder_y: np.ndarray
    girder_EI: np.ndarray
    dof_index: np.ndarray
    K: sp.csc_matrix
    M: sp.csc_matrix
    C: sp.csc_matrix
    rayleigh: tuple[float, float]
    support_x: np.ndarray
    y_range: tuple[float, float]
    lanes: tuple = ()
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __repr__(self) -> str:
        return (
            f"GrillageBridge(name={self.name!r}, {self.girder_y.size} girders, "
            f"{self.x.size - 1} elements each, {self.ndof} DOFs)"
        )

    @property
    def ndof(self) -> int:
        return int(self.K.shape[0])

    @property
    def n_girders(self) -> int:
        return int(self.girder_y.size)

    @property
    def extent(self) -> Extent:
        return Extent(float(self.x[0]), float(self.x[-1]), *map(float, self.y_range))

    @property
    def length(self) -> float:
        return float(self.x[-1] - self.x[0])

    @property
    def quantities(self):
        return MappingProxyType(GRILLAGE_QUANTITIES)

    def _names(self):
        if "names" not in self._cache:
            kinds = (("w", "m"), ("theta_y", "rad"), ("theta_x", "rad"))
            full = np.flatnonzero(self.dof_index >= 0)
            node, k = np.divmod(full, 3)
            i, g = np.divmod(node, self.n_girders)
            names = tuple(f"{kinds[c][0]}_{a}_{b + 1}" for a, b, c in zip(i, g, k, strict=True))
            units = tuple(kinds[c][1] for c in k)
            self._cache["names"] = (names, units)
        return self._cache["names"]

    @property
    def dof_names(self) -> tuple[str, ...]:
        """``w_i_g`` (m), ``theta_y_i_g`` (∂w/∂x), ``theta_x_i_g`` (∂w/∂y, rad) at station i of
        girder g (from 1)."""
        return self._names()[0]

    @property
    def dof_units(self) -> tuple[str, ...]:
        return self._names()[1]

    def girder_point(self, girder: int, x: float) -> tuple[float, float]:
        """The point (x, y) on girder ``girder`` (from 1) at x (m)."""
        return float(x), float(self.girder_y[girder - 1])

    def on_deck(self, points) -> np.ndarray:
        x = as_points(points)[:, 0]
        tol = 1e-9 * self.length
        return (x >= self.x[0] - tol) & (x <= self.x[-1] + tol)

    def _rows(self, points, derivative: int) -> tuple[np.ndarray, np.ndarray]:
        """(dofs (n, 12), weights (n, 12)) of ∂^d w/∂x^d at the points."""
        p = as_points(points)
        n = len(p)
        lo, hi = self.y_range
        tol = 1e-9 * max(self.length, hi - lo, 1.0)
        off = (p[:, 1] < lo - tol) | (p[:, 1] > hi + tol)
        if off.any():
            raise OffDeck(
                f"the point y = {p[off][0, 1]:g} m lies off the deck's width [{lo:g}, {hi:g}] m"
            )
        outside = (p[:, 0] < self.x[0] - tol) | (p[:, 0] > self.x[-1] + tol)
        if outside.any():
            raise ValueError(f"points off the deck: x = {p[outside][0, 0]:g} m")
        e = np.clip(np.searchsorted(self.x, p[:, 0], side="right") - 1, 0, self.x.size - 2)
        h = self.x[e + 1] - self.x[e]
        xi = np.clip((p[:, 0] - self.x[e]) / h, 0.0, 1.0)
        Hx = shape_functions(xi, h, derivative)  # (n, 4) on (w_a, θ_a, w_b, θ_b)
        Lx = np.stack([1 - xi, xi], axis=1) if derivative == 0 else np.stack([-1 / h, 1 / h], 1)
        if derivative > 1:
            Lx = np.zeros_like(Lx)
        yg, ng = self.girder_y, self.n_girders
        coeff = np.zeros((n, 4))  # (c_w, c_ψ) of the girders g and g + 1
        inside = (p[:, 1] >= yg[0]) & (p[:, 1] <= yg[-1]) & (ng > 1)
        g = np.zeros(n, dtype=np.intp)
        if ng > 1:
            g = np.clip(np.searchsorted(yg, p[:, 1], side="right") - 1, 0, ng - 2)
            s = yg[g + 1] - yg[g]
            eta = np.clip((p[:, 1] - yg[g]) / s, 0.0, 1.0)
            N = shape_functions(eta, s, 0)
            coeff[inside] = N[inside]
        outer = ~inside  # rigid turn about the nearest outer girder (or the only one)
        g[outer] = np.where(p[outer, 1] < yg[0], 0, ng - 1)
        coeff[outer, 0] = 1.0
        coeff[outer, 1] = p[outer, 1] - yg[g[outer]]
        dofs = np.zeros((n, WIDTH), dtype=np.intp)
        w = np.zeros((n, WIDTH))
        for side in (0, 1):
            gg = np.minimum(g + side, ng - 1)
            a = 3 * (e * ng + gg)
            b = 3 * ((e + 1) * ng + gg)
            cols = slice(6 * side, 6 * side + 6)
            dofs[:, cols] = np.stack([a, a + 1, b, b + 1, a + 2, b + 2], axis=1)
            cw, cp = coeff[:, 2 * side], coeff[:, 2 * side + 1]
            w[:, cols] = np.concatenate([cw[:, None] * Hx, cp[:, None] * Lx], axis=1)
        reduced = self.dof_index[dofs]
        w = np.where(reduced >= 0, w, 0.0)
        return np.where(reduced >= 0, reduced, 0), w

    def contact_rows(self, points) -> ContactRows:
        """12 DOFs per point (two girders' w, θ, ψ at the element's two stations)."""
        dofs, w = self._rows(points, 0)
        _, dw = self._rows(points, 1)
        return ContactRows(dofs, w, dw)

    def _on_girder(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(girder index, whether the point lies on that girder's line) of each point."""
        p = as_points(points)
        d = np.abs(p[:, 1][:, None] - self.girder_y[None, :])
        g = d.argmin(axis=1)
        return g, d[np.arange(len(p)), g] <= 1e-6 * max(1.0, self.length)

    def _matrix(self, points, derivative: int, scale) -> sp.csr_matrix:
        dofs, w = self._rows(points, derivative)
        n = len(dofs)
        rows = np.repeat(np.arange(n), WIDTH)
        w = w * np.asarray(scale, float).reshape(-1, 1)
        return sp.csr_matrix((w.ravel(), (rows, dofs.ravel())), shape=(n, self.ndof))

    def operator(self, points, quantity: str) -> sp.csr_matrix:
        """R (n, ndof): deflection (m), rotation ∂w/∂x (rad); girder moment EI W″ (N m,
        sagging) and shear EI W‴ (N) of the girder nearest each point."""
        p = as_points(points)
        if quantity == "deflection":
            return self._matrix(p, 0, 1.0)
        if quantity == "rotation":
            return self._matrix(p, 1, 1.0)
        if quantity in ("moment", "shear"):
            g, _ = self._on_girder(p)
            line = np.column_stack([p[:, 0], self.girder_y[g]])
            return self._matrix(line, 2 if quantity == "moment" else 3, self.girder_EI[g])
        raise ValueError(f"quantity must be one of {sorted(GRILLAGE_QUANTITIES)}, got {quantity!r}")

    def recovery(self, points, quantity: str) -> FieldRecovery:
        """The operator as a field of u alone; girder moment and shear only on girder lines."""
        op = self.operator(points, quantity)
        n = op.shape[0]
        zero = sp.csr_matrix(op.shape)
        defined = np.ones(n, bool)
        if quantity in ("moment", "shear"):
            defined = self._on_girder(points)[1]
        return FieldRecovery(
            op, zero, zero, lambda q: sp.csr_matrix((n, len(as_points(q)))), defined
        )

    def default_sensors(self) -> tuple[tuple[str, tuple[float, float]], ...]:
        """Midspan of every span on every girder (``g1-midspan``, …)."""
        s = self.support_x
        out = []
        for i in range(s.size - 1):
            xm = 0.5 * (s[i] + s[i + 1])
            label = "midspan" if s.size == 2 else f"span{i + 1}-mid"
            for g in range(self.n_girders):
                out.append((f"g{g + 1}-{label}", (float(xm), float(self.girder_y[g]))))
        return tuple(out)

    def export_mesh(self) -> ExportMesh:
        """The nodes at (x, y_g, 0); quads between girders (lines for one girder)."""
        nx, ng = self.x.size, self.n_girders
        X, Y = np.meshgrid(self.x, self.girder_y, indexing="ij")
        points = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
        if ng > 1:
            i, g = np.meshgrid(np.arange(nx - 1), np.arange(ng - 1), indexing="ij")
            a = (i * ng + g).ravel()
            cells = (("quad", np.stack([a, a + ng, a + ng + 1, a + 1], axis=1)),)
        else:
            cells = (("line", np.stack([np.arange(nx - 1), np.arange(1, nx)], axis=1)),)
        w = self.dof_index[3 * np.arange(nx * ng)]
        keep = np.flatnonzero(w >= 0)
        deflection = sp.csr_matrix(
            (np.ones(keep.size), (keep, w[keep])), shape=(nx * ng, self.ndof)
        )
        return ExportMesh(points, cells, deflection)

    def effective_solver(self, Khat):
        return deck_solver(Khat)

    def w_dofs(self) -> np.ndarray:
        w = self.dof_index[3 * np.arange(self.x.size * self.n_girders)]
        return w[w >= 0]

    def modes(self, n: int) -> Modes:
        key = ("modes", int(n))
        if key not in self._cache:
            self._cache[key] = natural_modes(self.K, self.M, int(n), self.w_dofs())
        return self._cache[key]


def _stations(spec, sensors) -> np.ndarray:
    breaks = np.concatenate([[0.0], np.cumsum(spec.spans)])
    extra = list(spec.diaphragms.stations) if spec.diaphragms is not None else []
    if sensors is not None:
        extra += list(as_points(sensors)[:, 0])
    return line_nodes(breaks, spec.elements_per_span, extra)


class _Assembly:
    """Triplets of K and M on the full node DOFs, then constraints."""

    def __init__(self, n: int):
        self.n = n
        self.k: list = []
        self.m: list = []

    def add(self, target, dofs: np.ndarray, blocks: np.ndarray) -> None:
        d = dofs.shape[1]
        rows = np.repeat(dofs, d, axis=1).ravel()
        cols = np.tile(dofs, (1, d)).ravel()
        target.append((rows, cols, blocks.ravel()))

    def matrix(self, parts) -> sp.csr_matrix:
        if not parts:
            return sp.csr_matrix((self.n, self.n))
        r, c, v = (np.concatenate(a) for a in zip(*parts, strict=True))
        return sp.csr_matrix((v, (r, c)), shape=(self.n, self.n))


def _torsion(GJ, h, inertia):
    """Linear torsion element: stiffness GJ/h [[1, −1], [−1, 1]], mass I h/6 [[2, 1], [1, 2]]."""
    k = (GJ / h)[:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])
    m = (inertia * h / 6)[:, None, None] * np.array([[2.0, 1.0], [1.0, 2.0]])
    return k, m


#: Node DOFs (w 0, θ 1, ψ 2) a named support restrains.
_RESTRAINED = {"pinned": (0, 2), "fixed": (0, 1, 2), "free": ()}


def grillage_matrices(spec, x: np.ndarray):
    """(K, M, constrained DOFs) on the full node DOFs of the stations ``x`` (m)."""
    ng = len(spec.girders)
    nx = x.size
    asm = _Assembly(3 * nx * ng)
    h = np.diff(x)
    e = np.arange(nx - 1)
    for g, gir in enumerate(spec.girders):
        a, b = 3 * (e * ng + g), 3 * ((e + 1) * ng + g)
        EI = np.full(e.size, gir.E * gir.I)
        asm.add(asm.k, np.stack([a, a + 1, b, b + 1], 1), stiffness_matrices(EI, h))
        asm.add(
            asm.m,
            np.stack([a, a + 1, b, b + 1], 1),
            mass_matrices(gir.mass_per_length * np.ones(e.size), h),
        )
        kt, mt = _torsion(np.full(e.size, gir.G * gir.J), h, np.full(e.size, gir.torsion_mass))
        asm.add(asm.k, np.stack([a + 2, b + 2], 1), kt)
        asm.add(asm.m, np.stack([a + 2, b + 2], 1), mt)
    y = np.array(spec.girder_y)
    members = []  # (station index, E I, G J, mass per length)
    if spec.slab is not None:
        trib = 0.5 * (np.concatenate([[0.0], h]) + np.concatenate([h, [0.0]]))
        members += [
            (i, spec.slab.E * spec.slab.I * t, spec.slab.G * spec.slab.J * t, 0.0)
            for i, t in enumerate(trib)
        ]
    if spec.diaphragms is not None:
        d = spec.diaphragms
        for xs in d.stations:
            i = int(np.argmin(np.abs(x - xs)))
            members.append((i, d.E * d.I, d.G * d.J, d.mass_per_length))
    for i, EI, GJ, mu in members:
        if ng < 2:
            break
        g = np.arange(ng - 1)
        s = np.diff(y)
        a, b = 3 * (i * ng + g), 3 * (i * ng + g + 1)
        bend = np.stack([a, a + 2, b, b + 2], 1)
        asm.add(asm.k, bend, stiffness_matrices(np.full(g.size, EI), s))
        if mu > 0:
            asm.add(asm.m, bend, mass_matrices(np.full(g.size, mu), s))
        kt, _ = _torsion(np.full(g.size, GJ), s, np.zeros(g.size))
        asm.add(asm.k, np.stack([a + 1, b + 1], 1), kt)
    K, M = asm.matrix(asm.k), asm.matrix(asm.m)
    breaks = np.concatenate([[0.0], np.cumsum(spec.spans)])
    fixed: list[int] = []
    springs = np.zeros(3 * nx * ng)
    for end, xb in enumerate(breaks):
        i = int(np.argmin(np.abs(x - xb)))
        for g in range(ng):
            base = 3 * (i * ng + g)
            support = spec.support_of(end, g)
            if isinstance(support, str):
                fixed += [base + k for k in _RESTRAINED[support]]
                continue
            kv, kr = support_stiffness(support)
            for k, stiff in ((0, kv), (1, kr)):
                if np.isinf(stiff):
                    fixed.append(base + k)
                else:
                    springs[base + k] += stiff
    K = K + sp.diags(springs)
    return K, M, np.array(sorted(set(fixed)), dtype=np.intp)


def build_grillage(spec, sensors=None) -> GrillageBridge:
    """The grillage of a ``kind: grillage`` spec (:mod:`vbi.input.grillage`).

    Parameters
    ----------
    spec : GrillageSpec
    sensors : array_like (n, 2), optional
        Points (x, y) in m; their x become stations.
    """
    x = _stations(spec, sensors)
    K, M, fixed = grillage_matrices(spec, x)
    free = np.ones(K.shape[0], dtype=bool)
    free[fixed] = False
    index = np.full(free.size, -1, dtype=np.intp)
    index[free] = np.arange(int(free.sum()))
    keep = np.flatnonzero(free)
    K = sp.csc_matrix(sp.csr_matrix(K)[keep][:, keep])
    M = sp.csc_matrix(sp.csr_matrix(M)[keep][:, keep])
    K, M = 0.5 * (K + K.T), 0.5 * (M + M.T)
    y = np.array(spec.girder_y, float)
    EI = np.array([g.E * g.I for g in spec.girders])
    name = spec.name or "grillage"
    breaks = np.concatenate([[0.0], np.cumsum(spec.spans)])
    lanes = tuple((lane.centre, lane.width) for lane in spec.lanes)
    args = (name, x, y, EI, index, K, M)
    bare = GrillageBridge(*args, sp.csc_matrix(K.shape), (0.0, 0.0), breaks, spec.y_range, lanes)
    alpha, beta = rayleigh_coefficients(spec.damping, lambda n: bare.modes(n).angular_frequencies)
    C = sp.csc_matrix(alpha * M + beta * K)
    return GrillageBridge(*args, C, (alpha, beta), breaks, spec.y_range, lanes)


def grillage_problems(spec) -> list[tuple[tuple, str]]:
    """A grillage that can move as a rigid body or mechanism (K singular) is refused."""
    x = _stations(spec, None)
    K, _, fixed = grillage_matrices(spec, x)
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    K = sp.csr_matrix(K)[free][:, free]
    try:
        from scipy.linalg import cholesky_banded

        from vbi.bridge.solvers import to_banded_upper

        coo = K.tocoo()
        kd = int(np.abs(coo.row - coo.col).max()) if coo.nnz else 0
        factor = cholesky_banded(to_banded_upper(K, kd))
        pivots = factor[-1] ** 2  # a mechanism leaves a round-off pivot
        if pivots.min() < 1e-10 * K.diagonal().max():
            raise np.linalg.LinAlgError("singular")
    except np.linalg.LinAlgError:
        return [
            (
                ("supports",),
                "the grillage can move as a rigid body or a mechanism: support every girder "
                "vertically at two span ends, restrain its twist (pinned is a fork), or join "
                "the girders with slab or diaphragms that have J > 0 or I > 0",
            )
        ]
    return []
