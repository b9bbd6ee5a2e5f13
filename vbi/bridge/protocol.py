"""What every bridge model offers the rest of vbi: the ``Bridge`` protocol.

A bridge model (the beam of :mod:`vbi.bridge.model`, later modal bridges, grillages or plates)
is a linear structure with ``ndof`` generalised coordinates u, matrices K, M, C on them, and
*operators*: sparse rows that read a field at points from u (in the spirit of scikit-fem's
``CellBasis.probes``). Nothing outside the model's own module may rely on more than this
protocol: the coupling methods see the contact rows and the effective-matrix solver, the
reducer sees the operators, the DOF names and the export mesh.

Points are ``(x, y)`` pairs (m), x along the bridge from its left end, y lateral (positive
left); a beam ignores y. Displacements are positive upward (SI units throughout).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:  # typing only: the protocol imports no vbi module at run time
    from vbi.bridge.modes import Modes

__all__ = [
    "Bridge",
    "BridgeSolver",
    "ContactRows",
    "ExportMesh",
    "Extent",
    "FieldRecovery",
    "OffDeck",
    "Points",
    "as_points",
    "recovery_of",
]

#: Points (n, 2): (x, y) in m; y = 0 on a beam (ignored by beams).
Points = np.ndarray


def as_points(points) -> np.ndarray:
    """``points`` as a float array (n, 2); a 1-D array of x (m) gets y = 0."""
    p = np.asarray(points, dtype=float)
    if p.ndim == 1:
        return np.stack([p, np.zeros_like(p)], axis=1)
    return p.reshape(-1, 2)


class OffDeck(ValueError):
    """A wheel point that :meth:`Bridge.on_deck` accepted lies outside the model's deck (a
    wheel path that leaves a surface mesh): raised by :meth:`Bridge.contact_rows`, reported
    by the caller as a problem of the case's bridge and vehicles."""


class ContactRows(NamedTuple):
    """Rows of the contact operator at wheel points (width owned by the model).

    Attributes
    ----------
    dofs : ndarray of intp (n, width)
        DOFs read at each point (any valid index where the weight is 0).
    w : ndarray (n, width)
        Weights of the deflection: w(p_i) = ``(w[i] * u[dofs[i]]).sum()`` (dimensionless).
    dw : ndarray (n, width)
        Weights of the slope dw/dx (1/m), for the convective term ẋ dw/dx of ṡ.
    """

    dofs: np.ndarray
    w: np.ndarray
    dw: np.ndarray


class FieldRecovery(NamedTuple):
    """A field at points, affine in the state and in point forces at prescribed positions.

    ``field = displacement @ u + velocity @ u̇ + acceleration @ ü + loads(load_points) @ F``
    with F the upward forces (N) acting on the deck at ``load_points`` (the wheels: F = −λ,
    λ the contact force in compression). A field linear in u (a deflection, or any field of a
    modal bridge) has zero velocity, acceleration and load parts; a beam's internal forces
    recovered from element end forces (:mod:`vbi.bridge.recovery`) have all four.

    Attributes
    ----------
    displacement, velocity, acceleration : scipy.sparse.csr_matrix (n, ndof)
        Rows on u, u̇ (s) and ü (s²).
    loads : callable
        ``loads(points (k, 2) or x (k,)) -> sparse (n, k)`` (any scipy.sparse format): the
        coefficient of each point force (upward, N) in the field at each of the n points (0
        for forces off the deck).
    defined : ndarray of bool (n,)
        Where the field exists (a support reaction only at supports); NaN elsewhere.
    """

    displacement: sp.csr_matrix
    velocity: sp.csr_matrix
    acceleration: sp.csr_matrix
    loads: Callable[[np.ndarray], sp.csr_matrix]
    defined: np.ndarray


def recovery_of(bridge, points, quantity: str) -> FieldRecovery:
    """The bridge's :class:`FieldRecovery` of ``quantity``; for a model without ``recovery``
    its ``operator`` as the displacement part (a field linear in u)."""
    recover = getattr(bridge, "recovery", None)
    if recover is not None:
        return recover(points, quantity)
    op = sp.csr_matrix(bridge.operator(points, quantity))
    n = op.shape[0]
    zero = sp.csr_matrix(op.shape)

    def loads(load_points) -> sp.csr_matrix:
        return sp.csr_matrix((n, len(as_points(load_points))))

    return FieldRecovery(op, zero, zero, loads, np.ones(n, bool))


