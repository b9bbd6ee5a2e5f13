"""Hermite element, interpolation and field operators: exactness for cubic fields, work
equivalence of load vectors, DOF numbering, edge cases."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vbi.bridge import build_bridge
from vbi.bridge.element import mass_matrices, shape_functions, stiffness_matrices
from vbi.input import BeamSpec

E, I, MU = 3.5e10, 1.3901, 18358.0
SECTION = {"E": E, "I": I, "mass_per_length": MU}
RNG = np.random.default_rng(20240601)


def cubic(x, c):
    """w = c0 + c1 x + c2 x² + c3 x³ and its first three derivatives."""
    return (
        c[0] + c[1] * x + c[2] * x**2 + c[3] * x**3,
        c[1] + 2 * c[2] * x + 3 * c[3] * x**2,
        2 * c[2] + 6 * c[3] * x,
        6 * c[3] * np.ones_like(x),
    )


def nodal_state(bridge, field):
    """DOF vector that takes w and dw/dx from ``field(x) -> (w, w', ...)`` at the nodes."""
    w, dw = field(bridge.node_x)[:2]
    u = np.zeros(bridge.ndof)
    for direction, values in ((0, w), (1, dw)):
        dofs = bridge.dof_map[:, direction]
        u[dofs[dofs >= 0]] = values[dofs >= 0]
    return u


def elastic_beam(**kw):
    """Three unequal spans on vertical springs: every DOF is free, any cubic is admissible."""
    spring = {"vertical": 1e9}
    spec = dict(spans=(7.0, 11.0, 5.5), supports=(spring,) * 4, elements_per_span=6)
    spec.update(kw)
    return build_bridge(BeamSpec(section=SECTION, **spec), extra_nodes=[3.3, 12.71])


def test_shape_functions_interpolate_nodal_values_and_slopes():
    h = np.array([0.7, 0.7])
    n0 = shape_functions(np.array([0.0, 1.0]), h, 0)
    n1 = shape_functions(np.array([0.0, 1.0]), h, 1)
    np.testing.assert_allclose(n0, [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(n1, [[0, 1, 0, 0], [0, 0, 0, 1]], atol=1e-15)
    with pytest.raises(ValueError, match="derivative"):
        shape_functions(np.array([0.5]), np.array([1.0]), 4)


def test_element_matrices_match_their_integrals():
    # independent check: K_e = ∫ EI N''ᵀN'' dx and M_e = ∫ m NᵀN dx by 5-point Gauss,
    # exact for these polynomial integrands (degree ≤ 6)
    h, EI, m = 1.3, 2.0e8, 900.0
    xg, wg = np.polynomial.legendre.leggauss(5)
    xi = 0.5 * (xg + 1)
    n0 = shape_functions(xi, np.full(5, h), 0)
    n2 = shape_functions(xi, np.full(5, h), 2)
    k = EI * h / 2 * np.einsum("g,gi,gj->ij", wg, n2, n2)
    mm = m * h / 2 * np.einsum("g,gi,gj->ij", wg, n0, n0)
    np.testing.assert_allclose(stiffness_matrices([EI], [h])[0], k, rtol=1e-12)
    np.testing.assert_allclose(mass_matrices([m], [h])[0], mm, rtol=1e-12)


def test_element_stiffness_has_the_rigid_body_null_space():
    h = 2.0
    k = stiffness_matrices([1e9], [h])[0]
    translation = np.array([1.0, 0.0, 1.0, 0.0])
    rotation = np.array([0.0, 1.0, h, 1.0])  # w = x, θ = 1
    np.testing.assert_allclose(k @ translation, 0, atol=1e-6)
    np.testing.assert_allclose(k @ rotation, 0, atol=1e-6)
    # total mass: translation vector through the mass matrix gives m h
    assert translation @ mass_matrices([500.0], [h])[0] @ translation == pytest.approx(1000.0)


@pytest.mark.parametrize("derivative", [0, 1, 2, 3])
def test_interpolation_reproduces_a_cubic_exactly(derivative):
    bridge = elastic_beam()
    c = RNG.normal(size=4) * [1e-3, 1e-4, 1e-5, 1e-6]
    u = nodal_state(bridge, lambda x: cubic(x, c))
    x = np.concatenate([RNG.uniform(0, bridge.length, 500), bridge.node_x, [bridge.length]])
    dofs, weights = bridge.interpolation(x, derivative)
    assert dofs.shape == weights.shape == (x.size, 4)
    got = (weights * u[dofs]).sum(axis=1)
    exact = cubic(x, c)[derivative]
    scale = np.abs(exact).max()
    # round-off only: h^-3 amplification of ~1e-16 relative nodal values for derivative 3
    np.testing.assert_allclose(got, exact, atol=1e-9 * scale)


def test_cubic_field_on_a_cantilever_with_eliminated_dofs():
    bridge = build_bridge(
        BeamSpec(spans=(10.0,), supports=("fixed", "free"), elements_per_span=8, section=SECTION)
    )
    field = lambda x: cubic(x, [0.0, 0.0, 2e-4, -3e-6])  # noqa: E731 (w(0) = w'(0) = 0)
    u = nodal_state(bridge, field)
    x = np.linspace(0, 10, 301)
    for derivative, quantity, factor in (
        (0, "deflection", 1),
        (1, "rotation", 1),
        (2, "moment", E * I),
    ):
        got = bridge.operator(x, quantity) @ u
        np.testing.assert_allclose(got, factor * field(x)[derivative], rtol=1e-10, atol=1e-14)
    # restrained DOFs appear with weight 0
    dofs, weights = bridge.interpolation([0.0])
    assert np.all(weights[0, :2] == 0) and np.all(dofs >= 0)


def test_load_vector_is_the_transpose_of_interpolation():
    bridge = elastic_beam()
    x = RNG.uniform(0, bridge.length, 40)
    forces = RNG.normal(size=40) * 1e5
    u = RNG.normal(size=bridge.ndof)
    f = bridge.load_vector(x, forces)
    deflection = bridge.operator(x, "deflection")
    # work equivalence: uᵀ f = Σ F_k w(x_k)
    assert u @ f == pytest.approx(forces @ (deflection @ u), rel=1e-12)
    np.testing.assert_allclose(f, deflection.T @ forces, rtol=1e-12, atol=1e-6)
    dofs, weights = bridge.interpolation(x)
    np.testing.assert_allclose(deflection.toarray()[0, dofs[0]], weights[0], rtol=1e-14)


def test_a_node_belongs_to_the_element_on_its_right():
    bridge = elastic_beam()
    j = 5
    x = bridge.node_x[j]
    dofs, _ = bridge.interpolation([x], derivative=2)
    right = np.r_[bridge.dof_map[j], bridge.dof_map[j + 1]]
    np.testing.assert_array_equal(dofs[0], right)
    # the last node belongs to the last element
    dofs, _ = bridge.interpolation([bridge.length])
    np.testing.assert_array_equal(dofs[0], np.r_[bridge.dof_map[-2], bridge.dof_map[-1]])
    # w and dw/dx are continuous across the node: left and right elements agree
    u = RNG.normal(size=bridge.ndof)
    eps = 1e-9
    for d in (0, 1):
        near = bridge.operator([x - eps, x], ["deflection", "rotation"][d]) @ u
        assert near[0] == pytest.approx(near[1], abs=1e-6 * np.abs(u).max())


def test_positions_off_the_bridge_are_errors():
    bridge = elastic_beam()
    for x in ([-0.01], [bridge.length + 0.01], [np.nan]):
        with pytest.raises(ValueError, match="on the bridge"):
            bridge.interpolation(x)
    with pytest.raises(ValueError, match="quantity"):
        bridge.operator([1.0], "twist")
    with pytest.raises(ValueError, match="forces"):
        bridge.load_vector([1.0, 2.0], [1.0])


def test_matrices_symmetric_banded_and_numbered_in_node_order():
    bridge = build_bridge(
        BeamSpec(
            spans=(20.0, 30.0),
            supports=("pinned", "pinned", "fixed"),
            elements_per_span=10,
            section=SECTION,
            damping={"ratio": 0.02},
        )
    )
    for matrix in (bridge.K, bridge.M, bridge.C):
        assert matrix.shape == (bridge.ndof, bridge.ndof)
        assert abs(matrix - matrix.T).max() <= 1e-12 * abs(matrix).max()
    assert bridge.half_bandwidth == 3
    free = bridge.dof_map[bridge.dof_map >= 0]
    np.testing.assert_array_equal(free, np.arange(bridge.ndof))  # row-major: node, then w/θ
    # restrained: w at the two pinned supports, w and θ at the fixed end
    assert bridge.node_x.size == 21 and bridge.ndof == 2 * 21 - 4
    assert bridge.dof_map[0, 0] == -1 and bridge.dof_map[0, 1] >= 0
    assert np.all(bridge.dof_map[-1] == -1)
    assert np.all(np.linalg.eigvalsh(bridge.K.toarray()) > 0)


def test_interpolation_is_vectorised():
    bridge = build_bridge(
        BeamSpec(spans=(25.0,), supports=("pinned", "pinned"), element_length=0.05, section=SECTION)
    )
    x = RNG.uniform(0, 25, 200_000)
    start = time.perf_counter()
    bridge.interpolation(x, 1)
    elapsed = time.perf_counter() - start
    # vectorised numpy needs ~20 ms here; a per-point Python loop takes seconds
    assert elapsed < 1.0
