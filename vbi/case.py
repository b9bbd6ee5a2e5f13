"""Bridge-crossing cases: YAML → a validated, frozen :class:`Case`.

A case names a bridge, one or more vehicles with their motion, a road, the solver and the
output::

    name: yang-yau-sprung-mass
    bridge: yang-yau-25m            # a library name, a path, or an inline bridge
    vehicles:
      - model: yang-yau-sprung-mass # a library name, a path, or an inline vehicle
        speed: 27.78                # m/s
        start: -10.0                # x of the front axle at t = 0 [m]
        direction: 1                # +1 toward +x, -1 toward -x
        acceleration: 0.0           # m/s², uniform from t = 0
        lane: 1                     # on a deck: the bridge file's lane 1, or y: 1.75 (m)
    road: {profile: smooth}         # see vbi.road
    gravity: 9.81                   # m/s²
    solver: {coupling: lagrange, dt: 0.001, newmark: average-acceleration,
             tolerance: 1.0e-8, max_iterations: 100, free_vibration: 0.0}
    output: {sensors: [{name: midspan, x: 12.5}], every: 1}

Every key has a default except ``name``, ``bridge`` and ``vehicles`` (and each vehicle's
``model``, ``speed`` and ``start``); unknown keys are errors.
``--set KEY=VALUE`` overrides (``vehicles[0].speed=25``) are applied to the YAML data before
validation, so their errors read like errors in the file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, model_validator

from vbi.config import (
    Document,
    dump_yaml,
    get_key,
    load_document,
    parse_key_path,
    parse_value,
    read_yaml,
    set_key,
    validate,
)
from vbi.errors import InputError, Problem, UsageError
from vbi.input import (
    RoadSpec,
    VehicleSpec,
    bridge_spec_from,
    road_spec_from,
    vehicle_spec_from,
)
from vbi.spec import Between, Finite, Fraction, NonNegative, Positive, PositiveInt, Spec, bad

if TYPE_CHECKING:
    from vbi.input import BridgeSpec

#: Largest gravitational acceleration a case may give (m/s²): far beyond any planet (limiting
#: models use large values: a light vehicle under a large g is a moving force) and far from
#: where a static load of vehicle masses within double precision overflows.
MAX_GRAVITY = 1e10

__all__ = [
    "Case",
    "CaseVehicle",
    "NewmarkSpec",
    "OutputSpec",
    "SensorSpec",
    "SolverSpec",
    "bridge_document",
    "case_from_document",
    "load_case",
    "read_case_document",
    "vehicle_document",
]


class NewmarkSpec(Spec):
    """Explicit Newmark-family parameters: ``{gamma, beta}`` (plain Newmark),
    ``{scheme: generalized-alpha, rho_inf}`` (Chung & Hulbert 1993; ρ∞ ∈ [0, 1], default 0.8)
    or ``{scheme: hht-alpha, alpha}`` (α ∈ [0, 1/3], default 0.05; or ``rho_inf`` ∈ [0.5, 1])."""

    scheme: Literal["newmark", "generalized-alpha", "hht-alpha"] = "newmark"
    gamma: Positive() | None = None
    beta: Positive() | None = None
    rho_inf: Fraction(0.0, 1.0) | None = None
    alpha: Fraction(0.0, 1.0 / 3.0) | None = None

    @model_validator(mode="after")
    def _consistent(self):
        given = {k for k in ("gamma", "beta", "rho_inf", "alpha") if getattr(self, k) is not None}
        allowed = {
            "newmark": {"gamma", "beta"},
            "generalized-alpha": {"rho_inf"},
            "hht-alpha": {"alpha", "rho_inf"},
        }[self.scheme]
        extra = sorted(given - allowed)
        if extra:
            raise bad(
                "{scheme} takes {allowed}, not {extra}",
                scheme=f"scheme {self.scheme}",
                allowed=" and ".join(sorted(allowed)),
                extra=", ".join(extra),
            )
        if self.scheme == "newmark" and given != {"gamma", "beta"}:
            raise bad("needs both gamma and beta (or scheme: generalized-alpha or hht-alpha)")
        if self.scheme == "hht-alpha" and given == {"alpha", "rho_inf"}:
            raise bad("hht-alpha takes alpha or rho_inf, not both")
        if self.scheme == "hht-alpha" and self.rho_inf is not None and self.rho_inf < 0.5:
            raise bad("rho_inf of hht-alpha must be in [0.5, 1], got {value}", value=self.rho_inf)
        return self


class SolverSpec(Spec):
    """How the crossing is marched in time.

    ``coupling`` names a method of :data:`vbi.coupling.METHODS` and ``newmark`` a preset of
    :data:`vbi.integrate.NEWMARK_PRESETS` (``average-acceleration``, ``linear-acceleration``,
    ``generalized-alpha``, ``hht-alpha``) or is a :class:`NewmarkSpec` mapping; those names
    are checked above the models, by :func:`vbi.prepare.solver_problems`.

    Attributes
    ----------
    coupling : str
        lagrange, iterative, coupled, iterative-history or moving-force.
    dt : float
        Time step (s); unset: the documented rule of vbi.timestep picks it.
    newmark : str or NewmarkSpec
        average-acceleration, linear-acceleration, generalized-alpha, hht-alpha, or a
        mapping ({gamma, beta}, {scheme: generalized-alpha, rho_inf}, {scheme: hht-alpha, alpha}).
    tolerance : float
        Iterative methods: relative change of the contact forces that ends a step's iteration.
    max_iterations : int
        Iterative methods: iterations per step (or sweeps) at most.
    relaxation : float
        Iterative methods: the first under-relaxation factor (Aitken adapts it).
    on_nonconvergence : str
        fail (the run fails) or warn (a warning, the run goes on).
    free_vibration : float
        Time marched after the last axle leaves the bridge (s).
    contact : str
        unilateral (a tyre transmits no tension: wheels may fly) or bilateral (the linear law).
    """

    coupling: str = "lagrange"
    dt: Positive("s") | None = None
    newmark: Annotated[
        Annotated[str, Tag("preset")] | Annotated[NewmarkSpec, Tag("mapping")],
        Discriminator(lambda v: "mapping" if isinstance(v, Mapping | NewmarkSpec) else "preset"),
    ] = "average-acceleration"
    tolerance: Positive() = 1e-8
    max_iterations: PositiveInt = 100
    relaxation: Positive() = 1.0
    on_nonconvergence: Literal["fail", "warn"] = "fail"
    free_vibration: NonNegative("s") = 0.0
    contact: Literal["unilateral", "bilateral"] = "unilateral"


class SensorSpec(Spec):
    """A point of the bridge where responses are recorded.

    ``fibre_z`` (m, up from the neutral axis; the soffit is negative) adds the bending strain
    −z M/EI there (tension positive). The reaction is recorded at sensors on a support. On a
    deck ``y`` (m, positive left; default 0) places the sensor across it, or ``girder`` (from
    1) on a grillage's girder line.

    Attributes
    ----------
    name : str
        The sensor's name in the results.
    x : float
        Position along the bridge from its left end (m).
    fibre_z : float
        Height of a fibre above the neutral axis (m) whose bending strain is recorded.
    y : float or None
        Position across a deck (m, positive left); None: 0.
    girder : int or None
        On a grillage: the girder line (from 1) the sensor is on.
    """

    name: Annotated[str, Field(min_length=1)]
    x: Finite("m")
    y: Finite("m") | None = None
    girder: PositiveInt | None = None
    fibre_z: Finite("m") | None = None

    @model_validator(mode="after")
    def _one_lateral(self):
        if self.y is not None and self.girder is not None:
            raise bad("give either y (m) or girder (a girder number), not both")
        return self


class OutputSpec(Spec):
    """What is recorded and where it is written.

    Attributes
    ----------
    sensors : list
        Where responses are recorded; unset: every midspan and interior support.
    file : str
        The results file (vbi run -o overrides it); unset: NAME.h5.
    every : int
        Keep every n-th step of the full bridge history (the sensors keep every step).
    float32 : bool
        Store the full histories in single precision.
    """

    sensors: Annotated[tuple[SensorSpec, ...], Field(min_length=1)] | None = None
    file: str | None = None
    every: PositiveInt = 1
    float32: bool = False


class VehicleEntrySpec(Spec):
    """A vehicle in the event, as written in the case (its model still a reference).

    ``lane`` (a lane of the bridge file, from 1) or ``y`` (m, positive left) puts the
    vehicle's centre line across a deck (default: y = 0); a beam ignores it. ``tracks`` (m)
    shares each wheel of a 2D vehicle over two wheel tracks that far apart, half the tyre on
    each (default: the wheel on the centre line).

    Attributes
    ----------
    model : str or mapping
        A vehicle of the library (vbi list vehicles), a path to a vehicle file, or inline.
    speed : float
        Speed at t = 0 (m/s).
    start : float
        Position of the front axle at t = 0 (m); vehicles start on the approach.
    direction : int
        1 toward +x, -1 toward -x.
    acceleration : float
        Uniform acceleration (m/s^2); the vehicle must not stop on the bridge.
    lane : int or None
        A lane of the bridge file (from 1) for the vehicle's centre line.
    y : float or None
        The centre line's position across a deck (m, positive left).
    tracks : float or None
        A 2D vehicle's wheel tracks this far apart (m), half the tyre on each.
    road_lane : int
        The road lane (from 1) whose surface the wheels ride: every road lane is its own
        realisation of the case's road (lane 1 the road of its seed; :mod:`vbi.road.lanes`).
    """

    model: str | dict[str, Any]
    speed: Positive("m/s")
    start: Finite("m")
    direction: Literal[1, -1] = 1
    acceleration: Finite("m/s^2") = 0.0
    lane: PositiveInt | None = None
    y: Finite("m") | None = None
    tracks: Positive("m") | None = None
    road_lane: PositiveInt = 1

    @model_validator(mode="after")
    def _one_position(self):
        if self.lane is not None and self.y is not None:
            raise bad("give either lane (a lane number of the bridge) or y (m), not both")
        return self


class CaseFileSpec(Spec):
    """The top level of a case file.

    Attributes
    ----------
    name : str
        The case's name (results file NAME.h5, figure titles).
    description : str
        Free text.
    bridge : str or mapping
        A bridge of the library (vbi list bridges), a path to a bridge file, or inline.
    vehicles : list
        The vehicles of the event, each with its model and motion.
    road : mapping
        The road profile under the wheels; unset: smooth.
    gravity : float
        Acceleration of gravity (m/s^2).
    solver : SolverSpec
        How the crossing is marched in time.
    output : OutputSpec
        What is recorded and where it is written.
    """

    name: Annotated[str, Field(min_length=1)]
    description: str = ""
    bridge: str | dict[str, Any]
    vehicles: Annotated[tuple[VehicleEntrySpec, ...], Field(min_length=1)]
    road: dict[str, Any] | None = None
    gravity: Between(0.0, MAX_GRAVITY, "m/s^2") = 9.81
    solver: SolverSpec = SolverSpec()
    output: OutputSpec = OutputSpec()


@dataclass(frozen=True)
class CaseVehicle:
    """One vehicle of the event: its model and its motion (m, m/s, m/s²)."""

    spec: VehicleSpec
    speed: float
    start: float
    direction: int
    acceleration: float
    source: str  # where the model came from (library name, path, or "inline")
    lane: int | None = None  # a lane of the bridge (from 1), or
    y: float | None = None  # the centre line's lateral position (m, positive left)
    tracks: float | None = None  # a 2D vehicle's wheels shared over two tracks (m apart)
    road_lane: int = 1  # the road lane (from 1) whose surface its wheels ride


@dataclass(frozen=True)
class Case:
    """A validated bridge-crossing case.

    Attributes
    ----------
    name, description : str
    bridge : vbi.input.BridgeSpec
    vehicles : tuple of CaseVehicle
    road : vbi.input.RoadSpec
    gravity : float
        m/s².
    solver : SolverSpec
    output : OutputSpec
    document : Document
        The case data as validated (overrides applied), for error messages and re-runs.
    text : str
        The case as YAML, with overrides applied and references left as written.
    """

    name: str
    description: str
    bridge: BridgeSpec
    vehicles: tuple[CaseVehicle, ...]
    road: RoadSpec
    gravity: float
    solver: SolverSpec
    output: OutputSpec
    document: Document
    text: str

    @property
    def source(self) -> str:
        return self.document.source


def _inline_reference(doc: Document, data: Any, path: tuple) -> Any:
    """If ``path`` runs through a bridge or vehicle reference, inline the referenced file."""
    for ref_path, kind in [(("bridge",), "bridge")] + [
        (("vehicles", i, "model"), "vehicle")
        for i in range(len(data["vehicles"]) if isinstance(data.get("vehicles"), list) else 0)
    ]:
        if len(path) > len(ref_path) and tuple(path[: len(ref_path)]) == ref_path:
            try:
                ref = get_key(data, ref_path)
            except (KeyError, IndexError, TypeError):
                return data
            if isinstance(ref, str):
                sub = load_document(ref, kind, doc, ref_path)
                data = set_key(data, ref_path, sub.data, doc.source)
    return data


def apply_overrides(doc: Document, overrides: Sequence[str]) -> Document:
    """``doc`` with ``KEY=VALUE`` overrides applied (values read as YAML)."""
    data = doc.data
    overridden = set(doc.overridden)
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep:
            raise UsageError(Problem("--set", (), f"expected KEY=VALUE, got {item!r}"))
        try:
            path = parse_key_path(key)
        except ValueError as exc:
            raise UsageError(Problem("--set", (), str(exc))) from None
        if isinstance(data, dict):
            data = _inline_reference(doc, data, path)
        try:
            parsed = parse_value(value)
        except InputError as exc:
            if any("YAML syntax error" in p.message for p in exc.problems):
                raise UsageError(exc.problems) from None  # a malformed --set
            raise  # a value beyond a limit: bad input, exit 1

        data = set_key(data, path, parsed, doc.source)
        overridden.add(path)
    return Document(data, doc.source, doc.path, doc.lines, doc.prefix, frozenset(overridden))


def bridge_document(doc: Document, ref: Any) -> Document:
    """The document of a case's bridge: the file ``ref`` names, or the inline mapping."""
    if isinstance(ref, str):
        return load_document(ref, "bridge", doc, ("bridge",))
    return doc.sub("bridge")


