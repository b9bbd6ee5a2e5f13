"""The seed paper's vehicle from parts: tractor, optional semi-trailer, axles, tyres.

Cantero, OBrien & González (2010), "Modelling the vehicle in vehicle–infrastructure dynamic
interaction studies", Proc. IMechE K 224, 243–248. The matrices are not transcribed: each part
contributes through its kinematic vector (:mod:`vbi.vehicle.kinematics`,
:mod:`vbi.vehicle.assemble`):

- bodies: ½ m (ẏ_cg)² + ½ I_y θ̇² + ½ I_x β̇², the trailer's ẏ_cg dependent through the hinge
  (eq. 1);
- the hinge's horizontal compatibility: the forward displacement of the hinge is the same from
  both bodies, u_T − z_T θ_T = u_S − z_S θ_S. The common horizontal motion carries no force, so
  its momentum stays zero; eliminating it (Routh) leaves ½ m (z_S θ̇_S − z_T θ̇_T)² with the
  reduced mass m = M_T M_S / (M_T + M_S) of eq. (14), each body's horizontal mass including its
  axles' unsprung masses. This gives the m h2², m h4², −m h2 h4 terms of eq. (12) with
  h2 = z_tractor, h4 = z_trailer (hinge height above each centre of gravity);
- each wheel's unsprung mass, vertical;
- each suspension spring-damper between a body point (x, ±suspension_track/2) and the axle
  point below it; in 3D the axle is a rigid bar between its two wheels (Figure 2), so that the
  axle point is (1 − d/wb) y_i + (d/wb) y_io;
- each tyre between its wheel DOF and the ground.

DOFs that carry no stiffness are not created: a single-axle rigid body has no pitch, a planar
model no roll.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vbi.vehicle.assemble import (
    Inertia,
    SpringDamper,
    damping,
    mass_matrix,
    stiffness,
    weight_vector,
)
from vbi.vehicle.kinematics import BodyKinematics, DofLayout, axle_point, stack
from vbi.vehicle.model import VehicleModel

__all__ = ["build_truck", "truck_dofs"]

SIDES = {"left": 1.0, "right": -1.0}


def _articulated(spec) -> bool:
    """Whether the spec is a tractor with a semi-trailer (``kind: articulated``)."""
    return spec.kind == "articulated"


def _axle_x(tractor, trailer) -> list[float]:
    """x of every axle in the tractor's frame (from its centre of gravity, forward) [m]."""
    xs = [a.x for a in tractor.axles]
    if trailer is not None:
        hinge = trailer.articulation
        xs += [hinge.x_tractor - hinge.x_trailer + a.x for a in trailer.axles]
    return xs


@dataclass(frozen=True)
class Wheel:
    """One wheel with its share of the axle: unsprung mass [kg], suspension and tyre."""

    axle: int
    side: str | None
    lateral: float  # wheel (tyre) position, positive left [m]
    spring_lateral: float  # suspension position [m]
    mass: float
    k: float
    c: float
    kt: float
    ct: float


def axle_wheels(axle: Any, index: int, dimensions: int) -> list[Wheel]:
    """The wheels of one axle: one (axle totals) in 2D, left and right in 3D."""
    if dimensions == 2:
        sides = [(None, 0.0, 0.0)]
    else:
        s_track = axle.suspension_track if axle.suspension_track is not None else axle.track
        sides = [(s, sign * axle.track / 2, sign * s_track / 2) for s, sign in SIDES.items()]
    wheels = []
    for side, lateral, spring_lateral in sides:
        spring, tyre = axle.value("suspension", side), axle.value("tyre", side)
        wheels.append(
            Wheel(
                index,
                side,
                lateral,
                spring_lateral,
                axle.value("unsprung_mass", side),
                spring.k,
                spring.c,
                tyre.k,
                tyre.c,
            )
        )
    return wheels


def _pitches(spec: Any) -> bool:
    return _articulated(spec) or len(spec.tractor.axles) >= 2


def truck_dofs(spec: Any) -> DofLayout:
    """DOF names: y_T, [theta_T], [beta_T], [theta_S, [beta_S]], then the wheels."""
    roll = spec.dimensions == 3
    trailer = _articulated(spec)
    names = ["y_T"] + ["theta_T"] * _pitches(spec) + ["beta_T"] * roll
    names += (["theta_S"] + ["beta_S"] * roll) * trailer
    n_axles = len(_axle_x(spec.tractor, spec.trailer if trailer else None))
    for i in range(1, n_axles + 1):
        names += [f"y_{i}"] if not roll else [f"y_{i}L", f"y_{i}R"]
    return DofLayout(tuple(names))


def _horizontal_mass(body: Any, dimensions: int) -> float:
    """The body's mass in forward motion: sprung mass and all its wheels [kg]."""
    wheels = [w for a in body.axles for w in axle_wheels(a, 0, dimensions)]
    return body.mass + sum(w.mass for w in wheels)


