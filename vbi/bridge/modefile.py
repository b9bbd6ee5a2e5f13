"""Mode files: mode shapes on a line or surface mesh, read and written with meshio.

Layout (``docs/modal.md``): any format meshio reads and writes with point data (vbi writes and
tests XDMF and VTU); points (x, y, z) in m with x along the bridge and y lateral (positive
left); cells ``line`` (a bridge axis) or ``triangle`` / ``quad`` (a deck surface in plan); point
data, one array per mode i = 1 … N:

* ``mode_i`` — vertical displacement of mode i (up), mass-normalised (φᵀ M φ = 1, so per unit
  modal coordinate of √kg·m), or scaled to the modal masses given beside the file;
* ``rotation_i`` — dw/dx of mode i (line meshes only): then shapes between nodes are the
  Hermite cubics of beam elements, otherwise linear (line) / bilinear (quad) / linear (triangle);
* ``moment_i`` (N m, sagging positive), ``shear_i`` (N) — optional modal fields; only these
  make moments and shears at sensors available.

Frequencies, modal masses and damping are not point data (meshio keeps no field data in XDMF
or VTU): they are in the bridge's YAML beside the file (``frequencies_hz``, ``modal_masses``,
``damping``; :mod:`vbi.input.modal`).

:class:`MeshModes` interpolates the fields at points with the mesh's own elements.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vbi.bridge.element import shape_functions
from vbi.bridge.protocol import OffDeck
from vbi.errors import InputError
from vbi.limits import check_input_file

__all__ = ["FIELDS", "MeshModes", "ModeFileError", "read_mode_file", "write_mode_file"]

#: Optional modal fields of a mode file: quantity -> unit.
FIELDS = {"rotation": "rad", "moment": "N m", "shear": "N"}

_NAME = re.compile(r"^(mode|rotation|moment|shear)_(\d+)$")
_SURFACE = ("triangle", "quad")


class ModeFileError(ValueError):
    """A mode file that cannot be used; the message names the file and the field."""


@dataclass(frozen=True, eq=False)
class MeshModes:
    """Mode shapes and modal fields at the nodes of a line or surface mesh.

    Attributes
    ----------
    points : ndarray (n_nodes, 3)
        Node coordinates (m).
    cells : tuple of (str, ndarray)
        meshio cell blocks: all ``line``, or ``triangle`` and/or ``quad``.
    shapes : ndarray (n_nodes, n_modes)
        Vertical mode shapes (m per unit modal coordinate).
    fields : dict
        quantity (``rotation``, ``moment``, ``shear``) -> (n_nodes, n_modes).
    source : str
        The file (for messages).
    """

    points: np.ndarray
    cells: tuple[tuple[str, np.ndarray], ...]
    shapes: np.ndarray
    fields: dict[str, np.ndarray]
    source: str = "<modes>"
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_modes(self) -> int:
        return self.shapes.shape[1]

    @property
    def is_line(self) -> bool:
        return all(kind == "line" for kind, _ in self.cells)

    @property
    def hermite(self) -> bool:
        """Line mesh with nodal slopes: beam-element (Hermite) interpolation."""
        return self.is_line and "rotation" in self.fields

    @property
    def quantities(self) -> dict[str, str]:
        """quantity -> unit offered at sensors (rotation is derived on line meshes)."""
        out = {"deflection": "m"}
        if self.is_line:
            out["rotation"] = "rad"
        out.update({q: FIELDS[q] for q in ("moment", "shear") if q in self.fields})
        return out

    def in_bridge_axes(self, origin=(0.0, 0.0), direction=(1.0, 0.0)) -> MeshModes:
        """The mesh in bridge coordinates: x along ``direction`` from the deck's first point,
        y to the left of the axis through ``origin`` (m); fields unchanged (vertical)."""
        d = np.asarray(direction, float)
        d = d / np.hypot(*d)
        rel = self.points[:, :2] - np.asarray(origin, float)
        x = rel @ d
        y = rel @ np.array([-d[1], d[0]])
        points = np.column_stack([x - x.min(), y, self.points[:, 2]])
        return MeshModes(points, self.cells, self.shapes, self.fields, self.source)

    def truncated(self, n: int) -> MeshModes:
        """The first ``n`` modes."""
        return MeshModes(
            self.points,
            self.cells,
            self.shapes[:, :n],
            {q: f[:, :n] for q, f in self.fields.items()},
            self.source,
        )

    def scaled(self, factors: np.ndarray) -> MeshModes:
        """Every field of mode i multiplied by ``factors[i]``."""
        f = np.asarray(factors, float)[None, :]
        return MeshModes(
            self.points,
            self.cells,
            self.shapes * f,
            {q: v * f for q, v in self.fields.items()},
            self.source,
        )

    # ------------------------------------------------------------------ geometry

    @property
    def extent(self) -> tuple[float, float, float, float]:
        x, y = self.points[:, 0], self.points[:, 1]
        return float(x.min()), float(x.max()), float(y.min()), float(y.max())

    def _segments(self):
        if "segments" not in self._cache:
            conn = np.concatenate([c for _, c in self.cells])
            x = self.points[:, 0]
            left = np.where(x[conn[:, 0]] <= x[conn[:, 1]], conn[:, 0], conn[:, 1])
            right = np.where(x[conn[:, 0]] <= x[conn[:, 1]], conn[:, 1], conn[:, 0])
            order = np.argsort(x[left], kind="stable")
            left, right = left[order], right[order]
            if (x[right] - x[left] <= 0).any() or (x[left[1:]] < x[right[:-1]] - 1e-9).any():
                raise ModeFileError(
                    f"{self.source}: the line cells must form one chain along x "
                    "(no zero-length or overlapping segments)"
                )
            self._cache["segments"] = (left, right, x[left], x[right])
        return self._cache["segments"]

    def _locate_line(self, x: np.ndarray):
        left, right, x0, x1 = self._segments()
        tol = 1e-9 * max(1.0, x1[-1] - x0[0])
        s = np.clip(np.searchsorted(x0, x, side="right") - 1, 0, left.size - 1)
        h = x1[s] - x0[s]
        xi = (x - x0[s]) / h
        bad = (xi < -tol / h) | (xi > 1 + tol / h) | ~np.isfinite(x)
        if bad.any():
            raise ValueError(
                f"points leave the mesh of {self.source} (x in [{x0[0]:g}, {x1[-1]:g}] m, "
                f"with gaps between segments): x = {x[bad][:5].tolist()}"
            )
        return left[s], right[s], np.clip(xi, 0.0, 1.0), h

    def _surface_cells(self):
        if "surface" not in self._cache:
            blocks = [(k, c) for k, c in self.cells if k in _SURFACE]
            self._cache["surface"] = blocks
        return self._cache["surface"]

    def _locate_surface(self, p: np.ndarray):
        """Per point: (node indices (n, 4), weights (n, 4), d weights/dx (n, 4)); triangles
        pad the fourth node with weight 0."""
        n = p.shape[0]
        nodes = np.zeros((n, 4), np.intp)
        w = np.zeros((n, 4))
        dwx = np.zeros((n, 4))
        found = np.zeros(n, bool)
        xy = self.points[:, :2]
        span = max(np.ptp(xy[:, 0]), np.ptp(xy[:, 1]), 1.0)
        tol = 1e-9 * span
        for kind, conn in self._surface_cells():
            corners = xy[conn]  # (c, k, 2)
            lo, hi = corners.min(axis=1) - tol, corners.max(axis=1) + tol
            for start in range(0, n, 2048):
                idx = np.arange(start, min(n, start + 2048))
                idx = idx[~found[idx]]
                if not idx.size:
                    continue
                q = p[idx]
                inside = (
                    (q[:, None, 0] >= lo[None, :, 0])
                    & (q[:, None, 0] <= hi[None, :, 0])
                    & (q[:, None, 1] >= lo[None, :, 1])
                    & (q[:, None, 1] <= hi[None, :, 1])
                )
                pi, ci = np.nonzero(inside)
                if not pi.size:
                    continue
                local = _triangle if kind == "triangle" else _quad
                ok, weights, dweights = local(corners[ci], q[pi], tol / span)
                pi, ci, weights, dweights = pi[ok], ci[ok], weights[ok], dweights[ok]
                first = np.unique(pi, return_index=True)[1]
                pi, ci = pi[first], ci[first]
                target = idx[pi]
                k = conn.shape[1]
                nodes[target, :k] = conn[ci]
                w[target, :k] = weights[first]
                dwx[target, :k] = dweights[first]
                found[target] = True
        if not found.all():
            raise OffDeck(
                f"points leave the mesh of {self.source}: (x, y) = "
                f"{np.round(p[~found][:3], 6).tolist()} m lie on no triangle or quad"
            )
        return nodes, w, dwx

    # ------------------------------------------------------------------ interpolation

    def interpolate(self, points: np.ndarray, quantity: str = "deflection"):
        """(values, slopes): the field at points (n, n_modes) and, for ``deflection``, its
        derivative along x (1/m times the field's unit); slopes is None for other fields.

        Raises
        ------
        ValueError
            If a point lies on no element of the mesh, or the mesh lacks the field.
        """
        points = np.asarray(points, float).reshape(-1, 2)
        nodal = self.shapes if quantity == "deflection" else self.fields.get(quantity)
        if self.is_line:
            i0, i1, xi, h = self._locate_line(points[:, 0])
            if quantity == "rotation" and "rotation" not in self.fields:
                d = (self.shapes[i1] - self.shapes[i0]) / h[:, None]
                return d, None
            if nodal is None:
                raise ValueError(f"{self.source} has no {quantity}_i fields")
            if quantity in ("deflection", "rotation") and self.hermite:
                th = self.fields["rotation"]
                deriv = 0 if quantity == "deflection" else 1
                out = []
                for d in (deriv, deriv + 1):
                    N = shape_functions(xi, h, d)
                    out.append(
                        N[:, 0:1] * self.shapes[i0]
                        + N[:, 1:2] * th[i0]
                        + N[:, 2:3] * self.shapes[i1]
                        + N[:, 3:4] * th[i1]
                    )
                return out[0], (out[1] if quantity == "deflection" else None)
            values = (1 - xi)[:, None] * nodal[i0] + xi[:, None] * nodal[i1]
            slopes = (nodal[i1] - nodal[i0]) / h[:, None] if quantity == "deflection" else None
            return values, slopes
        if nodal is None:
            raise ValueError(f"{self.source} has no {quantity}_i fields")
        nodes, w, dwx = self._locate_surface(points)
        values = np.einsum("pk,pkn->pn", w, nodal[nodes])
        slopes = np.einsum("pk,pkn->pn", dwx, nodal[nodes]) if quantity == "deflection" else None
        return values, slopes


def _triangle(c: np.ndarray, q: np.ndarray, tol: float):
    """Barycentric weights of points q (m, 2) in triangles c (m, 3, 2) and their x-derivative."""
    a, b, d = c[:, 0], c[:, 1], c[:, 2]
    det = (b[:, 0] - a[:, 0]) * (d[:, 1] - a[:, 1]) - (d[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    det = np.where(det == 0, np.nan, det)
    l1 = (q[:, 0] - a[:, 0]) * (d[:, 1] - a[:, 1]) - (d[:, 0] - a[:, 0]) * (q[:, 1] - a[:, 1])
    l2 = (b[:, 0] - a[:, 0]) * (q[:, 1] - a[:, 1]) - (q[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    l1, l2 = l1 / det, l2 / det
    w = np.stack([1 - l1 - l2, l1, l2], axis=1)
    dl1 = (d[:, 1] - a[:, 1]) / det
    dl2 = -(b[:, 1] - a[:, 1]) / det
    dw = np.stack([-dl1 - dl2, dl1, dl2], axis=1)
    ok = np.isfinite(w).all(axis=1) & (w >= -1e-9).all(axis=1)
    return ok, np.nan_to_num(w), np.nan_to_num(dw)


def _quad(c: np.ndarray, q: np.ndarray, tol: float):
    """Bilinear weights of points q in quads c (m, 4, 2) (counter-clockwise corners), by
    Newton on the isoparametric map, and their x-derivative."""
    r = np.full(q.shape[0], 0.5)
    s = np.full(q.shape[0], 0.5)
    for _ in range(20):
        N, dNr, dNs = _bilinear(r, s)
        x = np.einsum("mk,mkd->md", N, c)
        jr = np.einsum("mk,mkd->md", dNr, c)
        js = np.einsum("mk,mkd->md", dNs, c)
        det = jr[:, 0] * js[:, 1] - js[:, 0] * jr[:, 1]
        det = np.where(det == 0, np.nan, det)
        e = q - x
        dr = (e[:, 0] * js[:, 1] - js[:, 0] * e[:, 1]) / det
        ds = (jr[:, 0] * e[:, 1] - e[:, 0] * jr[:, 1]) / det
        r, s = r + dr, s + ds
        if np.nanmax(np.abs(np.concatenate([dr, ds, [0.0]]))) < 1e-13:
            break
    N, dNr, dNs = _bilinear(r, s)
    jr = np.einsum("mk,mkd->md", dNr, c)
    js = np.einsum("mk,mkd->md", dNs, c)
    det = jr[:, 0] * js[:, 1] - js[:, 0] * jr[:, 1]
    # dN/dx = (dN/dr · ∂r/∂x + dN/ds · ∂s/∂x); ∂r/∂x = js_y / det, ∂s/∂x = −jr_y / det
    dNx = dNr * (js[:, 1] / det)[:, None] - dNs * (jr[:, 1] / det)[:, None]
    eps = 1e-9
    ok = np.isfinite(r) & np.isfinite(s) & (r >= -eps) & (r <= 1 + eps)
    ok &= (s >= -eps) & (s <= 1 + eps)
    return ok, np.nan_to_num(N), np.nan_to_num(dNx)


def _bilinear(r: np.ndarray, s: np.ndarray):
    N = np.stack([(1 - r) * (1 - s), r * (1 - s), r * s, (1 - r) * s], axis=1)
    dNr = np.stack([-(1 - s), 1 - s, s, -s], axis=1)
    dNs = np.stack([-(1 - r), -r, r, 1 - r], axis=1)
    return N, dNr, dNs


# --------------------------------------------------------------------------- files


def read_mode_file(path: str | Path) -> MeshModes:
    """Read a mode file (any format meshio reads) and check it.

    Raises
    ------
    ModeFileError
        One line naming the file and the field: unreadable file, no line/triangle/quad
        cells, no ``mode_i`` fields, modes not numbered 1 … N, non-finite values, a field of
        the wrong shape.
    """
    import meshio

    path = Path(path)
    src = str(path)
    try:
        check_input_file(path, "mode file")
    except InputError as exc:
        raise ModeFileError(str(exc.problems[0])) from None
    try:
        mesh = meshio.read(path)
    except Exception as exc:  # meshio raises many types; the message is what matters
        raise ModeFileError(f"{src}: cannot be read as a mesh ({exc})") from None
    points = np.asarray(mesh.points, float)
    if points.ndim != 2 or points.shape[0] < 2:
        raise ModeFileError(f"{src}: the mesh has no points")
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    if not np.isfinite(points).all():
        raise ModeFileError(f"{src}: points: non-finite coordinates")
    kinds = {c.type for c in mesh.cells}
    usable = [(c.type, np.asarray(c.data, np.intp)) for c in mesh.cells]
    if "line" in kinds and kinds & set(_SURFACE):
        usable = [(k, c) for k, c in usable if k in _SURFACE]
    usable = [(k, c) for k, c in usable if k in ("line", *_SURFACE)]
    if not usable:
        raise ModeFileError(
            f"{src}: cells: expected line, triangle or quad cells, got {sorted(kinds) or 'none'}"
        )
    found: dict[str, dict[int, np.ndarray]] = {}
    for name, data in mesh.point_data.items():
        m = _NAME.match(name)
        if m is None:
            continue
        data = np.asarray(data, float)
        if data.ndim == 2 and data.shape[1] == 1:
            data = data[:, 0]
        if data.shape != (points.shape[0],):
            raise ModeFileError(
                f"{src}: field {name}: expected one value per point ({points.shape[0]}), "
                f"got shape {data.shape}"
            )
        bad = ~np.isfinite(data)
        if bad.any():
            raise ModeFileError(
                f"{src}: field {name}: non-finite values at {int(bad.sum())} point(s)"
            )
        found.setdefault(m.group(1), {})[int(m.group(2))] = data
    modes = found.get("mode", {})
    if not modes:
        raise ModeFileError(
            f"{src}: no mode shapes: expected point data mode_1, mode_2, … (vertical "
            f"displacement per mode); found {sorted(mesh.point_data) or 'no point data'}"
        )
    n = len(modes)
    if sorted(modes) != list(range(1, n + 1)):
        raise ModeFileError(
            f"{src}: fields mode_i: expected mode_1 … mode_{n} without gaps, got "
            f"{[f'mode_{i}' for i in sorted(modes)]}"
        )
    fields = {}
    for q in FIELDS:
        given = found.get(q, {})
        if given and sorted(given) != list(range(1, n + 1)):
            raise ModeFileError(
                f"{src}: fields {q}_i: expected one per mode ({q}_1 … {q}_{n}), got {len(given)}"
            )
        if given:
            fields[q] = np.column_stack([given[i] for i in range(1, n + 1)])
    shapes = np.column_stack([modes[i] for i in range(1, n + 1)])
    zero = np.flatnonzero(np.abs(shapes).max(axis=0) == 0)
    if zero.size:
        raise ModeFileError(f"{src}: field mode_{zero[0] + 1}: the shape is zero everywhere")
    out = MeshModes(points, tuple(usable), shapes, fields, src)
    if out.is_line:
        out._segments()  # the chain check
    return out


def write_mode_file(
    path: str | Path,
    points: np.ndarray,
    cells,
    shapes: np.ndarray,
    fields: dict[str, np.ndarray] | None = None,
) -> None:
    """Write mode shapes (n_points, n_modes) and modal fields in the layout above, atomically
    (a temporary name in the same directory, then renamed; XDMF's HDF5 file beside it).

    The format follows the suffix (``.xdmf``, ``.vtu``, anything meshio writes).
    """
    import os
    import tempfile

    import meshio

    path = Path(path)
    data = {}
    shapes = np.asarray(shapes, float)
    for i in range(shapes.shape[1]):
        data[f"mode_{i + 1}"] = shapes[:, i]
    for q, f in (fields or {}).items():
        for i in range(f.shape[1]):
            data[f"{q}_{i + 1}"] = np.asarray(f[:, i], float)
    mesh = meshio.Mesh(np.asarray(points, float), [(k, np.asarray(c)) for k, c in cells], data)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would make the file private
    try:
        if path.suffix == ".xdmf":
            # the heavy data go to <name>.h5, referred to by name from the XDMF file
            meshio.xdmf.write(tmp, mesh, data_format="HDF")
            h5_tmp, h5 = tmp.with_suffix(".h5"), path.with_suffix(".h5")
            text = tmp.read_text().replace(h5_tmp.name, h5.name)
            tmp.write_text(text)
            os.replace(h5_tmp, h5)
        else:
            meshio.write(tmp, mesh)
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, tmp.with_suffix(".h5")):
            if leftover.exists() and leftover != path:
                leftover.unlink()
