"""The bridge's part of a Lagrange step on a banded bridge, as two compiled kernels.

On a large mesh the step of :func:`vbi.coupling.lagrange._march_loop` is dominated by work
over all n bridge DOFs: the prediction load f = P [u, u̇, ü] (a sparse product), its banded
solve q̄ = K̂⁻¹ f, the correction K̂⁻¹ Nᵀλ and the new velocity and acceleration. Each is a
numpy or LAPACK call whose fixed cost, at a half-bandwidth of 3, exceeds its arithmetic
(``dpbtrs`` alone is 47 µs at 2,000 DOFs). Here they are two loops over the DOFs:

* :func:`predict`: f = P x (CSR) minus an optional known load, then Uᵀ y = f and U q̄ = y
  with the banded Cholesky factor U of K̂ (K̂ = UᵀU, LAPACK's upper band storage);
* :func:`correct`: r = K̂⁻¹ Σ_i N_iᵀ λ_i by the same substitutions (the forward pass from
  the first loaded DOF: the right-hand side is zero before it), u₁ = q̄ − r, then
  [u̇₁, ü₁] = A [u₀, u̇₀, ü₀, u₁] with the scheme's (2, 4) update A, over the whole state row
  (bridge and vehicles).

Both are the textbook substitutions (Golub & Van Loan, *Matrix Computations*, 4th ed.,
§4.3.5): the same operations as ``dpbtrs`` up to the order of summation, so results agree
with the LAPACK path to round-off (``tests/test_banded_step.py``). They are compiled by numba
where it is installed (:mod:`vbi.jit`); elsewhere the step takes its numpy path.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from vbi import jit
from vbi.bridge import lanes

__all__ = [
    "contact_matrices",
    "correct",
    "march_chunk",
    "predict",
    "prediction_bands",
    "predictor_load",
]


def prediction_bands(P_b) -> tuple[np.ndarray, int]:
    """The prediction blocks [P0, P1, P2] (each (nb, nb), banded) row by row: D (nb, 3,
    2 kp + 1) with ``D[i, b, o] = P_b[b][i, i + o - kp]`` (zero outside the matrix), and kp."""
    nb = P_b[0].shape[0]
    coos = [sp.coo_matrix(P) for P in P_b]
    kp = max([int(abs(c.col - c.row).max()) if c.nnz else 0 for c in coos])
    D = np.zeros((nb, 3, 2 * kp + 1))
    for b, c in enumerate(coos):
        np.add.at(D, (c.row, b, c.col - c.row + kp), c.data)
    return D, kp


@jit.njit
def predictor_load(D, kp, state, out) -> None:
    """out ← P [q, q̇, q̈] (out (nb,)): the bridge's predictor load from the flat state row
    ``state`` (3 n,) by the diagonals ``D, kp`` of :func:`prediction_bands`."""
    nb = out.shape[0]
    n = state.shape[0] // 3
    inner = range(kp, nb - kp) if nb > 2 * kp else range(0)
    if kp == 3:  # the beam's band: three independent sums of seven, no bounds
        for i in inner:
            d = D[i]
            a = i - 3
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            for o in range(7):
                s0 += d[0, o] * state[a + o]
                s1 += d[1, o] * state[n + a + o]
                s2 += d[2, o] * state[2 * n + a + o]
            out[i] = s0 + s1 + s2
    else:
        for i in inner:
            d = D[i]
            a = i - kp
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            for o in range(2 * kp + 1):
                s0 += d[0, o] * state[a + o]
                s1 += d[1, o] * state[n + a + o]
                s2 += d[2, o] * state[2 * n + a + o]
            out[i] = s0 + s1 + s2
    for i in range(nb):  # the rows near the ends, where the band leaves the matrix
        if i >= kp and i < nb - kp:
            continue
        s = 0.0
        for b in range(3):
            for o in range(2 * kp + 1):
                c = i + o - kp
                if c >= 0 and c < nb:
                    s += D[i, b, o] * state[b * n + c]
        out[i] = s


@jit.njit
def predict(D, kp, state, known, solver, out) -> None:
    """out ← K̂⁻¹ (P [q, q̇, q̈] − known): the bridge's prediction q̄ (out (nb,)).

    ``D, kp`` from :func:`prediction_bands`; ``state`` the previous step's flat state row
    (3 n,) = [q, q̇, q̈]; ``known`` (nb,) a load subtracted (the previous contact forces of
    a generalised-α scheme) or of size 0; ``solver`` the arrays of the partitioned factor
    of K̂_b (:meth:`vbi.bridge.lanes.Lanes.arrays`).
    """
    nb = out.shape[0]
    predictor_load(D, kp, state, out)
    if known.shape[0] == nb:
        for i in range(nb):
            out[i] -= known[i]
    lanes.solve(*solver, out)


@jit.njit
def correct(dofs, weights, held, solver, work, qbar, rows, j3, update, new) -> None:
    """The new state row from the prediction and the contact forces.

    ``dofs, weights`` (m,): Σ_i N_iᵀ λ_i as DOFs and weights; K̂_b⁻¹ Σ_i N_iᵀ λ_i from the
    rows of ``held`` (K̂_b⁻¹, (nb, nb)) at those DOFs where it is held (the contact matrices
    S_k come from the same K̂_b⁻¹, so the contact law holds to its round-off), else (``held``
    of size 0) by the partitioned solve ``solver`` (the arrays of
    :meth:`vbi.bridge.lanes.Lanes.arrays`); ``work`` (nb,) scratch; ``qbar`` (n,) the
    prediction (its vehicle part already corrected in ``new[0]``); ``rows`` (., n) the
    march's state rows, rows j3, j3 + 1, j3 + 2 the previous step's q, q̇, q̈; ``update``
    (2, 4); ``new`` (3, n) the step's q, q̇, q̈ (row 0's vehicle part given).
    """
    nb = work.shape[0]
    n = new.shape[1]
    for i in range(nb):
        work[i] = 0.0
    if held.shape[0] == nb:
        for p in range(dofs.shape[0]):
            w = weights[p]
            if w != 0.0:
                row = held[dofs[p]]
                for i in range(nb):
                    work[i] += w * row[i]
    else:
        loaded = False
        for p in range(dofs.shape[0]):
            work[dofs[p]] += weights[p]
            if weights[p] != 0.0:
                loaded = True
        if loaded:
            lanes.solve(*solver, work)
    for i in range(nb):
        new[0, i] = qbar[i] - work[i]
    a0, a1, a2, a3 = update[0, 0], update[0, 1], update[0, 2], update[0, 3]
    b0, b1, b2, b3 = update[1, 0], update[1, 1], update[1, 2], update[1, 3]
    for i in range(n):
        q0 = rows[j3, i]
        v0 = rows[j3 + 1, i]
        w0 = rows[j3 + 2, i]
        q1 = new[0, i]
        new[1, i] = a0 * q0 + a1 * v0 + a2 * w0 + a3 * q1
        new[2, i] = b0 * q0 + b1 * v0 + b2 * w0 + b3 * q1


@jit.njit
def march_chunk(
    j0, j1, state, forces, D, kp, solver, R_v, const_v, dofs, dofs3,
    coeff, width, keep, load_force, S_inv, mZgT, w, held, update, pred, work,
) -> None:  # fmt: skip
    """Steps j0 … j1 − 1 of a chunk in bilateral contact, each one Lagrange step.

    Row j of ``state`` (m + 1, 3, n) and ``forces`` (m + 1, n_w) is the chunk's step j − 1
    (row 0 its step before); step j fills row j + 1. Per step, as the Python loop of
    :func:`vbi.coupling.lagrange._march_loop` does: the vehicles' prediction
    ``R_v [q, q̇, q̈]_v + const_v[j]`` (its last n_w entries the vehicle rows of the contact
    system), the bridge's by :func:`predict`; the right-hand side of the contact system from
    the prediction and the state at the wheels' DOFs (``dofs`` (m, m4); ``dofs3`` the state row's
    indices of q, q̇, q̈ there; ``coeff`` (m, 4 m4) their coefficients, wheel i's entries
    i·width … of each block); a moving force's row replaced (``keep``, ``load_force``);
    λ = S⁻¹ rhs; the vehicles' q₁ = q̄ − λ (−Z Gᵀ)ᵀ; then :func:`correct`.
    """
    n = state.shape[2]
    nb = work.shape[0]
    n_w = forces.shape[1]
    m4 = dofs.shape[1]
    nv = n - nb
    nr = R_v.shape[0]
    rhs = np.empty(n_w)
    loads = np.empty(m4)
    for j in range(j0, j1):
        prev = state[j].reshape(-1)
        for r in range(nr):  # the vehicles' prediction and rows
            s = const_v[j, r]
            for b in range(3):
                base = b * n + nb
                for i in range(nv):
                    s += R_v[r, b * nv + i] * prev[base + i]
            pred[nb + r] = s
        predict(D, kp, prev, work[:0], solver, pred[:nb])
        for i in range(n_w):
            rhs[i] = pred[n + i]
        for c in range(m4):
            i = c // width
            rhs[i] += coeff[j, c] * pred[dofs[j, c]]
            rhs[i] += coeff[j, m4 + c] * prev[dofs3[j, c]]
            rhs[i] += coeff[j, 2 * m4 + c] * prev[dofs3[j, m4 + c]]
            rhs[i] += coeff[j, 3 * m4 + c] * prev[dofs3[j, 2 * m4 + c]]
        lam = forces[j + 1]
        for i in range(n_w):
            rhs[i] = rhs[i] * keep[i] + load_force[i]
        for i in range(n_w):
            s = 0.0
            for l in range(n_w):
                s += S_inv[j, i, l] * rhs[l]
            lam[i] = s
        new = state[j + 1]
        for v in range(nv):
            s = pred[nb + v]
            for i in range(n_w):
                s -= lam[i] * mZgT[i, v]
            new[0, nb + v] = s
        for c in range(m4):
            loads[c] = w[j, c] * lam[c // width]
        correct(dofs[j], loads, held, solver, work, pred, state.reshape(-1, n), 3 * j, update, new)


@jit.njit
def contact_matrices(held, dofs, bw, w, s_const, keep, eye_force, out) -> None:
    """The small contact matrices S_k = diag(1/D) + b_k K̂_b⁻¹ N_kᵀ + G K̂_v⁻¹ Gᵀ of a
    chunk's steps into ``out`` (m, n_w, n_w), from the held K̂_b⁻¹ (``held``) between the
    wheels' DOFs ``dofs`` (m, n_w, width): ``S[k, i, j] = Σ_a bw[k, i, a] Σ_b
    K̂_b⁻¹[d_kia, d_kjb] w[k, j, b] + s_const[i, j]``, then a moving force's row replaced
    (``S keep + eye_force``; keep all ones and eye_force zero without moving forces). What
    :func:`vbi.coupling.lagrange._chunk_operators` gathers with numpy, in one pass."""
    m, n_w, width = dofs.shape
    for k in range(m):
        for i in range(n_w):
            for j in range(n_w):
                s = 0.0
                for a in range(width):
                    row = held[dofs[k, i, a]]
                    t = 0.0
                    for b in range(width):
                        t += row[dofs[k, j, b]] * w[k, j, b]
                    s += bw[k, i, a] * t
                out[k, i, j] = (s + s_const[i, j]) * keep[i, j] + eye_force[i, j]
