"""Plate deck input (``kind: plate``): an orthotropic Kirchhoff plate, as written in YAML.

::

    name: slab-20m
    kind: plate
    spans: [20.0]                     # m, along x; interior span ends are line supports
    width: 10.0                       # m; the deck is y in [-width/2, width/2]
    supports: [simple, simple]        # per span end (a line across the deck): simple, fixed, free
    sides: [free, free]               # the edges y = -width/2 and y = +width/2 (or one value)
    elements_per_span: 20             # along x, per span
    elements_across: 8                # along y
    section: {E: 3.5e10, thickness: 0.8, poisson: 0.2, density: 2500}
    # or orthotropic: {D_x: N m, D_y: N m, D_xy: N m, D_1: N m, mass_per_area: kg/m^2}
    damping: {ratio: 0.02, modes: [1, 2]}
    lanes: [{centre: -1.75, width: 3.5}, {centre: 1.75, width: 3.5}]

The strain energy is ½∫(D_x w_xx² + 2 D_1 w_xx w_yy + D_y w_yy² + 4 D_xy w_xy²) dA (Huber's
orthotropic plate: H = D_1 + 2 D_xy is the effective torsional rigidity); an isotropic
section has D = E t³/12(1 − ν²), D_1 = ν D, D_xy = (1 − ν) D/2, mass ρ t per area.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union, get_args

from pydantic import (
    BeforeValidator,
    Discriminator,
    Tag,
    WithJsonSchema,
    field_validator,
    model_validator,
)

from vbi.input.bridge import DampingInput, Spans
from vbi.input.deck import Lane, check_lanes
from vbi.spec import Fraction, NonNegative, Positive, PositiveInt, Spec, bad

__all__ = ["EDGE_KINDS", "IsotropicPlate", "OrthotropicPlate", "PlateSpec"]

#: Edge conditions of a plate: w = 0 (simple), w = ∂w/∂n = 0 (fixed), or none (free).
EDGE_KINDS = ("simple", "fixed", "free")

Edge = Literal["simple", "fixed", "free"]

#: Most elements along one direction of a plate.
MAX_PLATE_ELEMENTS = 400


class OrthotropicPlate(Spec):
    """Rigidities per unit width (N m) and mass per area (kg/m²)."""

    D_x: Positive("N m")
    D_y: Positive("N m")
    D_xy: NonNegative("N m")
    D_1: NonNegative("N m") = 0.0
    mass_per_area: Positive("kg/m^2")

    def rigidities(self) -> tuple[float, float, float, float, float]:
        """(D_x, D_y, D_1, D_xy, mass per area)."""
        return self.D_x, self.D_y, self.D_1, self.D_xy, self.mass_per_area


class IsotropicPlate(Spec):
    """An isotropic slab: E (Pa), thickness (m), Poisson's ratio, density (kg/m³)."""

    E: Positive("Pa")
    thickness: Positive("m")
    poisson: Fraction(0.0, 0.5, open_high=True) = 0.2
    density: Positive("kg/m^3")

    def rigidities(self) -> tuple[float, float, float, float, float]:
        """(D_x, D_y, D_1, D_xy, mass per area) of the isotropic slab."""
        nu = self.poisson
        D = self.E * self.thickness**3 / (12 * (1 - nu**2))
        return D, D, nu * D, 0.5 * (1 - nu) * D, self.density * self.thickness


def _section_kind(value: Any) -> str:
    if isinstance(value, IsotropicPlate) or (isinstance(value, dict) and "E" in value):
        return "isotropic"
    return "orthotropic"


PlateSection = Annotated[
    Union[  # noqa: UP007
        Annotated[IsotropicPlate, Tag("isotropic")],
        Annotated[OrthotropicPlate, Tag("orthotropic")],
    ],
    Discriminator(_section_kind),
]


#: ``sides`` in the JSON Schema: one edge condition for both sides, or a pair.
_SIDES_SCHEMA = {
    "anyOf": [
        {"enum": list(get_args(Edge))},
        {"type": "array", "items": {"enum": list(get_args(Edge))}, "minItems": 2, "maxItems": 2},
    ]
}


def _pair(value: Any) -> Any:
    return [value, value] if isinstance(value, str) else value


class PlateSpec(Spec):
    """A rectangular plate deck (SI units); see the module docstring for the YAML form."""

    kind: Literal["plate"]
    name: str | None = None
    description: str = ""
    source: str = ""
    spans: Spans
    width: Positive("m")
    supports: tuple[Edge, ...]
    sides: Annotated[
        tuple[Edge, Edge],
        BeforeValidator(_pair),
        WithJsonSchema(_SIDES_SCHEMA),
    ] = ("free", "free")
    elements_per_span: PositiveInt = 16
    elements_across: PositiveInt = 8
    section: PlateSection
    damping: DampingInput | None = None
    lanes: tuple[Lane, ...] = ()

    @property
    def length(self) -> float:
        return float(sum(self.spans))

    @field_validator("supports")
    @classmethod
    def _one_per_span_end(cls, supports, info):
        spans = info.data.get("spans")
        if spans is not None and len(supports) != len(spans) + 1:
            raise bad(
                "expected one support line per span end: {n} for {s} span(s), got {m}",
                n=len(spans) + 1,
                s=len(spans),
                m=len(supports),
            )
        return supports

    @field_validator("elements_per_span", "elements_across")
    @classmethod
    def _not_too_fine(cls, value: int) -> int:
        if value > MAX_PLATE_ELEMENTS:
            raise bad("must be <= {n}, got {value}", n=MAX_PLATE_ELEMENTS, value=value)
        return value

    @model_validator(mode="after")
    def _restrained(self):
        if _rigid_body_modes(self) > 0:
            raise bad(
                "the plate can move as a rigid body: support two lines across it (simple), "
                "fix one, or support a line across it and a side"
            )
        check_lanes(self.lanes, -self.width / 2, self.width / 2)
        return self


def _rigid_body_modes(spec: PlateSpec) -> int:
    """How many rigid motions w = a + b x + c y the supports leave free (0: none)."""
    import numpy as np

    rows = []
    x = np.concatenate([[0.0], np.cumsum(spec.spans)])
    for xk, kind in zip(x, spec.supports, strict=True):
        if kind != "free":  # w = 0 along x = xk: a + b xk = 0 and c = 0
            rows += [[1.0, xk, 0.0], [0.0, 0.0, 1.0]]
        if kind == "fixed":
            rows.append([0.0, 1.0, 0.0])
    for yk, kind in zip((-spec.width / 2, spec.width / 2), spec.sides, strict=True):
        if kind != "free":
            rows += [[1.0, 0.0, yk], [0.0, 1.0, 0.0]]
        if kind == "fixed":
            rows.append([0.0, 0.0, 1.0])
    rank = np.linalg.matrix_rank(np.array(rows)) if rows else 0
    return 3 - int(rank)