def vehicle_document(doc: Document, i: int, ref: Any) -> tuple[Document, str]:
    """(document, source) of the model of vehicle ``i``: a file ``ref`` names, or inline."""
    at = ("vehicles", i, "model")
    if isinstance(ref, str):
        return load_document(ref, "vehicle", doc, at), ref
    return doc.sub(*at), "inline"


def _bridge_spec(doc: Document, ref: Any) -> BridgeSpec:
    return bridge_spec_from(bridge_document(doc, ref))


def _vehicle_spec(doc: Document, i: int, ref: Any) -> tuple[VehicleSpec, str]:
    sub, source = vehicle_document(doc, i, ref)
    return vehicle_spec_from(sub), source


def _road_spec(doc: Document, data: Any) -> RoadSpec:
    if data is None:
        return road_spec_from(Document({"profile": "smooth"}, doc.source, doc.path))
    return road_spec_from(doc.sub("road"))


def _part_problems(doc: Document, bridge_spec, vehicle_spec) -> tuple[Problem, ...]:
    """The problems of the bridge, vehicle models and road of a case whose top level is
    invalid, so that one run reports them all (a part of the wrong type is a problem of the
    top level already)."""
    data = doc.data
    if not isinstance(data, dict):
        return ()
    checks = []
    if isinstance(data.get("bridge"), str | dict):
        checks.append(lambda: bridge_spec(doc, data["bridge"]))
    vehicles = data.get("vehicles")
    for i, entry in enumerate(vehicles if isinstance(vehicles, list) else []):
        if isinstance(entry, dict) and isinstance(entry.get("model"), str | dict):
            checks.append(lambda i=i, model=entry["model"]: vehicle_spec(doc, i, model))
    if isinstance(data.get("road"), dict):
        checks.append(lambda: _road_spec(doc, data["road"]))
    problems: list[Problem] = []
    for check in checks:
        try:
            check()
        except InputError as exc:
            problems.extend(exc.problems)
    return tuple(problems)


