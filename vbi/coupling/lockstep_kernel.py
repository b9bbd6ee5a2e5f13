"""The lockstep step of :mod:`vbi.coupling.lockstep`, compiled: many runs, one call a chunk.

A lockstep group marches B runs on one dense bridge (:class:`~vbi.coupling.lockstep._Shared`:
K̂_b⁻¹ held). In numpy a step is about twenty calls over (B, n) arrays whatever B is, so a
small group (traffic events: a handful of runs of one shape) pays 10 µs a run-step in call
overhead. Here a chunk of steps is one compiled loop (:func:`march_runs`), per run and step:

* the bridge's predictor load g = P [q, q̇, q̈] (P = [P0 P1 P2] banded, row by row as in
  :func:`vbi.coupling.banded_step.prediction_bands`) and its prediction at the wheels' DOFs
  only, (K̂_b⁻¹ g)[d] from the rows of K̂_b⁻¹ there;
* the vehicles' prediction and contact rows ``R_v [q, q̇, q̈]_v + c``;
* the known parts h, g' of q̇₁ = a1 q₁ + h, q̈₁ = a0 q₁ + g';
* the contact system's right-hand side and λ = S⁻¹ rhs (S⁻¹ of the chunk's steps from
  :func:`contact_matrices` and one batched inverse);
* the new state: u₁ = K̂_b⁻¹ (g − Σ N_iᵀ λ_i) (one (B, nb) × (nb, nb) BLAS product for the
  group), the vehicles' q₁ = q̄_v + Zᵀλ, and the rates.

The same algebra as the numpy step (:func:`vbi.coupling.lockstep._stepper`), only the
prediction is formed as K̂_b⁻¹ g rather than (K̂_b⁻¹ P) x: equal to round-off
(``tests/test_lockstep_kernel.py``). A step in which a unilateral run has a wheel in tension
or in flight stops the loop with the step prepared (:func:`march_runs` returns its index):
the caller solves those runs' active sets and :func:`finish_step` completes the step, so a
run's arithmetic never depends on what the other runs of its group do.
"""

from __future__ import annotations

import numpy as np

from vbi import jit
from vbi.coupling.banded_step import predictor_load

__all__ = ["contact_matrices", "finish_step", "march_runs"]


@jit.njit
def contact_matrices(inverse, dofs, bw, w, s_const, keep, eye_force, out) -> None:
    """S = b K̂_b⁻¹ Bᵀ + s_const of a chunk's steps and runs into ``out`` (m, B, n_w, n_w):
    ``S[k, b, i, j] = Σ_a bw[k, b, i, a] Σ_c K̂_b⁻¹[d_kbia, d_kbjc] w[k, b, j, c] +
    s_const[b or 0, i, j]``, then ``S keep[:, None] + eye_force`` (a moving force's row; keep
    ones and eye_force zero without moving forces). ``dofs, bw, w`` (m, B, n_w, width);
    ``s_const`` (B or 1, n_w, n_w)."""
    m, B, n_w, width = dofs.shape
    shared = s_const.shape[0] == 1
    for k in range(m):
        for b in range(B):
            sb = 0 if shared else b
            for i in range(n_w):
                for j in range(n_w):
                    s = 0.0
                    for a in range(width):
                        row = inverse[dofs[k, b, i, a]]
                        t = 0.0
                        for c in range(width):
                            t += row[dofs[k, b, j, c]] * w[k, b, j, c]
                        s += bw[k, b, i, a] * t
                    out[k, b, i, j] = (s + s_const[sb, i, j]) * keep[i] + eye_force[i, j]


@jit.njit
def _wheel_rows(inverse, dofs, bw, out) -> None:
    """out (n_w, nb) ← the rows b_i K̂_b⁻¹ = Σ_a bw[i, a] K̂_b⁻¹[d_ia] (K̂_b⁻¹ symmetric)."""
    n_w, width = dofs.shape
    nb = out.shape[1]
    for i in range(n_w):
        row = out[i]
        for c in range(nb):
            row[c] = 0.0
        for a in range(width):
            f = bw[i, a]
            if f != 0.0:
                k = inverse[dofs[i, a]]
                for c in range(nb):
                    row[c] += f * k[c]


@jit.njit
def march_runs(
    j0, m, cur, lam, buf_q, buf_f, D, kp, inverse, RvT, const_v, ZgT, HG, a1, a0, dofs, w,
    bw, rw, e, s_inv, keep, load_force, uni, airborne, need, g, t, xv, hd, hdd, rhs,
) -> int:  # fmt: skip
    """March steps j0 … m − 1 of a chunk for every run; returns m, or the first step j at
    which a unilateral run needs its active set (a wheel in tension, or one in flight:
    ``airborne``): then every run's step j is prepared (``rhs`` (B, n_w) its contact
    right-hand side, ``lam`` its forces with all wheels in contact, ``need`` (B,) the runs
    whose forces the caller must replace by :func:`~vbi.coupling.unilateral.active_set_solve`)
    and the caller finishes it by :func:`finish_step`. Either way each run's arithmetic is its
    own, whatever the other runs of the group do.

    ``cur`` (B, 3, n) and ``lam`` (B, n_w): the state and contact forces before step j0
    (updated in place); step j's are written to ``buf_q[j]``, ``buf_f[j]``. ``D, kp``: the
    bridge's predictor blocks; ``inverse`` K̂_b⁻¹ (nb, nb); ``RvT`` (Bv, 3 nv, nv + n_w),
    ``const_v`` (Bv, nv + n_w), ``ZgT`` (Bv, n_w, nv), ``load_force`` (Bv, n_w) the
    vehicles' operators, Bv = B (per run) or 1 (shared); ``HG`` (2, 3); ``dofs, w, bw,
    rw`` (m, B or 1, n_w, width), ``s_inv`` (m, B or 1, n_w, n_w) the chunk's contact
    geometry (per run, or one for all runs) and ``e`` (m, B, n_w) the road terms; ``keep``
    (n_w,); ``uni`` (B,) unilateral runs; the rest scratch: ``g, t`` (B, nb), ``xv`` (B,
    nv + n_w), ``hd, hdd`` (B, n).
    """
    for j in range(j0, m):
        if _prepare_step(
            j, cur, lam, D, kp, inverse, RvT, const_v, HG, dofs, bw, rw, e, s_inv, keep,
            load_force, uni, airborne, need, g, xv, hd, hdd, rhs,
        ):  # fmt: skip
            return j
        finish_step(j, cur, lam, buf_q, buf_f, inverse, ZgT, a1, a0, dofs, w, g, t, xv, hd, hdd)
    return m


