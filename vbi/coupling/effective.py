"""The Newmark effective matrices of a coupled system, built in this one place.

For a time step with the constants a0…a5 of :class:`~vbi.integrate.NewmarkCoefficients`:

* K̂_b = K_b + m0 M_b + a1 C_b, the bridge's effective matrix, and the predictor blocks
  P_b = (a0 M + a1 C, a2 M + a4 C, a3 M + a5 C) acting on the previous (u, u̇, ü) (for
  plain Newmark, m0 = a0; a generalised-α scheme changes their coefficients and adds −r K to
  the first, :meth:`~vbi.integrate.NewmarkCoefficients.blocks`);
* the same for the vehicles without the tyres (the tyres are in the contact law: Lagrange,
  lockstep) and with the tyres grounded (the paper's form: staggered and whole-history schemes);
* HG, the (2, 3) coefficients of the known parts h, g of q̇₁ = a1 q₁ + h, q̈₁ = a0 q₁ + g on
  (q₀, q̇₀, q̈₀), and the (2, 4) update matrix giving (q̇₁, q̈₁) from (q₀, q̇₀, q̈₀, q₁).

Factorisations of these matrices (the bridge's solver strategy, the vehicles' inverses) are
counted where they are performed. With a generalised-α scheme every load also enters as
f₁ + r f₀ (r = ``newmark.load_blend``): gravity scaled by 1 + r, and the previous step's
contact forces, at their previous positions, a known load (:func:`contact_load`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from vbi.coupling.method import Work
from vbi.coupling.system import CoupledSystem

__all__ = [
    "EffectiveMatrices",
    "LagrangeOperators",
    "contact_load",
    "effective_matrices",
    "lagrange_operators",
    "vehicle_inverse",
    "vehicle_kkt_inverse",
]


@dataclass(frozen=True)
class EffectiveMatrices:
    """Constant effective matrices and Newmark operators of a system (see module docstring).

    Attributes
    ----------
    Khat_b : scipy.sparse.csc_matrix (nb, nb)
        K̂_b = K + a0 M + a1 C of the bridge (N/m).
    P_b : tuple of scipy.sparse.csr_matrix (nb, nb)
        a0 M + a1 C, a2 M + a4 C, a3 M + a5 C of the bridge.
    Khat_v, P_v : ndarray (nv, nv), tuple of ndarray
        The same for the vehicles without tyres.
    Khat_v_tyres, P_v_tyres : ndarray (nv, nv), tuple of ndarray
        The same for the vehicles with their tyres grounded.
    HG : ndarray (2, 3)
        [[−a1, −a4, −a5], [−a0, −a2, −a3]].
    update : ndarray (2, 4)
        [q̇₁, q̈₁] from the rows [q₀, q̇₀, q̈₀, q₁].
    """

    Khat_b: sp.csc_matrix
    P_b: tuple
    Khat_v: np.ndarray
    P_v: tuple
    Khat_v_tyres: np.ndarray
    P_v_tyres: tuple
    HG: np.ndarray
    update: np.ndarray


def effective_matrices(system: CoupledSystem) -> EffectiveMatrices:
    """Build K̂ and the Newmark predictor and update operators of ``system`` (no factoring)."""
    nm = system.newmark
    Mb, Cb, Kb = system.Mb, system.Cb, system.Kb
    HG = np.array([[-nm.a1, -nm.a4, -nm.a5], [-nm.a0, -nm.a2, -nm.a3]])
    update = np.array(
        [[HG[0, 0], HG[0, 1], HG[0, 2], -HG[0, 0]], [HG[1, 0], HG[1, 1], HG[1, 2], -HG[1, 0]]]
    )
    Khat_b, P_b = _bridge_effective(nm, Mb, Cb, Kb)
    return EffectiveMatrices(
        Khat_b=Khat_b,
        P_b=P_b,
        Khat_v=nm.effective(system.Mv, system.Cv, system.Kv),
        P_v=nm.blocks(system.Mv, system.Cv, system.Kv),
        Khat_v_tyres=nm.effective(system.Mv, system.Cv_tyres, system.Kv_tyres),
        P_v_tyres=nm.blocks(system.Mv, system.Cv_tyres, system.Kv_tyres),
        HG=HG,
        update=update,
    )


def _bridge_effective(nm, Mb, Cb, Kb) -> tuple:
    """K̂_b (CSC) and the predictor blocks P_b (CSR) of the bridge, shared by the systems
    that hold the same bridge matrices (:func:`vbi.coupling.system.assemble_system` gives
    every system of one bridge model the same objects) at the same Newmark constants;
    their arrays are read-only."""
    # the constants derive from these five alone
    key = (id(Mb), id(Cb), id(Kb), type(nm), nm.dt, nm.gamma, nm.beta, nm.alpha_m, nm.alpha_f)
    hit = _BRIDGE_EFFECTIVE.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], (Mb, Cb, Kb), strict=True)):
        return hit[1]
    out = (nm.effective(Mb, Cb, Kb).tocsc(), tuple(p.tocsr() for p in nm.blocks(Mb, Cb, Kb)))
    for m in (out[0], *out[1]):
        for part in (m.data, m.indices, m.indptr):
            part.flags.writeable = False
    if len(_BRIDGE_EFFECTIVE) >= 8:
        del _BRIDGE_EFFECTIVE[next(iter(_BRIDGE_EFFECTIVE))]
    _BRIDGE_EFFECTIVE[key] = ((Mb, Cb, Kb), out)
    return out


#: The bridge parts of the last effective matrices built, by the bridge matrices' identity
#: (held) and the Newmark constants.
_BRIDGE_EFFECTIVE: dict = {}


def contact_load(system: CoupledSystem, k: int, lam: np.ndarray) -> np.ndarray:
    """The generalised load (n,) of contact forces ``lam`` (N, compression +) at time index
    ``k``: −Σ N_iᵀ λ_i on the bridge, Gᵀ λ on the vehicles."""
    c = system.contact
    out = np.zeros(system.n)
    out[: system.nb] = -np.bincount(
        c.dofs[k].ravel(), weights=(c.w[k] * lam[:, None]).ravel(), minlength=system.nb
    )
    out[system.nb :] = system.G.T @ lam
    return out


def vehicle_inverse(eff: EffectiveMatrices, work=None) -> np.ndarray:
    """K̂_v⁻¹ of the vehicles without tyres (one Cholesky factorisation, counted in ``work``)."""
    nv = eff.Khat_v.shape[0]
    if nv == 0:
        return np.zeros((0, 0))
    factor = sla.cho_factor(eff.Khat_v, check_finite=False)
    inverse = sla.cho_solve(factor, np.eye(nv), check_finite=False)
    if work is not None:
        work.factorizations += 1
        work.solves += 1
    return inverse


def vehicle_kkt_inverse(
    system: CoupledSystem, eff: EffectiveMatrices, work=None
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of [[K̂_v, −G_rᵀ], [G_r, 0]] (grounded tyres, rigid contacts) and G_r."""
    nv = system.nv
    Gr = system.G[system.kind == CoupledSystem.RIGID]
    m = Gr.shape[0]
    K = np.zeros((nv + m, nv + m))
    K[:nv, :nv] = eff.Khat_v_tyres
    K[:nv, nv:] = -Gr.T
    K[nv:, :nv] = Gr
    if nv + m == 0:
        return K, Gr
    inverse = np.linalg.inv(K)
    if work is not None:
        work.factorizations += 1
    return inverse, Gr


