"""Results of a crossing: histories, the static reference, DAF, contact-force extremes.

Conventions: displacements positive up, bending moment positive sagging, contact forces
positive in compression. The dynamic response includes the static part (the vehicles'
weight is on the bridge); the static reference is the bridge's static response to the static
wheel loads at the same positions.

DAF of a response R at a sensor: take the static history's value of largest magnitude, R*_s;
its sign σ says which way the response "counts" (downward deflection, sagging moment at
midspan, hogging over a support). Then ``DAF = max(σ R_dyn) / max(σ R_static)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vbi.quantities import QUANTITIES, static_key

__all__ = [
    "DAF_MIN_STATIC_FRACTION",
    "Envelope",
    "EnvelopeQuantity",
    "LiftOff",
    "Results",
    "SensorResult",
    "WheelInfo",
    "daf",
    "daf_undefined",
    "lift_off_events",
]

#: A DAF is undefined where the static extreme is below this fraction of the largest static
#: response of the same quantity anywhere on the bridge (e.g. a moment at a pinned end).
DAF_MIN_STATIC_FRACTION = 0.01


def daf(dynamic: np.ndarray, static: np.ndarray) -> tuple[float, float, float]:
    """(dynamic extreme, static extreme, DAF) in the sense of the static extreme.

    Returns NaNs when the static response is identically zero (or undefined).
    """
    static = np.asarray(static, float)
    dynamic = np.asarray(dynamic, float)
    if static.size == 0 or not np.any(static) or np.isnan(static).all():
        return float("nan"), float("nan"), float("nan")
    i = int(np.nanargmax(np.abs(static)))
    sigma = 1.0 if static[i] > 0 else -1.0
    s_ext = sigma * float(np.nanmax(sigma * static))
    d_ext = sigma * float(np.nanmax(sigma * dynamic))
    return d_ext, s_ext, d_ext / s_ext


def daf_undefined(static_extreme: float, reference: float | None, unit: str) -> str | None:
    """Why a DAF with this static extreme is undefined (None: it is defined).

    Parameters
    ----------
    static_extreme : float
        The sensor's static extreme.
    reference : float or None
        The largest static magnitude of the quantity on the bridge (None: unknown, only a
        zero static extreme is undefined).
    unit : str
    """
    s = abs(static_extreme)
    if not np.isfinite(s) or s == 0.0:
        return "the static response is zero"
    if reference is not None and np.isfinite(reference) and s < DAF_MIN_STATIC_FRACTION * reference:
        return (
            f"the static extreme {static_extreme:.4g} {unit} is below "
            f"{DAF_MIN_STATIC_FRACTION:.0%} of the largest static response on the bridge "
            f"({reference:.4g} {unit})"
        )
    return None


@dataclass(frozen=True)
class EnvelopeQuantity:
    """Extremes over time of one quantity at every envelope point.

    Attributes
    ----------
    units : str
    dynamic_max, dynamic_min : ndarray (n,) or None
        Of the dynamic response (None when not recorded: study summaries).
    static_max, static_min : ndarray (n,)
        Of the quasi-static response under the static wheel loads (exact statics).
    """

    units: str
    dynamic_max: np.ndarray | None
    dynamic_min: np.ndarray | None
    static_max: np.ndarray
    static_min: np.ndarray

    @property
    def reference(self) -> float:
        """Largest static magnitude along the bridge (the DAF's reference)."""
        if self.static_max.size == 0:
            return float("nan")
        return float(max(np.max(np.abs(self.static_max)), np.max(np.abs(self.static_min))))

    def daf(self) -> np.ndarray:
        """DAF at every point in the sense of its static extreme; NaN where undefined
        (static extreme below :data:`DAF_MIN_STATIC_FRACTION` of :attr:`reference`)."""
        if self.dynamic_max is None:
            return np.full(self.static_max.shape, np.nan)
        up = np.abs(self.static_max) >= np.abs(self.static_min)
        s = np.where(up, self.static_max, self.static_min)
        d = np.where(up, self.dynamic_max, self.dynamic_min)
        ok = np.abs(s) >= max(DAF_MIN_STATIC_FRACTION * self.reference, 1e-300)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(ok, d / np.where(ok, s, 1.0), np.nan)


@dataclass(frozen=True)
class Envelope:
    """Extremes along the bridge (at the export mesh's points, a beam's nodes).

    Attributes
    ----------
    x : ndarray (n,)
        Positions (m).
    quantities : dict of str to EnvelopeQuantity
        ``deflection`` (m, up), ``moment`` (N m, sagging), ``shear`` (N).
    """

    x: np.ndarray
    quantities: dict[str, EnvelopeQuantity]

    def __getitem__(self, key: str) -> EnvelopeQuantity:
        return self.quantities[key]


@dataclass(frozen=True)
class SensorResult:
    """Histories at one sensor (time axis of :attr:`Results.t`).

    The histories are those of :data:`vbi.quantities.COLUMNS`, read as attributes:
    ``deflection``, ``deflection_static`` (m, positive up), ``rotation`` (rad), ``moment``,
    ``moment_static`` (N m, sagging positive), ``shear`` (N), ``acceleration`` (m/s², up).

    Attributes
    ----------
    name : str
    x : float
        Position (m).
    histories : dict of str to ndarray
        Every stored history by key.
    """

    name: str
    x: float
    histories: dict[str, np.ndarray]

    def __getattr__(self, key: str) -> np.ndarray:
        if key.startswith("__") or key == "histories":
            raise AttributeError(key)
        try:
            return self.histories[key]
        except KeyError:
            raise AttributeError(
                f"sensor {self.name!r} has no history {key!r}; it has {sorted(self.histories)}"
            ) from None

    def summary(self, references: dict[str, float] | None = None) -> dict[str, Any]:
        """Extremes and DAF of each quantity (``references``: the largest static magnitude
        of each quantity on the bridge; a DAF below the fraction of it is ``None``)."""
        out: dict[str, Any] = {"x_m": self.x}
        references = references or {}
        for q in QUANTITIES:
            if q.key not in self.histories:
                continue
            if q.summary == "daf" and static_key(q.key) not in self.histories:
                continue  # a format-1 file: no static reference stored
            if q.summary == "daf":
                dynamic, static = self.histories[q.key], self.histories[static_key(q.key)]
                if np.isnan(static).all():
                    continue  # not defined at this sensor (a reaction off a support)
                dyn, st, ratio = daf(dynamic, static)
                u = q.summary_unit
                entry: dict[str, Any] = {
                    f"dynamic_extreme_{u}": dyn,
                    f"static_extreme_{u}": st,
                    "daf": ratio,
                }
                why = daf_undefined(st, references.get(q.key), q.units)
                if why is not None:
                    entry["daf"] = None
                    entry["daf_undefined"] = why
                out[q.key] = entry
            elif q.summary == "max_abs":
                peak = float(np.max(np.abs(self.histories[q.key])))
                out[q.key] = {f"max_abs_{q.summary_unit}": peak}
        return out


@dataclass(frozen=True)
class WheelInfo:
    """Which wheel: vehicle index, axle index (front to rear), side ("left"/"right"/None).

    The indices are 0-based (as in the JSON summaries); what people read is numbered from 1:
    ``label`` (``v1-a2-left``, the wheel's name in files and warnings) and ``name``
    (``vehicle 1, axle 2, left``, in figures).
    """

    vehicle: int
    axle: int
    side: str | None
    static_load: float  # N, compression positive

    @property
    def label(self) -> str:
        side = f"-{self.side}" if self.side else ""
        return f"v{self.vehicle + 1}-a{self.axle + 1}{side}"

    @property
    def name(self) -> str:
        side = f", {self.side}" if self.side else ""
        return f"vehicle {self.vehicle + 1}, axle {self.axle + 1}{side}"


@dataclass(frozen=True)
class LiftOff:
    """A spell during which a wheel's contact force was not compressive.

    With bilateral contact the force turned tensile (the linear model outside its validity);
    with unilateral contact (``airborne``) the wheel flew: its force was exactly zero from its
    take-off ``t_start`` to its last airborne step ``t_end``, and it touched the road again at
    ``landing`` (NaN if still airborne at the end of the run) after ``distance`` along the road.
    """

    wheel: int
    t_start: float  # s
    t_end: float  # s
    on_bridge: bool
    airborne: bool = False
    landing: float = float("nan")  # s
    distance: float = float("nan")  # m

    def describe(self, wheels: tuple[WheelInfo, ...]) -> str:
        where = "on the bridge" if self.on_bridge else "off the bridge"
        if self.airborne:
            land = (
                f"landed at t = {self.landing:.4g} s"
                if np.isfinite(self.landing)
                else "still airborne at the end"
            )
            return (
                f"wheel {wheels[self.wheel].label} airborne {where}: took off at t = "
                f"{self.t_start:.4g} s, {land}, {self.distance:.3g} m in the air"
            )
        return (
            f"wheel {wheels[self.wheel].label} lifted off {where} from t = "
            f"{self.t_start:.4g} s to {self.t_end:.4g} s"
        )


def lift_off_events(
    t: np.ndarray,
    force: np.ndarray,
    on_bridge: np.ndarray,
    x: np.ndarray | None = None,
    airborne: bool = False,
) -> list[LiftOff]:
    """Spells of non-positive contact force per wheel (wheels with NaN forces are skipped).

    With ``airborne`` (unilateral contact: zero force while airborne) each spell also gets
    its landing time and the distance (m) along the wheel positions ``x`` (n_t, n_wheels).
    """
    events = []
    n_t = len(t)
    for i in range(force.shape[1]):
        off = force[:, i] <= 0.0
        if not off.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate([[0], off.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            extra = {}
            if airborne:
                end = b if b < n_t else b - 1
                extra = {
                    "airborne": True,
                    "landing": float(t[b]) if b < n_t else float("nan"),
                    "distance": float(abs(x[end, i] - x[a, i])) if x is not None else float("nan"),
                }
            on = bool(on_bridge[a:b, i].any())
            events.append(LiftOff(i, float(t[a]), float(t[b - 1]), on, **extra))
    return events


@dataclass(frozen=True)
class Results:
    """Everything a crossing produced.

    Attributes
    ----------
    case_name : str
    case_text : str
        The case as YAML (overrides applied).
    coupling : str
    dt : float
        Time step (s).
    t : ndarray (n_t,)
        Times (s).
    sensors : tuple of SensorResult
    wheels : tuple of WheelInfo
    wheel_x : ndarray (n_t, n_wheels)
        Wheel positions (m).
    wheel_on_bridge : ndarray of bool (n_t, n_wheels)
    contact_force : ndarray (n_t, n_wheels)
        N, compression positive.
    road_elevation : ndarray (n_t, n_wheels)
        Road height under each wheel (m).
    mesh_points : ndarray (n_points, 3)
        The bridge's export mesh: point coordinates (m, z up; a beam's nodes at (x, 0, 0)).
    mesh_cells : tuple of (str, ndarray)
        Its cell blocks (meshio cell type, connectivity), e.g. ``(("line", (n - 1, 2)),)``.
    node_deflection : ndarray (n_out, n_points)
        Deflection at the mesh points at the output times (m; every ``output.every`` steps).
    t_out : ndarray (n_out,)
        The output times (s).
    bridge_dofs : ndarray (n_out, nb)
        The bridge's free-DOF history at the output times.
    bridge_dof_names, bridge_dof_units : tuple of str
        Name and unit of each bridge DOF (the model's ``dof_names``, e.g. ``w[3]``, ``m``).
    vehicle_dof_names : tuple of tuple of str
        Per vehicle.
    vehicle_dofs : tuple of ndarray (n_t, 3, n_i)
        Per vehicle: displacements, velocities, accelerations of its DOFs.
    warnings : tuple of str
    lift_off : tuple of LiftOff
    iterations : ndarray or None
        Coupling iterations per step (iterative methods).
    sweeps : int or None
        Whole-history sweeps (``iterative-history``).
    factorizations : int
    wall_s : float
        Wall time of the march (s).
    seeds : dict
        Seeds used (e.g. ``{"road": entropy}``).
    info : dict
        Anything else worth keeping (solver choices, frequencies).
    """

    case_name: str
    case_text: str
    coupling: str
    dt: float
    t: np.ndarray
    sensors: tuple[SensorResult, ...]
    wheels: tuple[WheelInfo, ...]
    wheel_x: np.ndarray
    wheel_on_bridge: np.ndarray
    contact_force: np.ndarray
    road_elevation: np.ndarray
    mesh_points: np.ndarray
    mesh_cells: tuple[tuple[str, np.ndarray], ...]
    node_deflection: np.ndarray
    t_out: np.ndarray
    bridge_dofs: np.ndarray
    vehicle_dof_names: tuple[tuple[str, ...], ...]
    vehicle_dofs: tuple[np.ndarray, ...]
    bridge_dof_names: tuple[str, ...] = ()
    bridge_dof_units: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    lift_off: tuple[LiftOff, ...] = ()
    iterations: np.ndarray | None = None
    sweeps: int | None = None
    factorizations: int = 0
    wall_s: float = 0.0
    seeds: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    envelope: Envelope | None = None

    @property
    def steps(self) -> int:
        return len(self.t) - 1

    @property
    def node_x(self) -> np.ndarray:
        """x of the export mesh's points (m): a beam's node positions."""
        return np.asarray(self.mesh_points)[:, 0]

    def sensor(self, name: str) -> SensorResult:
        for s in self.sensors:
            if s.name == name:
                return s
        raise KeyError(f"no sensor named {name!r}; sensors: {[s.name for s in self.sensors]}")

    def daf_references(self) -> dict[str, float]:
        """Largest static magnitude of each quantity on the bridge: the envelope's, the
        largest over the sensors where the envelope does not have it (reactions, strains)."""
        out: dict[str, float] = {}
        if self.envelope is not None:
            out = {k: v.reference for k, v in self.envelope.quantities.items()}
        for q in QUANTITIES:
            if q.summary != "daf" or q.key in out:
                continue
            peaks = [
                np.nanmax(np.abs(s.histories[static_key(q.key)]))
                for s in self.sensors
                if static_key(q.key) in s.histories
                and not np.isnan(s.histories[static_key(q.key)]).all()
            ]
            if peaks:
                out[q.key] = float(max(peaks))
        return out

    def wheel_summary(self) -> list[dict[str, Any]]:
        """Per wheel: static load and the extremes of its contact force while on the bridge."""
        out = []
        for i, w in enumerate(self.wheels):
            on = self.wheel_on_bridge[:, i]
            f = self.contact_force[on, i]
            out.append(
                {
                    "vehicle": w.vehicle,
                    "axle": w.axle,
                    "side": w.side,
                    "static_n": w.static_load,
                    "min_n": float(f.min()) if f.size else None,
                    "max_n": float(f.max()) if f.size else None,
                }
            )
        return out

    def summary(self) -> dict[str, Any]:
        """The numbers of ``vbi run --json``."""
        iters = None
        if self.iterations is not None and len(self.iterations):
            iters = {"mean": float(np.mean(self.iterations)), "max": int(np.max(self.iterations))}
        references = self.daf_references()
        return {
            "case": self.case_name,
            "coupling": self.coupling,
            "dt_s": self.dt,
            "steps": self.steps,
            "wall_s": self.wall_s,
            "sensors": {s.name: s.summary(references) for s in self.sensors},
            "wheels": self.wheel_summary(),
            "lift_off": bool(self.lift_off),
            "lift_off_events": [
                {
                    "wheel": self.wheels[e.wheel].label,
                    "t_start_s": e.t_start,
                    "t_end_s": e.t_end,
                    "on_bridge": e.on_bridge,
                    "airborne": e.airborne,
                    "take_off_s": e.t_start if e.airborne else None,
                    "landing_s": e.landing if np.isfinite(e.landing) else None,
                    "distance_m": e.distance if np.isfinite(e.distance) else None,
                }
                for e in self.lift_off
            ],
            "warnings": list(self.warnings),
            "iterations": iters,
            "factorizations": self.factorizations,
            "seeds": dict(self.seeds),
        }
