"""A march that diverged is a failed march, never a result.

A linear march blows up when its time step exceeds the stability limit of a conditionally
stable Newmark scheme, or when the model is far outside anything a linear model describes
(a deck of almost no stiffness, a vehicle heavier than the bridge can carry by orders of
magnitude). Its histories then grow geometrically until they overflow. :func:`check_march`
finds the first step where the state is not finite, or a contact force exceeds
:data:`FORCE_BOUND` times the vehicles' total weight (no road vehicle's wheel sees more than a
few times its static load), and raises :class:`~vbi.coupling.errors.MarchFailed` saying what
diverged and when; the pipeline turns that into a failed run (exit 1).
"""

from __future__ import annotations

import numpy as np

from vbi.coupling.errors import MarchFailed

__all__ = [
    "FORCE_BOUND",
    "check_march",
    "divergence_message",
    "first_divergence",
    "force_scale",
]

#: A contact force above this many times the vehicles' total weight means unbounded growth.
FORCE_BOUND = 1e3


def force_scale(initial_forces: np.ndarray) -> float:
    """The vehicles' total weight (N) from the contact forces at t = 0 (at least 1 N)."""
    return max(float(np.nansum(np.abs(initial_forces))), 1.0)


def first_divergence(state: np.ndarray, forces: np.ndarray, scale: float) -> tuple[int, str] | None:
    """(step, reason) of the first step of a history that diverged, or None.

    Parameters
    ----------
    state : ndarray (n_t, 3, n)
        Displacements, velocities, accelerations.
    forces : ndarray (n_t, n_wheels)
        Contact forces (N); NaN entries (no constitutive force) are ignored.
    scale : float
        The vehicles' total weight (N).
    """
    n_t = len(forces)
    flat = state.reshape(n_t, -1)
    finite = np.isfinite(flat).all(axis=1)
    with np.errstate(invalid="ignore"):
        bounded = ~(np.abs(forces) > FORCE_BOUND * scale).any(axis=1)
    bad = ~(finite & bounded)
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    if not finite[k]:
        return k, "non-finite displacements, velocities or accelerations"
    peak = float(np.nanmax(np.abs(forces[k])))
    return k, (
        f"a contact force of {peak:.3g} N, more than {FORCE_BOUND:g} times the vehicles' "
        f"weight ({scale:.4g} N)"
    )


def divergence_message(t: np.ndarray, k: int, reason: str) -> str:
    """What a :class:`MarchFailed` says of a march that diverged at step ``k``."""
    return (
        f"the march diverged at t = {t[k]:.6g} s (step {k} of {len(t) - 1}): {reason}; "
        "the time step may exceed the stability limit of the Newmark scheme, or the model is "
        "far outside the range of a linear model (e.g. a rigid contact on a rough road)"
    )


def check_march(
    t: np.ndarray, state: np.ndarray, forces: np.ndarray, scale: float, lo: int = 0
) -> None:
    """Raise :class:`MarchFailed` if the history diverged (see :func:`first_divergence`);
    ``state`` and ``forces`` may be a chunk, the steps lo, lo + 1, ... of the march."""
    found = first_divergence(state, forces, scale)
    if found is None:
        return
    k, reason = found
    raise MarchFailed(divergence_message(t, lo + k, reason))
