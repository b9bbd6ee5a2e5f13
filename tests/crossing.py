"""Shared helpers of the crossing tests: cases from dicts, closed forms."""

from __future__ import annotations

import copy

import numpy as np

from vbi.case import Case, case_from_document
from vbi.config import Document

#: The ss-25m bridge, undamped, inline (E Pa, I m^4, mass kg/m).
SS25 = {
    "spans": [25.0],
    "supports": ["pinned", "pinned"],
    "elements_per_span": 40,
    "section": {"E": 3.5e10, "I": 1.3901, "mass_per_length": 18358.0},
}

#: The Yang & Yau (1997) benchmark bridge, undamped.
YANG_YAU = {
    "spans": [25.0],
    "supports": ["pinned", "pinned"],
    "elements_per_span": 40,
    "section": {"E": 2.87e9, "I": 2.9, "mass_per_length": 2303.0},
}


def make_case(bridge=None, vehicles=None, road=None, solver=None, output=None, **top) -> Case:
    """A validated case from plain data (defaults: ss-25m undamped, smooth road)."""
    data = {
        "name": top.pop("name", "test"),
        "bridge": copy.deepcopy(bridge if bridge is not None else SS25),
        "vehicles": copy.deepcopy(vehicles),
        "road": copy.deepcopy(road if road is not None else {"profile": "smooth"}),
        "solver": copy.deepcopy(solver or {}),
        "output": copy.deepcopy(
            output if output is not None else {"sensors": [{"name": "midspan", "x": 12.5}]}
        ),
        **top,
    }
    return case_from_document(Document(data, "<test case>"))


def moving_force(load: float, x: float = 0.0) -> dict:
    return {"kind": "moving-force", "axles": [{"x": x, "load": load}]}


def fryba_deflection(
    x: float, t: np.ndarray, L: float, EI: float, mu: float, P: float, v: float, n_modes: int = 199
) -> np.ndarray:
    """Deflection (m, positive up) of an undamped simply supported beam under a constant force
    P (N, downward) entering at x = 0 at t = 0 with speed v (Frýba 1972, eq. 1.24), valid
    while the force is on the beam. The resonant term (α = j) is taken in its limit."""
    omega1 = (np.pi / L) ** 2 * np.sqrt(EI / mu)
    omega = np.pi * v / L
    alpha = omega / omega1
    w0 = 2 * P * L**3 / (np.pi**4 * EI)
    t = np.asarray(t, float)[None, :]
    j = np.arange(1, n_modes + 1, dtype=float)[:, None]
    shape = np.sin(j * np.pi * x / L)
    denom = j**2 * (j**2 - alpha**2)
    resonant = np.isclose(j, alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        term = (np.sin(j * omega * t) - alpha / j * np.sin(j**2 * omega1 * t)) / denom
    limit = (np.sin(j * omega * t) - j * omega * t * np.cos(j * omega * t)) / (2 * j**4)
    term = np.where(resonant, limit, term)
    return -(w0 * shape * term).sum(axis=0)


def assert_same_march(reference, other, tol=(1e-10, 1e-10, 1e-8), force_tol=1e-10) -> None:
    """Two marches of one system equal up to round-off: contact forces within ``force_tol``
    and q, q̇, q̈ within ``tol`` of each quantity's largest value, and the same steps with a
    wheel in flight (force exactly 0)."""
    scale = np.abs(reference.contact_force).max()
    np.testing.assert_allclose(
        other.contact_force, reference.contact_force, rtol=0, atol=force_tol * scale
    )
    np.testing.assert_array_equal(other.contact_force == 0.0, reference.contact_force == 0.0)
    for j, t in enumerate(tol):
        scale = np.abs(reference.state[:, j]).max()
        np.testing.assert_allclose(other.state[:, j], reference.state[:, j], rtol=0, atol=t * scale)
