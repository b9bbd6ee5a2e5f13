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

from vbi.bridge.protocol import recovery_of
from vbi.memo import ByModel, read_only
from vbi.quantities import QUANTITIES, SensorQuantity, dof_unit, static_key
from vbi.results import (
    Envelope,
    EnvelopeQuantity,
    Results,
    SensorResult,
    WheelInfo,
    lift_off_events,
)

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
    """The field recoveries of one bridge at one set of points, stacked for products.

    Every quantity is affine in the state and the wheel forces
    (:class:`~vbi.bridge.protocol.FieldRecovery`): one sparse stack acts on the flattened
    state ``[u, u̇, ü]`` of a step (rows of quantity ``key`` at :attr:`rows` ``[key]``), and
    :meth:`load_table` gives the wheel-force part for a run's prescribed wheel positions.

    Parameters
    ----------
    bridge : vbi.bridge.protocol.Bridge
    points : ndarray (n_s, 2)
        Sensor points (m).
    quantities : sequence of SensorQuantity
        Those whose field the bridge offers are recorded.
    """

    def __init__(
        self,
        bridge,
        points: np.ndarray,
        quantities: Sequence[SensorQuantity],
        skip: Sequence[str] = (),
    ):
        offered = getattr(bridge, "quantities", None)
        quantities = tuple(q for q in quantities if offered is None or q.field in offered)
        self.n_sensors = n_s = len(points)
        nb = bridge.ndof
        self.recoveries = {
            q.field: recovery_of(bridge, points, q.field) for q in quantities if q.key not in skip
        }
        #: recorded quantities (NaN histories for the others: ``skip``ped, or defined nowhere
        #: here, such as a reaction without a sensor on a support)
        self.quantities = tuple(
            q
            for q in quantities
            if q.field in self.recoveries and self.recoveries[q.field].defined.any()
        )
        self.absent = tuple(q for q in quantities if q not in self.quantities)
        blocks, self.rows, self.defined = [], {}, {}
        for i, q in enumerate(self.quantities):
            r = self.recoveries[q.field]
            if q.time_derivative == 0:
                parts = [r.displacement, r.velocity, r.acceleration]
            elif r.velocity.nnz or r.acceleration.nnz:
                raise ValueError(f"{q.key}: the field {q.field!r} is not linear in u alone")
            else:
                zero = sp.csr_matrix((n_s, nb))
                parts = (
                    [zero] * q.time_derivative + [r.displacement] + [zero] * (2 - q.time_derivative)
                )
            blocks.append(sp.hstack(parts, format="csr"))
            self.rows[q.key] = slice(i * n_s, (i + 1) * n_s)
            self.defined[q.key] = np.asarray(r.defined, bool)
        #: stacked rows (n_q n_s, 3 ndof) on the flattened state [u, u̇, ü]
        self.stack = sp.vstack(blocks, format="csr") if blocks else sp.csr_matrix((0, 3 * nb))
        self.n_rows = self.stack.shape[0]
        self.static_rows = {
            q.key: self.recoveries[q.field].displacement
            for q in self.quantities
            if q.static is not None
        }

    def load_table(self, wheels: tuple[np.ndarray, np.ndarray, int]) -> LoadTable:
        """The wheel-force coefficients of every quantity for a run's wheels on the deck
        (:func:`wheel_points`: their positions, flat (step, wheel) indices, n_wheels)."""
        points, index, n_w = wheels
        t, w, row, val = [], [], [], []
        for q in self.quantities:
            if q.time_derivative != 0:
                continue
            g = self.recoveries[q.field].loads(points).tocoo()
            if g.nnz == 0:
                continue
            col, r, v = g.col, g.row, g.data
            if np.any(np.diff(col) < 0):  # step order
                order = np.argsort(col, kind="stable")
                col, r, v = col[order], r[order], v[order]
            col = index[col]
            t.append(col // n_w)
            w.append(col % n_w)
            row.append(self.rows[q.key].start + r)
            val.append(v)
        return LoadTable.of(t, w, row, val, self.n_rows)

    def static(
        self, key: str, u_static: np.ndarray, loads: np.ndarray, table: LoadTable, lo: int = 0
    ):
        """Static history (n_t, n_s) of ``key``: its recovery applied to the static DOF
        history ``u_static`` (ndof, n_t; the steps lo, lo + 1, ...) plus the load part of the
        static wheel loads (N, compression +)."""
        out = np.asarray(self.static_rows[key] @ u_static).T.copy()
        out -= table.apply_static(loads, u_static.shape[1], self.rows[key], lo)
        return out


def sensor_operators(bridge, points: np.ndarray, quantities, skip=()) -> SensorOperators:
    """:class:`SensorOperators` of ``bridge`` at ``points``, shared by the runs of a process
    that ask for the same ones (bridge models are immutable; the operators are only read)."""
    points = np.ascontiguousarray(points, float)
    key = (id(bridge), points.tobytes(), points.shape, tuple(map(id, quantities)), tuple(skip))
    hit = _OPERATORS.get(key)
    if hit is None or hit[0] is not bridge or hit[1] != tuple(quantities):
        hit = (bridge, tuple(quantities), SensorOperators(bridge, points, quantities, skip))
        if len(_OPERATORS) >= 32:
            del _OPERATORS[next(iter(_OPERATORS))]
        _OPERATORS[key] = hit
    return hit[2]


#: The sensor operators built last, by bridge model (held), points, quantities and skips.
_OPERATORS: dict = {}


def _read_only_mesh(bridge):
    mesh = bridge.export_mesh()
    read_only(mesh.points, *(c for _, c in mesh.cells))
    if sp.issparse(mesh.deflection):
        d = mesh.deflection
        read_only(*(getattr(d, k) for k in ("data", "indices", "indptr") if hasattr(d, k)))
    return mesh


#: ``bridge.export_mesh()``, once per bridge model of a process (models are immutable; its
#: arrays are read-only and shared by the results of the runs on it).
export_mesh = ByModel(_read_only_mesh)


@dataclass(frozen=True)
class LoadTable:
    """Wheel-force coefficients, one block per quantity, each as triplets in step order:
    ``value[t, row] += val F[t, w]``."""

    blocks: tuple[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], ...]
    n_rows: int

    @classmethod
    def of(cls, t, w, row, val, n_rows: int) -> LoadTable:
        blocks = []
        for tb, wb, rb, vb in zip(t, w, row, val, strict=True):
            if tb.size and np.any(np.diff(tb) < 0):
                order = np.argsort(tb, kind="stable")
                tb, wb, rb, vb = tb[order], wb[order], rb[order], vb[order]
            blocks.append((tb, wb, rb, vb))
        return cls(tuple(blocks), n_rows)

    @property
    def empty(self) -> bool:
        return not self.blocks

    def apply(self, lo: int, k: int, up: np.ndarray) -> np.ndarray:
        """(k, n_rows): the load part at steps lo … lo + m − 1 of upward forces ``up`` (k, n_w)."""
        out = np.zeros(k * self.n_rows)
        for tb, wb, rb, vb in self.blocks:
            a, b = np.searchsorted(tb, [lo, lo + k])
            t = tb[a:b] - lo
            out += np.bincount(
                t * self.n_rows + rb[a:b], weights=vb[a:b] * up[t, wb[a:b]], minlength=out.size
            )
        return out.reshape(k, self.n_rows)

    def apply_many(self, lo: int, k: int, up: np.ndarray) -> np.ndarray:
        """(k, B, n_rows): :meth:`apply` of the upward forces ``up`` (k, B, n_w) of B runs
        that share this table."""
        n_w = up.shape[2]
        rows, cols, vals = [], [], []
        for tb, wb, rb, vb in self.blocks:
            a, b = np.searchsorted(tb, [lo, lo + k])
            t = tb[a:b] - lo
            rows.append(t * self.n_rows + rb[a:b])
            cols.append(t * n_w + wb[a:b])
            vals.append(vb[a:b])
        A = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(k * self.n_rows, k * n_w),
        )  # duplicates add up
        by_step = np.ascontiguousarray(np.swapaxes(up, 1, 2)).reshape(k * n_w, -1)
        out = np.asarray(A @ by_step).reshape(k, self.n_rows, -1)
        return np.swapaxes(out, 1, 2)

    def apply_static(self, loads: np.ndarray, n_t: int, rows: slice, lo: int = 0) -> np.ndarray:
        """(n_t, rows): Σ val P_w of the rows ``rows`` at steps lo … lo + n_t − 1 (P
        compression +: the negated part)."""
        n = rows.stop - rows.start
        out = np.zeros(n_t * n)
        for tb, wb, rb, vb in self.blocks:
            a, b = np.searchsorted(tb, [lo, lo + n_t])
            tb, wb, rb, vb = tb[a:b], wb[a:b], rb[a:b], vb[a:b]
            sel = (rb >= rows.start) & (rb < rows.stop)
            if sel.any():
                flat = (tb[sel] - lo) * n + (rb[sel] - rows.start)
                out += np.bincount(flat, weights=vb[sel] * loads[wb[sel]], minlength=out.size)
        return out.reshape(n_t, n)


