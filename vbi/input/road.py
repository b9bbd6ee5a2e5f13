"""The road spec: a case's ``road:`` mapping, or a profile definition file.

Three forms (every key optional unless marked)::

    # one profile, with its own keys beside 'profile'
    {profile: iso8608, class: B, seed: 7, envelope: {window: 0.24}}

    # a sum of components
    {components: [{profile: iso8608, class: A}, {profile: plank, height: 0.02, length: 0.3}],
     seed: 7, envelope: {window: 0.24}, coherence: {separation: 1.8}}

    # two wheel tracks given separately (each a single profile or {components: [...]},
    # each with an optional envelope)
    {left: {profile: file, path: left.csv}, right: {profile: file, path: right.csv}}

``seed`` (int >= 0) seeds every random component (``build_road``'s ``seed`` overrides it; with
neither, fresh entropy is drawn and recorded). ``envelope: {window: L}`` is the tyre-envelopment
moving average (m) of the whole track. ``coherence: {model: isotropic, separation: B}`` makes the
random components of a single-track road a correlated left/right pair on 3D vehicles
(:mod:`vbi.road.tracks`); without it both tracks are identical.

Every model here subclasses :class:`RoadSpec` (or :class:`TrackSpec`), so a pydantic field typed
``RoadSpec`` accepts any of the forms; :func:`road_spec_from` validates a :class:`Document` with
the form's own model, for the best messages.
"""

from __future__ import annotations

import difflib
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

from pydantic import (
    AfterValidator,
    BeforeValidator,
    ConfigDict,
    Field,
    WrapValidator,
    create_model,
    model_validator,
)

from vbi.config import Document, validate
from vbi.errors import InputError
from vbi.input.road_components import (
    COMPONENTS,
    RANDOM_TYPES,
    CoherenceSpec,
    Component,
    EnvelopeSpec,
    FileSpec,
)
from vbi.limits import check_input_file, path_problem
from vbi.measured import read_profile_csv, resolve_path
from vbi.spec import Spec, bad

__all__ = [
    "ROAD_FORMS",  # noqa: F822  (made on first use: __getattr__)
    "ComponentsRoad",
    "ComponentsTrack",
    "RoadSpec",
    "TrackPlan",
    "TrackSpec",
    "TwoTrackRoad",  # noqa: F822
    "check_document",
    "check_files",
    "road_spec_from",
]

KeyPath = tuple[str | int, ...]
_NAMES = tuple(COMPONENTS)


class _ProfileTag(Spec):
    """Only the ``profile:`` key, to report an unknown type at its key."""

    model_config = ConfigDict(extra="ignore")
    profile: Literal[_NAMES]  # type: ignore[valid-type]


def _component(value: Any, handler) -> Any:
    if isinstance(value, tuple(COMPONENTS.values())):
        return value
    tag = _ProfileTag.model_validate(value)
    return COMPONENTS[tag.profile].model_validate(value)


#: A component in a list: dispatched on ``profile`` (the union is for introspection only).
ComponentItem = Annotated[Component, WrapValidator(_component)]


def _seed(value: int) -> int:
    if value < 0:
        raise bad("must be an integer >= 0, got {value}", value=value)
    return value


Seed = Annotated[int, Field(strict=True), AfterValidator(_seed)]


def _not_empty(value: Any) -> Any:
    if isinstance(value, list | tuple) and not value:
        raise bad("must list at least one component, got an empty list")
    return value


#: ``components: [...]``: at least one component.
ComponentList = Annotated[tuple[ComponentItem, ...], BeforeValidator(_not_empty)]


@dataclass(frozen=True)
class TrackPlan:
    """One wheel track as specified: components (with key paths) and an optional envelope."""

    components: tuple[tuple[KeyPath, Any], ...]
    envelope: EnvelopeSpec | None


# --------------------------------------------------------------------------- tracks


class TrackSpec(Spec):
    """Base of the forms of one track (``left:`` / ``right:``)."""

    @model_validator(mode="wrap")
    @classmethod
    def _dispatch(cls, data: Any, handler):
        if cls is not TrackSpec or isinstance(data, TrackSpec):
            return handler(data)
        if isinstance(data, Mapping) and "components" in data:
            return ComponentsTrack.model_validate(data)
        tag = _ProfileTag.model_validate(data)
        return _single_tracks()[tag.profile].model_validate(data)

    def plan(self, prefix: KeyPath = ()) -> TrackPlan:
        """The track's components with their key paths (from ``prefix``) and envelope."""
        return TrackPlan(((prefix, self),), getattr(self, "envelope", None))


