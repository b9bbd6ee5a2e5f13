"""Block maxima, extreme-value fits, return levels and the assessment DAF.

For a load effect (a sensor's moment, say) the events of a day give the day's maximum, of
the static response and of the dynamic one (each in the sense of the event's static
extreme: the magnitude of a sagging moment, of a downward deflection). The block maxima
are fitted by maximum likelihood (``scipy.stats.gumbel_r.fit`` or
``scipy.stats.genextreme.fit``, the latter started from the Gumbel fit). With ``n`` blocks
per year, the value of return period ``R`` years is the block-maximum quantile of
exceedance probability ``1 / (n R)``: ``x_R = F⁻¹(1 − 1/(n R))`` (the Eurocode's
characteristic traffic load effects are those of about 1,000 years, 10 % in 100 years).

The **assessment DAF** is ``x_R(dynamic) / x_R(static)`` (Caprani, González, Rattigan &
OBrien 2012; Enright & OBrien 2013: the DAF to apply to the characteristic static effect).
Its confidence interval is a paired bootstrap over blocks (Efron & Tibshirani 1993, ch. 13,
percentile interval): days are resampled with replacement, both series refitted with the
same days (their dependence kept), the ratio recomputed. A series whose maxima are all
equal (a stream of identical trucks) is a point mass: its return level is that value.
Plain numpy and scipy; no input layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["Fit", "assessment_daf", "block_maxima", "fit_maxima", "return_level"]

DISTRIBUTIONS = {"gumbel": stats.gumbel_r, "gev": stats.genextreme}


def block_maxima(values: np.ndarray, blocks: np.ndarray, n_blocks: int) -> np.ndarray:
    """Largest of ``values`` in each block ``0 … n_blocks − 1`` (NaN: a block without values).

    NaN values are ignored; values whose block lies outside the range are left out.
    """
    values = np.asarray(values, float)
    blocks = np.asarray(blocks, int)
    keep = (blocks >= 0) & (blocks < n_blocks) & ~np.isnan(values)
    out = np.full(n_blocks, -np.inf)
    np.maximum.at(out, blocks[keep], values[keep])
    out[np.isneginf(out)] = np.nan
    return out


@dataclass(frozen=True)
class Fit:
    """A fitted block-maximum distribution.

    Attributes
    ----------
    distribution : str
        ``gumbel``, ``gev`` or ``point`` (all maxima equal).
    params : tuple of float
        scipy's parameters: (loc, scale) for Gumbel, (c, loc, scale) for GEV (scipy's sign
        of c: c > 0 is a bounded upper tail), (value,) for a point mass.
    n : int
        Number of maxima.
    """

    distribution: str
    params: tuple[float, ...]
    n: int

    def ppf(self, q: np.ndarray | float) -> np.ndarray:
        if self.distribution == "point":
            return np.full(np.shape(q), self.params[0])
        return DISTRIBUTIONS[self.distribution].ppf(q, *self.params)

    def cdf(self, x: np.ndarray | float) -> np.ndarray:
        if self.distribution == "point":
            return (np.asarray(x) >= self.params[0]).astype(float)
        return DISTRIBUTIONS[self.distribution].cdf(x, *self.params)


def fit_maxima(maxima: np.ndarray, distribution: str = "gumbel") -> Fit:
    """Maximum-likelihood fit of ``maxima`` (NaN ignored)."""
    x = np.asarray(maxima, float)
    x = x[~np.isnan(x)]
    if len(x) == 0:
        raise ValueError("no block maxima to fit")
    if len(x) < 3:
        raise ValueError(f"{len(x)} block maxima are too few for a fit (at least 3)")
    if np.ptp(x) <= 1e-12 * max(np.max(np.abs(x)), 1e-300):
        return Fit("point", (float(x[0]),), len(x))
    loc, scale = stats.gumbel_r.fit(x)
    if distribution == "gumbel":
        return Fit("gumbel", (float(loc), float(scale)), len(x))
    if distribution != "gev":
        raise ValueError(f"unknown distribution {distribution!r}")
    c, loc, scale = stats.genextreme.fit(x, 0.0, loc=loc, scale=scale)
    return Fit("gev", (float(c), float(loc), float(scale)), len(x))


def return_level(fit: Fit, return_period_years: float, blocks_per_year: float) -> float:
    """The value of ``return_period_years`` years with ``blocks_per_year`` blocks a year."""
    p = 1.0 / (return_period_years * blocks_per_year)
    return float(fit.ppf(1.0 - p))


def assessment_daf(
    static: np.ndarray,
    dynamic: np.ndarray,
    distribution: str,
    return_period_years: float,
    blocks_per_year: float,
    bootstrap: int = 500,
    confidence: float = 0.95,
    seed: int | np.random.SeedSequence = 0,
) -> dict:
    """Characteristic static and dynamic values, their ratio and its bootstrap interval.

    Parameters
    ----------
    static, dynamic : ndarray
        Block maxima (the same blocks; NaN blocks, those without events, are left out).
    bootstrap : int
        Resamples for the interval.
    confidence : float
        Two-sided level of the percentile interval.
    seed : int or SeedSequence
        Of the resampling (recorded by the caller).
    """
    static = np.asarray(static, float)
    dynamic = np.asarray(dynamic, float)
    keep = ~(np.isnan(static) | np.isnan(dynamic))
    static, dynamic = static[keep], dynamic[keep]
    fs, fd = fit_maxima(static, distribution), fit_maxima(dynamic, distribution)
    xs = return_level(fs, return_period_years, blocks_per_year)
    xd = return_level(fd, return_period_years, blocks_per_year)
    rng = np.random.default_rng(seed)
    ratios = []
    for _ in range(bootstrap):
        pick = rng.integers(0, len(static), len(static))
        try:
            bs = return_level(
                fit_maxima(static[pick], distribution), return_period_years, blocks_per_year
            )
            bd = return_level(
                fit_maxima(dynamic[pick], distribution), return_period_years, blocks_per_year
            )
        except ValueError:
            continue
        ratios.append(bd / bs)
    alpha = 0.5 * (1.0 - confidence)
    lo, hi = (
        (float(np.quantile(ratios, alpha)), float(np.quantile(ratios, 1 - alpha)))
        if ratios
        else (float("nan"), float("nan"))
    )
    return {
        "blocks": len(static),
        "static_fit": {"distribution": fs.distribution, "params": list(fs.params)},
        "dynamic_fit": {"distribution": fd.distribution, "params": list(fd.params)},
        "characteristic_static": xs,
        "characteristic_dynamic": xd,
        "assessment_daf": xd / xs,
        "ci": [lo, hi],
        "confidence": confidence,
        "bootstrap": len(ratios),
    }
