"""Newmark-family time integration: parameter families as data, and the step coefficients.

The Newmark family with parameters (γ, β) marches M a + C v + K u = f by

    u₁ = u₀ + Δt v₀ + Δt² [(½ − β) a₀ + β a₁]
    v₁ = v₀ + Δt [(1 − γ) a₀ + γ a₁]

which, solved for the new displacement, gives the effective system
(K + a0 M + a1 C) u₁ = f₁ + M (a0 u₀ + a2 v₀ + a3 a₀) + C (a1 u₀ + a4 v₀ + a5 a₀).
Average acceleration (γ = ½, β = ¼) is unconditionally stable, second-order accurate and
without numerical damping; linear acceleration (γ = ½, β = ⅙) is conditionally stable.

Generalised-α (Chung & Hulbert 1993, J. Appl. Mech. 60:371) keeps these kinematics and
imposes equilibrium between the two times,

    M a_{1−αm} + C v_{1−αf} + K u_{1−αf} = f_{1−αf},    x_{1−α} = (1 − α) x₁ + α x₀,

with, for a chosen spectral radius ρ∞ ∈ [0, 1] at infinite frequency,
αm = (2ρ∞ − 1)/(ρ∞ + 1), αf = ρ∞/(ρ∞ + 1), γ = ½ − αm + αf, β = ¼ (1 − αm + αf)²:
second-order accurate, unconditionally stable, the high modes damped to ρ∞ per step.
HHT-α (Hilber, Hughes & Taylor 1977) is the case αm = 0, αf = α ∈ [0, ⅓] (this sign
convention: α ≥ 0 damps; HHT's paper writes −α), γ = ½ + α, β = (1 + α)²/4,
ρ∞ = (1 − α)/(1 + α). Plain Newmark is αm = αf = 0. (Chung–Hulbert's ρ∞ = 1 is
αm = αf = ½, not αm = αf = 0: it has the same spectral radius 1 as average acceleration but
other coefficients.)

Divided by (1 − αf), the step is again a constant effective system with K's coefficient 1,

    K̂ u₁ = f₁ + r f₀ + M (m0 u₀ + m1 v₀ + m2 a₀) + C (a1 u₀ + c1 v₀ + a5 a₀) − r K u₀,
    K̂ = K + m0 M + a1 C,    r = αf/(1 − αf),    m_j = (1 − αm)/(1 − αf) (a0, a2, a3)_j
    (m2 − αm/(1 − αf)),    c1 = a4 − r,

so K̂ is factored once, the previous state enters through the predictor blocks
(:meth:`NewmarkCoefficients.blocks`) and every load, the contact forces included, enters as
f₁ + r f₀ (``load_blend``). With αm = αf = 0 every coefficient is exactly the Newmark one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_HHT_ALPHA",
    "DEFAULT_RHO_INF",
    "NEWMARK_PRESETS",
    "NEWMARK_SCHEMES",
    "NewmarkCoefficients",
    "NewmarkParameters",
    "generalized_alpha",
    "hht_alpha",
    "newmark_parameters",
]

#: ρ∞ of ``newmark: generalized-alpha`` without parameters.
DEFAULT_RHO_INF = 0.8
#: α of ``newmark: hht-alpha`` without parameters (ρ∞ = 0.95/1.05 ≈ 0.905).
DEFAULT_HHT_ALPHA = 0.05


@dataclass(frozen=True)
class NewmarkParameters:
    """A Newmark-family scheme: the (γ, β) pair and the α-weights of equilibrium.

    Attributes
    ----------
    gamma, beta : float
        Newmark parameters (dimensionless).
    name : str
        The preset or scheme name (``custom`` for a bare (γ, β) pair).
    alpha_m, alpha_f : float
        Generalised-α weights of the inertia and of the other forces (0 for plain Newmark).
    rho_inf : float or None
        The spectral radius at infinite frequency the scheme was built for (α schemes).
    """

    gamma: float
    beta: float
    name: str = "custom"
    alpha_m: float = 0.0
    alpha_f: float = 0.0
    rho_inf: float | None = None

    def __post_init__(self) -> None:
        if not (self.gamma > 0 and self.beta > 0):
            raise ValueError(f"Newmark gamma and beta must be > 0, got {self.gamma}, {self.beta}")
        if self.blended and not self.unconditionally_stable:
            raise ValueError(
                "generalised-alpha weights need alpha_m <= alpha_f <= 0.5, gamma >= 0.5 and "
                f"beta >= 1/4 + (alpha_f - alpha_m)/2, got alpha_m {self.alpha_m:g}, "
                f"alpha_f {self.alpha_f:g}, gamma {self.gamma:g}, beta {self.beta:g}"
            )

    @property
    def blended(self) -> bool:
        """True for an α scheme (equilibrium between the two times)."""
        return self.alpha_m != 0.0 or self.alpha_f != 0.0

    @property
    def unconditionally_stable(self) -> bool:
        """True when the scheme has no time-step limit for linear systems.

        Plain Newmark: 2β ≥ γ ≥ ½. Generalised-α (Chung & Hulbert 1993):
        αm ≤ αf ≤ ½, γ ≥ ½ and β ≥ ¼ + ½ (αf − αm).
        """
        if not self.blended:
            return self.gamma >= 0.5 and 2 * self.beta >= self.gamma
        tol = 1e-12
        return (
            self.alpha_m <= self.alpha_f + tol
            and self.alpha_f <= 0.5 + tol
            and self.gamma >= 0.5 - tol
            and self.beta >= 0.25 + 0.5 * (self.alpha_f - self.alpha_m) - tol
        )

    def critical_dt(self, omega_max: float) -> float:
        """Stability limit of Δt (s) for the highest circular frequency (rad/s); inf if none."""
        if self.unconditionally_stable:
            return float("inf")
        return float(1.0 / (omega_max * np.sqrt(self.gamma / 2 - self.beta)))

    def describe(self) -> dict:
        """The scheme and its parameters, as results record them."""
        out = {"scheme": self.name, "gamma": self.gamma, "beta": self.beta}
        if self.blended:
            out.update(alpha_m=self.alpha_m, alpha_f=self.alpha_f, rho_inf=self.rho_inf)
        return out


def generalized_alpha(rho_inf: float = DEFAULT_RHO_INF) -> NewmarkParameters:
    """Chung & Hulbert's generalised-α for the spectral radius ``rho_inf`` ∈ [0, 1]."""
    rho = float(rho_inf)
    if not (math.isfinite(rho) and 0.0 <= rho <= 1.0):
        raise ValueError(f"rho_inf must be in [0, 1], got {rho_inf}")
    am = (2.0 * rho - 1.0) / (rho + 1.0)
    af = rho / (rho + 1.0)
    return NewmarkParameters(
        0.5 - am + af, 0.25 * (1.0 - am + af) ** 2, "generalized-alpha", am, af, rho
    )


