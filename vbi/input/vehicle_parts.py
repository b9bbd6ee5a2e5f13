"""Input models of a vehicle's parts: springs, tyres, axles, bodies, the articulation.

See :mod:`vbi.input.vehicle` for the file format. Checks that depend on the vehicle's
``dimensions`` (track and roll inertia required in 3D, 3D-only keys) read it from the
validation context (``{"dimensions": 2 | 3}``), so that each error points at its key.
"""

from __future__ import annotations

import math

from pydantic import Field, ValidationError, ValidationInfo, field_validator

from vbi.spec import Finite, NonNegative, Positive, Spec, bad, with_error

__all__ = [
    "ArticulationSpec",
    "AxleSpec",
    "BodySpec",
    "SideSpec",
    "SpringSpec",
    "TractorSpec",
    "TrailerSpec",
    "TyreSpec",
    "check_dimensions",
    "check_order",
    "check_order_wrapped",
]


def _dimensions(info: ValidationInfo) -> int | None:
    context = info.context or {}
    return context.get("dimensions")


class SpringSpec(Spec):
    """A linear spring-damper: ``k`` [N/m] > 0, ``c`` [N s/m] >= 0."""

    k: Positive("N/m")
    c: NonNegative("N s/m") = 0.0


class TyreSpec(SpringSpec):
    """A tyre as a point-contact spring-damper: ``k`` [N/m] > 0, ``c`` [N s/m] >= 0."""


class SideSpec(Spec):
    """Values of one wheel of a 3D axle (that wheel alone, not half an axle)."""

    unsprung_mass: Positive("kg") | None = None
    suspension: SpringSpec | None = None
    tyre: TyreSpec | None = None


class AxleSpec(Spec):
    """One axle: position, unsprung mass, suspension and tyre (axle totals).

    Attributes
    ----------
    x : float
        Position from the body's centre of gravity, positive forward [m].
    unsprung_mass : float
        Axle and wheels [kg].
    suspension, tyre : SpringSpec
        Axle totals [N/m, N s/m].
    track : float or None
        Lateral distance between the two wheels [m] (3D only, required there).
    suspension_track : float or None
        Lateral distance between the two suspension springs [m] (3D only; default ``track``).
        The paper's suspension offset is d = (track − suspension_track) / 2.
    left, right : SideSpec or None
        Per-wheel values overriding the equal split (3D only).
    """

    x: Finite("m")
    left: SideSpec | None = Field(default=None, validate_default=True)
    right: SideSpec | None = Field(default=None, validate_default=True)
    unsprung_mass: Positive("kg") | None = Field(default=None, validate_default=True)
    suspension: SpringSpec | None = Field(default=None, validate_default=True)
    tyre: TyreSpec | None = Field(default=None, validate_default=True)
    track: Positive("m") | None = Field(default=None, validate_default=True)
    suspension_track: Positive("m") | None = Field(default=None, validate_default=True)

    @field_validator("left", "right")
    @classmethod
    def _sides_in_3d(cls, value, info: ValidationInfo):
        if value is not None and _dimensions(info) == 2:
            raise bad("per-side values need dimensions: 3 (a planar axle has one wheel)")
        return value

    @field_validator("unsprung_mass", "suspension", "tyre")
    @classmethod
    def _total_or_both_sides(cls, value, info: ValidationInfo):
        if value is not None:
            return value
        sides = [info.data.get("left"), info.data.get("right")]
        if all(s is not None and getattr(s, info.field_name) is not None for s in sides):
            return value
        raise bad("required key is missing (an axle total, or a value on both left and right)")

    @field_validator("track")
    @classmethod
    def _track_in_3d(cls, value, info: ValidationInfo):
        dimensions = _dimensions(info)
        if value is None and dimensions == 3:
            raise bad("required for dimensions: 3 (the lateral distance between the wheels, m)")
        if value is not None and dimensions == 2:
            raise bad("applies only to dimensions: 3")
        return value

    @field_validator("suspension_track")
    @classmethod
    def _suspension_track_in_3d(cls, value, info: ValidationInfo):
        if value is not None and _dimensions(info) == 2:
            raise bad("applies only to dimensions: 3")
        return value

    def value(self, name: str, side: str | None) -> object:
        """Axle value ``name`` for ``side`` ("left", "right"; None = axle total)."""
        own = getattr(self, side) if side is not None else None
        if own is not None and getattr(own, name) is not None:
            return getattr(own, name)
        total = getattr(self, name)
        if side is None or total is None:
            return total
        if name == "unsprung_mass":
            return total / 2
        return type(total)(k=total.k / 2, c=total.c / 2)


