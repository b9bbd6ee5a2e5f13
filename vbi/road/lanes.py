"""Road lanes: one realisation of a case's road per lane of traffic.

Each traffic lane of a bridge has its own surface. A case's vehicle entry names the road
lane its wheels ride (``road_lane``, from 1; default 1); the road then has one realisation
of the case's road spec per lane:

- lane 1 is the road of the case's seed itself, so a case whose vehicles all ride lane 1 is
  the road it always was;
- lane k >= 2 is the same spec built from its own seed, the integer
  :func:`lane_entropy` (``SeedSequence(entropy, spawn_key=(ROAD_LANES, k − 1))`` reduced to
  128 bits, :func:`vbi.road.model.seed_entropy`): ``vbi run`` of a case with that number as
  ``road.seed`` rides lane k's road on its lane 1;
- a deterministic road (smooth, a bump, a plank) is the same in every lane.

Each lane has the tracks a single road would have (1, or 2 for 3D vehicles: left and right,
a coherent pair if the spec asks for one); lane k's track t is road track
``(k − 1) · tracks_per_lane + t``. Left and right are those of the lane's own direction of
travel (a vehicle driving toward −x has its left wheels on its lane's track 0, which lies on
the −y side of the lane), and every lane is a fixed surface r(x) over the bridge's x: a
vehicle toward −x meets it from x = L down to 0, in its own direction of travel.
"""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path
from typing import Any

import numpy as np

from vbi.road.extent import RoadExtent
from vbi.road.model import Road, build_road, seed_entropy

__all__ = ["ROAD_LANES", "build_lane_road", "lane_entropy", "lane_track"]

#: First spawn-key word of the road lanes' seeds (apart from the components' children).
ROAD_LANES = 0x1A4E_5EED


def lane_entropy(entropy: int, lane: int) -> int:
    """The seed (an integer) of road lane ``lane`` (from 1) of a road seeded ``entropy``.

    Lane 1 is ``entropy`` itself; lane k >= 2 the 128-bit integer of
    ``SeedSequence(entropy, spawn_key=(ROAD_LANES, k − 1))``.
    """
    if lane < 1:
        raise ValueError(f"road lanes are numbered from 1, got {lane}")
    if lane == 1:
        return int(entropy)
    return seed_entropy(np.random.SeedSequence(int(entropy), spawn_key=(ROAD_LANES, lane - 1)))


def lane_track(lane: int, track: np.ndarray | int, tracks_per_lane: int) -> np.ndarray:
    """The road track of ``track`` (0 left, 1 right) of road lane ``lane`` (from 1)."""
    return (lane - 1) * tracks_per_lane + np.asarray(track)


class _Lane:
    """The surfaces of one random road lane, built when one of them is first evaluated (the
    same surfaces as built at once: a function of the spec, the extent and the lane's seed)."""

    def __init__(self, spec: Any, extent: RoadExtent, entropy: int, base_dir) -> None:
        self._args = (spec, extent, entropy, base_dir)
        self._surfaces: tuple | None = None

    def surface(self, track: int):
        if self._surfaces is None:
            self._surfaces = build_road(*self._args).surfaces
        return self._surfaces[track]


class _LaneTrack:
    """Track ``track`` of a :class:`_Lane` (a :class:`~vbi.road.profiles.Surface`)."""

    def __init__(self, lane: _Lane, track: int) -> None:
        self._lane, self._track = lane, track

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return self._lane.surface(self._track).elevation(x)

    def slope(self, x: np.ndarray) -> np.ndarray:
        return self._lane.surface(self._track).slope(x)

    def integral(self, x: np.ndarray) -> np.ndarray:
        return self._lane.surface(self._track).integral(x)


def build_lane_road(
    spec: Any,
    extent: RoadExtent,
    n_lanes: int = 1,
    seed: int | np.random.SeedSequence | None = None,
    base_dir: str | Path | None = None,
    lanes: Collection[int] | None = None,
) -> Road:
    """The road of ``spec`` over ``extent`` with ``n_lanes`` road lanes (module docstring).

    Parameters
    ----------
    spec : RoadSpec
    extent : RoadExtent
        The x range (m), bridge ends and the tracks of *one* lane.
    n_lanes : int
        Road lanes (>= 1); 1 gives exactly :func:`vbi.road.build_road`'s road.
    seed : int or numpy.random.SeedSequence, optional
        Overrides the spec's seed (lane 1's).
    base_dir : str or Path, optional
    lanes : collection of int, optional
        The road lanes that carry wheels (None: all). The random surfaces of the others are
        built only if they are evaluated (the same surfaces: a traffic event of one lane
        does not generate the other lane's road).

    Returns
    -------
    Road
        ``n_lanes × extent.n_tracks`` tracks; its ``seed_entropy`` is lane 1's.
    """
    if n_lanes < 1:
        raise ValueError(f"n_lanes must be >= 1, got {n_lanes}")
    if n_lanes == 1 or not spec.is_random or lanes is None or 1 in lanes:
        first = build_road(spec, extent, seed=seed, base_dir=base_dir)
        if n_lanes == 1:
            return first
        entropy, surfaces = first.seed_entropy, list(first.surfaces)
    else:  # lane 1 carries no wheel: its surfaces when evaluated (build_road's entropy)
        entropy = seed_entropy(seed if seed is not None else spec.seed)
        surfaces = _lane_tracks(spec, extent, entropy, base_dir)
    for lane in range(2, n_lanes + 1):
        if entropy is None:  # deterministic: the same surface in every lane
            surfaces += surfaces[: extent.n_tracks]
        elif lanes is None or lane in lanes:
            surfaces += build_road(spec, extent, lane_entropy(entropy, lane), base_dir).surfaces
        else:
            surfaces += _lane_tracks(spec, extent, lane_entropy(entropy, lane), base_dir)
    return Road(
        len(surfaces),
        extent.x_start,
        extent.x_end,
        entropy,
        tuple(surfaces),
        tracks_per_lane=extent.n_tracks,
    )


def _lane_tracks(spec: Any, extent: RoadExtent, entropy: int, base_dir) -> list:
    lane = _Lane(spec, extent, entropy, base_dir)
    return [_LaneTrack(lane, t) for t in range(extent.n_tracks)]
