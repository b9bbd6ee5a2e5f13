"""The built road: r(x) and dr/dx per wheel track over approach, bridge and exit.

``build_road(spec, extent, seed, base_dir)`` turns a road spec (:mod:`vbi.input.road`) into a
frozen :class:`Road`. Positions x are road coordinates (m) along the bridge from its left end
(the approach is at x < 0, vehicles drive toward +x); elevations are positive up (m).

Seeds: every random profile is a function of one integer, ``Road.seed_entropy``. An int seed
is that integer; a root ``SeedSequence(s)`` gives ``s``; a spawned child (from a batch) is
reduced to the 128-bit integer of its ``generate_state(4)``, so the child, wherever it is used,
and that recorded integer used alone, give the same road. With no seed at all, fresh entropy
comes from ``SeedSequence()`` and is recorded. Random component i of the spec (left track
first) draws from ``SeedSequence(seed_entropy, spawn_key=(i,))``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vbi.measured import read_profile_csv, resolve_path
from vbi.road.builders import SEEDED_TYPES, BuildContext, component_profiles
from vbi.road.envelope import MovingAverage
from vbi.road.extent import RoadExtent
from vbi.road.profiles import Sum, Surface

__all__ = ["Road", "RoadExtent", "build_road", "seed_entropy", "track_count"]


@dataclass(frozen=True, eq=False)
class Road:
    """Road elevation and slope per wheel track.

    Attributes
    ----------
    n_tracks : int
        1, or 2 (track 0 left, track 1 right); with road lanes (:mod:`vbi.road.lanes`)
        ``tracks_per_lane`` per lane, lane after lane.
    x_start, x_end : float
        The range (m) where the road is defined.
    seed_entropy : int or None
        The integer every random profile derives from (record it with results); None for a
        deterministic road.
    tracks_per_lane : int or None
        Tracks of each road lane; None: one lane of ``n_tracks``.
    """

    n_tracks: int
    x_start: float
    x_end: float
    seed_entropy: int | None
    surfaces: tuple[Surface, ...] = field(repr=False)
    tracks_per_lane: int | None = None

    @property
    def n_lanes(self) -> int:
        """Road lanes (:mod:`vbi.road.lanes`): 1 unless built with more."""
        return self.n_tracks // (self.tracks_per_lane or self.n_tracks)

    def elevation(self, x, track=0) -> np.ndarray:
        """Elevation r (m, positive up) at positions x (m) on ``track``.

        Parameters
        ----------
        x : array_like
            Positions (m) in [x_start, x_end].
        track : int or array_like of int
            Track index (0 left, 1 right), broadcast with x.

        Raises
        ------
        ValueError
            x outside [x_start, x_end] (the message names the range) or no such track.
        """
        return self._evaluate("elevation", x, track)

    def slope(self, x, track=0) -> np.ndarray:
        """Slope dr/dx (m/m) at x (m) on ``track``: the derivative of :meth:`elevation`."""
        return self._evaluate("slope", x, track)

    def _evaluate(self, what: str, x, track) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        tracks = self._check_tracks(track)
        self._check_range(x)
        shape = np.broadcast_shapes(x.shape, tracks.shape)
        if tracks.ndim and tracks.size and tracks.min() == tracks.max():
            tracks = tracks.reshape(-1)[0]  # one track (a planar vehicle): no masks
        if tracks.ndim == 0:
            out = getattr(self.surfaces[int(tracks)], what)(x)
            return np.broadcast_to(out, shape).copy()[()]
        xb, tb = np.broadcast_arrays(x, tracks)
        out = np.empty(xb.shape)
        for k in np.unique(tb):
            mask = tb == k
            out[mask] = getattr(self.surfaces[int(k)], what)(xb[mask])
        return out

    def _check_tracks(self, track) -> np.ndarray:
        tracks = np.asarray(track)
        if tracks.dtype.kind not in "iu":
            raise ValueError(f"track must be an integer (0 left, 1 right), got {track!r}")
        if tracks.size and (tracks.min() < 0 or tracks.max() >= self.n_tracks):
            bad = tracks.min() if tracks.min() < 0 else tracks.max()
            per = self.tracks_per_lane or self.n_tracks
            raise ValueError(
                f"no road track {bad}: this road has {self.n_tracks} track(s)"
                + (
                    f" ({self.n_lanes} lanes of {per})"
                    if self.n_lanes > 1
                    else " (0 left, 1 right)"
                    if self.n_tracks == 2
                    else " (track 0)"
                )
            )
        return tracks

    def _check_range(self, x: np.ndarray) -> None:
        if x.size == 0:
            return
        lo, hi = np.min(x), np.max(x)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ValueError("road profile evaluated at a non-finite x")
        tol = 1e-9 * max(1.0, self.x_end - self.x_start)
        if lo < self.x_start - tol or hi > self.x_end + tol:
            bad = lo if lo < self.x_start - tol else hi
            raise ValueError(
                f"x = {bad:.6g} m is outside the road profile's range "
                f"[{self.x_start:g}, {self.x_end:g}] m (approach, bridge and exit)"
            )


# --------------------------------------------------------------------------- seeds


def seed_entropy(seed: int | np.random.SeedSequence | None) -> int:
    """The integer a random road derives from (module docstring).

    Parameters
    ----------
    seed : int, numpy.random.SeedSequence or None
        None draws fresh entropy.
    """
    if seed is None:
        return int(np.random.SeedSequence().entropy)
    if isinstance(seed, np.random.SeedSequence):
        if not seed.spawn_key and isinstance(seed.entropy, int) and seed.pool_size == 4:
            return int(seed.entropy)
        words = seed.generate_state(4, np.uint32)
        return sum(int(w) << (32 * i) for i, w in enumerate(words))
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise TypeError(f"seed must be an int or numpy.random.SeedSequence, got {seed!r}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    return int(seed)


# --------------------------------------------------------------------------- building


def build_road(
    spec: Any,
    extent: RoadExtent,
    seed: int | np.random.SeedSequence | None = None,
    base_dir: str | Path | None = None,
) -> Road:
    """Build the road of ``spec`` over ``extent``.

    Parameters
    ----------
    spec : RoadSpec
        The validated road spec (:mod:`vbi.input.road`; read by attribute: ``track_plans()``,
        ``is_random``, ``seed``, ``coherence_spec``, ``components_with_paths()``).
    extent : RoadExtent
        x range (m), bridge ends (m) and number of wheel tracks.
    seed : int or numpy.random.SeedSequence, optional
        Overrides the spec's ``seed`` (batch studies pass child seeds).
    base_dir : str or Path, optional
        Directory that relative CSV paths in the spec resolve against (the referring file's).

    Returns
    -------
    Road

    Raises
    ------
    InputError
        A measured-profile file that is missing, malformed or does not cover the extent.
    """
    plans = spec.track_plans()
    entropy = None
    if spec.is_random:
        entropy = seed_entropy(seed if seed is not None else spec.seed)
    margin = max((0.5 * p.envelope.window for p in plans if p.envelope), default=0.0)
    ctx = BuildContext(
        extent,
        (extent.x_start - margin, extent.x_end + margin),
        Path(base_dir) if base_dir is not None else None,
        spec.coherence_spec,
        extent.n_tracks,
        margin,
    )
    counter = iter(range(10**9))
    variants = [_plan_variants(plan, ctx, entropy, counter) for plan in plans]
    # track t: variant t of its own plan (left/right form) or of the only plan
    surfaces = tuple(variants[min(t, len(plans) - 1)][t] for t in range(extent.n_tracks))
    return Road(extent.n_tracks, extent.x_start, extent.x_end, entropy, surfaces)


def _plan_variants(plan, ctx: BuildContext, entropy, counter) -> list[Surface]:
    """The plan's surface for each track (left, right): components with one variant are
    shared, those with two (a coherent random pair, a two-track file) give one to each."""
    per_component = []
    for _, component in plan.components:
        child = None
        if component.profile in SEEDED_TYPES:
            child = np.random.SeedSequence(entropy, spawn_key=(next(counter),))
        per_component.append(component_profiles(component, ctx, child))
    out = []
    for v in range(ctx.n_variants):
        parts = tuple(p[v] if len(p) > 1 else p[0] for p in per_component)
        surface: Surface = parts[0] if len(parts) == 1 else Sum(parts)
        if plan.envelope is not None:
            surface = MovingAverage(surface, plan.envelope.window)
        out.append(surface)
    return out


def track_count(spec: Any, base_dir: str | Path | None = None) -> int:
    """Number of distinct wheel tracks ``spec`` defines: 2 for left/right tracks, a coherent
    random pair, a component under one track or a two-track measured file; else 1."""
    if len(spec.track_plans()) == 2 or spec.coherence_spec is not None:
        return 2
    if any(getattr(c, "track", None) is not None for _, c in spec.components_with_paths()):
        return 2
    base = Path(base_dir) if base_dir is not None else None
    for _, c in spec.components_with_paths():
        if c.profile == "file":
            measured = read_profile_csv(resolve_path(c.path, base), c.x_unit, c.elevation_unit)
            if len(measured.tracks) == 2:
                return 2
    return 1
