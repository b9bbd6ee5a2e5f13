"""Road lanes (#19): every traffic lane has its own road, seeded from the event's seed; in
3D each lane its own pair of coherent wheel tracks; trucks of one lane see one surface;
a lone truck in any lane is ``vbi run`` of that truck on its lane's road."""

from __future__ import annotations

import numpy as np
import pytest
from test_traffic_run import BRIDGE  # the 20 m beam of the traffic runs

import vbi
from vbi.batch import run_seed
from vbi.checks import case_from_document
from vbi.config import dump_yaml, parse_yaml
from vbi.prepare import build, plan
from vbi.road import RoadExtent, build_road, seed_entropy
from vbi.road.lanes import build_lane_road, lane_entropy
from vbi.traffic.stream import replay
from vbi.traffic.study import traffic_from, traffic_study

TRAFFIC = """
name: two-lanes
seed: 5
lanes:
  - {name: east, direction: 1, flow: 10.0}
  - {name: west, direction: -1, flow: 10.0}
fleet:
  - name: two
    model: MODEL
    share: 1
    speed: {distribution: fixed, value: 22.0}
road: {profile: iso8608, class: C}
approach: 5.0
solver: {dt: 0.01}
output: {sensors: [{name: midspan, x: 10.0}]}
"""


def _study(model: str = "2-axle-rigid", road: str | None = None):
    text = TRAFFIC.replace("MODEL", model)
    if road is not None:
        text = text.replace("{profile: iso8608, class: C}", road)
    traffic = traffic_from(parse_yaml(text, "traffic.yaml"))
    n = traffic.classes[0].n_axles
    spacings = np.tile(traffic.classes[0].parent_spacings, (4, 1))
    # event 0: east at 10 s, west at 10.3 s, east again at 10.8 s (12.6 m behind the first);
    # event 1: a lone westbound truck
    stream = replay(
        np.array([10.0, 10.3, 10.8, 1000.0]),
        np.array([0, 1, 0, 1]),
        np.zeros(4, int),
        np.full(4, 22.0),
        np.full(4, np.nan),
        np.full((4, n), np.nan),
        spacings,
        3600.0,
    )
    return traffic_study(traffic, BRIDGE, 3600.0 / 86400.0, stream=stream)


def _prepared(study, index):

    doc = parse_yaml(dump_yaml(study.event_case(index)), "event.yaml")
    return build(plan(case_from_document(doc), seed=run_seed(study.seed, index)))


def _wheels(prepared, vehicle):
    start = sum(m.n_wheels for m in prepared.vehicles[:vehicle])
    return slice(start, start + prepared.vehicles[vehicle].n_wheels)


def test_trucks_in_two_lanes_ride_their_lanes_own_seeded_roads():
    study = _study()
    assert study.events.sizes().tolist() == [3, 1]
    p = _prepared(study, 0)
    assert [v.road_lane for v in p.case.vehicles] == [1, 2, 1]
    entropy = seed_entropy(run_seed(study.seed, 0))
    extent = RoadExtent(p.road.x_start, p.road.x_end, 0.0, 20.0, 1)
    # independently: lane 1 is the event's road, lane 2 the road of its own seed
    lane1 = build_road(p.case.road, extent, seed=entropy)
    lane2 = build_road(p.case.road, extent, seed=lane_entropy(entropy, 2))
    c = p.contact
    for k, lane in ((0, lane1), (1, lane2), (2, lane1)):
        w = _wheels(p, k)
        np.testing.assert_array_equal(c.road[:, w], lane.elevation(c.x[:, w]))
    # the two lanes' profiles are different realisations of the same class
    x = np.linspace(-5.0, 25.0, 3001)
    r1, r2 = lane1.elevation(x), lane2.elevation(x)
    assert np.max(np.abs(r1 - r2)) > 0.5 * np.max(np.abs(r1))
    assert abs(np.corrcoef(r1, r2)[0, 1]) < 0.5
    assert np.std(r2) == pytest.approx(np.std(r1), rel=0.6)
    # the westbound truck meets lane 2 from x = L down to 0: in its own direction of travel
    west = c.x[:, _wheels(p, 1)][:, 0]
    assert west[0] > 20.0 and west[-1] < 0.0 and np.all(np.diff(west) < 0)


