"""Input models of the road-profile components, one per ``profile:`` type.

Each model is a frozen :class:`~vbi.spec.Spec` whose ``profile`` key names its type. Positions
(``at``, ``from``, ``to``) are road coordinates x in metres (x along the bridge from its left
end; the approach is at x < 0); heights and depths in metres, positive up.

``smooth``
    A flat road, r = 0.
``iso8608``
    A random profile of ISO 8608 class A–H (or an explicit ``gd0``); see :mod:`vbi.road.iso8608`.
``harmonic``
    ``amplitude`` a, ``wavelength`` λ, ``phase`` φ (rad, default 0), optional ``from``/``to``:
    r = a sin(2π (x − x_ref)/λ + φ) on [from, to], zero outside; x_ref = ``from`` if given, else 0.
``step``
    r jumps by ``height`` at ``at``.
``ramp``
    r rises linearly by ``height`` over [at, at + length] and stays there.
``bump``
    A cosine hump of ``height`` and ``length`` starting at ``at`` (negative height: a dip).
``pothole``
    A rectangular hole of ``depth`` (> 0) and ``length`` starting at ``at``.
``plank``
    A rectangular plank or expansion joint of ``height`` (negative: a gap) and ``length`` at
    the bridge ends (``ends: both | entry | exit``), centred ``offset`` metres (positive in the
    travel direction) from the bridge end.
``file``
    A measured profile from a CSV file; see :mod:`vbi.measured`.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator, model_validator

from vbi.measured import LENGTH_UNITS
from vbi.spec import Finite, Positive, Spec, bad

__all__ = [
    "COMPONENTS",
    "BumpSpec",
    "CoherenceSpec",
    "Component",
    "EnvelopeSpec",
    "FileSpec",
    "HarmonicSpec",
    "Iso8608Spec",
    "PlankSpec",
    "PotholeSpec",
    "RampSpec",
    "SmoothSpec",
    "StepSpec",
]

ISO_CLASSES = ("A", "B", "C", "D", "E", "F", "G", "H")


def _upper(value: object) -> object:
    return value.upper() if isinstance(value, str) else value


RoadClass = Annotated[Literal[ISO_CLASSES], BeforeValidator(_upper)]  # type: ignore[valid-type]
LengthUnit = Literal[tuple(LENGTH_UNITS)]  # type: ignore[valid-type]


class SmoothSpec(Spec):
    """A flat road."""

    profile: Literal["smooth"]


class Iso8608Spec(Spec):
    """A random ISO 8608 profile: G_d(n) = G_d(n0) (n/n0)^−w, n0 = 0.1 cycle/m."""

    profile: Literal["iso8608"]
    road_class: RoadClass | None = Field(None, alias="class")
    class_value: Literal["geometric", "arithmetic"] | None = None
    gd0: Positive("m^3") | None = None
    waviness: Positive() = 2.0
    band: tuple[Positive("cycle/m"), Positive("cycle/m")] = (0.01, 4.0)
    dx: Positive("m") = 0.02

    @field_validator("band")
    @classmethod
    def _increasing(cls, band: tuple[float, float]) -> tuple[float, float]:
        if not band[0] < band[1]:
            raise bad(
                f"must be [low, high] with low < high (cycle/m), got [{band[0]:g}, {band[1]:g}]"
            )
        return band

    @field_validator("dx")
    @classmethod
    def _resolves_band(cls, dx: float, info: ValidationInfo) -> float:
        high = info.data.get("band", (0.01, 4.0))[1]
        if dx >= 0.5 / high:
            raise bad(
                f"must be < 1/(2 × band upper limit) = {0.5 / high:g} m to resolve "
                f"{high:g} cycle/m, got {dx:g} m"
            )
        return dx

    @model_validator(mode="after")
    def _class_or_gd0(self) -> Iso8608Spec:
        if (self.road_class is None) == (self.gd0 is None):
            raise bad("give either 'class' (A to H) or 'gd0' (m^3), not both nor neither")
        if self.class_value is not None and self.road_class is None:
            raise bad("'class_value' applies to 'class', not to an explicit 'gd0'")
        return self


#: ``track:`` of a deterministic component of a road whose tracks are alike: under the left
#: or the right wheel track only (a 3D vehicle's; a planar vehicle runs on the left track).
OneTrack = Literal["left", "right"] | None


class HarmonicSpec(Spec):
    """r = a sin(2π (x − x_ref)/λ + φ) on [from, to]."""

    profile: Literal["harmonic"]
    amplitude: Positive("m")
    wavelength: Positive("m")
    phase: Finite("rad") = 0.0
    start: Finite("m") | None = Field(None, alias="from")
    end: Finite("m") | None = Field(None, alias="to")
    track: OneTrack = None

    @field_validator("end")
    @classmethod
    def _after_start(cls, end: float | None, info: ValidationInfo) -> float | None:
        start = info.data.get("start")
        if start is not None and end is not None and not start < end:
            raise bad(f"must be greater than 'from' ({start:g} m), got {end:g} m")
        return end


class StepSpec(Spec):
    """A sharp step of ``height`` at ``at``."""

    profile: Literal["step"]
    at: Finite("m")
    height: Finite("m")
    track: OneTrack = None


class RampSpec(Spec):
    """A linear rise of ``height`` over [at, at + length]."""

    profile: Literal["ramp"]
    at: Finite("m")
    length: Positive("m")
    height: Finite("m")
    track: OneTrack = None


class BumpSpec(Spec):
    """A cosine hump of ``height`` over [at, at + length]."""

    profile: Literal["bump"]
    at: Finite("m")
    length: Positive("m")
    height: Finite("m")
    track: OneTrack = None


class PotholeSpec(Spec):
    """A rectangular hole of ``depth`` over [at, at + length)."""

    profile: Literal["pothole"]
    at: Finite("m")
    length: Positive("m")
    depth: Positive("m")
    track: OneTrack = None


class PlankSpec(Spec):
    """A rectangular plank / expansion joint at the bridge ends."""

    profile: Literal["plank"]
    height: Finite("m")
    length: Positive("m")
    ends: Literal["both", "entry", "exit"] = "both"
    offset: Finite("m") = 0.0
    track: OneTrack = None


class FileSpec(Spec):
    """A measured profile from a CSV file (path relative to the referring file)."""

    profile: Literal["file"]
    path: str = Field(min_length=1)
    x_unit: LengthUnit | None = None
    elevation_unit: LengthUnit | None = None
    x_offset: Finite("m") = 0.0


class EnvelopeSpec(Spec):
    """Tyre envelopment: moving average over ``window`` metres."""

    window: Positive("m")


class CoherenceSpec(Spec):
    """Left/right tracks of a random profile as a correlated pair (see :mod:`vbi.road.tracks`)."""

    model: Literal["isotropic"] = "isotropic"
    separation: Positive("m") = 1.8


#: ``profile:`` name -> its input model.
COMPONENTS: dict[str, type[Spec]] = {
    "smooth": SmoothSpec,
    "iso8608": Iso8608Spec,
    "harmonic": HarmonicSpec,
    "step": StepSpec,
    "ramp": RampSpec,
    "bump": BumpSpec,
    "pothole": PotholeSpec,
    "plank": PlankSpec,
    "file": FileSpec,
}

#: Profile types drawn from a seed.
RANDOM_TYPES = frozenset({"iso8608"})

Component = (
    SmoothSpec
    | Iso8608Spec
    | HarmonicSpec
    | StepSpec
    | RampSpec
    | BumpSpec
    | PotholeSpec
    | PlankSpec
    | FileSpec
)
