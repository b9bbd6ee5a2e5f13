"""The input layer: validated, frozen specs of bridges, vehicles and roads, from YAML files.

Every spec is a :class:`~vbi.spec.Spec` (pydantic); files are read by :mod:`vbi.config`. The
numeric models (:mod:`vbi.bridge`, :mod:`vbi.vehicle`, :mod:`vbi.road`) import nothing of this
package: they read the specs by attribute and dispatch on their tags (``kind``, ``profile``).
Checks that need a model (a bridge that can be meshed, a vehicle that stands on a rigid road,
the coupling method and Newmark family of a case) live above the models, in :mod:`vbi.checks`.

Modules: :mod:`~vbi.input.bridge` (the beam spec), :mod:`~vbi.input.supports`,
:mod:`~vbi.input.bridge_kinds` (``kind`` -> bridge spec model), :mod:`~vbi.input.bridge_files`,
:mod:`~vbi.input.vehicle`, :mod:`~vbi.input.vehicle_parts`, :mod:`~vbi.input.vehicle_files`,
:mod:`~vbi.input.road`, :mod:`~vbi.input.road_components`.
"""

from vbi.input.bridge import (
    BeamSpec,
    Damage,
    RatioDamping,
    RayleighDamping,
    Section,
    Segment,
)
from vbi.input.bridge_files import bridge_spec_from, load_bridge
from vbi.input.bridge_kinds import BRIDGE_KINDS, register_bridge_kind
from vbi.input.road import (
    ComponentsRoad,
    RoadSpec,
    TrackSpec,
    check_files,
    road_spec_from,
)
from vbi.input.road_components import (
    COMPONENTS,
    BumpSpec,
    CoherenceSpec,
    EnvelopeSpec,
    FileSpec,
    HarmonicSpec,
    Iso8608Spec,
    PlankSpec,
    PotholeSpec,
    RampSpec,
    SmoothSpec,
    StepSpec,
)
from vbi.input.supports import ElasticSupport, Support
from vbi.input.vehicle import (
    KIND_MODELS,
    ArticulatedSpec,
    MovingForceSpec,
    MovingMassSpec,
    QuarterCarSpec,
    RigidSpec,
    SprungMassSpec,
    VehicleSpec,
)
from vbi.input.vehicle_files import load_vehicle, vehicle_spec_from

__all__ = [
    "BRIDGE_KINDS",
    "COMPONENTS",
    "KIND_MODELS",
    "ArticulatedSpec",
    "BeamSpec",
    "BridgeSpec",
    "BumpSpec",
    "CoherenceSpec",
    "ComponentsRoad",
    "Damage",
    "ElasticSupport",
    "EnvelopeSpec",
    "FileSpec",
    "HarmonicSpec",
    "Iso8608Spec",
    "MovingForceSpec",
    "MovingMassSpec",
    "PlankSpec",
    "PotholeSpec",
    "QuarterCarSpec",
    "RampSpec",
    "RatioDamping",
    "RayleighDamping",
    "RigidSpec",
    "RoadSpec",
    "Section",
    "Segment",
    "SmoothSpec",
    "SprungMassSpec",
    "StepSpec",
    "Support",
    "TrackSpec",
    "TwoTrackRoad",
    "VehicleSpec",
    "bridge_spec_from",
    "check_files",
    "load_bridge",
    "load_vehicle",
    "register_bridge_kind",
    "road_spec_from",
    "vehicle_spec_from",
]


def __getattr__(name: str):
    if name == "BridgeSpec":  # the union of the registered kinds: imports every kind's spec
        from vbi.input import bridge_kinds

        return bridge_kinds.BridgeSpec
    if name == "TwoTrackRoad":  # made on first use (vbi.input.road)
        from vbi.input import road

        return road.TwoTrackRoad
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
