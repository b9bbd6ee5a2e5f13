"""Whole-history iteration: vehicles and bridge marched alone, over the whole crossing, in turn.

One *sweep* of the iteration, with λ the contact-force history (n_t × n_wheels):

1. the bridge is marched alone (factor once) under the loads −Σ N_iᵀ λ_i, which gives its
   history u(t), u̇(t);
2. the tyres' lower ends follow the bridge and the road, s = N u + r,
   ṡ = N u̇ + ẋ N' u + ṙ (the convective term ẋ N' u included);
3. every vehicle is marched alone (factor once) on its grounded tyres (the paper's form)
   whose lower ends move along s(t); rigid contacts are constrained to s;
4. the tyres give the new history λ̃ = kt (s − G z) + ct (ṡ − G ż) (rigid contacts: their
   multipliers).

The first guess is the vehicles' history on the rigid road (u = 0), the moving-force solution.
The sweeps stop when max |λ̃ − λ| ≤ tolerance · max(max |λ̃|, 1 N); between sweeps the history is
relaxed with Aitken's factor (Irons & Tuck 1969; Küttler & Wall 2008) computed on the whole
history. Every sweep uses the time discretisation of the Lagrange method, whose discrete
equations are the fixed point, so the converged result equals the Lagrange result within the
tolerance. The marches of steps 1 and 3 are also the two halves of the moving-force method
(:mod:`vbi.coupling.moving_force`).

The sweeps contract when the tyres filter the bridge's fast response: a sweep's gain is about
the vehicle's share of the mass that the contact force moves within the tyre's bandwidth. With
road-vehicle tyres (1–4 MN/m) a few sweeps reach 1e-10; very stiff contacts need many sweeps or
diverge, and a rigid contact (moving mass), whose force follows the bridge's acceleration, is
refused.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp

from vbi.coupling.effective import EffectiveMatrices, effective_matrices, vehicle_kkt_inverse
from vbi.coupling.errors import CouplingDidNotConverge, MethodNotApplicable
from vbi.coupling.iterative import ITERATION_OPTIONS
from vbi.coupling.method import CouplingMethod, Work
from vbi.coupling.system import CoupledSystem
from vbi.coupling.unilateral import CONTACT_OPTION, refuse_lift_off
from vbi.integrate import NewmarkCoefficients

__all__ = ["BridgeAlone", "HistoryMethod", "VehiclesAlone", "contact_points", "newmark_march"]

#: Up to this many DOFs a step is one product with the (3n, 3n) state map; above, one
#: (n, 3n) product and the Newmark updates (fewer flops, a few more numpy calls).
_STATE_MAP_LIMIT = 48


def newmark_march(
    free: np.ndarray | Callable[[np.ndarray], np.ndarray],
    forced: np.ndarray,
    start: np.ndarray,
    newmark: NewmarkCoefficients,
) -> np.ndarray:
    """March a linear system with a constant effective matrix under a known load history.

    Parameters
    ----------
    free : ndarray (n, 3 n) or callable
        The new displacement without load, K̂⁻¹ [M (a0 q + a2 q̇ + a3 q̈) + C (a1 q + a4 q̇ +
        a5 q̈)], as a matrix acting on the previous state ``[q, q̇, q̈]`` flattened, or as a
        function ``free(prev)`` of the previous state (3, n).
    forced : ndarray (n_t, n)
        K̂⁻¹ f(t_k): the displacement response to each step's load.
    start : ndarray (3, n)
        Displacements, velocities, accelerations at t₀.

    Returns
    -------
    ndarray (n_t, 3, n)
        The state at every time.
    """
    nm = newmark
    n_t, n = forced.shape
    state = np.empty((n_t, 3, n))
    state[0] = start
    if callable(free):
        for k in range(1, n_t):
            prev = state[k - 1]
            q1 = free(prev) + forced[k]
            state[k, 0] = q1
            state[k, 1], state[k, 2] = nm.update(q1, prev[0], prev[1], prev[2])
        return state
    if n > _STATE_MAP_LIMIT:  # one (n, 3n) product a step, then the Newmark updates
        coef = np.array([nm.a1, nm.a0])[:, None]
        H = np.array([[-nm.a1, -nm.a4, -nm.a5], [-nm.a0, -nm.a2, -nm.a3]])
        for k in range(1, n_t):
            prev, new = state[k - 1], state[k]
            np.matmul(free, prev.reshape(-1), out=new[0])
            new[0] += forced[k]
            np.multiply(coef, new[0], out=new[1:])
            new[1:] += H @ prev
        return state
    # small systems: the whole step as one linear map of the state, x_k = T x_{k-1} + b_k
    eye = np.eye(n)
    T = np.vstack(
        [
            free,
            nm.a1 * free - np.hstack([nm.a1 * eye, nm.a4 * eye, nm.a5 * eye]),
            nm.a0 * free - np.hstack([nm.a0 * eye, nm.a2 * eye, nm.a3 * eye]),
        ]
    )
    flat = state.reshape(n_t, 3 * n)
    flat[1:] = (forced[1:, None, :] * np.array([1.0, nm.a1, nm.a0])[:, None]).reshape(n_t - 1, -1)
    for k in range(1, n_t):
        flat[k] += T @ flat[k - 1]
    return state


def contact_points(
    system: CoupledSystem, u: np.ndarray | None, ud: np.ndarray | None, lo: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Heights s (m) and rates ṡ (m/s) of the tyres' lower ends, each (m, n_wheels).

    ``u``, ``ud`` are the bridge's displacement and velocity histories (m, nb) at the steps
    lo … lo + m − 1 (default: the whole history); None for the rigid road (s = r, ṡ = ṙ).
    """
    c = system.contact
    if u is None:
        return c.road.copy(), c.road_rate.copy()
    hi = lo + len(u)
    dofs, w = c.dofs[lo:hi], c.w[lo:hi]
    k = np.arange(len(u))[:, None, None]
    under = u[k, dofs]  # (m, n_wheels, width)
    s = (w * under).sum(2) + c.road[lo:hi]
    sd = (
        (w * ud[k, dofs]).sum(2)
        + c.velocity[lo:hi] * (c.dw[lo:hi] * under).sum(2)
        + c.road_rate[lo:hi]
    )
    return s, sd


