"""Factor-once solvers of a bridge's Newmark effective matrix K̂ = K + a0 M + a1 C.

Strategies behind the one interface :class:`vbi.bridge.protocol.BridgeSolver`:

* :class:`DenseBridgeSolver` keeps K̂⁻¹ (one Cholesky factorisation, then its inverse): per
  step everything is a gather or a small matrix product (``predicts_by_inverse``). Best for the
  usual meshes (up to a few hundred DOFs).
* :class:`BandedBridgeSolver` keeps the banded Cholesky factor (LAPACK ``dpbtrf``) and solves
  by ``dpbtrs`` each step: O(n · bandwidth) per solve, for large meshes. Up to
  :data:`INVERSE_LIMIT` DOFs it also holds K̂⁻¹ (from the same factor) for gathers.
* :class:`DiagonalBridgeSolver` for a diagonal K̂ (a modal bridge: K = diag ω², M = I,
  C = diag 2ζω): K̂⁻¹ = diag(1/K̂_ii), no factorisation, solves are one scaling.

Each counts its factorisations and solves where they happen. A model picks its strategy in
``Bridge.effective_solver``; :func:`banded_or_dense` is the measured rule of banded models.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.linalg import lapack

__all__ = [
    "DENSE_LIMIT",
    "INVERSE_LIMIT",
    "BandedBridgeSolver",
    "DenseBridgeSolver",
    "DiagonalBridgeSolver",
    "banded_inverse",
    "banded_or_dense",
    "deck_solver",
    "to_banded_upper",
]

#: Above this many bridge DOFs the banded solver is used (measured crossover near 100
#: elements on one BLAS thread; benchmarks/crossing.py).
DENSE_LIMIT = 200
#: Up to this many bridge DOFs the banded solver also keeps K̂⁻¹ (at most 128 MB), from which
#: the contact operators of many steps are gathered at once; above, they come from
#: multi-right-hand-side banded solves.
INVERSE_LIMIT = 4000


def to_banded_upper(A: sp.spmatrix, half_bandwidth: int) -> np.ndarray:
    """LAPACK upper banded storage ``ab[kd + i - j, j] = A[i, j]`` of a symmetric matrix."""
    A = sp.csc_matrix(A)
    n = A.shape[0]
    kd = half_bandwidth
    ab = np.zeros((kd + 1, n))
    coo = A.tocoo()
    keep = (coo.col >= coo.row) & (coo.col - coo.row <= kd)
    i, j, v = coo.row[keep], coo.col[keep], coo.data[keep]
    np.add.at(ab, (kd + i - j, j), v)
    if (coo.col - coo.row > kd).any():
        raise ValueError("matrix is wider than the stated half-bandwidth")
    return ab


def banded_inverse(factor: np.ndarray) -> np.ndarray:
    """K̂⁻¹ (n, n) from the upper banded Cholesky factor U (LAPACK storage, K̂ = UᵀU).

    The substitutions Uᵀ Y = I and U X = Y row by row, each row one small product over the
    whole width of the right-hand sides: the same operations as ``dpbtrs(U, I)``, which
    solves column after column (for a half-bandwidth of 3 its per-column overhead dominates:
    2,000 DOFs 100 ms against 34 ms here, 4,000 DOFs 540 ms against 100 ms). The forward
    pass skips the columns right of the diagonal, zero in U⁻ᵀ.
    """
    kd = factor.shape[0] - 1
    n = factor.shape[1]
    diagonal = factor[kd]
    X = np.zeros((n, n))
    row = np.empty(n)
    for j in range(n):  # Uᵀ Y = I: Y[j] = (e_j − Σ_r U[j−r, j] Y[j−r]) / U[j, j]
        r = min(kd, j)
        if r:
            out = row[: j + 1]
            factor[kd - r : kd, j].dot(X[j - r : j, : j + 1], out=out)
            np.negative(out, out=X[j, : j + 1])
        X[j, j] += 1.0
        X[j, : j + 1] /= diagonal[j]
    # U X = Y: X[i] = (Y[i] − Σ_r U[i, i+r] X[i+r]) / U[i, i], U[i, i+r] = factor[kd−r, i+r]
    upper = np.zeros((n, kd))
    for q in range(1, kd + 1):
        upper[: n - q, q - 1] = factor[kd - q, q:]
    X[n - 1] /= diagonal[n - 1]
    for i in range(n - 2, -1, -1):
        r = min(kd, n - 1 - i)
        upper[i, :r].dot(X[i + 1 : i + 1 + r], out=row)
        X[i] -= row
        X[i] /= diagonal[i]
    return X


class DenseBridgeSolver:
    """K̂⁻¹ held densely (one Cholesky factorisation); solves are products with it."""

    name = "dense"
    predicts_by_inverse = True

    def __init__(self, Khat: sp.spmatrix):
        dense = np.asarray(sp.csc_matrix(Khat).todense())
        self.n = dense.shape[0]
        self.factorizations = 0
        self.solves = 0
        factor = sla.cho_factor(dense, lower=False, check_finite=False)
        self.factorizations += 1
        inverse = sla.cho_solve(factor, np.eye(self.n), check_finite=False)
        self.solves += 1
        self.inverse = 0.5 * (inverse + inverse.T)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K̂⁻¹ rhs (a product with the held inverse)."""
        self.solves += 1
        return self.inverse @ rhs


