"""The vehicle–bridge system before it is marched: constant blocks and contact data.

The generalised coordinates are ``q = [u, z]``: the bridge's free DOFs u (``nb``) followed by
the DOFs z of every vehicle (``nv``, vehicle after vehicle). Each wheel i carries a tyre
(spring ``kt``, damper ``ct``) between its vehicle DOF (``G_i z``) and a massless contact
point whose displacement is ``s_i = N_i(x_i) u + r_i`` on the bridge and ``r_i`` off it. The
contact force (compression positive) is

    λ_i = kt_i (s_i − G_i z) + ct_i (ṡ_i − G_i ż),  ṡ_i = N_i u̇ + ẋ_i N'_i u + ṙ_i,

the bridge feels ``−N_iᵀ λ_i`` and the vehicle ``+G_iᵀ λ_i``. A rigid contact (moving mass,
``kt = inf``) imposes ``G_i z = s_i`` instead, with λ_i its Lagrange multiplier; a moving
force has a prescribed λ_i. The blocks below never change during a run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from vbi.contact import ContactHistory
from vbi.integrate import NewmarkCoefficients
from vbi.memo import ByModel, read_only

__all__ = ["CoupledSystem", "assemble_system"]


@dataclass(frozen=True)
class CoupledSystem:
    """Constant matrices of bridge and vehicles, and the wheels' contact data.

    Attributes
    ----------
    Mb, Cb, Kb : scipy.sparse.csc_matrix
        Bridge mass (kg), damping (N s/m), stiffness (N/m) on the free DOFs.
    effective_solver : callable
        ``effective_solver(Khat) -> BridgeSolver``: the bridge model's solver strategy for
        its Newmark effective matrix (``Bridge.effective_solver``).
    Mv, Cv, Kv : ndarray (nv, nv)
        Vehicle matrices *without* the tyres (the tyres are in the contact law).
    Kv_tyres, Cv_tyres : ndarray (nv, nv)
        Vehicle matrices *with* the tyres grounded (the paper's form), for staggered schemes.
    G : ndarray (n_wheels, nv)
        Wheel maps: the displacement of the tyre's upper end is ``G @ z``.
    kt, ct : ndarray (n_wheels,)
        Tyre stiffness (N/m; inf for a rigid contact) and damping (N s/m).
    kind : ndarray of int (n_wheels,)
        ``TYRE``, ``RIGID`` or ``FORCE`` per wheel.
    fixed_load : ndarray (n_wheels,)
        Prescribed contact force of FORCE wheels (N, compression); 0 elsewhere.
    gravity : ndarray (nv,)
        Generalised gravity forces on the vehicle DOFs (N; negative down).
    contact : ContactHistory
        Positions, contact rows and road input at every time.
    newmark : NewmarkCoefficients
        Time step and Newmark constants.
    """

    Mb: sp.csc_matrix
    Cb: sp.csc_matrix
    Kb: sp.csc_matrix
    effective_solver: Callable
    Mv: np.ndarray
    Cv: np.ndarray
    Kv: np.ndarray
    Kv_tyres: np.ndarray
    Cv_tyres: np.ndarray
    G: np.ndarray
    kt: np.ndarray
    ct: np.ndarray
    kind: np.ndarray
    fixed_load: np.ndarray
    gravity: np.ndarray
    contact: ContactHistory
    newmark: NewmarkCoefficients

    TYRE = 0
    RIGID = 1
    FORCE = 2

    @property
    def nb(self) -> int:
        return self.Kb.shape[0]

    @property
    def nv(self) -> int:
        return self.Kv.shape[0]

    @property
    def n(self) -> int:
        return self.nb + self.nv

    @property
    def n_wheels(self) -> int:
        return len(self.kt)

    @property
    def n_steps(self) -> int:
        return len(self.contact.t) - 1

    def wheel_mask(self, kind: int) -> np.ndarray:
        return self.kind == kind

    def road_term(self) -> np.ndarray:
        """e_i(t) of the contact law divided by (kt + a1 ct): the road's share (m)."""
        c = self.contact
        kt = np.where(self.kind == self.TYRE, self.kt, 0.0)
        ct = np.where(self.kind == self.TYRE, self.ct, 0.0)
        d = self.tyre_dynamic_stiffness()
        with np.errstate(invalid="ignore", divide="ignore"):
            e = (kt * c.road + ct * c.road_rate) / np.where(d > 0, d, 1.0)
        return np.where(self.kind == self.RIGID, c.road, np.where(self.kind == self.TYRE, e, 0.0))

    def tyre_dynamic_stiffness(self) -> np.ndarray:
        """D_i = kt_i + a1 ct_i (N/m) for tyres; inf for rigid contacts; 0 for forces."""
        a1 = self.newmark.a1
        d = np.where(self.kind == self.TYRE, self.kt + a1 * self.ct, 0.0)
        return np.where(self.kind == self.RIGID, np.inf, d)

    def compliance(self) -> np.ndarray:
        """1/D_i (m/N): 0 for rigid contacts (and for forces, whose rows are replaced)."""
        d = self.tyre_dynamic_stiffness()
        with np.errstate(divide="ignore"):
            return np.where(self.kind == self.TYRE, 1.0 / np.where(d > 0, d, 1.0), 0.0)

    def damping_share(self) -> np.ndarray:
        """ρ_i = ct_i / D_i (s): how much of the tyre law is velocity (0 if rigid or force)."""
        d = self.tyre_dynamic_stiffness()
        return np.where(self.kind == self.TYRE, self.ct / np.where(d > 0, d, 1.0), 0.0)

    def contact_force(self, q: np.ndarray, qd: np.ndarray, step: int) -> np.ndarray:
        """Tyre-law contact forces (N, compression +) from a state at time index ``step``.

        Rigid contacts have no constitutive law: their entries are NaN (use the multipliers).
        """
        c = self.contact
        nb = self.nb
        u, ud = q[:nb], qd[:nb]
        dofs = c.dofs[step]
        s = (c.w[step] * u[dofs]).sum(1) + c.road[step]
        sd = (
            (c.w[step] * ud[dofs]).sum(1)
            + c.velocity[step] * (c.dw[step] * u[dofs]).sum(1)
            + c.road_rate[step]
        )
        zw = self.G @ q[nb:]
        zwd = self.G @ qd[nb:]
        lam = self.kt * (s - zw) + self.ct * (sd - zwd)
        lam = np.where(self.kind == self.FORCE, self.fixed_load, lam)
        return np.where(self.kind == self.RIGID, np.nan, lam)


def _block_diag(blocks: Sequence[np.ndarray], n: int) -> np.ndarray:
    if not blocks:
        return np.zeros((0, 0))
    out = sla.block_diag(*blocks) if n else np.zeros((0, 0))
    return np.asarray(out, dtype=float)


def assemble_system(
    bridge,
    vehicles: Sequence,
    contact: ContactHistory,
    newmark: NewmarkCoefficients,
    gravity: float,
) -> CoupledSystem:
    """Collect the constant blocks of ``bridge`` and ``vehicles`` for a run.

    Parameters
    ----------
    bridge : vbi.bridge.protocol.Bridge
    vehicles : sequence of vbi.vehicle.VehicleModel
        In the order their wheels appear in ``contact``.
    contact : ContactHistory
    newmark : NewmarkCoefficients
    gravity : float
        Acceleration of gravity (m/s²).
    """
    key = (id(bridge), tuple(id(v) for v in vehicles), float(gravity))
    hit = _BLOCKS.get(key)
    fresh = hit is None or hit[0] is not bridge
    if fresh or any(a is not b for a, b in zip(hit[1], vehicles, strict=True)):
        hit = (bridge, tuple(vehicles), _constant_blocks(bridge, vehicles, gravity))
        if len(_BLOCKS) >= 16:
            del _BLOCKS[next(iter(_BLOCKS))]
        _BLOCKS[key] = hit
    return CoupledSystem(**hit[2], contact=contact, newmark=newmark)


#: The constant blocks of the last bridge and vehicle models assembled (models are
#: immutable: the runs of a study that share them share their blocks, read-only).
_BLOCKS: dict = {}


def _csc_blocks(bridge) -> tuple[sp.csc_matrix, sp.csc_matrix, sp.csc_matrix]:
    mats = tuple(sp.csc_matrix(m) for m in (bridge.M, bridge.C, bridge.K))
    for m in mats:
        read_only(m.data, m.indices, m.indptr)
    return mats


#: M, C, K of a bridge model as CSC matrices, the same objects (read-only) for every system
#: of one bridge model: runs with their own vehicles (traffic events) share them, and what is
#: built of them alone (:func:`vbi.coupling.effective.effective_matrices`).
_bridge_blocks = ByModel(_csc_blocks)


def _constant_blocks(bridge, vehicles: Sequence, gravity: float) -> dict:
    sizes = [v.M.shape[0] for v in vehicles]
    nv = int(sum(sizes))
    n_wheels = sum(v.n_wheels for v in vehicles)
    G = np.zeros((n_wheels, nv))
    kt = np.zeros(n_wheels)
    ct = np.zeros(n_wheels)
    kind = np.zeros(n_wheels, dtype=int)
    fixed = np.zeros(n_wheels)
    Kt_blocks, Ct_blocks, K0_blocks, C0_blocks = [], [], [], []
    grav = []
    row = col = 0
    for v in vehicles:
        n, m = v.M.shape[0], v.n_wheels
        K = np.asarray(v.K, float)
        C = np.asarray(v.C, float)
        K0, C0 = K.copy(), C.copy()
        if n == 0:  # a moving force: no DOFs, prescribed loads
            kind[row : row + m] = CoupledSystem.FORCE
            fixed[row : row + m] = v.static_wheel_loads(gravity)
        else:
            wm = np.asarray(v.wheel_map, float)
            G[row : row + m, col : col + n] = wm
            for i in range(m):
                k_i, c_i = float(v.tyre_k[i]), float(v.tyre_c[i])
                if np.isinf(k_i):
                    kind[row + i] = CoupledSystem.RIGID
                    kt[row + i] = np.inf
                else:
                    kt[row + i], ct[row + i] = k_i, c_i
                    K0 -= k_i * np.outer(wm[i], wm[i])
                    C0 -= c_i * np.outer(wm[i], wm[i])
            ct[row : row + m] = np.where(
                kind[row : row + m] == CoupledSystem.RIGID, 0.0, ct[row : row + m]
            )
        Kt_blocks.append(K)
        Ct_blocks.append(C)
        K0_blocks.append(K0)
        C0_blocks.append(C0)
        grav.append(np.asarray(v.gravity_load(gravity), float) if n else np.zeros(0))
        row += m
        col += n
    Mv = _block_diag([np.asarray(v.M, float) for v in vehicles], nv)
    Mb, Cb, Kb = _bridge_blocks(bridge)
    blocks = dict(
        Mb=Mb,
        Cb=Cb,
        Kb=Kb,
        effective_solver=bridge.effective_solver,
        Mv=Mv,
        Cv=_block_diag(C0_blocks, nv),
        Kv=_block_diag(K0_blocks, nv),
        Kv_tyres=_block_diag(Kt_blocks, nv),
        Cv_tyres=_block_diag(Ct_blocks, nv),
        G=G,
        kt=kt,
        ct=ct,
        kind=kind,
        fixed_load=fixed,
        gravity=np.concatenate(grav) if grav else np.zeros(0),
    )
    for value in blocks.values():
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return blocks
