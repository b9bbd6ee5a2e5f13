"""Mode types of a deck: bending (symmetric across the deck) or torsion (antisymmetric).

A deck's mode shape is read at its export mesh's points and at their mirror images about the
deck's centre line y_c = (y_min + y_max)/2; the correlation
c = Σ w(x, y) w(x, 2y_c − y) / Σ w² is +1 for a mode symmetric across the deck (bending, or
bending across a plate), −1 for an antisymmetric one (torsion). A mode with |c| < 0.9 (an
unsymmetric deck) is ``mixed``. Longitudinal and transverse half-wave counts are the sign
changes of w along the centre line (a line off it for torsion) and across the deck.
"""

from __future__ import annotations

import numpy as np

from vbi.bridge.protocol import as_points

__all__ = ["mode_types"]


def _half_waves(values: np.ndarray) -> int:
    v = values[np.abs(values) > 1e-3 * np.abs(values).max()]
    return int(np.count_nonzero(np.diff(np.sign(v)) != 0)) + 1 if v.size else 0


def mode_types(bridge, shapes: np.ndarray) -> list[str] | None:
    """One label per mode (columns of ``shapes``, ndof × n) — ``bending m,n``, ``torsion
    m,n`` or ``mixed m,n`` with m the half-waves along the deck and n across it (where a line
    off the axis deflects most) — or None for a line model (a beam)."""
    e = bridge.extent
    if not e.y_max > e.y_min:
        return None
    points = np.asarray(bridge.export_mesh().points)[:, :2]
    mirror = points.copy()
    mirror[:, 1] = (e.y_min + e.y_max) - mirror[:, 1]
    W = np.asarray(bridge.operator(points, "deflection") @ shapes)
    Wm = np.asarray(bridge.operator(mirror, "deflection") @ shapes)
    corr = np.einsum("pn,pn->n", W, Wm) / np.maximum(np.einsum("pn,pn->n", W, W), 1e-300)
    x = np.linspace(e.x_min, e.x_max, 201)
    yc = 0.5 * (e.y_min + e.y_max)
    edge = yc + 0.3 * (e.y_max - e.y_min)  # off the axis, inside any supported side
    along = np.asarray(
        bridge.operator(as_points(np.column_stack([x, np.full_like(x, yc)])), "deflection") @ shapes
    )
    along_edge = np.asarray(
        bridge.operator(np.column_stack([x, np.full_like(x, edge)]), "deflection") @ shapes
    )
    y = np.linspace(e.y_min, e.y_max, 101)
    labels = []
    for j, c in enumerate(corr):
        kind = "bending" if c > 0.9 else ("torsion" if c < -0.9 else "mixed")
        line = along[:, j] if kind == "bending" else along_edge[:, j]
        peak = x[np.argmax(np.abs(along_edge[:, j]))]
        across = bridge.operator(np.column_stack([np.full_like(y, peak), y]), "deflection")
        n = _half_waves(np.asarray(across @ shapes[:, j]).ravel())
        labels.append(f"{kind} {_half_waves(line)},{n}")
    return labels
