"""Where a road must be defined: the x range any wheel reaches, the bridge ends, the tracks."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["RoadExtent"]


@dataclass(frozen=True)
class RoadExtent:
    """Where the road must be defined.

    Attributes
    ----------
    x_start, x_end : float
        Range of x (m) any wheel may reach: approach, bridge and exit.
    bridge_start, bridge_end : float
        The bridge's ends (m), where planks / expansion joints sit.
    n_tracks : int
        1 (planar vehicles) or 2 (left and right wheel tracks).
    """

    x_start: float
    x_end: float
    bridge_start: float
    bridge_end: float
    n_tracks: int = 1

    def __post_init__(self) -> None:
        values = (self.x_start, self.x_end, self.bridge_start, self.bridge_end)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"road extent must be finite, got {values}")
        if not self.x_start < self.x_end:
            raise ValueError(f"road extent needs x_start < x_end, got {self.x_start, self.x_end}")
        if not self.bridge_start <= self.bridge_end:
            raise ValueError("road extent needs bridge_start <= bridge_end")
        if self.n_tracks not in (1, 2):
            raise ValueError(f"n_tracks must be 1 or 2, got {self.n_tracks}")
