"""Lagrange-multiplier coupling: factor once, solve a small system for the contact forces.

With the constant block-diagonal effective matrix K̂ = blockdiag(K̂_b, K̂_v) (bridge and
vehicles without tyres), the Newmark step for q = [u, z] under the contact forces λ is

    q₁ = q̄ − K̂⁻¹ Bᵀ λ,    q̄ = K̂⁻¹ F̂(q₀, q̇₀, q̈₀),    B_i = [N_i(x_i), −G_i],

and each wheel's contact law at t₁ (the tyre between its wheel and the massless contact point
constrained to s_i = N_i u + r_i, with ṡ_i including the convective term ẋ N'_i u) reads
``λ_i / D_i = b_i q₁ + e_i + ρ_i B_i h`` with ``D_i = kt + a1 ct``, ``ρ_i = ct/D_i``,
``b_i = [N_i + ρ_i ẋ_i N'_i, −G_i]`` and h the known part of q̇₁. Eliminating q₁ leaves

    (diag(1/D) + b K̂⁻¹ Bᵀ) λ = b q̄ + e + ρ B h,

one small dense system per step (n_wheels unknowns). A rigid contact has 1/D = 0 (a pure
constraint, λ its multiplier); a moving force's row is replaced by λ_i = P_i. Nothing is
assembled or factored in the loop: ``factorizations`` is 2 (bridge and vehicles), whatever the
number of steps. Because the wheels' positions are prescribed, the matrices of the small
systems (and, for a held K̂_b⁻¹, the responses K̂_b⁻¹ N_kᵀ) of many steps are built together
in vectorised blocks before the loop reaches them. With a held K̂_b⁻¹ (dense and modal
bridges, :func:`_march_rows`) a step is then six small products on contiguous arrays; a
banded bridge (:func:`_march_loop`) adds one banded solve for its prediction
(``benchmarks/crossing.py``); where numba is installed and the march is long enough to repay
loading it (:mod:`vbi.jit`), that loop runs compiled (:mod:`vbi.coupling.banded_step`).

With a generalised-α scheme (:mod:`vbi.integrate`) the same algebra holds with the scheme's
K̂ and predictor blocks, and the contact forces enter equilibrium blended,
(1 − αf) λ₁ + αf λ₀: divided by (1 − αf), the small system keeps its matrix, and the previous
step's forces at their previous positions, times r = αf/(1 − αf), are a known load in q̄
(:func:`_previous_forces`). Still two factorisations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from vbi import jit
from vbi.coupling.effective import lagrange_operators
from vbi.coupling.method import CouplingMethod
from vbi.coupling.system import CoupledSystem
from vbi.coupling.unilateral import CONTACT_OPTION, active_set_solve

__all__ = ["LagrangeMethod"]

#: Steps whose contact operators are computed together (bounds the memory with
#: _CHUNK_ENTRIES: at most that many floats of responses K̂⁻¹Bᵀ per chunk).
_CHUNK = 512
_CHUNK_ENTRIES = 4_000_000
#: Floats of one array of a block's operators in the row kernel (:func:`_march_rows`): its
#: blocks hold this many entries of contact rows (n_w (2N + n_w) a step; 64 steps on the
#: 40-element beam, 208 on a 20-mode bridge, between 16 and 256). Small enough that the
#: block's arrays stay in the allocator's (and the cache's) reused memory; large enough that
#: the per-block work is spread (measured on the 40-element crossing, warm, µs a step:
#: 24 / 20 / 18 / 19 / 28 for blocks of 16 / 32 / 64 / 128 / 512 steps; 20 modes: 18 / 14 /
#: 12.5 / 12 / 15).
_BLOCK_ENTRIES = 65_536
#: Up to this many augmented DOFs the row kernel's one product also gives h (a modal bridge).
_FOLD_H = 64
#: Banded bridges up to this half-bandwidth (beams: 3) march in the compiled kernels of
#: :mod:`vbi.coupling.banded_step` where numba is installed; wider bands (decks), whose
#: lanes would carry 2 kd coupling columns a DOF, keep LAPACK's solves.
_LANES_BAND = 8


@dataclass(frozen=True)
class _StepOperators:
    """What both Lagrange kernels (:func:`_march_rows`, :func:`_march_loop`) march with:
    the contact history ``c`` and the bridge ``solver``; the constant operators of
    :func:`~vbi.coupling.effective.lagrange_operators` (``R``, ``const``, ``P_b``, ``HG``,
    ``update``, ``s_const``, ``Zg``); the road terms ``e`` (n_t, n_w); the wheels' rows
    ``bw`` = N + ρ ẋ N' and ``rw`` = ρ N (n_t, n_w, width); ``forces`` = (force, keep,
    eye_force, load_force) of the moving-force wheels; ``free`` (the wheels that may leave
    the road; None for bilateral contact) and ``prior`` ((r, r [K̂_v⁻¹ Gᵀ; −G K̂_v⁻¹ Gᵀ]) of a
    generalised-α scheme, else None)."""

    c: Any
    solver: Any
    R: np.ndarray
    const: np.ndarray
    e: np.ndarray
    P_b: Any
    HG: np.ndarray
    update: np.ndarray
    bw: np.ndarray
    rw: np.ndarray
    s_const: np.ndarray
    Zg: np.ndarray
    forces: tuple
    free: np.ndarray | None
    prior: tuple | None


def _march_forces(
    window, c, solver, R, P_b, update, loads, step_done, blend=0.0, size=_CHUNK
) -> None:
    """The loop for prescribed contact forces (moving forces): no small system to solve.

    ``blend`` = r = αf/(1 − αf) of a generalised-α scheme: the previous step's forces at
    their positions are a known load, weighted by r. ``window`` is the march's
    :class:`~vbi.coupling.stream.Window`: in each chunk, row j of ``state`` and ``lam_hist`` is
    step lo + j − 1."""
    n_t, n_w = c.w.shape[:2]
    dense = solver.predicts_by_inverse
    width = c.width
    dflat_all = c.dofs.reshape(n_t, width * n_w)
    for lo, hi, state, lam_hist in window.chunks(min(size, _CHUNK)):
        lam_hist[1:] = loads
        nb = state.shape[2]
        rows = state.reshape(-1, nb)
        f_all = (c.w[lo:hi] * loads[None, :, None]).reshape(hi - lo, width * n_w)
        for k in range(lo, hi):
            j = k - lo + 1
            prev = state[j - 1]
            new = state[j]
            q1 = new[0]
            if dense:
                np.matmul(R[:nb], prev.reshape(-1), out=q1)
                q1 -= solver.inverse[:, dflat_all[k]] @ f_all[k - lo]
                if blend:  # the previous forces, gathered at their DOFs like this step's
                    previous = (c.w[k - 1] * lam_hist[j - 1][:, None]).reshape(-1)
                    q1 -= blend * (solver.inverse[:, dflat_all[k - 1]] @ previous)
            else:
                fb = np.zeros(nb)
                np.add.at(fb, dflat_all[k], -f_all[k - lo])
                if blend:
                    fb -= blend * _nodal(c, k - 1, lam_hist[j - 1], nb)
                q1[:] = solver.solve(P_b[0] @ prev[0] + P_b[1] @ prev[1] + P_b[2] @ prev[2] + fb)
            np.matmul(update, rows[3 * j - 3 : 3 * j + 1], out=new[1:])
            step_done(k)


def _chunk_operators(solver, c, lo, hi, bw, s_const, forces, Zg, work=None):
    """Contact operators of steps lo..hi-1, computed together outside the time loop.

    The wheel positions are prescribed, so the inverse of each step's small contact matrix
    S_k = diag(1/D) + b_k K̂⁻¹ B_kᵀ is known before the march. Its bridge part needs K̂_b⁻¹
    only between the wheels' DOFs: gathered from K̂_b⁻¹ where it is held, or from its columns
    at those DOFs where the solver offers them (``inverse_block``: a deck), else from one
    multi-right-hand-side banded solve per chunk. With a dense K̂_b⁻¹ the response of q to
    unit contact forces, [K̂_b⁻¹ N_kᵀ; −K̂_v⁻¹ Gᵀ], is returned too: the chunk's contact rows
    as a dense (m n_w, nb) matrix times K̂_b⁻¹ (one matrix product: faster than gathering
    K̂_b⁻¹'s rows, and the same for a modal bridge, whose rows are as wide as the bridge);
    the banded loop instead solves once more per step.

    Returns
    -------
    S_inv : ndarray (m, n_w, n_w)
    response : ndarray (m, n_w, n) or None
        Row i of step k: the change of q per unit contact force of wheel i.
    """
    m, n_w, width = hi - lo, c.w.shape[1], c.width
    D = c.dofs[lo:hi].reshape(m, width * n_w)
    w = c.w[lo:hi]
    inv = solver.inverse  # symmetric (None for huge banded bridges)
    response = None
    if solver.predicts_by_inverse:  # dense contact rows: two matrix products
        nb = inv.shape[0]
        get = work.get if work is not None else (lambda name, shape: np.empty(shape))
        response = get("response", (m, n_w, nb + Zg.shape[0]))
        rows = _scatter(c, lo, hi, w, nb, None if work is None else get("rows", (m, n_w, nb)))
        bridge = get("bridge", (m, n_w, nb))
        np.matmul(rows.reshape(m * n_w, nb), inv, out=bridge.reshape(m * n_w, nb))
        response[:, :, :nb] = bridge
        response[:, :, nb:] = -Zg.T
        rows = _scatter(c, lo, hi, bw[lo:hi], nb, None if work is None else rows)
        at = np.matmul(rows, bridge.transpose(0, 2, 1))
        S = at + s_const
        force, keep, eye_force, _ = forces
        if force.any():
            S = S * keep + eye_force
        return np.linalg.inv(S), response
    if inv is not None or hasattr(solver, "inverse_block"):
        # K̂⁻¹ between the DOFs the chunk's wheels touch: held, or its columns there
        touched, local = np.unique(D, return_inverse=True)
        if inv is not None:
            sub = inv[np.ix_(touched, touched)]  # small and in cache: a deck's K̂⁻¹ is not
        else:
            sub = solver.inverse_block(touched)
        local = local.reshape(D.shape)
        block = sub.take(local[:, :, None] * touched.size + local[:, None, :])
        block = block.reshape(m, n_w, width, n_w, width)
        at = np.einsum("mikjl,mjl->mikj", block, w)  # (m, i, k, j) = Y_j[d_ik]
    else:
        nb = solver.n
        rhs = np.zeros((nb + 1, m * n_w), order="F")  # a spare row nb takes zero weights
        rows = np.where(w != 0.0, c.dofs[lo:hi], nb).reshape(m * n_w, width)
        rhs[rows.ravel(), np.repeat(np.arange(m * n_w), width)] = w.reshape(-1)
        Y = solver.solve(rhs[:nb]).T.reshape(m, n_w, nb)
        at = np.take_along_axis(Y, D[:, None, :], axis=2)
        at = at.reshape(m, n_w, n_w, width).transpose(0, 2, 3, 1)
    S = np.matmul(bw[lo:hi][:, :, None, :], at)[:, :, 0, :] + s_const
    force, keep, eye_force, _ = forces
    if force.any():  # a moving force's row reads λ_i = P_i
        S = S * keep + eye_force
    return np.linalg.inv(S), response


def _nodal(c, k: int, lam, nb: int) -> np.ndarray:
    """Σ N_iᵀ λ_i (nb,): contact forces ``lam`` (N) at the wheels' positions of time index k."""
    return np.bincount(c.dofs[k].ravel(), weights=(c.w[k] * lam[:, None]).ravel(), minlength=nb)


def _previous_forces(pred, k, j, lam, c, solver, response, prior) -> None:
    """Add to the prediction [q̄, V] of step k the response to the previous step's contact
    forces ``lam`` at their positions, weighted by r = αf/(1 − αf) (generalised-α only).

    ``prior`` = (r, P): P (nv + n_w, n_w) gives the vehicles' part and the vehicle rows; the
    bridge's part −r K̂_b⁻¹ Σ N_iᵀ λ_i of a dense bridge comes from the previous step's
    responses when they are in this chunk (else from K̂_b⁻¹); the banded loop folds it into its
    solve instead.
    """
    nb = solver.n
    pred[nb:] += prior[1] @ lam
    if not solver.predicts_by_inverse:
        return
    if j > 0:
        pred[:nb] -= prior[0] * (lam @ response[j - 1][:, :nb])
    else:
        pred[:nb] -= prior[0] * (solver.inverse @ _nodal(c, k - 1, lam, nb))


def _march_loop(window, op: _StepOperators, step_done, size: int = _CHUNK) -> None:
    """The time loop: one prediction, gathers at the wheels' DOFs, small products.

    Per step: q̄ and the vehicle rows from one product over the state row [q, q̇, q̈] (the
    bridge part from a banded solve for large bridges; where :func:`vbi.jit.wanted` says so,
    the bridge's work over all its DOFs is compiled, :mod:`vbi.coupling.banded_step`, and a
    chunk in bilateral contact is marched by one compiled call); the right-hand side of the
    contact system from q̄ and the state at the wheels' DOFs (h = −a1 q − a4 q̇ − a5 q̈ is
    folded into its coefficients); λ = S_k⁻¹ rhs; q₁ = q̄ − [K̂_b⁻¹N_kᵀ; −K̂_v⁻¹Gᵀ] λ (for a
    banded bridge its bridge part from the rows of the held K̂_b⁻¹ at the wheels' DOFs, a
    third of a banded solve's time, or by one more banded solve of N_kᵀλ above
    ``INVERSE_LIMIT``); the new
    velocity and acceleration from one (2 × 4) product over the contiguous rows
    [q₀, q̇₀, q̈₀, q₁]. (A bridge with a held K̂_b⁻¹ and no banded factor marches in
    :func:`_march_rows` instead, unless ``LagrangeMethod.kernel`` says "gathers".)

    With ``free`` (the wheels that may leave the road; None for bilateral contact) a step
    whose forces include a tension, or that starts with a wheel airborne, re-solves its small
    system on the active set (:func:`~vbi.coupling.unilateral.active_set_solve`). The steps
    themselves do not look at the signs while every wheel is on the road: a chunk is marched
    as in bilateral contact and its forces checked at once; from its first tension (rare) it
    is marched again with the check at every step, until every wheel has landed.

    ``prior`` = (r, r [K̂_v⁻¹ Gᵀ; −G K̂_v⁻¹ Gᵀ]) for a generalised-α scheme (None for plain
    Newmark): the previous step's contact forces enter the prediction as a known load.

    The steps go through ``window`` (:class:`~vbi.coupling.stream.Window`) chunk by chunk: in
    a chunk lo … hi − 1, row j of ``state`` and ``lam_hist`` is step lo + j − 1.
    """
    c, solver, R, const, e, P_b, HG = op.c, op.solver, op.R, op.const, op.e, op.P_b, op.HG
    update, bw, rw, s_const, Zg = op.update, op.bw, op.rw, op.s_const, op.Zg
    forces, free, prior = op.forces, op.free, op.prior
    blend = prior[0] if prior is not None else 0.0
    n_t, n_w = c.w.shape[:2]
    unilateral = free is not None and bool(free.any())
    active = np.ones(n_w, dtype=bool)
    airborne = careful = False
    n = window.n
    dense = solver.predicts_by_inverse
    nb = solver.n
    width = c.width
    dflat_all = c.dofs.reshape(n_t, width * n_w)
    force, keep, _, load_force = forces
    any_force = bool(force.any())
    keep1 = keep[:, 0]
    pred = np.empty(n + n_w)
    qbar = pred[:n]
    vrows = pred[n:]
    m4 = width * n_w
    blocks = 1 + HG.shape[1]  # q̄, q, q̇, q̈ at the wheels' DOFs
    gathered = np.empty(blocks * m4)
    summation = np.tile(np.repeat(np.eye(n_w), width, axis=0), (blocks, 1))  # (blocks m4, n_w)
    rhs = np.empty(n_w)
    fast = False
    if not dense:
        mZg = -Zg
        R_v = np.ascontiguousarray(R[nb:])  # the vehicles' rows (the bridge's are solved)
        pred_v = pred[nb:]
        fast = (
            hasattr(solver, "lanes")
            and solver.half_bandwidth <= _LANES_BAND
            and jit.wanted(n_t * nb)
        )
        solver.compiled = fast  # before the first read of its inverse
        held = solver.inverse  # K̂_b⁻¹ up to INVERSE_LIMIT DOFs, else None
        if fast:  # the bridge's O(n) work in two compiled kernels (vbi.coupling.banded_step)
            from vbi.coupling import banded_step

            D_b, kp = banded_step.prediction_bands(P_b)
            lanes_b = solver.lanes().arrays()
            no_load = np.empty(0)
            work_b = np.empty(nb)
            qbar_b = pred[:nb]
            update_c = np.ascontiguousarray(update, dtype=float)
            keep_c = np.ascontiguousarray(keep1, dtype=float)
            load_c = np.ascontiguousarray(load_force, dtype=float)
            mZgT = np.ascontiguousarray(mZg.T)
            held_c = held if held is not None else np.zeros((0, 0))
            keep_s = np.ascontiguousarray(np.broadcast_to(keep, (n_w, n_w)), dtype=float)
            eye_s = np.ascontiguousarray(forces[2], dtype=float)
        else:  # LAPACK's solves
            P_cat = sp.hstack(P_b, format="csr")  # [P0 P1 P2] on the bridge's (u, u̇, ü)
            solve = solver.solve
            response_b = np.empty(nb)
    size = max(1, min(size, max(8, min(_CHUNK, _CHUNK_ENTRIES // (n * n_w)))))
    for lo, hi, state, lam_hist in window.chunks(size):
        rows = state.reshape(-1, n)  # (3 (hi − lo + 1), n): q, q̇, q̈ of step lo − 1, of lo, ...
        if fast and held is not None:  # the chunk's contact matrices in one compiled pass
            S = np.empty((hi - lo, n_w, n_w))
            banded_step.contact_matrices(
                held, c.dofs[lo:hi], bw[lo:hi], c.w[lo:hi], s_const, keep_s, eye_s, S
            )
            S_inv, response = np.linalg.inv(S), None
        else:
            S_inv, response = _chunk_operators(solver, c, lo, hi, bw, s_const, forces, Zg)
        # coefficients of [q̄, q, q̇, q̈] at the wheels' DOFs in the right-hand side
        rwc = rw[lo:hi].reshape(hi - lo, m4)
        coeff = np.concatenate([bw[lo:hi].reshape(hi - lo, m4)] + [h * rwc for h in HG[0]], axis=1)
        d = dflat_all[lo:hi]
        d3 = np.concatenate([d, d + n, d + 2 * n], axis=1)  # q, q̇, q̈ at the wheels' DOFs
        const_k = np.repeat(const[None, :], hi - lo, axis=0)
        const_k[:, n:] += e[lo:hi]
        if not dense:  # gravity acts on the vehicles' rows only (the bridge's are in fb)
            const_k = np.ascontiguousarray(const_k[:, nb:])
        first = lo
        while True:
            whole = fast and not careful and not blend  # the chunk in one compiled loop
            if whole:
                banded_step.march_chunk(
                    first - lo,
                    hi - lo,
                    state,
                    lam_hist,
                    D_b,
                    kp,
                    lanes_b,
                    R_v,
                    const_k,
                    d,
                    d3,
                    coeff,
                    width,
                    keep_c,
                    load_c,
                    S_inv,
                    mZgT,
                    c.w[lo:hi].reshape(hi - lo, m4),
                    held_c,
                    update_c,
                    pred,
                    work_b,
                )
                for k in range(first, hi):
                    step_done(k)
            for k in range(hi if whole else first, hi):
                j = k - lo
                prev = state[j].reshape(-1)  # step k − 1
                if dense:
                    np.matmul(R, prev, out=pred)
                    pred += const_k[j]
                elif fast:
                    R_v.dot(state[j][:, nb:].ravel(), out=pred_v)
                    pred_v += const_k[j]
                    known = blend * _nodal(c, k - 1, lam_hist[j], nb) if blend else no_load
                    banded_step.predict(D_b, kp, prev, known, lanes_b, qbar_b)
                else:
                    R_v.dot(state[j][:, nb:].ravel(), out=pred_v)
                    pred_v += const_k[j]
                    fb = P_cat @ state[j][:, :nb].ravel()
                    if blend:
                        fb -= blend * _nodal(c, k - 1, lam_hist[j], nb)
                    qbar[:nb] = solve(fb)
                if blend:  # generalised-α: the previous contact forces are a known load
                    _previous_forces(pred, k, j, lam_hist[j], c, solver, response, prior)
                gathered[:m4] = qbar[d[j]]
                gathered[m4:] = prev[d3[j]]
                gathered *= coeff[j]
                np.matmul(gathered, summation, out=rhs)
                rhs += vrows
                if any_force:
                    rhs *= keep1
                    rhs += load_force
                lam = lam_hist[j + 1]
                np.matmul(S_inv[j], rhs, out=lam)
                if careful and (airborne or lam.min() < 0.0):
                    lam[:], active = active_set_solve(S_inv[j], rhs, free, active)
                    airborne = not active.all()
                new = state[j + 1]
                if dense:
                    np.subtract(qbar, lam @ response[j], out=new[0])
                elif fast:  # u₁ = q̄ − K̂_b⁻¹ Σ N_iᵀ λ_i and the new rates, in one kernel
                    np.subtract(qbar[nb:], lam @ mZg.T, out=new[0, nb:])
                    weights = (c.w[k] * lam[:, None]).ravel()
                    banded_step.correct(
                        d[j], weights, held_c, lanes_b, work_b, qbar, rows, 3 * j, update_c, new
                    )
                    step_done(k)
                    continue
                else:
                    weights = (c.w[k] * lam[:, None]).ravel()
                    if held is not None:  # K̂_b⁻¹ N_kᵀ λ from the rows of K̂_b⁻¹ at the DOFs
                        weights.dot(held.take(d[j], axis=0), out=response_b)
                    else:
                        response_b = solve(np.bincount(d[j], weights=weights, minlength=nb))
                    np.subtract(qbar[:nb], response_b, out=new[0, :nb])
                    np.subtract(qbar[nb:], lam @ mZg.T, out=new[0, nb:])
                np.matmul(update, rows[3 * j : 3 * j + 4], out=new[1:])
                step_done(k)
            if fast:  # the kernels' solves: the prediction's, and the correction's unless held
                solver.solves += (1 if held is not None else 2) * (hi - first)
            if careful or not unilateral:
                break
            # the chunk was marched without looking at the signs: from its first tension on,
            # march it again step by step with the active set (rare: a wheel took off)
            tension = _first_tension(lam_hist[first - lo + 1 :], free)
            if tension is None:
                break
            first += tension
            careful = True
        careful = airborne  # the next chunk looks at every step only while a wheel flies


def _first_tension(forces: np.ndarray, free: np.ndarray) -> int | None:
    """The first row of ``forces`` (steps × wheels) with a free wheel in tension, or None."""
    tension = np.flatnonzero(forces[:, free].min(axis=1) < 0.0)
    return int(tension[0]) if len(tension) else None


class _Buffers:
    """Arrays a march reuses from block to block (the row kernel's operators): allocating them
    afresh for every block costs a page fault a 4 kB page on this kind of machine, since the
    allocator hands the freed blocks back to the system (measured: ~150 µs of the ~500 µs of
    a 64-step block's operators on the 40-element beam)."""

    def __init__(self):
        self._arrays: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple) -> np.ndarray:
        """An uninitialised (shape) array, a leading slice of the one kept under ``name``."""
        a = self._arrays.get(name)
        if a is None or a.shape[1:] != tuple(shape[1:]) or a.shape[0] < shape[0]:
            a = self._arrays[name] = np.empty(shape)
        return a[: shape[0]]


def _scatter(c, lo: int, hi: int, weights: np.ndarray, nb: int, out=None) -> np.ndarray:
    """Contact rows of steps lo..hi-1 as dense (m, n_w, nb): ``weights`` (m, n_w, width) summed
    at the wheels' DOFs (one bincount, or into ``out``)."""
    m, n_w = weights.shape[:2]
    base = (np.arange(m * n_w) * nb).reshape(m, n_w, 1)
    index = (base + c.dofs[lo:hi]).ravel()
    if out is not None:
        out.fill(0.0)
        np.add.at(out.reshape(-1), index, weights.ravel())
        return out
    return np.bincount(index, weights.ravel(), minlength=m * n_w * nb).reshape(m, n_w, nb)


def _contact_rows(c, lo: int, hi: int, bw, rw, e, forces, N: int, work=None) -> np.ndarray:
    """Dense contact rows C (m, n_w, 2N + n_w) of steps lo..hi-1 (see :func:`_march_rows`):
    the right-hand side of step k's contact system is C_k z with z = [q̄ (N), V (n_w), h (N)],
    q̄ and h on the augmented DOFs (the unit DOF n carries the road term e and the moving
    forces' loads)."""
    m, n_w = bw[lo:hi].shape[:2]
    Z = 2 * N + n_w
    d = c.dofs[lo:hi]
    base = (np.arange(m * n_w) * Z).reshape(m, n_w, 1)
    index = np.concatenate([base + d, base + (N + n_w) + d], axis=2)
    weight = np.concatenate([bw[lo:hi], rw[lo:hi]], axis=2)
    if work is None:
        C = np.bincount(index.ravel(), weight.ravel(), minlength=m * n_w * Z).reshape(m, n_w, Z)
    else:
        C = work.get("contact rows", (m, n_w, Z))
        C.fill(0.0)
        np.add.at(C.reshape(-1), index.ravel(), weight.ravel())
    C[:, np.arange(n_w), N + np.arange(n_w)] += 1.0  # the vehicle rows V
    C[:, :, N - 1] += e[lo:hi]
    force, keep, _, load_force = forces
    if force.any():  # a moving force's row reads λ_i = P_i
        C *= keep[None]
        C[:, :, N - 1] += load_force
    return C


def _march_rows(window, op: _StepOperators, step_done, size: int = _CHUNK) -> None:
    """The time loop of a bridge with a held K̂_b⁻¹ (dense, diagonal): six small products a
    step (five on a small bridge, a modal one: h comes out of the first), every one a method
    call on contiguous arrays (no temporaries, no fancy indexing).

    The march runs on augmented rows [q, 1 | q̇, 0 | q̈, 0] (N = n + 1 DOFs: a constant unit DOF
    carries gravity, the road term and the moving forces' loads; Newmark keeps its velocity and
    acceleration exactly 0) in a buffer of its own, one block long, copied into the window's
    chunk once per block. Per step, with x̃ the previous row:

        [q̄, V] = R̃ x̃,   h = HG₀ · [q₀; q̇₀; q̈₀],   λ = (S_k⁻¹ C_k) [q̄, V, h],
        q₁ = q̄ − resp_kᵀ λ,   [q̇₁, q̈₁] = update · [q₀; q̇₀; q̈₀; q₁],

    the algebra of :func:`_march_loop` with its gathers at the wheels' DOFs replaced by the dense
    contact rows C_k of the chunk (:func:`_contact_rows`). Generalised-α adds the previous
    step's forces to q̄ and V before λ (two more products); unilateral contact is handled as in
    :func:`_march_loop`.
    """
    c, solver, R, const, e, HG = op.c, op.solver, op.R, op.const, op.e, op.HG
    update, bw, rw, s_const, Zg = op.update, op.bw, op.rw, op.s_const, op.Zg
    forces, free, prior = op.forces, op.free, op.prior
    blend = prior[0] if prior is not None else 0.0
    n_t, n_w = c.w.shape[:2]
    unilateral = free is not None and bool(free.any())
    active = np.ones(n_w, dtype=bool)
    airborne = careful = False
    n = window.n
    N = n + 1
    # [q̄ (N); V (n_w)] from the augmented row; for a small bridge (a modal one) also h (N),
    # whose separate product costs more than its rows do
    fold_h = N <= _FOLD_H
    Rt = np.zeros((2 * N + n_w if fold_h else N + n_w, 3 * N))
    for j in range(3):
        Rt[:n, j * N : j * N + n] = R[:n, j * n : (j + 1) * n]
        Rt[N : N + n_w, j * N : j * N + n] = R[n:, j * n : (j + 1) * n]
    Rt[:n, n] = const[:n]
    Rt[n, n] = 1.0
    Rt[N : N + n_w, n] = const[n:]
    h_coef = np.ascontiguousarray(HG[0])
    if fold_h:
        for j in range(3):
            Rt[N + n_w + np.arange(n), j * N + np.arange(n)] = h_coef[j]
    if prior is not None:
        vehicle_prior = np.ascontiguousarray(prior[1][n - solver.n :])  # r (−G K̂_v⁻¹ Gᵀ)
    size = max(1, min(size, max(8, _CHUNK_ENTRIES // (2 * N * n_w))))
    block = max(16, min(256, _BLOCK_ENTRIES // (n_w * (2 * N + n_w))))
    block_start = stop = 0
    work = _Buffers()
    X = np.zeros((block + 1, 3, N))  # the augmented rows of a block and the step before
    X[:, 0, n] = 1.0
    flat = X.reshape(block + 1, 3 * N)
    rows = X.reshape(-1, N)
    z = np.empty(2 * N + n_w)
    qbar, vrows, h = z[:N], z[N : N + n_w], z[N + n_w :]
    pred = z if fold_h else z[: N + n_w]
    qbar_n = qbar[:n]
    tmp = np.empty(n)
    ntmp = np.empty(n_w)
    rhs = np.empty(n_w)
    # the views of X each step reads and writes, made once (a view costs a step ~0.2 µs)
    x_rows = [flat[x] for x in range(block)]
    x_q = [X[x + 1, 0, :n] for x in range(block)]
    x_update = [rows[3 * x : 3 * x + 4] for x in range(block)]
    x_rates = [X[x + 1, 1:] for x in range(block)]
    for lo, hi, state, lam_hist in window.chunks(size):
        lam_rows = list(lam_hist)
        a = lo
        while a < hi:
            # operators of the block of ``block`` steps holding step a, blocks counted from
            # step 1 whatever the window's chunks (the same products for every step, bit for
            # bit, however the march is chunked)
            start = 1 + (a - 1) // block * block
            if start != block_start:
                block_start, stop = start, min(n_t, start + block)
                S_all, response = _chunk_operators(
                    solver, c, start - 1, stop, bw, s_const, forces, Zg, work
                )
                S_inv = S_all[1:]  # response row i: step start − 1 + i
                if blend:
                    resp_prev = np.multiply(blend, response, out=work.get("r", response.shape))
                C = _contact_rows(c, start, stop, bw, rw, e, forces, N, work)
                L = np.matmul(S_inv, C, out=work.get("L", C.shape))  # λ = (S_k⁻¹ C_k) z
                L_rows, responses = list(L), list(response[1:])
            b = min(hi, stop)
            X[0, :, :n] = state[a - lo]  # step a − 1
            first = a
            while True:
                for k in range(first, b):
                    j, i, x = k - lo, k - start, k - a  # window, operators, X rows
                    Rt.dot(x_rows[x], out=pred)  # ndarray.dot: a third of np.matmul's call cost
                    if not fold_h:
                        h_coef.dot(X[x], out=h)
                    if blend:  # generalised-α: the previous contact forces are a known load
                        lam_rows[j].dot(resp_prev[i], out=tmp)
                        qbar_n -= tmp
                        vehicle_prior.dot(lam_rows[j], out=ntmp)
                        vrows += ntmp
                    lam = lam_rows[j + 1]
                    L_rows[i].dot(z, out=lam)
                    if careful and (airborne or lam.min() < 0.0):
                        C[i].dot(z, out=rhs)
                        lam[:], active = active_set_solve(S_inv[i], rhs, free, active)
                        airborne = not active.all()
                    lam.dot(responses[i], out=tmp)
                    np.subtract(qbar_n, tmp, out=x_q[x])  # q₁ (the unit DOF stays 1)
                    update.dot(x_update[x], out=x_rates[x])
                    if step_done is not None:
                        step_done(k)
                if careful or not unilateral:
                    break
                # as in _march_loop: from the block's first tension on, march it again with
                # the active set at every step
                tension = _first_tension(lam_hist[first - lo + 1 : b - lo + 1], free)
                if tension is None:
                    break
                first += tension
                careful = True
            careful = airborne
            state[a - lo + 1 : b - lo + 1] = X[1 : b - a + 1, :, :n]
            a = b


class LagrangeMethod(CouplingMethod):
    """Lagrange-multiplier coupling (the default): factor once, a small system per step.

    Options
    -------
    contact : {"unilateral", "bilateral"}
        Whether a tyre may leave the road (no tension; the default) or holds any force.
    """

    name = "lagrange"
    options = (CONTACT_OPTION,)
    streams = True
    #: The time loop of a bridge with a held K̂_b⁻¹: "rows" (:func:`_march_rows`, a few
    #: products per step) or "gathers" (:func:`_march_loop`, the right-hand side formed).
    kernel = "rows"

    def march(self) -> None:
        system = self.system
        c = system.contact
        ops = lagrange_operators(system, work=self.work)
        self.stats["contact"] = self.opts["contact"]
        solver = self.track(ops.solver)
        self.stats["bridge_solver"] = solver.name
        window = self.window
        if bool(ops.force.all()):  # moving forces only: the multipliers are known
            update, loads = ops.effective.update, ops.load_force
            _march_forces(
                window,
                c,
                solver,
                ops.R,
                ops.P_b,
                update,
                loads,
                self.step_done,
                ops.blend,
                self.chunk,
            )
            return
        e = system.road_term()
        bw = c.w + (ops.rho[None, :] * c.velocity)[:, :, None] * c.dw  # (n_t, n_w, width)
        rw = ops.rho[None, :, None] * c.w
        free = (
            (system.kind != CoupledSystem.FORCE) if self.opts["contact"] == "unilateral" else None
        )
        prior = (ops.blend, ops.prior) if ops.blend else None
        step_ops = _StepOperators(
            c=c,
            solver=solver,
            R=ops.R,
            const=ops.const,
            e=e,
            P_b=ops.P_b,
            HG=ops.HG,
            update=ops.effective.update,
            bw=bw,
            rw=rw,
            s_const=ops.s_const,
            Zg=ops.Zg,
            forces=(ops.force, ops.keep, ops.eye_force, ops.load_force),
            free=free,
            prior=prior,
        )
        if solver.predicts_by_inverse and self.kernel == "rows":
            progress = self.step_done if self.progress is not None else None
            _march_rows(window, step_ops, progress, self.chunk)
        else:
            _march_loop(window, step_ops, self.step_done, self.chunk)
