"""The limiting models in the same framework: sprung mass, moving mass, moving force.

- sprung mass: one DOF ``y``; its "tyre" is the spring-damper itself (wheel_dof = 0,
  tyre_k = k), so K = [[k]] and C = [[c]] (Yang & Yau 1997);
- moving mass: one DOF ``y`` with M = [[m]], K = [[0]] and a rigid contact (tyre_k = inf): the
  crossing constrains the DOF to the contact point, so the mass follows the road;
- moving force: no DOFs (wheel_dof = −1), constant loads given in N, independent of g.

The quarter-car and the rigid truck are built by :mod:`vbi.vehicle.truck` (a body on one or
more axles).
"""

from __future__ import annotations

import math

import numpy as np

from vbi.vehicle.model import VehicleModel

__all__ = ["build_moving_force", "build_moving_mass", "build_sprung_mass"]


def _one_mass(spec, k: float, c: float, tyre_k: float, tyre_c: float, offset: float):
    return VehicleModel(
        name=spec.name or "vehicle",
        kind=spec.kind,
        dimensions=2,
        dof_names=("y",),
        M=[[spec.mass]],
        C=[[c]],
        K=[[k]],
        wheel_dof=[0],
        wheel_map=[[1.0]],
        wheel_offset=[0.0],
        wheel_lateral=[0.0],
        wheel_side=[None],
        wheel_axle=[0],
        tyre_k=[tyre_k],
        tyre_c=[tyre_c],
        axle_offsets=[0.0],
        mass=spec.mass,
        weights=[spec.mass],
        offset=offset,
    )


def build_sprung_mass(spec, offset: float = 0.0) -> VehicleModel:
    """One mass m [kg] on one spring k [N/m] and damper c [N s/m] to the contact point."""
    k, c = spec.spring.k, spec.spring.c
    return _one_mass(spec, k, c, k, c, offset)


def build_moving_mass(spec, offset: float = 0.0) -> VehicleModel:
    """A mass m [kg] in rigid contact with the road (tyre_k = inf, K = [[0]])."""
    return _one_mass(spec, 0.0, 0.0, math.inf, 0.0, offset)


def build_moving_force(spec, offset: float = 0.0) -> VehicleModel:
    """Constant loads [N] at the axles' spacings; no DOFs."""
    xs = np.array([a.x for a in spec.axles])
    n_axles = len(xs)
    return VehicleModel(
        name=spec.name or "vehicle",
        kind=spec.kind,
        dimensions=2,
        dof_names=(),
        M=np.zeros((0, 0)),
        C=np.zeros((0, 0)),
        K=np.zeros((0, 0)),
        wheel_dof=[-1] * n_axles,
        wheel_map=np.zeros((n_axles, 0)),
        wheel_offset=xs[0] - xs,
        wheel_lateral=np.zeros(n_axles),
        wheel_side=[None] * n_axles,
        wheel_axle=np.arange(n_axles),
        tyre_k=np.full(n_axles, math.inf),
        tyre_c=np.zeros(n_axles),
        axle_offsets=xs[0] - xs,
        mass=0.0,
        weights=np.zeros(0),
        fixed_loads=[a.load for a in spec.axles],
        offset=offset,
    )