#: Steps per block of the sensor products (a whole solo march is taken in blocks).
_BLOCK = 2048
#: Values (steps × rows) per block of the static reference: bounds its working memory.
_STATIC_ENTRIES = 2**18


def wheel_points(contact) -> tuple[np.ndarray, np.ndarray, int]:
    """(x (k,) of the wheels on the deck at every step, their flat step × wheel indices,
    n_wheels) of a contact history."""
    x, on = contact.x, contact.on_bridge
    index = np.flatnonzero(on.ravel())
    return x.ravel()[index], index, x.shape[1]


def _key(prep) -> tuple:
    sensors = tuple((name, tuple(np.atleast_1d(np.asarray(w, float)))) for name, w in prep.sensors)
    return sensors, _skipped(prep)


def _skipped(prep) -> tuple[str, ...]:
    """Per-sensor quantities that no sensor of the run asks for (strain without a fibre)."""
    fibres = _fibres(prep)
    return tuple(q.key for q in QUANTITIES if q.per_sensor == "fibre" and np.isnan(fibres).all())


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

    def __init__(
        self,
        preps: Sequence,
        histories: bool = True,
        quantities=QUANTITIES,
        envelopes: bool | None = None,
    ):
        self.preps = list(preps)
        self.histories = histories
        self.envelopes = histories if envelopes is None else envelopes
        bridge = self.preps[0].bridge
        self.nb = nb = bridge.ndof
        shared: dict[tuple, SensorOperators] = {}
        self.ops = []
        for p in self.preps:
            key = _key(p)
            if key not in shared:
                shared[key] = sensor_operators(bridge, sensor_points(p.sensors), quantities, key[1])
            self.ops.append(shared[key])
        # the envelope along the bridge: every point of the export mesh
        self.env_points = np.asarray(export_mesh(bridge).points)[:, :2]
        self.env_ops = sensor_operators(
            bridge, self.env_points, tuple(q for q in quantities if q.envelope)
        )
        # load tables by wheel geometry: runs that share it (a study's runs at one speed,
        # whose contact histories share their arrays) share their tables and statics
        tables: dict[tuple, tuple[LoadTable, LoadTable]] = {}
        self.tables, self.env_tables = [], []
        for p, ops in zip(self.preps, self.ops, strict=True):
            key = (id(ops), id(p.contact.x))
            if key not in tables:
                w = wheel_points(p.contact)
                tables[key] = ops.load_table(w), self.env_ops.load_table(w)
            self.tables.append(tables[key][0])
            self.env_tables.append(tables[key][1])
        self._static_memo: dict[tuple, tuple] = {}
        self._gathers: dict[tuple, tuple] = {}
        n_env = self.env_ops.n_rows
        self.env_max = [np.full(n_env, -np.inf) for _ in self.preps]
        self.env_min = [np.full(n_env, np.inf) for _ in self.preps]
        self.dyn = [
            np.empty((len(p.contact.t), ops.n_rows))
            for p, ops in zip(self.preps, self.ops, strict=True)
        ]
        self.force = [np.empty((len(p.contact.t), p.system.n_wheels)) for p in self.preps]
        self._lu = None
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
        # each run's steps in this chunk (k <= 0: the run ended before it)
        steps = [min(len(p.contact.t), lo + len(states)) - lo for p in self.preps]
        cohorts: dict[tuple, list[int]] = {}
        for b, k in enumerate(steps):
            if k > 0:
                cohorts.setdefault((id(self.tables[b]), k), []).append(b)
        for (_, k), runs in cohorts.items():
            if len(runs) > 1 and k <= _BLOCK:  # runs sharing their tables: one product
                self._fields_together(runs, lo, states[:k], forces[:k])
                continue
            for b in runs:
                for s0 in range(0, k, _BLOCK):  # blocks bound the copies of a solo march
                    s1 = min(k, s0 + _BLOCK)
                    self._fields(b, lo + s0, states[s0:s1, b], forces[s0:s1, b])
        for b, (p, k) in enumerate(zip(self.preps, steps, strict=True)):
            if k <= 0:
                continue
            n_t = len(p.contact.t)
            whole = lo == 0 and k == n_t  # the whole run at once: keep views, copy nothing
            if whole:
                self.force[b] = forces[:, b]
            else:
                self.force[b][lo : lo + k] = forces[:k, b]
            if self.histories:
                self._keep(b, p, lo, k, states, whole)

    def _fields(self, b: int, lo: int, states: np.ndarray, forces: np.ndarray) -> None:
        """Sensor fields and envelope extremes of run ``b`` at steps lo … lo + m − 1 from its
        states (m, 3, n) and contact forces (m, n_w)."""
        k, nb = len(states), self.nb
        flat = states[:, :, :nb].reshape(k, 3 * nb)
        up = -forces  # upward forces on the deck
        ops = self.ops[b]
        if ops.n_rows:
            values = (ops.stack @ flat.T).T
            table = self.tables[b]
            if not table.empty:
                values += table.apply(lo, k, up)
            self.dyn[b][lo : lo + k] = values
        if self.envelopes and self.env_ops.n_rows:
            env = (self.env_ops.stack @ flat.T).T
            if not self.env_tables[b].empty:
                env += self.env_tables[b].apply(lo, k, up)
            np.maximum(self.env_max[b], env.max(axis=0), out=self.env_max[b])
            np.minimum(self.env_min[b], env.min(axis=0), out=self.env_min[b])

    def _fields_together(
        self, runs: list[int], lo: int, states: np.ndarray, forces: np.ndarray
    ) -> None:
        """:meth:`_fields` of the runs ``runs``, which share operators and load tables, at
        steps lo … lo + k − 1 (states (k, B, 3, n), forces (k, B, n_w)): one product."""
        k, nb, r = len(states), self.nb, len(runs)
        idx = np.asarray(runs)
        every = len(runs) == states.shape[1]
        mine = states if every else states[:, idx]
        up = -(forces if every else forces[:, idx])  # (k, r, n_w) upward forces on the deck
        ops, table = self.ops[runs[0]], self.tables[runs[0]]
        if ops.n_rows:
            # only the state entries the sensor rows read (a few DOFs near each sensor),
            # gathered from the whole state rows, times the rows' dense block
            cols, block = self._gather(ops, states.shape[-1])
            values = (mine.reshape(k * r, -1)[:, cols] @ block).reshape(k, r, ops.n_rows)
            if not table.empty:
                values += table.apply_many(lo, k, up)
            for i, b in enumerate(runs):
                self.dyn[b][lo : lo + k] = values[:, i]
        if self.envelopes and self.env_ops.n_rows:
            flat = mine[:, :, :, :nb].reshape(k * r, 3 * nb)
            env = np.asarray(self.env_ops.stack @ flat.T).T.reshape(k, r, self.env_ops.n_rows)
            env_table = self.env_tables[runs[0]]
            if not env_table.empty:
                env += env_table.apply_many(lo, k, up)
            top, bottom = env.max(axis=0), env.min(axis=0)
            for i, b in enumerate(runs):
                np.maximum(self.env_max[b], top[i], out=self.env_max[b])
                np.minimum(self.env_min[b], bottom[i], out=self.env_min[b])

    def _gather(self, ops: SensorOperators, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(the indices into a state row [q, q̇, q̈] (3n) of the entries ``ops`` reads, the
        dense (entries, rows) block of its stacked rows there), once per operators."""
        key = (id(ops), n)
        if key not in self._gathers:
            stack = ops.stack.tocsc()
            used = np.flatnonzero(np.diff(stack.indptr))  # columns of [u, u̇, ü] (3 nb)
            cols = (used // self.nb) * n + used % self.nb
            self._gathers[key] = (cols, np.ascontiguousarray(stack[:, used].toarray().T))
        return self._gathers[key]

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

    def solo(self, lo: int, states: np.ndarray, forces: np.ndarray) -> None:
        """The sink of a solo march streamed chunk by chunk (``vbi.coupling.march(...,
        on_chunk=reducer.solo)``): states (m, 3, n), forces (m, n_w) of steps lo … lo + m − 1
        of the group's only run."""
        self(lo, states[:, None], forces[:, None])

    # ------------------------------------------------------------------ results

    def _static_dofs(self, b: int, lo: int, hi: int) -> np.ndarray:
        """Static DOFs (ndof, hi − lo) of run ``b`` under its static wheel loads at steps
        lo … hi − 1: K u = Σ N(x_w)ᵀ (−P_w), one factorisation of K per group (nodal-exact
        for a beam)."""
        if self._lu is None:  # the model's solver strategy (dense K⁻¹ or banded) for K
            self._lu = self.preps[0].bridge.effective_solver(self.preps[0].bridge.K)
        p = self.preps[b]
        c = p.contact
        m = hi - lo
        w, dofs = c.w[lo:hi], c.dofs[lo:hi]
        up = -_static_loads(p)[None, :, None] * w  # (m, n_w, width), 0 off the deck
        t = np.broadcast_to(np.arange(m)[:, None, None], dofs.shape)
        flat = (dofs * m + t).ravel()
        f = np.bincount(flat, weights=up.ravel(), minlength=self.nb * m)
        return self._lu.solve(f.reshape(self.nb, m))

    def _statics(self, b: int) -> tuple[dict[str, np.ndarray], dict[str, tuple]]:
        """The static reference of run ``b``, computed in blocks of steps (the static DOF
        history is never held whole): the sensors' static histories (n_t, n_s) by key, and
        the static (max, min) along the bridge (envelope points) by key. Runs with the same
        tables (wheel geometry) and static wheel loads share it (each gets its own copy)."""
        p = self.preps[b]
        loads = _static_loads(p)
        key = (id(self.tables[b]), id(self.ops[b]), id(p.contact.w), loads.tobytes())
        if key not in self._static_memo:
            self._static_memo[key] = self._compute_statics(b, loads)
        sensors, extremes = self._static_memo[key]
        return (
            {k: v.copy() for k, v in sensors.items()},
            {k: (a.copy(), c.copy()) for k, (a, c) in extremes.items()},
        )

    def _compute_statics(self, b: int, loads: np.ndarray):
        p, ops, env = self.preps[b], self.ops[b], self.env_ops
        n_t = len(p.contact.t)
        sensors = {
            q.key: np.empty((n_t, ops.n_sensors)) for q in ops.quantities if q.static is not None
        }
        n_env = env.n_sensors
        extremes = {
            q.key: (np.full(n_env, -np.inf), np.full(n_env, np.inf)) for q in env.quantities
        }
        block = max(16, min(_BLOCK, _STATIC_ENTRIES // max(self.nb, env.n_rows, 1)))
        for lo in range(0, n_t, block):
            hi = min(n_t, lo + block)
            u = self._static_dofs(b, lo, hi)
            for key, out in sensors.items():
                out[lo:hi] = ops.static(key, u, loads, self.tables[b], lo)
            for key, (top, bottom) in extremes.items():
                values = env.static(key, u, loads, self.env_tables[b], lo)
                np.maximum(top, values.max(axis=0), out=top)
                np.minimum(bottom, values.min(axis=0), out=bottom)
        return sensors, extremes

    def _sensors(self, b: int, statics: dict[str, np.ndarray]) -> tuple[SensorResult, ...]:
        p, ops, dyn = self.preps[b], self.ops[b], self.dyn[b]
        histories: dict[str, np.ndarray] = {}
        for q in ops.quantities:
            values = dyn[:, ops.rows[q.key]]
            undefined = ~ops.defined[q.key]
            if undefined.any():
                values = values.copy()
                values[:, undefined] = np.nan
            histories[q.key] = values
            if q.static is not None:
                static = statics[q.key]
                static[:, undefined] = np.nan
                histories[static_key(q.key)] = static
        nan = np.full((len(p.contact.t), ops.n_sensors), np.nan)
        for q in ops.absent:  # not recorded here: NaN, as the table's column demands
            histories[q.key] = nan
            if q.static is not None:
                histories[static_key(q.key)] = nan
        fibre = _fibres(p)
        for q in ops.quantities:
            if q.per_sensor == "fibre":  # strain = −z κ at the sensors that give a fibre z
                for key in (q.key, static_key(q.key)):
                    if key in histories:
                        histories[key] = histories[key] * (-fibre)[None, :]
        return tuple(
            SensorResult(name, _x(where), {k: v[:, j] for k, v in histories.items()})
            for j, (name, where) in enumerate(p.sensors)
        )

    def envelope(self, b: int, statics: dict[str, tuple] | None = None) -> Envelope:
        """Extremes along the bridge (export-mesh points) of run ``b``: dynamic ones when the
        reducer records envelopes, static ones always (exact statics; also the DAF reference;
        ``statics`` the static extremes of :meth:`_statics`, computed when not given)."""
        ops = self.env_ops
        if statics is None:
            statics = self._statics(b)[1]
        out = {}
        for q in ops.quantities:
            rows = ops.rows[q.key]
            dyn_max = dyn_min = None
            if self.envelopes:
                dyn_max, dyn_min = self.env_max[b][rows].copy(), self.env_min[b][rows].copy()
            static_max, static_min = statics[q.key]
            out[q.key] = EnvelopeQuantity(q.units, dyn_max, dyn_min, static_max, static_min)
        return Envelope(self.env_points[:, 0].copy(), out)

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
        mesh = export_mesh(bridge)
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
        statics, static_extremes = self._statics(b)
        sensors, envelope = self._sensors(b, statics), self.envelope(b, static_extremes)
        seeds = {}
        if getattr(p.road, "seed_entropy", None) is not None:
            seeds["road"] = p.road.seed_entropy
        return Results(
            case_name=case.name,
            case_text=case.text,
            coupling=march.method,
            dt=p.dt,
            t=c.t,
            sensors=sensors,
            envelope=envelope,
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
            warnings=_warnings(
                p,
                march,
                events,
                wheels,
                validity_warnings(p, sensors, envelope, force, wheels, vehicle_dofs),
            ),
            lift_off=tuple(events),
            iterations=march.iterations,
            sweeps=march.sweeps,
            factorizations=march.factorizations,
            wall_s=wall,
            seeds=seeds,
            info={
                "newmark": p.newmark.describe(),
                **{f"march_{k}": v for k, v in march.info.items()},
            },
        )


def _x(where) -> float:
    return float(where) if np.ndim(where) == 0 else float(where[0])


def _fibres(p) -> np.ndarray:
    """Fibre distance z (m, up from the neutral axis) of each sensor; NaN where none is given."""
    given = {s.name: getattr(s, "fibre_z", None) for s in (p.case.output.sensors or ())}
    return np.array(
        [np.nan if given.get(name) is None else float(given[name]) for name, _ in p.sensors]
    )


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


#: A deflection beyond this fraction of the bridge's length is far outside the small-deflection
#: linear model (serviceability limits are L/800 to L/250).
MAX_DEFLECTION_FRACTION = 1 / 100
#: A vehicle DOF beyond these (m, rad) is outside the small-rotation linear vehicle model.
MAX_VEHICLE_DISPLACEMENT, MAX_VEHICLE_ROTATION = 0.5, 0.35
#: A contact force beyond this many times its wheel's static load is suspicious.
MAX_FORCE_RATIO = 5.0


def validity_warnings(p, sensors, envelope, force, wheels, vehicle_dofs) -> list[str]:
    """What says that a run is outside the range of its linear models, each with its figure:
    a deflection beyond :data:`MAX_DEFLECTION_FRACTION` of the bridge's length, a vehicle DOF
    beyond :data:`MAX_VEHICLE_DISPLACEMENT` / :data:`MAX_VEHICLE_ROTATION`, a contact force
    beyond :data:`MAX_FORCE_RATIO` times its static load."""
    out = []
    length = float(p.bridge.length)
    peaks = [float(np.max(np.abs(s.histories["deflection"]))) for s in sensors
             if "deflection" in s.histories and s.histories["deflection"].size]  # fmt: skip
    env = None if envelope is None else envelope.quantities.get("deflection")
    if env is not None and env.dynamic_max is not None and env.dynamic_max.size:
        peaks.append(float(max(np.max(np.abs(env.dynamic_max)), np.max(np.abs(env.dynamic_min)))))
    if peaks and max(peaks) > MAX_DEFLECTION_FRACTION * length:
        w = max(peaks)
        out.append(
            f"the bridge deflects {w:.3g} m (L/{length / w:.3g}), beyond L/"
            f"{1 / MAX_DEFLECTION_FRACTION:g}: far outside the small-deflection linear model; "
            "check the section's stiffness and the vehicle's mass"
        )
    for m, history in zip(p.vehicles, vehicle_dofs, strict=True):
        if not np.size(history):
            continue
        for j, name in enumerate(m.dof_names):
            rotation = dof_unit(name) == "rad"
            peak = float(np.max(np.abs(history[:, 0, j])))
            limit = MAX_VEHICLE_ROTATION if rotation else MAX_VEHICLE_DISPLACEMENT
            if peak > limit:
                unit = "rad" if rotation else "m"
                out.append(
                    f"vehicle {m.name} DOF {name} reaches {peak:.3g} {unit} (beyond {limit:g} "
                    f"{unit}): outside the small-rotation linear vehicle model"
                )
                break
    static = np.array([w.static_load for w in wheels], float)
    if force.size and np.any(static > 0):
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.nanmax(np.abs(force), axis=0) / np.where(static > 0, static, np.nan)
        if np.nanmax(ratio) > MAX_FORCE_RATIO:
            i = int(np.nanargmax(ratio))
            out.append(
                f"wheel {wheels[i].label} sees a contact force of {ratio[i]:.3g} times its "
                f"static load (beyond {MAX_FORCE_RATIO:g}): check the road and the tyre"
            )
    return out


def _warnings(p, march: MarchRecord, events, wheels, validity=()) -> tuple[str, ...]:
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
    warnings.extend(validity)
    return tuple(warnings)


def reduce_results(prep, march, method: str | None = None, wall: float = 0.0) -> Results:
    """Results of a solo march held whole (:func:`vbi.pipeline.run_prepared` streams it
    instead): a :class:`Reducer` of one run, fed the whole march.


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
