"""The result of marching a coupled system in time, common to every coupling method."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["March", "new_history"]


@dataclass(frozen=True)
class March:
    """Time histories of a run.

    Attributes
    ----------
    method : str
        Name of the coupling method.
    t : ndarray (n_t,)
        Times (s).
    state : ndarray (n_t, 3, n) or None
        Per time: generalised displacements, velocities and accelerations ``q, q̇, q̈``
        (bridge DOFs first, then vehicle DOFs); None when the march handed its histories to a
        sink chunk by chunk (:mod:`vbi.coupling.stream`).
    contact_force : ndarray (n_t, n_wheels) or None
        Contact forces (N, compression positive); None as ``state``.
    factorizations : int
        Matrix factorisations performed.
    iterations : ndarray of int (n_steps,) or None
        Coupling iterations per step (iterative methods), or None.
    stats : dict
        What results record as ``march_<key>``: ``bridge_solver``, ``sweeps``,
        ``unconverged_steps``, ``lockstep`` (as the method has them).
    solves : int
        Linear solves performed (calls of a factor).
    warnings : tuple of str
        The method's own warnings (e.g. steps or sweeps that did not converge).
    sweeps : int or None
        Whole-history sweeps (iterative-history), else None.
    """

    method: str
    t: np.ndarray
    state: np.ndarray | None
    contact_force: np.ndarray | None
    factorizations: int
    iterations: np.ndarray | None = None
    stats: dict = field(default_factory=dict)
    solves: int = 0
    warnings: tuple[str, ...] = ()
    sweeps: int | None = None

    @property
    def q(self) -> np.ndarray:
        return self.state[:, 0]

    @property
    def qd(self) -> np.ndarray:
        return self.state[:, 1]

    @property
    def qdd(self) -> np.ndarray:
        return self.state[:, 2]


def new_history(n_t: int, n: int, n_wheels: int, q0, qd0, qdd0, lam0):
    """Preallocated state (n_t, 3, n) and contact-force (n_t, n_wheels) arrays, row 0 set."""
    state = np.empty((n_t, 3, n))
    state[0, 0], state[0, 1], state[0, 2] = q0, qd0, qdd0
    lam = np.empty((n_t, n_wheels))
    lam[0] = lam0
    return state, lam