def _order_error(xs: list[float | None]):
    """The error of the first axle not behind the one before it (None where x is unknown)."""
    for i in range(1, len(xs)):
        a, b = xs[i - 1], xs[i]
        if a is not None and b is not None and not b < a:
            return bad(
                "axles must be listed front to rear (x strictly decreasing, m): "
                "axles[{i}].x = {b} is not behind axles[{j}].x = {a}",
                i=i,
                j=i - 1,
                a=f"{a:g}",
                b=f"{b:g}",
            )
    return None


def check_order(axles: tuple) -> tuple:
    if not axles:
        raise bad("at least one axle is required")
    error = _order_error([a.x for a in axles])
    if error is not None:
        raise error
    return axles


def _raw_x(item) -> float | None:
    x = item.get("x") if isinstance(item, dict) else None
    if isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x):
        return float(x)
    return None


def check_order_wrapped(value, handler):
    """A wrap validator of an ``axles`` list: the order is checked on the x values written
    even when another key of an axle fails, and both errors are reported together."""
    try:
        axles = handler(value)
    except ValidationError as exc:
        error = _order_error([_raw_x(a) for a in value]) if isinstance(value, list) else None
        if error is None:
            raise
        raise with_error(exc, error, value) from None
    return check_order(axles)


Axles = tuple[AxleSpec, ...]


class BodySpec(Spec):
    """A rigid sprung body on its axles (the tractor, or a rigid truck's body)."""

    mass: Positive("kg")
    axles: Axles
    pitch_inertia: Positive("kg m^2") | None = Field(default=None, validate_default=True)
    roll_inertia: Positive("kg m^2") | None = Field(default=None, validate_default=True)

    @field_validator("axles", mode="wrap")
    @classmethod
    def _front_to_rear(cls, value, handler):
        return check_order_wrapped(value, handler)

    @field_validator("pitch_inertia")
    @classmethod
    def _pitch_needed(cls, value, info: ValidationInfo):
        axles = info.data.get("axles")
        if value is None and cls._needs_pitch(axles):
            raise bad("required key is missing (the body pitches on its axles)")
        return value

    @classmethod
    def _needs_pitch(cls, axles) -> bool:
        return axles is not None and len(axles) >= 2

    @field_validator("roll_inertia")
    @classmethod
    def _roll_in_3d(cls, value, info: ValidationInfo):
        dimensions = _dimensions(info)
        if value is None and dimensions == 3:
            raise bad("required for dimensions: 3 (the body rolls)")
        if value is not None and dimensions == 2:
            raise bad("applies only to dimensions: 3")
        return value


class TractorSpec(BodySpec):
    """The tractor of an articulated vehicle: it always pitches (the hinge carries it)."""

    @classmethod
    def _needs_pitch(cls, axles) -> bool:
        return True


class ArticulationSpec(Spec):
    """The hinge (fifth wheel) relative to each body's centre of gravity [m].

    ``x_*`` positive forward, ``z_*`` positive up. Paper: h1 = x_tractor, h3 = −x_trailer,
    h2 = z_tractor, h4 = z_trailer.
    """

    x_tractor: Finite("m")
    x_trailer: Finite("m")
    z_tractor: Finite("m") = 0.0
    z_trailer: Finite("m") = 0.0


class TrailerSpec(BodySpec):
    """A semi-trailer: a body on its axles and on the articulation."""

    articulation: ArticulationSpec | None = Field(default=None, validate_default=True)

    @classmethod
    def _needs_pitch(cls, axles) -> bool:
        return True

    @field_validator("articulation")
    @classmethod
    def _articulation_needed(cls, value):
        if value is None:
            raise bad(
                "required key is missing: a trailer rests on an articulation "
                "(x_tractor, x_trailer, z_tractor, z_trailer, m)"
            )
        return value


def check_dimensions(dimensions: int, bodies: dict[str, BodySpec]) -> None:
    """Repeat the dimension checks for specs validated without context."""
    for name, body in bodies.items():
        if (body.roll_inertia is None) == (dimensions == 3):
            raise bad("{name}.roll_inertia: required in 3D, not allowed in 2D", name=name)
        for i, axle in enumerate(body.axles):
            three_d_only = (axle.left, axle.right, axle.suspension_track)
            if dimensions == 3 and axle.track is None:
                raise bad("{name}.axles[{i}].track: required for dimensions: 3", name=name, i=i)
            if dimensions == 2 and (axle.track is not None or any(three_d_only)):
                raise bad("{name}.axles[{i}]: 3D-only keys in a 2D vehicle", name=name, i=i)
