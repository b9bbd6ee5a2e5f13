"""A traffic run as a study of the batch engine: one run per bridge event.

:class:`TrafficStudy` offers what :func:`vbi.batch.run_study` and the study store use of a
study (``n_runs``, ``case_data``, ``values``, ``parameters``, ``numeric_parameters``,
``digest``, ``seed``, ...), so a traffic simulation is run, stored, journalled and resumed
exactly as ``vbi batch`` runs a study. Run ``i`` is event ``i`` of the stream; its case has
every truck of the event as a vehicle (scaled from its class's parent,
:mod:`vbi.traffic.fleet`), the traffic file's road (a realisation per event from the run
seed, as in a study, and per lane: lane j's trucks ride ``road_lane`` j, :mod:`vbi.road.lanes`),
solver and sensors. The reducer's static reference (the static axle
loads at the same positions, :mod:`vbi.reduce`) is each event's static twin.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vbi.config import Document, load_document, read_yaml, validate
from vbi.errors import InputError, Problem
from vbi.limits import over_limit
from vbi.traffic.events import Events, cut_events, vehicle_starts
from vbi.traffic.fleet import axle_count, scaled_vehicle, unsprung_weight, vehicle_model
from vbi.traffic.spec import ClassSpec, TrafficSpec
from vbi.traffic.stream import DAY, ClassModel, LaneModel, Stream, generate
from vbi.vehicle.model import STANDARD_GRAVITY

__all__ = ["FORMAT", "TrafficStudy", "check_document", "load_traffic", "traffic_study"]

#: Version of the normalised form that the digest is taken of (2: a road per lane).
FORMAT = 2

#: Parameters recorded per event (numeric ones first).
PARAMETERS = ("day", "t_s", "n_trucks", "gross_weight_n", "trucks")


def _correlation(c: ClassSpec) -> np.ndarray:
    props = c.properties()
    r = np.eye(len(props))
    for item in c.correlation:
        a, b = (props.index(p) for p in item.between)
        r[a, b] = r[b, a] = item.r
    return r


def _class_model(doc: Document, k: int, c: ClassSpec, parent: dict) -> ClassModel:
    at = ("fleet", k)
    n = axle_count(parent)
    if c.spacings is not None and len(c.spacings) != n - 1:
        raise doc.error(
            (*at, "spacings"), f"{len(c.spacings)} spacings for the {n} axles of its model"
        )
    if c.axle_shares is not None and len(c.axle_shares.mean) != n:
        raise doc.error(
            (*at, "axle_shares", "mean"),
            f"{len(c.axle_shares.mean)} shares for the {n} axles of its model",
        )
    floor = unsprung_weight(parent)
    if c.gross_weight is not None:
        m = c.gross_weight.marginal()
        low = m.params["value"] if m.kind == "fixed" else m.low
        if low is None or low <= floor:
            raise doc.error(
                (*at, "gross_weight"),
                f"must stay above the model's unsprung weight {floor:.6g} N: give 'low' "
                f"(N) above it (got {'none' if low is None else f'{low:.6g}'})",
            )
    corr = _correlation(c)
    if np.min(np.linalg.eigvalsh(corr)) <= 0:
        raise doc.error((*at, "correlation"), "the correlations are not positive definite")
    try:
        offsets = np.asarray(vehicle_model(parent).axle_offsets, float)
    except InputError as exc:
        raise doc.error((*at, "model"), "; ".join(p.message for p in exc.problems)) from None
    return ClassModel(
        c.name,
        c.share,
        n,
        c.speed.marginal(),
        c.gross_weight.marginal() if c.gross_weight is not None else None,
        np.asarray(c.axle_shares.mean, float) if c.axle_shares is not None else None,
        c.axle_shares.concentration if c.axle_shares is not None else None,
        tuple(m.marginal() for m in c.spacings) if c.spacings is not None else None,
        np.diff(offsets) if n > 1 else np.zeros(0),
        corr,
        tuple(c.properties()),
    )


def _lane_model(lane) -> LaneModel:
    headway = lane.headway.marginal() if lane.headway is not None else None
    hourly = lane.hourly()
    if hourly is not None:  # a flow that varies over the day
        return LaneModel(lane.name, lane.direction, float(np.mean(hourly)) / 3600.0, None, hourly)
    flow = lane.flow / 3600.0 if lane.flow is not None else None
    return LaneModel(lane.name, lane.direction, flow, headway)


@dataclass(frozen=True)
class Traffic:
    """A validated traffic file: the spec, the classes' parent vehicles and the models."""

    spec: TrafficSpec
    document: Document
    parents: tuple[dict, ...]
    classes: tuple[ClassModel, ...]
    lanes: tuple[LaneModel, ...]
    parent_weights: tuple[float, ...]  # N