def hht_alpha(alpha: float | None = None, rho_inf: float | None = None) -> NewmarkParameters:
    """HHT-α for ``alpha`` ∈ [0, ⅓] (αm = 0, αf = α), or for ``rho_inf`` ∈ [½, 1].

    Without either, α = :data:`DEFAULT_HHT_ALPHA`.
    """
    if alpha is not None and rho_inf is not None:
        raise ValueError("give hht-alpha's alpha or its rho_inf, not both")
    if rho_inf is not None:
        rho = float(rho_inf)
        if not (math.isfinite(rho) and 0.5 <= rho <= 1.0):
            raise ValueError(f"rho_inf of hht-alpha must be in [0.5, 1], got {rho_inf}")
        alpha = (1.0 - rho) / (1.0 + rho)
    a = DEFAULT_HHT_ALPHA if alpha is None else float(alpha)
    if not (math.isfinite(a) and 0.0 <= a <= 1.0 / 3.0 + 1e-15):
        raise ValueError(f"alpha of hht-alpha must be in [0, 1/3], got {alpha}")
    return NewmarkParameters(
        0.5 + a, 0.25 * (1.0 + a) ** 2, "hht-alpha", 0.0, a, (1.0 - a) / (1.0 + a)
    )


#: The named families: a registry, not an if/elif chain.
NEWMARK_PRESETS: dict[str, NewmarkParameters] = {
    "average-acceleration": NewmarkParameters(0.5, 0.25, "average-acceleration"),
    "linear-acceleration": NewmarkParameters(0.5, 1.0 / 6.0, "linear-acceleration"),
    "generalized-alpha": generalized_alpha(),
    "hht-alpha": hht_alpha(),
}


#: The schemes a mapping ``solver.newmark: {scheme: ..., ...}`` may name, with their keywords.
NEWMARK_SCHEMES = {
    "newmark": NewmarkParameters,  # gamma, beta
    "generalized-alpha": generalized_alpha,  # rho_inf
    "hht-alpha": hht_alpha,  # alpha or rho_inf
}


