"""Lockstep marching: many Lagrange-coupled runs that share bridge, vehicles and time step.

A DAF study repeats one crossing with other speeds and other road realisations. Such runs
share every constant block of :class:`~vbi.coupling.system.CoupledSystem` (bridge and vehicle
matrices, tyres, Newmark constants); only the contact history differs. This module marches B
of them together: every array gains a leading run axis, the bridge's K̂⁻¹ is computed once,
and each step is a fixed number of numpy calls whatever B is, so that the cost per run and
step is arithmetic, not Python overhead.

The algebra is that of the ``lagrange`` method (:mod:`vbi.coupling.lagrange`, dense bridge
solver; its constant operators come from :func:`vbi.coupling.effective.lagrange_operators`):
per step and run, ``q̄ = R [q, q̇, q̈] + c``, the wheels' rows ``Yᵀ = N K̂⁻¹`` by gathering rows of
K̂⁻¹ (symmetric), the small system ``(diag(1/D) + b K̂⁻¹ Bᵀ) λ = b q̄ + e + ρ B h`` solved for all
runs by one batched LAPACK call, then the back-substitution. Runs of different duration are
padded to the longest (wheels off the bridge, the road frozen at its last value) and each
run's histories are cut to its own length; the padded steps never influence a run's own
steps, so every run equals its solo march to round-off.

Unilateral contact keeps an active set per run: a step in which a run has a wheel in tension
or airborne re-solves that run's small system alone
(:func:`~vbi.coupling.unilateral.active_set_solve`, from the same batched inverse).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence

import numpy as np

from vbi import jit
from vbi.bridge import solvers
from vbi.bridge.solvers import DenseBridgeSolver
from vbi.coupling.divergence import FORCE_BOUND, first_divergence, force_scale
from vbi.coupling.effective import effective_matrices, lagrange_operators
from vbi.coupling.errors import MarchFailed
from vbi.coupling.initial import initial_state
from vbi.coupling.lockstep_roads import RoadGroup, shares_geometry
from vbi.coupling.march import March
from vbi.coupling.method import Work
from vbi.coupling.system import CoupledSystem
from vbi.coupling.unilateral import active_set_solve

__all__ = [
    "CHUNK",
    "Work",
    "can_lockstep",
    "march_lockstep",
    "shape_fingerprint",
    "system_fingerprint",
]


#: Steps whose contact data are stacked at a time (bounds the working memory).
CHUNK = 64

#: Bound of the entries of a chunk's state buffer (steps × runs × 3n) of a shared-geometry
#: group, whose groups are large.
_CHUNK_ENTRIES = 2**22

#: Steps a chunk of the compiled step (:mod:`vbi.coupling.lockstep_kernel`) at least holds,
#: within :data:`_CHUNK_ENTRIES`.
_COMPILED_CHUNK = 256

#: Contraction order of b K̂⁻¹ Bᵀ: the K̂⁻¹ entries with N first, then with b.
_PATH = ["einsum_path", (0, 1), (0, 1)]

#: ``on_chunk(lo, states, forces)``: states (m, B, 3, n) and contact forces (m, B, n_wheels)
#: of the time indices lo … lo + m − 1 (rows past a run's own length are padding).
ChunkSink = Callable[[int, np.ndarray, np.ndarray], None]


def _bridge_digest(system: CoupledSystem):
    """A running digest of the time step, the Newmark scheme, the bridge's solver strategy
    and its matrices (what every run of a lockstep group shares)."""
    h = hashlib.blake2b(digest_size=16)
    nm = system.newmark
    h.update(np.array([nm.dt, nm.gamma, nm.beta], float).tobytes())
    if nm.blended:  # (plain Newmark keeps its digests)
        h.update(np.array([nm.alpha_m, nm.alpha_f], float).tobytes())
    solver = system.effective_solver  # the model's strategy: one kind of bridge per group
    h.update(getattr(solver, "__qualname__", type(solver).__qualname__).encode())
    for m in (system.Mb, system.Cb, system.Kb):
        m = m.tocsc()
        m.sort_indices()
        for part in (m.indptr, m.indices, m.data):
            h.update(np.ascontiguousarray(part).tobytes())
        h.update(b"|")
    return h


def system_fingerprint(system: CoupledSystem) -> str:
    """A digest of everything but the contact history: equal digests can march in lockstep
    with one set of vehicle blocks."""
    h = _bridge_digest(system)
    for a in (
        system.Mv,
        system.Cv,
        system.Kv,
        system.G,
        system.kt,
        system.ct,
        system.kind,
        system.fixed_load,
        system.gravity,
    ):
        h.update(str(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def shape_fingerprint(system: CoupledSystem) -> str:
    """A digest of the bridge, the time step and the shapes of the vehicle blocks: systems
    with equal digests march in lockstep, each with its own vehicles (traffic events of the
    same classes of truck) if their :func:`system_fingerprint` differ."""
    h = _bridge_digest(system)
    h.update(str((system.nv, system.n_wheels, system.contact.width)).encode())
    h.update(np.ascontiguousarray(system.kind).tobytes())
    return h.hexdigest()


def can_lockstep(system: CoupledSystem) -> bool:
    """Whether ``system`` suits lockstep marching (a dense bridge solver, at least one wheel)."""
    return system.nb <= solvers.DENSE_LIMIT and system.n_wheels > 0


class _Shared:
    """The constant operators of the Lagrange step (:func:`lagrange_operators`), laid out for
    products over many runs at once: the bridge's shared, the vehicles' shared too when every
    run has the same vehicles, else one block per run (a leading run axis)."""

    def __init__(self, systems: Sequence[CoupledSystem], per_run: bool):
        system = systems[0]
        nm = system.newmark
        nb, n = system.nb, system.n
        eff = effective_matrices(system)
        self.work = Work()
        solver = DenseBridgeSolver(eff.Khat_b)
        ops = lagrange_operators(system, solver, work=self.work, effective=eff)
        self.work.factorizations += solver.factorizations
        self.work.solves += solver.solves
        self.inverse = ops.solver.inverse
        self.P_b = eff.P_b  # the bridge's predictor blocks (the compiled step's g = P x)
        self.RbT = np.ascontiguousarray(ops.R[:nb].T)  # (3n, nb); zero vehicle rows
        vcols = np.concatenate([np.arange(j * n + nb, (j + 1) * n) for j in range(3)])
        self.HG = ops.HG
        self.coef = np.array([nm.a1, nm.a0])[:, None]
        self.any_force = bool(ops.force.any())
        self.keep = ops.keep[:, 0]
        self.eye_force = ops.eye_force
        self.blend = ops.blend
        # the vehicles: once per distinct set (a study: one; traffic events: one per event)
        self.per_run = per_run
        own = _VehicleOps(ops.R[nb:, vcols], ops.const[nb:], ops)
        if not self.per_run:
            vehicles = [own]
        else:
            vehicles = [own] + [_VehicleOps.of(s, self.work) for s in systems[1:]]
        stack = (lambda a: a[0][None]) if not self.per_run else np.stack
        self.RvT = stack([v.RvT for v in vehicles])  # (B | 1, 3nv, nv + n_w)
        self.const_v = stack([v.const_v for v in vehicles])  # (B | 1, nv + n_w)
        self.ZgT = stack([v.ZgT for v in vehicles])  # (B | 1, n_w, nv)
        self.priorT = stack([v.priorT for v in vehicles])  # (B | 1, n_w, nv + n_w)
        self.s_const = stack([v.s_const for v in vehicles])  # (B | 1, n_w, n_w)
        self.rho = stack([v.rho for v in vehicles])  # (B | 1, n_w)
        self.load_force = stack([v.load_force for v in vehicles])  # (B | 1, n_w)
        self.factorizations = self.work.factorizations

    def rho_of(self, b: int) -> np.ndarray:
        """ρ (n_w,) of run ``b``."""
        return self.rho[b if self.per_run else 0]


class _VehicleOps:
    """The vehicles' part of :func:`lagrange_operators` for one run: the vehicle rows
    ``R_v`` (nv + n_w, 3nv) on the vehicle columns and their constant part."""

    def __init__(self, Rv: np.ndarray, const_v: np.ndarray, ops):
        self.RvT = np.ascontiguousarray(Rv.T)
        self.const_v = np.asarray(const_v)
        self.ZgT = np.ascontiguousarray(ops.Zg.T)
        self.priorT = np.ascontiguousarray(ops.prior.T)
        self.s_const = ops.s_const
        self.rho = ops.rho
        self.load_force = ops.load_force

    @classmethod
    def of(cls, system: CoupledSystem, work: Work) -> _VehicleOps:
        """Those of ``system``; without a held bridge inverse, :func:`lagrange_operators`
        builds the vehicle columns only (the bridge's are the group's)."""
        ops = lagrange_operators(system, _NoInverse(), work=work)
        nb = system.nb
        return cls(ops.R[nb:], ops.const[nb:], ops)


class _NoInverse:
    """A bridge solver that holds no inverse (see :meth:`_VehicleOps.of`)."""

    predicts_by_inverse = False
    factorizations = 0


def _check_shared(systems: Sequence[CoupledSystem]) -> None:
    if not systems:
        raise ValueError("march_lockstep needs at least one system")
    first = shape_fingerprint(systems[0])
    for i, s in enumerate(systems[1:], start=1):
        if shape_fingerprint(s) != first:
            raise ValueError(
                f"system {i} differs from system 0 in its bridge, time step or the shapes of "
                "its vehicles (DOFs, wheels, contact kinds); it cannot march in lockstep"
            )
    if not can_lockstep(systems[0]):
        raise ValueError(
            f"lockstep marching needs a dense bridge solver (<= {solvers.DENSE_LIMIT} DOFs) and at "
            f"least one wheel; got {systems[0].nb} DOFs, {systems[0].n_wheels} wheels"
        )


def _gather(systems, roads, lo: int, hi: int):
    """Contact data of steps [lo, hi) for every run, padded past each run's end (wheels off
    the bridge, the road frozen at its last value): DOFs, weights w and rows b (m, B, n_w,
    width), road terms e (m, B, n_w)."""
    m, B = hi - lo, len(systems)
    n_w = systems[0].n_wheels
    width = systems[0].contact.width
    dofs = np.zeros((m, B, n_w, width), dtype=np.intp)
    w = np.zeros((m, B, n_w, width))
    bw = np.zeros((m, B, n_w, width))
    e = np.empty((m, B, n_w))
    for b, (s, (road, b_rows)) in enumerate(zip(systems, roads, strict=True)):
        c = s.contact
        top = min(hi, len(c.t))
        k = max(0, top - lo)
        if k:
            dofs[:k, b] = c.dofs[lo:top]
            w[:k, b] = c.w[lo:top]
            bw[:k, b] = b_rows[lo:top]
            e[:k, b] = road[lo:top]
        e[k:, b] = road[-1]
    return dofs, w, bw, e


def _stack(systems, roads, lo: int, hi: int, sh: _Shared):
    """:func:`_gather`'s contact data and what follows from it alone: flat gather/scatter
    indices and the inverse of the small system."""
    B = len(systems)
    n_w, nb, n = systems[0].n_wheels, systems[0].nb, systems[0].n
    width = systems[0].contact.width
    rho = sh.rho
    dofs, w, bw, e = _gather(systems, roads, lo, hi)
    m = dofs.shape[0]
    ar = np.arange(nb)
    if width == nb and ((dofs == ar) | ((w == 0.0) & (bw == 0.0))).all():
        # rows over every DOF (a modal bridge; zero weights elsewhere): b K̂⁻¹ Bᵀ is two
        # products with K̂⁻¹, no gather
        S = np.matmul(bw, np.swapaxes(w @ sh.inverse, -1, -2))
    else:
        # b K̂⁻¹ Bᵀ from the (width n_w)² entries of K̂⁻¹ (symmetric) at the wheels' DOFs
        flat = dofs.reshape(m, B, width * n_w)
        a = sh.inverse.take((flat * nb)[..., :, None] + flat[..., None, :])
        a = a.reshape(m, B, n_w, width, n_w, width)
        S = np.einsum("mbij,mbijlk,mblk->mbil", bw, a, w, optimize=_PATH)
    S += sh.s_const  # (B | 1, n_w, n_w)
    if sh.any_force:
        S = S * sh.keep[:, None] + sh.eye_force
    run = np.arange(B)[None, :, None, None]
    return (
        dofs + run * (n + n_w),  # into x (B, n + n_w), flattened
        dofs + run * n,  # into the known part h (B, n) of q̇₁, flattened
        dofs + run * nb,  # into the nodal loads (B, nb), flattened
        w,
        bw,
        rho[None, :, :, None] * w,  # (ρ (B | 1, n_w) per run)
        e,
        np.linalg.inv(S),
    )


def _road_term(system: CoupledSystem, lo: int, hi: int) -> np.ndarray:
    """:meth:`CoupledSystem.road_term` for time indices [lo, hi) only."""
    c = system.contact
    kind = system.kind
    kt = np.where(kind == system.TYRE, system.kt, 0.0)
    ct = np.where(kind == system.TYRE, system.ct, 0.0)
    d = system.tyre_dynamic_stiffness()
    road, rate = c.road[lo:hi], c.road_rate[lo:hi]
    with np.errstate(invalid="ignore", divide="ignore"):
        e = (kt * road + ct * rate) / np.where(d > 0, d, 1.0)
    return np.where(kind == system.RIGID, road, np.where(kind == system.TYRE, e, 0.0))


def march_lockstep(
    systems: Sequence[CoupledSystem],
    *,
    on_chunk: ChunkSink | None = None,
    chunk: int = CHUNK,
    unilateral: bool | Sequence[bool] = True,
) -> list[March] | Work:
    """March B systems that share their constant blocks, in lockstep.

    Parameters
    ----------
    systems : sequence of CoupledSystem
        Equal :func:`shape_fingerprint`; vehicles (:func:`system_fingerprint`), contact
        histories and lengths may differ.
    on_chunk : callable, optional
        ``on_chunk(lo, states, forces)`` receives the histories chunk by chunk (states
        (m, B, 3, n) of q, q̇, q̈; contact forces (m, B, n_wheels) in N, compression
        positive) so that the caller can reduce them without keeping them; rows past a
        run's own length are padding. With it, only the work counters are returned.
    chunk : int
        Steps per chunk.
    unilateral : bool or sequence of bool
        Unilateral contact (no tension; ``solver.contact: unilateral``) for every run, or
        per run.

    Returns
    -------
    list of March or Work
        Without ``on_chunk``: one :class:`March` per system, cut to its own length, equal to
        the ``lagrange`` march of that system to round-off. With it: the :class:`Work`
        (factorisations, solves) of the whole group.

    Raises
    ------
    ValueError
        If the systems do not share their constant blocks or need the banded solver.
    numpy.linalg.LinAlgError
        If a contact system is singular (march the runs alone to find which).
    MarchFailed
        If a run diverged (checked chunk by chunk; march the runs alone for their messages).
    """
    _check_shared(systems)
    s0 = systems[0]
    B = len(systems)
    n, n_w = s0.n, s0.n_wheels
    lengths = [len(s.contact.t) for s in systems]
    T = max(lengths)
    cur = np.empty((B, 3, n))
    lam = np.empty((B, n_w))
    uni = np.broadcast_to(np.asarray(unilateral, dtype=bool), (B,)).copy()
    uni &= bool((s0.kind != CoupledSystem.FORCE).any())
    for b, s in enumerate(systems):
        q0, qd0, qdd0, lam0 = initial_state(s, bool(uni[b]))
        cur[b, 0], cur[b, 1], cur[b, 2], lam[b] = q0, qd0, qdd0, lam0
    same = len({system_fingerprint(s) for s in systems}) == 1  # one set of vehicles
    if B > 1 and same and shares_geometry(systems):
        path = _RoadsPath(systems, uni)
        chunk = max(16, min(chunk, _CHUNK_ENTRIES // (B * 3 * n)))
    else:
        path = _GeneralPath(systems, uni, per_run=not same)
    if path.kernel is not None:  # compiled: longer chunks spread the per-chunk work
        chunk = max(16, min(max(chunk, _COMPILED_CHUNK), _CHUNK_ENTRIES // (B * 3 * n)))
    keep = None
    if on_chunk is None:
        keep = [np.empty((t, 3, n)) for t in lengths], [np.empty((t, n_w)) for t in lengths]
    buf_q = np.empty((min(chunk, T), B, 3, n))
    buf_f = np.empty((min(chunk, T), B, n_w))
    scales = [force_scale(lam[b]) for b in range(B)]
    for lo in range(0, T, chunk):
        hi = min(T, lo + chunk)
        with np.errstate(over="ignore", invalid="ignore"):  # a divergence is reported below
            path.march(cur, lam, lo, hi, buf_q, buf_f)
        _check_chunk(systems, lengths, scales, lo, hi, buf_q, buf_f)
        if on_chunk is not None:
            on_chunk(lo, buf_q[: hi - lo], buf_f[: hi - lo])
        else:
            for b, t in enumerate(lengths):
                if t > lo:
                    top = min(hi, t)
                    keep[0][b][lo:top] = buf_q[: top - lo, b]
                    keep[1][b][lo:top] = buf_f[: top - lo, b]
    work = path.work
    if keep is None:
        return Work(work.factorizations, work.solves)
    stats = {"bridge_solver": "dense", "lockstep": B}
    return [
        March(
            "lagrange",
            s.contact.t,
            q,
            f,
            factorizations=path.factorizations,
            stats=dict(stats, contact="unilateral" if u else "bilateral"),
            solves=work.solves,
        )
        for s, q, f, u in zip(systems, keep[0], keep[1], uni, strict=True)
    ]


class _GeneralPath:
    """Runs with their own wheel geometries: contact data stacked per run and chunk."""

    def __init__(self, systems, uni, per_run: bool):
        self.systems = systems
        self.sh = sh = _Shared(systems, per_run)
        s0 = systems[0]
        self.work, self.factorizations = sh.work, sh.factorizations
        self.step = _stepper(
            sh, len(systems), s0.nb, s0.n, s0.n_wheels, uni, s0.kind != CoupledSystem.FORCE
        )
        # per run, once: road term e (n_t, n_w) and the rows b = N + ρ ẋ N' (n_t, n_w, width)
        self.roads = [
            (
                s.road_term(),
                s.contact.w + (sh.rho_of(b) * s.contact.velocity)[:, :, None] * s.contact.dw,
            )
            for b, s in enumerate(systems)
        ]

        # compiled where numba is installed (a batch process: loading it pays), Newmark only
        self.kernel = None
        if jit.enabled() and not sh.blend and sh.inverse is not None:
            self.kernel = _Compiled(
                s0, len(systems), sh.P_b, sh.inverse, (sh.RvT, sh.const_v, sh.ZgT, sh.load_force),
                sh.s_const, sh.keep if sh.any_force else None, sh.eye_force, sh.HG,
                float(sh.coef[0, 0]), float(sh.coef[1, 0]), uni,
            )  # fmt: skip

    def march(self, cur, lam, lo, hi, buf_q, buf_f) -> None:
        if self.kernel is not None:
            return self._compiled(cur, lam, lo, hi, buf_q, buf_f)
        sh, step = self.sh, self.step
        data = _stack(self.systems, self.roads, lo, hi, sh)
        for k in range(lo, hi):
            j = k - lo
            if k > 0 or sh.blend:  # (generalised-α: step 0 only records its loads)
                step(cur, lam, *(a[j] for a in data), advance=k > 0)
            buf_q[j] = cur
            buf_f[j] = lam

    def _compiled(self, cur, lam, lo, hi, buf_q, buf_f) -> None:
        dofs, w, bw, e = _gather(self.systems, self.roads, lo, hi)
        self.kernel.march(cur, lam, lo, buf_q, buf_f, dofs, w, bw, self.sh.rho, e)


class _RoadsPath:
    """Runs with one wheel geometry (:mod:`vbi.coupling.lockstep_roads`)."""

    def __init__(self, systems, uni):
        self.group = g = RoadGroup(systems, uni)
        self.work, self.factorizations = g.work, g.factorizations
        self.roads = [s.road_term() for s in systems]
        # compiled where numba is installed, Newmark (the shared geometry as one run's contact
        # data; a modal bridge's K̂⁻¹ = diag(1/K̂_ii) as a matrix: its products are small)
        self.kernel = None
        if jit.enabled() and not g.blend:
            inverse = g.inverse if g.inverse is not None else np.diag(g.kinv)
            self.kernel = _Compiled(
                systems[0], g.B, g.P_b, inverse,
                tuple(a[None] for a in (g.RvT, g.const_v, g.ZgT, g.load_force)),
                g.s_const[None], g.keep if g.any_force else None, g.eye_force, g.h, g.a1, g.a0,
                uni,
            )  # fmt: skip

    def march(self, cur, lam, lo, hi, buf_q, buf_f) -> None:
        if self.kernel is not None:
            return self._compiled(cur, lam, lo, hi, buf_q, buf_f)
        g = self.group
        rows = g.rows(lo, hi)
        e = np.stack([r[lo:hi] for r in self.roads], axis=1)  # (m, B, n_w), equal lengths
        step = g.step
        prev = cur  # each step reads the row before it and writes its own row of the buffer
        for k in range(lo, hi):
            j = k - lo
            if k > 0:
                step(prev, lam, *(a[j] for a in rows), e[j], out=buf_q[j])
            else:
                if g.blend:  # generalised-α: step 0 only records its loads
                    g.start(lam, rows[2][0])
                buf_q[j] = cur
            prev = buf_q[j]
            buf_f[j] = lam
        cur[:] = prev  # the state the next chunk starts from

    def _compiled(self, cur, lam, lo, hi, buf_q, buf_f) -> None:
        g = self.group
        dofs = g.dofs[lo:hi][:, None]
        w = g.w[lo:hi][:, None]
        bw = w + (g.rho * g.velocity[lo:hi])[:, None, :, None] * g.dw[lo:hi][:, None]
        e = np.stack([r[lo:hi] for r in self.roads], axis=1)
        self.kernel.march(cur, lam, lo, buf_q, buf_f, dofs, w, bw, g.rho[None], e)


class _Compiled:
    """A lockstep group's march by :mod:`vbi.coupling.lockstep_kernel`: its operators, the
    runs' active sets (owned here: a run's steps are all the kernel's, whatever the others
    do) and the scratch of the kernel."""

    def __init__(self, s0, B, P_b, inverse, vehicles, s_const, keep, eye_force, HG, a1, a0, uni):
        from vbi.coupling import banded_step, lockstep_kernel

        self.kern = lockstep_kernel
        nb, n, n_w = s0.nb, s0.n, s0.n_wheels
        self.D, self.kp = banded_step.prediction_bands(P_b)
        self.inverse = inverse
        self.vehicles = tuple(np.ascontiguousarray(a) for a in vehicles)  # RvT, c, ZgT, P
        self.s_const = np.ascontiguousarray(s_const)
        if keep is None:  # no moving forces
            self.keep, self.eye_force = np.ones(n_w), np.zeros((n_w, n_w))
        else:
            self.keep = np.ascontiguousarray(keep, dtype=float)
            self.eye_force = np.ascontiguousarray(eye_force, dtype=float)
        self.HG, self.a1, self.a0 = np.ascontiguousarray(HG), float(a1), float(a0)
        self.uni = np.ascontiguousarray(uni, dtype=np.bool_)
        self.free = s0.kind != CoupledSystem.FORCE
        self.airborne = np.zeros(B, dtype=np.bool_)
        self.need = np.zeros(B, dtype=np.bool_)
        self.active = np.ones((B, n_w), dtype=bool)
        self.g, self.t = np.empty((B, nb)), np.empty((B, nb))
        self.xv = np.empty((B, n - nb + n_w))
        self.hd, self.hdd = np.empty((B, n)), np.empty((B, n))
        self.rhs = np.empty((B, n_w))

    def march(self, cur, lam, lo, buf_q, buf_f, dofs, w, bw, rho, e) -> None:
        """Steps lo … lo + m − 1 (row j of the buffers: step lo + j) from the chunk's contact
        data ``dofs, w, bw`` (m, B or 1, n_w, width), ``rho`` (B or 1, n_w), road terms
        ``e`` (m, B, n_w)."""
        kern = self.kern
        m, n_w = dofs.shape[0], dofs.shape[2]
        dofs, w, bw = (np.ascontiguousarray(a) for a in (dofs, w, bw))
        rw = np.ascontiguousarray(np.broadcast_to(rho[None, :, :, None] * w, w.shape))
        e = np.ascontiguousarray(e)
        S = np.empty((m, dofs.shape[1], n_w, n_w))
        kern.contact_matrices(self.inverse, dofs, bw, w, self.s_const, self.keep, self.eye_force, S)
        s_inv = np.linalg.inv(S)
        RvT, const_v, ZgT, load_force = self.vehicles
        one_geometry = dofs.shape[1] == 1
        j = 0
        if lo == 0:  # step 0 is the initial state
            buf_q[0], buf_f[0] = cur, lam
            j = 1
        while j < m:
            j = kern.march_runs(
                j, m, cur, lam, buf_q, buf_f, self.D, self.kp, self.inverse, RvT, const_v,
                ZgT, self.HG, self.a1, self.a0, dofs, w, bw, rw, e, s_inv, self.keep,
                load_force, self.uni, self.airborne, self.need, self.g, self.t, self.xv,
                self.hd, self.hdd, self.rhs,
            )  # fmt: skip
            if j == m:
                break
            for b in np.flatnonzero(self.need):  # a wheel in tension or in flight
                H = s_inv[j, 0 if one_geometry else b]
                lam[b], self.active[b] = active_set_solve(H, self.rhs[b], self.free, self.active[b])
                self.airborne[b] = not self.active[b].all()
            kern.finish_step(
                j, cur, lam, buf_q, buf_f, self.inverse, ZgT, self.a1, self.a0, dofs, w,
                self.g, self.t, self.xv, self.hd, self.hdd,
            )  # fmt: skip
            j += 1


def _check_chunk(systems, lengths, scales, lo, hi, buf_q, buf_f) -> None:
    """Raise :class:`MarchFailed` naming the first run of the group that diverged in a chunk."""
    m = hi - lo
    with np.errstate(invalid="ignore"):  # (NaN forces: no constitutive force, ignored)
        if (
            np.isfinite(buf_q[:m]).all()
            and not (np.abs(buf_f[:m]) > FORCE_BOUND * np.asarray(scales)[None, :, None]).any()
        ):
            return  # the whole group at once; padded steps are finite too
    for b, t in enumerate(lengths):
        k = min(hi, t) - lo
        if k <= 0:
            continue
        found = first_divergence(buf_q[:k, b], buf_f[:k, b], scales[b])
        if found is not None:
            step, reason = found
            time = systems[b].contact.t[lo + step]
            raise MarchFailed(
                f"run {b} of the lockstep group diverged at t = {time:.6g} s: {reason}"
            )


def _stepper(sh: _Shared, B: int, nb: int, n: int, n_w: int, uni: np.ndarray, free: np.ndarray):
    """The step function: advances ``cur`` (B, 3, n) and ``lam`` (B, n_w) in place.

    ``uni`` (B,) marks the runs with unilateral contact, ``free`` the wheels that may leave
    the road; a run with a wheel in tension or airborne is re-solved alone.
    """
    RbT, inverse = sh.RbT, sh.inverse
    per_run = sh.per_run
    RvT, const_v, ZgT, priorT = sh.RvT, sh.const_v, sh.ZgT, sh.priorT
    if not per_run:  # one vehicle set: plain products
        RvT, const_v, ZgT, priorT = RvT[0], const_v[0], ZgT[0], priorT[0]
    HG = sh.HG
    a1, a0 = float(sh.coef[0, 0]), float(sh.coef[1, 0])
    any_force, keep, load_force = sh.any_force, sh.keep, sh.load_force
    flat = (B, 3 * n)
    nv = n - nb
    loads = (B, nb)
    size = B * nb
    any_uni = bool(uni.any())
    active = np.ones((B, n_w), dtype=bool)
    airborne = np.zeros(B, dtype=bool)
    x = np.empty((B, n + n_w))  # q̄ and the vehicle rows

    def by_run(a, M):  # a (B, k) times each run's own M (B, k, l), or the shared M (k, l)
        return a @ M if not per_run else np.matmul(a[:, None, :], M)[:, 0, :]

    blend = sh.blend
    last = np.zeros((B, nb))  # K̂⁻¹ Σ Nᵀλ of the previous step (generalised-α)

    def step(cur, lam, ix, ih, iload, w, bw, rw, e, s_inv, advance=True) -> None:
        if not advance:  # the start: only the loads of the initial forces
            f = np.bincount(iload.ravel(), (lam[:, :, None] * w).ravel(), size).reshape(loads)
            last[:] = f @ inverse
            return
        np.matmul(cur.reshape(flat), RbT, out=x[:, :nb])
        x[:, nb:] = by_run(np.ascontiguousarray(cur[:, :, nb:]).reshape(B, 3 * nv), RvT)
        x[:, nb:] += const_v
        if blend:  # the previous step's contact forces, at their positions, times r
            x[:, :nb] -= blend * last
            x[:, nb:] += by_run(lam, priorT)
        # the known parts h, g of q̇₁ = a1 q₁ + h, q̈₁ = a0 q₁ + g (B, n), from the old state
        q0, qd0, qdd0 = cur[:, 0], cur[:, 1], cur[:, 2]
        hd = HG[0, 0] * q0 + HG[0, 1] * qd0
        hd += HG[0, 2] * qdd0
        hdd = HG[1, 0] * q0 + HG[1, 1] * qd0
        hdd += HG[1, 2] * qdd0
        rhs = np.einsum("bwk,bwk->bw", bw, x.take(ix))
        rhs += np.einsum("bwk,bwk->bw", rw, hd.take(ih))
        rhs += x[:, n:]
        rhs += e
        if any_force:
            rhs = rhs * keep + load_force
        np.einsum("bij,bj->bi", s_inv, rhs, out=lam)
        if any_uni:
            redo = (airborne | (lam.min(axis=1) < 0.0)) & uni
            if redo.any():
                for b in np.flatnonzero(redo):
                    lam[b], active[b] = active_set_solve(s_inv[b], rhs[b], free, active[b])
                    airborne[b] = not active[b].all()
        f = np.bincount(iload.ravel(), (lam[:, :, None] * w).ravel(), size).reshape(loads)
        q1 = cur[:, 0]
        np.matmul(f, inverse, out=last)  # K̂⁻¹ symmetric
        np.subtract(x[:, :nb], last, out=q1[:, :nb])
        np.add(x[:, nb:n], by_run(lam, ZgT), out=q1[:, nb:])
        np.multiply(q1, a1, out=cur[:, 1])  # q̇₁ = a1 q₁ + h
        cur[:, 1] += hd
        np.multiply(q1, a0, out=cur[:, 2])  # q̈₁ = a0 q₁ + g
        cur[:, 2] += hdd

    return step
