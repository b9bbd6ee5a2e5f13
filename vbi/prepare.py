"""``prepare(case) -> Prepared``: every model, grid and check a crossing needs before it marches.

Two phases. :func:`plan` makes all semantic checks of a case, each error at its key path: the
coupling method and Newmark family named, sensors on the bridge, vehicles entering from the
approach and not stopping on the bridge, the road covering every wheel path, the time step
and the history fitting in memory; it builds bridge, vehicles and road. :func:`build` then
computes the contact history and the coupled system. ``vbi validate`` runs the plan only.
Suspicious but legal input becomes a warning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vbi.bridge.protocol import Bridge, OffDeck
from vbi.case import Case
from vbi.config import Document
from vbi.contact import ContactHistory, Motion, contact_history, crossing_end_time
from vbi.coupling import CoupledSystem, assemble_system
from vbi.errors import InputError, Problem
from vbi.integrate import NEWMARK_PRESETS, NEWMARK_SCHEMES, NewmarkCoefficients, NewmarkParameters
from vbi.limits import LIMITS, over_limit
from vbi.timestep import (
    choose_dt,
    coarse_dt_warnings,
    highest_angular_frequency,
    round_down_nice,
    stability_limit,
)

__all__ = [
    "MAX_HISTORY_BYTES",
    "Plan",
    "Prepared",
    "build",
    "history_bytes",
    "plan",
    "prepare",
    "solver_problems",
]

#: Above this speed (m/s, 162 km/h) a road vehicle is suspicious.
SUSPICIOUS_SPEED = 45.0
#: Above this magnitude (m/s²) a braking or accelerating road vehicle is suspicious.
SUSPICIOUS_ACCELERATION = 5.0
#: Default history memory (bytes) above which a run is refused with advice; the limit in force
#: is ``history_bytes`` of :mod:`vbi.limits` (``VBI_MAX_HISTORY_BYTES``).
MAX_HISTORY_BYTES = LIMITS["history_bytes"].default
#: Histories kept per wheel and step besides the DOFs (contact position, elevation, force).
_WHEEL_HISTORIES = 3


def history_bytes(
    n_steps: float,
    n_dof: int,
    n_sensors: int,
    n_wheels: int,
    *,
    n_bridge_dof: int = 0,
    every: int = 1,
    window: int | None = None,
) -> float:
    """Memory (bytes, float64) of the histories a run holds.

    Without ``window`` (a coupling method that holds the whole history): per step (plus the
    initial state) displacement, velocity and acceleration of every DOF, the kept sensor
    outputs (each quantity of :mod:`vbi.quantities` and its quasi-static reference) and the
    wheel histories.

    With ``window`` (a streaming method: the steps it holds at once, :mod:`vbi.coupling.stream`)
    what the results keep: per step the vehicles' DOFs (3 × (n_dof − n_bridge_dof)), the
    sensor outputs and the wheel histories; per output step (every ``every`` steps) the
    bridge's DOFs and nodal deflections (2 × n_bridge_dof); and the window's
    (window + 1) × 3 × n_dof.
    """
    from vbi.quantities import QUANTITIES

    per_sensor = sum(1 + (q.static is not None) for q in QUANTITIES)
    steps = float(n_steps) + 1.0
    outputs = per_sensor * n_sensors + _WHEEL_HISTORIES * n_wheels
    if window is None:
        return steps * (3 * n_dof + outputs) * 8.0
    per_step = 3 * (n_dof - n_bridge_dof) + outputs
    if not math.isfinite(steps):  # a step count past any limit: refused by the caller
        return math.inf
    kept = math.ceil(steps / max(1, int(every)))
    return (steps * per_step + kept * 2 * n_bridge_dof + (window + 1) * 3 * n_dof) * 8.0


def _held_window(case: Case) -> int | None:
    """Steps the case's coupling method holds at once (None: the whole history)."""
    from vbi.coupling import METHODS
    from vbi.coupling.stream import CHUNK

    method = METHODS.get(case.solver.coupling)
    return CHUNK if method is not None and method.streams else None


