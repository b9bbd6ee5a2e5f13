"""Limiting models and statics: closed forms, lever rule, equilibrium, matrix properties."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vbi.config import Document, library_names
from vbi.input import load_vehicle, vehicle_spec_from
from vbi.vehicle import build_vehicles

G = 9.81


def build(data):
    return build_vehicles(vehicle_spec_from(Document(data, "<limits>")))


def one(data):
    (vehicle,) = build(data)
    return vehicle


def quarter_car(ms=4500.0, mu=700.0, ks=4e5, kt=1.75e6):
    return {
        "kind": "quarter-car",
        "tractor": {
            "mass": ms,
            "axles": [
                {
                    "x": 0.0,
                    "unsprung_mass": mu,
                    "suspension": {"k": ks, "c": 1e4},
                    "tyre": {"k": kt, "c": 2e3},
                }
            ],
        },
    }


def test_quarter_car_frequencies_closed_form():
    """ms mu ω⁴ − (ms (ks + kt) + mu ks) ω² + ks kt = 0 (undamped 2-DOF quarter-car)."""
    ms, mu, ks, kt = 4500.0, 700.0, 4e5, 1.75e6
    vehicle = one(quarter_car(ms, mu, ks, kt))
    assert vehicle.dof_names == ("y_T", "y_1")  # no pitch DOF on one axle
    b = ms * (ks + kt) + mu * ks
    disc = math.sqrt(b * b - 4 * ms * mu * ks * kt)
    omega2 = np.array([(b - disc), (b + disc)]) / (2 * ms * mu)
    np.testing.assert_allclose(
        vehicle.frequencies_hz(), np.sqrt(omega2) / (2 * np.pi), rtol=1e-12
    )  # eigh vs closed form: round-off


def test_sprung_mass_and_yang_yau_benchmark():
    """f = sqrt(k/m)/2π; the Yang & Yau vehicle: m = 5750 kg, k = 1595 kN/m -> 2.6507 Hz."""
    (vehicle,) = build_vehicles(load_vehicle("yang-yau-sprung-mass"))
    assert vehicle.M.tolist() == [[5750.0]] and vehicle.K.tolist() == [[1.595e6]]
    assert vehicle.C.tolist() == [[0.0]]
    assert vehicle.wheel_dof.tolist() == [0] and vehicle.tyre_k.tolist() == [1.595e6]
    f = math.sqrt(1.595e6 / 5750) / (2 * math.pi)
    assert vehicle.frequencies_hz() == pytest.approx([f], rel=1e-14)
    assert f == pytest.approx(2.6507, abs=5e-5)
    assert vehicle.static_wheel_loads(G) == pytest.approx([5750 * G], rel=1e-14)


def test_moving_mass_follows_the_road():
    vehicle = one({"kind": "moving-mass", "mass": 1200.0})
    assert vehicle.M.tolist() == [[1200.0]] and vehicle.K.tolist() == [[0.0]]
    assert np.isinf(vehicle.tyre_k).all() and vehicle.wheel_dof.tolist() == [0]
    assert vehicle.frequencies_hz().size == 0  # the contact holds its only DOF
    assert vehicle.static_state(G).tolist() == [0.0]
    assert vehicle.static_wheel_loads(G) == pytest.approx([1200.0 * G], rel=1e-15)


def test_moving_force_has_no_dynamics_and_fixed_loads():
    data = {"kind": "moving-force", "axles": [{"x": 2.0, "load": 5e4}, {"x": -3.0, "load": 1e5}]}
    vehicle = one(data)
    assert vehicle.n_dofs == 0 and vehicle.M.shape == (0, 0) and vehicle.wheel_map.shape == (2, 0)
    assert vehicle.wheel_dof.tolist() == [-1, -1]
    np.testing.assert_array_equal(vehicle.wheel_offset, [0.0, 5.0])
    for g in (9.81, 1.0):  # given loads, independent of g
        np.testing.assert_array_equal(vehicle.static_wheel_loads(g), [5e4, 1e5])
        assert vehicle.gross_weight(g) == 1.5e5
    assert vehicle.frequencies_hz().size == 0


def test_two_axle_rigid_truck_lever_rule():
    """Axle load = body weight by the lever rule about the other axle + own unsprung weight."""
    (vehicle,) = build_vehicles(load_vehicle("2-axle-rigid"))
    spec = load_vehicle("2-axle-rigid").tractor
    (a, b) = spec.axles
    mb = spec.mass
    front = mb * G * (-b.x) / (a.x - b.x) + a.unsprung_mass * G
    rear = mb * G * a.x / (a.x - b.x) + b.unsprung_mass * G
    np.testing.assert_allclose(vehicle.static_axle_loads(G), [front, rear], rtol=1e-12)


def test_statically_determinate_articulated_2_plus_1():
    """Tractor on 2 axles + trailer on 1: trailer on hinge and axle by the lever rule, then the
    tractor carries its own weight and the hinge load, again by the lever rule."""
    data = {
        "kind": "articulated",
        "tractor": {
            "mass": 6000.0,
            "pitch_inertia": 9000.0,
            "axles": [
                {"x": 1.4, "unsprung_mass": 600.0, "suspension": {"k": 5e5}, "tyre": {"k": 1.8e6}},
                {
                    "x": -2.3,
                    "unsprung_mass": 1000.0,
                    "suspension": {"k": 9e5},
                    "tyre": {"k": 3.5e6},
                },
            ],
        },
        "trailer": {
            "mass": 20000.0,
            "pitch_inertia": 2e5,
            "articulation": {
                "x_tractor": -1.7,
                "x_trailer": 5.0,
                "z_tractor": 0.3,
                "z_trailer": -0.8,
            },
            "axles": [
                {"x": -3.5, "unsprung_mass": 900.0, "suspension": {"k": 1e6}, "tyre": {"k": 3.5e6}}
            ],
        },
    }
    vehicle = one(data)
    xh, xs_axle, ms = 5.0, -3.5, 20000.0
    hinge = ms * G * (0 - xs_axle) / (xh - xs_axle)  # on the trailer, upward
    trailer_axle = ms * G - hinge + 900.0 * G
    (a, b), xht, mt = (1.4, -2.3), -1.7, 6000.0
    # tractor: own weight at 0 and the hinge load at xht, carried by axles at a and b
    front = (mt * G * (0 - b) + hinge * (xht - b)) / (a - b) + 600.0 * G
    rear = (mt * G * (a - 0) + hinge * (a - xht)) / (a - b) + 1000.0 * G
    np.testing.assert_allclose(
        vehicle.static_axle_loads(G), [front, rear, trailer_axle], rtol=1e-12
    )


def test_trailer_moment_equilibrium_on_the_hinge():
    """For the statically indeterminate 2 + 3 vehicle: from the static state, the trailer's
    suspension forces and the hinge force (vertical equilibrium of the trailer) also satisfy
    its moment equilibrium; the tractor's do too, with the hinge force reversed."""
    spec = load_vehicle("5-axle-articulated")
    (vehicle,) = build_vehicles(spec)
    z = dict(zip(vehicle.dof_names, vehicle.static_state(G), strict=True))
    hinge = spec.trailer.articulation
    h1, h3 = hinge.x_tractor, -hinge.x_trailer
    y_s = z["y_T"] + h1 * z["theta_T"] + h3 * z["theta_S"]  # eq. (1), the trailer's CG

    def spring_forces(body, y, theta, first):
        out = []
        for i, axle in enumerate(body.axles):
            shortening = z[f"y_{first + i}"] - (y + axle.x * theta)
            out.append((axle.x, axle.suspension.k * shortening))  # upward on the body
        return out

    trailer = spring_forces(spec.trailer, y_s, z["theta_S"], 3)
    m_s = spec.trailer.mass
    h_force = m_s * G - sum(f for _, f in trailer)  # hinge force on the trailer, upward
    moment = sum(f * x for x, f in trailer) + h_force * hinge.x_trailer  # about the trailer CG
    assert abs(moment) < 1e-9 * m_s * G * hinge.x_trailer
    assert h_force > 0  # the trailer rests on the fifth wheel
    tractor = spring_forces(spec.tractor, z["y_T"], z["theta_T"], 1)
    m_t = spec.tractor.mass
    assert sum(f for _, f in tractor) - h_force - m_t * G == pytest.approx(0, abs=1e-7 * m_t * G)
    t_moment = sum(f * x for x, f in tractor) - h_force * hinge.x_tractor
    assert abs(t_moment) < 1e-9 * m_t * G
    # each tyre carries its spring force plus its unsprung weight
    loads = vehicle.static_axle_loads(G)
    for j, (_, f) in enumerate(trailer):
        assert loads[2 + j] == pytest.approx(f + spec.trailer.axles[j].unsprung_mass * G, 1e-10)


