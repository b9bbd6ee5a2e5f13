"""Iterative (staggered) coupling: bridge and vehicles stepped separately, forces exchanged.

Within each Newmark step the contact forces λ are found by fixed-point iteration:

1. the bridge is stepped under the loads −Nᵀ λ (its own factor-once solver);
2. the contact points follow the bridge and the road, s = N u + r, ṡ = N u̇ + ẋ N' u + ṙ;
3. every vehicle is stepped on its tyres with their lower ends moved to s (the paper's form;
   rigid contacts are constrained to s);
4. the tyres give new forces λ̃ = kt (s − G z) + ct (ṡ − G ż).

With ``contact: unilateral`` (the default) step 3–4 is the vehicles' Lagrange step on the
contact points s: ``(diag(1/D) + G K̂_v⁻¹ Gᵀ) λ̃ = (kt s + ct ṡ)/D − ρ G h − G z̄`` (K̂_v without
tyres, inverted once), solved on the wheels in contact
(:func:`~vbi.coupling.unilateral.active_set_solve`): λ̃ = max(0, law) consistently with the
vehicles' motion, an airborne wheel flying on its own dynamics.

The iteration stops when max |λ̃ − λ| ≤ tolerance · max(max |λ̃|, 1 N); Aitken's dynamic
relaxation (Küttler & Wall 2008) accelerates it. The converged step solves the same discrete
equations as the Lagrange method, so the two agree to within the tolerance.
"""

from __future__ import annotations

import numpy as np

from vbi.coupling.effective import (
    contact_load,
    effective_matrices,
    vehicle_inverse,
    vehicle_kkt_inverse,
)
from vbi.coupling.errors import CouplingDidNotConverge
from vbi.coupling.method import CouplingMethod, Option
from vbi.coupling.system import CoupledSystem
from vbi.coupling.unilateral import CONTACT_OPTION, active_set_solve

__all__ = ["ITERATION_OPTIONS", "CouplingDidNotConverge", "IterativeMethod"]


def _positive(value) -> str | None:
    return None if value > 0 else "must be > 0"


def _positive_int(value) -> str | None:
    return None if int(value) == value and value >= 1 else "must be an integer >= 1"


def _fail_or_warn(value) -> str | None:
    return None if value in ("fail", "warn") else "must be 'fail' or 'warn'"


#: The options of the iterative methods (iterative, iterative-history).
ITERATION_OPTIONS = (
    Option("tolerance", 1e-8, _positive),
    Option("max_iterations", 100, _positive_int),
    Option("relaxation", 1.0, _positive),
    Option("on_nonconvergence", "fail", _fail_or_warn),
)