def _check_history(
    case: Case, t_end: float, dt: float, n_dof, n_sensors, n_wheels, n_bridge_dof
) -> None:
    """Refuse a run whose histories exceed ``history_bytes`` before anything is allocated:
    what the run will hold (its coupling method streaming or not)."""
    steps = t_end / dt
    size = history_bytes(
        steps,
        n_dof,
        n_sensors,
        n_wheels,
        n_bridge_dof=n_bridge_dof,
        every=case.output.every,
        window=_held_window(case),
    )
    too_big = over_limit("history_bytes", size)
    if too_big:
        raise case.document.error(
            ("solver", "dt"),
            f"{steps:.4g} steps of {dt:g} s over {t_end:g} s, {n_dof} DOFs, {n_sensors} "
            f"sensors: {too_big}; use a larger dt, a coarser mesh, fewer sensors or a shorter "
            "crossing (vehicle start closer to the bridge, a faster vehicle, less "
            "free_vibration)",
        )


@dataclass(frozen=True)
class Plan:
    """A checked case with its models and time grid, before any history is computed.

    Attributes
    ----------
    case : Case
    bridge : vbi.bridge.Bridge
        With a node at every sensor.
    vehicles : tuple of vbi.vehicle.VehicleModel
    entry_of_vehicle : tuple of int
    motions : tuple of Motion
    sensors : tuple of (name, x)
    road : vbi.road.Road
        Covering every wheel path from t = 0 to ``t[-1]``.
    newmark : NewmarkParameters
    dt : float
        Time step (s).
    t : ndarray
        The time grid (s), ``n_steps + 1`` points.
    tracks : tuple of ndarray of int
        Per vehicle, the road track under each wheel.
    warnings : tuple of str
    lateral : tuple of ndarray
        Per vehicle, each wheel's lateral position y on the deck (m, positive left): the
        vehicle's centre line (``lane`` or ``y`` of its case entry) plus the wheel's side,
        mirrored for vehicles driving toward −x.
    """

    case: Case
    bridge: Bridge
    vehicles: tuple
    entry_of_vehicle: tuple[int, ...]
    motions: tuple[Motion, ...]
    sensors: tuple[tuple[str, float], ...]
    road: object
    newmark: NewmarkParameters
    dt: float
    t: np.ndarray
    tracks: tuple
    warnings: tuple[str, ...]
    lateral: tuple = ()


@dataclass(frozen=True)
class Prepared:
    """Everything built from a case, ready to march.

    Attributes
    ----------
    case : Case
    bridge : vbi.bridge.protocol.Bridge
        The bridge model (a beam has a node at every sensor).
    vehicles : tuple of vbi.vehicle.VehicleModel
        Towed trailers expanded into vehicles of their own.
    entry_of_vehicle : tuple of int
        For each vehicle, its index in ``case.vehicles``.
    motions : tuple of Motion
    sensors : tuple of (name, x)
    road : vbi.road.Road
    newmark : NewmarkParameters
    dt : float
        Time step (s).
    contact : ContactHistory
    system : CoupledSystem
    warnings : tuple of str
    """

    case: Case
    bridge: Bridge
    vehicles: tuple
    entry_of_vehicle: tuple[int, ...]
    motions: tuple[Motion, ...]
    sensors: tuple[tuple[str, float], ...]
    road: object
    newmark: NewmarkParameters
    dt: float
    contact: ContactHistory
    system: CoupledSystem
    warnings: tuple[str, ...]


def solver_problems(doc: Document) -> list[Problem]:
    """The problems of ``solver.coupling`` and ``solver.newmark`` in a case document: a
    coupling method that is not registered, a Newmark family that is not a preset (other
    mistakes of these keys are the schema's, :class:`vbi.case.SolverSpec`)."""
    from vbi.coupling import METHODS

    solver = doc.data.get("solver") if isinstance(doc.data, dict) else None
    if not isinstance(solver, dict):
        return []
    problems = []
    coupling = solver.get("coupling")
    if isinstance(coupling, str) and coupling not in METHODS:
        problems.append(
            doc.problem(
                ("solver", "coupling"),
                f"unknown coupling '{coupling}'; expected one of: {', '.join(METHODS)}",
            )
        )
    newmark = solver.get("newmark")
    if isinstance(newmark, str) and newmark not in NEWMARK_PRESETS:
        problems.append(
            doc.problem(
                ("solver", "newmark"),
                f"unknown Newmark family '{newmark}'; expected one of: "
                f"{', '.join(NEWMARK_PRESETS)}, or a mapping with gamma and beta (or "
                "scheme: generalized-alpha with rho_inf, or scheme: hht-alpha with alpha)",
            )
        )
    return problems