@dataclass(frozen=True)
class LagrangeOperators:
    """What the Lagrange step needs that never changes during a run (built once).

    Attributes
    ----------
    solver : vbi.bridge.protocol.BridgeSolver
        The factor-once solver of the bridge's K̂_b = K + m0 M + a1 C.
    dense : bool
        Whether ``solver`` predicts by products with K̂_b⁻¹ (``predicts_by_inverse``).
    R : ndarray (n + n_w, 3n) or (n + n_w, 3 nv)
        Maps the state row [q, q̇, q̈] to the prediction q̄ and the vehicle rows
        V = −(G z̄ + ρ G h_z); without a held inverse only the vehicle columns are kept.
    const : ndarray (n + n_w,)
        The gravity part of the same prediction.
    Zg : ndarray (nv, n_w)
        K̂_v⁻¹ Gᵀ, the vehicles' response to unit contact forces.
    s_const : ndarray (n_w, n_w)
        The constant part diag(1/D) + G K̂_v⁻¹ Gᵀ of the contact matrix.
    rho : ndarray (n_w,)
        ct / D per wheel.
    HG : ndarray (2, 3)
        Coefficients of the known parts h, g of q̇₁, q̈₁ on [q₀, q̇₀, q̈₀].
    P_b : tuple of scipy.sparse.csr_matrix
        a0 M + a1 C, a2 M + a4 C, a3 M + a5 C of the bridge.
    force, keep, eye_force, load_force : ndarray
        Moving-force wheels: mask, complement, identity rows and their loads (N).
    blend : float
        r = αf/(1 − αf) of a generalised-α scheme (0 for plain Newmark).
    prior : ndarray (nv + n_w, n_w)
        r [K̂_v⁻¹ Gᵀ; −G K̂_v⁻¹ Gᵀ]: the change of the vehicles' part of the prediction and of
        the vehicle rows per unit contact force of the previous step (zero when ``blend`` is).
    effective : EffectiveMatrices
    factorizations : int
        Of the bridge solver and the vehicles.
    """

    solver: object
    dense: bool
    R: np.ndarray
    const: np.ndarray
    Zg: np.ndarray
    s_const: np.ndarray
    rho: np.ndarray
    HG: np.ndarray
    P_b: tuple
    force: np.ndarray
    keep: np.ndarray
    eye_force: np.ndarray
    load_force: np.ndarray
    blend: float
    prior: np.ndarray
    effective: EffectiveMatrices
    factorizations: int


