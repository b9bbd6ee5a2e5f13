"""From marched histories to :class:`~vbi.results.Results`: one reducer for every run.

A :class:`Reducer` serves a group of prepared runs that march together (a lockstep group);
a solo run is a group of one. It takes the histories chunk by chunk as they are marched
(``reducer(lo, states, forces)``, the ``on_chunk`` sink of
:func:`vbi.coupling.lockstep.march_lockstep`), keeps what the results need and drops the rest:

- the sensor histories of :data:`vbi.quantities.QUANTITIES` (the bridge's field operators at
  the sensor points applied to the displacements or accelerations; linear in the DOFs, so one
  stacked product per chunk);
- the contact forces;
- with ``histories=True`` the bridge DOFs at the output times (every ``output.every`` steps)
  and every vehicle DOF.

:meth:`Reducer.results` then adds the static reference (the influence line of each operator
row, ``K⁻¹ opᵀ``, read under every wheel with the contact weights, times the static wheel
loads; a load P in compression acts as −P on the bridge), the wheel table, lift-off spells,
warnings and seeds. Operators and influence lines are built once per group and sensor set.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from vbi.quantities import QUANTITIES, SensorQuantity, static_key
from vbi.results import Results, SensorResult, WheelInfo, lift_off_events

__all__ = ["MarchRecord", "Reducer", "SensorOperators", "reduce_results", "sensor_points"]


@dataclass(frozen=True)
class MarchRecord:
    """What the results keep of a march besides its histories.

    Attributes
    ----------
    method : str
        Coupling method.
    factorizations : int
    iterations : ndarray of int or None
        Coupling iterations per step (per-step iterative methods).
    sweeps : int or None
        Whole-history sweeps (``iterative-history``).
    warnings : tuple of str
        The method's own warnings (non-convergence, ...).
    info : dict
        Recorded in ``Results.info`` as ``march_<key>`` (bridge solver, sweeps, ...).
    """

    method: str
    factorizations: int
    iterations: np.ndarray | None = None
    sweeps: int | None = None
    warnings: tuple[str, ...] = ()
    info: dict = field(default_factory=dict)

    @classmethod
    def of(cls, march) -> MarchRecord:
        """The record of a :class:`~vbi.coupling.march.March`."""
        return cls(
            march.method,
            int(march.factorizations),
            march.iterations,
            march.sweeps,
            tuple(march.warnings),
            dict(march.stats),
        )


def sensor_points(sensors) -> np.ndarray:
    """(n, 2) points (x, y) in m of sensors given as ``(name, x)`` or ``(name, (x, y))``."""
    pts = np.zeros((len(sensors), 2))
    for j, (_, where) in enumerate(sensors):
        pts[j] = (where, 0.0) if np.ndim(where) == 0 else where
    return pts


class SensorOperators:
    """The sensor operators of one bridge and one set of sensors, stacked for products.

    Parameters
    ----------
    bridge : vbi.bridge.protocol.Bridge
    points : ndarray (n_s, 2)
        Sensor points (m).
    quantities : sequence of SensorQuantity
        Those whose field the bridge offers are recorded.
    """

    def __init__(self, bridge, points: np.ndarray, quantities: Sequence[SensorQuantity]):
        offered = getattr(bridge, "quantities", None)
        self.quantities = tuple(q for q in quantities if offered is None or q.field in offered)
        self.n_sensors = n_s = len(points)
        fields = {q.field: bridge.operator(points, q.field) for q in self.quantities}
        #: time derivative -> stacked rows (n_q n_s, ndof), sparse (each row sums its few
        #: non-zeros in the order of the bridge's operator, as a solo product would)
        self.stack: dict[int, sp.csr_matrix] = {}
        #: quantity key -> (time derivative, rows of the stack)
        self.rows: dict[str, tuple[int, slice]] = {}
        for d in sorted({q.time_derivative for q in self.quantities}):
            mine = [q for q in self.quantities if q.time_derivative == d]
            self.stack[d] = sp.vstack([fields[q.field] for q in mine], format="csr")
            for i, q in enumerate(mine):
                self.rows[q.key] = (d, slice(i * n_s, (i + 1) * n_s))
        static = [q for q in self.quantities if q.static is not None]
        self.influence: dict[str, np.ndarray] = {}
        if static:
            lu = spla.splu(bridge.K.tocsc())
            for q in static:  # K⁻¹ opᵀ (ndof, n_s)
                self.influence[q.key] = lu.solve(np.asarray(fields[q.field].T.todense()))


def _key(prep) -> tuple:
    return tuple((name, tuple(np.atleast_1d(np.asarray(w, float)))) for name, w in prep.sensors)


class Reducer:
    """Reduce the marches of a group of prepared runs (a solo run: a group of one).

    Parameters
    ----------
    preps : sequence of vbi.prepare.Prepared
        The runs, in the order of the systems of the march. They share the bridge model.
    histories : bool
        Keep the bridge DOFs at the output times and every vehicle DOF (``vbi run``), or only
        sensors and contact forces (study summaries).
    quantities : sequence of SensorQuantity
        What to record at the sensors (default :data:`vbi.quantities.QUANTITIES`).
    """

    def __init__(self, preps: Sequence, histories: bool = True, quantities=QUANTITIES):
        self.preps = list(preps)
        self.histories = histories
        bridge = self.preps[0].bridge
        self.nb = nb = bridge.ndof
        shared: dict[tuple, SensorOperators] = {}
        self.ops = []
        for p in self.preps:
            key = _key(p)
            if key not in shared:
                shared[key] = SensorOperators(bridge, sensor_points(p.sensors), quantities)
            self.ops.append(shared[key])
        self.dyn = [
            {d: np.empty((len(p.contact.t), s.shape[0])) for d, s in ops.stack.items()}
            for p, ops in zip(self.preps, self.ops, strict=True)
        ]
        self.force = [np.empty((len(p.contact.t), p.system.n_wheels)) for p in self.preps]
        self.bridge_out: list = [None] * len(self.preps)
        self.vehicle: list = [None] * len(self.preps)
        if histories:
            for b, p in enumerate(self.preps):
                n_t, every = len(p.contact.t), p.case.output.every
                self.bridge_out[b] = np.empty((len(range(0, n_t, every)), nb))
                self.vehicle[b] = np.empty((n_t, 3, p.system.n - nb))

    def __call__(self, lo: int, states: np.ndarray, forces: np.ndarray) -> None:
        """Take the time indices lo … lo + m − 1: states (m, B, 3, n), forces (m, B, n_w).

        Rows past a run's own length (padding of a lockstep group) are ignored.
        """
        nb = self.nb
        for b, p in enumerate(self.preps):
            n_t = len(p.contact.t)
            k = min(n_t, lo + len(states)) - lo
            if k <= 0:
                continue
            for d, stack in self.ops[b].stack.items():
                self.dyn[b][d][lo : lo + k] = (stack @ states[:k, b, d, :nb].T).T
            whole = lo == 0 and k == n_t  # the whole run at once: keep views, copy nothing
            if whole:
                self.force[b] = forces[:, b]
            else:
                self.force[b][lo : lo + k] = forces[:k, b]
            if self.histories:
                self._keep(b, p, lo, k, states, whole)

    def _keep(self, b: int, p, lo: int, k: int, states: np.ndarray, whole: bool) -> None:
        nb, every = self.nb, p.case.output.every
        if whole:
            self.bridge_out[b] = states[::every, b, 0, :nb]
            self.vehicle[b] = states[:, b, :, nb:]
            return
        first = -lo % every  # first row of the chunk at an output time
        rows = states[first:k:every, b, 0, :nb]
        start = (lo + first) // every
        self.bridge_out[b][start : start + len(rows)] = rows
        self.vehicle[b][lo : lo + k] = states[:k, b, :, nb:]

    def feed(self, march) -> None:
        """Take a whole solo march (:class:`~vbi.coupling.march.March`) at once."""
        self(0, march.state[:, None], march.contact_force[:, None])

    # ------------------------------------------------------------------ results

    def _sensors(self, b: int) -> tuple[SensorResult, ...]:
        p, ops, dyn = self.preps[b], self.ops[b], self.dyn[b]
        c = p.contact
        loads = _static_loads(p)
        histories: dict[str, np.ndarray] = {}
        for q in ops.quantities:
            d, rows = ops.rows[q.key]
            histories[q.key] = dyn[d][:, rows]
            if q.static is not None:
                lines = np.einsum("twk,twks->tws", c.w, ops.influence[q.key][c.dofs])
                histories[static_key(q.key)] = -np.einsum("tws,w->ts", lines, loads)
        return tuple(
            SensorResult(name, _x(where), {k: v[:, j] for k, v in histories.items()})
            for j, (name, where) in enumerate(p.sensors)
        )

    def results(self, b: int, march: MarchRecord, wall: float) -> Results:
        """Results of run ``b`` of the group.

        Parameters
        ----------
        b : int
        march : MarchRecord
            Method, work counters, warnings and info of the march.
        wall : float
            Wall time of the march (s; a share of it for a lockstep group).
        """
        p = self.preps[b]
        case, c, bridge = p.case, p.contact, p.bridge
        wheels = _wheels(p)
        force = self.force[b]
        unilateral = getattr(case.solver, "contact", "bilateral") == "unilateral"
        events = lift_off_events(c.t, force, c.on_bridge, c.x, airborne=unilateral)
        mesh = bridge.export_mesh()
        nb = self.nb
        if self.histories:
            u_out = self.bridge_out[b]
            t_out = c.t[:: case.output.every]
            deflection = np.asarray((mesh.deflection @ u_out.T).T)
            col, vehicle_dofs = 0, []
            for m in p.vehicles:
                n = m.M.shape[0]
                vehicle_dofs.append(self.vehicle[b][:, :, col : col + n])
                col += n
        else:
            u_out, t_out = np.zeros((0, nb)), np.zeros(0)
            deflection = np.zeros((0, mesh.points.shape[0]))
            vehicle_dofs = [np.zeros((0, 3, m.M.shape[0])) for m in p.vehicles]
        seeds = {}
        if getattr(p.road, "seed_entropy", None) is not None:
            seeds["road"] = p.road.seed_entropy
        return Results(
            case_name=case.name,
            case_text=case.text,
            coupling=march.method,
            dt=p.dt,
            t=c.t,
            sensors=self._sensors(b),
            wheels=wheels,
            wheel_x=c.x,
            wheel_on_bridge=c.on_bridge,
            contact_force=force,
            road_elevation=c.road,
            mesh_points=np.asarray(mesh.points),
            mesh_cells=tuple(mesh.cells),
            node_deflection=deflection,
            t_out=t_out,
            bridge_dofs=u_out,
            vehicle_dof_names=tuple(tuple(m.dof_names) for m in p.vehicles),
            vehicle_dofs=tuple(vehicle_dofs),
            bridge_dof_names=tuple(bridge.dof_names),
            bridge_dof_units=tuple(bridge.dof_units),
            warnings=_warnings(p, march, events, wheels),
            lift_off=tuple(events),
            iterations=march.iterations,
            sweeps=march.sweeps,
            factorizations=march.factorizations,
            wall_s=wall,
            seeds=seeds,
            info={
                "newmark": {"gamma": p.newmark.gamma, "beta": p.newmark.beta},
                **{f"march_{k}": v for k, v in march.info.items()},
            },
        )


def _x(where) -> float:
    return float(where) if np.ndim(where) == 0 else float(where[0])


def _static_loads(p) -> np.ndarray:
    """Static wheel loads (N, compression +) of every wheel of the run, in order."""
    g = p.case.gravity
    return np.concatenate([np.asarray(m.static_wheel_loads(g), float) for m in p.vehicles])


def _wheels(p) -> tuple[WheelInfo, ...]:
    out = []
    for vi, m in enumerate(p.vehicles):
        loads = np.asarray(m.static_wheel_loads(p.case.gravity), float)
        out.extend(
            WheelInfo(vi, int(m.wheel_axle[i]), m.wheel_side[i], float(loads[i]))
            for i in range(m.n_wheels)
        )
    return tuple(out)


def _warnings(p, march: MarchRecord, events, wheels) -> tuple[str, ...]:
    warnings = list(p.warnings)
    if events and events[0].airborne:
        warnings.append(
            f"airborne: {len(events)} spell(s) (unilateral contact: no tension, the wheel "
            f"flies); first: {events[0].describe(wheels)}"
        )
    elif events:
        warnings.append(
            f"lift-off: {len(events)} spell(s); first: {events[0].describe(wheels)}; "
            "the linear contact model is outside its validity while a wheel is off "
            "the road"
        )
    warnings.extend(march.warnings)
    return tuple(warnings)


def reduce_results(prep, march, method: str | None = None, wall: float = 0.0) -> Results:
    """Results of a solo march: a :class:`Reducer` of one run, fed the whole march.

    Parameters
    ----------
    prep : vbi.prepare.Prepared
    march : vbi.coupling.march.March
    method : str, optional
        The coupling method's name (default ``march.method``).
    wall : float
        Wall time of the march (s).
    """
    record = MarchRecord.of(march)
    if method is not None and method != record.method:
        record = dataclasses.replace(record, method=method)
    reducer = Reducer([prep], histories=True)
    reducer.feed(march)
    return reducer.results(0, record, wall)
