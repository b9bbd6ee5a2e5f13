"""Two wheel tracks: the coherence of left and right profiles of a random road.

Isotropic model (Dodds & Robson 1973; Kamash & Robson 1978)
------------------------------------------------------------
Dodds and Robson showed that typical road surfaces can be taken as realisations of a
homogeneous and *isotropic* two-dimensional Gaussian field, so that the single longitudinal
spectral density G_d(n) describes the whole surface (C. J. Dodds, J. D. Robson, "The description
of road surface roughness", J. Sound Vib. 31(2), 175–183, 1973; the coherence functions of
parallel tracks that follow from it: K. M. A. Kamash, J. D. Robson, "The application of isotropy
in road surface modelling", J. Sound Vib. 57(1), 89–100, 1978).

For G_d(n) = C n^−w the isotropic 2D spectrum is S(κ) ∝ κ^−(w+1) (its line integral over the
transverse wavenumber m, ∫ S(√(n² + m²)) dm, is ∝ n^−w). The cross-spectral density of two
parallel tracks a distance B apart is ∫ S(√(n² + m²)) cos(2π m B) dm, and with
∫₀^∞ cos(bt) (t² + a²)^−(ν+½) dt = √π/Γ(ν+½) (b/2a)^ν K_ν(ab) (Gradshteyn & Ryzhik 3.771.2)
the ratio to the auto-spectrum is, with ν = w/2,

    ρ(n) = G_LR(n) / G_d(n) = 2/Γ(ν) · (π n B)^ν · K_ν(2π n B),

real (the field is symmetric), 1 at n B → 0 and decaying as e^(−2π n B) for short waves; for
w = 2 it is ρ = 2π n B K₁(2π n B). (scipy.signal.coherence estimates the magnitude-squared
coherence ρ².)

Generation
----------
With left Fourier coefficients L_k = A_k e^{iφ_k}, the right track is
R_k = A_k (ρ(n_k) e^{iφ_k} + √(1 − ρ(n_k)²) e^{iψ_k}) with independent phases ψ_k, so that
E[L R*] = ρ A² and E|R|² = A²: both tracks have the target PSD and the target coherence, and the
left track is exactly the profile a single-track road of the same seed gets.

The track separation B defaults to 1.8 m (the wheel-track spacing of a heavy goods vehicle is
about 1.8–2.1 m; cars 1.4–1.6 m); set ``coherence: {separation: ...}`` to the vehicle's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["COHERENCE_MODELS", "coherence_function", "correlated_track", "isotropic_coherence"]


def isotropic_coherence(n: np.ndarray, separation: float, waviness: float) -> np.ndarray:
    """Coherency ρ(n) of parallel tracks of an isotropic surface (Kamash & Robson 1978).

    Parameters
    ----------
    n : array_like
        Spatial frequency (cycle/m), >= 0.
    separation : float
        Distance between the tracks B (m).
    waviness : float
        w of G_d(n) ∝ n^−w.

    Returns
    -------
    ndarray
        ρ in [0, 1] (dimensionless); its square is the magnitude-squared coherence.
    """
    nu = 0.5 * waviness
    arg = 2 * np.pi * np.asarray(n, float) * separation
    from scipy.special import gamma, kve  # lazy: only coherent tracks need it

    with np.errstate(invalid="ignore", over="ignore"):
        rho = 2 / gamma(nu) * (0.5 * arg) ** nu * kve(nu, arg) * np.exp(-arg)
    return np.where(arg > 0, np.nan_to_num(rho, nan=0.0), 1.0).clip(0.0, 1.0)


#: Coherence models by name: f(n, separation, waviness) -> ρ(n).
COHERENCE_MODELS: dict[str, Callable[[np.ndarray, float, float], np.ndarray]] = {
    "isotropic": isotropic_coherence,
}


def coherence_function(model: str, separation: float, waviness: float):
    """The coherency ρ(n) (n in cycle/m) of ``model`` for tracks ``separation`` m apart."""
    f = COHERENCE_MODELS[model]
    return lambda n: f(n, separation, waviness)


def correlated_track(left: np.ndarray, rho: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Fourier coefficients of the right track given the left ones (module docstring).

    Parameters
    ----------
    left : ndarray, complex
        Left-track coefficients A_k e^{iφ_k}.
    rho : ndarray
        Coherency at each coefficient's frequency.
    rng : numpy.random.Generator
        Source of the independent phases ψ_k (drawn after the left track's phases).
    """
    psi = rng.uniform(0.0, 2 * np.pi, size=left.shape)
    return rho * left + np.sqrt(1.0 - rho**2) * np.abs(left) * np.exp(1j * psi)
