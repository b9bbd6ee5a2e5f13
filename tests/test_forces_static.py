"""Internal forces recovered from element end forces against closed-form statics.

Point loads and axle groups anywhere (inside elements, at nodes, over supports) on simply
supported, continuous (three-moment equation) and fixed beams, coarse meshes included: the
moment, shear and reactions at every node and at points inside elements equal the closed form
to 1e-9 relative (of the largest value of each quantity).
"""

from __future__ import annotations

import numpy as np
import pytest

from vbi.bridge import build_bridge
from vbi.input import BeamSpec

SECTION = {"E": 3.5e10, "I": 1.3901, "mass_per_length": 18358.0}
P = 1.0e5  # N, downward
RTOL = 1e-9


def beam(spans, supports, n):
    spec = BeamSpec(spans=spans, supports=supports, elements_per_span=n, section=SECTION)
    return build_bridge(spec)


def support_moments(spans, loads):
    """Support moments (sagging +) of a continuous beam pinned at every support, by the
    three-moment equation, under downward point loads [(x, P)]."""
    spans = np.asarray(spans, float)
    xs = np.concatenate([[0.0], np.cumsum(spans)])
    n = len(spans)
    if n == 1:
        return np.zeros(2)
    A = np.zeros((n - 1, n - 1))
    rhs = np.zeros(n - 1)
    for i in range(1, n):  # interior support i between span i-1 (left) and span i (right)
        Ll, Lr = spans[i - 1], spans[i]
        r = i - 1
        A[r, r] = 2 * (Ll + Lr)
        if r > 0:
            A[r, r - 1] = Ll
        if r < n - 2:
            A[r, r + 1] = Lr
        for x, p in loads:
            if xs[i - 1] <= x <= xs[i]:
                a = x - xs[i - 1]
                rhs[r] -= p * a * (Ll**2 - a**2) / Ll
            if xs[i] <= x <= xs[i + 1]:
                b = xs[i + 1] - x
                rhs[r] -= p * b * (Lr**2 - b**2) / Lr
    m = np.linalg.solve(A, rhs)
    return np.concatenate([[0.0], m, [0.0]])


def closed_form(spans, loads, x, end_moments=None):
    """(moment, shear just right of x) at points x of a beam whose span ends carry the
    support moments (three-moment equation or given), under downward point loads."""
    spans = np.asarray(spans, float)
    xs = np.concatenate([[0.0], np.cumsum(spans)])
    Ms = support_moments(spans, loads) if end_moments is None else np.asarray(end_moments)
    x = np.asarray(x, float)
    M, V = np.zeros_like(x), np.zeros_like(x)
    for j, xj in enumerate(x):
        i = min(np.searchsorted(xs, xj, side="right") - 1, len(spans) - 1)
        L, x0 = spans[i], xs[i]
        s = xj - x0
        # simply supported span under its loads, plus the linear support-moment line
        m = Ms[i] * (1 - s / L) + Ms[i + 1] * s / L
        v = (Ms[i + 1] - Ms[i]) / L
        for xp, p in loads:
            if x0 <= xp <= x0 + L and not (xp == x0 + L and i < len(spans) - 1):
                a = xp - x0
                ra = p * (L - a) / L
                m += ra * s - (p * (s - a) if s > a else 0.0)
                v += ra - (p if (s > a or (s == a and xj != xs[-1])) else 0.0)
        M[j], V[j] = m, v
    return M, V


def recovered(bridge, quantity, x, loads):
    xp = np.array([p[0] for p in loads])
    F = -np.array([p[1] for p in loads])  # upward
    u = bridge.static_solve(xp, F)
    r = bridge.recovery(x, quantity)
    return r.displacement @ u + r.loads(xp) @ F


def assert_close(got, want):
    scale = np.max(np.abs(want))
    np.testing.assert_allclose(got, want, rtol=0, atol=RTOL * scale)


def truck(front, spacing=(4.3, 1.3), loads=(0.5 * P, P, P)):
    out, x = [], front
    for k, p in enumerate(loads):
        out.append((x, p))
        if k < len(spacing):
            x -= spacing[k]
    return out