@pytest.mark.parametrize("name", library_names("vehicle"))
def test_library_vehicle_properties(name):
    """Every library vehicle: symmetric M, K, C; M positive definite; K positive definite on a
    rigid road (free DOFs); static wheel loads positive, summing to the gross weight."""
    for vehicle in build_vehicles(load_vehicle(name)):
        loads = vehicle.static_wheel_loads(G)
        assert loads.sum() == pytest.approx(vehicle.gross_weight(G), rel=1e-12)
        assert (loads > 0).all()
        if vehicle.n_dofs == 0:
            continue
        for A in (vehicle.M, vehicle.K, vehicle.C):
            np.testing.assert_array_equal(A, A.T)
        assert np.linalg.eigvalsh(vehicle.M).min() > 0
        assert np.linalg.eigvalsh(vehicle.K).min() > 0
        assert vehicle.wheel_offset.min() == 0 and (vehicle.wheel_offset >= 0).all()
        np.testing.assert_array_equal(
            vehicle.wheel_map[np.arange(vehicle.n_wheels), vehicle.wheel_dof], 1.0
        )
        f = vehicle.frequencies_hz()
        assert f.size == vehicle.n_dofs and (f > 0.5).all() and (f < 30).all()


def test_gross_weight_and_static_loads_scale_with_g():
    (vehicle,) = build_vehicles(load_vehicle("4-axle-articulated"))
    np.testing.assert_allclose(
        vehicle.static_wheel_loads(2 * G), 2 * vehicle.static_wheel_loads(G), rtol=1e-13
    )
    assert vehicle.gross_weight(G) == pytest.approx(G * vehicle.mass)


def test_towed_trailer_is_a_second_independent_vehicle():
    spec = load_vehicle("truck-and-drawbar-trailer")
    lead, towed = build_vehicles(spec)
    assert lead.offset == 0.0 and towed.offset == spec.towed.offset
    assert towed.name == "drawbar-trailer" and towed.kind == "rigid"
    assert towed.static_wheel_loads(G).sum() == pytest.approx(towed.gross_weight(G), 1e-12)
    (alone,) = build_vehicles(spec.model_copy(update={"towed": None}))
    np.testing.assert_array_equal(alone.K, lead.K)  # no coupling of DOFs
