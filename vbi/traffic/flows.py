"""Flows that vary over the day: arrivals of a non-homogeneous Poisson process.

A lane's flow may be one number (trucks per hour, all day: a homogeneous Poisson process,
sampled by exponential headways in :mod:`vbi.traffic.stream`), or vary with the hour of the
day: 24 values λ_h (trucks per hour in hour h = 0 … 23, the same every day), given as a list
or as a named shape (:data:`FLOW_PROFILES`) scaled to a daily total. The intensity is then
piecewise constant, λ(t) = λ_h / 3600 trucks/s in hour h, and the arrivals of a day are
drawn by **inversion of the cumulative intensity** (Çinlar 1975, *Introduction to
Stochastic Processes*, §4.1; Lewis & Shedler 1979, *Nav. Res. Logist. Q.* 26(3)): with
E_1 < E_2 < … the arrivals of a unit-rate Poisson process (cumulative sums of standard
exponentials) on [0, Λ(DAY)), the arrival times are t_k = Λ⁻¹(E_k), where
Λ(t) = ∫₀ᵗ λ is piecewise linear with knots Λ(3600 h) = Σ_{j<h} λ_j, inverted exactly hour
by hour. The count in hour h is then Poisson of mean λ_h, independent from hour to hour.
Plain numpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FLOW_PROFILES", "HOURS", "hourly_arrivals", "hourly_flow"]

#: Hours of a day (values of an hourly flow).
HOURS = 24

#: Named shapes of the flow over the day, as relative weights per hour 0 … 23 (scaled to the
#: daily total the traffic file gives). ``flat``: the same all day. ``weekday-trucks``: a
#: representative weekday shape of heavy vehicles on an inter-urban motorway, chosen by the
#: vbi project (low at night, rising from 5 h, a plateau from 8 h to 16 h, a slow evening
#: decline; per cent of the day, summing to 100), not a fit of measured counts.
FLOW_PROFILES: dict[str, tuple[float, ...]] = {
    "flat": (1.0,) * HOURS,
    "weekday-trucks": (
        1.6, 1.4, 1.3, 1.4, 1.9, 3.0, 4.5, 5.5, 6.2, 6.6, 6.8, 6.8,
        6.6, 6.7, 6.7, 6.4, 5.6, 4.8, 4.0, 3.3, 2.8, 2.3, 2.0, 1.8,
    ),
}  # fmt: skip


def hourly_flow(profile: str | list[float] | tuple[float, ...], daily: float) -> np.ndarray:
    """Trucks per hour in each hour of the day: ``daily`` trucks spread by ``profile`` (a
    name of :data:`FLOW_PROFILES` or 24 relative weights)."""
    w = np.asarray(FLOW_PROFILES[profile] if isinstance(profile, str) else profile, float)
    if w.shape != (HOURS,) or np.any(w < 0) or not w.sum() > 0:
        raise ValueError("a flow profile has 24 weights >= 0, not all 0")
    return daily * w / w.sum()


def hourly_arrivals(rng: np.random.Generator, hourly: np.ndarray) -> np.ndarray:
    """Arrival times [s] in one day of a Poisson process of ``hourly`` trucks per hour in
    hour 0 … 23 (module docstring), sorted.

    The unit-rate arrivals are drawn in chunks of standard exponentials until they pass
    Λ(DAY) = Σ λ_h, so the stream depends on the profile only, never on chunk sizes.
    """
    hourly = np.asarray(hourly, float)
    knots = np.concatenate([[0.0], np.cumsum(hourly)])  # Λ at the hours' starts [trucks]
    total = float(knots[-1])
    parts, e = [], 0.0
    while e < total:
        n = max(16, int(1.2 * (total - e)) + 16)
        unit = e + np.cumsum(rng.standard_exponential(n))
        parts.append(unit)
        e = float(unit[-1])
    unit = np.concatenate(parts) if parts else np.zeros(0)
    unit = unit[unit < total]
    # hour h holds Λ in [knots[h], knots[h+1]); an hour of no flow holds nothing
    h = np.searchsorted(knots, unit, side="right") - 1
    return 3600.0 * (h + (unit - knots[h]) / hourly[h])