class BandedBridgeSolver:
    """Banded Cholesky factor of K̂ (one factorisation), solves by LAPACK dpbtrs.

    ``compiled`` (set by the march before it first reads :attr:`inverse`) says whether the
    held K̂⁻¹ and the partitioned factor are made by compiled kernels (:mod:`vbi.jit`).
    """

    name = "banded"
    predicts_by_inverse = False

    def __init__(self, Khat: sp.spmatrix, half_bandwidth: int, hold_inverse: bool = True):
        ab = to_banded_upper(Khat, half_bandwidth)
        self.n = ab.shape[1]
        self.half_bandwidth = int(half_bandwidth)
        self.compiled = False
        self._band = ab
        self._lanes = None
        self.factorizations = 0
        self.solves = 0
        factor, info = lapack.dpbtrf(ab, lower=0)
        self.factorizations += 1
        if info != 0:
            raise np.linalg.LinAlgError(f"effective bridge matrix not positive definite ({info})")
        self.factor = factor
        self._hold = bool(hold_inverse) and self.n <= INVERSE_LIMIT
        self._inverse = None
        self._columns = np.zeros((self.n, 0), order="F")
        self._column_of = np.full(self.n, -1, dtype=np.intp)

    @property
    def inverse(self) -> np.ndarray | None:
        """K̂⁻¹ (n, n) from the same factor, made on first use, up to :data:`INVERSE_LIMIT`
        DOFs (else None): by a compiled kernel where :attr:`compiled` (4 × faster, 13 ms at
        2,000 DOFs), else :func:`banded_inverse`."""
        if self._hold and self._inverse is None:
            if self.compiled:
                from vbi.bridge.lanes import inverse

                self._inverse = np.zeros((self.n, self.n))
                inverse(np.ascontiguousarray(self.factor), self._inverse)
            else:
                self._inverse = banded_inverse(self.factor)
            self.solves += 1
        return self._inverse

    def lanes(self):
        """K̂'s partitioned factor (:class:`vbi.bridge.lanes.Lanes`, made on first call) for
        compiled solves whose blocks run side by side."""
        if self._lanes is None:
            from vbi.bridge.lanes import lanes_of

            self._lanes = lanes_of(self._band)
            self.factorizations += 1
        return self._lanes

    def inverse_block(self, dofs: np.ndarray) -> np.ndarray:
        """K̂⁻¹[dofs][:, dofs]: from the held inverse, else from K̂⁻¹'s columns at ``dofs``,
        solved from the factor for the DOFs not asked for before and kept (one
        multi-right-hand-side solve per call that brings new DOFs). A deck's wheels touch a
        small part of its DOFs, so this costs a fraction of the whole inverse."""
        dofs = np.asarray(dofs, dtype=np.intp)
        if self.inverse is not None:
            return self.inverse[np.ix_(dofs, dofs)]
        new = np.unique(dofs[self._column_of[dofs] < 0])
        if new.size:
            used = int((self._column_of >= 0).sum())
            if used + new.size > self._columns.shape[1]:  # grow by doubling
                grown = np.zeros((self.n, max(2 * (used + new.size), 64)), order="F")
                grown[:, :used] = self._columns[:, :used]
                self._columns = grown
            rhs = np.zeros((self.n, new.size), order="F")
            rhs[new, np.arange(new.size)] = 1.0
            self._column_of[new] = used + np.arange(new.size)
            self._columns[:, used : used + new.size] = self.solve(rhs)
        return self._columns[dofs][:, self._column_of[dofs]]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K̂⁻¹ rhs by the banded factor (rhs (n,) or (n, k))."""
        self.solves += 1
        x, info = lapack.dpbtrs(self.factor, rhs, lower=0)
        if info != 0:  # pragma: no cover - LAPACK argument error
            raise RuntimeError(f"dpbtrs failed ({info})")
        return x


class DiagonalBridgeSolver:
    """K̂ diagonal: K̂⁻¹ = diag(1 / K̂_ii); a solve scales each row (no factorisation)."""

    name = "diagonal"
    predicts_by_inverse = True

    def __init__(self, Khat: sp.spmatrix):
        Khat = sp.csr_matrix(Khat)
        d = Khat.diagonal()
        if abs(Khat - sp.diags(d)).sum() != 0.0:
            raise ValueError("DiagonalBridgeSolver needs a diagonal effective matrix")
        if not (d > 0).all():
            raise np.linalg.LinAlgError("effective bridge matrix not positive definite")
        self.n = d.size
        self.factorizations = 0
        self.solves = 0
        self.inverse_diagonal = 1.0 / d
        self.inverse = np.diag(self.inverse_diagonal)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K̂⁻¹ rhs = rhs / K̂_ii (rhs (n,) or (n, k))."""
        self.solves += 1
        rhs = np.asarray(rhs)
        scale = self.inverse_diagonal if rhs.ndim == 1 else self.inverse_diagonal[:, None]
        return rhs * scale


