"""Modal bridges: a bridge in the coordinates of its lowest modes (``kind: modal``).

u = q, the modal coordinates of n mass-normalised modes φ_i: M = I, K = diag(ω_i²),
C = diag(2 ζ_i ω_i). Every field of the bridge is Φ q, so the model is the parent's fields
times Φ:

* ``of`` (a vbi bridge): contact rows N(x) Φ and dN/dx Φ gathered from the parent's own
  contact rows, sensor operators ``parent.operator(points, quantity) @ Φ`` (deflection,
  rotation, moment, shear: as accurate as the parent's recovery). Damping is the parent's
  projected on the modes, diag(Φᵀ C Φ) (= α + β ω_i², i.e. ζ_i = α/2ω_i + βω_i/2 for
  Rayleigh damping, which Φ diagonalises exactly), or given per mode.
* ``file`` (a mode file, :mod:`vbi.bridge.modefile`): the fields interpolated with the mesh's
  own elements; moments and shears only where the file holds them.

With every mode kept the model is the parent in another basis: a Newmark march (linear, and
invariant under the change of basis) gives the parent's response to round-off.
K̂ = K + a0 M + a1 C is diagonal: :class:`~vbi.bridge.solvers.DiagonalBridgeSolver`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import scipy.sparse as sp

from vbi.bridge.modefile import MeshModes, read_mode_file
from vbi.bridge.modes import Modes
from vbi.bridge.protocol import (
    ContactRows,
    ExportMesh,
    Extent,
    FieldRecovery,
    as_points,
    recovery_of,
)
from vbi.bridge.solvers import DenseBridgeSolver, DiagonalBridgeSolver

__all__ = ["ModalBridge", "build_modal", "modal_problems", "mode_file_fields"]


class _Reduced:
    """Fields of a parent bridge model times its mode shapes Φ (ndof_parent × n)."""

    def __init__(self, parent, shapes: np.ndarray):
        self.parent = parent
        self.shapes = shapes
        self.quantities = dict(parent.quantities)

    @property
    def extent(self) -> Extent:
        return self.parent.extent

    def on_deck(self, points) -> np.ndarray:
        return self.parent.on_deck(points)

    def rows(self, points) -> tuple[np.ndarray, np.ndarray]:
        r = self.parent.contact_rows(points)
        phi = self.shapes[r.dofs]  # (p, width, n)
        return np.einsum("pk,pkn->pn", r.w, phi), np.einsum("pk,pkn->pn", r.dw, phi)

    def field(self, points, quantity: str) -> np.ndarray:
        return np.asarray(self.parent.operator(points, quantity) @ self.shapes)

    def recovery(self, points, quantity: str) -> FieldRecovery:
        """The parent's recovery of ``quantity`` with u = Φ q: its rows on u, u̇, ü times Φ and
        its wheel-force coefficients as they are (so that internal forces are as exact as the
        parent's, and equal to them with every mode kept). The velocity rows use the parent's
        damping: with damping given per mode instead of the parent's Rayleigh damping, the
        damping force inside the recovered element forces is the parent's."""
        r = recovery_of(self.parent, points, quantity)
        phi = self.shapes
        return FieldRecovery(
            sp.csr_matrix(r.displacement @ phi),
            sp.csr_matrix(r.velocity @ phi),
            sp.csr_matrix(r.acceleration @ phi),
            r.loads,
            r.defined,
        )

    def export(self) -> tuple[np.ndarray, tuple, np.ndarray]:
        mesh = self.parent.export_mesh()
        return mesh.points, mesh.cells, np.asarray(mesh.deflection @ self.shapes)

    def default_sensors(self):
        return self.parent.default_sensors()


class _Mesh:
    """Fields of a mode file, interpolated on its mesh; wheels run at y + lane."""

    def __init__(self, modes: MeshModes, lane: float):
        self.modes = modes
        self.lane = float(lane)
        self.quantities = modes.quantities

    @property
    def extent(self) -> Extent:
        return Extent(*self.modes.extent)

    def _plan(self, points) -> np.ndarray:
        p = as_points(points).copy()
        p[:, 1] += self.lane
        return p

    def on_deck(self, points) -> np.ndarray:
        x = as_points(points)[:, 0]
        e = self.extent
        return (x >= e.x_min) & (x <= e.x_max)

    def rows(self, points):
        return self.modes.interpolate(self._plan(points), "deflection")

    def field(self, points, quantity: str) -> np.ndarray:
        values, _ = self.modes.interpolate(as_points(points), quantity)
        return values

    def export(self):
        return self.modes.points, self.modes.cells, self.modes.shapes

    def default_sensors(self):
        e = self.extent
        return (("midspan", (0.5 * (e.x_min + e.x_max), 0.0)),)


@dataclass(frozen=True, eq=False)
class ModalBridge:
    """A bridge in modal coordinates (protocol :class:`vbi.bridge.protocol.Bridge`).

    Attributes
    ----------
    name : str
    frequencies_hz : ndarray (n,)
        Natural frequencies of the modes kept, ascending (Hz).
    damping_ratios : ndarray (n,)
        ζ_i (fractions of critical).
    ndof : int
        Number of modes n.
    K, M, C : scipy.sparse.csc_matrix (n, n)
        diag(ω²) (N/m per kg), identity, diag(2ζω).
    source : object
        Where the fields come from (a parent model times Φ, or a mode file's mesh).
    """

    name: str
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    K: sp.csc_matrix
    M: sp.csc_matrix
    C: sp.csc_matrix
    source: Any
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __repr__(self) -> str:
        return f"ModalBridge(name={self.name!r}, {self.ndof} modes, {self.length:g} m)"

    @property
    def ndof(self) -> int:
        return int(self.frequencies_hz.size)

    @property
    def extent(self) -> Extent:
        return self.source.extent

    @property
    def length(self) -> float:
        e = self.extent
        return float(e.x_max - e.x_min)

    @property
    def quantities(self) -> Mapping[str, str]:
        return MappingProxyType(self.source.quantities)

    @property
    def dof_names(self) -> tuple[str, ...]:
        return tuple(f"q{i + 1}" for i in range(self.ndof))

    @property
    def dof_units(self) -> tuple[str, ...]:
        return ("kg^0.5 m",) * self.ndof

    def on_deck(self, points) -> np.ndarray:
        return np.asarray(self.source.on_deck(points), bool)

    def contact_rows(self, points) -> ContactRows:
        """Dense rows (width n): φ_i and dφ_i/dx at the points."""
        points = as_points(points)
        w, dw = self.source.rows(points)
        dofs = np.broadcast_to(np.arange(self.ndof, dtype=np.intp), w.shape).copy()
        return ContactRows(dofs, np.ascontiguousarray(w), np.ascontiguousarray(dw))

    def operator(self, points, quantity: str) -> sp.csr_matrix:
        """R (n_points, n) with R q = ``quantity`` at the points."""
        if quantity not in self.source.quantities:
            raise ValueError(
                f"quantity must be one of {sorted(self.source.quantities)}, got {quantity!r}"
            )
        return sp.csr_matrix(self.source.field(as_points(points), quantity))

    def recovery(self, points, quantity: str) -> FieldRecovery:
        """The parent's recovery in modal coordinates (a reduced model), or the modal field as
        a function of q alone (a mode file)."""
        recover = getattr(self.source, "recovery", None)
        if recover is not None:
            return recover(as_points(points), quantity)
        op = self.operator(points, quantity)
        zero = sp.csr_matrix(op.shape)
        n = op.shape[0]
        return FieldRecovery(
            op, zero, zero, lambda p: sp.csr_matrix((n, len(as_points(p)))), np.ones(n, bool)
        )

    def default_sensors(self):
        return self.source.default_sensors()

    def export_mesh(self) -> ExportMesh:
        if "export_mesh" not in self._cache:  # (the reducer asks for it every run)
            points, cells, shapes = self.source.export()
            self._cache["export_mesh"] = ExportMesh(
                np.asarray(points, float), tuple(cells), sp.csr_matrix(shapes)
            )
        return self._cache["export_mesh"]

    def effective_solver(self, Khat):
        """Diagonal K̂ (the modal equations are uncoupled): K̂⁻¹ = diag(1/K̂_ii)."""
        Khat = sp.csr_matrix(Khat)
        if abs(Khat - sp.diags(Khat.diagonal())).sum() == 0.0:
            return DiagonalBridgeSolver(Khat)
        return DenseBridgeSolver(Khat)

    def modes(self, n: int) -> Modes:
        """The first min(n, ndof) modes: unit vectors in modal coordinates."""
        n = min(int(n), self.ndof)
        return Modes(self.frequencies_hz[:n].copy(), np.eye(self.ndof)[:, :n])


def _count(frequencies: np.ndarray, spec) -> int:
    if spec.modes is not None:
        return int(spec.modes)
    return int(np.count_nonzero(frequencies <= spec.max_frequency))


def _parent_modes(parent, spec) -> Modes:
    if spec.modes is not None:
        if spec.modes > parent.ndof:
            raise ValueError(
                f"modes: {spec.modes} exceeds the {parent.ndof} DOFs of bridge {parent.name!r}"
            )
        return parent.modes(int(spec.modes))
    k = min(parent.ndof, 16)
    while True:
        modes = parent.modes(k)
        if modes.frequencies_hz[-1] > spec.max_frequency or k == parent.ndof:
            break
        k = min(parent.ndof, 2 * k)
    n = _count(modes.frequencies_hz, spec)
    if n < 1:
        raise ValueError(
            f"max_frequency: no mode at or below {spec.max_frequency:g} Hz (the first is "
            f"{modes.frequencies_hz[0]:.4g} Hz)"
        )
    return Modes(modes.frequencies_hz[:n], modes.shapes[:, :n])


def _ratios(spec, n: int) -> np.ndarray | None:
    if spec.damping is None:
        return None
    ratio = spec.damping.ratio
    if isinstance(ratio, tuple):
        if len(ratio) < n:
            raise ValueError(f"damping.ratio: {len(ratio)} ratios for {n} modes")
        return np.asarray(ratio[:n], float)
    return np.full(n, float(ratio))


def _matrices(omega: np.ndarray, c: np.ndarray):
    n = omega.size
    K = sp.csc_matrix(sp.diags(omega**2))
    M = sp.csc_matrix(sp.identity(n))
    C = sp.csc_matrix(sp.diags(c))
    return K, M, C


def build_modal(spec, parent=None) -> ModalBridge:
    """The modal bridge of a ``kind: modal`` spec (:mod:`vbi.input.modal`).

    Parameters
    ----------
    spec : ModalSpec
    parent : Bridge, optional
        The model of ``spec.of`` (built by the registry, with the case's sensors), when the
        modes are those of a vbi bridge.

    Raises
    ------
    ValueError
        If the mode file is unusable (:class:`~vbi.bridge.modefile.ModeFileError`), or more
        modes are asked for than exist.
    """
    if spec.of is not None:
        if parent is None:
            raise ValueError("a modal bridge of 'of' needs the parent's model")
        modes = _parent_modes(parent, spec)
        omega = modes.angular_frequencies
        ratios = _ratios(spec, omega.size)
        if ratios is None:  # the parent's damping projected on the modes
            c = np.einsum("in,in->n", modes.shapes, parent.C @ modes.shapes)
            ratios = np.divide(c, 2 * omega, out=np.zeros_like(c), where=omega > 0)
        else:
            c = 2 * ratios * omega
        K, M, C = _matrices(omega, c)
        name = spec.name or f"{parent.name}-{omega.size}-modes"
        return ModalBridge(
            name, modes.frequencies_hz, ratios, K, M, C, _Reduced(parent, modes.shapes)
        )
    mesh = read_mode_file(spec.file)
    axis = getattr(spec, "axis", None)
    if axis is None:
        mesh = mesh.in_bridge_axes()
    else:
        mesh = mesh.in_bridge_axes(axis.origin, axis.direction)
    freqs = np.asarray(spec.frequencies_hz, float)
    if freqs.size != mesh.n_modes:
        raise ValueError(
            f"{spec.file}: holds {mesh.n_modes} mode shapes (mode_1 … mode_{mesh.n_modes}) "
            f"but frequencies_hz lists {freqs.size}"
        )
    n = mesh.n_modes if spec.modes is None and spec.max_frequency is None else _count(freqs, spec)
    if not 1 <= n <= mesh.n_modes:
        what = f"modes: {n}" if spec.modes is not None else f"max_frequency keeps {n} modes"
        raise ValueError(f"{what}; {spec.file} holds {mesh.n_modes} (at least 1 needed)")
    mesh = mesh.truncated(n)
    if spec.modal_masses is not None:
        mesh = mesh.scaled(1.0 / np.sqrt(np.asarray(spec.modal_masses[:n], float)))
    omega = 2 * np.pi * freqs[:n]
    ratios = _ratios(spec, n)
    ratios = np.zeros(n) if ratios is None else ratios
    K, M, C = _matrices(omega, 2 * ratios * omega)
    name = spec.name or "modal"
    return ModalBridge(name, freqs[:n], ratios, K, M, C, _Mesh(mesh, spec.lane))


def modal_problems(spec, parent=None) -> list[tuple[tuple, str]]:
    """(key path, message) of what the model rejects in a valid modal spec (``parent``: the
    model of ``spec.of``, which the caller has checked)."""
    try:
        bridge = build_modal(spec, parent)
    except ValueError as exc:
        key = "file" if spec.file is not None else ("modes" if spec.modes else "max_frequency")
        message = str(exc)
        for prefix in ("modes: ", "max_frequency: "):
            if message.startswith(prefix):
                key, message = prefix[:-2], message[len(prefix) :]
        return [((key,), message)]
    if spec.file is not None:  # the lane must lie on the deck
        e = bridge.extent
        if not e.y_min - 1e-9 <= spec.lane <= e.y_max + 1e-9:
            return [
                (
                    ("lane",),
                    f"must lie on the deck, y in [{e.y_min:g}, {e.y_max:g}] m, got {spec.lane:g}",
                )
            ]
    return []


def mode_file_fields(bridge, points: np.ndarray, shapes: np.ndarray) -> dict[str, np.ndarray]:
    """The modal fields a mode file of ``bridge`` holds at its export points (n_points, 3)
    for modal shapes ``shapes`` (ndof × n): rotation (line meshes), moment and shear where
    the bridge offers them."""
    if isinstance(bridge, ModalBridge) and isinstance(bridge.source, _Mesh):
        nodal = bridge.source.modes.fields
        return {q: f @ shapes for q, f in nodal.items()}
    cells = bridge.export_mesh().cells
    line = all(kind == "line" for kind, _ in cells)
    out = {}
    for q in ("rotation", "moment", "shear"):
        if q in bridge.quantities and (q != "rotation" or line):
            out[q] = np.asarray(bridge.operator(points[:, :2], q) @ shapes)
    return out


def modal_damping(bridge, shapes: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """ζ_i = φ_iᵀ C φ_i / 2ω_i of mass-normalised shapes (ndof × n) of any bridge model
    (α/2ω_i + βω_i/2 for Rayleigh damping)."""
    c = np.einsum("in,in->n", shapes, bridge.C @ shapes)
    return np.divide(c, 2 * omega, out=np.zeros_like(c), where=omega > 0)


def export_modes(bridge, n: int, path) -> tuple[str, str]:
    """Write the lowest ``n`` modes of any bridge model as a mode file and its YAML.

    The mode file (format by suffix: ``.xdmf`` with its ``.h5``, ``.vtu``, …) holds the
    shapes on the model's export mesh (and rotation, moment and shear where the model offers
    them, :func:`mode_file_fields`); the YAML beside it (same stem, ``.yaml``) is a complete
    ``kind: modal`` bridge document naming the file, with the frequencies and damping ratios.
    Both are written atomically.

    Returns
    -------
    (mode file, YAML file) paths as str.
    """
    import os
    from pathlib import Path

    from vbi.bridge.modefile import write_mode_file

    path = Path(path)
    modes = bridge.modes(n)
    mesh = bridge.export_mesh()
    shapes = np.asarray(mesh.deflection @ modes.shapes)
    fields = mode_file_fields(bridge, mesh.points, modes.shapes)
    write_mode_file(path, mesh.points, mesh.cells, shapes, fields)
    ratios = modal_damping(bridge, modes.shapes, modes.angular_frequencies)
    yaml_path = path.with_suffix(".yaml")

    def floats(values) -> str:
        return "[" + ", ".join(repr(float(v)) for v in values) + "]"

    text = (
        f"# Modes of bridge {bridge.name!r} written by `vbi modes --export` (docs/modal.md).\n"
        f"name: {bridge.name}-modes\n"
        "kind: modal\n"
        f"description: the {modes.frequencies_hz.size} lowest modes of {bridge.name}\n"
        f"file: {path.name}\n"
        f"frequencies_hz: {floats(modes.frequencies_hz)}\n"
        f"damping: {{ratio: {floats(ratios)}}}\n"
    )
    tmp = yaml_path.with_name(f".{yaml_path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, yaml_path)
    return str(path), str(yaml_path)
