"""Probability distributions of random inputs, for study files and traffic files alike.

A :class:`Marginal` is one random number's law: ``fixed``, ``uniform``, ``normal``,
``lognormal`` (``mean`` and ``std`` of the variable itself) or ``mixture`` (of normals),
optionally truncated to [low, high]. It is sampled by **inversion**: a value is the
(truncated) inverse CDF at a uniform u on (0, 1),

    x = F⁻¹(F(low) + u (F(high) − F(low))),

which is the truncated law exactly, takes one uniform a value (so a stream of draws never
depends on how many were rejected), never fails, and lets correlated uniforms (a Gaussian
copula, :mod:`vbi.traffic.distributions`) drive several marginals. ``vbi batch`` draws its
random study keys this way (:meth:`Marginal.draw`), ``vbi traffic`` its truck properties
(:meth:`Marginal.sample`). The specs that read these from files are
:mod:`vbi.input.distributions`. Plain numpy/scipy; no input layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["KINDS", "Marginal"]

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

    def _log_parameters(self) -> tuple[float, float]:
        """(mu, sigma) of a lognormal's logarithm."""
        p = self.params
        sigma2 = math.log1p((p["std"] / p["mean"]) ** 2)
        return math.log(p["mean"]) - 0.5 * sigma2, math.sqrt(sigma2)

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """The untruncated CDF at ``x`` (the operations of ``scipy.stats``, without its
        per-call overhead: a study draws one value at a time)."""
        x = np.asarray(x, float)
        p = self.params
        if self.kind == "fixed":
            return (x >= p["value"]).astype(float)
        if self.kind == "normal":
            return ndtr((x - p["mean"]) / p["std"])
        if self.kind == "lognormal":
            mu, sigma = self._log_parameters()
            with np.errstate(divide="ignore", invalid="ignore"):
                z = np.log(x / math.exp(mu)) / sigma
            return np.where(x > 0, ndtr(z), 0.0)
        if self.kind == "uniform":
            return np.clip((x - p["low"]) / (p["high"] - p["low"]), 0.0, 1.0)
        w = np.asarray(p["weights"], float) / np.sum(p["weights"])  # mixture
        return sum(
            wk * ndtr((np.asarray(x, float) - m) / s)
            for wk, m, s in zip(w, p["means"], p["stds"], strict=True)
        )

    def _ppf(self, u: np.ndarray) -> np.ndarray:
        if self.kind == "mixture":
            p = self.params
            lo = min(m - 10 * s for m, s in zip(p["means"], p["stds"], strict=True))
            hi = max(m + 10 * s for m, s in zip(p["means"], p["stds"], strict=True))
            grid = np.linspace(lo, hi, 20001)
            return np.interp(u, self.cdf(grid), grid)
        p = self.params
        if self.kind == "normal":
            return ndtri(u) * p["std"] + p["mean"]
        if self.kind == "lognormal":
            mu, sigma = self._log_parameters()
            return np.exp(sigma * ndtri(u)) * math.exp(mu)
        return u * (p["high"] - p["low"]) + p["low"]  # uniform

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

    def draw(self, rng: np.random.Generator) -> float:
        """One value, from one uniform u of ``rng`` (inversion; ``rng.random()``, so a
        uniform draws what ``rng.uniform(low, high)`` would; the u = 0 that it returns with
        probability 2⁻⁵³ is taken as 2⁻⁵⁴, inside the open interval)."""
        u = rng.random()
        return float(self.ppf(u if u > 0.0 else 2.0**-54))

    def mass(self) -> float:
        """The probability the untruncated law puts in [low, high]."""
        f_lo = float(self.cdf(self.low)) if self.low is not None else 0.0
        f_hi = float(self.cdf(self.high)) if self.high is not None else 1.0
        return f_hi - f_lo

    def mean(self) -> float:
        """The (truncated) mean, in closed form but for a mixture (Johnson, Kotz &
        Balakrishnan 1994, *Continuous Univariate Distributions* 1, §10.1 and §14.5)."""
        p = self.params
        if self.kind == "fixed":
            return float(p["value"])
        if self.kind == "uniform":
            return 0.5 * (p["low"] + p["high"])
        if self.kind == "mixture":  # quadrature of the inverse CDF
            u = (np.arange(100000) + 0.5) / 100000
            return float(np.mean(self.ppf(u)))
        if self.kind == "normal":
            m, sd = p["mean"], p["std"]
            a = -np.inf if self.low is None else (self.low - m) / sd
            b = np.inf if self.high is None else (self.high - m) / sd
            if self.low is None and self.high is None:
                return float(m)
            pdf = _normal_pdf
            return float(m + sd * (pdf(a) - pdf(b)) / (ndtr(b) - ndtr(a)))
        mu, sigma = self._log_parameters()  # lognormal
        if self.low is None and self.high is None:
            return float(p["mean"])
        la = -np.inf if self.low is None or self.low <= 0 else (math.log(self.low) - mu) / sigma
        lb = np.inf if self.high is None else (math.log(self.high) - mu) / sigma
        part = ndtr(lb - sigma) - ndtr(la - sigma)
        return float(p["mean"] * part / (ndtr(lb) - ndtr(la)))


def _normal_pdf(z: float) -> float:
    """The standard normal density (as ``scipy.stats.norm.pdf``; 0 at ±inf)."""
    return float(np.exp(-(z**2) / 2.0) / np.sqrt(2 * np.pi))


def ndtr(x):
    """The standard normal CDF (``scipy.special.ndtr``, imported on first use: scipy.special
    and scipy.stats cost a study's start-up 0.3 s and most studies draw no normal values)."""
    from scipy.special import ndtr as f

    return f(x)


def ndtri(u):
    """Its inverse (``scipy.special.ndtri``, imported on first use)."""
    from scipy.special import ndtri as f

    return f(u)
