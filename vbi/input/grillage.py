"""Grillage deck input (``kind: grillage``): girders and transverse members, as written in YAML.

::

    name: four-girder-25m
    kind: grillage
    spans: [25.0]                       # m, along x
    supports: [pinned, pinned]          # per span end, for every girder; or per girder:
                                        # [[pinned, pinned, ...], ...] (one list per span end)
    elements_per_span: 20
    girders:                            # longitudinal members, any number, in ascending y
      - {y: -3.0, E: 3.5e10, I: 0.35, G: 1.46e10, J: 0.05, mass_per_length: 4500,
         torsion_mass: 300}             # kg m^2/m: rotary inertia about the girder's axis
      - ...
    slab: {E: 3.5e10, G: 1.46e10, I: 1.3e-3, J: 2.6e-3}   # transverse slab strip, per metre
                                        # of deck length (m^4/m) at every station, and/or
    diaphragms: {stations: [0, 12.5, 25], E: .., G: .., I: .., J: .., mass_per_length: 0}
    deck: {y_min: -4.5, y_max: 4.5}     # the deck's edges (m; default: the outer girders)
    damping: {ratio: 0.02, modes: [1, 2]}
    lanes: [{centre: -1.75, width: 3.5}, {centre: 1.75, width: 3.5}]

A support is ``pinned`` (w = 0 and no twist: a fork support), ``fixed`` (w = 0, no rotation),
``free``, or a bearing ``{vertical: N/m, rotational: N m/rad}`` (springs; the girder may
twist on it). Skew is not modelled: every transverse member is square to the girders.
"""

from __future__ import annotations

import itertools
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag, field_validator, model_validator

from vbi.input.bridge import DampingInput, Spans
from vbi.input.deck import Lane, check_lanes
from vbi.input.supports import Support
from vbi.spec import Finite, NonNegative, Positive, PositiveInt, Spec, bad

__all__ = ["Deck", "Diaphragms", "GirderSpec", "GrillageSpec", "SlabStrip"]

#: Most elements per span along a girder.
MAX_GRILLAGE_ELEMENTS = 400


class GirderSpec(Spec):
    """A longitudinal girder at lateral position ``y`` (m, positive left)."""

    y: Finite("m")
    E: Positive("Pa")
    I: Positive("m^4")
    G: NonNegative("Pa") = 0.0
    J: NonNegative("m^4") = 0.0
    mass_per_length: Positive("kg/m")
    torsion_mass: NonNegative("kg m^2/m") = 0.0


class SlabStrip(Spec):
    """Transverse members at every station: a slab strip with I, J per metre of deck length."""

    E: Positive("Pa")
    G: NonNegative("Pa") = 0.0
    I: Positive("m^4/m")
    J: NonNegative("m^4/m") = 0.0


class Diaphragms(Spec):
    """Transverse members (diaphragms, cross-beams) at the given stations x (m)."""

    stations: Annotated[tuple[Finite("m"), ...], Field(min_length=1)]
    E: Positive("Pa")
    G: NonNegative("Pa") = 0.0
    I: Positive("m^4")
    J: NonNegative("m^4") = 0.0
    mass_per_length: NonNegative("kg/m") = 0.0


class Deck(Spec):
    """The deck's lateral edges (m, positive left)."""

    y_min: Finite("m")
    y_max: Finite("m")


def _end_kind(value: Any) -> str:
    return "per-girder" if isinstance(value, list | tuple) else "every-girder"


#: The support of every girder at a span end, or a list of one per girder.
EndSupports = Annotated[
    Union[  # noqa: UP007 (a discriminated union needs the explicit form)
        Annotated[Support, Tag("every-girder")],
        Annotated[tuple[Support, ...], Tag("per-girder")],
    ],
    Discriminator(_end_kind),
]


class GrillageSpec(Spec):
    """A grillage deck (SI units); see the module docstring for the YAML form."""

    kind: Literal["grillage"]
    name: str | None = None
    description: str = ""
    source: str = ""
    spans: Spans
    supports: tuple[EndSupports, ...]
    elements_per_span: PositiveInt = 16
    girders: Annotated[tuple[GirderSpec, ...], Field(min_length=1)]
    slab: SlabStrip | None = None
    diaphragms: Diaphragms | None = None
    deck: Deck | None = None
    damping: DampingInput | None = None
    lanes: tuple[Lane, ...] = ()

    @property
    def length(self) -> float:
        return float(sum(self.spans))

    @property
    def girder_y(self) -> tuple[float, ...]:
        return tuple(g.y for g in self.girders)

    @property
    def y_range(self) -> tuple[float, float]:
        """The deck's edges (m): ``deck`` or the outer girders."""
        if self.deck is not None:
            return self.deck.y_min, self.deck.y_max
        return min(self.girder_y), max(self.girder_y)

    def support_of(self, end: int, girder: int):
        """The support of ``girder`` (from 0) at span end ``end`` (from 0)."""
        s = self.supports[end]
        return s[girder] if isinstance(s, tuple) else s

    @field_validator("elements_per_span")
    @classmethod
    def _not_too_fine(cls, value: int) -> int:
        if value > MAX_GRILLAGE_ELEMENTS:
            raise bad("must be <= {n}, got {value}", n=MAX_GRILLAGE_ELEMENTS, value=value)
        return value

    @model_validator(mode="after")
    def _consistent(self):
        if len(self.supports) != len(self.spans) + 1:
            raise bad(
                "supports: expected one per span end: {n} for {s} span(s), got {m}",
                n=len(self.spans) + 1,
                s=len(self.spans),
                m=len(self.supports),
            )
        n_g = len(self.girders)
        for i, s in enumerate(self.supports):
            if isinstance(s, tuple) and len(s) != n_g:
                raise bad(
                    "supports[{i}]: expected one support per girder ({n}), got {m}",
                    i=i,
                    n=n_g,
                    m=len(s),
                )
        y = self.girder_y
        if any(b <= a for a, b in itertools.pairwise(y)):
            raise bad("girders: expected strictly ascending y (m), got {y}", y=list(y))
        lo, hi = self.y_range
        if not (lo <= y[0] and y[-1] <= hi):
            raise bad("deck: the edges [{lo:g}, {hi:g}] m must include every girder", lo=lo, hi=hi)
        if self.diaphragms is not None:
            for x in self.diaphragms.stations:
                if not -1e-9 <= x <= self.length + 1e-9:
                    raise bad(
                        "diaphragms: station {x} m lies off the deck [0, {L}] m",
                        x=f"{x:g}",
                        L=f"{self.length:g}",
                    )
        if n_g > 1 and self.slab is None and self.diaphragms is None:
            raise bad("girders need transverse members: give slab and/or diaphragms")
        check_lanes(self.lanes, lo, hi)
        return self
