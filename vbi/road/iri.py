"""The International Roughness Index (IRI) of a profile, in m/km.

Definition (Sayers, Gillespie & Queiroz 1986, World Bank Technical Paper 45; M. W. Sayers, "On
the calculation of International Roughness Index from longitudinal road profile", Transportation
Research Record 1501, 1995; ASTM E1926-08): the profile is smoothed by a moving average of base
length 0.25 m, then drives the "golden car" quarter-car at 80 km/h; the IRI is the accumulated
suspension stroke |ż_s − ż_u| divided by the distance travelled (m/m, reported ×1000 as m/km).
The golden car, per unit sprung mass: tyre k1 = 653 s⁻², suspension k2 = 63.3 s⁻²,
damper c = 6.0 s⁻¹, unsprung/sprung mass ratio μ = 0.15:

    z̈_s = −k2 (z_s − z_u) − c (ż_s − ż_u)
    μ z̈_u = k2 (z_s − z_u) + c (ż_s − ż_u) − k1 (z_u − y)

with y the smoothed profile. As in ASTM E1926, the car starts at rest relative to the road on
the average slope of the first 11 m, and the smoothed elevation is piecewise linear between
samples (the E1926 state-transition algorithm, which holds the slope constant per step; here the
transition is exact: matrix exponential with first-order hold), and so is the stroke rate, whose
absolute value is integrated exactly (zero crossings included; E1926 sums the samples).

Where this differs from E1926's discrete sum: the 0.25 m moving average is the exact average of
the cubic spline through the samples (E1926 averages k samples), i.e. the "true IRI" of E1926
§3.2.5 that a sample interval approaching zero gives. The discretisation error falls as step²;
with the default step of 0.025 m it is about 0.1 % for ISO 8608 profiles and 0.4 % for a pure
1 m wavelength (tests/test_road_iri.py).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "BASE_LENGTH",
    "GOLDEN_CAR",
    "IRI_SPEED",
    "golden_car",
    "iri",
    "iri_of_samples",
]

#: Golden-car parameters per unit sprung mass: k1, k2 (s⁻²), c (s⁻¹), mu (-).
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "c": 6.0, "mu": 0.15}

#: Simulated speed (m/s): 80 km/h.
IRI_SPEED = 80.0 / 3.6

#: Base length of the moving average (m).
BASE_LENGTH = 0.25

#: Length over which the initial slope is averaged (m).
INITIAL_LENGTH = 11.0


def golden_car() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State-space (A, B, C) of the golden car: state (z_s, ż_s, z_u, ż_u), input y (m),
    output ż_s − ż_u (m/s)."""
    k1, k2, c, mu = (GOLDEN_CAR[k] for k in ("k1", "k2", "c", "mu"))
    a = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-k2, -c, k2, c],
            [0.0, 0.0, 0.0, 1.0],
            [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu],
        ]
    )
    b = np.array([0.0, 0.0, 0.0, k1 / mu])
    out = np.array([0.0, 1.0, 0.0, -1.0])
    return a, b, out


def iri_of_samples(z: np.ndarray, dx: float) -> float:
    """IRI (m/km) of elevations ``z`` (m) sampled every ``dx`` metres.

    Raises
    ------
    ValueError
        Fewer than 4 samples, or a profile shorter than the 0.25 m base length plus 2 steps.
    """
    z = np.asarray(z, float)
    length = (z.size - 1) * dx
    if z.size < 4 or length < BASE_LENGTH + 2 * dx:
        raise ValueError(f"profile too short for an IRI: {length:g} m")
    x = np.arange(z.size) * dx
    from scipy.interpolate import CubicSpline  # lazy: only a measured-profile IRI needs it

    integral = CubicSpline(x, z).antiderivative()
    xs = x[x + BASE_LENGTH <= length + 1e-9 * dx]
    smooth = (integral(xs + BASE_LENGTH) - integral(xs)) / BASE_LENGTH
    return 1000.0 * _mean_abs(_stroke_rate(smooth, dx)) / IRI_SPEED


def iri(road, track: int = 0, step: float = 0.025) -> float:
    """IRI (m/km) of one track of a :class:`~vbi.road.Road` over its whole range.

    Parameters
    ----------
    road : vbi.road.Road
        The road.
    track : int
        0 (left) or 1 (right).
    step : float
        Sample step (m) at which the road is read.
    """
    n = int(np.floor((road.x_end - road.x_start) / step + 1e-9)) + 1
    x = road.x_start + step * np.arange(n)
    return iri_of_samples(road.elevation(x, track), step)


def _mean_abs(v: np.ndarray) -> float:
    """Time average of |v| for v linear between samples (zero crossings located exactly)."""
    v0, v1 = v[:-1], v[1:]
    a0, a1 = np.abs(v0), np.abs(v1)
    same = v0 * v1 >= 0
    crossing = (v0**2 + v1**2) / (2 * np.where(same, 1.0, a0 + a1))
    return float(np.mean(np.where(same, 0.5 * (a0 + a1), crossing)))


def _stroke_rate(y: np.ndarray, dx: float) -> np.ndarray:
    """ż_s − ż_u (m/s) at each sample of the smoothed profile ``y`` (m), step ``dx`` (m)."""
    from scipy.signal import lfilter  # here: importing scipy.signal costs ~0.4 s

    a, b, c = golden_car()
    h = dx / IRI_SPEED
    phi, bd0, bd1 = _first_order_hold(a, b, h)
    n_init = min(y.size - 1, max(1, round(INITIAL_LENGTH / dx)))
    rate = IRI_SPEED * (y[n_init] - y[0]) / (n_init * dx)
    x0 = np.array([y[0], rate, y[0], rate])
    # w_k = x_k − bd1 u_k obeys w_{k+1} = Φ w_k + (Φ bd1 + bd0) u_k, y_k = c w_k + c·bd1 u_k;
    # in modal coordinates each mode is a first-order recursion, run by lfilter.
    lam, vec = np.linalg.eig(phi)
    beta = np.linalg.solve(vec, phi @ bd1 + bd0)
    q0 = np.linalg.solve(vec, x0 - bd1 * y[0])
    gain = c @ vec
    k = np.arange(y.size)
    u = y.astype(complex)
    out = np.zeros(y.size)
    for i in range(lam.size):
        q = lfilter([0.0, beta[i]], [1.0, -lam[i]], u)
        q += q0[i] * np.exp(k * np.log(lam[i]))  # the free response λ^k q0
        out += (gain[i] * q).real
    return out + (c @ bd1) * y


def _first_order_hold(a: np.ndarray, b: np.ndarray, h: float):
    """Exact discretisation of ẋ = A x + B u with u linear over each step of h seconds:
    x_{k+1} = Φ x_k + bd0 u_k + bd1 u_{k+1}."""
    n = a.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n] = a
    m[:n, n] = b
    m[n, n + 1] = 1.0 / h
    from scipy.linalg import expm

    e = expm(m * h)
    phi, gamma1, gamma2 = e[:n, :n], e[:n, n], e[:n, n + 1]
    return phi, gamma1 - gamma2, gamma2
