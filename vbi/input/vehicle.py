"""Input models of vehicle files: one :class:`~vbi.spec.Spec` per ``kind``.

A vehicle file is YAML; its ``kind`` picks the model (see ``docs/vehicles.md``)::

    name: 5-axle-articulated
    kind: articulated      # or rigid, quarter-car, sprung-mass, moving-mass, moving-force
    dimensions: 2          # 2 = planar (bounce, pitch); 3 = with roll, two wheels per axle
    tractor:
      mass: 4500           # sprung mass [kg]
      pitch_inertia: 4600  # [kg m^2]; not used (may be omitted) for a single-axle rigid body
      roll_inertia: 2500   # [kg m^2], dimensions: 3 only (then required)
      axles:               # front to rear; x from the body's CG, positive forward [m]
        - x: 0.5
          unsprung_mass: 700               # axle total [kg]
          suspension: {k: 4.0e5, c: 1.0e4} # axle total [N/m, N s/m]
          tyre: {k: 1.75e6, c: 3.0e3}      # axle total [N/m, N s/m]
          track: 2.0                       # wheel track [m], dimensions: 3 only (required)
          suspension_track: 1.0            # lateral spacing of the springs [m], default = track
          left: {tyre: {k: 9.0e5}}         # per-wheel values (not halves), dimensions: 3 only
    trailer:
      mass: 31450
      pitch_inertia: 16300
      articulation: {x_tractor: -2.15, x_trailer: 6.15, z_tractor: 0.2, z_trailer: -0.6}
      axles: [...]
    towed: {offset: 15.0, vehicle: 2-axle-rigid}   # optional drawbar trailer: a second vehicle

``articulation`` gives the hinge's position relative to each body's centre of gravity: ``x_*``
positive forward, ``z_*`` positive up [m]. In the seed paper's symbols (Cantero, OBrien &
González 2010, eq. 1 and 12): h1 = ``x_tractor``, h3 = −``x_trailer`` (the trailer's centre of
gravity relative to the hinge), h2 = ``z_tractor``, h4 = ``z_trailer`` (the hinge's height above
each centre of gravity; with these signs the printed −m h2 h4 coupling is right).

Axle values are axle totals: a 3D model splits them equally between its two wheels unless a side
gives its own (``left``/``right`` values are for that wheel alone). A symmetric 3D vehicle and its
2D twin therefore describe the same vehicle.

The limiting models: ``kind: rigid`` is a ``tractor`` alone (any number of axles; a half-car
is a 2-axle rigid), ``kind: quarter-car`` a ``tractor`` with exactly one axle,
``kind: sprung-mass`` is ``{mass, spring: {k, c}}``, ``kind: moving-mass`` is ``{mass}``,
``kind: moving-force`` is ``{axles: [{x, load}, ...]}`` (x front to rear [m], load [N]).

Checks that depend on ``dimensions`` (track required in 3D, roll inertia, per-side values) read
it from the validation context, which :func:`vbi.input.vehicle_files.vehicle_spec_from` fills in
from the file, so that each error points at the offending key; the vehicle-level validators
repeat them for specs built without that context.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from vbi.input.vehicle_parts import (
    ArticulationSpec,
    AxleSpec,
    BodySpec,
    SideSpec,
    SpringSpec,
    TractorSpec,
    TrailerSpec,
    TyreSpec,
    check_dimensions,
    check_order_wrapped,
)
from vbi.spec import Finite, Positive, Spec, bad

__all__ = [
    "KIND_MODELS",
    "ArticulatedSpec",
    "ArticulationSpec",
    "AxleSpec",
    "BodySpec",
    "ForceAxleSpec",
    "MovingForceSpec",
    "MovingMassSpec",
    "QuarterCarSpec",
    "RigidSpec",
    "SideSpec",
    "SpringSpec",
    "SprungMassSpec",
    "TowedSpec",
    "TrailerSpec",
    "TyreSpec",
    "VehicleSpec",
]

Dimensions = Literal[2, 3]


class _Described(Spec):
    name: str | None = None
    description: str | None = None
    source: str | None = None


class RigidSpec(_Described):
    """A rigid truck (a body on any number of axles; no trailer)."""

    kind: Literal["rigid"]
    dimensions: Dimensions = 2
    tractor: BodySpec
    towed: TowedSpec | None = None

    @model_validator(mode="before")
    @classmethod
    def _no_trailer(cls, data):
        if isinstance(data, dict) and "trailer" in data:
            raise bad(
                "a {kind} vehicle has no 'trailer'; use kind: articulated",
                kind=data.get("kind", "rigid"),
            )
        return data

    @model_validator(mode="after")
    def _consistent(self):
        check_dimensions(self.dimensions, {"tractor": self.tractor})
        return self

    @field_validator("towed")
    @classmethod
    def _towed_behind(cls, towed, info: ValidationInfo):
        return _check_towed(towed, info)

    def body_specs(self) -> dict[str, BodySpec]:
        """The bodies by role ("tractor", "trailer")."""
        return {"tractor": self.tractor}


class _OneAxleBody(BodySpec):
    @field_validator("axles")
    @classmethod
    def _one_axle(cls, axles):
        if len(axles) != 1:
            raise bad("a quarter-car has exactly one axle, got {n} (use kind: rigid)", n=len(axles))
        return axles

    @classmethod
    def _needs_pitch(cls, axles) -> bool:
        return False


class QuarterCarSpec(RigidSpec):
    """One axle: body on suspension on unsprung mass on tyre (no pitch DOF)."""

    kind: Literal["quarter-car"]
    tractor: _OneAxleBody


class ArticulatedSpec(_Described):
    """A tractor and a semi-trailer joined by an articulation."""

    kind: Literal["articulated"]
    dimensions: Dimensions = 2
    tractor: TractorSpec
    trailer: TrailerSpec
    towed: TowedSpec | None = None

    @field_validator("trailer")
    @classmethod
    def _trailer_behind_tractor(cls, trailer: TrailerSpec, info: ValidationInfo):
        tractor = info.data.get("tractor")
        if tractor is None:
            return trailer
        hinge = trailer.articulation
        first = hinge.x_tractor - hinge.x_trailer + trailer.axles[0].x
        if not first < tractor.axles[-1].x:
            raise bad(
                "the trailer's first axle (at {a} m from the tractor's centre of gravity) must "
                "be behind the tractor's last axle (at {b} m)",
                a=f"{first:g}",
                b=f"{tractor.axles[-1].x:g}",
            )
        if len(tractor.axles) + len(trailer.axles) < 3:
            raise bad(
                "an articulated vehicle needs at least 3 axles in all (with 1 + 1 the two "
                "pitch rotations are a mechanism); use two vehicles or add an axle"
            )
        return trailer

    @model_validator(mode="after")
    def _consistent(self):
        check_dimensions(self.dimensions, {"tractor": self.tractor, "trailer": self.trailer})
        return self

    @field_validator("towed")
    @classmethod
    def _towed_behind(cls, towed, info: ValidationInfo):
        return _check_towed(towed, info)

    def body_specs(self) -> dict[str, BodySpec]:
        """The bodies by role ("tractor", "trailer")."""
        return {"tractor": self.tractor, "trailer": self.trailer}


def axle_positions(tractor: BodySpec, trailer: TrailerSpec | None) -> list[float]:
    """x of every axle in the tractor's frame (from its centre of gravity, forward) [m]."""
    xs = [a.x for a in tractor.axles]
    if trailer is not None:
        hinge = trailer.articulation
        xs += [hinge.x_tractor - hinge.x_trailer + a.x for a in trailer.axles]
    return xs


