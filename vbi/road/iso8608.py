"""Random road profiles of ISO 8608 (Mechanical vibration — Road surface profiles, 2016).

Spectrum
--------
Displacement PSD (one-sided, m³ = m²/(cycle/m)) G_d(n) = G_d(n0) (n/n0)^−w, n0 = 0.1 cycle/m,
waviness w (2 in ISO 8608), within a band [n_low, n_high] (default 0.01–4 cycle/m, wavelengths
100 m to 0.25 m) and zero outside it.

Classes
-------
ISO 8608 gives for class A–H the limits of G_d(n0), a factor 4 apart (A < 32e-6 m³, B 32–128e-6,
..., H > 131072e-6) and, as the class value, their geometric mean (A 16e-6, B 64e-6, ...,
H 262144e-6 m³): ``class_value: geometric`` (default). ``class_value: arithmetic`` takes the
midpoint of the limits instead, as some tools do; with the limits of A and H continued by the
same factor 4 (A from 8e-6, H to 524288e-6) it is 1.25 × the geometric value for every class
(A 20e-6, B 80e-6, ...). An explicit ``gd0`` (m³) overrides both.

Generation (spectral representation)
------------------------------------
The profile is a sum of harmonics with deterministic amplitudes and independent uniform random
phases (Shinozuka & Jan 1972, "Digital simulation of random processes and its applications",
J. Sound Vib. 25(1), 111–128), as in most road-profile generators based on ISO 8608:

    r(x) = Σ_k A_k cos(2π n_k x + φ_k),   n_k = k/P,   A_k² / 2 = ∫_bin_k G_d(n) dn,

where bin k is [n_k − 1/2P, n_k + 1/2P] clipped to the band, so Σ A_k²/2 equals ∫ G_d exactly:
every realisation has the target mean square over a period, and the ensemble mean square at any
x is the same. The sum is evaluated at the grid x_j = j dx by one inverse FFT. The profile is
periodic with period P = N dx ≥ max(10/n_low, road length): for roads shorter than 10/n_low
(1 km by default), P depends only on dx and n_low, and since the grid is anchored at x = 0 the
profile at a given x does not depend on the road's extent. Between grid points the profile is
the cubic spline through the samples (slope and antiderivative exact for that spline); its
interpolation error at the highest frequency is about (2π n_high dx)⁴/384 relative
(1.7e-4 for the default dx = 0.02 m and n_high = 4 cycle/m).

Reproducibility: phases come from ``numpy.random.Generator(PCG64(SeedSequence))``, the same on
every platform; a seed gives the same profile whatever else runs before or beside it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from vbi.road.tracks import correlated_track

__all__ = [
    "ISO_CLASSES",
    "N0",
    "PERIOD_CYCLES",
    "amplitudes",
    "band_power",
    "class_gd0",
    "generate",
    "period_points",
    "psd",
]

#: Reference spatial frequency n0 (cycle/m).
N0 = 0.1

ISO_CLASSES = ("A", "B", "C", "D", "E", "F", "G", "H")

#: The period of a generated profile is at least this many longest wavelengths (1/n_low).
PERIOD_CYCLES = 10.0

#: Grid points generated beyond each end of the requested range (for the spline's ends).
_PAD = 16


def class_gd0(road_class: str, class_value: str = "geometric") -> float:
    """G_d(n0) (m³) of an ISO 8608 class.

    Parameters
    ----------
    road_class : str
        "A" to "H".
    class_value : str
        "geometric" (the geometric mean of the class limits, ISO 8608) or "arithmetic"
        (their midpoint).
    """
    geometric = 16e-6 * 4.0 ** ISO_CLASSES.index(road_class)
    if class_value == "geometric":
        return geometric
    if class_value == "arithmetic":
        return 1.25 * geometric
    raise ValueError(f"class_value must be 'geometric' or 'arithmetic', got {class_value!r}")


def psd(n: np.ndarray, gd0: float, waviness: float = 2.0) -> np.ndarray:
    """G_d(n) = gd0 (n/n0)^−w (m³) at spatial frequencies n (cycle/m), unbounded band."""
    return gd0 * (np.asarray(n, float) / N0) ** (-waviness)


def band_power(low, high, gd0: float, waviness: float = 2.0) -> np.ndarray:
    """∫_low^high G_d(n) dn (m²), elementwise; zero where high <= low."""
    low = np.asarray(low, float)
    high = np.asarray(high, float)
    ok = high > low
    a = np.where(ok, low, 1.0)
    ratio = np.log(np.where(ok, high, 2.0) / a)
    exponent = 1.0 - waviness
    if abs(exponent) < 1e-12:
        growth = ratio
    else:
        growth = np.expm1(exponent * ratio) / exponent
    return np.where(ok, gd0 * N0**waviness * a**exponent * growth, 0.0)


def period_points(dx: float, n_low: float, count: int) -> int:
    """Grid points N of one period: N dx >= PERIOD_CYCLES/n_low and N >= count."""
    from scipy.fft import next_fast_len  # lazy: scipy.fft costs start-up time

    return next_fast_len(max(math.ceil(PERIOD_CYCLES / (n_low * dx) - 1e-9), count))


def amplitudes(n_points: int, dx: float, gd0: float, waviness: float, band: Sequence[float]):
    """Harmonic indices k and amplitudes A_k (m) of a period of ``n_points`` samples (the
    same for every seed: the last ones computed are kept, read-only)."""
    key = (int(n_points), float(dx), float(gd0), float(waviness), *map(float, band))
    hit = _AMPLITUDES.get(key)
    if hit is None:
        hit = _amplitudes(n_points, dx, gd0, waviness, band)
        for a in hit:
            a.flags.writeable = False
        if len(_AMPLITUDES) >= 16:
            del _AMPLITUDES[next(iter(_AMPLITUDES))]
        _AMPLITUDES[key] = hit
    return hit


_AMPLITUDES: dict = {}


def _amplitudes(n_points: int, dx: float, gd0: float, waviness: float, band: Sequence[float]):
    period = n_points * dx
    k = np.arange(1, (n_points - 1) // 2 + 1)
    lo = np.maximum((k - 0.5) / period, band[0])
    hi = np.minimum((k + 0.5) / period, band[1])
    power = band_power(lo, hi, gd0, waviness)
    keep = power > 0
    return k[keep], np.sqrt(2.0 * power[keep])


def generate(
    gd0: float,
    waviness: float,
    band: Sequence[float],
    dx: float,
    x_range: tuple[float, float],
    seed: np.random.SeedSequence,
    n_tracks: int = 1,
    coherence: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Samples of a random ISO 8608 profile (module docstring).

    Parameters
    ----------
    gd0 : float
        G_d(n0) (m³).
    waviness : float
        w.
    band : (float, float)
        n_low, n_high (cycle/m).
    dx : float
        Grid step (m), < 1/(2 n_high).
    x_range : (float, float)
        Road positions (m) the samples must cover.
    seed : numpy.random.SeedSequence
        The seed of this profile.
    n_tracks : int
        1, or 2 for a left/right pair (needs ``coherence``).
    coherence : callable, optional
        ρ(n) for n in cycle/m; the right track is correlated with the left one by it.

    Returns
    -------
    x : ndarray
        Grid positions (m), covering ``x_range`` with a margin.
    tracks : list of ndarray
        Elevations (m) at ``x``: [left] or [left, right].
    """
    j0 = math.floor(x_range[0] / dx) - _PAD
    j1 = math.ceil(x_range[1] / dx) + _PAD
    n_points = period_points(dx, band[0], j1 - j0 + 1)
    k, amp = amplitudes(n_points, dx, gd0, waviness, band)
    rng = np.random.Generator(np.random.PCG64(seed))
    left = amp * np.exp(1j * rng.uniform(0.0, 2 * np.pi, size=k.size))
    coefficients = [left]
    if n_tracks == 2:
        if coherence is None:
            raise ValueError("a pair of tracks needs a coherence function")
        coefficients.append(correlated_track(left, coherence(k / (n_points * dx)), rng))
    from scipy.fft import irfft

    j = np.arange(j0, j1 + 1)
    tracks = []
    for c in coefficients:
        spectrum = np.zeros(n_points // 2 + 1, complex)
        spectrum[k] = 0.5 * n_points * c
        tracks.append(irfft(spectrum, n=n_points)[j % n_points])
    return j * dx, tracks
