"""Wheel positions over time and the contact operator rows they imply.

Vehicles move kinematically: the front axle of vehicle k is at
``x(t) = start + direction (v t + ½ a t²)`` and each wheel trails it by its offset
(``direction`` = +1 toward +x, −1 toward −x). Because the positions are known before the
run, every contact row (the bridge DOFs and weights under each wheel, for w and dw/dx, as the
bridge model's :meth:`~vbi.bridge.protocol.Bridge.contact_rows` gives them) and every road
elevation is computed once, for all steps, before the time loop. A wheel is at the point
(x, y) with y its lateral position (0 in 2D); the bridge model decides whether it is on the deck.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["ContactHistory", "Motion", "contact_history", "crossing_end_time"]


@dataclass(frozen=True)
class Motion:
    """Prescribed longitudinal motion of one vehicle.

    Attributes
    ----------
    start : float
        x of the front axle at t = 0 (m).
    speed : float
        Speed at t = 0 (m/s, > 0).
    direction : int
        +1 toward +x, −1 toward −x.
    acceleration : float
        Uniform acceleration along the direction of travel (m/s²).
    """

    start: float
    speed: float
    direction: int = 1
    acceleration: float = 0.0

    def distance(self, t: np.ndarray) -> np.ndarray:
        """Distance travelled at times t (m)."""
        return self.speed * t + 0.5 * self.acceleration * t**2

    def front_position(self, t: np.ndarray) -> np.ndarray:
        """x of the front axle at times t (m)."""
        return self.start + self.direction * self.distance(t)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        """dx/dt of every point of the vehicle at times t (m/s, signed)."""
        return self.direction * (self.speed + self.acceleration * t)

    def stop_time(self) -> float:
        """Time at which a decelerating vehicle would stop (s); inf if it never does."""
        if self.acceleration >= 0:
            return float("inf")
        return -self.speed / self.acceleration

    def time_to_travel(self, distance: float) -> float:
        """Time to travel ``distance`` (m) from t = 0 (s); inf if the vehicle stops first."""
        if distance <= 0:
            return 0.0
        a, v = self.acceleration, self.speed
        if abs(a) < 1e-14:
            return distance / v
        disc = v * v + 2 * a * distance
        if disc < 0:
            return float("inf")
        return (-v + np.sqrt(disc)) / a


def crossing_end_time(
    motions: Sequence[Motion], last_offsets: Sequence[float], length: float
) -> float:
    """Time (s) at which the last axle of the last vehicle has left a bridge of ``length`` (m).

    ``last_offsets`` are the distances of each vehicle's last axle behind its front axle (m).
    """
    end = 0.0
    for motion, offset in zip(motions, last_offsets, strict=True):
        if motion.direction > 0:
            distance = length - (motion.start - offset)
        else:
            distance = (motion.start + offset) - 0.0
        end = max(end, motion.time_to_travel(distance))
    return end


@dataclass(frozen=True)
class ContactHistory:
    """Everything about the wheels at every time step, computed before the loop.

    Arrays have a leading time axis of length ``n_times`` (t₀ … t_N) and a wheel axis of
    length ``n_wheels`` (all vehicles' wheels, in order).

    Attributes
    ----------
    t : ndarray (n_times,)
        Times (s).
    x : ndarray (n_times, n_wheels)
        Wheel positions along the bridge axis (m).
    velocity : ndarray (n_times, n_wheels)
        dx/dt of each wheel (m/s, signed).
    on_bridge : ndarray of bool (n_times, n_wheels)
        Whether the wheel loads the deck (``Bridge.on_deck``; a beam: 0 ≤ x ≤ L).
    dofs : ndarray of int (n_times, n_wheels, width)
        Bridge DOFs under each wheel (arbitrary valid index where the weight is 0); the
        width is the bridge model's (4 for a Hermite beam).
    w : ndarray (n_times, n_wheels, width)
        Weights for the deflection under the wheel (0 off the bridge).
    dw : ndarray (n_times, n_wheels, width)
        Weights for the slope dw/dx under the wheel (1/m; 0 off the bridge).
    road : ndarray (n_times, n_wheels)
        Road elevation under each wheel (m, positive up).
    road_rate : ndarray (n_times, n_wheels)
        Its time derivative along the wheel's path, r'(x) dx/dt (m/s).
    road_accel : ndarray (n_times, n_wheels)
        Its second time derivative (m/s²), by differences of road_rate (used only for the
        initial acceleration of rigid contacts).
    """

    t: np.ndarray
    x: np.ndarray
    velocity: np.ndarray
    on_bridge: np.ndarray
    dofs: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    road: np.ndarray
    road_rate: np.ndarray
    road_accel: np.ndarray

    @property
    def n_wheels(self) -> int:
        return self.x.shape[1]

    @property
    def width(self) -> int:
        """DOFs per contact row (the bridge model's stencil width)."""
        return self.dofs.shape[2]


def contact_history(
    t: np.ndarray,
    motions: Sequence[Motion],
    wheel_offsets: Sequence[np.ndarray],
    wheel_tracks: Sequence[np.ndarray],
    bridge,
    road,
    wheel_lateral: Sequence[np.ndarray] | None = None,
) -> ContactHistory:
    """Positions, contact rows and road input of every wheel at times ``t``.

    Parameters
    ----------
    t : ndarray
        Times (s).
    motions : sequence of Motion
        One per vehicle.
    wheel_offsets : sequence of ndarray
        Per vehicle, the distance of each wheel behind the vehicle's front axle (m).
    wheel_tracks : sequence of ndarray of int
        Per vehicle, the road track under each wheel.
    bridge : vbi.bridge.protocol.Bridge
        Provides ``on_deck`` and ``contact_rows``.
    road : vbi.road.Road
        Provides ``elevation`` and ``slope``.
    wheel_lateral : sequence of ndarray, optional
        Per vehicle, each wheel's lateral position y (m, positive left); default 0.
    """
    x, velocity, track, on, dofs, w, dw = _geometry(
        t, motions, wheel_offsets, wheel_tracks, bridge, wheel_lateral
    )
    # wheel by wheel (each wheel's positions in order: faster interval searches), the same
    # values point by point
    xw, tw = np.ascontiguousarray(x.T).ravel(), np.ascontiguousarray(track.T).ravel()
    r = np.ascontiguousarray(road.elevation(xw, tw).reshape(x.T.shape).T)
    slope = np.ascontiguousarray(road.slope(xw, tw).reshape(x.T.shape).T)
    rate = slope * velocity
    if len(t) > 1:
        accel = np.gradient(rate, t, axis=0)
    else:
        accel = np.zeros_like(rate)
    return ContactHistory(t, x, velocity, on, dofs, w, dw, r, rate, accel)


#: The last wheel geometries computed (:func:`_geometry`), by what they depend on: the runs
#: of a study that differ only in their road share them (and their arrays, read-only).
_GEOMETRY: dict = {}
#: Bound of the bytes the shared geometries hold (a larger geometry is not kept).
_GEOMETRY_BYTES = 64 * 2**20


def _geometry_key(t, motions, wheel_offsets, wheel_tracks, wheel_lateral) -> bytes:
    import hashlib

    h = hashlib.blake2b(digest_size=16)
    h.update(np.ascontiguousarray(t, float).tobytes())
    for motion in motions:
        h.update(repr((motion.start, motion.speed, motion.direction, motion.acceleration)).encode())
    for part in (wheel_offsets, wheel_tracks, wheel_lateral or ()):
        for a in part:
            a = np.asarray(a)
            h.update(str((a.dtype, a.shape)).encode())
            h.update(np.ascontiguousarray(a).tobytes())
        h.update(b"|")
    return h.digest()


def _geometry(t, motions, wheel_offsets, wheel_tracks, bridge, wheel_lateral):
    """Positions, speeds, tracks and contact rows of the wheels at times ``t`` (everything of
    a :class:`ContactHistory` but the road), shared by calls with equal arguments on the same
    bridge model (bridge models are immutable)."""
    key = (id(bridge), _geometry_key(t, motions, wheel_offsets, wheel_tracks, wheel_lateral))
    hit = _GEOMETRY.get(key)
    if hit is not None and hit[0] is bridge:
        return hit[1]
    xs, vs, tracks = [], [], []
    for motion, offsets, trk in zip(motions, wheel_offsets, wheel_tracks, strict=True):
        front = motion.front_position(t)[:, None]
        xs.append(front - motion.direction * np.asarray(offsets, float)[None, :])
        vs.append(np.repeat(motion.velocity(t)[:, None], len(offsets), axis=1))
        tracks.append(np.broadcast_to(np.asarray(trk, int), (len(t), len(trk))))
    x = np.concatenate(xs, axis=1)
    velocity = np.concatenate(vs, axis=1)
    track = np.concatenate(tracks, axis=1)
    if wheel_lateral is None:
        y = np.zeros_like(x)
    else:
        y = np.broadcast_to(
            np.concatenate([np.asarray(a, float) for a in wheel_lateral])[None, :], x.shape
        )
    points = np.stack([x.ravel(), y.ravel()], axis=1)
    on = np.asarray(bridge.on_deck(points), bool)
    rows = bridge.contact_rows(points[on])
    width = rows.dofs.shape[1]
    dofs = np.zeros((on.size, width), dtype=np.intp)  # off the deck: DOF 0, weight 0
    w = np.zeros((on.size, width))
    dw = np.zeros((on.size, width))
    dofs[on], w[on], dw[on] = rows.dofs, rows.w, rows.dw
    shape = (*x.shape, width)
    out = (
        x,
        velocity,
        track,
        on.reshape(x.shape),
        dofs.reshape(shape),
        w.reshape(shape),
        dw.reshape(shape),
    )
    size = sum(a.nbytes for a in out)
    if size <= _GEOMETRY_BYTES // 4:
        for a in out:
            a.flags.writeable = False
        while _GEOMETRY and size + sum(v[2] for v in _GEOMETRY.values()) > _GEOMETRY_BYTES:
            del _GEOMETRY[next(iter(_GEOMETRY))]
        _GEOMETRY[key] = (bridge, out, size)
    return out
