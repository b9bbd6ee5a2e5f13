"""Unilateral contact: a tyre transmits no tension, a wheel may fly and land again.

The contact law of a tyre (:mod:`vbi.coupling.system`) gives a force λ_i that is compressive
while the wheel is on the road. With ``contact: unilateral`` (the default) a wheel whose law
turns tensile leaves the road: its contact force is exactly zero and it flies on its own
dynamics until its law would be compressive again (it lands). With ``contact: bilateral`` the
law holds whatever its sign (the linear model of the literature).

In the Lagrange step the forces solve the small system ``S λ = rhs`` (one row per wheel); its
inverse ``H = S⁻¹`` is known before the step. With an *active set* A (wheels in contact) and
I = the airborne wheels, λ_I = 0 and ``S_AA λ_A = rhs_A``; the residual of an airborne wheel,
``r_I = rhs_I − (S λ)_I``, has the sign of its law (for a rigid contact: the penetration of
the road into the wheel). Both follow from H alone (no new factorisation):
``y_I = −H_II⁻¹ H_IA rhs_A``, ``λ_A = H_AA rhs_A + H_AI y_I``, ``r_I = rhs_I − y_I``.
The conditions λ_A ≥ 0, r_I ≤ 0 are a linear complementarity problem; it is solved by block
principal pivoting (drop every wheel in tension, re-admit every wheel whose law would be
compressive, repeat), with Murty's least-index single pivoting as the fallback, which is
finite for the P-matrices of these systems.
"""

from __future__ import annotations

import numpy as np

from vbi.coupling.errors import MarchFailed, MethodNotApplicable
from vbi.coupling.method import Option

__all__ = [
    "CONTACT_MODES",
    "CONTACT_OPTION",
    "active_set_solve",
    "refuse_lift_off",
]

#: The values of ``solver.contact``.
CONTACT_MODES = ("unilateral", "bilateral")


def _contact_mode(value) -> str | None:
    return None if value in CONTACT_MODES else "must be 'unilateral' or 'bilateral'"


#: The option every coupling method takes: ``contact`` (default ``unilateral``).
CONTACT_OPTION = Option("contact", "unilateral", _contact_mode)

_BLOCK_PIVOTS = 8


def _solve_set(H, rhs, active):
    """λ (λ_I = 0) and the residuals r of the wheels for the active set ``active``."""
    inactive = ~active
    if not inactive.any():
        return H @ rhs, np.zeros_like(rhs)
    lam = np.zeros_like(rhs)
    r = np.zeros_like(rhs)
    if not active.any():
        r[:] = rhs
        return lam, r
    A, I = np.flatnonzero(active), np.flatnonzero(inactive)
    hA = H[np.ix_(I, A)] @ rhs[A]
    yI = -np.linalg.solve(H[np.ix_(I, I)], hA)
    lam[A] = H[np.ix_(A, A)] @ rhs[A] + H[np.ix_(A, I)] @ yI
    r[I] = rhs[I] - yI
    return lam, r


def active_set_solve(
    H: np.ndarray, rhs: np.ndarray, free: np.ndarray, active: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Contact forces of one step with no tension at the ``free`` wheels.

    Parameters
    ----------
    H : ndarray (n_w, n_w)
        Inverse of the step's contact matrix S (all wheels in contact).
    rhs : ndarray (n_w,)
        Right-hand side of ``S λ = rhs``.
    free : ndarray of bool (n_w,)
        Wheels that may leave the road (tyres and rigid contacts; prescribed forces stay).
    active : ndarray of bool (n_w,)
        The first guess of the wheels in contact (the previous step's set).

    Returns
    -------
    lam : ndarray (n_w,)
        Contact forces (N, compression +); exactly 0 at the airborne wheels.
    active : ndarray of bool (n_w,)
        The wheels in contact.

    Raises
    ------
    MarchFailed
        If no consistent set is found (a contact matrix that is not a P-matrix).
    """
    active = active | ~free
    for _ in range(_BLOCK_PIVOTS):
        lam, r = _solve_set(H, rhs, active)
        new = np.where(active, lam >= 0.0, r > 0.0) | ~free
        if (new == active).all():
            return lam, active
        active = new
    for _ in range(2 ** min(len(rhs), 12) + 1):  # Murty: flip the first violated wheel only
        lam, r = _solve_set(H, rhs, active)
        bad = np.flatnonzero(free & np.where(active, lam < 0.0, r > 0.0))
        if not len(bad):
            return lam, active
        active = active.copy()
        active[bad[0]] = ~active[bad[0]]
    raise MarchFailed("no consistent set of wheels in contact was found in a step")


def refuse_lift_off(method: str, t: np.ndarray, force: np.ndarray, free: np.ndarray) -> None:
    """Raise :class:`MethodNotApplicable` if a bilateral-only method produced a tensile force.

    ``force`` (n_t, n_w) is the method's bilateral contact-force history, ``free`` the wheels
    that could leave the road; called only for ``contact: unilateral``.
    """
    tension = (force[:, free] < 0.0).any(axis=1)
    if tension.any():
        k = int(np.argmax(tension))
        raise MethodNotApplicable(
            f"coupling {method!r} supports bilateral contact only; a wheel lifts off at "
            f"t = {t[k]:.6g} s (use coupling: lagrange, or solver.contact: bilateral)",
            ("solver", "contact"),
        )