def _check_towed(towed: TowedSpec | None, info: ValidationInfo):
    tractor = info.data.get("tractor")
    if towed is None or tractor is None:
        return towed
    xs = axle_positions(tractor, info.data.get("trailer"))
    last = xs[0] - xs[-1]
    if not towed.offset > last:
        raise bad(
            "offset must put the towed vehicle's front axle behind the lead's last axle "
            "(offset > {last} m), got {offset}",
            last=f"{last:g}",
            offset=f"{towed.offset:g}",
        )
    dimensions = info.data.get("dimensions", 2)
    if towed.vehicle.dimensions != dimensions:
        raise bad(
            "the towed vehicle must have the lead's dimensions ({d}), got {t}",
            d=dimensions,
            t=towed.vehicle.dimensions,
        )
    return towed


class SprungMassSpec(_Described):
    """One mass on one spring-damper (no unsprung mass); the spring is the contact."""

    kind: Literal["sprung-mass"]
    dimensions: Literal[2] = 2
    mass: Positive("kg")
    spring: SpringSpec


class MovingMassSpec(_Described):
    """A mass that follows the road (rigid contact, no spring)."""

    kind: Literal["moving-mass"]
    dimensions: Literal[2] = 2
    mass: Positive("kg")


class ForceAxleSpec(Spec):
    """One constant load: position x [m] (front to rear) and load [N], downward."""

    x: Finite("m")
    load: Positive("N")


class MovingForceSpec(_Described):
    """Constant loads at fixed spacings, no dynamics."""

    kind: Literal["moving-force"]
    dimensions: Literal[2] = 2
    axles: tuple[ForceAxleSpec, ...]

    @field_validator("axles", mode="wrap")
    @classmethod
    def _front_to_rear(cls, value, handler):
        return check_order_wrapped(value, handler)


TowedVehicle = Annotated[RigidSpec | QuarterCarSpec, Field(discriminator="kind")]


class TowedSpec(Spec):
    """A drawbar trailer: an independent vehicle at the same speed behind the lead.

    ``offset`` is the distance of its front axle behind the lead's front axle [m]; ``vehicle``
    a rigid or quarter-car vehicle (inline, or a library name or path, resolved on loading).
    """

    offset: Positive("m")
    vehicle: TowedVehicle


VehicleSpec = Annotated[
    ArticulatedSpec
    | RigidSpec
    | QuarterCarSpec
    | SprungMassSpec
    | MovingMassSpec
    | MovingForceSpec,
    Field(discriminator="kind"),
]
"""Any vehicle input model, discriminated by ``kind``."""

#: ``kind`` -> input model.
KIND_MODELS: dict[str, type[Spec]] = {
    "articulated": ArticulatedSpec,
    "rigid": RigidSpec,
    "quarter-car": QuarterCarSpec,
    "sprung-mass": SprungMassSpec,
    "moving-mass": MovingMassSpec,
    "moving-force": MovingForceSpec,
}