def test_trucks_of_one_lane_see_the_same_profile_at_the_same_position():
    p = _prepared(_study(), 0)
    c = p.contact
    front0, front2 = c.x[:, _wheels(p, 0)][:, 0], c.x[:, _wheels(p, 2)][:, 0]
    r0, r2 = c.road[:, _wheels(p, 0)][:, 0], c.road[:, _wheels(p, 2)][:, 0]
    x = np.linspace(2.0, 18.0, 50)  # both front axles pass these points
    np.testing.assert_allclose(
        np.interp(x, front2, r2), np.interp(x, front0, r0), rtol=0, atol=1e-6 * np.ptp(r0)
    )
    # exactly at the same x: the first truck where the second is at its first step
    on = (front2 >= front0.min()) & (front2 <= front0.max())
    at = front2[on][:5]
    road = p.road
    np.testing.assert_array_equal(road.elevation(at, 0), r2[on][:5])


def test_a_lone_truck_in_lane_two_is_vbi_run_on_that_lanes_road():
    study = _study()
    case = study.event_case(1)
    assert case["vehicles"][0]["road_lane"] == 2 and case["vehicles"][0]["direction"] == -1
    seed = run_seed(study.seed, 1)
    event = vbi.simulate(case_from_document(parse_yaml(dump_yaml(case), "e.yaml")), seed=seed)
    # the same truck as a plain case: lane 1 (the default) with lane 2's seed as road.seed
    alone = dict(case)
    alone["vehicles"] = [{k: v for k, v in case["vehicles"][0].items() if k != "road_lane"}]
    alone["road"] = {**case["road"], "seed": lane_entropy(seed_entropy(seed), 2)}
    single = vbi.simulate(case_from_document(parse_yaml(dump_yaml(alone), "a.yaml")))
    got, want = event.summary()["sensors"]["midspan"], single.summary()["sensors"]["midspan"]
    for effect, unit in (("moment", "nm"), ("deflection", "m")):
        for kind in ("static", "dynamic"):
            key = f"{kind}_extreme_{unit}"
            assert got[effect][key] == pytest.approx(want[effect][key], rel=1e-12, abs=0.0)
    # and the other lane's road would give another crossing
    other = dict(alone, road=case["road"])
    lane1 = vbi.simulate(case_from_document(parse_yaml(dump_yaml(other), "o.yaml")), seed=seed)
    d1 = lane1.summary()["sensors"]["midspan"]["moment"]["dynamic_extreme_nm"]
    assert d1 != pytest.approx(got["moment"]["dynamic_extreme_nm"], rel=1e-6)


def test_a_3d_truck_rides_its_lanes_coherent_pair_of_tracks():
    road = "{profile: iso8608, class: C, coherence: {separation: 2.0}}"
    study = _study("5-axle-articulated-3d", road)
    p = _prepared(study, 0)
    assert p.road.n_tracks == 4 and p.road.n_lanes == 2
    sides = [np.array([0 if s == "left" else 1 for s in m.wheel_side]) for m in p.vehicles]
    for k, lane in ((0, 1), (1, 2), (2, 1)):
        assert plan_tracks(p, k).tolist() == (2 * (lane - 1) + sides[k]).tolist()
    entropy = seed_entropy(run_seed(study.seed, 0))
    extent = RoadExtent(p.road.x_start, p.road.x_end, 0.0, 20.0, 2)
    lane2 = build_road(p.case.road, extent, seed=lane_entropy(entropy, 2))
    x = np.linspace(-5.0, 25.0, 301)
    for t in (0, 1):  # lane 2's left and right tracks: the coherent pair of its own seed
        np.testing.assert_array_equal(p.road.elevation(x, 2 + t), lane2.elevation(x, t))
    # within a lane the tracks are coherent (long waves alike), across lanes independent
    left1, right1, left2 = (p.road.elevation(x, t) for t in (0, 1, 2))
    assert np.corrcoef(left1, right1)[0, 1] > 0.5
    assert abs(np.corrcoef(left1, left2)[0, 1]) < 0.5


