"""Evaluated road profiles: elevation r(x), slope dr/dx and antiderivative of one wheel track.

Every profile here is a function of the road coordinate x (m, along the bridge from its left
end, vehicles drive toward +x), vectorised over arrays of x. Elevation is positive up (m), the
slope is dr/dx (m/m) and ``integral`` is an antiderivative F with F' = r (m²; any constant).
The antiderivative is what makes the tyre-envelopment moving average exact
(:mod:`vbi.road.envelope`): the mean of r over [x − L/2, x + L/2] is (F(x + L/2) − F(x − L/2))/L.

Features with sharp edges (a step, a pothole, a plank) are idealised: the elevation jumps and the
slope is the derivative almost everywhere (zero at the jump; the Dirac part is not
representable). Give the road an ``envelope`` to turn each jump into a ramp of the window length,
which is also what a real tyre does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from scipy.interpolate import PPoly

__all__ = [
    "Box",
    "CosineBump",
    "Harmonic",
    "Profile",
    "Ramp",
    "SplineProfile",
    "Step",
    "Sum",
    "Surface",
    "Zero",
]


class Surface(Protocol):
    """What a wheel track offers: elevation (m) and slope (dr/dx) at arrays of x (m)."""

    def elevation(self, x: np.ndarray) -> np.ndarray: ...

    def slope(self, x: np.ndarray) -> np.ndarray: ...


class Profile(Surface, Protocol):
    """A surface that also has an antiderivative ``integral(x)`` (m²), used by the envelope."""

    def integral(self, x: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Zero:
    """The smooth road: r = 0 everywhere."""

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return np.zeros_like(x, dtype=float)

    def slope(self, x: np.ndarray) -> np.ndarray:
        return np.zeros_like(x, dtype=float)

    def integral(self, x: np.ndarray) -> np.ndarray:
        return np.zeros_like(x, dtype=float)


@dataclass(frozen=True)
class Harmonic:
    """r = a sin(2π (x − x_ref)/λ + φ) for x in [start, end], zero outside.

    Attributes
    ----------
    amplitude : float
        a (m).
    wavelength : float
        λ (m).
    phase : float
        φ (rad).
    x_ref : float
        x where the phase is φ (m): ``start`` when it is finite, else 0.
    start, end : float
        Range of the undulation (m); ±inf for an unbounded one.
    """

    amplitude: float
    wavelength: float
    phase: float = 0.0
    x_ref: float = 0.0
    start: float = -math.inf
    end: float = math.inf

    def _theta(self, x: np.ndarray) -> np.ndarray:
        return 2 * np.pi * (x - self.x_ref) / self.wavelength + self.phase

    def _inside(self, x: np.ndarray) -> np.ndarray:
        return (x >= self.start) & (x <= self.end)

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return np.where(self._inside(x), self.amplitude * np.sin(self._theta(x)), 0.0)

    def slope(self, x: np.ndarray) -> np.ndarray:
        k = 2 * np.pi / self.wavelength
        return np.where(self._inside(x), self.amplitude * k * np.cos(self._theta(x)), 0.0)

    def integral(self, x: np.ndarray) -> np.ndarray:
        k = 2 * np.pi / self.wavelength
        u = np.clip(x, self.start, self.end)
        base = math.cos(self.phase + k * (self.start - self.x_ref)) if self.start > -np.inf else 0
        return -self.amplitude / k * (np.cos(self._theta(u)) - base)


@dataclass(frozen=True)
class Step:
    """r = height for x >= at, 0 before (a sharp step; m)."""

    at: float
    height: float

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return np.where(x >= self.at, self.height, 0.0)

    def slope(self, x: np.ndarray) -> np.ndarray:
        return np.zeros_like(x, dtype=float)

    def integral(self, x: np.ndarray) -> np.ndarray:
        return self.height * np.maximum(x - self.at, 0.0)


@dataclass(frozen=True)
class Ramp:
    """r rises linearly from 0 at ``at`` to ``height`` at ``at + length`` and stays there (m)."""

    at: float
    length: float
    height: float

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return self.height * np.clip((x - self.at) / self.length, 0.0, 1.0)

    def slope(self, x: np.ndarray) -> np.ndarray:
        inside = (x > self.at) & (x < self.at + self.length)
        return np.where(inside, self.height / self.length, 0.0)

    def integral(self, x: np.ndarray) -> np.ndarray:
        u = np.clip(x, self.at, self.at + self.length) - self.at
        after = np.maximum(x - self.at - self.length, 0.0)
        return self.height * (u**2 / (2 * self.length) + after)


@dataclass(frozen=True)
class CosineBump:
    """A smooth hump r = h/2 (1 − cos(2π (x − at)/L)) on [at, at + L], zero outside (m).

    A negative ``height`` gives a smooth dip. Elevation and slope are continuous.
    """

    at: float
    length: float
    height: float

    def _inside(self, x: np.ndarray) -> np.ndarray:
        return (x >= self.at) & (x <= self.at + self.length)

    def elevation(self, x: np.ndarray) -> np.ndarray:
        shape = 0.5 * (1 - np.cos(2 * np.pi * (x - self.at) / self.length))
        return np.where(self._inside(x), self.height * shape, 0.0)

    def slope(self, x: np.ndarray) -> np.ndarray:
        k = 2 * np.pi / self.length
        return np.where(self._inside(x), 0.5 * self.height * k * np.sin(k * (x - self.at)), 0.0)

    def integral(self, x: np.ndarray) -> np.ndarray:
        k = 2 * np.pi / self.length
        u = np.clip(x, self.at, self.at + self.length) - self.at
        return 0.5 * self.height * (u - np.sin(k * u) / k)


@dataclass(frozen=True)
class Box:
    """r = height on [at, at + length), zero outside: a plank (height > 0) or a hole (< 0)."""

    at: float
    length: float
    height: float

    def elevation(self, x: np.ndarray) -> np.ndarray:
        inside = (x >= self.at) & (x < self.at + self.length)
        return np.where(inside, self.height, 0.0)

    def slope(self, x: np.ndarray) -> np.ndarray:
        return np.zeros_like(x, dtype=float)

    def integral(self, x: np.ndarray) -> np.ndarray:
        return self.height * (np.clip(x, self.at, self.at + self.length) - self.at)


class SplineProfile:
    """A profile through samples: a C² cubic spline (not-a-knot ends).

    The slope is the spline's exact derivative and the antiderivative its exact integral, so the
    three are consistent to rounding. Used for generated (ISO 8608) and measured profiles.

    Parameters
    ----------
    x : ndarray
        Strictly increasing sample positions (m), at least 2.
    z : ndarray
        Elevations at ``x`` (m).
    """

    def __init__(self, x: np.ndarray, z: np.ndarray):
        from scipy.interpolate import CubicSpline  # lazy: costs start-up time

        spline = CubicSpline(np.asarray(x, float), np.asarray(z, float), bc_type="not-a-knot")
        self.x_min = float(x[0])
        self.x_max = float(x[-1])
        self._r: PPoly = spline
        self._dr: PPoly = spline.derivative()
        self._F: PPoly = spline.antiderivative()
        for pp in (self._r, self._dr, self._F):  # the knots, shared by the three: read-only
            pp.x.flags.writeable = False

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return _evaluate(self._r, x)

    def slope(self, x: np.ndarray) -> np.ndarray:
        return _evaluate(self._dr, x)

    def integral(self, x: np.ndarray) -> np.ndarray:
        return _evaluate(self._F, x)


#: Interval indices and powers of the local coordinate for the last query points seen on
#: a knot grid: a study's runs at one speed evaluate their own splines on one grid at the
#: same wheel positions.
_LOCAL: dict = {}
#: Most query points whose intervals and powers are kept (8 sets: at most ~100 MB).
_LOCAL_POINTS = 400_000


def _local(breaks: np.ndarray, x: np.ndarray, degree: int):
    """(i, [s, s², …, s^degree]): the interval of each x (xᵢ <= x < xᵢ₊₁, the last one
    closed) and the powers of s = x − xᵢ, as :class:`scipy.interpolate.PPoly` forms them."""
    import hashlib

    h = hashlib.blake2b(digest_size=16)
    h.update(_knots_digest(breaks))
    h.update(str(x.shape).encode())
    h.update(x.tobytes())
    key = h.digest()
    hit = _LOCAL.get(key)
    if hit is not None and len(hit[1]) >= degree:
        return hit
    i = np.clip(np.searchsorted(breaks, x, side="right") - 1, 0, len(breaks) - 2)
    s = x - breaks[i]
    powers = [s]
    for _ in range(degree - 1):
        powers.append(powers[-1] * s)
    if len(_LOCAL) >= 8:
        del _LOCAL[next(iter(_LOCAL))]
    _LOCAL[key] = (i, powers)
    return i, powers


def _knots_digest(breaks: np.ndarray) -> bytes:
    """A digest of a knot grid: once per read-only grid (a spline's knots), by identity."""
    import hashlib

    hit = _KNOTS.get(id(breaks))
    if hit is not None and hit[0] is breaks:
        return hit[1]
    h = hashlib.blake2b(digest_size=16)
    h.update(str(breaks.shape).encode())
    h.update(breaks.tobytes())
    digest = h.digest()
    if not breaks.flags.writeable:  # held, so that the identity is not reused
        if len(_KNOTS) >= 16:
            del _KNOTS[next(iter(_KNOTS))]
        _KNOTS[id(breaks)] = (breaks, digest)
    return digest


#: Digests of the last read-only knot grids evaluated on, by identity (held).
_KNOTS: dict = {}


def _evaluate(pp, x) -> np.ndarray:
    """``pp(x)`` of a piecewise polynomial, to the bit: Σ_k c[K−k, i] s^k summed from k = 0
    up, as scipy's evaluation does, with the intervals and powers of s shared by calls at the
    same points (see :data:`_LOCAL`)."""
    x = np.asarray(x, float)
    if x.ndim != 1 or not 64 <= x.size <= _LOCAL_POINTS:  # bookkeeping not worth it / bounded
        return pp(x)
    c = pp.c
    K = c.shape[0] - 1
    i, powers = _local(np.ascontiguousarray(pp.x), np.ascontiguousarray(x), K)
    out = 0.0 + c[K][i]
    for k in range(1, K + 1):
        out = out + c[K - k][i] * powers[k - 1]
    return out


@dataclass(frozen=True)
class Sum:
    """The sum of profiles (linear in each of elevation, slope and antiderivative)."""

    parts: tuple[Profile, ...]

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return _total(p.elevation(x) for p in self.parts) + np.zeros_like(x, dtype=float)

    def slope(self, x: np.ndarray) -> np.ndarray:
        return _total(p.slope(x) for p in self.parts) + np.zeros_like(x, dtype=float)

    def integral(self, x: np.ndarray) -> np.ndarray:
        return _total(p.integral(x) for p in self.parts) + np.zeros_like(x, dtype=float)


def _total(values) -> np.ndarray | float:
    out: np.ndarray | float = 0.0
    for v in values:
        out = out + v
    return out
