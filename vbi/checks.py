"""Checks of input that need the numeric models, and the ``vbi validate`` entry points.

The input layer (:mod:`vbi.input`, :mod:`vbi.case`) checks what the data alone can tell. What
only a model can tell is checked here, above the models, with the same messages at the same
key paths:

- a beam bridge has at least one free DOF and its damping modes exist in the mesh;
- a vehicle is not a mechanism on a rigid road (its stiffness matrix is positive definite);
- a case names a registered coupling method and a Newmark preset, and passes every check of
  :func:`vbi.prepare.plan` (sensors, entry and exit, road coverage, dt, history size).

``vbi validate`` reaches the ``check_*_document`` functions through :data:`vbi.config.KINDS`;
:func:`load_case` is ``vbi.load_case``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from vbi import case as _case
from vbi.case import Case, bridge_document, read_case_document, vehicle_document
from vbi.config import Document, KeyPath, load_document
from vbi.errors import InputError, Problem
from vbi.input import VehicleSpec, bridge_spec_from, vehicle_spec_from
from vbi.prepare import plan, solver_problems

if TYPE_CHECKING:
    from vbi.input import BridgeSpec

__all__ = [
    "bridge_problems",
    "case_from_document",
    "check_bridge",
    "check_bridge_document",
    "check_case_document",
    "check_profile_document",
    "check_vehicle",
    "check_vehicle_document",
    "checked_bridge_spec",
    "checked_vehicle_spec",
    "load_bridge",
    "load_case",
    "load_vehicle",
    "vehicle_problems",
]


# --------------------------------------------------------------------------- bridges


def bridge_problems(spec: BridgeSpec, doc: Document) -> list[Problem]:
    """What the model of a valid bridge spec rejects (e.g. a beam with no free DOF, a damping
    mode beyond them): :func:`vbi.bridge.registry.model_problems` at their key paths."""
    from vbi.bridge.registry import model_problems

    return [doc.problem(path, message) for path, message in model_problems(spec)]


def check_bridge(spec: BridgeSpec, doc: Document) -> BridgeSpec:
    """``spec`` if its model can be built, else :class:`InputError` (:func:`bridge_problems`)."""
    problems = bridge_problems(spec, doc)
    if problems:
        raise InputError(problems)
    return spec


def checked_bridge_spec(doc: Document) -> BridgeSpec:
    """A bridge document validated by the input layer, then by its model."""
    return check_bridge(bridge_spec_from(doc), doc)


def load_bridge(ref: str, referrer: Document | None = None, at: KeyPath = ()) -> BridgeSpec:
    """:func:`vbi.input.load_bridge` with the checks of the model."""
    return checked_bridge_spec(load_document(ref, "bridge", referrer, at))


def check_bridge_document(doc: Document) -> BridgeSpec:
    """``vbi validate`` for bridge files."""
    return checked_bridge_spec(doc)


# --------------------------------------------------------------------------- vehicles


def vehicle_problems(spec: VehicleSpec, doc: Document) -> list[Problem]:
    """A vehicle (or its towed trailer) that is a mechanism on a rigid road."""
    from vbi.vehicle import build_vehicles

    with np.errstate(all="ignore"):
        vehicles = build_vehicles(spec)
    for vehicle in vehicles:
        if vehicle.n_dofs == 0:
            continue
        matrices = (vehicle.K, vehicle.M, vehicle.C)
        scale = max(float(np.abs(m).max()) for m in matrices)
        # a massless (moving-force) vehicle is a limiting model: zero masses are allowed
        masses = np.abs(np.diag(vehicle.M))
        tiny = float(masses[masses > 0].min()) if (masses > 0).any() else 1.0
        if not (np.isfinite(scale) and scale < 1e150 and tiny > 1e-150):
            return [
                doc.problem(
                    (),
                    f"vehicle '{vehicle.name}': its masses, stiffnesses or dampings give "
                    f"matrices beyond double precision (entries up to {scale:.3g}, down to "
                    f"{tiny:.3g}): check the values and their units (kg, N/m, N s/m, kg m^2)",
                )
            ]
        try:
            vehicle.frequencies_hz()  # what the time step rule computes
        except (np.linalg.LinAlgError, ValueError):
            return [
                doc.problem(
                    (),
                    f"vehicle '{vehicle.name}': its mass matrix is not positive definite in "
                    "double precision (masses or inertias of very different orders, e.g. "
                    f"from {tiny:.3g} to {scale:.3g}): check the values and their units",
                )
            ]
        free = ~np.isin(np.arange(vehicle.n_dofs), vehicle.wheel_dof[vehicle.rigid_contact])
        K = vehicle.K[np.ix_(free, free)]
        if free.any() and np.linalg.eigvalsh(K).min() <= 1e-9 * np.abs(K).max():
            return [
                doc.problem(
                    (),
                    f"vehicle '{vehicle.name}' is a mechanism on a rigid road (its stiffness "
                    "matrix is singular): check the axle and articulation positions",
                )
            ]
    return []


def _towed_document(doc: Document) -> Document | None:
    """The file a ``towed.vehicle`` reference names, if the vehicle has one."""
    towed = doc.data.get("towed") if isinstance(doc.data, Mapping) else None
    if not isinstance(towed, Mapping) or not isinstance(towed.get("vehicle"), str):
        return None
    return load_document(towed["vehicle"], "vehicle", doc, ("towed", "vehicle"))


def check_vehicle(spec: VehicleSpec, doc: Document) -> VehicleSpec:
    """``spec`` if it stands on a rigid road, else :class:`InputError` (a referenced towed
    vehicle is checked in its own file first)."""
    towed = _towed_document(doc)
    if towed is not None and spec.towed is not None:
        problems = vehicle_problems(spec.towed.vehicle, towed)
        if problems:
            raise InputError(problems)
    problems = vehicle_problems(spec, doc)
    if problems:
        raise InputError(problems)
    return spec


def checked_vehicle_spec(doc: Document) -> VehicleSpec:
    """A vehicle document validated by the input layer, then by its model."""
    return check_vehicle(vehicle_spec_from(doc), doc)


def load_vehicle(ref: str, referrer: Document | None = None, at: tuple = ()) -> VehicleSpec:
    """:func:`vbi.input.load_vehicle` with the checks of the model."""
    return checked_vehicle_spec(load_document(ref, "vehicle", referrer, at))


def check_vehicle_document(doc: Document) -> VehicleSpec:
    """``vbi validate`` for vehicle files."""
    return checked_vehicle_spec(doc)


# --------------------------------------------------------------------------- road profiles

#: The range over which ``vbi validate`` builds a profile definition (m): the range that
#: ``vbi profile`` shows it over without ``--length``.
PROFILE_RANGE = (0.0, 100.0)


def check_profile_document(doc: Document):
    """``vbi validate`` for profile definitions: the spec and its files, then the road built
    over :data:`PROFILE_RANGE`, so that what a generator refuses whatever the range (an ISO
    8608 band that needs more samples than ``road_samples``) is found before ``vbi profile``
    or a run. A measured file that does not cover the nominal range is not an error here."""
    from vbi.input.road import check_document
    from vbi.road import RoadExtent, build_road, track_count

    spec = check_document(doc)
    lo, hi = PROFILE_RANGE
    extent = RoadExtent(lo, hi, lo, hi, track_count(spec, doc.base_dir))
    try:
        build_road(spec, extent, base_dir=doc.base_dir)
    except InputError as exc:
        # a generator's own refusal (its source is "<kind> profile") is the file's problem;
        # a measured profile too short for the nominal range is not (a case sets the range)
        own = [p for p in exc.problems if p.source.endswith(" profile")]
        if own:
            raise InputError(doc.problem(p.path, p.message) for p in own) from None
    return spec


# --------------------------------------------------------------------------- cases


def _bridge_resolver(doc: Document, ref: Any) -> BridgeSpec:
    return checked_bridge_spec(bridge_document(doc, ref))


def _vehicle_resolver(doc: Document, i: int, ref: Any) -> tuple[VehicleSpec, str]:
    sub, source = vehicle_document(doc, i, ref)
    return checked_vehicle_spec(sub), source


def case_from_document(
    doc: Document, *, bridge_spec=None, vehicle_spec=None, text: str | None = None
) -> Case:
    """:func:`vbi.case.case_from_document` with the checks of the models: bridge and vehicle
    models (by the default resolvers) and the coupling method and Newmark family named.
    Every problem is reported."""
    solver = solver_problems(doc)
    try:
        case = _case.case_from_document(
            doc,
            bridge_spec=bridge_spec or _bridge_resolver,
            vehicle_spec=vehicle_spec or _vehicle_resolver,
            text=text,
        )
    except InputError as exc:
        raise InputError(tuple(solver) + exc.problems) from None
    if solver:
        raise InputError(solver)
    return case


def load_case(path: str, overrides: Sequence[str] = ()) -> Case:
    """Read, override and validate the case file at ``path``, models' checks included."""
    return case_from_document(read_case_document(path, overrides))


def check_case_document(doc: Document) -> Case:
    """``vbi validate`` for case files: the schema, then everything ``vbi run`` checks before
    it marches (sensors on the bridge, vehicles entering from the approach, the road covering
    every wheel path, ...) — the plan phase of :mod:`vbi.prepare`, without marching or
    computing the contact history."""
    case = case_from_document(doc)
    plan(case)
    return case
