"""Internal forces of the beam from element end forces (what general FE codes report).

For element e with DOFs u_e = (w1, θ1, w2, θ2) the end forces that its nodes exert on it are

    f_e = K_e u_e + C_e u̇_e + M_e ü_e − Σ_k N(ξ_k)ᵀ F_k,

C_e = α M_e + β K_e (the Rayleigh damping of the element; support springs and their dashpots
are external to the elements), F_k the upward point forces inside the element (the wheels,
F = −λ with λ the contact force in compression) and N their Hermite rows. With
a = x − x1 ≥ 0 the distance of the point x from the element's left node, equilibrium of the
free body [x1, x] gives (bending moment sagging positive, shear V = dM/dx)

    M(x) = −f[1] + a f[0] + Σ_{x1 ≤ x_k ≤ x} F_k (x − x_k) + ∫_0^a q(s) (a − s) ds,
    V(x) =  f[0]          + Σ_{x1 ≤ x_k ≤ x} F_k         + ∫_0^a q(s) ds,

q = −m (ü + α u̇) the distributed inertia and mass-proportional damping load along the element
(the Hermite field; the integrals by 3-point Gauss–Legendre, exact for these quartics). Every
term is linear in (u, u̇, ü) and in the forces F_k at prescribed positions, so a quantity at a
point is ``R_u u + R_v u̇ + R_a ü + G(x_k) F`` (:class:`~vbi.bridge.protocol.FieldRecovery`).

Under static point loads the nodal displacements of Hermite elements are exact, so moment and
shear are exact (to round-off) at every point for any mesh. Conventions at a point load: a
point at an interior node belongs to the element on its right (as for the contact rows), and
a force exactly at the point counts as lying to its left, so the shear reported there is the
value just to the **right** of the point, V(x⁺) — except at x = L, where it is V(L⁻). Moments
are continuous and do not depend on the convention.

A support reaction (N, positive up: the force the support exerts on the beam) at a support
node is Σ f_e[w of that node] over the (one or two) elements meeting there; for an elastic
support it is the spring's force plus that of its dashpot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from vbi.bridge.element import mass_matrices, shape_functions, stiffness_matrices
from vbi.bridge.protocol import FieldRecovery, as_points

if TYPE_CHECKING:
    from vbi.bridge.model import Bridge

__all__ = ["RECOVERED", "beam_recovery"]

#: Quantities recovered from end forces: quantity -> unit.
RECOVERED = {"moment": "N m", "shear": "N", "reaction": "N", "curvature": "1/m"}

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(3)


def _rows(values: np.ndarray, dofs: np.ndarray, ndof: int) -> sp.csr_matrix:
    """csr (n, ndof) from per-row weights (n, k) on DOFs (n, k); restrained DOFs (< 0) dropped."""
    n, k = dofs.shape
    keep = dofs >= 0
    rows = np.broadcast_to(np.arange(n)[:, None], (n, k))
    m = sp.csr_matrix((values[keep], (rows[keep], dofs[keep])), shape=(n, ndof))
    m.sum_duplicates()
    m.eliminate_zeros()
    return m


def _mass_integrals(a: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(∫_0^a N(s)(a − s) ds, ∫_0^a N(s) ds) per point, each (n, 4) (m², m / m³ ...)."""
    s = 0.5 * a[:, None] * (_GAUSS_X[None, :] + 1.0)  # (n, 3)
    wq = 0.5 * a[:, None] * _GAUSS_W[None, :]
    hh = np.repeat(h, s.shape[1])
    N = shape_functions((s / h[:, None]).ravel(), hh, 0).reshape(*s.shape, 4)
    moment = np.einsum("ng,ngk->nk", wq * (a[:, None] - s), N)
    shear = np.einsum("ng,ngk->nk", wq, N)
    return moment, shear


def beam_recovery(bridge: Bridge, x: np.ndarray, quantity: str) -> FieldRecovery:
    """End-force recovery of ``quantity`` at positions ``x`` (m) of the beam.

    Parameters
    ----------
    bridge : vbi.bridge.model.Bridge
    x : ndarray (n,)
        Positions (m); for ``reaction`` support positions (others are not defined).
    quantity : {"moment", "shear", "reaction", "curvature"}
        Bending moment (N m, sagging), shear (N), support reaction (N, up) or curvature
        M/EI (1/m, sagging) from the recovered moment.
    """
    if quantity == "reaction":
        return _reaction(bridge, x)
    n = x.size
    e, xi, h = bridge._locate(x)
    a = xi * h
    K_e = stiffness_matrices(bridge.element_EI[e], h)
    M_e = mass_matrices(bridge.element_mass_per_length[e], h)
    alpha, beta = bridge.rayleigh
    m = bridge.element_mass_per_length[e]
    if quantity in ("moment", "curvature"):
        end = -K_e[:, 1, :] + a[:, None] * K_e[:, 0, :]
        end_m = -M_e[:, 1, :] + a[:, None] * M_e[:, 0, :]
        dist = _mass_integrals(a, h)[0]
    elif quantity == "shear":
        end, end_m = K_e[:, 0, :], M_e[:, 0, :]
        dist = _mass_integrals(a, h)[1]
    else:
        raise ValueError(f"quantity must be one of {sorted(RECOVERED)}, got {quantity!r}")
    inertia = end_m - m[:, None] * dist  # the weights of ü (and of α u̇)
    scale = np.ones(n)
    if quantity == "curvature":
        scale = 1.0 / bridge.element_EI[e]
    dofs = bridge._element_dofs[e]
    R_u = _rows(scale[:, None] * end, dofs, bridge.ndof)
    R_v = _rows(scale[:, None] * (beta * end + alpha * inertia), dofs, bridge.ndof)
    R_a = _rows(scale[:, None] * inertia, dofs, bridge.ndof)
    at_end = np.isclose(x, bridge.length, rtol=0.0, atol=1e-12 * bridge.length)
    point_x = np.asarray(x, float)

    def loads(points: np.ndarray) -> sp.csr_matrix:
        xk, on, ek, Nk = _wheels(bridge, points)
        ii, kk = _pairs(bridge, points, e, ek, on)
        if quantity == "shear":
            consistent = -Nk[kk, 0]
            direct = ((xk[kk] < point_x[ii]) | ((xk[kk] == point_x[ii]) & ~at_end[ii])).astype(
                float
            )
        else:
            consistent = Nk[kk, 1] - a[ii] * Nk[kk, 0]
            direct = np.maximum(point_x[ii] - xk[kk], 0.0)
        values = (consistent + direct) * scale[ii]
        return sp.coo_matrix((values, (ii, kk)), shape=(n, xk.size))

    return FieldRecovery(R_u, R_v, R_a, loads, np.ones(n, bool))


