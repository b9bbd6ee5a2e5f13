"""Bridge events: the trucks that are on the bridge together cross in one simulation.

A truck is on the bridge from its front axle's arrival at the lane's entry end (``time``)
until its rear axle leaves the far end, ``time + (L + length) / speed``. Trucks whose
presence intervals overlap, directly or through a chain of others, form one event (the
connected components of the overlap relation, by one sweep in arrival order); an event
begins with its first arrival. Touching intervals (one leaves as the next enters) are two
events. Each event is simulated from rest with every truck on the approach road: the first
truck starts ``approach`` m before the bridge, the others where they are at that moment,
so that every truck reaches the bridge at its own arrival time. The bridge is taken at rest
at the start of each event (the previous event's free vibration, at 3 % damping and a few
hertz, has decayed within seconds; the mean gap between events is minutes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi.traffic.stream import Stream

__all__ = ["Events", "cut_events", "vehicle_starts"]


@dataclass(frozen=True)
class Events:
    """Events of a stream.

    Attributes
    ----------
    first : ndarray of int
        Index of each event's first truck in the stream (events are contiguous runs of
        trucks in arrival order: ``trucks(e) = range(first[e], first[e + 1])``).
    leave : ndarray
        Per truck, when its rear axle leaves the bridge [s].
    n_trucks : int
    """

    first: np.ndarray
    leave: np.ndarray
    n_trucks: int

    def __len__(self) -> int:
        return len(self.first)

    def trucks(self, e: int) -> range:
        end = self.first[e + 1] if e + 1 < len(self.first) else self.n_trucks
        return range(int(self.first[e]), int(end))

    def sizes(self) -> np.ndarray:
        return np.diff(np.append(self.first, self.n_trucks))


def presence(stream: Stream, bridge_length: float) -> np.ndarray:
    """Per truck, when its rear axle leaves the bridge [s]."""
    return stream.time + (bridge_length + stream.length) / stream.speed


def cut_events(stream: Stream, bridge_length: float) -> Events:
    """Group the trucks of ``stream`` (sorted by arrival) into events."""
    leave = presence(stream, bridge_length)
    if len(stream) == 0:
        return Events(np.zeros(0, int), leave, 0)
    # truck k starts a new event iff it arrives at or after every earlier truck has left
    running = np.maximum.accumulate(leave)
    new = np.ones(len(stream), bool)
    new[1:] = stream.time[1:] >= running[:-1]
    return Events(np.flatnonzero(new), leave, len(stream))


def vehicle_starts(
    stream: Stream, trucks: range, directions: np.ndarray, bridge_length: float, approach: float
) -> tuple[np.ndarray, float]:
    """Front-axle positions at the event's t = 0 [m] and the event's start time [s].

    ``directions`` per lane (+1: enters at x = 0, −1: at x = L).
    """
    idx = np.asarray(trucks)
    t, v = stream.time[idx], stream.speed[idx]
    rel = t - t[0]  # times from the first arrival: no round-off of the stream's clock
    lead = float(np.min(rel - approach / v))
    t0 = float(t[0]) + lead
    behind = v * (rel - lead)  # distance before the entry end at t0
    d = directions[stream.lane[idx]]
    starts = np.where(d > 0, -behind, bridge_length + behind)
    return starts, t0