def _sensor_point(case: Case, j: int) -> tuple[float, float]:
    """(x, y) in m of sensor ``j``: its y, its girder's line (a grillage), or y = 0."""
    s = case.output.sensors[j]
    if s.girder is None:
        return float(s.x), float(s.y or 0.0)
    girders = getattr(case.bridge, "girders", None)
    if not girders:
        raise case.document.error(
            ("output", "sensors", j, "girder"),
            "the bridge has no girders (only a grillage has); give y (m) instead",
        )
    if s.girder > len(girders):
        raise case.document.error(
            ("output", "sensors", j, "girder"),
            f"the bridge has {len(girders)} girders (1..{len(girders)}), got {s.girder}",
        )
    return float(s.x), float(girders[s.girder - 1].y)


def _sensor_points(case: Case) -> list[tuple[float, float]] | None:
    given = case.output.sensors
    return None if given is None else [_sensor_point(case, j) for j in range(len(given))]


def _sensors(case: Case, bridge: Bridge) -> list:
    """The case's sensors (name, x) — (name, (x, y)) off a deck's axis — each on the deck,
    or the bridge model's defaults."""
    if case.output.sensors is None:
        return [
            (name, float(x) if y == 0 else (float(x), float(y)))
            for name, (x, y) in bridge.default_sensors()
        ]
    doc = case.document
    extent = bridge.extent
    given = case.output.sensors
    points = np.array(_sensor_points(case), float).reshape(-1, 2)
    on = bridge.on_deck(points)
    sensors, names = [], set()
    for j, (s, ok) in enumerate(zip(given, on, strict=True)):
        if not ok:
            raise doc.error(
                ("output", "sensors", j, "x"),
                f"must be on the bridge, in [{extent.x_min:g}, {extent.x_max:g}] m, got {s.x:g}",
            )
        y = points[j, 1]
        if s.y is not None and not extent.y_min - 1e-9 <= y <= extent.y_max + 1e-9:
            raise doc.error(
                ("output", "sensors", j, "y"),
                f"must be on the deck, in [{extent.y_min:g}, {extent.y_max:g}] m, got {y:g}",
            )
        if s.name in names:
            raise doc.error(("output", "sensors", j, "name"), f"duplicate sensor name {s.name!r}")
        names.add(s.name)
        sensors.append((s.name, float(s.x) if y == 0 else (float(s.x), float(y))))
    return sensors


def _newmark(case: Case) -> NewmarkParameters:
    nmk = case.solver.newmark
    if isinstance(nmk, str):
        return NEWMARK_PRESETS[nmk]
    given = {k: getattr(nmk, k) for k in ("gamma", "beta", "rho_inf", "alpha")}
    try:
        return NEWMARK_SCHEMES[nmk.scheme](**{k: v for k, v in given.items() if v is not None})
    except ValueError as exc:
        raise case.document.error(("solver", "newmark"), str(exc)) from None


def _check_entry(case: Case, i: int, motion: Motion, last_offset: float, length: float) -> None:
    """Every wheel starts on the approach and the vehicle drives toward the bridge."""
    doc = case.document
    first, last = motion.start, motion.start - motion.direction * last_offset
    where = f"front axle at {first:g} m, last at {last:g} m"
    if motion.direction > 0 and max(first, last) > 0.0:
        if min(first, last) > length:
            raise doc.error(
                ("vehicles", i, "start"),
                f"the vehicle starts beyond the bridge end (x = {length:g} m) "
                "driving away from it (direction +1)",
            )
        raise doc.error(
            ("vehicles", i, "start"),
            f"a wheel is on the bridge at t = 0 ({where}); vehicles enter from the "
            "approach: start <= 0 m for direction +1",
        )
    if motion.direction < 0 and min(first, last) < length:
        if max(first, last) < 0.0:
            raise doc.error(
                ("vehicles", i, "start"),
                "the vehicle starts before the bridge (x < 0) driving away from it (direction -1)",
            )
        raise doc.error(
            ("vehicles", i, "start"),
            f"a wheel is on the bridge at t = 0 ({where}); for direction -1 "
            f"start >= {length:g} m (the bridge length)",
        )