def plan_tracks(prepared, vehicle):
    """The road track of every wheel of ``vehicle``, recovered from the contact history."""
    road, c = prepared.road, prepared.contact
    w = _wheels(prepared, vehicle)
    out = []
    for j in range(w.start, w.stop):
        x, r = c.x[:, j], c.road[:, j]
        match = [t for t in range(road.n_tracks) if np.array_equal(road.elevation(x, t), r)]
        assert len(match) == 1
        out.append(match[0])
    return np.array(out)


def test_one_road_lane_is_the_road_and_deterministic_roads_are_alike_in_every_lane():
    from vbi.config import Document
    from vbi.input.road import road_spec_from

    extent = RoadExtent(-10.0, 30.0, 0.0, 20.0, 1)
    spec = road_spec_from(Document({"profile": "iso8608", "class": "B"}, "road"))
    x = np.linspace(-10.0, 30.0, 401)
    one = build_lane_road(spec, extent, 1, seed=9)
    np.testing.assert_array_equal(one.elevation(x), build_road(spec, extent, 9).elevation(x))
    bump = road_spec_from(
        Document({"profile": "bump", "at": 10.0, "height": 0.02, "length": 0.5}, "road")
    )
    three = build_lane_road(bump, extent, 3)
    assert three.seed_entropy is None and three.n_lanes == 3
    for t in (1, 2):
        np.testing.assert_array_equal(three.elevation(x, t), three.elevation(x, 0))
    with pytest.raises(ValueError, match="3 lanes of 1"):
        three.elevation(x, 3)


def test_lanes_across_a_deck_put_their_trucks_on_their_centre_lines():
    """A lane's ``y`` places its trucks across a deck (four-girder grillage); the westbound
    lane's 3D trucks have their left wheels on the −y side of its centre line."""
    text = (
        TRAFFIC.replace("MODEL", "5-axle-articulated-3d")
        .replace("{name: east, direction: 1,", "{name: east, direction: 1, y: -1.75,")
        .replace("{name: west, direction: -1,", "{name: west, direction: -1, y: 1.75,")
        .replace("x: 10.0}", "x: 10.0, girder: 2}")
    )
    traffic = traffic_from(parse_yaml(text, "traffic.yaml"))
    n = traffic.classes[0].n_axles
    stream = replay(
        np.array([10.0, 10.3]),
        np.array([0, 1]),
        np.zeros(2, int),
        np.full(2, 22.0),
        np.full(2, np.nan),
        np.full((2, n), np.nan),
        np.tile(traffic.classes[0].parent_spacings, (2, 1)),
        3600.0,
    )
    study = traffic_study(traffic, "four-girder-20m", 3600.0 / 86400.0, stream=stream)
    case = study.event_case(0)
    assert [v["y"] for v in case["vehicles"]] == [-1.75, 1.75]
    doc = parse_yaml(dump_yaml(case), "event.yaml")
    p = plan(case_from_document(doc), seed=run_seed(study.seed, 0))
    for k, (y, d) in enumerate(((-1.75, 1), (1.75, -1))):
        model = p.vehicles[k]
        side = np.asarray(model.wheel_lateral, float)
        np.testing.assert_allclose(p.lateral[k], y + d * side, rtol=0, atol=1e-15)
        left = np.array([s == "left" for s in model.wheel_side])
        assert np.all(d * (p.lateral[k][left] - y) > 0)  # left of its own direction
        assert p.tracks[k][left].tolist() == [2 * k] * int(left.sum())  # its lane's left track
