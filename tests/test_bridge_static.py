"""Static solutions under point loads against beam theory; convergence of the recovered
bending moment and shear with the observed rates asserted."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from vbi.bridge import build_bridge
from vbi.input import BeamSpec

E, I, MU = 3.5e10, 1.3901, 18358.0
EI = E * I
SECTION = {"E": E, "I": I, "mass_per_length": MU}
P = 1.0e5  # N


def beam(spans, supports, n, extra=(), section=SECTION):
    spec = BeamSpec(spans=spans, supports=supports, elements_per_span=n, section=section)
    return build_bridge(spec, extra_nodes=extra)


def simple_span_deflection(x, a, L):
    """Deflection (m, up) of a simple span under a downward P at a (beam tables)."""
    b = L - a
    left = -P * b * x * (L**2 - b**2 - x**2) / (6 * EI * L)
    right = -P * a * (L - x) * (L**2 - a**2 - (L - x) ** 2) / (6 * EI * L)
    return np.where(x <= a, left, right)


def test_midspan_deflection_is_pl3_over_48ei():
    L = 25.0
    bridge = beam((L,), ("pinned", "pinned"), 40)
    u = bridge.static_solve([L / 2], [-P])
    w = bridge.operator([L / 2], "deflection") @ u
    # Hermite elements are nodally exact for point loads: round-off only
    assert w[0] == pytest.approx(-P * L**3 / (48 * EI), rel=1e-10)


def test_deflection_exact_outside_the_loaded_element():
    L, a = 25.0, 8.3  # load inside an element
    bridge = beam((L,), ("pinned", "pinned"), 20)
    u = bridge.static_solve([a], [-P])
    h = L / 20
    x = np.linspace(0, L, 401)
    x = x[np.abs(x - a) > h]  # outside the loaded element the exact field is a cubic
    w = bridge.operator(x, "deflection") @ u
    np.testing.assert_allclose(w, simple_span_deflection(x, a, L), rtol=1e-9, atol=1e-15)
    # moments there are exact too: M = P b x / L left of the load
    m = bridge.operator([2.5, 20.0], "moment") @ u
    exact = [P * (L - a) * 2.5 / L, P * a * (L - 20.0) / L]
    np.testing.assert_allclose(m, exact, rtol=1e-8)


def test_reactions_equilibrium_and_shear():
    L = 25.0
    bridge = beam((L,), ("pinned", "pinned"), 40)
    u = bridge.static_solve([L / 2], [-P])
    v = bridge.operator([1.0, 24.0], "shear") @ u
    # V = dM/dx: +P/2 left of a central downward load, −P/2 right of it
    np.testing.assert_allclose(v, [P / 2, -P / 2], rtol=1e-8)


@pytest.mark.parametrize("a", [6.0, 12.5, 17.2])
def test_two_span_support_moment_against_the_three_moment_equation(a):
    L = 25.0
    bridge = beam((L, L), ("pinned",) * 3, 40, extra=(a,))
    u = bridge.static_solve([a], [-P])
    m_support = (bridge.operator([L], "moment") @ u)[0]
    # Clapeyron with M_A = M_C = 0, equal spans: 4 L M_B = −6 EI θ_B, where
    # θ_B = P a (L² − a²)/(6 EI L) is the end rotation of the loaded simple span
    exact = -P * a * (L**2 - a**2) / (4 * L**2)
    assert m_support == pytest.approx(exact, rel=1e-8)
    # the same moment from the left of the pier (w'' continuous where no load acts)
    left = (bridge.operator([L - 1e-9], "moment") @ u)[0]
    assert left == pytest.approx(exact, rel=1e-6)
    # and loading the mirror position in span 2 gives the same moment (symmetry)
    mirror = bridge.static_solve([2 * L - a], [-P])
    assert (bridge.operator([L], "moment") @ mirror)[0] == pytest.approx(exact, rel=1e-8)


def test_stepped_cantilever_tip_deflection():
    # unit-load method: δ = P/(3EI1) (L³ − (L−c)³) + P/(3EI2) (L−c)³
    L, c = 12.0, 5.0
    EI2 = 0.4 * EI
    segments = [
        {"from": 0.0, "to": c, **SECTION},
        {"from": c, "to": L, "E": E, "I": 0.4 * I, "mass_per_length": 9000.0},
    ]
    bridge = beam((L,), ("fixed", "free"), 12, section=segments)
    u = bridge.static_solve([L], [-P])
    tip = (bridge.operator([L], "deflection") @ u)[0]
    exact = -P / (3 * EI) * (L**3 - (L - c) ** 3) - P / (3 * EI2) * (L - c) ** 3
    assert tip == pytest.approx(exact, rel=1e-9)
    assert bridge.total_mass == pytest.approx(MU * c + 9000.0 * (L - c), rel=1e-12)


def uniform_load(bridge, q):
    """Consistent loads of a downward uniform load q (N/m) from 3-point Gauss point forces
    per element (exact for the cubic shape functions)."""
    xg, wg = np.polynomial.legendre.leggauss(3)
    left, h = bridge.node_x[:-1, None], bridge.element_length[:, None]
    x = (left + 0.5 * (xg + 1) * h).ravel()
    forces = (-q * 0.5 * wg * h).ravel()
    return bridge.stiffness_solve(bridge.load_vector(x, forces))


def test_moment_under_uniform_load_converges_at_h2():
    L, q, x0 = 25.0, 2.0e4, 6.25  # x0 = L/4: a node of every mesh below
    exact = q * x0 * (L - x0) / 2
    n = np.array([8, 16, 32, 64])
    err = []
    for ni in n:
        bridge = beam((L,), ("pinned", "pinned"), int(ni))
        m = (bridge.operator([x0], "moment") @ uniform_load(bridge, q))[0]
        err.append(abs(m - exact))
        # at a node the error is exactly q h²/12: nodal values are exact, and the element
        # holds the Hermite interpolant of the quartic deflection
        assert m - exact == pytest.approx(q * (L / ni) ** 2 / 12, rel=1e-6)
    rate = np.polyfit(np.log(L / n), np.log(err), 1)[0]
    assert rate == pytest.approx(2.0, abs=0.05)
    # midspan deflection 5qL⁴/384EI: nodally exact
    bridge = beam((L,), ("pinned", "pinned"), 8)
    w = (bridge.operator([L / 2], "deflection") @ uniform_load(bridge, q))[0]
    assert w == pytest.approx(-5 * q * L**4 / (384 * EI), rel=1e-10)


def test_shear_under_uniform_load_converges_at_h():
    L, q, x0 = 25.0, 2.0e4, 6.25
    n = np.array([8, 16, 32, 64])
    err = []
    for ni in n:
        bridge = beam((L,), ("pinned", "pinned"), int(ni))
        v = (bridge.operator([x0], "shear") @ uniform_load(bridge, q))[0]
        # the element's constant shear is the exact value at its midpoint: error q h/2
        assert v - q * (L / 2 - x0) == pytest.approx(-q * L / ni / 2, rel=1e-6)
        err.append(abs(v - q * (L / 2 - x0)))
    assert np.polyfit(np.log(L / n), np.log(err), 1)[0] == pytest.approx(1.0, abs=0.05)


def test_moment_inside_a_loaded_element_converges_at_h():
    # load and section at 0.3 L, always the middle of an element (n = 5·3^k): the direct
    # recovery error there is O(P h), the worst case documented in vbi.bridge.model
    L = 25.0
    a = 0.3 * L
    n = 5 * 3 ** np.arange(4)
    err = []
    for ni in n:
        bridge = beam((L,), ("pinned", "pinned"), int(ni))
        assert np.min(np.abs(bridge.node_x - a)) > 0.4 * L / ni
        u = bridge.static_solve([a], [-P])
        err.append(abs((bridge.operator([a], "moment") @ u)[0] - P * a * (L - a) / L))
    assert np.polyfit(np.log(L / n), np.log(err), 1)[0] == pytest.approx(1.0, abs=0.05)
    assert err[-1] < 0.01 * P * a * (L - a) / L


def test_static_solve_many_load_vectors_at_once():
    bridge = beam((20.0, 30.0), ("pinned", "pinned", "fixed"), 10)
    f = np.stack([bridge.load_vector([x], [-P]) for x in (3.0, 25.0, 41.0)], axis=1)
    u = bridge.stiffness_solve(f)
    np.testing.assert_allclose(bridge.K @ u, f, atol=1e-6 * P)
    np.testing.assert_allclose(u[:, 1], bridge.static_solve([25.0], [-P]), rtol=1e-12)


def test_a_used_bridge_pickles_and_solves_again():
    bridge = beam((25.0,), ("pinned", "pinned"), 10)
    u = bridge.static_solve([12.5], [-P])  # caches a factorisation
    copy = pickle.loads(pickle.dumps(bridge))
    assert repr(copy) == "Bridge(name='bridge', length=25 m, 11 nodes, 20 DOFs)"
    np.testing.assert_array_equal(copy.static_solve([12.5], [-P]), u)
