"""Rayleigh damping C = α M + β K.

The modal damping ratio of mode k is ζ_k = α / (2 ω_k) + β ω_k / 2. Asking for the ratio ζ
at two modes i, j gives the two equations whose solution is

    α = 2 ζ ω_i ω_j / (ω_i + ω_j),    β = 2 ζ / (ω_i + ω_j).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["modal_damping_ratios", "rayleigh_coefficients", "rayleigh_from_ratio"]


def rayleigh_from_ratio(ratio: float, omega_i: float, omega_j: float) -> tuple[float, float]:
    """(α 1/s, β s) giving damping ``ratio`` at angular frequencies ω_i, ω_j (rad/s, > 0)."""
    if not (omega_i > 0 and omega_j > 0):
        raise ValueError(f"Rayleigh damping needs positive frequencies, got {omega_i}, {omega_j}")
    total = omega_i + omega_j
    return 2 * ratio * omega_i * omega_j / total, 2 * ratio / total


def modal_damping_ratios(alpha: float, beta: float, omega: np.ndarray) -> np.ndarray:
    """Damping ratio ζ = α/(2ω) + βω/2 at angular frequencies ``omega`` (rad/s)."""
    omega = np.asarray(omega, dtype=float)
    return alpha / (2 * omega) + beta * omega / 2


def rayleigh_coefficients(
    damping: Any,
    angular_frequencies: Callable[[int], np.ndarray],
) -> tuple[float, float]:
    """(α 1/s, β s) of a damping spec.

    Parameters
    ----------
    damping : object or None
        A ratio spec (``ratio``, ``modes``: 1-based) or a Rayleigh spec (``alpha``, ``beta``);
        None (and ``ratio: 0``) is no damping.
    angular_frequencies : callable
        ``angular_frequencies(n)`` returns the n lowest ω (rad/s); called only for a ratio.
    """
    if damping is None:
        return 0.0, 0.0
    if not hasattr(damping, "ratio"):  # given as alpha, beta
        return damping.alpha, damping.beta
    if damping.ratio == 0:
        return 0.0, 0.0
    i, j = damping.modes
    omega = angular_frequencies(max(i, j))
    return rayleigh_from_ratio(damping.ratio, float(omega[i - 1]), float(omega[j - 1]))