CASES = {
    "ss-inside": ((25.0,), 4, [(3.3, P)]),
    "ss-node": ((25.0,), 4, [(6.25, P)]),
    "ss-ends": ((25.0,), 10, [(0.0, P), (25.0, 0.3 * P), (11.1, P)]),
    "ss-axles": ((25.0,), 10, truck(14.2)),
    "cont2-inside": ((25.0, 25.0), 4, [(8.0, P), (31.7, 0.6 * P)]),
    "cont2-over-support": ((25.0, 25.0), 4, [(25.0, P), (40.1, P)]),
    "cont3-axles": ((30.0, 40.0, 30.0), 10, truck(33.9, (4.0, 1.3, 6.0), (P, P, 0.7 * P, P))),
    "cont3-coarse": ((30.0, 40.0, 30.0), 4, [(12.34, P), (70.0, P), (85.5, 2 * P)]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_moment_and_shear_equal_statics_at_nodes_and_inside_elements(name):
    spans, n, loads = CASES[name]
    bridge = beam(spans, ["pinned"] * (len(spans) + 1), n)
    L = bridge.length
    x = np.unique(np.concatenate([bridge.node_x, np.linspace(0, L, 37), [p[0] for p in loads]]))
    M, V = closed_form(spans, loads, x)
    assert_close(recovered(bridge, "moment", x, loads), M)
    assert_close(recovered(bridge, "shear", x, loads), V)


@pytest.mark.parametrize("name", sorted(CASES))
def test_reactions_equal_statics(name):
    spans, n, loads = CASES[name]
    bridge = beam(spans, ["pinned"] * (len(spans) + 1), n)
    xs = np.asarray(bridge.support_x)
    Ms = support_moments(spans, loads)
    want = np.array([float(sum(p for xp, p in loads if xp == xj)) for xj in xs])  # on it
    for i, L in enumerate(spans):  # each span's end shears, loads strictly inside it
        inside = [(xp - xs[i], p) for xp, p in loads if xs[i] < xp < xs[i + 1]]
        v0 = (Ms[i + 1] - Ms[i]) / L + sum(p * (L - a) / L for a, p in inside)
        want[i] += v0
        want[i + 1] += sum(p for _, p in inside) - v0
    got = recovered(bridge, "reaction", xs, loads)
    total = sum(p for _, p in loads)
    assert abs(got.sum() - total) <= RTOL * total  # equilibrium
    assert_close(got, want)


def test_reactions_at_points_off_a_support_are_undefined():
    bridge = beam((25.0,), ("pinned", "pinned"), 10)
    r = bridge.recovery([0.0, 12.5, 25.0], "reaction")
    assert r.defined.tolist() == [True, False, True]


@pytest.mark.parametrize("n", [4, 10])
@pytest.mark.parametrize("a", [3.3, 12.5, 17.0])
def test_fixed_beam_against_the_fixed_end_moments(n, a):
    L = 25.0
    bridge = beam((L,), ("fixed", "fixed"), n)
    b = L - a
    ends = (-P * a * b**2 / L**2, -P * a**2 * b / L**2)
    x = np.unique(np.concatenate([bridge.node_x, np.linspace(0, L, 23)]))
    M, V = closed_form((L,), [(a, P)], x, end_moments=ends)
    assert_close(recovered(bridge, "moment", x, [(a, P)]), M)
    assert_close(recovered(bridge, "shear", x, [(a, P)]), V)


def test_both_sides_of_a_node_agree_and_the_shear_is_taken_right_of_a_load_on_it():
    bridge = beam((25.0,), ("pinned", "pinned"), 4)
    x = np.array([6.25])
    # a load exactly on the node: the shear reported is V(x+) = R_A - P
    V = recovered(bridge, "shear", x, [(6.25, P)])
    assert V[0] == pytest.approx(0.75 * P - P, rel=1e-12)
    # a load elsewhere: the element on either side gives the same moment (M continuous)
    M_right = recovered(bridge, "moment", x, [(3.0, P)])
    M_left = recovered(bridge, "moment", x - 1e-12, [(3.0, P)])
    assert M_right[0] == pytest.approx(M_left[0], rel=1e-9)


def test_curvature_is_the_recovered_moment_over_EI():
    bridge = beam((25.0,), ("pinned", "pinned"), 10)
    x = np.array([5.0, 12.5])
    EI = SECTION["E"] * SECTION["I"]
    k = recovered(bridge, "curvature", x, [(7.7, P)])
    np.testing.assert_allclose(k * EI, recovered(bridge, "moment", x, [(7.7, P)]), rtol=1e-12)
