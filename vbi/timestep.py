"""The time-step rule: resolve the fastest dynamics that matter, and warn when a given Δt does not.

Without ``solver.dt`` the step is the smallest of

* ``1 / (20 f_v)``: 20 steps per period of the highest vehicle frequency on a rigid road
  (the wheel-hop modes, typically 8–20 Hz);
* ``1 / (20 f_b)``: 20 steps per period of the bridge's third mode (or its highest, if it has
  fewer): the modes that carry the dynamic amplification;
* ``1 / (10 v n_max)``: 10 steps per period of the shortest road wavelength a wheel meets at
  the highest speed, with ``n_max = 4 cycle/m`` (the upper limit of the ISO 8608 band), for
  any road that is not smooth,

rounded down to 1, 2 or 5 × 10ᵏ s. A given Δt coarser than ``1 / (10 f_v)`` gets a warning:
the wheel-hop response and the contact forces would then be distorted.

Stability. Average acceleration (and every Newmark pair with 2β ≥ γ ≥ ½) is unconditionally
stable, and so are generalised-α and HHT-α (:mod:`vbi.integrate`). A conditionally stable
pair (γ ≥ ½, 2β < γ; linear acceleration is one) is stable for
undamped linear systems while ω_max Δt ≤ Ω_crit = 1 / √(γ/2 − β) (Hughes 1987, §9.1; damping
only raises the limit), where ω_max is the highest natural frequency of the coupled system.
:func:`stability_limit` bounds it by the larger of the bridge's highest mode and the vehicles'
highest mode on a rigid road (the wheel hop), with the margin :data:`STABILITY_MARGIN` for the
tyres' coupling of the two. A scheme with γ < ½ has negative numerical damping and grows at
any Δt. Without ``solver.dt`` the rule's step is lowered to a nice value below the limit;
a given step above it is an input error that names the largest stable step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

__all__ = [
    "STABILITY_MARGIN",
    "STEPS_PER_PERIOD",
    "choose_dt",
    "coarse_dt_warnings",
    "highest_angular_frequency",
    "round_down_nice",
    "stability_limit",
]

STEPS_PER_PERIOD = 20
ROAD_STEPS_PER_WAVE = 10
ROAD_MAX_WAVENUMBER = 4.0  # cycle/m
#: Fraction of Ω_crit / ω_max taken as the stability limit (the tyres couple bridge and vehicle,
#: so the coupled system's highest frequency may exceed the larger of the two a little).
STABILITY_MARGIN = 0.9
#: Up to this many DOFs the highest frequency comes from a dense eigensolver.
_DENSE_EIGEN_LIMIT = 600


def round_down_nice(dt: float) -> float:
    """The largest 1, 2 or 5 × 10ᵏ not above ``dt``."""
    k = math.floor(math.log10(dt))
    for m in (5, 2, 1):
        value = m * 10.0**k
        if value <= dt * (1 + 1e-12):
            return value
    return 10.0**k  # pragma: no cover


def choose_dt(
    vehicle_hz: Sequence[float], bridge_hz: Sequence[float], max_speed: float, rough_road: bool
) -> float:
    """Δt (s) by the rule of this module."""
    limits = []
    if len(vehicle_hz):
        limits.append(1.0 / (STEPS_PER_PERIOD * max(vehicle_hz)))
    if len(bridge_hz):
        f_b = bridge_hz[min(2, len(bridge_hz) - 1)]
        limits.append(1.0 / (STEPS_PER_PERIOD * f_b))
    if rough_road and max_speed > 0:
        limits.append(1.0 / (ROAD_STEPS_PER_WAVE * max_speed * ROAD_MAX_WAVENUMBER))
    if not limits:
        limits.append(1e-3)
    return round_down_nice(min(limits))


def coarse_dt_warnings(dt: float, vehicle_hz: Sequence[float]) -> list[str]:
    """Warnings for a given Δt that under-resolves the vehicles' highest modes."""
    if not len(vehicle_hz):
        return []
    f = max(vehicle_hz)
    if dt > 1.0 / (10.0 * f):
        return [
            f"time step {dt:g} s is coarse for the vehicle's highest mode ({f:.3g} Hz, "
            f"wheel hop): fewer than 10 steps per period; use dt <= {1 / (20 * f):.2g} s"
        ]
    return []


def highest_angular_frequency(K, M) -> float:
    """The highest natural angular frequency (rad/s) of K x = ω² M x (sparse or dense)."""
    n = K.shape[0]
    if n == 0:
        return 0.0
    if n <= _DENSE_EIGEN_LIMIT:
        Kd = K.toarray() if sp.issparse(K) else np.asarray(K, float)
        Md = M.toarray() if sp.issparse(M) else np.asarray(M, float)
        top = sla.eigh(Kd, Md, eigvals_only=True, subset_by_index=[n - 1, n - 1])[0]
    else:
        import scipy.sparse.linalg as spla

        top = spla.eigsh(sp.csc_matrix(K), k=1, M=sp.csc_matrix(M), which="LA", tol=1e-6)[0][0]
    return float(np.sqrt(max(top, 0.0)))


def stability_limit(
    gamma: float, beta: float, bridge_omega_max: float, vehicle_hz: Sequence[float]
) -> tuple[float, str, float]:
    """(Δt limit in s, what sets it, its frequency in Hz) of a Newmark pair; inf if none.

    Parameters
    ----------
    gamma, beta : float
        Newmark parameters (γ ≥ ½).
    bridge_omega_max : float
        The bridge's highest angular frequency (rad/s).
    vehicle_hz : sequence of float
        The vehicles' natural frequencies on a rigid road (Hz).
    """
    if 2 * beta >= gamma:
        return math.inf, "", 0.0
    omega_v = 2 * math.pi * max(vehicle_hz) if len(vehicle_hz) else 0.0
    omega, what = max((bridge_omega_max, "the bridge's highest mode"),
                      (omega_v, "the vehicles' highest (wheel-hop) mode"))  # fmt: skip
    if omega <= 0:
        return math.inf, "", 0.0
    limit = STABILITY_MARGIN / (omega * math.sqrt(gamma / 2 - beta))
    return limit, what, omega / (2 * math.pi)