def _check_exit(case: Case, i: int, motion: Motion, last_offset: float, length: float) -> None:
    """The vehicle does not stop before its last axle has left the bridge."""
    distance = (
        length - (motion.start - last_offset)
        if motion.direction > 0
        else motion.start + last_offset
    )
    if not math.isfinite(motion.time_to_travel(distance)):
        raise case.document.error(
            ("vehicles", i, "acceleration"),
            f"the vehicle stops after {motion.stop_time():.3g} s, before "
            "its last axle leaves the bridge",
        )


def _vehicles(case: Case, length: float, warnings: list[str]):
    """Vehicle models (towed trailers expanded), their case entries and motions."""
    from vbi.vehicle import build_vehicles
    from vbi.vehicle.tracks import on_two_tracks

    models, entry_of, motions = [], [], []
    for i, entry in enumerate(case.vehicles):
        for model in build_vehicles(entry.spec):
            if entry.tracks is not None:
                try:
                    model = on_two_tracks(model, entry.tracks)
                except ValueError as exc:
                    raise case.document.error(("vehicles", i, "tracks"), str(exc)) from None
            start = entry.start - entry.direction * float(model.offset)
            motion = Motion(start, entry.speed, entry.direction, entry.acceleration)
            last = _last_offset(model)
            _check_entry(case, i, motion, last, length)
            _check_exit(case, i, motion, last, length)
            models.append(model)
            entry_of.append(i)
            motions.append(motion)
        if entry.speed > SUSPICIOUS_SPEED:
            warnings.append(
                f"vehicles[{i}].speed = {entry.speed:g} m/s "
                f"({entry.speed * 3.6:.0f} km/h): faster than road vehicles drive"
            )
        if abs(entry.acceleration) > SUSPICIOUS_ACCELERATION:
            warnings.append(
                f"vehicles[{i}].acceleration = {entry.acceleration:g} m/s^2: "
                "harsher than road vehicles brake or accelerate"
            )
    return models, entry_of, motions


def _centre_line(case: Case, i: int, bridge: Bridge) -> float:
    """The lateral position (m) of vehicle ``i``'s centre line: its ``y``, its lane's centre
    (the bridge file's ``lanes``; a modal bridge's ``of``), or 0."""
    entry = case.vehicles[i]
    if entry.y is not None:
        return float(entry.y)
    if entry.lane is None:
        return 0.0
    spec = case.bridge  # a deck's lanes, or those of the deck a modal bridge reduces
    lanes = tuple(getattr(spec, "lanes", ()) or getattr(getattr(spec, "of", None), "lanes", ()))
    if entry.lane > len(lanes):
        have = f"defines {len(lanes)} lane(s)" if lanes else "defines no lanes"
        raise case.document.error(
            ("vehicles", i, "lane"),
            f"bridge {bridge.name!r} {have}; give a lane in 1..{len(lanes)} or y (m)"
            if lanes
            else f"bridge {bridge.name!r} {have}; give y (m) instead",
        )
    return float(lanes[entry.lane - 1].centre)


def _lateral(case: Case, bridge: Bridge, models, entry_of, motions) -> tuple:
    """Per vehicle, each wheel's y on the deck (m): centre line + side (mirrored for −x)."""
    out = []
    for model, i, motion in zip(models, entry_of, motions, strict=True):
        side = np.broadcast_to(np.asarray(model.wheel_lateral, float), (model.n_wheels,))
        out.append(_centre_line(case, i, bridge) + motion.direction * side)
    return tuple(out)


def _last_offset(model) -> float:
    return float(np.max(model.wheel_offset)) if len(model.wheel_offset) else 0.0


def _wheel_range(models, motions, t_end: float) -> tuple[float, float]:
    """The smallest and largest x (m) any wheel reaches from t = 0 to t_end (s)."""
    xs = []
    for model, motion in zip(models, motions, strict=True):
        front = motion.front_position(np.array([0.0, t_end]))
        xs.extend(front)
        xs.extend(front - motion.direction * _last_offset(model))
    return min(xs), max(xs)