def _body_parts(body: Any, kin: BodyKinematics) -> list[Inertia]:
    parts = [Inertia(body.mass, kin.vertical, weight=True)]
    if body.pitch_inertia is not None and kin.pitch.any():
        parts.append(Inertia(body.pitch_inertia, kin.pitch))
    if body.roll_inertia is not None and kin.roll.any():
        parts.append(Inertia(body.roll_inertia, kin.roll))
    return parts


def _axle_parts(axle, wheels, wheel_g, kin, x, track):
    """Unsprung masses, suspensions and tyres of one axle at x [m] on body ``kin``."""
    inertias, springs, tyres = [], [], []
    for wheel, g in zip(wheels, wheel_g, strict=True):
        inertias.append(Inertia(wheel.mass, g, weight=True))
        if wheel.side is None:
            below = g
        else:
            below = axle_point(wheel_g[0], wheel_g[1], track, wheel.spring_lateral)
        springs.append(SpringDamper(wheel.k, wheel.c, below - kin.point(x, wheel.spring_lateral)))
        tyres.append(SpringDamper(wheel.kt, wheel.ct, g))
    return inertias, springs, tyres


def _hinge(spec, layout, tractor, roll):
    """The trailer's kinematics and the horizontal inertia the hinge imposes (eq. 14)."""
    hinge = spec.trailer.articulation
    trailer = BodyKinematics.hinged(
        layout, tractor, hinge.x_tractor, hinge.x_trailer, "theta_S", "beta_S" if roll else None
    )
    # u_S - u_T: the hinge moves forward by the same amount seen from either body
    slip = tractor.forward(hinge.z_tractor) - trailer.forward(hinge.z_trailer)
    m_t = _horizontal_mass(spec.tractor, spec.dimensions)
    m_s = _horizontal_mass(spec.trailer, spec.dimensions)
    return trailer, Inertia(m_t * m_s / (m_t + m_s), slip)


def _parts(spec, layout):
    """Inertias, suspensions, tyres and wheels of every body and axle, front to rear."""
    roll = spec.dimensions == 3
    tractor = BodyKinematics.free(layout, "y_T", "theta_T", "beta_T" if roll else None)
    bodies = [(spec.tractor, tractor)]
    inertias: list[Inertia] = []
    if _articulated(spec):
        trailer, horizontal = _hinge(spec, layout, tractor, roll)
        bodies.append((spec.trailer, trailer))
        inertias.append(horizontal)
    springs, tyres, wheels, rows = [], [], [], []
    for body, kin in bodies:
        inertias += _body_parts(body, kin)
        for axle in body.axles:
            axle_wheel = axle_wheels(axle, len({w.axle for w in wheels}), spec.dimensions)
            g = [layout.unit(_wheel_name(w.axle, w.side)) for w in axle_wheel]
            i_parts, s_parts, t_parts = _axle_parts(axle, axle_wheel, g, kin, axle.x, axle.track)
            inertias += i_parts
            springs += s_parts
            tyres += t_parts
            wheels += axle_wheel
            rows += g
    return inertias, springs + tyres, wheels, rows


def build_truck(spec: Any, offset: float = 0.0) -> VehicleModel:
    """Assemble a rigid truck, quarter-car or articulated vehicle.

    Parameters
    ----------
    spec : RigidSpec, QuarterCarSpec or ArticulatedSpec
        The validated input.
    offset : float
        Distance of the front axle behind the lead vehicle's front axle [m] (towed trailers).
    """
    layout = truck_dofs(spec)
    n = layout.n
    inertias, elements, wheels, rows = _parts(spec, layout)
    xs = _axle_x(spec.tractor, getattr(spec, "trailer", None))
    return VehicleModel(
        name=spec.name or "vehicle",
        kind=spec.kind,
        dimensions=spec.dimensions,
        dof_names=layout.names,
        M=mass_matrix(inertias, n),
        C=damping(elements, n),
        K=stiffness(elements, n),
        wheel_dof=[int(np.argmax(g)) for g in rows],
        wheel_map=stack(rows, n),
        wheel_offset=[xs[0] - xs[w.axle] for w in wheels],
        wheel_lateral=[w.lateral for w in wheels],
        wheel_side=[w.side for w in wheels],
        wheel_axle=[w.axle for w in wheels],
        tyre_k=[w.kt for w in wheels],
        tyre_c=[w.ct for w in wheels],
        axle_offsets=[xs[0] - x for x in xs],
        mass=sum(p.value for p in inertias if p.weight),
        weights=weight_vector(inertias, n),
        offset=offset,
    )


def _wheel_name(axle_index: int, side: str | None) -> str:
    suffix = {None: "", "left": "L", "right": "R"}[side]
    return f"y_{axle_index + 1}{suffix}"
