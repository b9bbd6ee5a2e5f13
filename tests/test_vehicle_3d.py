"""3D (roll) models against their planar twins: same vehicle, separate roll modes."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import scipy.linalg

from vbi.config import Document
from vbi.input import load_vehicle, vehicle_spec_from
from vbi.vehicle import build_vehicles

G = 9.81


def one(spec):
    (vehicle,) = build_vehicles(spec)
    return vehicle


def modes(vehicle):
    w2, shapes = scipy.linalg.eigh(vehicle.K, vehicle.M)
    return np.sqrt(w2) / (2 * np.pi), shapes


def mirror(vehicle):
    """The permutation/sign matrix of the left-right reflection of the DOFs."""
    n = vehicle.n_dofs
    P = np.zeros((n, n))
    for i, name in enumerate(vehicle.dof_names):
        if name.startswith("beta"):
            P[i, i] = -1.0
        elif name.endswith("L"):
            P[i, vehicle.dof_names.index(name[:-1] + "R")] = 1.0
        elif name.endswith("R"):
            P[i, vehicle.dof_names.index(name[:-1] + "L")] = 1.0
        else:
            P[i, i] = 1.0
    return P


@pytest.mark.parametrize(("flat", "rolling"), [("5-axle-articulated", "5-axle-articulated-3d")])
def test_symmetric_3d_reproduces_2d_frequencies_and_adds_roll_modes(flat, rolling):
    v2, v3 = one(load_vehicle(flat)), one(load_vehicle(rolling))
    f2 = v2.frequencies_hz()
    f3, shapes = modes(v3)
    P = mirror(v3)
    symmetric = [np.allclose(P @ s, s, atol=1e-9 * np.abs(s).max()) for s in shapes.T]
    antisym = [np.allclose(P @ s, -s, atol=1e-9 * np.abs(s).max()) for s in shapes.T]
    assert all(a or b for a, b in zip(symmetric, antisym, strict=True))
    # the symmetric modes are the planar ones, to round-off (relative 1e-10 of the frequency:
    # two eigen-solutions of matrices that agree to round-off)
    np.testing.assert_allclose(np.sort(f3[symmetric]), f2, rtol=1e-10)
    # the others are roll modes: no bounce or pitch, and one per planar DOF of the rolling bodies
    roll_modes = shapes[:, antisym]
    for name in ("y_T", "theta_T", "theta_S"):
        assert np.abs(roll_modes[v3.dof_names.index(name)]).max() < 1e-9
    assert roll_modes.shape[1] == v3.n_dofs - v2.n_dofs


def test_static_state_of_symmetric_vehicle_has_no_roll():
    v2, v3 = one(load_vehicle("5-axle-articulated")), one(load_vehicle("5-axle-articulated-3d"))
    z3 = dict(zip(v3.dof_names, v3.static_state(G), strict=True))
    z2 = dict(zip(v2.dof_names, v2.static_state(G), strict=True))
    scale = abs(z2["y_T"])
    assert abs(z3["beta_T"]) < 1e-12 * scale and abs(z3["beta_S"]) < 1e-12 * scale
    for name, value in z2.items():
        if name.startswith("y_") and name != "y_T":
            assert z3[name + "L"] == pytest.approx(value, rel=1e-10)
            assert z3[name + "R"] == pytest.approx(value, rel=1e-10)
        else:
            assert z3[name] == pytest.approx(value, rel=1e-10)
    np.testing.assert_allclose(v3.static_axle_loads(G), v2.static_axle_loads(G), rtol=1e-10)


def test_symmetric_road_input_gives_no_roll():
    """Equal left/right road under every axle: the quasi-static and the harmonic responses
    (K − ω² M + i ω C) z = f have zero roll."""
    v3 = one(load_vehicle("5-axle-articulated-3d"))
    r = np.repeat(np.linspace(0.002, -0.004, v3.n_axles), 2)  # same left and right
    f = np.zeros(v3.n_dofs, dtype=complex)
    f[v3.wheel_dof] = (v3.tyre_k + 1j * 2 * np.pi * 3.0 * v3.tyre_c) * r
    omega = 2 * np.pi * 3.0
    z = np.linalg.solve(v3.K - omega**2 * v3.M + 1j * omega * v3.C, f)
    for name in ("beta_T", "beta_S"):
        assert abs(z[v3.dof_names.index(name)]) < 1e-12 * np.abs(z).max()
    r_asym = r * np.tile([1.0, -1.0], v3.n_axles)
    f[v3.wheel_dof] = v3.tyre_k * r_asym
    z = np.linalg.solve(v3.K, f.real)
    assert abs(z[v3.dof_names.index("beta_T")]) > 1e-3 * np.abs(z).max()


def test_per_side_values_make_an_asymmetric_vehicle():
    doc = Document(
        copy.deepcopy(load_vehicle("5-axle-articulated-3d").model_dump(exclude_none=True)), "<3d>"
    )
    doc.data["tractor"]["axles"][1]["left"] = {
        "unsprung_mass": 700.0,
        "suspension": {"k": 3e5, "c": 1e4},
    }
    vehicle = one(vehicle_spec_from(doc))
    z = dict(zip(vehicle.dof_names, vehicle.static_state(G), strict=True))
    assert z["beta_T"] < 0  # the softer left side sinks: left side down is negative roll
    loads = vehicle.static_wheel_loads(G)
    assert loads.sum() == pytest.approx(vehicle.gross_weight(G), rel=1e-12)
    original = one(load_vehicle("5-axle-articulated-3d"))
    assert vehicle.mass == pytest.approx(original.mass + 700 + 550 - 1100)  # left 700, right half


def test_wheel_geometry_3d():
    v3 = one(load_vehicle("5-axle-articulated-3d"))
    assert v3.wheel_side[:2] == ("left", "right")
    np.testing.assert_allclose(v3.wheel_lateral[:4], [1.025, -1.025, 0.915, -0.915])
    np.testing.assert_array_equal(v3.wheel_axle, np.repeat(np.arange(5), 2))
    np.testing.assert_allclose(v3.wheel_offset, np.repeat(v3.axle_offsets, 2))
    np.testing.assert_allclose(v3.axle_offsets, [0.0, 3.6, 9.49, 10.8, 12.11], atol=1e-12)
