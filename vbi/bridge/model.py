"""The bridge model: matrices on the free DOFs and the operators that read fields from them.

Field recovery (all linear in the DOF vector u, so a time loop applies one sparse matrix per
quantity to every step's state):

- the point x lies in element e with ``node_x[e] <= x < node_x[e + 1]``; a point exactly at an
  interior node belongs to the element on its **right**, x = length to the last element. w and
  dw/dx are continuous, so this choice does not matter for them;
- deflection w(x) and rotation dw/dx(x) are the Hermite interpolation of the element's DOFs;
- bending moment M(x) = EI(x) w''(x) (sagging positive, w up) and shear V(x) = dM/dx =
  EI w'''(x), both from the element solution of that element (direct recovery).

Because Hermite cubics reproduce the exact solution of a prismatic element without load
inside it, moments and shears are exact (to round-off) in elements that carry no load between
their nodes — e.g. the static response to point loads at nodes. Otherwise the moment error is
O(h²) for loads distributed along the element (inertia, self-weight; at a node it is q h²/12
for a uniform load q) and O(h) inside an element that carries a point load; the shear error is
O(h). Sensors placed as mesh nodes (``extra_nodes``) are read from the element to their right.

Round-off: the condition number of K grows like (span/h)⁴, so relative round-off errors of
about ε (span/h)⁴ (1e-8 at 300 elements per span, 1e-4 at 1000) bound the useful mesh
density; 20 to 200 elements per span cover the frequencies of vehicle–bridge interaction.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp

from vbi.beam_rules import POSITION_TOLERANCE
from vbi.bridge.assembly import assemble, element_dofs, half_bandwidth
from vbi.bridge.damping import rayleigh_coefficients
from vbi.bridge.element import shape_functions
from vbi.bridge.mesh import build_mesh
from vbi.bridge.modes import Modes, natural_modes
from vbi.bridge.protocol import ContactRows, ExportMesh, Extent, FieldRecovery, as_points
from vbi.bridge.recovery import RECOVERED, beam_recovery
from vbi.bridge.solvers import banded_or_dense
from vbi.bridge.supports import free_dof_map, support_springs

if TYPE_CHECKING:
    from vbi.input.bridge import BeamSpec as BridgeSpec

__all__ = ["QUANTITIES", "Bridge", "beam_default_sensors", "build_bridge"]

#: quantity -> (derivative of w, multiplied by EI?, unit)
QUANTITIES: dict[str, tuple[int, bool, str]] = {
    "deflection": (0, False, "m"),
    "rotation": (1, False, "rad"),
    "moment": (2, True, "N m"),
    "shear": (3, True, "N"),
}


#: quantity -> unit, as the protocol's ``Bridge.quantities`` (the interpolated fields and
#: those recovered from element end forces).
_UNITS: Mapping[str, str] = MappingProxyType(
    {**{q: u for q, (_, _, u) in QUANTITIES.items()}, **RECOVERED}
)


def beam_default_sensors(support_x: Any) -> tuple[tuple[str, tuple[float, float]], ...]:
    """Midspan of every span and every interior support: (name, (x, 0)) in m."""
    support_x = np.asarray(support_x, float)
    n_spans = len(support_x) - 1
    out = []
    for i in range(n_spans):
        name = "midspan" if n_spans == 1 else f"span{i + 1}-mid"
        out.append((name, (0.5 * (support_x[i] + support_x[i + 1]), 0.0)))
    for j in range(1, n_spans):
        out.append((f"support{j + 1}", (float(support_x[j]), 0.0)))
    return tuple(out)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Bridge:
    """A beam finite-element bridge with constraints eliminated (SI units, w positive up).

    Attributes
    ----------
    spec : BridgeSpec
        What it was built from.
    name : str
        The bridge's name ("bridge" if the spec has none).
    length : float
        Total length (m).
    support_x : ndarray
        Support positions (m).
    node_x : ndarray
        Node positions (m).
    ndof : int
        Number of free DOFs.
    K, M, C : scipy.sparse.csc_matrix
        Stiffness (supports springs included), consistent mass and Rayleigh damping,
        symmetric, ndof × ndof.
    rayleigh : tuple of float
        (α 1/s, β s) with C = α M + β K.
    dof_map : ndarray of int, shape (n_nodes, 2)
        Free index of (w, θ) at each node, −1 where restrained.
    half_bandwidth : int
        Largest |i − j| of a non-zero of K, M, C.
    element_EI : ndarray
        Flexural rigidity per element, damage included (N m²).
    element_mass_per_length : ndarray
        Mass per length per element (kg/m).
    """

    spec: BridgeSpec
    name: str
    length: float
    support_x: np.ndarray
    node_x: np.ndarray
    ndof: int
    K: sp.csc_matrix
    M: sp.csc_matrix
    C: sp.csc_matrix
    rayleigh: tuple[float, float]
    dof_map: np.ndarray
    half_bandwidth: int
    element_EI: np.ndarray
    element_mass_per_length: np.ndarray
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __repr__(self) -> str:
        return (
            f"Bridge(name={self.name!r}, length={self.length:g} m, "
            f"{self.node_x.size} nodes, {self.ndof} DOFs)"
        )

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_cache"] = {}  # factorisations are not picklable; rebuilt on demand
        return state

    # ------------------------------------------------------------------ geometry

    @property
    def n_elements(self) -> int:
        return int(self.node_x.size - 1)

    @property
    def element_length(self) -> np.ndarray:
        """Element lengths (m)."""
        return np.diff(self.node_x)

    @property
    def total_mass(self) -> float:
        """Mass of the deck, ∫ m dx (kg)."""
        return float(np.sum(self.element_mass_per_length * self.element_length))

    @property
    def w_dofs(self) -> np.ndarray:
        """Free indices of the vertical displacement DOFs, left to right."""
        w = self.dof_map[:, 0]
        return w[w >= 0]

    # ------------------------------------------------------------------ operators

    def _locate(self, x: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(element index, ξ, h) of each position in ``x`` (flattened)."""
        x = np.asarray(x, dtype=float).ravel()
        tol = POSITION_TOLERANCE * self.length
        outside = ~np.isfinite(x) | (x < -tol) | (x > self.length + tol)
        if outside.any():
            raise ValueError(
                f"positions must lie on the bridge [0, {self.length:g}] m, "
                f"got {x[outside][:5].tolist()}"
            )
        x = np.clip(x, 0.0, self.length)
        e = np.clip(np.searchsorted(self.node_x, x, side="right") - 1, 0, self.n_elements - 1)
        h = self.node_x[e + 1] - self.node_x[e]
        return e, np.clip((x - self.node_x[e]) / h, 0.0, 1.0), h

    def interpolation(self, x: Any, derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """DOF indices and Hermite weights giving w (or a derivative) at positions x.

        Parameters
        ----------
        x : array_like of float, shape (n,)
            Positions from the left end (m), in [0, length].
        derivative : {0, 1, 2, 3}
            0: w (m), 1: dw/dx (rad), 2: d²w/dx² (1/m), 3: d³w/dx³ (1/m²).

        Returns
        -------
        dofs : ndarray of int, shape (n, 4)
            Free DOF indices of the element's (w1, θ1, w2, θ2); a restrained DOF appears as
            index 0 with weight 0.
        weights : ndarray, shape (n, 4)
            The field at x is ``(weights * u[dofs]).sum(axis=1)``.

        Raises
        ------
        ValueError
            If a position is outside [0, length] (beyond a 1e-9 relative round-off margin).
        """
        _, dofs, weights = self._interpolate(x, derivative)
        return dofs, weights

    def _interpolate(self, x: Any, derivative: int):
        """(element of each x, DOFs, weights) as in :meth:`interpolation`."""
        e, xi, h = self._locate(x)
        weights = shape_functions(xi, h, derivative)
        dofs = self._element_dofs[e]
        restrained = dofs < 0
        return e, np.where(restrained, 0, dofs), np.where(restrained, 0.0, weights)

    @property
    def _element_dofs(self) -> np.ndarray:
        if "element_dofs" not in self._cache:
            self._cache["element_dofs"] = element_dofs(self.dof_map)
        return self._cache["element_dofs"]

    def operator(self, points: Any, quantity: str) -> sp.csr_matrix:
        """Sparse matrix R (n × ndof) with R @ u = ``quantity`` at points.

        Parameters
        ----------
        points : array_like of float, shape (n, 2) or (n,)
            Points (x, y) in m, or positions x only; x in [0, length], y ignored.
        quantity : {"deflection", "rotation", "moment", "shear"}
            Deflection w (m, up), rotation dw/dx (rad), bending moment EI w'' (N m, sagging
            positive) or shear dM/dx = EI w''' (N); see the module docstring for accuracy.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n, ndof)
        """
        if quantity in RECOVERED and quantity not in QUANTITIES:
            return self.recovery(points, quantity).displacement
        if quantity not in QUANTITIES:
            raise ValueError(f"quantity must be one of {sorted(_UNITS)}, got {quantity!r}")
        derivative, times_EI, _ = QUANTITIES[quantity]
        e, dofs, weights = self._interpolate(as_points(points)[:, 0], derivative)
        if times_EI:
            weights = weights * self.element_EI[e][:, None]
        rows = np.repeat(np.arange(dofs.shape[0]), 4)
        matrix = sp.csr_matrix(
            (weights.ravel(), (rows, dofs.ravel())), shape=(dofs.shape[0], self.ndof)
        )
        matrix.eliminate_zeros()
        return matrix

    def recovery(self, points: Any, quantity: str) -> FieldRecovery:
        """``quantity`` at points, affine in (u, u̇, ü) and the wheel forces.

        Deflection and rotation are the Hermite interpolation (displacement part only);
        moment, shear, reaction and curvature are recovered from element end forces
        (:mod:`vbi.bridge.recovery`: exact under static point loads for any mesh; shear
        V(x⁺) at a force exactly on the point).

        Parameters
        ----------
        points : array_like (n, 2) or (n,)
            Points (x, y) in m, or x; for ``reaction`` support positions.
        quantity : str
            One of :attr:`quantities`.
        """
        x = as_points(points)[:, 0]
        if quantity in RECOVERED:
            return beam_recovery(self, x, quantity)
        op = self.operator(points, quantity)
        zero = sp.csr_matrix(op.shape)
        n = op.shape[0]

        def loads(load_points: Any) -> sp.csr_matrix:
            return sp.csr_matrix((n, as_points(load_points).shape[0]))

        return FieldRecovery(op, zero, zero, loads, np.ones(n, bool))

    def load_vector(self, x: Any, forces: Any) -> np.ndarray:
        """Consistent nodal loads of point forces.

        Parameters
        ----------
        x : array_like of float, shape (n,)
            Positions of the forces (m).
        forces : array_like of float, shape (n,)
            Forces (N, positive upward; gravity loads are negative).

        Returns
        -------
        ndarray, shape (ndof,)
            f = Σ N(x_k)ᵀ F_k (N on w DOFs, N m on θ DOFs): the transpose of
            :meth:`interpolation`, so that uᵀ f equals the work Σ F_k w(x_k).
        """
        forces = np.asarray(forces, dtype=float).ravel()
        dofs, weights = self.interpolation(x, 0)
        if forces.shape != (dofs.shape[0],):
            raise ValueError(
                f"expected {dofs.shape[0]} forces (one per position), got {forces.size}"
            )
        return np.bincount(
            dofs.ravel(), weights=(weights * forces[:, None]).ravel(), minlength=self.ndof
        )

    # ------------------------------------------------------------------ protocol

    @property
    def extent(self) -> Extent:
        """Plan extent (0, L, 0, 0) in m."""
        return Extent(0.0, self.length, 0.0, 0.0)

    @property
    def quantities(self) -> Mapping[str, str]:
        """quantity -> unit that :meth:`operator` offers."""
        return _UNITS

    def on_deck(self, points: Any) -> np.ndarray:
        """Whether a wheel at each point (x, y) loads the deck: 0 <= x <= L (y ignored)."""
        x = as_points(points)[:, 0]
        return (x >= 0.0) & (x <= self.length)

    def contact_rows(self, points: Any) -> ContactRows:
        """Hermite rows (width 4) of w and dw/dx at points (x, y) on the deck (y ignored).

        Raises
        ------
        ValueError
            If a point is off the deck (beyond a 1e-9 relative round-off margin).
        """
        x = as_points(points)[:, 0]
        e, xi, h = self._locate(x)
        dofs = self._element_dofs[e]
        restrained = dofs < 0
        w = np.where(restrained, 0.0, shape_functions(xi, h, 0))
        dw = np.where(restrained, 0.0, shape_functions(xi, h, 1))
        return ContactRows(np.where(restrained, 0, dofs).astype(np.intp), w, dw)

    def default_sensors(self) -> tuple[tuple[str, tuple[float, float]], ...]:
        """Midspan of every span and every interior support: (name, (x, 0)) in m."""
        return beam_default_sensors(self.support_x)

    @property
    def dof_names(self) -> tuple[str, ...]:
        """``w[i]`` / ``theta[i]`` (i = node index) of each free DOF."""
        return self._dof_labels[0]

    @property
    def dof_units(self) -> tuple[str, ...]:
        """``m`` / ``rad`` of each free DOF."""
        return self._dof_labels[1]

    @property
    def _dof_labels(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        if "dof_labels" not in self._cache:
            names, units = [""] * self.ndof, [""] * self.ndof
            for node, (w, theta) in enumerate(np.asarray(self.dof_map, int)):
                if w >= 0:
                    names[w], units[w] = f"w[{node}]", "m"
                if theta >= 0:
                    names[theta], units[theta] = f"theta[{node}]", "rad"
            self._cache["dof_labels"] = (tuple(names), tuple(units))
        return self._cache["dof_labels"]

    def export_mesh(self) -> ExportMesh:
        """Nodes at (x_i, 0, 0), line cells between them, deflection read from the w DOFs."""
        n = self.node_x.size
        points = np.zeros((n, 3))
        points[:, 0] = self.node_x
        lines = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)
        w = np.asarray(self.dof_map)[:, 0]
        free = np.flatnonzero(w >= 0)
        deflection = sp.csr_matrix((np.ones(free.size), (free, w[free])), shape=(n, self.ndof))
        return ExportMesh(points, (("line", lines),), deflection)

    def effective_solver(self, Khat: sp.spmatrix):
        """Dense K̂⁻¹ up to ``DENSE_LIMIT`` DOFs, banded Cholesky above (K̂ has K's band)."""
        return banded_or_dense(Khat, self.half_bandwidth)

    # ------------------------------------------------------------------ solutions

    def stiffness_solve(self, f: np.ndarray) -> np.ndarray:
        """u = K⁻¹ f for one load vector (ndof,) or many (ndof, k) (m, rad)."""
        if "lu" not in self._cache:
            import scipy.sparse.linalg as spla  # lazy: start-up time

            self._cache["lu"] = spla.splu(self.K.tocsc())
        return self._cache["lu"].solve(np.asarray(f, dtype=float))

    def static_solve(self, x: Any, forces: Any) -> np.ndarray:
        """Static DOFs under point forces (N, positive up) at positions x (m).

        Returns
        -------
        ndarray, shape (ndof,)
            u with K u = :meth:`load_vector` (x, forces) (m and rad).
        """
        return self.stiffness_solve(self.load_vector(x, forces))

    def modes(self, n: int = 6) -> Modes:
        """The ``n`` lowest natural modes (Hz, mass-normalised shapes ndof × n)."""
        key = f"modes{n}"
        if key not in self._cache:
            self._cache[key] = natural_modes(self.K, self.M, n, sign_dofs=self.w_dofs)
        return self._cache[key]


def build_bridge(spec: BridgeSpec, extra_nodes: Iterable[float] = ()) -> Bridge:
    """Build the finite-element model of a bridge.

    Parameters
    ----------
    spec : BridgeSpec
        The bridge.
    extra_nodes : iterable of float
        Positions (m) that must be mesh nodes (sensors).

    Returns
    -------
    Bridge

    Raises
    ------
    ValueError
        If an extra node is off the bridge, the mesh has no free DOF, or a damping mode
        number exceeds the number of DOFs.
    """
    mesh = build_mesh(spec, extra_nodes)
    dof_map = free_dof_map(mesh.n_nodes, mesh.support_nodes, spec.supports)
    ndof = int(dof_map.max()) + 1
    if ndof < 1:
        raise ValueError("the mesh has no free DOF; use more elements per span")
    K, M = assemble(mesh, dof_map)
    spring_dofs, spring_k = support_springs(dof_map, mesh.support_nodes, spec.supports)
    K = (K + sp.csc_matrix((spring_k, (spring_dofs, spring_dofs)), shape=K.shape)).tocsc()
    w_dofs = dof_map[:, 0][dof_map[:, 0] >= 0]

    def omegas(n: int) -> np.ndarray:
        if n > ndof:
            raise ValueError(f"damping refers to mode {n} but the model has {ndof} DOFs")
        return natural_modes(K, M, n, sign_dofs=w_dofs).angular_frequencies

    alpha, beta = rayleigh_coefficients(spec.damping, omegas)
    C = (alpha * M + beta * K).tocsc()
    return Bridge(
        spec=spec,
        name=spec.name or "bridge",
        length=spec.length,
        support_x=_readonly(spec.support_x),
        node_x=_readonly(mesh.node_x),
        ndof=ndof,
        K=K,
        M=M,
        C=C,
        rayleigh=(float(alpha), float(beta)),
        dof_map=_readonly(dof_map),
        half_bandwidth=half_bandwidth(K, M, C),
        element_EI=_readonly(mesh.EI),
        element_mass_per_length=_readonly(mesh.mass_per_length),
    )
