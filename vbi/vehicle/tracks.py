"""A planar vehicle's wheels shared over two wheel tracks (for decks).

A 2D vehicle has one wheel per axle on its centre line. On a deck (:mod:`vbi.bridge.plate`,
:mod:`vbi.bridge.grillage`) it may instead load both wheel tracks: each wheel becomes two
contacts at ±track/2 (left first), each with half the tyre's stiffness and damping on the same
wheel DOF (a moving force: half its load). The tyres' sum, so the vehicle's K, C, its
frequencies and its static axle loads, are unchanged; each contact carries half the wheel's
static load.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from vbi.vehicle.model import VehicleModel

__all__ = ["on_two_tracks"]


def on_two_tracks(model: VehicleModel, track: float) -> VehicleModel:
    """``model`` (2D) with every wheel split over the tracks y = ±``track``/2 (m).

    Raises
    ------
    ValueError
        For a 3D vehicle (it has its own tracks) or a rigid contact (a moving mass: two
        constraints on one DOF).
    """
    if model.dimensions == 3:
        raise ValueError("a 3D vehicle has its own wheel tracks (its axles' track widths)")
    if model.rigid_contact.any():
        raise ValueError("a rigid contact (moving mass) cannot be shared over two tracks")
    twice = np.repeat(np.arange(model.n_wheels), 2)
    half = track / 2.0
    fixed = None if model.fixed_loads is None else np.repeat(model.fixed_loads, 2) / 2.0
    return dataclasses.replace(
        model,
        wheel_dof=model.wheel_dof[twice],
        wheel_map=model.wheel_map[twice],
        wheel_offset=model.wheel_offset[twice],
        wheel_lateral=np.tile([half, -half], model.n_wheels),
        wheel_side=("left", "right") * model.n_wheels,
        wheel_axle=model.wheel_axle[twice],
        tyre_k=model.tyre_k[twice] / 2.0,
        tyre_c=model.tyre_c[twice] / 2.0,
        fixed_loads=fixed,
    )