def _unblend(mu: np.ndarray, start: np.ndarray, blend: float) -> np.ndarray:
    """λ (n_t, m) with λ_0 = ``start`` and λ_k = μ_k − r λ_{k−1} for k ≥ 1 (one IIR filter)."""
    from scipy.signal import lfilter

    out = np.empty_like(mu)
    out[0] = start
    if len(mu) > 1:
        out[1:] = lfilter([1.0], [1.0, blend], mu[1:], axis=0, zi=-blend * start[None, :])[0]
    return out


class VehiclesAlone:
    """Every vehicle on its grounded tyres, marched alone over prescribed contact points.

    The effective matrix (with the rigid contacts' constraints) is inverted once; its
    factorisation is counted in ``factorizations`` (``solves`` stays 0: marches are products).
    """

    def __init__(self, system: CoupledSystem, effective: EffectiveMatrices | None = None):
        eff = effective_matrices(system) if effective is None else effective
        self.system = system
        work = Work()
        self.kkt_inverse, _ = vehicle_kkt_inverse(system, eff, work)
        self.R = self.kkt_inverse[:, : system.nv] @ np.hstack(eff.P_v_tyres)  # (nv + n_r, 3 nv)
        self.factorizations = work.factorizations
        self.solves = 0

    def march(
        self, start: np.ndarray, s: np.ndarray, sd: np.ndarray, lam0: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle states (n_t, 3, nv) and contact forces (n_t, n_wheels; N, compression +).

        ``start`` is the vehicles' state at t₀ (3, nv); ``s``, ``sd`` from :func:`contact_points`.
        Row 0 of the forces is the tyre law at the start state (rigid contacts: 0); callers
        replace it by the initial forces of :func:`~vbi.coupling.initial.initial_state`.
        With a generalised-α scheme the rigid contacts' forces need those, ``lam0``: the
        constraint gives μ_k = λ_k + r λ_{k−1}, from which λ_k follows step by step.
        """
        sy = self.system
        nv = sy.nv
        tyre = sy.kind == CoupledSystem.TYRE
        rigid = sy.kind == CoupledSystem.RIGID
        kt = np.where(tyre, sy.kt, 0.0)
        ct = np.where(tyre, sy.ct, 0.0)
        lam = np.broadcast_to(np.where(sy.kind == CoupledSystem.FORCE, sy.fixed_load, 0.0), s.shape)
        lam = lam.copy()
        if nv == 0:
            return np.zeros((len(s), 3, 0)), lam
        rhs = np.concatenate([sy.gravity + (kt * s + ct * sd) @ sy.G, s[:, rigid]], axis=1)
        blend = sy.newmark.load_blend
        if blend:  # generalised-α: each step's loads are f_k + r f_{k−1}
            rhs[1:, :nv] += blend * rhs[:-1, :nv]
        inp = rhs @ self.kkt_inverse.T
        R = self.R[:nv]
        state = newmark_march(R, inp[:, :nv], start, sy.newmark)
        zw, zwd = state[:, 0] @ sy.G.T, state[:, 1] @ sy.G.T
        lam[:, tyre] = (kt * (s - zw) + ct * (sd - zwd))[:, tyre]
        if rigid.any():
            flat = state[:-1].reshape(len(s) - 1, -1)
            lam[1:, rigid] = flat @ self.R[nv:].T + inp[1:, nv:]
            if blend:  # λ_k = μ_k − r λ_{k−1} from the start forces
                start_rigid = np.zeros(int(rigid.sum())) if lam0 is None else lam0[rigid]
                lam[:, rigid] = _unblend(lam[:, rigid], start_rigid, blend)
        return state, lam


class BridgeAlone:
    """The bridge marched alone under prescribed contact forces (K̂ factored once).

    ``solver`` is the bridge model's strategy (``system.effective_solver``); it counts its own
    factorisations and solves.
    """

    def __init__(self, system: CoupledSystem, effective: EffectiveMatrices | None = None):
        eff = effective_matrices(system) if effective is None else effective
        self.system = system
        self.solver = system.effective_solver(eff.Khat_b)
        self.P = list(eff.P_b)
        self.R = None
        if self.solver.predicts_by_inverse:
            self.R = self.solver.inverse @ sp.hstack(self.P).toarray()  # (nb, 3 nb)

    @property
    def factorizations(self) -> int:
        return self.solver.factorizations

    def _free(self, prev: np.ndarray) -> np.ndarray:
        P = self.P
        return self.solver.solve(P[0] @ prev[0] + P[1] @ prev[1] + P[2] @ prev[2])

    def march(self, start: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """Bridge states (n_t, 3, nb) under contact forces ``lam`` (n_t, n_wheels; N, compr. +).

        ``start`` is the bridge's state at t₀ (3, nb). The whole history: :meth:`steps`
        marches a chunk of it.
        """
        return self.steps(start, lam, 1, len(self.system.contact.t))

    def steps(self, prev: np.ndarray, lam: np.ndarray, lo: int, hi: int) -> np.ndarray:
        """Bridge states (hi − lo + 1, 3, nb) of steps lo − 1 (``prev``, (3, nb)) … hi − 1
        under the contact forces ``lam`` (n_t, n_wheels; N, compr. +; rows lo … hi − 1 read).
        """
        c = self.system.contact
        m = hi - lo
        loads = np.zeros((m + 1, self.system.nb))  # row 0: step lo − 1 (applied only blended)
        k = np.broadcast_to(np.arange(m + 1)[:, None, None], c.dofs[lo - 1 : hi].shape)
        np.add.at(loads, (k, c.dofs[lo - 1 : hi]), -c.w[lo - 1 : hi] * lam[lo - 1 : hi, :, None])
        blend = self.system.newmark.load_blend
        if blend:  # generalised-α: each step's loads are f_k + r f_{k−1}
            loads[1:] += blend * loads[:-1]
        forced = np.asarray(self.solver.solve(np.asfortranarray(loads.T))).T
        free = self._free if self.R is None else self.R
        return newmark_march(free, forced, prev, self.system.newmark)


def bridge_contact_points(
    bridge: BridgeAlone, start: np.ndarray, lam: np.ndarray, chunk: int
) -> tuple[np.ndarray, np.ndarray]:
    """The contact points s, ṡ (n_t, n_wheels) of :func:`contact_points` with the bridge
    marched alone under ``lam`` from ``start`` (3, nb), chunk by chunk: the bridge's history
    is never held whole."""
    system = bridge.system
    n_t = len(system.contact.t)
    s = np.empty((n_t, system.n_wheels))
    sd = np.empty_like(s)
    s[:1], sd[:1] = contact_points(system, start[None, 0], start[None, 1])
    prev = start
    for lo in range(1, n_t, chunk):
        hi = min(n_t, lo + chunk)
        u = bridge.steps(prev, lam, lo, hi)
        s[lo:hi], sd[lo:hi] = contact_points(system, u[1:, 0], u[1:, 1], lo)
        prev = u[-1]
    return s, sd


def stream_bridge(window, bridge: BridgeAlone, lam_bridge, z, lam, chunk: int) -> None:
    """March the bridge alone under ``lam_bridge`` (n_t, n_wheels) through ``window``
    (:class:`~vbi.coupling.stream.Window`) with the vehicles' states ``z`` (n_t, 3, nv) and
    the contact forces ``lam`` (n_t, n_wheels) of the same steps."""
    nb = bridge.system.nb
    for lo, hi, state, force in window.chunks(chunk):
        u = bridge.steps(state[0, :, :nb], lam_bridge, lo, hi)
        state[1:, :, :nb] = u[1:]
        state[1:, :, nb:] = z[lo:hi]
        force[1:] = lam[lo:hi]


def _aitken(omega: float, res: np.ndarray, res_old: np.ndarray | None) -> float:
    """Aitken's relaxation factor for the next update from two successive residuals."""
    if res_old is None:
        return omega
    dres = res - res_old
    denom = float(np.vdot(dres, dres))
    return -omega * float(np.vdot(res_old, dres)) / denom if denom > 0 else omega


class HistoryMethod(CouplingMethod):
    """Whole-history iteration: sweeps over the whole crossing (see the module docstring).

    Options are those of the iterative method (:data:`~vbi.coupling.iterative.ITERATION_OPTIONS`),
    counted in sweeps: ``tolerance`` (largest change of the contact-force history between
    sweeps, relative to its peak), ``max_iterations`` (sweeps allowed), ``relaxation`` (factor of
    the first update; Aitken adapts it), ``on_nonconvergence`` ("fail" raises
    :class:`CouplingDidNotConverge`, "warn" keeps the last sweep with a warning). ``sweeps``
    holds the number of sweeps; the per-step ``iterations`` are None.

    Memory: the sweeps need whole histories by nature, but only at the contact points: the
    contact-force history and the contact points (n_t × n_wheels each) and the vehicles'
    states (n_t × 3 × nv) are held between sweeps, the bridge is marched chunk by chunk
    (:func:`bridge_contact_points`), and once the sweeps have converged its final march
    (one more bridge march, under the forces of the last sweep) is streamed to the sink.
    """

    name = "iterative-history"
    options = (*ITERATION_OPTIONS, CONTACT_OPTION)
    streams = True

    def check_applicable(self) -> None:
        if (self.system.kind == CoupledSystem.RIGID).any():
            raise MethodNotApplicable(
                "coupling 'iterative-history' needs a tyre at every wheel: the force of a "
                "moving mass follows the bridge's acceleration, and whole-history sweeps "
                "diverge on it (use coupling: lagrange or iterative)"
            )

    def march(self) -> None:
        system = self.system
        tolerance = self.opts["tolerance"]
        max_iterations = self.opts["max_iterations"]
        nb = system.nb
        start, lam0 = self.start, self.lam0
        eff = effective_matrices(system)
        vehicles = self.track(VehiclesAlone(system, eff))
        bridge = BridgeAlone(system, eff)
        self.track(bridge.solver)
        z, lam = vehicles.march(start[:, nb:], *contact_points(system, None, None), lam0)
        lam[0] = lam0
        omega, res_old, converged = self.opts["relaxation"], None, False
        sweeps, change = 0, float("nan")
        for sweeps in range(1, max_iterations + 1):  # noqa: B007  (used after the loop)
            lam_bridge = lam  # the forces the bridge is marched under in this sweep
            s, sd = bridge_contact_points(bridge, start[:, :nb], lam, self.chunk)
            z, new = vehicles.march(start[:, nb:], s, sd, lam0)
            new[0] = lam0
            res = new - lam
            change = float(np.abs(res).max(initial=0.0))
            if change <= tolerance * max(float(np.abs(new).max(initial=0.0)), 1.0):
                lam, converged = new, True
                break
            if not np.isfinite(change):
                break
            omega = _aitken(omega, res, res_old)
            lam, res_old = lam + omega * res, res
        self.sweeps = sweeps
        self.work.iterations += sweeps
        self.stats.update(sweeps=sweeps, bridge_solver=bridge.solver.name)
        if not converged:
            message = (
                f"iterative-history coupling did not converge to {tolerance:g} in {sweeps} "
                f"sweeps (last change {change:.3g} N); it needs tyres soft enough to filter the "
                "bridge's fast response; loosen solver.tolerance, raise solver.max_iterations, "
                "or use coupling: lagrange"
            )
            if self.opts["on_nonconvergence"] == "fail":
                raise CouplingDidNotConverge(message)
            self.warnings.append(message)
        if self.opts["contact"] == "unilateral":
            refuse_lift_off(self.name, system.contact.t, lam, system.kind != CoupledSystem.FORCE)
        stream_bridge(self.window, bridge, lam_bridge, z, lam, self.chunk)
