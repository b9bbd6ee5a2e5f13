"""``build_vehicles(spec)``: the models of one vehicle file (two for a towed trailer)."""

from __future__ import annotations

from collections.abc import Callable

from vbi.vehicle.limits import build_moving_force, build_moving_mass, build_sprung_mass
from vbi.vehicle.model import VehicleModel
from vbi.vehicle.truck import build_truck

__all__ = ["BUILDERS", "build_vehicle", "build_vehicles"]

#: ``kind`` -> builder ``(spec, offset) -> VehicleModel``.
BUILDERS: dict[str, Callable[..., VehicleModel]] = {
    "articulated": build_truck,
    "rigid": build_truck,
    "quarter-car": build_truck,
    "sprung-mass": build_sprung_mass,
    "moving-mass": build_moving_mass,
    "moving-force": build_moving_force,
}


def build_vehicle(spec, offset: float = 0.0) -> VehicleModel:
    """The model of one vehicle spec (its ``towed`` vehicle, if any, not included).

    Parameters
    ----------
    spec : VehicleSpec
        A validated vehicle input model.
    offset : float
        Distance of its front axle behind the lead vehicle's front axle [m].
    """
    return BUILDERS[spec.kind](spec, offset=offset)


def build_vehicles(spec) -> tuple[VehicleModel, ...]:
    """The vehicles of one vehicle file: the lead, then its towed trailer if it declares one.

    The towed trailer is an independent vehicle (no coupling of DOFs) at the same speed, its
    front axle ``towed.offset`` [m] behind the lead's front axle (the paper's Figure 3). Its name
    defaults to ``<lead name>-towed``.
    """
    hit = _BUILT.get(id(spec))
    if hit is not None and hit[0] is spec:  # specs are immutable: a study's runs share one
        return hit[1]
    models = _build_vehicles(spec)
    if len(_BUILT) >= 64:
        del _BUILT[next(iter(_BUILT))]
    _BUILT[id(spec)] = (spec, models)
    return models


#: The models of the last vehicle specs built, by the spec's identity (held, so that the
#: identity is not reused).
_BUILT: dict = {}


def _build_vehicles(spec) -> tuple[VehicleModel, ...]:
    lead = build_vehicle(spec)
    towed = getattr(spec, "towed", None)
    if towed is None:
        return (lead,)
    second = towed.vehicle
    if second.name is None:
        second = second.model_copy(update={"name": f"{lead.name}-towed"})
    return lead, build_vehicle(second, offset=towed.offset)
