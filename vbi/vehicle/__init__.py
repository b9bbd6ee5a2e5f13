"""The vehicle: the seed paper's articulated vehicle and its limits, as matrices.

Models (:mod:`vbi.vehicle.build`): ``build_vehicles(spec) -> (VehicleModel, ...)`` — one model,
or two for a towed trailer. The input (``vehicle_spec_from(doc)``, ``load_vehicle(ref)``, the
spec models) is :mod:`vbi.input`; the vehicle library is ``vbi/vehicle/library``. See
``docs/vehicles.md`` and ``docs/interfaces.md``.
"""

from vbi.vehicle.build import build_vehicle, build_vehicles
from vbi.vehicle.model import STANDARD_GRAVITY, VehicleModel

__all__ = ["STANDARD_GRAVITY", "VehicleModel", "build_vehicle", "build_vehicles"]
