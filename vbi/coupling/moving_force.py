"""Moving-force method: no interaction, to show what interaction changes.

The vehicles are marched alone on the rigid road (the profile only, no bridge deflection
under the wheels), which gives their contact-force histories; the bridge is then marched
alone under those forces. Both marches are those of the whole-history iteration
(:mod:`vbi.coupling.history`): this is its first half-sweep, the classical "moving load"
model with the vehicle's own dynamics on the road. The returned state is consistent: bridge
DOFs from the bridge march, vehicle DOFs from the vehicle march. Prescribed moving forces
(vehicles without DOFs) keep their loads, so on them this method equals every other.

With ``contact: unilateral`` (the default), if a wheel's force on the rigid road turns
tensile, the vehicles are marched again step by step in the Lagrange form (vehicles without
tyres, the tyre laws as a small constant contact system) with an active set per step
(:func:`~vbi.coupling.unilateral.active_set_solve`): airborne wheels carry no force.
"""

from __future__ import annotations

import numpy as np

from vbi.coupling.effective import EffectiveMatrices, effective_matrices, vehicle_inverse
from vbi.coupling.history import BridgeAlone, VehiclesAlone, contact_points, stream_bridge
from vbi.coupling.method import CouplingMethod, Work
from vbi.coupling.system import CoupledSystem
from vbi.coupling.unilateral import CONTACT_OPTION, active_set_solve

__all__ = ["MovingForceMethod"]


class MovingForceMethod(CouplingMethod):
    """The vehicles on the rigid road, then the bridge under their contact forces.

    The contact forces (N, compression positive) are those of the vehicles on the rigid road.
    """

    name = "moving-force"
    options = (CONTACT_OPTION,)
    streams = True

    def march(self) -> None:
        system = self.system
        nb = system.nb
        eff = effective_matrices(system)
        vehicles = self.track(VehiclesAlone(system, eff))
        bridge = BridgeAlone(system, eff)
        self.track(bridge.solver)
        z, lam = vehicles.march(self.start[:, nb:], *contact_points(system, None, None), self.lam0)
        lam[0] = self.lam0
        free = system.kind != CoupledSystem.FORCE
        self.stats["contact"] = self.opts["contact"]
        if self.opts["contact"] == "unilateral" and (lam[:, free] < 0.0).any():
            z, lam = vehicles_on_road(system, eff, self.start[:, nb:], self.lam0, self.work)
        self.stats["bridge_solver"] = bridge.solver.name
        stream_bridge(self.window, bridge, lam, z, lam, self.chunk)


def vehicles_on_road(
    system: CoupledSystem,
    eff: EffectiveMatrices,
    start: np.ndarray,
    lam0: np.ndarray,
    work: Work | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The vehicles alone on the rigid road with unilateral contact.

    Per step, with K̂_v the vehicles' effective matrix without tyres, z̄ = K̂_v⁻¹ F̂ and h the
    known part of ż₁: ``(diag(1/D) + G K̂_v⁻¹ Gᵀ) λ = −G z̄ − ρ G h + e`` (rigid contacts:
    1/D = 0, prescribed forces: λ = P), solved on the wheels in contact, then
    ``z₁ = z̄ + K̂_v⁻¹ Gᵀ λ``.

    Parameters
    ----------
    start : ndarray (3, nv)
        The vehicles' state at t₀.
    lam0 : ndarray (n_wheels,)
        Contact forces at t₀ (N, compression +).

    Returns
    -------
    z : ndarray (n_t, 3, nv)
    lam : ndarray (n_t, n_wheels)
        Contact forces (N, compression +), zero while a wheel is airborne.
    """
    nm = system.newmark
    G = system.G
    n_t, n_w, nv = len(system.contact.t), system.n_wheels, system.nv
    vinv = vehicle_inverse(eff, work)
    force = system.kind == CoupledSystem.FORCE
    free = ~force
    rho = system.damping_share()
    S = np.diag(system.compliance()) + G @ vinv @ G.T
    S[force] = 0.0
    S[force, force] = 1.0
    H = np.linalg.inv(S)
    e = system.road_term()
    R = vinv @ np.hstack(eff.P_v)  # (nv, 3 nv)
    zg = vinv @ (nm.load_scale * system.gravity)
    Zg = vinv @ G.T
    rZg = nm.load_blend * Zg  # generalised-α: the previous forces, times r (0 for Newmark)
    HG = eff.HG
    z = np.empty((n_t, 3, nv))
    lam = np.empty((n_t, n_w))
    z[0], lam[0] = start, lam0
    active = np.ones(n_w, dtype=bool)
    for k in range(1, n_t):
        prev = z[k - 1]
        hg = HG @ prev
        zbar = R @ prev.reshape(-1) + zg
        if nm.blended:
            zbar += rZg @ lam[k - 1]
        rhs = np.where(force, system.fixed_load, -(G @ zbar) - rho * (G @ hg[0]) + e[k])
        lam[k], active = active_set_solve(H, rhs, free, active)
        z1 = zbar + Zg @ lam[k]
        z[k] = (z1, nm.a1 * z1 + hg[0], nm.a0 * z1 + hg[1])
    return z, lam