def _contact_points(c, k: int, u: np.ndarray, ud: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """s = N u + r (m) and ṡ = N u̇ + ẋ N' u + ṙ (m/s) under the wheels at time index k."""
    d, w = c.dofs[k], c.w[k]
    under = u[d]
    s = (w * under).sum(1) + c.road[k]
    sd = (w * ud[d]).sum(1) + c.velocity[k] * (c.dw[k] * under).sum(1) + c.road_rate[k]
    return s, sd


class IterativeMethod(CouplingMethod):
    """Staggered coupling iterated to ``tolerance`` in every step (Aitken relaxation).

    Options
    -------
    tolerance : float
        Relative change of the contact forces below which a step has converged.
    max_iterations : int
        Iterations allowed per step.
    relaxation : float
        Initial relaxation factor of each step (Aitken adapts it).
    on_nonconvergence : {"fail", "warn"}
        Raise :class:`CouplingDidNotConverge`, or record the step and go on.
    """

    name = "iterative"
    options = (*ITERATION_OPTIONS, CONTACT_OPTION)
    streams = True

    def march(self) -> None:
        system = self.system
        tolerance = self.opts["tolerance"]
        max_iterations = self.opts["max_iterations"]
        relaxation = self.opts["relaxation"]
        on_nonconvergence = self.opts["on_nonconvergence"]
        nm = system.newmark
        c = system.contact
        nb, nv = system.nb, system.nv
        n_t = len(c.t)
        eff = effective_matrices(system)
        solver = self.track(system.effective_solver(eff.Khat_b))
        P_b, P_v = eff.P_b, eff.P_v_tyres
        G = system.G
        tyre = system.kind == CoupledSystem.TYRE
        rigid = system.kind == CoupledSystem.RIGID
        force = system.kind == CoupledSystem.FORCE
        kt = np.where(tyre, system.kt, 0.0)
        ct = np.where(tyre, system.ct, 0.0)
        Gt_kt = G.T * kt  # (nv, n_w)
        Gt_ct = G.T * ct
        Gr_t = G[rigid].T
        a0, a1 = nm.a0, nm.a1
        HG = eff.HG
        iterations = np.zeros(n_t - 1, dtype=int)
        unilateral = self.opts["contact"] == "unilateral" and bool((~force).any()) and nv > 0
        self.stats["contact"] = self.opts["contact"]
        blend = nm.load_blend  # generalised-α: previous loads enter times r (0 for Newmark)
        if unilateral:  # the vehicles' Lagrange step (see the module docstring)
            vinv = vehicle_inverse(eff, self.work)
            Rv = vinv @ np.hstack(eff.P_v)
            zg = vinv @ (nm.load_scale * system.gravity)
            Zg = vinv @ G.T
            S = np.diag(system.compliance()) + G @ Zg
            S[force] = 0.0
            S[force, force] = 1.0
            H = np.linalg.inv(S)
            D = np.where(tyre, system.tyre_dynamic_stiffness(), 1.0)
            rho = system.damping_share()
            free = ~force
            active = np.ones(system.n_wheels, dtype=bool)
        else:
            kkt_inv, _ = vehicle_kkt_inverse(system, eff, self.work)
        unconverged = 0
        before = None  # contact forces of step lo − 2 (the extrapolation's first point)
        for lo, hi, state, lam_hist in self.window.chunks(self.chunk):
            for k in range(lo, hi):
                j = k - lo + 1  # row of step k in the chunk
                prev = state[j - 1]
                hg = HG @ prev
                ub = solver.solve(
                    P_b[0] @ prev[0, :nb] + P_b[1] @ prev[1, :nb] + P_b[2] @ prev[2, :nb]
                )
                fv = (
                    system.gravity
                    + P_v[0] @ prev[0, nb:]
                    + P_v[1] @ prev[1, nb:]
                    + P_v[2] @ prev[2, nb:]
                )
                if blend:  # the previous step's loads: on the bridge −Nᵀλ, on the vehicles their
                    # grounded tyres' ends (and the rigid contacts' multipliers) — times r
                    lam_prev = lam_hist[j - 1]
                    ub += blend * solver.solve(contact_load(system, k - 1, lam_prev)[:nb])
                    s0, sd0 = _contact_points(c, k - 1, prev[0, :nb], prev[1, :nb])
                    fv += blend * (
                        system.gravity + Gt_kt @ s0 + Gt_ct @ sd0 + Gr_t @ lam_prev[rigid]
                    )
                d, w, dw = c.dofs[k], c.w[k], c.dw[k]
                xdot, r, rd = c.velocity[k], c.road[k], c.road_rate[k]
                older = lam_hist[j - 2] if j >= 2 else before
                lam = 2 * lam_hist[j - 1] - older if k >= 2 else lam_hist[j - 1].copy()
                lam[force] = system.fixed_load[force]
                omega = relaxation
                res_old = None
                if unilateral:
                    zbar = Rv @ prev[:, nb:].ravel() + zg
                    if blend:
                        zbar += blend * (Zg @ lam_hist[j - 1])
                    base = -(G @ zbar) - rho * (G @ hg[0][nb:])
                it = 0
                for it in range(1, max_iterations + 1):  # noqa: B007  (it is used after the loop)
                    fb = np.zeros(nb)
                    np.add.at(fb, d.ravel(), -(w * lam[:, None]).ravel())
                    u = ub + solver.solve(fb)
                    ud = a1 * u + hg[0][:nb]
                    s = (w * u[d]).sum(1) + r
                    sd = (w * ud[d]).sum(1) + xdot * (dw * u[d]).sum(1) + rd
                    if unilateral:
                        e_s = np.where(tyre, (kt * s + ct * sd) / D, np.where(rigid, s, 0.0))
                        rhs = np.where(force, system.fixed_load, base + e_s)
                        new_lam, active = active_set_solve(H, rhs, free, active)
                        z = zbar + Zg @ new_lam
                    else:
                        rhs = np.concatenate([fv + Gt_kt @ s + Gt_ct @ sd, s[rigid]])
                        sol = kkt_inv @ rhs
                        z = sol[:nv]
                        zd = a1 * z + hg[0][nb:]
                        new_lam = kt * (s - G @ z) + ct * (sd - G @ zd)
                        new_lam[rigid] = sol[nv:]
                        new_lam[force] = system.fixed_load[force]
                    res = new_lam - lam
                    scale = max(float(np.abs(new_lam).max(initial=0.0)), 1.0)
                    if float(np.abs(res).max(initial=0.0)) <= tolerance * scale:
                        lam = new_lam
                        break
                    if res_old is not None:
                        dres = res - res_old
                        denom = float(dres @ dres)
                        if denom > 0:
                            omega = -omega * float(res_old @ dres) / denom
                    lam = lam + omega * res
                    res_old = res
                else:
                    unconverged += 1
                    if on_nonconvergence == "fail":
                        raise CouplingDidNotConverge(
                            f"iterative coupling did not converge to {tolerance:g} in "
                            f"{max_iterations} iterations at t = {c.t[k]:.6g} s (step {k}); "
                            "loosen solver.tolerance, raise solver.max_iterations, or use "
                            "coupling: lagrange"
                        )
                iterations[k - 1] = it
                new = state[j]
                new[0, :nb], new[0, nb:] = u, z
                new[1] = a1 * new[0] + hg[0]
                new[2] = a0 * new[0] + hg[1]
                lam_hist[j] = lam
                self.step_done(k)
            before = lam_hist[hi - lo - 1].copy()  # step hi − 2
        self.step_iterations = iterations
        self.work.iterations += int(iterations.sum())
        self.stats["unconverged_steps"] = unconverged
        if unconverged:
            self.warnings.append(f"iterative coupling did not converge in {unconverged} step(s)")
