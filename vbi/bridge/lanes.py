"""A banded SPD solve in independent lanes: the partitioned (Schur complement) method.

The substitutions of a banded Cholesky solve are one long recurrence: each unknown waits for
the one before it, so a solve costs the latency of the chain (about 12 ns a DOF on this
machine, 24 µs at 2,000 DOFs with a half-bandwidth of 3; LAPACK's ``dpbtrs`` 47 µs), not its
arithmetic. Cut the DOFs into P blocks separated by separators of kd DOFs (kd the half-
bandwidth): no block then touches another, and in the separators' Schur complement

    A = [[A_B, B], [Bᵀ, C]],   A_B = blockdiag(A_1 … A_P),
    S = C − Bᵀ A_B⁻¹ B,   x_s = S⁻¹ (b_s − Bᵀ A_B⁻¹ b_B),   x_B = A_B⁻¹ b_B − W x_s,

with W = A_B⁻¹ B (held, n × 2kd) and S⁻¹ (held, (P − 1) kd square). The P blocks'
substitutions run side by side in one loop (:func:`solve`), P independent chains the
processor overlaps: about 3 × faster at 2,000 DOFs (``benchmarks/crossing.py``). This is the
classical partitioned solve of banded systems (Sameh & Kuck, "On stable parallel linear
system solvers", J. ACM 25, 1978; the SPIKE family, Polizzi & Sameh, Parallel Computing 32,
2006), exact up to round-off: ``tests/test_banded_step.py`` checks it against LAPACK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

from vbi import jit

__all__ = ["Lanes", "lanes_of", "solve"]

#: Blocks solved side by side (two AVX2 vectors of doubles a step of the loop).
LANES = 8


@dataclass(frozen=True)
class Lanes:
    """The partitioned factor of an SPD banded matrix (arrays for :func:`solve`).

    Attributes
    ----------
    factor : ndarray (L + kd, kd + 1, LANES)
        Column k of block p's Cholesky factor U_p in ``factor[k, :, p]``
        (``factor[k, kd + i - k, p] = U_p[i, k]``), L the longest block's length (the last
        takes the remainder); zeros below a shorter block's end and in the kd rows after.
    reciprocal : ndarray (L, LANES)
        1 / U_p[k, k] (1 below a block's end and in the empty lanes).
    coupling : ndarray (L, 2 kd, LANES)
        W = A_B⁻¹ B: block p's response to its left (columns 0 … kd − 1) and right separator.
    boundary : ndarray (P - 1) kd, 2 kd P)
        Bᵀ on the blocks' first and last kd entries.
    schur : ndarray ((P - 1) kd, (P - 1) kd)
        S⁻¹.
    starts, lengths : ndarray (P,)
        The first DOF and the size of each block.
    separators : ndarray ((P - 1) kd,)
        The separators' DOFs, in order.
    lanes, boundary_values, separator_values, separator_loads : ndarray
        Scratch of :func:`solve`: (L + 2 kd, LANES), (2 kd P,), (2 kd, LANES), ((P − 1) kd,).
    """

    factor: np.ndarray
    reciprocal: np.ndarray
    coupling: np.ndarray
    boundary: np.ndarray
    schur: np.ndarray
    starts: np.ndarray
    lengths: np.ndarray
    separators: np.ndarray
    lanes: np.ndarray
    boundary_values: np.ndarray
    separator_values: np.ndarray
    separator_loads: np.ndarray

    def arrays(self) -> tuple:
        """The arrays in :func:`solve`'s order."""
        return (
            self.factor,
            self.reciprocal,
            self.coupling,
            self.boundary,
            self.schur,
            self.starts,
            self.lengths,
            self.separators,
            self.lanes,
            self.boundary_values,
            self.separator_values,
            self.separator_loads,
        )