class Extent(NamedTuple):
    """Plan extent of the deck (m); a beam is ``(0, L, 0, 0)``."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float


@dataclass(frozen=True)
class ExportMesh:
    """The model's geometry for ParaView and other viewers (meshio conventions).

    Attributes
    ----------
    points : ndarray (n_points, 3)
        Vertices (m), z up; a beam's nodes are at (x_i, 0, 0).
    cells : tuple of (str, ndarray)
        meshio cell blocks, e.g. ``(("line", connectivity (n - 1, 2)),)``.
    deflection : scipy.sparse.csr_matrix (n_points, ndof)
        Vertical displacement (m, up) at the points from the DOFs.
    """

    points: np.ndarray
    cells: tuple[tuple[str, np.ndarray], ...]
    deflection: sp.csr_matrix


@runtime_checkable
class BridgeSolver(Protocol):
    """A factor-once solver of the bridge's Newmark effective matrix K̂ = K + a0 M + a1 C.

    Attributes
    ----------
    name : str
        Recorded in results as ``march_bridge_solver`` ("dense", "banded", ...).
    n : int
        Order of K̂.
    factorizations : int
        Factorisations performed (incremented where they happen).
    solves : int
        Calls of :meth:`solve` (each may carry many right-hand sides).
    inverse : ndarray (n, n) or None
        K̂⁻¹ when held (symmetric), else None.
    predicts_by_inverse : bool
        Capability: the prediction of a step is best one product with ``inverse`` (kernels
        fold K̂⁻¹ into their state maps); otherwise they call :meth:`solve` every step.
    """

    name: str
    n: int
    factorizations: int
    solves: int
    inverse: np.ndarray | None
    predicts_by_inverse: bool

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K̂⁻¹ rhs for rhs (n,) or (n, k)."""
        ...


@runtime_checkable
class Bridge(Protocol):
    """A bridge model: all of it that the rest of vbi may use.

    Attributes
    ----------
    name : str
    ndof : int
        Number of generalised coordinates u.
    K, M, C : scipy.sparse.csc_matrix (ndof, ndof)
        Stiffness (N/m), mass (kg), damping (N s/m), symmetric.
    extent : Extent
        Plan extent of the deck (m).
    length : float
        ``x_max − x_min`` (m).
    quantities : Mapping[str, str]
        quantity → unit that :meth:`operator` offers.
    dof_names, dof_units : tuple of str
        One name and unit per DOF.
    """

    name: str
    ndof: int
    K: sp.csc_matrix
    M: sp.csc_matrix
    C: sp.csc_matrix
    quantities: Mapping[str, str]
    dof_names: tuple[str, ...]
    dof_units: tuple[str, ...]

    @property
    def extent(self) -> Extent: ...

    @property
    def length(self) -> float: ...

    def on_deck(self, points: Points) -> np.ndarray:
        """Bool (n,): whether a wheel at each point loads the deck (wheel-path geometry)."""
        ...

    def contact_rows(self, points: Points) -> ContactRows:
        """Contact rows at points on the deck; ``ValueError`` for points off it
        (:class:`OffDeck` for points inside the deck's x range that miss its surface)."""
        ...

    def operator(self, points: Points, quantity: str) -> sp.csr_matrix:
        """R (n, ndof) with R @ u = ``quantity`` at the points."""
        ...

    # Optional: ``recovery(points, quantity) -> FieldRecovery`` for fields that are not linear
    # in u alone (internal forces from end forces); :func:`recovery_of` falls back to
    # :meth:`operator`.

    def default_sensors(self) -> tuple[tuple[str, tuple[float, float]], ...]:
        """(name, (x, y)) of the sensors used when a case names none."""
        ...

    def export_mesh(self) -> ExportMesh: ...

    def effective_solver(self, Khat: sp.spmatrix) -> BridgeSolver:
        """The solver strategy that suits this model's structure for K̂ (ndof, ndof)."""
        ...

    def modes(self, n: int) -> Modes:
        """The n lowest natural modes (Hz, mass-normalised shapes ndof × n)."""
        ...
