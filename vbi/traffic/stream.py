"""The seeded truck stream: arrivals per lane, the class and the sampled properties of each.

Day ``d`` of lane ``j`` is drawn from its own generator,
``SeedSequence((seed, TRAFFIC_STREAM), spawn_key=(j, d))``, so a stream of more days begins
with the same trucks, and the stream does not depend on how the runs are later scheduled.
Within a lane and day:

- arrival times (the front axle reaching the lane's entry end of the bridge) from the
  headways: exponential of mean 3600 / ``flow`` s (Poisson arrivals), or the ``headway``
  distribution, starting at the day's start; for a flow that varies over the day, the
  arrivals of a non-homogeneous Poisson process (:mod:`vbi.traffic.flows`);
- then, in arrival order, each truck is delayed as little as needed for its front axle to
  stay ``min_gap`` m behind the rear axle of the truck ahead in its lane while both are on
  the bridge (speeds are constant, so the clearance is linear in time: it is checked when
  the follower enters and when the leader leaves);
- the class of each truck by the class shares; per class, speed, gross weight and spacings
  by inversion of their marginals at correlated uniforms (Gaussian copula,
  :mod:`vbi.traffic.distributions`), the axle-load shares from a Dirichlet.

Plain numpy: no input layer. :class:`ClassModel` and :class:`LaneModel` are built from the
traffic file by :func:`vbi.traffic.study.models_from`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from vbi.traffic.distributions import Marginal, correlated_uniforms, dirichlet_shares
from vbi.traffic.flows import hourly_arrivals

__all__ = ["DAY", "TRAFFIC_STREAM", "ClassModel", "LaneModel", "Stream", "generate"]

#: Seconds per day.
DAY = 86400.0

#: Second entropy word of the traffic stream (apart from the event road seeds).
TRAFFIC_STREAM = 0x7EAF_F1C5


@dataclass(frozen=True)
class ClassModel:
    """A vehicle class as the sampler sees it.

    Attributes
    ----------
    name : str
    share : float
        Relative share of the trucks (normalised over the fleet).
    n_axles : int
    speed : Marginal
        [m/s]
    gross_weight : Marginal or None
        [N]; None: the parent's.
    shares_mean : ndarray or None
        Mean axle-load shares; None: the parent's.
    concentration : float or None
        Dirichlet concentration of the shares.
    spacings : tuple of Marginal, or None
        [m], front to rear; None: the parent's (``parent_spacings``).
    parent_spacings : ndarray
        The parent vehicle's axle spacings [m].
    correlation : ndarray
        Correlation of the normal scores of :attr:`properties`.
    properties : tuple of str
        ``speed``, then ``gross_weight`` if sampled, then ``spacings[i]``.
    """

    name: str
    share: float
    n_axles: int
    speed: Marginal
    gross_weight: Marginal | None
    shares_mean: np.ndarray | None
    concentration: float | None
    spacings: tuple[Marginal, ...] | None
    parent_spacings: np.ndarray
    correlation: np.ndarray
    properties: tuple[str, ...] = field(default=())


@dataclass(frozen=True)
class LaneModel:
    """A lane: ``direction`` (+1 toward +x), ``flow`` [trucks/s, the day's mean] or
    ``headway`` [s]; ``hourly`` [trucks/h in hour 0 … 23] for a flow that varies over the
    day (:mod:`vbi.traffic.flows`)."""

    name: str
    direction: int
    flow: float | None = None
    headway: Marginal | None = None
    hourly: np.ndarray | None = None

    def mean_rate(self) -> float:
        """Mean arrivals per second."""
        return self.flow if self.flow is not None else 1.0 / self.headway.mean()


@dataclass(frozen=True)
class Stream:
    """Trucks sorted by arrival time; one entry per truck in every array.

    Attributes
    ----------
    time : ndarray
        Arrival of the front axle at the lane's entry end of the bridge [s from the start].
    lane, cls : ndarray of int
        Indices into the lanes and the fleet classes.
    speed : ndarray
        [m/s]
    gross_weight : ndarray
        [N]; NaN where the class keeps its parent's.
    shares : ndarray (n, max axles)
        Axle-load shares (NaN-padded; all NaN where the class keeps the parent's).
    spacings : ndarray (n, max axles − 1)
        Axle spacings [m], NaN-padded.
    length : ndarray
        Front to rear axle [m].
    duration : float
        Span of the stream [s].
    """

    time: np.ndarray
    lane: np.ndarray
    cls: np.ndarray
    speed: np.ndarray
    gross_weight: np.ndarray
    shares: np.ndarray
    spacings: np.ndarray
    length: np.ndarray
    duration: float

    def __len__(self) -> int:
        return len(self.time)


def _generator(seed: int, lane: int, day: int) -> np.random.Generator:
    seq = np.random.SeedSequence((int(seed), TRAFFIC_STREAM), spawn_key=(int(lane), int(day)))
    return np.random.Generator(np.random.PCG64(seq))


def _arrivals(rng: np.random.Generator, lane: LaneModel, span: float) -> np.ndarray:
    """Arrival times in [0, span) from the lane's headways (a day of its hourly flows)."""
    if lane.hourly is not None:
        return hourly_arrivals(rng, lane.hourly)
    mean = 1.0 / lane.flow if lane.flow is not None else lane.headway.mean()
    out, t = [], 0.0
    while t < span:
        n = max(16, int(1.2 * (span - t) / mean) + 16)
        if lane.flow is not None:
            h = rng.exponential(mean, n)
        else:
            h = lane.headway.sample(rng.random(n))
        times = t + np.cumsum(h)
        out.append(times)
        t = float(times[-1])
    times = np.concatenate(out) if out else np.zeros(0)
    return times[times < span]


def _properties(rng: np.random.Generator, c: ClassModel, n: int, max_axles: int) -> dict:
    u = correlated_uniforms(rng, n, c.correlation)
    column = {p: u[:, k] for k, p in enumerate(c.properties)}
    speed = c.speed.sample(column["speed"])
    weight = (
        c.gross_weight.sample(column["gross_weight"])
        if c.gross_weight is not None
        else np.full(n, np.nan)
    )
    spacings = np.full((n, max_axles - 1), np.nan)
    if c.spacings is not None:
        for i, m in enumerate(c.spacings):
            spacings[:, i] = m.sample(column[f"spacings[{i}]"])
    else:
        spacings[:, : c.n_axles - 1] = c.parent_spacings
    shares = np.full((n, max_axles), np.nan)
    if c.shares_mean is not None:
        shares[:, : c.n_axles] = dirichlet_shares(rng, n, c.shares_mean, c.concentration)
    return {"speed": speed, "gross_weight": weight, "spacings": spacings, "shares": shares}


def _keep_gaps(stream: dict, lane_mask: np.ndarray, bridge_length: float, gap: float) -> None:
    """Delay trucks of one lane (in arrival order) to keep ``gap`` m of clearance."""
    idx = np.flatnonzero(lane_mask)
    t, v, ln = stream["time"], stream["speed"], stream["length"]
    for a, b in itertools.pairwise(idx):
        entry = t[a] + (ln[a] + gap) / v[a]  # leader's rear axle gap m past the entry
        leave = t[a] + (bridge_length + ln[a]) / v[a] - (bridge_length - gap) / v[b]
        t[b] = max(t[b], entry, leave)


def generate(
    seed: int,
    lanes: list[LaneModel],
    classes: list[ClassModel],
    duration: float,
    bridge_length: float,
    min_gap: float = 5.0,
) -> Stream:
    """The stream of ``duration`` s (fractional days allowed) over a bridge of
    ``bridge_length`` m (for the gap rule)."""
    share = np.array([c.share for c in classes], float)
    share = share / share.sum()
    max_axles = max(c.n_axles for c in classes)
    parts = []
    for j, lane in enumerate(lanes):
        lane_parts = []
        for d in range(math.ceil(duration / DAY)):
            rng = _generator(seed, j, d)
            # a whole day always (cut below): the draws never depend on the duration
            times = d * DAY + _arrivals(rng, lane, DAY)
            cls = rng.choice(len(classes), size=len(times), p=share)
            part = {
                "time": times,
                "lane": np.full(len(times), j),
                "cls": cls,
                "speed": np.zeros(len(times)),
                "gross_weight": np.full(len(times), np.nan),
                "shares": np.full((len(times), max_axles), np.nan),
                "spacings": np.full((len(times), max_axles - 1), np.nan),
            }
            for k, c in enumerate(classes):
                mask = cls == k
                for key, value in _properties(rng, c, int(mask.sum()), max_axles).items():
                    part[key][mask] = value
            lane_parts.append(part)
        lane_data = {k: np.concatenate([p[k] for p in lane_parts]) for k in lane_parts[0]}
        lane_data["length"] = np.nansum(lane_data["spacings"], axis=1)
        _keep_gaps(lane_data, np.ones(len(lane_data["time"]), bool), bridge_length, min_gap)
        keep = lane_data["time"] < duration
        parts.append({k: v[keep] for k, v in lane_data.items()})
    data = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    order = np.lexsort((data["lane"], data["time"]))
    return Stream(**{k: v[order] for k, v in data.items()}, duration=float(duration))


def replay(
    time: np.ndarray,
    lane: np.ndarray,
    cls: np.ndarray,
    speed: np.ndarray,
    gross_weight: np.ndarray,
    axle_loads: np.ndarray,
    spacings: np.ndarray,
    duration: float,
) -> Stream:
    """A stream of given trucks (a weigh-in-motion record): shares from the axle loads."""
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = axle_loads / np.nansum(axle_loads, axis=1, keepdims=True)
    order = np.lexsort((lane, time))
    data = {
        "time": np.asarray(time, float),
        "lane": np.asarray(lane, int),
        "cls": np.asarray(cls, int),
        "speed": np.asarray(speed, float),
        "gross_weight": np.asarray(gross_weight, float),
        "shares": shares,
        "spacings": np.asarray(spacings, float),
        "length": np.nansum(spacings, axis=1),
    }
    return Stream(**{k: v[order] for k, v in data.items()}, duration=float(duration))
