"""The vehicle as the crossing sees it: M z̈ + C ż + K z = f, with its wheels.

Sign conventions: DOFs positive upward (rotations: pitch nose-up, roll left-side-up); forces on
DOFs positive upward; wheel (contact) loads positive in compression. K and C contain the tyres as
springs and dampers from each wheel DOF to a fixed ground, as in the seed paper (eq. 18), so that
on a road of elevation r under wheel j the tyre adds ``kt_j r_j + ct_j ṙ_j`` to row
``wheel_dof[j]`` of f (eq. 26). A tyre of stiffness ``inf`` is a rigid contact (the moving mass):
its DOF equals the contact point's displacement and its tyre is not in K.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

__all__ = ["STANDARD_GRAVITY", "VehicleModel"]

#: Gravity used by the command line and as the default [m/s²].
STANDARD_GRAVITY = 9.81


def _frozen(a, dtype=float) -> np.ndarray:
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """A linear vehicle model on its tyres.

    Attributes
    ----------
    name, kind : str
        The vehicle's name and kind ("articulated", "rigid", "quarter-car", "sprung-mass",
        "moving-mass", "moving-force").
    dimensions : int
        2 (planar) or 3 (with roll, two wheels per axle).
    offset : float
        Distance of this vehicle's front axle behind the lead vehicle's front axle [m]
        (0 for the lead; a towed trailer's drawbar distance otherwise).
    dof_names : tuple of str
        The DOFs in order: y_T, theta_T, beta_T, theta_S, beta_S (those that exist), then one
        vertical DOF per wheel (y_1, y_2, ... in 2D; y_1L, y_1R, ... in 3D).
    M, C, K : ndarray (n, n)
        Mass [kg, kg m, kg m²], damping and stiffness matrices, symmetric, tyres included.
    wheel_dof : ndarray of int (n_wheels,)
        DOF at each tyre's upper end; −1 for a moving force (no DOFs).
    wheel_map : ndarray (n_wheels, n)
        Wheel displacements = ``wheel_map @ z`` [m].
    wheel_offset : ndarray (n_wheels,)
        Distance of each wheel behind the front axle [m], ≥ 0.
    wheel_lateral : ndarray (n_wheels,)
        Lateral position of each wheel (tyre contact), positive left [m]; 0 in 2D.
    wheel_side : tuple of {"left", "right", None}
        Side of each wheel (None in 2D).
    wheel_axle : ndarray of int (n_wheels,)
        Axle index of each wheel, front to rear.
    tyre_k, tyre_c : ndarray (n_wheels,)
        Tyre stiffness [N/m] (``inf`` = rigid contact) and damping [N s/m] of each wheel.
    axle_offsets : ndarray (n_axles,)
        Distance of each axle behind the front axle [m].
    mass : float
        Total mass [kg] (0 for a moving force).
    weights : ndarray (n,)
        Σ m g over the masses: the gravity load is ``−g weights`` [kg per unit z].
    fixed_loads : ndarray or None
        The given wheel loads of a moving force [N, compression positive]; None otherwise.
    """

    name: str
    kind: str
    dimensions: int
    dof_names: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    wheel_dof: np.ndarray
    wheel_map: np.ndarray
    wheel_offset: np.ndarray
    wheel_lateral: np.ndarray
    wheel_side: tuple[str | None, ...]
    wheel_axle: np.ndarray
    tyre_k: np.ndarray
    tyre_c: np.ndarray
    axle_offsets: np.ndarray
    mass: float
    weights: np.ndarray
    offset: float = 0.0
    fixed_loads: np.ndarray | None = field(default=None)
    #: static states by g, and the natural frequencies (the model is immutable; a study
    #: builds it once per process)
    _statics: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        for name in (
            "M",
            "C",
            "K",
            "wheel_map",
            "wheel_offset",
            "wheel_lateral",
            "tyre_k",
            "tyre_c",
            "axle_offsets",
            "weights",
        ):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        for name in ("wheel_dof", "wheel_axle"):
            object.__setattr__(self, name, _frozen(getattr(self, name), dtype=int))
        if self.fixed_loads is not None:
            object.__setattr__(self, "fixed_loads", _frozen(self.fixed_loads))
        object.__setattr__(self, "dof_names", tuple(self.dof_names))
        object.__setattr__(self, "wheel_side", tuple(self.wheel_side))

    # ------------------------------------------------------------------ sizes

    @property
    def n_dofs(self) -> int:
        """Number of DOFs n."""
        return len(self.dof_names)

    @property
    def n_wheels(self) -> int:
        """Number of wheels (tyre contacts)."""
        return len(self.wheel_dof)

    @property
    def n_axles(self) -> int:
        """Number of axles."""
        return len(self.axle_offsets)

    @property
    def rigid_contact(self) -> np.ndarray:
        """Whether each wheel's contact is rigid (tyre_k = inf)."""
        return np.isinf(self.tyre_k)

    def _free(self) -> np.ndarray:
        """DOFs not held by a rigid contact."""
        free = np.ones(self.n_dofs, dtype=bool)
        free[self.wheel_dof[self.rigid_contact & (self.wheel_dof >= 0)]] = False
        return free

    # ------------------------------------------------------------------ statics

    def gravity_load(self, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Generalised gravity forces on the DOFs [N, N m] (negative: downward).

        Parameters
        ----------
        g : float
            Gravitational acceleration [m/s²].
        """
        return -g * self.weights

    def static_state(self, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Displacements z0 [m, rad] at rest under gravity on a flat rigid road (r = 0)."""
        key = float(g)
        if key not in self._statics:
            z = self._static_state(g)
            z.flags.writeable = False
            self._statics[key] = z
        return self._statics[key].copy()

    def _static_state(self, g: float) -> np.ndarray:
        z = np.zeros(self.n_dofs)
        free = self._free()
        if free.any():
            K = self.K[np.ix_(free, free)]
            z[free] = scipy.linalg.solve(K, self.gravity_load(g)[free], assume_a="pos")
        return z

    def static_wheel_loads(self, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Wheel loads at rest on a flat rigid road [N], compression positive.

        They sum to :meth:`gross_weight`. A moving force returns its given loads, whatever g.
        """
        if self.fixed_loads is not None:
            return np.array(self.fixed_loads)
        z = self.static_state(g)
        loads = np.empty(self.n_wheels)
        rigid = self.rigid_contact
        loads[~rigid] = -self.tyre_k[~rigid] * (self.wheel_map[~rigid] @ z)
        reaction = self.K @ z - self.gravity_load(g)  # force the ground exerts, upward
        loads[rigid] = reaction[self.wheel_dof[rigid]]
        return loads

    def static_axle_loads(self, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """Static loads per axle (its wheels summed) [N], compression positive."""
        return np.bincount(self.wheel_axle, self.static_wheel_loads(g), minlength=self.n_axles)

    def gross_weight(self, g: float = STANDARD_GRAVITY) -> float:
        """Total weight [N]: g × total mass (a moving force: the sum of its loads)."""
        if self.fixed_loads is not None:
            return float(np.sum(self.fixed_loads))
        return g * self.mass

    # ------------------------------------------------------------------ dynamics

    def frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies on a rigid road [Hz], ascending.

        DOFs held by a rigid contact are fixed; a moving force or mass has none.
        """
        if "frequencies" not in self._statics:  # the model is immutable: once
            f = self._frequencies_hz()
            f.flags.writeable = False
            self._statics["frequencies"] = f
        return self._statics["frequencies"].copy()

    def _frequencies_hz(self) -> np.ndarray:
        free = self._free()
        if not free.any():
            return np.zeros(0)
        eig = scipy.linalg.eigh(
            self.K[np.ix_(free, free)], self.M[np.ix_(free, free)], eigvals_only=True
        )
        return np.sqrt(np.clip(eig, 0.0, None)) / (2 * np.pi)