def lagrange_operators(
    system: CoupledSystem, solver=None, work=None, effective: EffectiveMatrices | None = None
) -> LagrangeOperators:
    """Factor, invert and precompute everything of the Lagrange step that is constant.

    ``solver`` may be given (e.g. a dense one for lockstep marching); by default the bridge
    model's strategy (``system.effective_solver``). The vehicles' factorisation is counted in
    ``work``; the bridge solver counts its own.
    """
    nm = system.newmark
    nb, nv, n, n_w = system.nb, system.nv, system.n, system.n_wheels
    eff = effective_matrices(system) if effective is None else effective
    if solver is None:
        solver = system.effective_solver(eff.Khat_b)
    dense = bool(solver.predicts_by_inverse)
    own = Work() if work is None else work
    before = own.factorizations
    vinv = vehicle_inverse(eff, own)
    vfact = own.factorizations - before
    P_b, P_v = eff.P_b, eff.P_v
    rho = system.damping_share()
    G = system.G
    R = np.zeros((n + n_w, 3 * n if dense else 3 * nv))
    const = np.zeros(n + n_w)
    for j in range(3):
        vcols = slice(j * n + nb, (j + 1) * n) if dense else slice(j * nv, (j + 1) * nv)
        R[nb:n, vcols] = vinv @ P_v[j]
        R[n:, vcols] = -(G @ R[nb:n, vcols] + rho[:, None] * ((-nm.a1, -nm.a4, -nm.a5)[j] * G))
        if dense:
            R[:nb, j * n : j * n + nb] = solver.inverse @ P_b[j].toarray()
    const[nb:n] = vinv @ (nm.load_scale * system.gravity)
    const[n:] = -(G @ const[nb:n])
    Zg = vinv @ G.T
    blend = nm.load_blend
    force = system.kind == CoupledSystem.FORCE
    return LagrangeOperators(
        solver=solver,
        dense=dense,
        R=R,
        const=const,
        Zg=Zg,
        s_const=np.diag(system.compliance()) + G @ Zg,
        rho=rho,
        HG=eff.HG,
        P_b=P_b,
        force=force,
        keep=(~force).astype(float)[:, None],
        eye_force=np.diag(force.astype(float)),
        load_force=np.where(force, system.fixed_load, 0.0),
        blend=blend,
        prior=blend * np.vstack([Zg, -(G @ Zg)]),
        effective=eff,
        factorizations=solver.factorizations + vfact,
    )