def _pairs(bridge: Bridge, points, e: np.ndarray, ek: np.ndarray, on: np.ndarray):
    """(point i, force k) index pairs of the points in elements ``e`` and the forces on the
    deck in elements ``ek``, kept for the last ``points`` (shared by quantities)."""
    memo = bridge._cache.get("pair_memo")
    key = e.tobytes()
    if memo is None or memo[0] is not points:
        memo = (points, {})
        bridge._cache["pair_memo"] = memo
    if key not in memo[1]:
        order = np.argsort(e, kind="stable")
        lo = np.searchsorted(e[order], ek, side="left")
        hi = np.searchsorted(e[order], ek, side="right")
        counts = np.where(on, hi - lo, 0)
        kk = np.repeat(np.arange(ek.size), counts)
        start = np.repeat(lo - np.cumsum(counts) + counts, counts)
        memo[1][key] = (order[start + np.arange(kk.size)], kk)
    return memo[1][key]


def _wheels(bridge: Bridge, points) -> tuple[np.ndarray, ...]:
    """(x, on the deck, element, Hermite rows (k, 4)) of load points; the last call's result
    is kept, so that the recoveries of several quantities locate a run's wheels once."""
    memo = bridge._cache.get("wheel_memo")
    if memo is not None and memo[0] is points:
        return memo[1]
    xk = as_points(points)[:, 0]
    length = bridge.length
    on = (xk >= 0.0) & (xk <= length)
    ek, xik, hk = bridge._locate(np.clip(xk, 0.0, length))
    out = (xk, on, ek, shape_functions(xik, hk, 0))
    bridge._cache["wheel_memo"] = (points, out)  # holds ``points``: its id is not reused
    return out


def _reaction(bridge: Bridge, x: np.ndarray) -> FieldRecovery:
    n, ndof, length = x.size, bridge.ndof, bridge.length
    tol = 1e-9 * length
    node = np.argmin(np.abs(bridge.node_x[None, :] - x[:, None]), axis=1)
    support = np.min(np.abs(np.asarray(bridge.support_x)[None, :] - x[:, None]), axis=1) <= tol
    defined = support & (np.abs(bridge.node_x[node] - x) <= tol)
    ne = bridge.n_elements
    h_all = bridge.element_length
    K_all = stiffness_matrices(bridge.element_EI, h_all)
    M_all = mass_matrices(bridge.element_mass_per_length, h_all)
    alpha, beta = bridge.rayleigh
    # for every point: the left element's row 2 and the right element's row 0
    vals_k, vals_m, dofs = [], [], []
    for side, row in ((-1, 2), (0, 0)):
        el = node + side
        ok = defined & (el >= 0) & (el < ne)
        elc = np.clip(el, 0, ne - 1)
        vals_k.append(np.where(ok[:, None], K_all[elc, row, :], 0.0))
        vals_m.append(np.where(ok[:, None], M_all[elc, row, :], 0.0))
        dofs.append(np.where(ok[:, None], bridge._element_dofs[elc], -1))
    vk, vm, d = np.hstack(vals_k), np.hstack(vals_m), np.hstack(dofs)
    R_u = _rows(vk, d, ndof)
    R_v = _rows(beta * vk + alpha * vm, d, ndof)
    R_a = _rows(vm, d, ndof)
    node_of = np.where(defined, node, -1)

    def loads(points: np.ndarray) -> sp.csr_matrix:
        xk, on, ek, Nk = _wheels(bridge, points)
        rows, cols, vals = [], [], []
        for i in np.flatnonzero(defined):
            j = node_of[i]
            left = on & (ek == j - 1)
            right = on & (ek == j)
            for mask, c in ((left, 2), (right, 0)):
                k = np.flatnonzero(mask)
                rows.append(np.full(k.size, i))
                cols.append(k)
                vals.append(-Nk[k, c])
        if rows:
            r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        else:
            r = c = np.zeros(0, int)
            v = np.zeros(0)
        return sp.coo_matrix((v, (r, c)), shape=(n, xk.size))

    return FieldRecovery(R_u, R_v, R_a, loads, defined)
