"""What the deck kinds (``plate``, ``grillage``) share in their input: lanes.

A deck file may define traffic lanes, numbered from 1 in the order written::

    lanes:
      - {centre: -1.75, width: 3.5}   # lane 1: centre line y (m, positive left), width (m)
      - {centre: 1.75, width: 3.5}

A case puts a vehicle in a lane (``lane: 1``: its centre line on the lane's) or at a lateral
position (``y: 1.75``, m); see :mod:`vbi.case`.
"""

from __future__ import annotations

from vbi.spec import Finite, Positive, Spec, bad

__all__ = ["Lane", "check_lanes"]


class Lane(Spec):
    """A traffic lane: its centre line ``centre`` (y, m, positive left) and ``width`` (m)."""

    centre: Finite("m")
    width: Positive("m")


def check_lanes(lanes: tuple[Lane, ...], y_min: float, y_max: float) -> tuple[Lane, ...]:
    """``lanes`` if each lies on the deck [y_min, y_max] (m), else a validation error."""
    for i, lane in enumerate(lanes):
        lo, hi = lane.centre - lane.width / 2, lane.centre + lane.width / 2
        if lo < y_min - 1e-9 or hi > y_max + 1e-9:
            raise bad(
                "lane {n} spans y in [{lo}, {hi}] m, off the deck [{y_min}, {y_max}] m",
                n=i + 1,
                lo=f"{lo:g}",
                hi=f"{hi:g}",
                y_min=f"{y_min:g}",
                y_max=f"{y_max:g}",
            )
    return lanes
