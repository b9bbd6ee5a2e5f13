"""Bridge input: the beam bridge spec, as written in YAML, validated and frozen.

A bridge file (``bridges/ss-25m.yaml``) reads::

    name: ss-25m
    kind: beam                          # optional: the default (vbi.input.bridge_kinds)
    description: ...
    spans: [25.0]                       # m, left to right
    supports: [pinned, pinned]          # one per span end: len(spans) + 1
    elements_per_span: 40               # or element_length: 0.5 (m)
    section: {E: 3.5e10, I: 1.3901, mass_per_length: 18358}
    damping: {ratio: 0.03, modes: [1, 2]}
    damage: [{from: 10.0, to: 12.0, stiffness_loss: 0.3}]

A support is ``pinned`` (w = 0), ``fixed`` (w = θ = 0), ``free``, or elastic
``{vertical: N/m, rotational: N m/rad}``; an absent key means no spring (free in that
direction) and ``rigid`` means restrained, so ``{vertical: rigid, rotational: 2e9}`` is a pinned
end with a rotational spring. The section is one mapping for the whole bridge or a list of
segments ``{from: m, to: m, E, I, mass_per_length}`` covering it in order. Damage reduces EI
by ``stiffness_loss`` on ``[from, to]``. Damping is Rayleigh damping, given by a ratio that is
met exactly at two modes (default 1 and 2) or by ``{alpha: 1/s, beta: s}``; absent (or
``ratio: 0``) means undamped. Without ``elements_per_span`` and ``element_length`` a span has
:data:`DEFAULT_ELEMENTS_PER_SPAN` elements.
"""

from __future__ import annotations

import itertools
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (
    BeforeValidator,
    Discriminator,
    Field,
    Tag,
    ValidationInfo,
    field_validator,
    model_validator,
)

from vbi.beam_rules import POSITION_TOLERANCE, is_mechanism
from vbi.input.supports import ElasticSupport, Support
from vbi.spec import Finite, Fraction, NonNegative, Positive, PositiveInt, Spec, bad

__all__ = [
    "DEFAULT_ELEMENTS_PER_SPAN",
    "MAX_ELEMENTS_PER_SPAN",
    "POSITION_TOLERANCE",
    "BeamSpec",
    "Damage",
    "ElasticSupport",
    "RatioDamping",
    "RayleighDamping",
    "Section",
    "Segment",
    "Spans",
]

#: Elements per span when neither ``elements_per_span`` nor ``element_length`` is given.
DEFAULT_ELEMENTS_PER_SPAN = 20

#: Most elements a span may ask for. Round-off in K grows like ε (span/h)⁴: at 1000 elements
#: per span it reaches ~1e-4 relative, far above the discretisation error (1e-13 for mode 1).
MAX_ELEMENTS_PER_SPAN = 1000


# --------------------------------------------------------------------------- section, damage


class Section(Spec):
    """Beam section properties.

    Attributes
    ----------
    E : float
        Young's modulus (Pa).
    I : float
        Second moment of area about the bending axis (m^4).
    mass_per_length : float
        Mass per unit length, everything the deck carries (kg/m).
    """

    E: Positive("Pa")
    I: Positive("m^4")
    mass_per_length: Positive("kg/m")


class _Interval(Spec):
    start: Finite("m") = Field(alias="from")
    end: Finite("m") = Field(alias="to")

    @model_validator(mode="after")
    def _ordered(self):
        if not self.end > self.start:
            raise bad(
                "'to' ({end} m) must be greater than 'from' ({start} m)",
                start=self.start,
                end=self.end,
            )
        return self


class Segment(_Interval, Section):
    """Section properties on ``[from, to]`` (m)."""


class Damage(_Interval):
    """A reduction of EI by ``stiffness_loss`` (0 <= loss < 1) on ``[from, to]`` (m)."""

    stiffness_loss: Fraction(0.0, 1.0, open_high=True)


def _section_kind(value: Any) -> str:
    return "segment-list" if isinstance(value, list | tuple) else "uniform-section"


SectionInput = Annotated[
    Union[  # noqa: UP007
        Annotated[Section, Tag("uniform-section")],
        Annotated[tuple[Segment, ...], Tag("segment-list")],
    ],
    Discriminator(_section_kind),
]


# --------------------------------------------------------------------------- damping


class RatioDamping(Spec):
    """Rayleigh damping with exactly ``ratio`` of critical at modes ``modes`` (1-based)."""

    ratio: Fraction(0.0, 1.0, open_high=True)
    modes: tuple[PositiveInt, PositiveInt] = (1, 2)

    @field_validator("modes")
    @classmethod
    def _distinct(cls, modes: tuple[int, int]) -> tuple[int, int]:
        if modes[0] == modes[1]:
            raise bad("expected two different mode numbers, got {modes}", modes=list(modes))
        return modes


class RayleighDamping(Spec):
    """Rayleigh damping C = alpha M + beta K."""

    alpha: NonNegative("1/s") = 0.0
    beta: NonNegative("s") = 0.0


def _damping_kind(value: Any) -> str:
    if isinstance(value, RayleighDamping) or (
        isinstance(value, dict) and ("alpha" in value or "beta" in value)
    ):
        return "rayleigh-damping"
    return "ratio-damping"


DampingInput = Annotated[
    Union[  # noqa: UP007
        Annotated[RatioDamping, Tag("ratio-damping")],
        Annotated[RayleighDamping, Tag("rayleigh-damping")],
    ],
    Discriminator(_damping_kind),
]