def newmark_parameters(name: str) -> NewmarkParameters:
    """A preset by name (a key of :data:`NEWMARK_PRESETS`)."""
    return NEWMARK_PRESETS[name]


@dataclass(frozen=True)
class NewmarkCoefficients:
    """The constants of the effective system for a time step ``dt`` (s).

    a0…a5 are the Newmark kinematic constants (q̇₁ = a1 q₁ + h, q̈₁ = a0 q₁ + g); ``alpha_m``,
    ``alpha_f`` the generalised-α weights, which change only the effective matrix
    (``mass_factor``), the predictor blocks (:meth:`blocks`) and the load blend.
    """

    dt: float
    gamma: float
    beta: float
    alpha_m: float = 0.0
    alpha_f: float = 0.0

    @classmethod
    def of(cls, params: NewmarkParameters, dt: float) -> NewmarkCoefficients:
        return cls(float(dt), params.gamma, params.beta, params.alpha_m, params.alpha_f)

    @property
    def a0(self) -> float:  # 1/s²
        return 1.0 / (self.beta * self.dt**2)

    @property
    def a1(self) -> float:  # 1/s
        return self.gamma / (self.beta * self.dt)

    @property
    def a2(self) -> float:  # 1/s
        return 1.0 / (self.beta * self.dt)

    @property
    def a3(self) -> float:
        return 1.0 / (2.0 * self.beta) - 1.0

    @property
    def a4(self) -> float:
        return self.gamma / self.beta - 1.0

    @property
    def a5(self) -> float:  # s
        return self.dt * (self.gamma / (2.0 * self.beta) - 1.0)

    @property
    def blended(self) -> bool:
        """True for an α scheme: loads enter as f₁ + r f₀ and K acts on the previous u."""
        return self.alpha_m != 0.0 or self.alpha_f != 0.0

    @property
    def load_blend(self) -> float:
        """r = αf/(1 − αf): the weight of the previous step's loads (0 for plain Newmark)."""
        return self.alpha_f / (1.0 - self.alpha_f)

    @property
    def load_scale(self) -> float:
        """1 + r: the factor of a constant load (gravity)."""
        return 1.0 + self.load_blend

    @property
    def mass_factor(self) -> float:  # 1/s²
        """m0 = a0 (1 − αm)/(1 − αf), the coefficient of M in K̂ = K + m0 M + a1 C."""
        return self.a0 * (1.0 - self.alpha_m) / (1.0 - self.alpha_f)

    @property
    def mass_terms(self) -> tuple[float, float, float]:
        """Coefficients of M on the previous (q, q̇, q̈) in the effective load."""
        s = (1.0 - self.alpha_m) / (1.0 - self.alpha_f)
        return (
            self.mass_factor,
            self.a2 * s,
            (self.a3 * (1.0 - self.alpha_m) - self.alpha_m) / (1.0 - self.alpha_f),
        )

    @property
    def damping_terms(self) -> tuple[float, float, float]:
        """Coefficients of C on the previous (q, q̇, q̈) in the effective load."""
        return (self.a1, self.a4 - self.load_blend, self.a5)

    @property
    def stiffness_term(self) -> float:
        """Coefficient of K on the previous q in the effective load (−r)."""
        return -self.load_blend

    def effective(self, M, C, K):
        """K̂ = K + m0 M + a1 C (dense or sparse, as given)."""
        return K + self.mass_factor * M + self.a1 * C

    def blocks(self, M, C, K) -> tuple:
        """The predictor blocks on the previous (q, q̇, q̈): K̂ q₁ = Σ_j P_j x_j + loads."""
        m, c = self.mass_terms, self.damping_terms
        P = [m[j] * M + c[j] * C for j in range(3)]
        if self.blended:
            P[0] = P[0] + self.stiffness_term * K
        return tuple(P)

    def velocity_history(self, u0, v0, a0):
        """h such that v₁ = a1 u₁ + h (the part of the new velocity known before the step)."""
        return -self.a1 * u0 - self.a4 * v0 - self.a5 * a0

    def update(self, u1, u0, v0, a0):
        """New velocity and acceleration from the new displacement ``u1``."""
        acc = self.a0 * (u1 - u0) - self.a2 * v0 - self.a3 * a0
        vel = v0 + self.dt * ((1.0 - self.gamma) * a0 + self.gamma * acc)
        return vel, acc
