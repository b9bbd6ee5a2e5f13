"""Marginal distributions of the traffic model and their joint sampling (Gaussian copula).

Every random truck property (gross weight, speed, each axle spacing) has a marginal
distribution, optionally truncated to [low, high]; properties of one class may be correlated
through a Gaussian copula (Nelsen 2006, *An Introduction to Copulas*, §2.3): standard normals
Z with the user's correlation matrix R are drawn, U = Φ(Z), and each property is the
inverse CDF of its marginal at U. The marginals are exact (the copula changes only the
dependence), a truncated marginal is sampled by inversion (no rejection), and the given
correlation is that of the normal scores (for monotone transforms close to Spearman's rank
correlation times 6/π · asin(r/2)). Plain numpy/scipy; no input layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["Marginal", "correlated_uniforms", "dirichlet_shares"]

#: Marginal kinds and their parameters.
KINDS = {
    "fixed": ("value",),
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("mean", "std"),
    "mixture": ("weights", "means", "stds"),
}


@dataclass(frozen=True)
class Marginal:
    """One property's distribution.

    Attributes
    ----------
    kind : str
        ``fixed`` (``value``), ``uniform`` (on [low, high]), ``normal`` (``mean``, ``std``),
        ``lognormal`` (``mean`` and ``std`` of the variable itself, not of its log), or
        ``mixture`` (normal components: ``weights``, ``means``, ``stds``; e.g. the bimodal
        gross weight of unloaded and loaded trucks).
    params : dict
    low, high : float or None
        Truncation bounds (for ``uniform`` the support itself).
    """

    kind: str
    params: dict
    low: float | None = None
    high: float | None = None

    def _frozen(self):
        p = self.params
        if self.kind == "normal":
            return stats.norm(p["mean"], p["std"])
        if self.kind == "lognormal":
            sigma2 = math.log1p((p["std"] / p["mean"]) ** 2)
            mu = math.log(p["mean"]) - 0.5 * sigma2
            return stats.lognorm(math.sqrt(sigma2), scale=math.exp(mu))
        if self.kind == "uniform":
            return stats.uniform(p["low"], p["high"] - p["low"])
        raise ValueError(f"no frozen distribution for {self.kind!r}")

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """The untruncated CDF at ``x``."""
        x = np.asarray(x, float)
        if self.kind == "fixed":
            return (x >= self.params["value"]).astype(float)
        if self.kind == "mixture":
            p = self.params
            w = np.asarray(p["weights"], float) / np.sum(p["weights"])
            return sum(
                wk * stats.norm.cdf(x, m, s)
                for wk, m, s in zip(w, p["means"], p["stds"], strict=True)
            )
        return self._frozen().cdf(x)

    def _ppf(self, u: np.ndarray) -> np.ndarray:
        if self.kind == "mixture":
            p = self.params
            lo = min(m - 10 * s for m, s in zip(p["means"], p["stds"], strict=True))
            hi = max(m + 10 * s for m, s in zip(p["means"], p["stds"], strict=True))
            grid = np.linspace(lo, hi, 20001)
            return np.interp(u, self.cdf(grid), grid)
        return self._frozen().ppf(u)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """The (truncated) inverse CDF at ``u`` in (0, 1)."""
        u = np.asarray(u, float)
        if self.kind == "fixed":
            return np.full(u.shape, float(self.params["value"]))
        f_lo = float(self.cdf(self.low)) if self.low is not None else 0.0
        f_hi = float(self.cdf(self.high)) if self.high is not None else 1.0
        x = self._ppf(f_lo + u * (f_hi - f_lo))
        if self.low is not None or self.high is not None:  # round-off at the bounds
            x = np.clip(x, self.low, self.high)
        return x

    def sample(self, u: np.ndarray) -> np.ndarray:
        """Values at the uniforms ``u`` (inversion)."""
        return self.ppf(u)

    def mean(self) -> float:
        """The (truncated) mean."""
        if self.kind == "fixed":
            return float(self.params["value"])
        if self.kind == "mixture":  # quadrature of the inverse CDF
            u = (np.arange(100000) + 0.5) / 100000
            return float(np.mean(self.ppf(u)))
        lo = -np.inf if self.low is None else self.low
        hi = np.inf if self.high is None else self.high
        return float(self._frozen().expect(lb=lo, ub=hi, conditional=True))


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
