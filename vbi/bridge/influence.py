"""Exact static influence lines of a bridge field at a point, through the bridge protocol.

The influence line of a field R at a point for a unit **downward** force at position a:
the static displacements under the force, u = K⁻¹ N(a)ᵀ (−1), read by the field's recovery,
plus its load part: IL(a) = −(N(a) · K⁻¹ R_uᵀ + G(a)). For the beam both parts are exact (nodal
displacements of Hermite elements are exact under point loads, and the moment, shear and
reaction come from element end forces), so an axle group's static response Σ P_k IL(a_k) is
the closed form to round-off on any mesh.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from vbi.bridge.protocol import as_points, recovery_of

__all__ = ["influence_line"]


def influence_line(bridge, at, quantity: str, positions) -> np.ndarray:
    """The influence line of ``quantity`` at point ``at`` for unit downward forces.

    Parameters
    ----------
    bridge : vbi.bridge.protocol.Bridge
        The model (a beam should have a node at ``at``: build it with ``sensors=[at]``).
    at : float or (x, y)
        The point of the field (m).
    quantity : str
        A field of ``bridge.quantities`` (deflection m, moment N m, shear N, reaction N).
    positions : array_like (k,) or (k, 2)
        Load positions on the deck (m).

    Returns
    -------
    ndarray (k,)
        The field per newton of downward force at each position (m/N, N m/N, N/N).

    Raises
    ------
    ValueError
        If the quantity is not offered, not defined at ``at`` (a reaction off a support), or a
        position is off the deck.
    """
    if quantity not in bridge.quantities:
        raise ValueError(f"quantity must be one of {sorted(bridge.quantities)}, got {quantity!r}")
    point = as_points(np.atleast_1d(np.asarray(at, float)))[:1]
    rec = recovery_of(bridge, point, quantity)
    if not rec.defined[0]:
        raise ValueError(f"{quantity} is not defined at x = {point[0, 0]:g} m (not a support)")
    pts = as_points(positions)
    rows = bridge.contact_rows(pts)
    influence = spla.splu(bridge.K.tocsc()).solve(np.asarray(rec.displacement.T.todense()))[:, 0]
    line = (rows.w * influence[rows.dofs]).sum(axis=1)
    line += np.asarray(rec.loads(pts).todense())[0]
    return -line
