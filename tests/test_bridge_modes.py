"""Natural frequencies against closed forms, with the h⁴ convergence of Hermite consistent
mass asserted; continuous spans, elastic supports, free beams, damage and segments."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from vbi.bridge import build_bridge, natural_modes
from vbi.bridge.assembly import assemble
from vbi.bridge.mesh import build_mesh
from vbi.input import BeamSpec

E, I, MU, L = 3.5e10, 1.3901, 18358.0, 25.0
SECTION = {"E": E, "I": I, "mass_per_length": MU}


def roots(f, n):
    """The first n positive roots of a continuous f by bracketing on a fine grid."""
    grid = np.linspace(0.5, 25.0, 5000)
    v = f(grid)
    sign_change = np.flatnonzero(v[:-1] * v[1:] < 0)
    found = [brentq(f, grid[i], grid[i + 1]) for i in sign_change]
    return np.array(found[:n])


# λL of the classical beams, from their characteristic equations
LAMBDA = {
    ("pinned", "pinned"): np.pi * np.arange(1, 6),
    ("fixed", "fixed"): roots(lambda x: np.cos(x) * np.cosh(x) - 1, 5),
    ("fixed", "free"): roots(lambda x: np.cos(x) * np.cosh(x) + 1, 5),
    ("pinned", "fixed"): roots(lambda x: np.sin(x) * np.cosh(x) - np.cos(x) * np.sinh(x), 5),
}


def exact_hz(lam, span=L, EI=E * I, m=MU):
    return lam**2 / (2 * np.pi * span**2) * np.sqrt(EI / m)


def beam(supports, n, spans=(L,), extra=(), **kw):
    spec = BeamSpec(spans=spans, supports=supports, elements_per_span=n, section=SECTION, **kw)
    return build_bridge(spec, extra_nodes=extra)


def test_characteristic_roots_match_tabulated_values():
    # cross-check of the root finder against the standard tables (e.g. Blevins 1979)
    assert LAMBDA[("fixed", "fixed")][:2] == pytest.approx([4.73004, 7.85320], abs=1e-5)
    assert LAMBDA[("fixed", "free")][:2] == pytest.approx([1.87510, 4.69409], abs=1e-5)
    assert LAMBDA[("pinned", "fixed")][:2] == pytest.approx([3.92660, 7.06858], abs=1e-5)


@pytest.mark.parametrize("supports", list(LAMBDA), ids="-".join)
def test_first_five_frequencies_and_their_h4_convergence(supports):
    lam = LAMBDA[supports]
    exact = exact_hz(lam)
    # 40 elements: the relative error is the leading term (λh/L)⁴/1440 of Hermite
    # elements with consistent mass (frequency error = half the eigenvalue error
    # (kh)⁴/720); a 20 % band around it holds for every mode and support case
    f40 = beam(supports, 40).modes(5).frequencies_hz
    error = f40 / exact - 1
    predicted = (lam / 40) ** 4 / 1440
    assert np.all(error > 0)  # the consistent-mass FE frequencies are upper bounds
    np.testing.assert_allclose(error / predicted, 1.0, atol=0.2)
    # observed rate: meshes with λh/L from 0.8 to 0.2 for each mode (asymptotic range,
    # errors 2e-4 .. 1e-6, far above round-off)
    for k in range(5):
        n = np.ceil(lam[k] / 0.8 * np.array([1, 2, 4])).astype(int)
        err = [beam(supports, int(ni)).modes(k + 1).frequencies_hz[k] / exact[k] - 1 for ni in n]
        rate = np.polyfit(np.log(L / n), np.log(err), 1)[0]
        assert 3.8 < rate < 4.2, (k + 1, rate)


def test_two_equal_spans():
    two = beam(("pinned",) * 3, 40, spans=(L, L)).modes(2).frequencies_hz
    one = beam(("pinned", "pinned"), 40).modes(1).frequencies_hz
    # the first mode is antisymmetric: each span vibrates as a simply supported beam, in
    # the discrete model too (same elements), so the match is to round-off
    assert two[0] == pytest.approx(one[0], rel=1e-9)
    assert one[0] == pytest.approx(exact_hz(np.pi), rel=1e-6)
    # the second is symmetric: zero slope over the pier, i.e. a pinned-fixed span
    lam2 = LAMBDA[("pinned", "fixed")][0]
    assert lam2 == pytest.approx(3.9266, abs=1e-4)
    assert two[1] == pytest.approx(exact_hz(lam2), rel=2 * (lam2 / 40) ** 4 / 1440)


def test_mode_shapes_are_mass_normalised_and_signed():
    bridge = beam(("pinned", "pinned"), 40, damping={"ratio": 0.02})
    modes = bridge.modes(4)
    phi = modes.shapes
    np.testing.assert_allclose(phi.T @ (bridge.M @ phi), np.eye(4), atol=1e-10)
    omega2 = (2 * np.pi * modes.frequencies_hz) ** 2
    np.testing.assert_allclose(phi.T @ (bridge.K @ phi), np.diag(omega2), rtol=1e-9, atol=1e-6)
    # mode 1 of a simple span is sin(πx/L) scaled by sqrt(2/(m L)): check shape and sign
    x = np.linspace(0, L, 11)
    w1 = bridge.operator(x, "deflection") @ phi[:, 0]
    np.testing.assert_allclose(w1, np.sqrt(2 / (MU * L)) * np.sin(np.pi * x / L), atol=1e-7)


def test_sparse_and_dense_eigensolvers_agree():
    bridge = beam(("fixed", "pinned"), 400)  # 799 DOFs: above the dense limit
    sparse = natural_modes(bridge.K, bridge.M, 6, sign_dofs=bridge.w_dofs, method="sparse")
    dense = natural_modes(bridge.K, bridge.M, 6, sign_dofs=bridge.w_dofs, method="dense")
    # round-off of a 400-element beam is ~ε (L/h)⁴ ≈ 3e-6 relative; both paths sit within it
    np.testing.assert_allclose(sparse.frequencies_hz, dense.frequencies_hz, rtol=1e-5)
    np.testing.assert_allclose(sparse.shapes.T @ bridge.M @ dense.shapes, np.eye(6), atol=1e-4)
    # Bridge.modes takes the sparse path here (ARPACK's random start: agreement to ~1e-12)
    assert bridge.modes(6).frequencies_hz == pytest.approx(sparse.frequencies_hz, rel=1e-9)


def test_free_free_beam_has_two_rigid_body_modes():
    spec = BeamSpec(
        spans=(L,), supports=("pinned", "pinned"), elements_per_span=40, section=SECTION
    )
    mesh = build_mesh(spec)
    all_free = np.arange(2 * mesh.n_nodes).reshape(-1, 2)
    K, M = assemble(mesh, all_free)
    f = natural_modes(K, M, 7).frequencies_hz
    elastic = exact_hz(LAMBDA[("fixed", "fixed")])  # free-free shares λL with fixed-fixed
    # zero to round-off: the eigenvalue error is ~ε ω_max², so f_rigid ~ 1e-8 f_max (~1e-4 Hz)
    assert np.all(f[:2] < 1e-4 * f[2])
    tol = 2 * (LAMBDA[("fixed", "fixed")] / 40) ** 4 / 1440  # the FE error bound used above
    assert np.all(np.abs(f[2:] / elastic - 1) < tol)


@pytest.mark.parametrize(
    ("reference", "elastic_of"),
    [
        (("pinned", "pinned"), lambda k: {"vertical": k * E * I / L**3}),
        (("fixed", "fixed"), lambda k: {"vertical": "rigid", "rotational": k * E * I / L}),
    ],
    ids=["vertical-to-pinned", "rotational-to-fixed"],
)
def test_stiff_springs_reproduce_constraints(reference, elastic_of):
    target = beam(reference, 20).modes(5).frequencies_hz
    c = np.array([1e5, 1e7, 1e9])
    diff = []
    for k in c:
        f = beam((elastic_of(k),) * 2, 20).modes(5).frequencies_hz
        diff.append(np.abs(f / target - 1).max())
    # the frequency shift of a spring of stiffness k from its constraint is O(1/k)
    assert np.polyfit(np.log(c), np.log(diff), 1)[0] == pytest.approx(-1.0, abs=0.05)
    assert diff[-1] < 1e-6


def test_soft_springs_reproduce_a_free_beam():
    # k << EI/L³: the beam bounces and pitches rigidly on the springs, ω² = 2k/(mL) and
    # 6k/(mL) (translation, and rotation with inertia mL³/12 against k L²/2), and its
    # elastic modes are those of the free-free beam; corrections are O(k L³/EI) = 1e-6
    k = 1e-6 * E * I / L**3
    f = beam(({"vertical": k},) * 2, 40).modes(5).frequencies_hz
    rigid = np.sqrt(np.array([2.0, 6.0]) * k / (MU * L)) / (2 * np.pi)
    np.testing.assert_allclose(f[:2], rigid, rtol=1e-5)
    lam = LAMBDA[("fixed", "fixed")][:3]
    assert np.all(np.abs(f[2:] / exact_hz(lam) - 1) < 2 * (lam / 40) ** 4 / 1440 + 1e-5)


def test_rigid_elastic_support_is_the_constraint():
    a = beam(("pinned", "fixed"), 10)
    b = beam(({"vertical": "rigid"}, {"vertical": "rigid", "rotational": "rigid"}), 10)
    assert a.ndof == b.ndof and abs(a.K - b.K).max() == 0 and abs(a.M - b.M).max() == 0


def rayleigh_estimate(loss, start, end):
    """First-order f_damaged / f_intact for mode 1 of a simple span (φ'' ∝ sin πx/L)."""
    s = lambda x: x / 2 - L / (4 * np.pi) * np.sin(2 * np.pi * x / L)  # noqa: E731 ∫ sin²
    share = (s(end) - s(start)) / (L / 2)
    return np.sqrt(1 - loss * share)


def test_damage_lowers_f1_as_the_rayleigh_quotient_predicts():
    zone = (10.0, 13.5)
    intact = beam(("pinned", "pinned"), 80, extra=zone)
    f0 = intact.modes(1).frequencies_hz[0]
    phi = intact.modes(1).shapes[:, 0]
    losses = np.array([0.05, 0.1, 0.2])
    gaps = []
    for loss in losses:
        damaged = beam(
            ("pinned", "pinned"),
            80,
            damage=[{"from": zone[0], "to": zone[1], "stiffness_loss": loss}],
        )
        assert np.array_equal(damaged.node_x, intact.node_x)
        f = damaged.modes(1).frequencies_hz[0]
        # Rayleigh's principle: the intact mode in the damaged quotient bounds ω² above
        bound = np.sqrt(phi @ damaged.K @ phi / (phi @ damaged.M @ phi)) / (2 * np.pi)
        assert f < f0 and f <= bound * (1 + 1e-12)
        gaps.append(abs(f / f0 - rayleigh_estimate(loss, *zone)))
    # the first-order estimate errs by the mode-shape change: O(loss²)
    assert np.polyfit(np.log(losses), np.log(gaps), 1)[0] == pytest.approx(2.0, abs=0.15)
    # measured: gap ≈ 0.1 loss² for this 3.5 m zone near midspan
    assert np.all(np.array(gaps) < 0.2 * losses**2)


def test_zero_damage_changes_nothing():
    zone = {"from": 4.0, "to": 9.0, "stiffness_loss": 0.0}
    a = beam(("pinned", "pinned"), 20, damage=[zone])
    b = beam(("pinned", "pinned"), 20, extra=(4.0, 9.0))
    assert abs(a.K - b.K).max() == 0 and abs(a.M - b.M).max() == 0


def test_two_equal_segments_equal_the_uniform_bridge():
    segments = [{"from": 0.0, "to": 10.0, **SECTION}, {"from": 10.0, "to": L, **SECTION}]
    spec = BeamSpec(
        spans=(L,), supports=("pinned", "pinned"), elements_per_span=20, section=segments
    )
    a = build_bridge(spec)
    b = beam(("pinned", "pinned"), 20, extra=(10.0,))
    assert np.array_equal(a.node_x, b.node_x)
    assert abs(a.K - b.K).max() == 0 and abs(a.M - b.M).max() == 0
    np.testing.assert_allclose(a.modes(3).frequencies_hz, b.modes(3).frequencies_hz, rtol=1e-12)
