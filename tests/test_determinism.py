"""Runs are deterministic: the same input gives bit-identical numbers every time.

Above ``DENSE_LIMIT`` DOFs the modes (and the Rayleigh damping built on them) come from
ARPACK, whose default Lanczos start vector is random; vbi fixes it. Two fresh processes are
compared, so that no cache (vbi keeps the last bridge models built) can hide a difference.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import scipy.sparse as sp

from vbi.bridge.modes import DENSE_LIMIT, natural_modes

_SCRIPT = """
import json, sys
from vbi.case import case_from_document
from vbi.config import Document
from vbi.simulate import simulate
doc = Document({
    "name": "det",
    "bridge": {"spans": [25.0], "supports": ["pinned", "pinned"], "elements_per_span": 1000,
               "section": {"E": 3.5e10, "I": 1.3901, "mass_per_length": 18358.0},
               "damping": {"ratio": 0.03}},
    "vehicles": [{"model": "quarter-car", "speed": 25.0, "start": -1.0}],
    "road": {"profile": "smooth"},
    "solver": {"dt": 0.002},
}, "det.yaml")
res = simulate(case_from_document(doc))
s = res.sensors[0]
print(json.dumps({"max": float(abs(s.deflection).max()), "sum": float(s.deflection.sum()),
                  "force": float(res.contact_force.sum())}))
"""


def _beam(n_el: int):
    """K, M of a pinned-pinned Euler-Bernoulli beam (w, θ per node), assembled here."""
    L, EI, m = 25.0, 1.0e10, 1.0e4
    h = L / n_el
    k = (
        EI
        / h**3
        * np.array(
            [
                [12, 6 * h, -12, 6 * h],
                [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                [-12, -6 * h, 12, -6 * h],
                [6 * h, 2 * h * h, -6 * h, 4 * h * h],
            ]
        )
    )
    me = (
        m
        * h
        / 420
        * np.array(
            [
                [156, 22 * h, 54, -13 * h],
                [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                [54, 13 * h, 156, -22 * h],
                [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
            ]
        )
    )
    n = 2 * (n_el + 1)
    rows, cols, kv, mv = [], [], [], []
    for e in range(n_el):
        idx = np.arange(2 * e, 2 * e + 4)
        rows += list(np.repeat(idx, 4))
        cols += list(np.tile(idx, 4))
        kv += list(k.ravel())
        mv += list(me.ravel())
    K = sp.csr_matrix((kv, (rows, cols)), shape=(n, n))
    M = sp.csr_matrix((mv, (rows, cols)), shape=(n, n))
    free = np.setdiff1d(np.arange(n), [0, n - 2])
    return K[free][:, free], M[free][:, free], L, EI, m


def test_sparse_modes_are_bit_identical_between_calls():
    K, M, L, EI, m = _beam(400)
    assert K.shape[0] > DENSE_LIMIT
    first = natural_modes(K, M, 6, method="sparse")
    second = natural_modes(K, M, 6, method="sparse")
    np.testing.assert_array_equal(first.frequencies_hz, second.frequencies_hz)
    np.testing.assert_array_equal(first.shapes, second.shapes)
    # and they are the beam's: f_n = n² π / (2 L²) sqrt(EI / m)
    exact = np.arange(1, 7) ** 2 * np.pi / (2 * L**2) * np.sqrt(EI / m)
    np.testing.assert_allclose(first.frequencies_hz, exact, rtol=1e-6)


def test_a_1000_element_crossing_is_identical_in_two_processes():
    outputs = [
        subprocess.run(
            [sys.executable, "-c", _SCRIPT], capture_output=True, text=True, check=True
        ).stdout
        for _ in range(2)
    ]
    first, second = (json.loads(o) for o in outputs)
    assert first == second
    assert first["max"] > 0
