"""Lockstep marching of runs that differ only in their roads.

The runs of a Monte Carlo study at one speed share everything but the road realisation:
bridge, vehicles, time step and the whole wheel geometry (positions, contact rows, wheel
speeds). Then every matrix of the Lagrange step is shared too, including the per-step ones
built from the contact rows: the wheels' rows of K̂⁻¹, ``Y = N K̂⁻¹``, and the inverse of the
small contact system ``S = diag(1/D) + b K̂⁻¹ Nᵀ``. They are computed once per step for the
whole group (not once per run), and each step is a few matrix products over the run axis:

* the bridge's predictor load ``g = Σ_j P_j [q, q̇, q̈]_j`` (sparse products; q̄_b = K̂⁻¹ g is
  never formed), or, for a bridge whose K̂ and predictor blocks are diagonal (modal
  coordinates), ``q̄_b`` itself by three scalings; one product (B, 3nv) × (3nv, nv + n_w)
  for the vehicles and their contact rows;
* the contact right-hand side ``b q̄ + ρ N h + V + e``: products with the step's dense
  (n_w, nb) rows ``b K̂⁻¹`` (b = N + ρ ẋ N′) and ρN;
* ``λ = S⁻¹ rhs``, then ``q₁ = K̂⁻¹ (g − Nᵀλ)``, the step's one product with K̂⁻¹ (bridge),
  and ``z̄ + Z_g λ`` (vehicles).

The algebra is that of :mod:`vbi.coupling.lockstep` (and of the ``lagrange`` method); only
the road term ``e`` differs between runs. Every run equals its solo march to round-off.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from vbi.bridge.solvers import DenseBridgeSolver
from vbi.coupling.effective import effective_matrices, lagrange_operators
from vbi.coupling.method import Work
from vbi.coupling.system import CoupledSystem
from vbi.coupling.unilateral import active_set_solve

__all__ = ["RoadGroup", "shares_geometry"]


def shares_geometry(systems: Sequence[CoupledSystem]) -> bool:
    """Whether the systems have one wheel geometry (times, contact rows, wheel speeds).

    Arrays shared by identity (the contact histories of a study's runs at one speed share
    their geometry, :func:`vbi.contact.contact_history`) or equal in value.
    """
    c0 = systems[0].contact
    for s in systems[1:]:
        c = s.contact
        for a, b in ((c.t, c0.t), (c.dofs, c0.dofs), (c.w, c0.w), (c.dw, c0.dw)):
            if a is not b and not (a.shape == b.shape and np.array_equal(a, b)):
                return False
        if c.velocity is not c0.velocity and not np.array_equal(c.velocity, c0.velocity):
            return False
    return True


class RoadGroup:
    """The shared operators of a group of runs with one geometry, and its step.

    Parameters
    ----------
    systems : sequence of CoupledSystem
        Equal constant blocks (:func:`vbi.coupling.lockstep.system_fingerprint`) and one
        wheel geometry (:func:`shares_geometry`).
    uni : ndarray of bool (B,)
        Unilateral contact per run.
    """

    def __init__(self, systems: Sequence[CoupledSystem], uni: np.ndarray):
        s0 = systems[0]
        nm = s0.newmark
        self.B = B = len(systems)
        self.nb, self.nv, self.n, self.n_w = nb, _, n, n_w = s0.nb, s0.nv, s0.n, s0.n_wheels
        eff = effective_matrices(s0)
        self.work = Work()
        diag = _diagonal(eff)
        if diag is not None:
            kinv, blocks = diag
            self.kinv, self.inverse = kinv, None
            self.work.factorizations += 1
            ops = lagrange_operators(s0, _DiagonalSolver(kinv), work=self.work, effective=eff)
            self.db = blocks  # (3, nb): q̄_b = Σ_j db[j] ∘ [q, q̇, q̈]_j
        else:
            solver = DenseBridgeSolver(eff.Khat_b)
            ops = lagrange_operators(s0, solver, work=self.work, effective=eff)
            self.work.factorizations += solver.factorizations
            self.work.solves += solver.solves
            self.kinv, self.inverse = None, ops.solver.inverse
            self.db = None
            # g = Σ_j P_j [q, q̇, q̈]_j, the bridge's predictor load (K̂ q̄ = g): sparse
            self.PT = sp.vstack([P.T for P in eff.P_b], format="csr")  # (3 nb, nb)
        self.P_b = eff.P_b
        self.factorizations = self.work.factorizations
        vcols = np.concatenate([np.arange(j * n + nb, (j + 1) * n) for j in range(3)])
        self.RvT = np.ascontiguousarray(ops.R[nb:, vcols].T)  # (3nv, nv + n_w)
        # (the bridge's prediction has no constant part: gravity loads the vehicles)
        self.const_v = ops.const[nb:].copy()
        self.ZgT = np.ascontiguousarray(ops.Zg.T)  # (n_w, nv)
        self.s_const = ops.s_const
        self.rho = ops.rho
        self.a1, self.a0 = nm.a1, nm.a0
        self.h = ops.HG  # (2, 3)
        self.any_force = bool(ops.force.any())
        self.keep = ops.keep[:, 0]
        self.eye_force = ops.eye_force
        self.load_force = ops.load_force
        self.blend = ops.blend
        self.priorT = np.ascontiguousarray(ops.prior.T)  # (n_w, nv + n_w)
        c = s0.contact
        self.dofs, self.w, self.dw, self.velocity = c.dofs, c.w, c.dw, c.velocity
        self.dense_rows = c.width == nb and bool(
            ((c.dofs == np.arange(nb)) | ((c.w == 0.0) & (c.dw == 0.0))).all()
        )
        self.uni = uni
        self.any_uni = bool(uni.any())
        self.free = s0.kind != CoupledSystem.FORCE
        self.active = np.ones((B, n_w), dtype=bool)
        self.airborne = np.zeros(B, dtype=bool)
        # of the previous step (generalised-α): K̂⁻¹Nᵀλ (diagonal bridge) or Nᵀλ (dense)
        self.last = np.zeros((B, nb))

    # ------------------------------------------------------------------ per chunk

    def rows(self, lo: int, hi: int):
        """The shared per-step operators of steps [lo, hi) (m steps): ``(A, ρNᵀ, C, S⁻ᵀ,
        S⁻¹)`` with A = bᵀ (nb, n_w) and C = Y = N K̂⁻¹ (n_w, nb) for a diagonal bridge, A =
        (b K̂⁻¹)ᵀ and C = N for a dense one; each with a leading step axis."""
        m, n_w, nb = hi - lo, self.n_w, self.nb
        w, dw = self.w[lo:hi], self.dw[lo:hi]
        bw = w + (self.rho * self.velocity[lo:hi])[:, :, None] * dw
        if self.dense_rows:
            N, Bn = np.ascontiguousarray(w), np.ascontiguousarray(bw)
        else:  # scatter the stencils into dense rows (repeated DOFs add up)
            flat = (np.arange(m * n_w)[:, None] * nb).reshape(m, n_w, 1) + self.dofs[lo:hi]
            size = m * n_w * nb
            N = np.bincount(flat.ravel(), w.ravel(), size).reshape(m, n_w, nb)
            Bn = np.bincount(flat.ravel(), bw.ravel(), size).reshape(m, n_w, nb)
        RN = self.rho[None, :, None] * N
        if self.inverse is None:
            Y = N * self.kinv
            S = np.matmul(Bn, np.swapaxes(Y, -1, -2))
            A, C = Bn, Y
        else:
            Yb = Bn @ self.inverse  # b K̂⁻¹ (K̂⁻¹ symmetric)
            S = np.matmul(Yb, np.swapaxes(N, -1, -2))
            A, C = Yb, N
        S += self.s_const
        if self.any_force:
            S = S * self.keep[:, None] + self.eye_force
        Sinv = np.linalg.inv(S)
        return (
            np.ascontiguousarray(np.swapaxes(A, -1, -2)),
            np.ascontiguousarray(np.swapaxes(RN, -1, -2)),
            C,
            np.ascontiguousarray(np.swapaxes(Sinv, -1, -2)),
            Sinv,
        )

    # ------------------------------------------------------------------ per step

    def start(self, lam: np.ndarray, C: np.ndarray) -> None:
        """Generalised-α: the loads of the initial contact forces (no advance)."""
        np.matmul(lam, C, out=self.last)

    def step(self, cur, lam, A, RNT, C, SinvT, Sinv, e, out=None) -> None:
        """Advance ``cur`` (B, 3, n) and ``lam`` (B, n_w) by one step (the operators of
        :meth:`rows` at this step; ``e`` (B, n_w) the road terms): the new state goes to
        ``out`` (default: ``cur``, in place), ``lam`` is updated in place."""
        out = cur if out is None else out
        nb, nv = self.nb, self.nv
        dense = self.db is None
        if dense:  # the predictor load g; q̄_b = K̂⁻¹ g is never formed
            xb = np.ascontiguousarray(cur[:, :, :nb]).reshape(self.B, 3 * nb) @ self.PT
        else:  # q̄_b itself, by scalings
            db = self.db
            xb = cur[:, 0, :nb] * db[0]
            xb += cur[:, 1, :nb] * db[1]
            xb += cur[:, 2, :nb] * db[2]
        xv = cur[:, :, nb:].reshape(self.B, 3 * nv) @ self.RvT
        xv += self.const_v
        if self.blend:  # the previous step's contact forces, at their positions, times r
            xb -= self.blend * self.last
            xv += lam @ self.priorT
        h = self.h
        q, qd, qdd = cur[:, 0], cur[:, 1], cur[:, 2]
        # the known parts h, g of q̇₁ = a1 q₁ + h, q̈₁ = a0 q₁ + g, from the old state
        hd = h[0, 0] * q + h[0, 1] * qd
        hd += h[0, 2] * qdd
        hdd = h[1, 0] * q + h[1, 1] * qd
        hdd += h[1, 2] * qdd
        rhs = xb @ A  # b q̄ (dense: (b K̂⁻¹) g)
        rhs += hd[:, :nb] @ RNT
        rhs += xv[:, nv:]
        rhs += e
        if self.any_force:
            rhs = rhs * self.keep + self.load_force
        np.matmul(rhs, SinvT, out=lam)
        if self.any_uni:
            redo = (self.airborne | (lam.min(axis=1) < 0.0)) & self.uni
            if redo.any():
                for b in np.flatnonzero(redo):
                    lam[b], self.active[b] = active_set_solve(
                        Sinv, rhs[b], self.free, self.active[b]
                    )
                    self.airborne[b] = not self.active[b].all()
        np.matmul(lam, C, out=self.last)  # Nᵀλ (dense) or K̂⁻¹Nᵀλ
        q1, qd1, qdd1 = out[:, 0], out[:, 1], out[:, 2]  # (cur read in full above)
        if dense:  # q₁ = K̂⁻¹ (g − Nᵀλ): the one product with K̂⁻¹ of the step
            np.matmul(xb - self.last, self.inverse, out=q1[:, :nb])
        else:
            np.subtract(xb, self.last, out=q1[:, :nb])
        np.add(xv[:, :nv], lam @ self.ZgT, out=q1[:, nb:])
        np.multiply(q1, self.a1, out=qd1)
        qd1 += hd
        np.multiply(q1, self.a0, out=qdd1)
        qdd1 += hdd


class _DiagonalSolver:
    """K̂⁻¹ = diag(kinv) as a dense solver for :func:`lagrange_operators` (modal bridges)."""

    predicts_by_inverse = True
    factorizations = 1
    solves = 0

    def __init__(self, kinv: np.ndarray):
        self.kinv = kinv

    @property
    def inverse(self) -> np.ndarray:
        return np.diag(self.kinv)


def _diagonal(eff):
    """(1/diag K̂, the (3, nb) diagonals of K̂⁻¹ P_j) if K̂ and the predictor blocks of the
    bridge are diagonal (modal coordinates), else None."""
    K = eff.Khat_b.tocsr()
    if K.shape[0] == 0 or not _is_diagonal(K):
        return None
    for P in eff.P_b:
        if not _is_diagonal(P):
            return None
    d = K.diagonal()
    if not (d > 0).all():
        return None
    kinv = 1.0 / d
    return kinv, np.stack([kinv * P.diagonal() for P in eff.P_b])


def _is_diagonal(A) -> bool:
    A = A.tocoo()
    return bool(np.all((A.row == A.col) | (A.data == 0.0)))