def banded_or_dense(Khat: sp.spmatrix, half_bandwidth: int):
    """The measured rule: dense up to :data:`DENSE_LIMIT` DOFs, banded above."""
    if Khat.shape[0] <= DENSE_LIMIT:
        return DenseBridgeSolver(Khat)
    return BandedBridgeSolver(Khat, half_bandwidth)


def deck_solver(Khat: sp.spmatrix):
    """The measured rule of the deck kinds (plates, grillages): :func:`banded_or_dense` on
    K̂'s own half-bandwidth (the decks number their DOFs across the deck fastest). On a
    3,360-DOF plate one banded solve took 0.45 ms against 1.4–5 ms for SuperLU
    (``scipy.sparse.linalg.splu``, MMD/COLAMD/natural orderings), so no sparse LU strategy.
    K̂⁻¹ is not held: the Lagrange kernel asks only for the columns at the DOFs the wheels
    touch (:meth:`BandedBridgeSolver.inverse_block`)."""
    coo = sp.coo_matrix(Khat)
    kd = int(np.abs(coo.row - coo.col).max()) if coo.nnz else 0
    if Khat.shape[0] <= DENSE_LIMIT:
        return DenseBridgeSolver(Khat)
    return BandedBridgeSolver(Khat, kd, hold_inverse=False)
