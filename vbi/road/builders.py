"""From component specs to evaluated profiles: one builder per ``profile:`` type.

Each builder returns one profile, or two (left, right) for components that differ between
the tracks: a random profile generated as a coherent pair, a two-track measured file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vbi.errors import InputError, Problem
from vbi.limits import over_limit
from vbi.measured import read_profile_csv, resolve_path
from vbi.road import iso8608
from vbi.road.extent import RoadExtent
from vbi.road.profiles import (
    Box,
    CosineBump,
    Harmonic,
    Profile,
    Ramp,
    SplineProfile,
    Step,
    Sum,
    Zero,
)
from vbi.road.tracks import coherence_function

__all__ = ["SEEDED_TYPES", "BuildContext", "component_profiles"]

#: Profile types whose builder draws from a seed (random profiles).
SEEDED_TYPES = frozenset({"iso8608"})


@dataclass(frozen=True)
class BuildContext:
    """What the builders need besides the component: the road's extent, the x range profiles
    must cover (extent plus half an envelope window: ``margin``), where CSV paths resolve,
    the coherence of random pairs and the number of tracks."""

    extent: RoadExtent
    x_range: tuple[float, float]
    base_dir: Path | None
    coherence: Any
    n_variants: int
    margin: float


def component_profiles(
    component: Any, ctx: BuildContext, seed: np.random.SeedSequence | None
) -> tuple[Profile, ...]:
    """The profile(s) of one component: one shared by all tracks, or (left, right).

    A component with ``track: left`` or ``track: right`` lies under that track alone (the
    other gets none of it); on a road of one track (planar vehicles) that track is the left.
    """
    profiles = _BUILDERS[component.profile](component, ctx, seed)
    track = getattr(component, "track", None)
    if track is None:
        return profiles
    if ctx.n_variants == 1:
        return profiles if track == "left" else (Zero(),)
    return (profiles[0], Zero()) if track == "left" else (Zero(), profiles[0])


def _smooth(spec, ctx, seed) -> tuple[Profile, ...]:
    return (Zero(),)


def _iso8608(spec, ctx, seed) -> tuple[Profile, ...]:
    gd0 = (
        spec.gd0
        if spec.gd0 is not None
        else iso8608.class_gd0(spec.road_class, spec.class_value or "geometric")
    )
    pair = ctx.coherence is not None and ctx.n_variants == 2
    coherence = None
    if pair:
        coherence = coherence_function(ctx.coherence.model, ctx.coherence.separation, spec.waviness)
    lo, hi = ctx.x_range
    n_tracks = 2 if pair else 1
    samples = n_tracks * max((hi - lo) / spec.dx, iso8608.PERIOD_CYCLES / (spec.band[0] * spec.dx))
    too_many = over_limit("road_samples", samples)
    if too_many:  # refused before the spectrum is allocated
        raise InputError(
            Problem(
                "iso8608 profile",
                ("dx",),
                f"x = [{lo:g}, {hi:g}] m at dx = {spec.dx:g} m (band from {spec.band[0]:g} "
                f"cycle/m), {n_tracks} track(s): {too_many}; use a larger dx, a vehicle start "
                "closer to the bridge or a faster vehicle",
            )
        )
    x, tracks = iso8608.generate(
        gd0, spec.waviness, spec.band, spec.dx, ctx.x_range, seed, 2 if pair else 1, coherence
    )
    return tuple(SplineProfile(x, z) for z in tracks)


def _harmonic(spec, ctx, seed) -> tuple[Profile, ...]:
    start = spec.start if spec.start is not None else -math.inf
    end = spec.end if spec.end is not None else math.inf
    x_ref = spec.start if spec.start is not None else 0.0
    return (Harmonic(spec.amplitude, spec.wavelength, spec.phase, x_ref, start, end),)


def _step(spec, ctx, seed) -> tuple[Profile, ...]:
    return (Step(spec.at, spec.height),)


def _ramp(spec, ctx, seed) -> tuple[Profile, ...]:
    return (Ramp(spec.at, spec.length, spec.height),)


def _bump(spec, ctx, seed) -> tuple[Profile, ...]:
    return (CosineBump(spec.at, spec.length, spec.height),)


def _pothole(spec, ctx, seed) -> tuple[Profile, ...]:
    return (Box(spec.at, spec.length, -spec.depth),)


def _plank(spec, ctx, seed) -> tuple[Profile, ...]:
    ends = {"entry": (ctx.extent.bridge_start,), "exit": (ctx.extent.bridge_end,)}
    ends["both"] = ends["entry"] + ends["exit"]
    boxes = tuple(
        Box(end + spec.offset - 0.5 * spec.length, spec.length, spec.height)
        for end in ends[spec.ends]
    )
    return (boxes[0] if len(boxes) == 1 else Sum(boxes),)


def _file(spec, ctx, seed) -> tuple[Profile, ...]:
    path = resolve_path(spec.path, ctx.base_dir)
    measured = read_profile_csv(path, spec.x_unit, spec.elevation_unit)
    x = measured.x + spec.x_offset
    lo, hi = ctx.x_range
    tol = 1e-9 * max(1.0, hi - lo)
    if x[0] > lo + tol or x[-1] < hi - tol:
        raise InputError(
            Problem(
                measured.source,
                (),
                f"covers x = [{x[0]:g}, {x[-1]:g}] m (after x_offset {spec.x_offset:g} m), "
                f"but the road needs [{lo:g}, {hi:g}] m: approach, bridge and exit"
                + (" plus half the envelope window" if ctx.margin > 0 else ""),
            )
        )
    return tuple(SplineProfile(x, z) for z in measured.tracks)


_BUILDERS = {
    "smooth": _smooth,
    "iso8608": _iso8608,
    "harmonic": _harmonic,
    "step": _step,
    "ramp": _ramp,
    "bump": _bump,
    "pothole": _pothole,
    "plank": _plank,
    "file": _file,
}