def traffic_from(doc: Document) -> Traffic:
    """Validate a traffic document (and load its classes' vehicles)."""
    spec = validate(TrafficSpec, doc)
    parents, classes = [], []
    for k, c in enumerate(spec.fleet):
        at = ("fleet", k, "model")
        data = (
            load_document(c.model, "vehicle", doc, at).data if isinstance(c.model, str) else c.model
        )
        if not isinstance(data, dict) or data.get("towed") is not None:
            raise doc.error(at, "expected a vehicle without a towed trailer")
        parents.append(data)
        classes.append(_class_model(doc, k, c, data))
    lanes = tuple(_lane_model(lane) for lane in spec.lanes)
    weights = tuple(vehicle_model(p).gross_weight(STANDARD_GRAVITY) for p in parents)
    return Traffic(spec, doc, tuple(parents), tuple(classes), lanes, weights)


def load_traffic(path: str | Path) -> Traffic:
    doc = read_yaml(path)
    if not isinstance(doc.data, dict):
        raise doc.error((), "expected a traffic file: a mapping with name, lanes, fleet")
    return traffic_from(doc)


def check_document(doc: Document) -> Traffic:
    """``vbi validate`` for traffic files."""
    return traffic_from(doc)


@dataclass(frozen=True)
class TrafficStudy:
    """N days of a traffic stream over one bridge, as the batch engine's study.

    Attributes
    ----------
    traffic : Traffic
    bridge : dict
        The bridge's data (library reference inlined).
    bridge_length : float
        [m]
    days : float
    seed : int
    stream : Stream
    events : Events
    normalised : dict
    digest : str
    """

    traffic: Traffic
    bridge: dict
    bridge_length: float
    days: float
    seed: int
    stream: Stream
    events: Events
    normalised: dict
    digest: str
    grid_keys: list = field(default_factory=list)  # none: every event is its own point
    inputs: dict = field(default_factory=dict)  # file read -> SHA-256 (see vbi.batch.Study)

    # the study interface ------------------------------------------------------------

    @property
    def name(self) -> str:
        return self.traffic.spec.name

    @property
    def description(self) -> str:
        return self.traffic.spec.description

    @property
    def document(self) -> Document:
        return self.traffic.document

    @property
    def base(self) -> Document:
        return self.traffic.document

    @property
    def n_runs(self) -> int:
        return len(self.events)

    @property
    def parameters(self) -> list[str]:
        return list(PARAMETERS)

    def numeric_parameters(self) -> dict[str, bool]:
        return {key: key != "trucks" for key in PARAMETERS}

    def values(self, index: int, entropy: int | None = None) -> dict[str, Any]:
        """What event ``index`` is: its day, start, trucks."""
        trucks = self.events.trucks(index)
        s, spec = self.stream, self.traffic.spec
        weights = [self._weight(k) for k in trucks]
        return {
            "day": math.floor(s.time[trucks.start] / DAY),
            "t_s": float(s.time[trucks.start]),
            "n_trucks": len(trucks),
            "gross_weight_n": float(sum(weights)),
            "trucks": [
                {
                    "class": spec.fleet[int(s.cls[k])].name,
                    "lane": spec.lanes[int(s.lane[k])].name,
                    "t_s": float(s.time[k]),
                    "speed_m_s": float(s.speed[k]),
                    "gross_weight_n": w,
                }
                for k, w in zip(trucks, weights, strict=True)
            ],
        }

    def _weight(self, k: int) -> float:
        w = float(self.stream.gross_weight[k])
        return self.traffic.parent_weights[int(self.stream.cls[k])] if math.isnan(w) else w

    #: The batch workers turn :meth:`case_data` (an event's recipe) into its case: the
    #: trucks' vehicles are scaled there, in parallel, not in the parent.
    expand = "vbi.traffic.study:expand_event"

    def _truck(self, k: int) -> dict:
        """The recipe of truck ``k``'s vehicle (plain data)."""
        s = self.stream
        c = int(s.cls[k])
        n = self.traffic.classes[c].n_axles
        w = float(s.gross_weight[k])
        shares = s.shares[k, :n]
        return {
            "parent": c,
            "gross_weight": None if math.isnan(w) else w,
            "shares": None if np.isnan(shares).any() else shares.tolist(),
            "spacings": s.spacings[k, : n - 1].tolist(),
            "name": f"{self.traffic.spec.fleet[c].name}-{k}",
        }

    def vehicle(self, k: int) -> dict:
        """The vehicle mapping of truck ``k`` of the stream."""
        truck = self._truck(k)
        return _vehicle(truck, self.traffic.parents[truck["parent"]])

    def case_data(self, index: int, entropy: int | None = None, cache: dict | None = None) -> dict:
        """The recipe of event ``index``: the case without its vehicles' models, the
        trucks' sampled values and their classes' parents (:func:`expand_event` makes the
        case)."""
        spec = self.traffic.spec
        trucks = self.events.trucks(index)
        directions = np.array([lane.direction for lane in self.traffic.lanes])
        starts, _ = vehicle_starts(
            self.stream, trucks, directions, self.bridge_length, spec.approach
        )
        vehicles = [
            {
                "truck": self._truck(k),
                "speed": float(self.stream.speed[k]),
                "start": float(x),
                "direction": int(directions[self.stream.lane[k]]),
                "road_lane": int(self.stream.lane[k]) + 1,  # each lane its own road
                **({} if (y := spec.lanes[self.stream.lane[k]].y) is None else {"y": y}),
            }
            for k, x in zip(trucks, starts, strict=True)
        ]
        case = {
            "name": f"{spec.name}-event-{index}",
            "bridge": json.loads(json.dumps(self.bridge)),
            "vehicles": vehicles,
            "road": json.loads(json.dumps(spec.road or {"profile": "smooth"})),
            "solver": json.loads(json.dumps(spec.solver)),
        }
        if spec.output:
            case["output"] = json.loads(json.dumps(spec.output))
        used = sorted({v["truck"]["parent"] for v in vehicles})
        return {"case": case, "parents": {str(c): self.traffic.parents[c] for c in used}}

    def event_case(self, index: int) -> dict:
        """The case of event ``index`` as plain data (bridge and vehicles inline)."""
        return expand_event(self.case_data(index))


