"""Natural frequencies and mass-normalised mode shapes: K φ = ω² M φ.

Small systems (up to :data:`DENSE_LIMIT` DOFs) use the dense symmetric generalised solver
``scipy.linalg.eigh`` (on M φ = μ K φ, μ = 1/ω², when K is positive definite, which keeps the
low modes accurate; on K φ = ω² M φ when K is singular); larger ones use ARPACK ``eigsh`` in
shift-invert mode about σ = 0 (K must then be non-singular, which a restrained bridge is).
Shapes are scaled to φᵀ M φ = 1 and signed so that their largest entry among ``sign_dofs``
(the w DOFs) is positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

__all__ = ["DENSE_LIMIT", "Modes", "natural_modes"]

#: Systems with at most this many DOFs are solved densely.
DENSE_LIMIT = 600


@dataclass(frozen=True, eq=False)
class Modes:
    """The lowest modes of a structure.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (n,)
        Natural frequencies, ascending (Hz).
    shapes : ndarray, shape (ndof, n)
        Mode shapes, mass-normalised (φᵀ M φ = 1; units of DOF / sqrt(kg)).
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray

    @property
    def angular_frequencies(self) -> np.ndarray:
        """ω = 2π f (rad/s)."""
        return 2 * np.pi * self.frequencies_hz


def _dense(K: sp.spmatrix, M: sp.spmatrix, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Lowest n eigenpairs; as the largest of M φ = μ K φ (μ = 1/ω²) when K is definite.

    The inverse form keeps the low frequencies accurate to round-off relative to
    themselves; the direct form loses about ε ω_max²/ω² (1e-4 for 300 beam elements).
    """
    Kd, Md = K.toarray(), M.toarray()
    ndof = Kd.shape[0]
    try:
        mu, vectors = la.eigh(Md, Kd, subset_by_index=[ndof - n, ndof - 1])
    except la.LinAlgError:  # K singular (a free beam): the direct form
        return la.eigh(Kd, Md, subset_by_index=[0, n - 1])
    return 1.0 / mu[::-1], vectors[:, ::-1]


def _sparse(K: sp.spmatrix, M: sp.spmatrix, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Lowest n eigenpairs by ARPACK in shift-invert mode about σ = 0.

    The Lanczos start vector is fixed (a seeded pseudo-random vector, generic so that no mode
    is missed): ARPACK's own default is random, which made the frequencies, the Rayleigh
    damping built on them and so every result vary in the 4th digit between identical runs.
    """
    import scipy.sparse.linalg as spla  # lazy: start-up time

    start = np.random.default_rng(20261218).uniform(-1.0, 1.0, K.shape[0])
    values, vectors = spla.eigsh(K.tocsc(), k=n, M=M.tocsc(), sigma=0.0, which="LM", v0=start)
    order = np.argsort(values)
    return values[order], vectors[:, order]


def natural_modes(
    K: sp.spmatrix,
    M: sp.spmatrix,
    n: int,
    sign_dofs: np.ndarray | None = None,
    method: str = "auto",
) -> Modes:
    """The ``n`` lowest natural modes of (K, M).

    Parameters
    ----------
    K, M : sparse matrix, shape (ndof, ndof)
        Symmetric stiffness (positive semi-definite) and mass (positive definite).
    n : int
        Number of modes, 1 <= n <= ndof.
    sign_dofs : ndarray of int, optional
        DOFs whose largest-magnitude entry is made positive in each shape (default: all).
    method : {"auto", "dense", "sparse"}
        "auto" is dense up to :data:`DENSE_LIMIT` DOFs, sparse shift-invert above.

    Returns
    -------
    Modes
        Rigid-body modes (round-off eigenvalues <= 0) get frequency 0.
    """
    ndof = K.shape[0]
    if not 1 <= n <= ndof:
        raise ValueError(f"number of modes must be in [1, {ndof}] (the DOFs), got {n}")
    if method not in ("auto", "dense", "sparse"):
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    dense = method == "dense" or (method == "auto" and ndof <= DENSE_LIMIT) or n >= ndof - 1
    solve = _dense if dense else _sparse
    values, vectors = solve(K, M, n)
    vectors = vectors / np.sqrt(np.einsum("ij,ij->j", vectors, M @ vectors))
    rows = np.arange(ndof) if sign_dofs is None else np.asarray(sign_dofs)
    if rows.size:
        peak = rows[np.abs(vectors[rows]).argmax(axis=0)]
        vectors = vectors * np.sign(vectors[peak, np.arange(n)])
    frequencies = np.sqrt(np.clip(values, 0.0, None)) / (2 * np.pi)
    return Modes(frequencies, vectors)