@jit.njit
def _prepare_step(
    j, cur, lam, D, kp, inverse, RvT, const_v, HG, dofs, bw, rw, e, s_inv, keep, load_force,
    uni, airborne, need, g, xv, hd, hdd, rhs,
) -> bool:  # fmt: skip
    """Step j up to its contact forces, every run; whether a run needs its active set."""
    B, _, n = cur.shape
    nb = inverse.shape[0]
    nv = n - nb
    n_w = lam.shape[1]
    width = dofs.shape[3]
    Yb = np.empty((n_w, nb))
    shared = RvT.shape[0] == 1
    one_geometry = dofs.shape[1] == 1
    any_need = False
    for b in range(B):
        vb = 0 if shared else b
        gm = 0 if one_geometry else b
        x = cur[b].reshape(-1)  # [q, q̇, q̈] of the step before
        gb = g[b]
        predictor_load(D, kp, x, gb)  # g = P x
        for r in range(nv + n_w):  # the vehicles' prediction and rows
            xv[b, r] = const_v[vb, r]
        for blk in range(3):
            for v in range(nv):
                xq = x[blk * n + nb + v]
                if xq != 0.0:
                    for r in range(nv + n_w):
                        xv[b, r] += RvT[vb, blk * nv + v, r] * xq
        for i in range(n):
            hd[b, i] = HG[0, 0] * x[i] + HG[0, 1] * x[n + i] + HG[0, 2] * x[2 * n + i]
            hdd[b, i] = HG[1, 0] * x[i] + HG[1, 1] * x[n + i] + HG[1, 2] * x[2 * n + i]
        if b == 0 or not one_geometry:  # the rows b K̂_b⁻¹ (n_w, nb) of this geometry
            _wheel_rows(inverse, dofs[j, gm], bw[j, gm], Yb)
        rb = rhs[b]
        for i in range(n_w):  # b q̄ = (b K̂_b⁻¹) g: the wheels' sums side by side over g
            rb[i] = 0.0
        for c in range(nb):
            gc = gb[c]
            for i in range(n_w):
                rb[i] += Yb[i, c] * gc
        for i in range(n_w):
            s = rb[i] + xv[b, nv + i] + e[j, b, i]
            for a in range(width):
                s += rw[j, gm, i, a] * hd[b, dofs[j, gm, i, a]]
            rb[i] = s * keep[i] + load_force[vb, i]
        tension = False
        for i in range(n_w):
            s = 0.0
            for k in range(n_w):
                s += s_inv[j, gm, i, k] * rb[k]
            lam[b, i] = s
            tension = tension or s < 0.0
        need[b] = uni[b] and (airborne[b] or tension)
        any_need = any_need or need[b]
    return any_need


@jit.njit
def finish_step(j, cur, lam, buf_q, buf_f, inverse, ZgT, a1, a0, dofs, w, g, t, xv, hd, hdd):
    """Step j from its contact forces ``lam`` (B, n_w), after :func:`march_runs` prepared it:
    u₁ = K̂_b⁻¹ (g − Σ Nᵀλ) (one BLAS product for the group), the vehicles' q₁ = q̄_v + Zᵀλ,
    the rates; the state to ``cur`` and ``buf_q[j]``, the forces to ``buf_f[j]``."""
    B, _, n = cur.shape
    nb = inverse.shape[0]
    nv = n - nb
    n_w = lam.shape[1]
    width = dofs.shape[3]
    shared = ZgT.shape[0] == 1
    one_geometry = dofs.shape[1] == 1
    for b in range(B):
        gm = 0 if one_geometry else b
        tb = t[b]
        for i in range(nb):
            tb[i] = g[b, i]
        for i in range(n_w):
            for a in range(width):
                tb[dofs[j, gm, i, a]] -= w[j, gm, i, a] * lam[b, i]
    np.dot(t, inverse, g)  # K̂_b⁻¹ symmetric (g reused)
    for b in range(B):
        vb = 0 if shared else b
        q1 = cur[b, 0]
        for i in range(nb):
            q1[i] = g[b, i]
        for v in range(nv):
            s = xv[b, v]
            for i in range(n_w):
                s += lam[b, i] * ZgT[vb, i, v]
            q1[nb + v] = s
        for i in range(n):
            cur[b, 1, i] = a1 * q1[i] + hd[b, i]
            cur[b, 2, i] = a0 * q1[i] + hdd[b, i]
        buf_q[j, b] = cur[b]
        buf_f[j, b] = lam[b]
