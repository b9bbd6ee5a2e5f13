"""The classical coupled formulation: contact eliminated, system matrices rebuilt every step.

Substituting the tyre law λ_i = kt (N_i u + r_i − G_i z) + ct (N_i u̇ + ẋ_i N'_i u + ṙ_i − G_i ż)
into the bridge and vehicle equations gives one system with time-dependent matrices

    K(t) = K₀ + Σ b_i (kt b_i + ct ẋ_i c_i)ᵀ,   C(t) = C₀ + Σ ct b_i b_iᵀ,
    F(t) = F₀ − Σ b_i (kt r_i + ct ṙ_i),        b_i = [N_iᵀ, −G_iᵀ],  c_i = [N'_iᵀ, 0],

that this method re-assembles and re-factors (sparse LU) at every step. It is algebraically
the Lagrange method's model, so both agree to solver precision: the cross-check of the
Lagrange implementation, and the baseline of the speed benchmark. With a generalised-α
scheme the previous step's forces (its tyres' as the contact forces λ₀ it computed) enter times
r = αf/(1 − αf), as in every method. Rigid contacts (moving
masses) have no tyre law to substitute and are not supported here.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from vbi.coupling.effective import contact_load
from vbi.coupling.errors import MethodNotApplicable
from vbi.coupling.method import CouplingMethod
from vbi.coupling.system import CoupledSystem
from vbi.coupling.unilateral import CONTACT_OPTION, refuse_lift_off

__all__ = ["CoupledMethod"]


def _wheel_rows(system: CoupledSystem):
    """Constant parts of the contact rows: the tyre wheels and their vehicle columns."""
    tyre = np.flatnonzero(system.kind == CoupledSystem.TYRE)
    G = system.G[tyre]
    vr, vc = np.nonzero(G)
    return tyre, vr, system.nb + vc, -G[vr, vc]


def _contact_matrices(system: CoupledSystem, k: int, rows):
    """Sparse Σ kt b bᵀ + ct ẋ b cᵀ, Σ ct b bᵀ and the road load at time index ``k``."""
    c = system.contact
    n = system.n
    tyre, vr, vcol, vval = rows
    m, width = len(tyre), c.width
    br = np.concatenate([np.repeat(np.arange(m), width), vr])
    bc = np.concatenate([c.dofs[k, tyre].ravel(), vcol])
    B = sp.csr_matrix((np.concatenate([c.w[k, tyre].ravel(), vval]), (br, bc)), shape=(m, n))
    nr = width * m
    Cr = sp.csr_matrix((c.dw[k, tyre].ravel(), (br[:nr], bc[:nr])), shape=(m, n))
    kt, ct, xd = system.kt[tyre], system.ct[tyre], c.velocity[k, tyre]
    Bt = B.T.tocsr()
    Kc = Bt @ (sp.diags(kt) @ B + sp.diags(ct * xd) @ Cr)
    Cc = Bt @ sp.diags(ct) @ B
    F = -(Bt @ (kt * c.road[k, tyre] + ct * c.road_rate[k, tyre]))
    force = np.flatnonzero(system.kind == CoupledSystem.FORCE)
    if len(force):
        np.add.at(
            F, c.dofs[k, force].ravel(), -(c.w[k, force] * system.fixed_load[force, None]).ravel()
        )
    return Kc, Cc, F


class CoupledMethod(CouplingMethod):
    """Re-assemble and re-factor (sparse LU) the coupled matrices every step."""

    name = "coupled"
    options = (CONTACT_OPTION,)
    streams = True

    def check_applicable(self) -> None:
        if (self.system.kind == CoupledSystem.RIGID).any():
            raise MethodNotApplicable(
                "coupling 'coupled' needs a tyre at every wheel; a moving mass has "
                "none (use coupling: lagrange)"
            )

    def march(self) -> None:
        system = self.system
        nm = system.newmark
        c = system.contact
        nb = system.nb
        M = sp.block_diag([system.Mb, sp.csr_matrix(system.Mv)], format="csr")
        C0 = sp.block_diag([system.Cb, sp.csr_matrix(system.Cv)], format="csr")
        K0 = sp.block_diag([system.Kb, sp.csr_matrix(system.Kv)], format="csr")
        F0 = np.concatenate([np.zeros(nb), system.gravity])
        rows = _wheel_rows(system)
        import scipy.sparse.linalg as spla  # lazy: start-up time

        (m0, m1, m2), (c0, c1, c2) = nm.mass_terms, nm.damping_terms
        unilateral = self.opts["contact"] == "unilateral"
        for lo, hi, state, lam_hist in self.window.chunks(self.chunk):
            for k in range(lo, hi):
                j = k - lo + 1  # row of step k in the chunk
                Kc, Cc, Fc = _contact_matrices(system, k, rows)
                K = K0 + Kc
                C = C0 + Cc
                khat = (K + nm.mass_factor * M + nm.a1 * C).tocsc()
                q, qd, qdd = state[j - 1]
                rhs = (
                    F0 + Fc + M @ (m0 * q + m1 * qd + m2 * qdd) + C @ (c0 * q + c1 * qd + c2 * qdd)
                )
                if nm.blended:  # generalised-α: the previous step's forces (tyres' as λ), times r
                    prev = F0 - K0 @ q - C0 @ qd + contact_load(system, k - 1, lam_hist[j - 1])
                    rhs += nm.load_blend * (prev + C @ qd)  # C q̇ undoes damping_terms' −r C q̇
                lu = spla.splu(khat)
                self.work.factorizations += 1
                q1 = lu.solve(rhs)
                self.work.solves += 1
                acc = nm.a0 * (q1 - q) - nm.a2 * qd - nm.a3 * qdd
                vel = qd + nm.dt * ((1 - nm.gamma) * qdd + nm.gamma * acc)
                state[j] = (q1, vel, acc)
                lam_hist[j] = system.contact_force(q1, vel, k)
                self.step_done(k)
            if unilateral:  # a wheel in tension: refused (before the chunk is handed on)
                refuse_lift_off(
                    self.name, c.t[lo:hi], lam_hist[1:], system.kind != CoupledSystem.FORCE
                )