class ComponentsTrack(TrackSpec):
    """A track as a sum of components."""

    components: ComponentList
    envelope: EnvelopeSpec | None = None

    def plan(self, prefix: KeyPath = ()) -> TrackPlan:
        items = tuple(((*prefix, "components", i), c) for i, c in enumerate(self.components))
        return TrackPlan(items, self.envelope)


#: The models made on first use (a model of each single-profile form, the two-track road):
#: a run needs one or two of the ~20, and each costs ~0.4 ms to make.
_MADE: dict[str, Any] = {}
_MAKING = threading.RLock()


def _single_tracks() -> dict[str, type[TrackSpec]]:
    """A track of one profile of each type (``{profile: TYPE, ..., envelope}``), by type."""
    with _MAKING:
        if "tracks" not in _MADE:
            _MADE["tracks"] = {
                name: create_model(
                    f"{model.__name__.removesuffix('Spec')}Track",
                    __base__=(model, TrackSpec),
                    __module__=__name__,
                    envelope=(EnvelopeSpec | None, None),
                )
                for name, model in COMPONENTS.items()
            }
        return _MADE["tracks"]


def _track(value: Any, handler) -> Any:
    return TrackSpec.model_validate(value)


# --------------------------------------------------------------------------- roads


class RoadSpec(Spec):
    """A road profile spec: the base of every form (module docstring).

    Attributes common to every form: ``seed`` (int or None).
    """

    seed: Seed | None = None

    @model_validator(mode="wrap")
    @classmethod
    def _dispatch(cls, data: Any, handler):
        if cls is not RoadSpec or isinstance(data, RoadSpec):
            return handler(data)
        form = road_form(data)
        if form is not None:
            return form.model_validate(data)
        if isinstance(data, Mapping) and "profile" in data:
            _ProfileTag.model_validate(data)  # raises: unknown profile type
        raise bad(_NO_FORM)

    @model_validator(mode="after")
    def _coherence_needs_randomness(self) -> RoadSpec:
        if self.coherence_spec is not None and not self.is_random:
            raise bad("'coherence' applies to random profiles (iso8608); this road has none")
        return self

    def track_plans(self) -> tuple[TrackPlan, ...]:
        """One plan (both tracks alike) or two (left, right)."""
        return (TrackPlan((((), self),), getattr(self, "envelope", None)),)

    @property
    def coherence_spec(self) -> CoherenceSpec | None:
        """The left/right coherence of random components, or None."""
        return getattr(self, "coherence", None)

    @property
    def is_random(self) -> bool:
        """Whether any component is drawn from a seed."""
        return any(c.profile in RANDOM_TYPES for _, c in self.components_with_paths())

    def components_with_paths(self) -> list[tuple[KeyPath, Any]]:
        """Every component with its key path in the road mapping, left track first."""
        return [item for plan in self.track_plans() for item in plan.components]


class ComponentsRoad(RoadSpec):
    """A road whose tracks are alike: a sum of components."""

    components: ComponentList
    envelope: EnvelopeSpec | None = None
    coherence: CoherenceSpec | None = None

    def track_plans(self) -> tuple[TrackPlan, ...]:
        items = tuple((("components", i), c) for i, c in enumerate(self.components))
        return (TrackPlan(items, self.envelope),)


class _TwoTracks(RoadSpec):
    """The checks and plans of :class:`TwoTrackRoad`, whose fields (typed with every track
    form) :func:`_two_track_road` adds when it is first used."""

    @model_validator(mode="after")
    def _one_envelope(self) -> RoadSpec:
        if self.envelope is not None and any(
            getattr(t, "envelope", None) is not None for t in (self.left, self.right)
        ):
            raise bad("give 'envelope' for the road or for each track, not both")
        for path, component in self.components_with_paths():
            if getattr(component, "track", None) is not None:
                raise bad(
                    "'track' is for a road whose tracks are alike; here the component "
                    "already lies under {side}: remove 'track' from {where}",
                    side=path[0],
                    where=".".join(str(p) for p in path),
                )
        return self

    def track_plans(self) -> tuple[TrackPlan, ...]:
        plans = []
        for name, track in (("left", self.left), ("right", self.right)):
            plan = track.plan((name,))
            plans.append(TrackPlan(plan.components, plan.envelope or self.envelope))
        return tuple(plans)


