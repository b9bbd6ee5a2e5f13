"""Joint sampling of a truck's properties: a Gaussian copula over their marginals.

Every random truck property (gross weight, speed, each axle spacing) has a marginal
distribution (:class:`vbi.distributions.Marginal`, the one studies use too), optionally
truncated to [low, high]; properties of one class may be correlated through a Gaussian
copula (Nelsen 2006, *An Introduction to Copulas*, §2.3): standard normals Z with the user's
correlation matrix R are drawn, U = Φ(Z), and each property is the inverse CDF of its
marginal at U. The marginals are exact (the copula changes only the dependence), a truncated
marginal is sampled by inversion (no rejection), and the given correlation is that of the
normal scores (for monotone transforms close to Spearman's rank correlation times
6/π · asin(r/2)). Plain numpy/scipy; no input layer.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from vbi.distributions import Marginal

__all__ = ["Marginal", "correlated_uniforms", "dirichlet_shares"]


def correlated_uniforms(rng: np.random.Generator, n: int, correlation: np.ndarray) -> np.ndarray:
    """``n`` rows of uniforms on (0, 1) whose normal scores have ``correlation`` (k × k)."""
    corr = np.asarray(correlation, float)
    k = corr.shape[0]
    z = rng.standard_normal((n, k))
    if k and not np.allclose(corr, np.eye(k)):
        z = z @ np.linalg.cholesky(corr).T
    return stats.norm.cdf(z)


def dirichlet_shares(
    rng: np.random.Generator, n: int, mean: np.ndarray, concentration: float | None
) -> np.ndarray:
    """``n`` axle-load share vectors (each sums to 1) of the given ``mean``.

    A Dirichlet of parameters ``concentration · mean``: share i has mean ``mean[i]`` and
    variance ``mean[i] (1 − mean[i]) / (concentration + 1)``; None: the mean for every truck.
    """
    mean = np.asarray(mean, float)
    mean = mean / mean.sum()
    if concentration is None:
        return np.tile(mean, (n, 1))
    return rng.dirichlet(concentration * mean, size=n)