def _vehicle(truck: dict, parent: dict) -> dict:
    shares = truck["shares"]
    return scaled_vehicle(
        parent,
        truck["gross_weight"],
        None if shares is None else np.asarray(shares, float),
        np.asarray(truck["spacings"], float),
        truck["name"],
        STANDARD_GRAVITY,
    )


def expand_event(recipe: dict) -> dict:
    """The case of an event's recipe (:meth:`TrafficStudy.case_data`): each truck's vehicle
    scaled from its class's parent (:func:`vbi.traffic.fleet.scaled_vehicle`)."""
    case = dict(recipe["case"])
    case["vehicles"] = [
        {
            "model": _vehicle(v["truck"], recipe["parents"][str(v["truck"]["parent"])]),
            **{k: v[k] for k in ("speed", "start", "direction", "road_lane", "y") if k in v},
        }
        for v in recipe["case"]["vehicles"]
    ]
    return case


def bridge_data(ref: str | dict) -> tuple[dict, float]:
    """The bridge's data and its length [m] (a library name, a path or a mapping)."""
    from vbi.bridge.registry import build_bridge
    from vbi.checks import checked_bridge_spec

    if isinstance(ref, str):
        doc = load_document(ref, "bridge", None, ())
    else:
        doc = Document(ref, "<bridge>")
    spec = checked_bridge_spec(doc)
    data = dict(doc.data)
    for key in ("file", "of"):  # files named relative to the bridge file (a modal bridge)
        ref = data.get(key)
        if isinstance(ref, str) and doc.path is not None and (doc.base_dir / ref).is_file():
            data[key] = str((doc.base_dir / ref).resolve())
    data.setdefault("name", Path(doc.source).stem if doc.path is not None else "bridge")
    return data, float(build_bridge(spec).length)


def traffic_study(
    traffic: Traffic,
    bridge: str | dict,
    days: float,
    seed: int | None = None,
    stream: Stream | None = None,
    wim_digest: str | None = None,
) -> TrafficStudy:
    """The study of ``days`` days of ``traffic`` over ``bridge``.

    ``seed`` overrides the traffic file's (None: the file's, else a fresh one). ``stream``
    replays given trucks (a weigh-in-motion record) instead of sampling them.
    """
    from vbi.batch.seeds import fresh_entropy

    if not (days > 0 and math.isfinite(days)):
        raise InputError(Problem("--days", (), f"must be > 0 days, got {days}"))
    data, length = bridge_data(bridge)
    if seed is None:
        seed = traffic.spec.seed if traffic.spec.seed is not None else fresh_entropy()
    expected = sum(lane.mean_rate() * days * DAY for lane in traffic.lanes)
    too_many = over_limit("study_runs", expected)
    if too_many:
        raise InputError(Problem("--days", (), f"about {too_many} trucks; simulate fewer days"))
    if stream is None:
        stream = generate(
            seed,
            list(traffic.lanes),
            list(traffic.classes),
            days * DAY,
            length,
            traffic.spec.min_gap,
        )
    events = cut_events(stream, length)
    normalised = {
        "format": FORMAT,
        # what defines the events: the statistics settings do not
        "traffic": {k: v for k, v in traffic.document.data.items() if k != "statistics"},
        "bridge": data,
        "days": days,
        "seed": int(seed),
        "wim": wim_digest,
    }
    text = json.dumps(normalised, sort_keys=True, separators=(",", ":"), default=str)
    study = TrafficStudy(
        traffic,
        data,
        length,
        float(days),
        int(seed),
        stream,
        events,
        normalised,
        hashlib.sha256(text.encode()).hexdigest(),
    )
    if study.n_runs:
        _check_event(study, 0)
    return study


def _check_event(study: TrafficStudy, index: int) -> None:
    """Event ``index`` must be a valid case: the traffic file's ``road``, ``solver`` and
    ``output`` are checked here, each problem at its key in the traffic file."""
    from vbi.checks import case_from_document
    from vbi.prepare import plan

    doc = study.traffic.document
    try:
        plan(case_from_document(Document(study.event_case(index), doc.source, doc.path)))
    except InputError as exc:
        own = (("road",), ("solver",), ("output",))  # the traffic file's keys, as in a case
        raise InputError(
            doc.problem(p.path, p.message)
            if p.path[:1] in own
            else doc.problem((), f"event {index} is not a valid case: {p}")
            for p in exc.problems
        ) from None