def case_from_document(
    doc: Document, *, bridge_spec=None, vehicle_spec=None, text: str | None = None
) -> Case:
    """Validate a case document and everything it references; every problem is reported.

    Parameters
    ----------
    doc : Document
    bridge_spec, vehicle_spec : callable, optional
        ``bridge_spec(doc, ref) -> BridgeSpec`` and ``vehicle_spec(doc, i, ref) -> (spec,
        source)`` resolve and validate the case's bridge and vehicle ``i`` (default: a
        library name, a path, or inline data); a batch passes resolvers that validate parts
        shared by many runs once.
    text : str, optional
        The case as text, if the caller has it (default: the data emitted as YAML).
    """
    bridge_spec = bridge_spec or _bridge_spec
    vehicle_spec = vehicle_spec or _vehicle_spec
    try:
        top = validate(CaseFileSpec, doc)
    except InputError as exc:
        raise InputError(exc.problems + _part_problems(doc, bridge_spec, vehicle_spec)) from None
    problems: list[Problem] = []
    bridge = road = None
    vehicles: list[CaseVehicle] = []
    try:
        bridge = bridge_spec(doc, top.bridge)
    except InputError as exc:
        problems.extend(exc.problems)
    for i, entry in enumerate(top.vehicles):
        try:
            spec, source = vehicle_spec(doc, i, entry.model)
            vehicles.append(
                CaseVehicle(
                    spec,
                    entry.speed,
                    entry.start,
                    entry.direction,
                    entry.acceleration,
                    source,
                    entry.lane,
                    entry.y,
                    entry.tracks,
                    entry.road_lane,
                )
            )
        except InputError as exc:
            problems.extend(exc.problems)
    try:
        road = _road_spec(doc, top.road)
    except InputError as exc:
        problems.extend(exc.problems)
    if problems:
        raise InputError(problems)
    return Case(
        top.name,
        top.description,
        bridge,
        tuple(vehicles),
        road,
        top.gravity,
        top.solver,
        top.output,
        doc,
        dump_yaml(doc.data) if text is None else text,
    )


def read_case_document(path: str, overrides: Sequence[str] = ()) -> Document:
    """The case file at ``path`` as a document, ``KEY=VALUE`` overrides applied."""
    doc = read_yaml(path)
    if not isinstance(doc.data, dict):
        raise doc.error((), "expected a mapping with name, bridge, vehicles, ...")
    if overrides:
        doc = apply_overrides(doc, overrides)
    return doc


def load_case(path: str, overrides: Sequence[str] = ()) -> Case:
    """Read, override and validate the case file at ``path``.

    The checks of the input layer only; :func:`vbi.checks.load_case` (``vbi.load_case``) adds
    those that need the models (a bridge that can be meshed, vehicles that stand on a rigid
    road, a registered coupling method and Newmark family).
    """
    return case_from_document(read_case_document(path, overrides))
