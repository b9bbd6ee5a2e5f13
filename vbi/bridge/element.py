"""The Euler–Bernoulli beam element: Hermite cubic shape functions and element matrices.

An element of length h (m) has the DOFs (w1, θ1, w2, θ2): end displacements (m, positive up)
and rotations θ = dw/dx (rad). With ξ = (x − x1)/h in [0, 1] the displacement is

    w(x) = N1 w1 + N2 θ1 + N3 w2 + N4 θ2,
    N1 = 1 − 3ξ² + 2ξ³,   N2 = h (ξ − 2ξ² + ξ³),   N3 = 3ξ² − 2ξ³,   N4 = h (ξ³ − ξ²),

which reproduces any cubic exactly. Stiffness K_e = ∫ EI N''ᵀ N'' dx and consistent mass
M_e = ∫ m Nᵀ N dx (EI and m constant on the element) are the closed forms below. Every function
is vectorised over elements or points.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mass_matrices", "shape_functions", "stiffness_matrices"]


def shape_functions(xi: np.ndarray, h: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Hermite shape functions (or their x-derivatives) at local coordinates ``xi``.

    Parameters
    ----------
    xi : ndarray, shape (n,)
        Local coordinate (x − x1)/h in [0, 1] (dimensionless).
    h : ndarray, shape (n,)
        Length of the element each point lies in (m).
    derivative : {0, 1, 2, 3}
        Order of the derivative with respect to x.

    Returns
    -------
    ndarray, shape (n, 4)
        Weights of (w1, θ1, w2, θ2); units m^-derivative for the w columns and
        m^(1-derivative) for the θ columns.
    """
    xi = np.asarray(xi, dtype=float)
    h = np.broadcast_to(np.asarray(h, dtype=float), xi.shape)
    one = np.ones_like(xi)
    if derivative == 0:
        xi2, xi3 = xi**2, xi**3  # each power once (the same values as in every term)
        cols = (
            1 - 3 * xi2 + 2 * xi3,
            h * (xi - 2 * xi2 + xi3),
            3 * xi2 - 2 * xi3,
            h * (xi3 - xi2),
        )
    elif derivative == 1:
        xi2 = xi**2
        cols = (
            (6 * xi2 - 6 * xi) / h,
            1 - 4 * xi + 3 * xi2,
            (6 * xi - 6 * xi2) / h,
            3 * xi2 - 2 * xi,
        )
    elif derivative == 2:
        cols = (
            (12 * xi - 6) / h**2,
            (6 * xi - 4) / h,
            (6 - 12 * xi) / h**2,
            (6 * xi - 2) / h,
        )
    elif derivative == 3:
        cols = (12 * one / h**3, 6 * one / h**2, -12 * one / h**3, 6 * one / h**2)
    else:
        raise ValueError(f"derivative must be 0, 1, 2 or 3, got {derivative!r}")
    return np.stack(cols, axis=-1)


def stiffness_matrices(EI: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Element bending stiffness matrices.

    Parameters
    ----------
    EI : ndarray, shape (n_elements,)
        Flexural rigidity (N m²).
    h : ndarray, shape (n_elements,)
        Element lengths (m).

    Returns
    -------
    ndarray, shape (n_elements, 4, 4)
        K_e in the DOF order (w1, θ1, w2, θ2); N/m, N/rad, N m/rad blocks.
    """
    EI = np.asarray(EI, dtype=float)[:, None, None]
    h = np.asarray(h, dtype=float)[:, None, None]
    o = np.ones_like(h)
    k = np.block(
        [
            [12 * o, 6 * h, -12 * o, 6 * h],
            [6 * h, 4 * h**2, -6 * h, 2 * h**2],
            [-12 * o, -6 * h, 12 * o, -6 * h],
            [6 * h, 2 * h**2, -6 * h, 4 * h**2],
        ]
    )
    return EI / h**3 * k


def mass_matrices(mass_per_length: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Consistent element mass matrices.

    Parameters
    ----------
    mass_per_length : ndarray, shape (n_elements,)
        Mass per unit length (kg/m).
    h : ndarray, shape (n_elements,)
        Element lengths (m).

    Returns
    -------
    ndarray, shape (n_elements, 4, 4)
        M_e in the DOF order (w1, θ1, w2, θ2) (kg, kg m, kg m² blocks).
    """
    m = np.asarray(mass_per_length, dtype=float)[:, None, None]
    h = np.asarray(h, dtype=float)[:, None, None]
    o = np.ones_like(h)
    k = np.block(
        [
            [156 * o, 22 * h, 54 * o, -13 * h],
            [22 * h, 4 * h**2, 13 * h, -3 * h**2],
            [54 * o, 13 * h, 156 * o, -22 * h],
            [-13 * h, -3 * h**2, -22 * h, 4 * h**2],
        ]
    )
    return m * h / 420 * k