def _road(case: Case, models, motions, t_end: float, length: float, seed):
    """The road over every wheel path from t = 0 to t_end (with 1 m to spare each side)."""
    from vbi.road import RoadExtent
    from vbi.road.lanes import build_lane_road

    doc = case.document
    lo, hi = _wheel_range(models, motions, t_end)
    n_tracks = 2 if any(m.dimensions == 3 for m in models) else 1
    extent = RoadExtent(lo - 1.0, hi + 1.0, 0.0, length, n_tracks)
    used = {v.road_lane for v in case.vehicles}
    n_lanes = max(used)
    try:
        road = build_lane_road(
            case.road, extent, n_lanes, seed=seed, base_dir=doc.base_dir, lanes=used
        )
    except InputError as exc:  # name the case key too: the road a case asked for
        raise InputError(
            doc.problem(("road",), f"cannot build the road: {p}") for p in exc.problems
        ) from None
    return road


def _rough(case: Case, road) -> bool:
    """Whether the road is not flat on any track (at 2001 points over its range)."""
    used = {v.road_lane for v in case.vehicles}
    probe = np.linspace(road.x_start, road.x_end, 2001)
    per_lane = road.tracks_per_lane or road.n_tracks
    # the tracks of the lanes with wheels first: the others are built only if these are smooth
    tracks = sorted(range(road.n_tracks), key=lambda k: k // per_lane + 1 not in used)
    return any(np.any(road.elevation(probe, k) != 0) for k in tracks)


def _time_step(case: Case, params, bridge, vehicle_hz, max_speed, rough, warnings) -> float:
    """The given Δt (warned about if coarse), or the rule of :mod:`vbi.timestep` (``rough()``:
    whether the road is not flat); refused when the Newmark scheme would be unstable (see
    :func:`vbi.timestep.stability_limit`)."""
    doc = case.document
    if params.gamma < 0.5:
        raise doc.error(
            ("solver", "newmark"),
            f"Newmark gamma = {params.gamma:g} < 0.5 has negative numerical damping: it grows "
            "at any time step; use gamma >= 0.5 (average-acceleration: gamma 0.5, beta 0.25)",
        )
    if case.solver.dt is None:
        dt = choose_dt(vehicle_hz, bridge.modes(3).frequencies_hz, max_speed, rough())
    else:
        dt = case.solver.dt
        warnings.extend(coarse_dt_warnings(dt, vehicle_hz))
    if not params.unconditionally_stable:
        omega_b = highest_angular_frequency(bridge.K, bridge.M)
        limit, what, f_hz = stability_limit(params.gamma, params.beta, omega_b, vehicle_hz)
        if case.solver.dt is None:
            dt = min(dt, round_down_nice(limit))
        elif dt > limit:
            raise doc.error(
                ("solver", "dt"),
                f"{dt:g} s exceeds the stability limit of Newmark (gamma {params.gamma:g}, "
                f"beta {params.beta:g}): {limit:.3g} s, set by {what} ({f_hz:.4g} Hz); use "
                f"dt <= {round_down_nice(limit):g} s, or newmark: average-acceleration "
                "(unconditionally stable)",
            )
    return dt


def _check_solver(case: Case) -> None:
    problems = solver_problems(case.document)
    if problems:
        raise InputError(problems)


def _wheel_x(t: np.ndarray, motions, models) -> np.ndarray:
    """x (m) of every wheel at times ``t``, shape (len(t), n_wheels)."""
    xs = []
    for motion, model in zip(motions, models, strict=True):
        front = motion.front_position(t)[:, None]
        xs.append(front - motion.direction * np.asarray(model.wheel_offset, float)[None, :])
    return np.concatenate(xs, axis=1)


def plan(case: Case, *, seed=None) -> Plan:
    """Check ``case`` and build its bridge, vehicles, road and time grid (no histories).

    Parameters
    ----------
    case : Case
    seed : int or numpy.random.SeedSequence, optional
        Overrides the road's seed (batch studies pass child seeds).

    Raises
    ------
    InputError
        Every check of the case, at its key path.
    """
    from vbi.bridge.registry import build_bridge
    from vbi.road.lanes import lane_track

    _check_solver(case)
    doc = case.document
    warnings: list[str] = []
    bridge = build_bridge(case.bridge, _sensor_points(case))
    sensors = _sensors(case, bridge)
    length = bridge.length
    models, entry_of, motions = _vehicles(case, length, warnings)
    t_end = crossing_end_time(motions, [_last_offset(m) for m in models], length)
    t_end += case.solver.free_vibration
    n_dof = bridge.ndof + sum(m.M.shape[0] for m in models)
    n_wheels = sum(len(m.wheel_offset) for m in models)
    if case.solver.dt is not None:  # before the road is built
        _check_history(case, t_end, case.solver.dt, n_dof, len(sensors), n_wheels, bridge.ndof)
    road = _road(case, models, motions, t_end, length, seed)
    vehicle_hz = np.concatenate([np.asarray(m.frequencies_hz(), float) for m in models])
    max_speed = max(float(np.abs(mo.velocity(np.array([0.0, t_end]))).max()) for mo in motions)
    params = _newmark(case)
    rough = lambda: _rough(case, road)  # noqa: E731 (only a rule-chosen dt needs it)
    dt = _time_step(case, params, bridge, vehicle_hz, max_speed, rough, warnings)
    _check_history(case, t_end, dt, n_dof, len(sensors), n_wheels, bridge.ndof)
    n_steps = max(1, math.ceil(t_end / dt - 1e-9))
    t = np.arange(n_steps + 1) * dt
    lo, hi = _wheel_range(models, motions, t[-1])
    if lo < road.x_start or hi > road.x_end:  # the last step passes t_end by up to dt
        road = _road(case, models, motions, t[-1], length, seed)
    # a 2D vehicle and every left wheel run on track 0 of its road lane, right wheels on 1
    per_lane = road.tracks_per_lane or road.n_tracks
    tracks = [
        lane_track(
            case.vehicles[i].road_lane,
            np.minimum([0 if s in (None, "left") else 1 for s in m.wheel_side], per_lane - 1),
            per_lane,
        )
        for m, i in zip(models, entry_of, strict=True)
    ]
    x = _wheel_x(t, motions, models)
    try:  # the check the road makes when the contact history evaluates it
        road.elevation(np.array([x.min(), x.max()]), 0)
    except ValueError as exc:
        raise doc.error(("road",), f"the road does not cover every wheel path: {exc}") from None
    return Plan(
        case,
        bridge,
        tuple(models),
        tuple(entry_of),
        tuple(motions),
        tuple(sensors),
        road,
        params,
        dt,
        t,
        tuple(tracks),
        tuple(warnings),
        _lateral(case, bridge, models, entry_of, motions),
    )


def build(plan: Plan) -> Prepared:
    """The contact history and coupled system of a checked :class:`Plan`."""
    case, bridge, road = plan.case, plan.bridge, plan.road
    doc = case.document
    t, motions, models, tracks = plan.t, plan.motions, plan.vehicles, plan.tracks
    try:
        contact = contact_history(
            t,
            motions,
            [m.wheel_offset for m in models],
            tracks,
            bridge,
            road,
            list(plan.lateral)
            or [np.broadcast_to(np.asarray(m.wheel_lateral, float), (m.n_wheels,)) for m in models],
        )
    except OffDeck as exc:  # a wheel path leaves a surface deck's mesh
        raise doc.error(("bridge",), f"a wheel path leaves the deck: {exc}") from None
    except ValueError as exc:
        raise doc.error(("road",), f"the road does not cover every wheel path: {exc}") from None
    system = assemble_system(
        bridge, models, contact, NewmarkCoefficients.of(plan.newmark, plan.dt), case.gravity
    )
    return Prepared(
        case,
        bridge,
        tuple(models),
        plan.entry_of_vehicle,
        tuple(motions),
        plan.sensors,
        road,
        plan.newmark,
        plan.dt,
        contact,
        system,
        plan.warnings,
    )


def prepare(case: Case, *, seed=None) -> Prepared:
    """Build bridge, vehicles, road, wheel histories and the coupled system of ``case``.

    Parameters
    ----------
    case : Case
    seed : int or numpy.random.SeedSequence, optional
        Overrides the road's seed (batch studies pass child seeds).
    """
    return build(plan(case, seed=seed))
