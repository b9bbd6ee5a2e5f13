"""What a traffic event's preparation shares or defers gives exactly what it built before.

Each traffic event has its own trucks and road, on one bridge at one time step: the bridge's
blocks and effective matrices are built once per process, a road lane without wheels is
generated only if it is evaluated, and a truck's intermediate model (its class's parent at the
sampled spacings) skips the model checks its scaled vehicle gets in the case. Each is checked
here against the thing built the old way, to the bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from vbi.config import Document
from vbi.input.road import road_spec_from
from vbi.road import RoadExtent, build_road
from vbi.road.lanes import build_lane_road, lane_entropy


def _iso(extra: dict | None = None):
    return road_spec_from(Document({"profile": "iso8608", "class": "B", **(extra or {})}, "road"))


@pytest.mark.parametrize("tracks", [1, 2])
def test_a_lane_without_wheels_is_generated_when_evaluated_and_is_the_same_surface(tracks):
    spec = _iso({"coherence": {"model": "isotropic", "separation": 1.8}} if tracks == 2 else {})
    extent = RoadExtent(-12.0, 37.0, 0.0, 25.0, tracks)
    eager = build_lane_road(spec, extent, 3, seed=41)
    lazy = build_lane_road(spec, extent, 3, seed=41, lanes={2})
    assert lazy.seed_entropy == eager.seed_entropy and lazy.n_tracks == 3 * tracks
    assert lazy.tracks_per_lane == eager.tracks_per_lane == tracks
    # lanes 1 and 3 are not generated yet: lane 2 is, from its own seed
    deferred = [lazy.surfaces[k] for k in (0, 2 * tracks)]
    assert all(s._lane._surfaces is None for s in deferred)
    own = build_road(spec, extent, lane_entropy(41, 2))
    x = np.linspace(-11.0, 36.0, 977)
    for t in range(tracks):
        np.testing.assert_array_equal(lazy.elevation(x, tracks + t), own.elevation(x, t))
    assert all(s._lane._surfaces is None for s in deferred)
    # evaluated, every track is the eager road's, to the bit
    for k in range(lazy.n_tracks):
        for what in ("elevation", "slope"):
            np.testing.assert_array_equal(
                getattr(lazy, what)(x, k), getattr(eager, what)(x, k), err_msg=f"{what} {k}"
            )
        np.testing.assert_array_equal(lazy.surfaces[k].integral(x), eager.surfaces[k].integral(x))


def test_a_deterministic_road_is_built_once_for_every_lane():
    bump = road_spec_from(
        Document({"profile": "bump", "at": 5.0, "length": 1.0, "height": 0.02}, "r")
    )
    extent = RoadExtent(-10.0, 30.0, 0.0, 20.0, 1)
    road = build_lane_road(bump, extent, 2, lanes={2})
    assert road.seed_entropy is None and road.surfaces[0] is road.surfaces[1]


def _system(bridge, vehicle_data, dt=2e-3):
    from vbi.checks import checked_vehicle_spec
    from vbi.contact import Motion, contact_history
    from vbi.coupling import assemble_system
    from vbi.integrate import NEWMARK_PRESETS, NewmarkCoefficients
    from vbi.road import RoadExtent, build_road
    from vbi.vehicle import build_vehicles

    model = build_vehicles(checked_vehicle_spec(Document(vehicle_data, "v")))[0]
    t = np.arange(200) * dt
    road = build_road(
        road_spec_from(Document({"profile": "smooth"}, "r")),
        RoadExtent(-20.0, 40.0, 0.0, bridge.length, 1),
    )
    motion = Motion(-12.0, 20.0)
    contact = contact_history(
        t, [motion], [model.wheel_offset], [np.zeros(model.n_wheels, int)], bridge, road
    )
    nm = NewmarkCoefficients.of(NEWMARK_PRESETS["average-acceleration"], dt)
    return assemble_system(bridge, [model], contact, nm, 9.81)


def _truck(mass: float) -> dict:
    return {
        "kind": "rigid",
        "name": f"truck-{mass:g}",
        "tractor": {
            "mass": mass,
            "pitch_inertia": 3.0 * mass,
            "axles": [
                {"x": 2.0, "unsprung_mass": 400.0, "suspension": {"k": 4e5, "c": 1e4},
                 "tyre": {"k": 1.5e6, "c": 2e3}},
                {"x": -2.5, "unsprung_mass": 700.0, "suspension": {"k": 9e5, "c": 2e4},
                 "tyre": {"k": 3e6, "c": 4e3}},
            ],
        },
    }  # fmt: skip


def test_systems_on_one_bridge_share_its_blocks_and_effective_matrices_read_only():
    from vbi.bridge.registry import build_bridge
    from vbi.checks import load_bridge
    from vbi.coupling.effective import effective_matrices

    bridge = build_bridge(load_bridge("ss-25m"))
    a, b = _system(bridge, _truck(9e3)), _system(bridge, _truck(14e3))
    assert a.Mb is b.Mb and a.Cb is b.Cb and a.Kb is b.Kb
    ea, eb = effective_matrices(a), effective_matrices(b)
    assert ea.Khat_b is eb.Khat_b and all(p is q for p, q in zip(ea.P_b, eb.P_b, strict=True))
    assert not ea.Khat_b.data.flags.writeable and not a.Kb.data.flags.writeable
    # the shared ones are those built afresh, entry for entry
    nm = a.newmark
    fresh = nm.effective(bridge.M, bridge.C, bridge.K).tocsc()
    assert (abs(fresh - ea.Khat_b)).max() == 0.0
    for p, q in zip(nm.blocks(bridge.M, bridge.C, bridge.K), ea.P_b, strict=True):
        assert abs(p.tocsr() - q).max() == 0.0
    # another time step: other matrices; the vehicles' parts are each system's own
    c = _system(bridge, _truck(9e3), dt=1e-3)
    assert effective_matrices(c).Khat_b is not ea.Khat_b
    assert not np.array_equal(ea.Khat_v, eb.Khat_v)


def test_a_vehicles_natural_frequencies_are_computed_once_and_given_as_copies():
    from vbi.checks import checked_vehicle_spec
    from vbi.vehicle import build_vehicles

    model = build_vehicles(checked_vehicle_spec(Document(_truck(1e4), "v")))[0]
    first = model.frequencies_hz()
    first[:] = 0.0  # the caller's copy
    again = model.frequencies_hz()
    assert np.all(again > 0) and np.array_equal(again, model._frequencies_hz())


def test_a_scaled_truck_is_the_one_fitted_on_the_checked_model():
    from vbi.traffic import fleet

    parent = _truck(1e4)
    spacings = np.array([4.2])
    shares = np.array([0.35, 0.65])
    got = fleet.scaled_vehicle(parent, 1.6e5, shares, spacings, "t-1")
    # the same fit on the model with the checks
    data = fleet.copy.deepcopy(parent)
    data["name"] = "t-1"
    fleet._apply_spacings(data, [4.2])
    checked = fleet.vehicle_model(data)
    weights, shifts = fleet._fit(data, checked, 1.6e5, 1.6e5 * shares, 9.81)
    assert got["tractor"]["mass"] == weights[0] / 9.81
    assert got["tractor"]["axles"][0]["x"] == data["tractor"]["axles"][0]["x"] - shifts[0]
