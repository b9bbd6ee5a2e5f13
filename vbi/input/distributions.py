"""Distribution specs: the random numbers of study files and traffic files, as written.

One set of specs for both (a study's ``random.keys``, a traffic file's weights, spacings,
speeds and headways)::

    {distribution: fixed, value: 22.0}
    {distribution: uniform, low: -20, high: -10}
    {distribution: normal, mean: 22, std: 2, low: 16, high: 28}     # low/high optional
    {distribution: lognormal, mean: 86, std: 80, low: 2}           # of the variable itself
    {distribution: mixture, weights: [0.3, 0.7], means: [1.6e5, 3.6e5], stds: [2.5e4, 4.5e4]}
    {distribution: choice, values: [A, B], weights: [3, 1]}         # study keys only

Every numeric spec gives its :class:`vbi.distributions.Marginal` (``marginal()``) and draws
by inversion (``draw(rng)``: one uniform a value, the truncated law exactly). The checks:
``high`` above ``low``, a truncation that keeps at least :data:`MIN_MASS` of the
probability, and parameters whose draws stay within double precision.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, model_validator

from vbi.distributions import Marginal
from vbi.spec import Finite, NonNegative, Positive, Spec, bad

__all__ = [
    "MIN_MASS",
    "Choice",
    "Fixed",
    "LogNormal",
    "Mixture",
    "Normal",
    "NumericDistribution",
    "StudyDistribution",
    "Uniform",
]

#: Least probability a truncated distribution must keep in [low, high]: less is a mistake
#: more often than a model, and inversion from F(low) and F(high) that close together loses
#: the precision of the draws.
MIN_MASS = 1e-3


class _Numeric(Spec):
    def marginal(self) -> Marginal:
        params = self.model_dump(exclude={"distribution", "low", "high"})
        return Marginal(self.distribution, params, *self._bounds())

    def _bounds(self) -> tuple[float | None, float | None]:
        return getattr(self, "low", None), getattr(self, "high", None)

    def draw(self, rng: np.random.Generator) -> float:
        """One value by inversion of one uniform of ``rng``."""
        return self.marginal().draw(rng)


class _Bounded(_Numeric):
    low: Finite() | None = None
    high: Finite() | None = None

    @model_validator(mode="after")
    def _order(self):
        if self.low is not None and self.high is not None and self.high <= self.low:
            raise bad("'high' ({high}) must exceed 'low' ({low})", high=self.high, low=self.low)
        return self

    def _check_mass(self) -> None:
        if self.low is None and self.high is None:
            return
        mass = self.marginal().mass()
        if not mass >= MIN_MASS:
            low = "-inf" if self.low is None else f"{self.low:g}"
            high = "inf" if self.high is None else f"{self.high:g}"
            raise bad(
                f"only {mass:.3g} of the distribution's probability lies in [low, high] = "
                f"[{low}, {high}] (at least {MIN_MASS:g} is needed to draw from it): move the "
                "bounds toward the mean or widen them"
            )


class Fixed(_Numeric):
    """Every draw the same ``value``."""

    distribution: Literal["fixed"]
    value: Finite()


class Uniform(_Numeric):
    """Uniform on [low, high]."""

    distribution: Literal["uniform"]
    low: Finite()
    high: Finite()

    @model_validator(mode="after")
    def _order(self):
        if self.high <= self.low:
            raise bad("'high' ({high}) must exceed 'low' ({low})", high=self.high, low=self.low)
        if not math.isfinite(self.high - self.low):
            raise bad(
                "'high' - 'low' is beyond double precision ({low:g} to {high:g})",
                high=self.high,
                low=self.low,
            )
        return self

    def marginal(self) -> Marginal:
        return Marginal("uniform", {"low": self.low, "high": self.high}, self.low, self.high)


class Normal(_Bounded):
    """Normal of ``mean`` and ``std``, optionally truncated to [low, high]."""

    distribution: Literal["normal"]
    mean: Finite()
    std: Positive()

    @model_validator(mode="after")
    def _drawable(self):
        if not (
            math.isfinite(self.mean + 8 * self.std) and math.isfinite(self.mean - 8 * self.std)
        ):
            raise bad("mean ± 8 std is beyond double precision: draws would overflow")
        self._check_mass()
        return self


class LogNormal(_Bounded):
    """Lognormal of the given ``mean`` and ``std`` of the variable itself (not of its log),
    optionally truncated to [low, high]."""

    distribution: Literal["lognormal"]
    mean: Positive()
    std: Positive()

    @model_validator(mode="after")
    def _drawable(self):
        try:
            sigma2 = math.log1p((self.std / self.mean) ** 2)
            top = math.log(self.mean) - 0.5 * sigma2 + 8 * math.sqrt(sigma2)
        except (OverflowError, ValueError):
            top = math.inf
        if not top < math.log(np.finfo(float).max):
            raise bad(
                f"std / mean = {self.std / self.mean:.3g}: draws would overflow double precision"
            )
        self._check_mass()
        return self


class Mixture(_Bounded):
    """A mixture of normals: ``weights`` (normalised), ``means``, ``stds``; optionally
    truncated to [low, high] (e.g. the bimodal gross weight of empty and loaded trucks)."""

    distribution: Literal["mixture"]
    weights: Annotated[list[NonNegative()], Field(min_length=1)]
    means: list[Finite()]
    stds: list[Positive()]

    @model_validator(mode="after")
    def _lengths(self):
        n = len(self.weights)
        if len(self.means) != n or len(self.stds) != n:
            raise bad("weights, means and stds must have one entry per component")
        if not 0 < sum(self.weights) < math.inf:
            raise bad("the weights must sum to a positive finite number")
        for m, s in zip(self.means, self.stds, strict=True):
            if not (math.isfinite(m + 10 * s) and math.isfinite(m - 10 * s)):
                raise bad("mean ± 10 std of a component is beyond double precision")
        self._check_mass()
        return self


class Choice(Spec):
    """One of ``values``, with probabilities proportional to ``weights`` (default equal)."""

    distribution: Literal["choice"]
    values: Annotated[list[Any], Field(min_length=1)]
    weights: list[NonNegative()] | None = None

    @model_validator(mode="after")
    def _weights(self):
        if self.weights is not None:
            if len(self.weights) != len(self.values):
                raise bad("{n} weights for {m} values", n=len(self.weights), m=len(self.values))
            if sum(self.weights) <= 0:
                raise bad("the weights sum to 0")
        return self

    def draw(self, rng: np.random.Generator) -> Any:
        p = None
        if self.weights is not None:
            w = np.asarray(self.weights, float)
            total = sum(self.weights)
            if not math.isfinite(total):  # weights near the float limit: scale them first
                w = w / w.max()
                total = float(w.sum())
            p = w / total
        return self.values[int(rng.choice(len(self.values), p=p))]


#: A random number (traffic files).
NumericDistribution = Annotated[
    Fixed | Uniform | Normal | LogNormal | Mixture, Field(discriminator="distribution")
]

#: A random study key: a number, or one of given values.
StudyDistribution = Annotated[
    Uniform | Normal | LogNormal | Mixture | Choice, Field(discriminator="distribution")
]