def _entries(ab: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """A[rows][:, cols] (dense) of the symmetric matrix in upper band storage ``ab``."""
    kd = ab.shape[0] - 1
    i, j = np.meshgrid(rows, cols, indexing="ij")
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    inside = hi - lo <= kd
    out = np.zeros(i.shape)
    out[inside] = ab[kd + lo[inside] - hi[inside], hi[inside]]
    return out


def lanes_of(ab: np.ndarray) -> Lanes:
    """The partitioned factor of the SPD matrix in LAPACK upper band storage ``ab``
    ((kd + 1, n), ``ab[kd + i - j, j] = A[i, j]``) in :data:`LANES` blocks, fewer where a
    block would be shorter than 4 kd (the lanes beyond them are empty: zero factor, unit
    reciprocal, never read back)."""
    kd, n = ab.shape[0] - 1, ab.shape[1]
    P = int(max(1, min(LANES, (n + kd) // (5 * kd))))
    L = (n - (P - 1) * kd) // P  # the last block takes the remainder
    starts = np.array([p * (L + kd) for p in range(P)], dtype=np.int64)
    lengths = np.array([L] * (P - 1) + [n - (P - 1) * (L + kd)], dtype=np.int64)
    rows = int(lengths[-1])
    separators = np.concatenate(
        [np.arange(s + L, s + L + kd) for s in starts[:-1]] + [np.zeros(0, dtype=np.int64)]
    ).astype(np.int64)
    ns = separators.size
    factor = np.zeros((rows + kd, kd + 1, LANES))
    reciprocal = np.ones((rows, LANES))
    coupling = np.zeros((rows, 2 * kd, LANES))
    boundary = np.zeros((ns, 2 * kd * P))
    schur = _entries(ab, separators, separators)
    for p in range(P):
        s0, m = int(starts[p]), int(lengths[p])
        band = ab[:, s0 : s0 + m].copy()
        for j in range(min(kd, m)):  # entries above the block's first row are not its own
            band[: kd - j, j] = 0.0
        U, info = lapack.dpbtrf(band, lower=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"matrix not positive definite ({info})")
        factor[:m, :, p] = U.T
        reciprocal[:m, p] = 1.0 / U[kd]
        ends = np.r_[0:kd, m - kd : m]  # the block's entries a separator touches
        B = np.zeros((m, ns))  # block p's columns of A at every separator
        sides = []
        if p > 0:
            sides.append((0, slice((p - 1) * kd, p * kd)))
        if p < P - 1:
            sides.append((kd, slice(p * kd, (p + 1) * kd)))
        for _, cols in sides:
            B[ends, cols] = _entries(ab, s0 + ends, separators[cols])
        W, info = lapack.dpbtrs(U, B, lower=0)
        for offset, cols in sides:
            coupling[:m, offset : offset + kd, p] = W[:, cols]
        schur -= B[ends].T @ W[ends]
        boundary[:, 2 * kd * p : 2 * kd * (p + 1)] = B[ends].T
    return Lanes(
        factor=factor,
        reciprocal=reciprocal,
        coupling=coupling,
        boundary=boundary,
        schur=np.linalg.inv(schur) if ns else np.zeros((0, 0)),
        starts=starts,
        lengths=lengths,
        separators=separators,
        lanes=np.zeros((rows + 2 * kd, LANES)),
        boundary_values=np.zeros(2 * kd * P),
        separator_values=np.zeros((2 * kd, LANES)),
        separator_loads=np.zeros(ns),
    )


@jit.njit
def solve(
    factor, reciprocal, coupling, boundary, schur, starts, lengths, separators, y, yb, xs, g, x
) -> None:  # fmt: skip
    """x ← A⁻¹ x in place, by the partitioned factor's arrays (:meth:`Lanes.arrays`)."""
    rows, width = factor.shape[0], factor.shape[1]
    P = starts.shape[0]  # the real blocks (the loops below run over all LANES)
    kd = width - 1
    L = rows - kd
    ns = separators.shape[0]
    for p in range(P):  # the blocks' right-hand sides side by side, zero guard rows around
        s0 = starts[p]
        m = lengths[p]
        for k in range(m):
            y[kd + k, p] = x[s0 + k]
        for k in range(m, L):
            y[kd + k, p] = 0.0
    if kd == 3:  # the beam's band: the recurrences written out
        for k in range(L):
            for p in range(LANES):
                y[k + 3, p] = (
                    y[k + 3, p]
                    - factor[k, 0, p] * y[k, p]
                    - factor[k, 1, p] * y[k + 1, p]
                    - factor[k, 2, p] * y[k + 2, p]
                ) * reciprocal[k, p]
        for k in range(L - 1, -1, -1):
            for p in range(LANES):
                y[k + 3, p] = (
                    y[k + 3, p]
                    - factor[k + 3, 0, p] * y[k + 6, p]
                    - factor[k + 2, 1, p] * y[k + 5, p]
                    - factor[k + 1, 2, p] * y[k + 4, p]
                ) * reciprocal[k, p]
    else:
        for k in range(L):
            for p in range(LANES):
                s = y[kd + k, p]
                for q in range(kd, 0, -1):
                    s -= factor[k, kd - q, p] * y[kd + k - q, p]
                y[kd + k, p] = s * reciprocal[k, p]
        for k in range(L - 1, -1, -1):
            for p in range(LANES):
                s = y[kd + k, p]
                for q in range(kd, 0, -1):
                    s -= factor[k + q, kd - q, p] * y[kd + k + q, p]
                y[kd + k, p] = s * reciprocal[k, p]
    if ns:
        for p in range(P):  # the separators from the blocks' ends
            m = lengths[p]
            for q in range(kd):
                yb[2 * kd * p + q] = y[kd + q, p]
                yb[2 * kd * p + kd + q] = y[m + q, p]
        for i in range(ns):  # separator i // kd touches blocks i // kd and i // kd + 1 only
            s = x[separators[i]]
            c0 = 2 * kd * (i // kd)
            for c in range(c0, c0 + 4 * kd):
                s -= boundary[i, c] * yb[c]
            g[i] = s
        for p in range(P):
            for q in range(kd):
                xs[q, p] = 0.0
                xs[kd + q, p] = 0.0
        for i in range(ns):
            s = 0.0
            for c in range(ns):
                s += schur[i, c] * g[c]
            x[separators[i]] = s
            p = i // kd
            q = i % kd
            xs[kd + q, p] = s  # the right separator of block p
            xs[q, p + 1] = s  # the left separator of block p + 1
        if kd == 3:
            for k in range(L):
                for p in range(LANES):
                    y[k + 3, p] -= (
                        coupling[k, 0, p] * xs[0, p]
                        + coupling[k, 1, p] * xs[1, p]
                        + coupling[k, 2, p] * xs[2, p]
                        + coupling[k, 3, p] * xs[3, p]
                        + coupling[k, 4, p] * xs[4, p]
                        + coupling[k, 5, p] * xs[5, p]
                    )
        else:
            for k in range(L):
                for p in range(LANES):
                    s = y[kd + k, p]
                    for c in range(2 * kd):
                        s -= coupling[k, c, p] * xs[c, p]
                    y[kd + k, p] = s
    for p in range(P):
        s0 = starts[p]
        m = lengths[p]
        for k in range(m):
            x[s0 + k] = y[kd + k, p]


@jit.njit
def inverse(factor, X) -> None:
    """X ← K̂⁻¹ (n, n), X zero on entry, from the upper band factor (kd + 1, n) of K̂ = UᵀU:
    the substitutions Uᵀ Y = I and U X = Y row by row, as
    :func:`vbi.bridge.solvers.banded_inverse` does with one numpy product a row."""
    kd = factor.shape[0] - 1
    n = factor.shape[1]
    for j in range(n):  # Uᵀ Y = I: Y[j] = (e_j − Σ_r U[j−r, j] Y[j−r]) / U[j, j]
        X[j, j] = 1.0
        for r in range(1, min(kd, j) + 1):
            u = factor[kd - r, j]
            row = X[j - r]
            out = X[j]
            for c in range(j - r + 1):
                out[c] -= u * row[c]
        d = factor[kd, j]
        out = X[j]
        for c in range(j + 1):
            out[c] /= d
    for i in range(n - 1, -1, -1):  # U X = Y: X[i] = (Y[i] − Σ_r U[i, i+r] X[i+r]) / U[i, i]
        out = X[i]
        for r in range(1, min(kd, n - 1 - i) + 1):
            u = factor[kd - r, i + r]
            row = X[i + r]
            for c in range(n):
                out[c] -= u * row[c]
        d = factor[kd, i]
        for c in range(n):
            out[c] /= d