# --------------------------------------------------------------------------- the bridge


def _spans(value: Any) -> Any:
    if isinstance(value, list | tuple) and not value:
        raise bad("expected at least one span length (m), got an empty list")
    return value


#: Span lengths (m) of a bridge of any kind, left to right: at least one.
Spans = Annotated[tuple[Positive("m"), ...], BeforeValidator(_spans)]


class BeamSpec(Spec):
    """A beam bridge: spans, supports, mesh density, section, damping and damage (SI units).

    See the module docstring for the YAML form. Cross-field rules (checked here, so that
    they hold however the spec is made): one support per span end; the beam must not be a
    mechanism; segments cover ``[0, length]`` in order; damage zones lie inside the bridge
    and do not overlap; at most one of ``elements_per_span`` and ``element_length``.
    """

    kind: Literal["beam"] = "beam"
    name: str | None = None
    description: str = ""
    spans: Spans
    supports: tuple[Support, ...]
    elements_per_span: PositiveInt | None = None
    element_length: Positive("m") | None = None
    section: SectionInput
    damping: DampingInput | None = None
    damage: tuple[Damage, ...] = ()

    @property
    def length(self) -> float:
        """Total length (m)."""
        return float(sum(self.spans))

    @property
    def support_x(self) -> np.ndarray:
        """Positions of the supports from the left end (m)."""
        return np.concatenate([[0.0], np.cumsum(self.spans)])

    def target_element_lengths(self) -> np.ndarray:
        """The largest element length allowed in each span (m)."""
        spans = np.asarray(self.spans, dtype=float)
        if self.element_length is not None:
            return np.full_like(spans, self.element_length)
        return spans / (self.elements_per_span or DEFAULT_ELEMENTS_PER_SPAN)

    @field_validator("supports")
    @classmethod
    def _supports_match_spans(cls, supports: tuple, info: ValidationInfo) -> tuple:
        spans = info.data.get("spans")
        if spans is None:
            return supports
        if len(supports) != len(spans) + 1:
            raise bad(
                "expected one support per span end: {n} for {spans} span(s), got {m}",
                n=len(spans) + 1,
                spans=len(spans),
                m=len(supports),
            )
        x = np.concatenate([[0.0], np.cumsum(spans)])
        if is_mechanism(x, supports):
            raise bad(
                "the bridge can move as a rigid body; restrain it vertically at two "
                "supports (pinned, or an elastic support with vertical > 0), or fix one end"
            )
        return supports

    @field_validator("element_length")
    @classmethod
    def _one_mesh_size(cls, value: float | None, info: ValidationInfo) -> float | None:
        if value is not None and info.data.get("elements_per_span") is not None:
            raise bad("give either elements_per_span or element_length (m), not both")
        spans = info.data.get("spans")
        if value is not None and spans and max(spans) / value > MAX_ELEMENTS_PER_SPAN * 1.000001:
            raise bad(
                "must be >= {low} m (span / {n}): finer meshes lose more to round-off than "
                "they gain, got {value}",
                low=f"{max(spans) / MAX_ELEMENTS_PER_SPAN:.6g}",
                n=MAX_ELEMENTS_PER_SPAN,
                value=value,
            )
        return value

    @field_validator("elements_per_span")
    @classmethod
    def _not_too_fine(cls, value: int | None) -> int | None:
        if value is not None and value > MAX_ELEMENTS_PER_SPAN:
            raise bad(
                "must be <= {n}: finer meshes lose more to round-off than they gain, got {value}",
                n=MAX_ELEMENTS_PER_SPAN,
                value=value,
            )
        return value

    @field_validator("section")
    @classmethod
    def _segments_cover(cls, section: Any, info: ValidationInfo) -> Any:
        spans = info.data.get("spans")
        if isinstance(section, Section) or spans is None:
            return section
        length = float(sum(spans))
        tol = POSITION_TOLERANCE * length
        if not section:
            raise bad("expected a section mapping or at least one segment")
        edge = 0.0
        for i, seg in enumerate(section):
            if abs(seg.start - edge) > tol:
                what = "a gap" if seg.start > edge else "an overlap"
                raise bad(
                    "segments must cover [0, {length}] m in order without gaps or overlaps: "
                    "segment {i} starts at {start} m, {what} after {edge} m",
                    length=length,
                    i=i,
                    start=seg.start,
                    what=what,
                    edge=edge,
                )
            edge = seg.end
        if abs(edge - length) > tol:
            raise bad(
                "segments must cover the whole bridge [0, {length}] m: the last ends at {edge} m",
                length=length,
                edge=edge,
            )
        return section

    @field_validator("damage")
    @classmethod
    def _damage_inside(cls, damage: tuple[Damage, ...], info: ValidationInfo):
        spans = info.data.get("spans")
        if spans is None:
            return damage
        length = float(sum(spans))
        tol = POSITION_TOLERANCE * length
        for i, zone in enumerate(damage):
            if zone.start < -tol or zone.end > length + tol:
                raise bad(
                    "damage[{i}] on [{start}, {end}] m lies outside the bridge [0, {length}] m",
                    i=i,
                    start=zone.start,
                    end=zone.end,
                    length=length,
                )
        order = sorted(range(len(damage)), key=lambda k: damage[k].start)
        for a, b in itertools.pairwise(order):
            if damage[b].start < damage[a].end - tol:
                raise bad(
                    "damage[{a}] and damage[{b}] overlap; give one zone per stretch of deck",
                    a=a,
                    b=b,
                )
        return damage
