"""The state at t = 0: vehicles at rest in static equilibrium on the road, bridge at rest.

Every wheel starts on the approach (off the bridge), so the bridge is undeformed and unloaded.
Each vehicle sits in static equilibrium under gravity on its tyres, whose lower ends follow the
road heights under the wheels; rigid contacts (moving masses) sit on the road. The initial
accelerations follow from the equations of motion at t = 0 (tyre damping sees the road's rate
under the moving wheels).
"""

from __future__ import annotations

import numpy as np

from vbi.coupling.system import CoupledSystem

__all__ = ["initial_state"]


def _kkt(
    A: np.ndarray, B: np.ndarray, f: np.ndarray, g: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Solve [[A, -Bᵀ], [B, 0]] [x, μ] = [f, g] (μ: constraint forces on x along +Bᵀ)."""
    n, m = A.shape[0], B.shape[0]
    if m == 0:
        return np.linalg.solve(A, f), np.zeros(0)
    K = np.zeros((n + m, n + m))
    K[:n, :n] = A
    K[:n, n:] = -B.T
    K[n:, :n] = B
    sol = np.linalg.solve(K, np.concatenate([f, g]))
    return sol[:n], sol[n:]


def initial_state(
    system: CoupledSystem, unilateral: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Displacements, velocities, accelerations (each (n,)) and contact forces at t = 0.

    With ``unilateral`` a tyre whose law is tensile at t = 0 (its damper under a falling road)
    carries no force, and the accelerations follow from that.

    Returns
    -------
    q0, qd0, qdd0 : ndarray (n,)
        Generalised displacements (m, rad), velocities, accelerations; bridge DOFs first.
    lam0 : ndarray (n_wheels,)
        Contact forces at t = 0 (N, compression positive).
    """
    c = system.contact
    nb, nv = system.nb, system.nv
    tyre = system.kind == CoupledSystem.TYRE
    rigid = system.kind == CoupledSystem.RIGID
    force = system.kind == CoupledSystem.FORCE
    G = system.G
    r0, rd0, rdd0 = c.road[0], c.road_rate[0], c.road_accel[0]
    z0 = np.zeros(nv)
    zd0 = np.zeros(nv)
    zdd0 = np.zeros(nv)
    lam0 = np.where(force, system.fixed_load, 0.0)
    if nv:
        kt = np.where(tyre, system.kt, 0.0)
        ct = np.where(tyre, system.ct, 0.0)
        # statics: (K0 + Σ kt g gᵀ) z = f_g + Σ kt g r  ;  G_r z = r  for rigid contacts
        Gt, Gr = G[tyre], G[rigid]
        A = system.Kv + (Gt.T * kt[tyre]) @ Gt
        f = system.gravity + Gt.T @ (kt[tyre] * r0[tyre])
        z0, _ = _kkt(A, Gr, f, r0[rigid])
        if rigid.any():  # a rigid contact moves with the road
            zd0 = np.linalg.lstsq(Gr, rd0[rigid], rcond=None)[0]
        lam_t = kt[tyre] * (r0[tyre] - Gt @ z0) + ct[tyre] * (rd0[tyre] - Gt @ zd0)
        if unilateral:
            lam_t = np.maximum(lam_t, 0.0)
        lam0[tyre] = lam_t
        rhs = system.gravity - system.Kv @ z0 - system.Cv @ zd0 + Gt.T @ lam_t
        zdd0, mu = _kkt(system.Mv, Gr, rhs, rdd0[rigid])
        lam0[rigid] = mu
    # bridge: at rest, undeformed; loaded by any wheel on it (none at t = 0 by validation)
    Nw = c.w[0]
    fb = np.zeros(nb)
    np.add.at(fb, c.dofs[0].ravel(), -(Nw * lam0[:, None]).ravel())
    udd0 = np.zeros(nb)
    if np.any(fb):
        import scipy.sparse.linalg as spla

        udd0 = spla.spsolve(system.Mb.tocsc(), fb)
    q0 = np.concatenate([np.zeros(nb), z0])
    qd0 = np.concatenate([np.zeros(nb), zd0])
    qdd0 = np.concatenate([udd0, zdd0])
    return q0, qd0, qdd0, lam0