def _two_track_road() -> type[RoadSpec]:
    """:class:`TwoTrackRoad`, made on first use."""
    with _MAKING:
        if "two" not in _MADE:
            # ``left:`` / ``right:``: dispatched by :class:`TrackSpec` (the union is for
            # introspection, so that messages can name missing keys and suggest misspelt ones)
            item = Annotated[
                Union[(ComponentsTrack, *_single_tracks().values())],
                WrapValidator(_track),
            ]
            _MADE["two"] = create_model(
                "TwoTrackRoad",
                __base__=_TwoTracks,
                __module__=__name__,
                __doc__="A road with separately given left and right tracks.",
                left=(item, ...),
                right=(item, ...),
                envelope=(EnvelopeSpec | None, None),
            )
        return _MADE["two"]


def _single_road(name: str) -> type[RoadSpec]:
    """The form of a road of one profile of type ``name`` (``{profile: TYPE, ...}``)."""
    with _MAKING:
        roads = _MADE.setdefault("roads", {})
        if name not in roads:
            model = COMPONENTS[name]
            roads[name] = create_model(
                f"{model.__name__.removesuffix('Spec')}Road",
                __base__=(model, RoadSpec),
                __module__=__name__,
                envelope=(EnvelopeSpec | None, None),
                coherence=(CoherenceSpec | None, None),
            )
        return roads[name]


def road_forms() -> tuple[type[RoadSpec], ...]:
    """Every form a road mapping may take (one profile of each type, components, two
    tracks), all made."""
    return (*(_single_road(name) for name in COMPONENTS), ComponentsRoad, _two_track_road())


def __getattr__(name: str) -> Any:
    if name == "TwoTrackRoad":
        return _two_track_road()
    if name == "ROAD_FORMS":  # every form (made on first use)
        return road_forms()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_NO_FORM = (
    "expected 'profile: TYPE' (" + ", ".join(_NAMES) + "), 'components: [...]', "
    "or 'left:' and 'right:'"
)


def road_form(data: Any) -> type[RoadSpec] | None:
    """The model of the form ``data`` is written in, or None if it cannot be told."""
    if not isinstance(data, Mapping):
        return None
    if "left" in data or "right" in data:
        return _two_track_road()
    if "components" in data:
        return ComponentsRoad
    profile = data.get("profile")
    return _single_road(profile) if isinstance(profile, str) and profile in COMPONENTS else None


# --------------------------------------------------------------------------- documents


def road_spec_from(doc: Document) -> RoadSpec:
    """Validate a road mapping (a case's ``road:`` or a profile definition file).

    Raises
    ------
    InputError
        With the file, key path and line of every problem.
    """
    data = doc.data
    if not isinstance(data, Mapping):
        raise doc.error(
            (), f"expected a road profile mapping such as {{profile: smooth}}, got {data!r}"
        )
    form = road_form(data)
    if form is None:
        profile = data.get("profile")
        if profile is None:
            raise doc.error((), _NO_FORM)
        hint = difflib.get_close_matches(str(profile), _NAMES, n=1)
        raise doc.error(
            ("profile",),
            f"unknown profile type {profile!r}"
            + (f" (did you mean '{hint[0]}'?)" if hint else "")
            + f"; expected one of: {', '.join(_NAMES)}",
        )
    return validate(form, doc)


def check_files(spec: RoadSpec, doc: Document) -> None:
    """Read every measured-profile file of ``spec`` (paths relative to ``doc``'s directory).

    Raises
    ------
    InputError
        A missing file (at its ``path`` key) or the file's own problems (with its lines).
    """
    problems = []
    for path, component in spec.components_with_paths():
        if not isinstance(component, FileSpec):
            continue
        file = resolve_path(component.path, doc.base_dir)
        bad_name = path_problem(file)
        if bad_name is not None:
            problems.append(doc.problem((*path, "path"), f"not a file name: {bad_name}"))
            continue
        if not file.exists():
            problems.append(doc.problem((*path, "path"), f"no such file: {file}"))
            continue
        try:
            check_input_file(file, "profile file")
        except InputError as exc:
            problems.append(doc.problem((*path, "path"), f"{file}: {exc.problems[0].message}"))
            continue
        try:
            read_profile_csv(file, component.x_unit, component.elevation_unit)
        except InputError as exc:
            problems.extend(exc.problems)
    if problems:
        raise InputError(problems)


def check_document(doc: Document) -> RoadSpec:
    """``vbi validate`` for a profile definition: the spec, with its CSV files checked."""
    spec = road_spec_from(doc)
    check_files(spec, doc)
    return spec
