"""Traffic streams (#19): the stream reproduces its input distributions, the events group
exactly the trucks that are on the bridge together, the fleet's vehicles carry the sampled
trucks. No simulation here."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import stats

from vbi.config import load_document, parse_yaml
from vbi.errors import InputError
from vbi.traffic.distributions import Marginal
from vbi.traffic.events import cut_events, presence, vehicle_starts
from vbi.traffic.fleet import scaled_vehicle, vehicle_model
from vbi.traffic.stream import DAY, generate
from vbi.traffic.study import traffic_from

TRAFFIC = """
name: test-traffic
seed: 7
lanes:
  - {name: east, direction: 1, flow: 120.0}
  - {name: west, direction: -1, headway: {distribution: lognormal, mean: 60.0, std: 40.0, low: 2.0}}
min_gap: 5.0
fleet:
  - name: two
    model: 2-axle-rigid
    share: 3
    gross_weight: {distribution: normal, mean: 1.5e5, std: 3.0e4, low: 8.0e4, high: 2.2e5}
    axle_shares: {mean: [0.35, 0.65], concentration: 100}
    spacings: [{distribution: uniform, low: 4.5, high: 6.0}]
    speed: {distribution: normal, mean: 22.0, std: 2.0, low: 15.0, high: 30.0}
    correlation: [{between: [gross_weight, "spacings[0]"], r: 0.6}]
  - name: five
    model: 5-axle-articulated
    share: 1
    gross_weight:
      {distribution: mixture, weights: [0.3, 0.7], means: [1.6e5, 3.6e5], stds: [2.0e4, 4.0e4],
       low: 6.0e4}
    speed: {distribution: fixed, value: 20.0}
"""


@pytest.fixture(scope="module")
def traffic():
    return traffic_from(parse_yaml(TRAFFIC, "traffic.yaml"))


@pytest.fixture(scope="module")
def stream(traffic):
    return generate(7, list(traffic.lanes), list(traffic.classes), 2 * DAY, 25.0, 5.0)


def _within(sample_mean: float, mean: float, std: float, n: int, k: float = 4.0) -> bool:
    return abs(sample_mean - mean) <= k * std / np.sqrt(n)


def test_flows_and_class_shares_within_sampling_error(traffic, stream):
    hours = 48.0
    east = np.sum(stream.lane == 0)
    assert abs(east - 120.0 * hours) <= 4 * np.sqrt(120.0 * hours)  # Poisson count
    west = np.sum(stream.lane == 1)
    mean_h = traffic.lanes[1].headway.mean()
    assert mean_h > 60.0  # truncated below at 2 s: a little above the untruncated mean
    assert abs(west - hours * 3600 / mean_h) <= 4 * np.sqrt(hours * 3600 / mean_h) + 2
    n = len(stream)
    p = np.mean(stream.cls == 0)
    assert abs(p - 0.75) <= 4 * np.sqrt(0.75 * 0.25 / n)
    assert np.all(np.diff(stream.time) >= 0)


def test_weights_spacings_speeds_and_shares_follow_their_marginals(stream):
    two = stream.cls == 0
    n = int(two.sum())
    a, b = (8.0e4 - 1.5e5) / 3.0e4, (2.2e5 - 1.5e5) / 3.0e4
    tn = stats.truncnorm(a, b, loc=1.5e5, scale=3.0e4)
    w = stream.gross_weight[two]
    assert _within(w.mean(), tn.mean(), tn.std(), n)
    assert w.min() >= 8.0e4 and w.max() <= 2.2e5
    assert stats.kstest(w, tn.cdf).pvalue > 1e-3
    s = stream.spacings[two, 0]
    assert stats.kstest(s, stats.uniform(4.5, 1.5).cdf).pvalue > 1e-3
    sp = stats.truncnorm((15 - 22) / 2, (30 - 22) / 2, loc=22, scale=2)
    assert stats.kstest(stream.speed[two], sp.cdf).pvalue > 1e-3
    # the normal scores of weight and spacing have the given correlation
    z = stats.norm.ppf(np.column_stack([tn.cdf(w), (s - 4.5) / 1.5]))
    r = np.corrcoef(z.T)[0, 1]
    assert abs(r - 0.6) <= 4 * (1 - 0.6**2) / np.sqrt(n)
    # Dirichlet shares: mean and variance m(1 - m)/(c + 1)
    sh = stream.shares[two, :2]
    np.testing.assert_allclose(sh.sum(axis=1), 1.0, rtol=1e-12)
    var = 0.35 * 0.65 / 101
    assert _within(sh[:, 0].mean(), 0.35, np.sqrt(var), n)
    assert abs(sh[:, 0].var() / var - 1) < 0.15
    five = stream.cls == 1
    assert np.all(stream.speed[five] == 20.0)
    assert np.all(np.isnan(stream.shares[five]))  # the parent's shares
    mixture = Marginal(
        "mixture", {"weights": [0.3, 0.7], "means": [1.6e5, 3.6e5], "stds": [2.0e4, 4.0e4]}
    )
    assert stats.kstest(stream.gross_weight[five], mixture.cdf).pvalue > 1e-3


def test_the_stream_is_seeded_and_more_days_begin_with_the_same_trucks(traffic, stream):
    again = generate(7, list(traffic.lanes), list(traffic.classes), 2 * DAY, 25.0, 5.0)
    np.testing.assert_array_equal(again.time, stream.time)
    np.testing.assert_array_equal(again.gross_weight, stream.gross_weight)
    one = generate(7, list(traffic.lanes), list(traffic.classes), 0.5 * DAY, 25.0, 5.0)
    first = stream.time < 0.5 * DAY
    # a lane's day is one draw: the first half day is the same trucks (up to the gap rule's
    # delays, which only push trucks later)
    np.testing.assert_array_equal(one.time, stream.time[first])
    np.testing.assert_array_equal(one.spacings, stream.spacings[first])
    other = generate(8, list(traffic.lanes), list(traffic.classes), 0.5 * DAY, 25.0, 5.0)
    assert len(other) != len(one) or np.any(other.time != one.time)


def test_trucks_of_a_lane_keep_the_least_gap_on_the_bridge(stream):
    L, gap = 25.0, 5.0
    for lane in (0, 1):
        idx = np.flatnonzero(stream.lane == lane)
        for a, b in itertools.pairwise(idx):
            t_lo = stream.time[b]
            t_hi = stream.time[a] + (L + stream.length[a]) / stream.speed[a]
            for t in np.linspace(t_lo, max(t_lo, t_hi), 5):
                rear = stream.speed[a] * (t - stream.time[a]) - stream.length[a]
                front = stream.speed[b] * (t - stream.time[b])
                assert rear - front >= gap - 1e-9


def test_events_hold_exactly_the_trucks_on_the_bridge_together(traffic):
    dense = generate(3, list(traffic.lanes), list(traffic.classes), 3 * 3600.0, 60.0, 5.0)
    L = 60.0
    events = cut_events(dense, L)
    leave = presence(dense, L)
    of = np.empty(len(dense), int)
    for e in range(len(events)):
        of[list(events.trucks(e))] = e
    assert np.sum(events.sizes()) == len(dense)  # every truck in exactly one event
    assert np.max(events.sizes()) > 2  # multiple presence occurs
    n = len(dense)
    for i in range(n):
        overlap = (dense.time < leave[i]) & (leave > dense.time[i])
        assert np.all(of[overlap] == of[i])  # overlapping trucks share an event
    for e in range(1, len(events)):  # and distinct events never overlap
        prev = list(events.trucks(e - 1))
        assert dense.time[events.first[e]] >= np.max(leave[prev])


def test_every_truck_of_an_event_starts_off_the_bridge_and_arrives_on_time(traffic, stream):
    events = cut_events(stream, 25.0)
    directions = np.array([1, -1])
    e = int(np.argmax(events.sizes()))
    trucks = events.trucks(e)
    starts, t0 = vehicle_starts(stream, trucks, directions, 25.0, 15.0)
    for k, x in zip(trucks, starts, strict=True):
        d = directions[stream.lane[k]]
        entry = 0.0 if d > 0 else 25.0
        assert d * (entry - x) >= 15.0 - 1e-9  # on the approach at t = 0
        arrival = t0 + d * (entry - x) / stream.speed[k]
        assert arrival == pytest.approx(stream.time[k], abs=1e-9)


@pytest.mark.parametrize(
    "name, shares, spacings",
    [
        ("2-axle-rigid", [0.3, 0.7], [5.0]),
        ("5-axle-articulated", [0.17, 0.28, 0.18, 0.18, 0.19], [3.4, 5.8, 1.3, 1.3]),
        ("5-axle-articulated-3d", [0.17, 0.28, 0.18, 0.18, 0.19], [3.4, 5.8, 1.3, 1.3]),
    ],
)
def test_a_scaled_vehicle_carries_the_sampled_weight_spacings_and_loads(name, shares, spacings):
    parent = load_document(name, "vehicle").data
    W = 3.1e5
    model = vehicle_model(scaled_vehicle(parent, W, np.array(shares), np.array(spacings), "x"))
    assert model.gross_weight(9.81) == pytest.approx(W, rel=1e-12)
    np.testing.assert_allclose(np.diff(model.axle_offsets), spacings, rtol=1e-12)
    loads = model.static_axle_loads(9.81)
    assert loads.sum() == pytest.approx(W, rel=1e-10)
    if name == "2-axle-rigid":  # two axles, one body: any shares exactly
        np.testing.assert_allclose(loads / W, shares, rtol=1e-10)
    else:  # steer and drive exactly; the tridem's total exactly, split by its springs
        np.testing.assert_allclose(loads[:2] / W, shares[:2], atol=0.02)
        assert loads[2:].sum() / W == pytest.approx(sum(shares[2:]), abs=0.02)
    # the same vehicle with the parent's weight and spacings is the parent
    same = scaled_vehicle(parent, None, None, None, parent["name"])
    assert same == parent


def test_a_moving_force_class_takes_the_sampled_loads_exactly():
    parent = {"kind": "moving-force", "axles": [{"x": 0.0, "load": 1.0}, {"x": -4.0, "load": 1.0}]}
    v = scaled_vehicle(parent, 2.0e5, np.array([0.4, 0.6]), np.array([5.5]), "f")
    assert [a["load"] for a in v["axles"]] == pytest.approx([8.0e4, 1.2e5], rel=1e-15)
    assert v["axles"][1]["x"] == -5.5


def test_bad_traffic_files_name_the_key():
    bad = TRAFFIC.replace(
        "value: 20.0}", "value: 20.0}\n    spacings: [{distribution: fixed, value: 3.0}]"
    )
    with pytest.raises(InputError, match=r"fleet\[1\]\.spacings.*1 spacings for the 5 axles"):
        traffic_from(parse_yaml(bad, "traffic.yaml"))
    bad = TRAFFIC.replace("flow: 120.0", "flow: -1.0")
    with pytest.raises(InputError, match=r"lanes\[0\]\.flow.*> 0 trucks/h"):
        traffic_from(parse_yaml(bad, "traffic.yaml"))
    bad = TRAFFIC.replace('"spacings[0]"], r: 0.6', '"spacings[3]"], r: 0.6')
    with pytest.raises(InputError, match="no such spacing"):
        traffic_from(parse_yaml(bad, "traffic.yaml"))


def test_the_sampling_and_statistics_modules_load_no_input_layer():
    import subprocess
    import sys

    code = (
        "import sys; import vbi.traffic.stream, vbi.traffic.events, vbi.traffic.extremes, "
        "vbi.traffic.distributions, vbi.traffic.flows, vbi.distributions; "
        "print(' '.join(m for m in ('pydantic', 'ruamel', "
        "'vbi.config', 'vbi.input') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_a_gross_weight_that_may_fall_below_the_unsprung_weight_is_refused():
    bad = TRAFFIC.replace("low: 8.0e4, high: 2.2e5", "high: 2.2e5")
    with pytest.raises(InputError, match=r"fleet\[0\]\.gross_weight: must stay above .* 17658 N"):
        traffic_from(parse_yaml(bad, "traffic.yaml"))


HOURLY = [0, 0, 10, 20, 40, 80, 120, 160, 200, 200, 180, 160,
          160, 160, 180, 200, 200, 160, 120, 80, 40, 20, 10, 5]  # fmt: skip


def _hourly_traffic(flow: str):
    text = TRAFFIC.replace("flow: 120.0", f"flow: {flow}")
    return traffic_from(parse_yaml(text, "traffic.yaml"))


def test_hourly_flows_reproduce_their_profile_within_sampling_error():
    """A non-homogeneous Poisson process: the count of hour h over D days is Poisson of
    mean D λ_h, independent from hour to hour; chi-square over the 24 hours, each hour
    within 4.5 σ, and the hours of no flow empty."""
    traffic = _hourly_traffic(str(HOURLY))
    days = 12
    s = generate(2026, list(traffic.lanes), list(traffic.classes), days * DAY, 1.0, 0.0)
    east = s.time[s.lane == 0]
    hour = (np.floor(east / 3600.0) % 24).astype(int)
    counts = np.bincount(hour, minlength=24)
    expected = days * np.asarray(HOURLY, float)
    assert counts[:2].tolist() == [0, 0]
    on = expected > 0
    chi2 = np.sum((counts[on] - expected[on]) ** 2 / expected[on])
    assert stats.chi2.sf(chi2, on.sum()) > 1e-3
    assert np.all(np.abs(counts[on] - expected[on]) <= 4.5 * np.sqrt(expected[on]))
    # within an hour the arrivals are uniform (a constant intensity there)
    within = (east % 3600.0)[hour == 8] / 3600.0
    assert stats.kstest(within, "uniform").pvalue > 1e-3
    # the other lane keeps its lognormal headways, and the classes their shares
    assert np.sum(s.lane == 1) > 0
    p = np.mean(s.cls == 0)
    assert abs(p - 0.75) <= 4 * np.sqrt(0.75 * 0.25 / len(s))


def test_a_named_flow_profile_is_its_shape_scaled_to_the_daily_total():
    from vbi.traffic.flows import FLOW_PROFILES

    traffic = _hourly_traffic("{profile: weekday-trucks, daily: 2400}")
    hourly = traffic.lanes[0].hourly
    shape = np.asarray(FLOW_PROFILES["weekday-trucks"])
    np.testing.assert_allclose(hourly, 2400 * shape / shape.sum(), rtol=1e-15)
    assert traffic.lanes[0].mean_rate() == pytest.approx(2400 / DAY, rel=1e-12)
    days = 6
    s = generate(5, list(traffic.lanes), list(traffic.classes), days * DAY, 1.0, 0.0)
    counts = np.bincount((np.floor(s.time[s.lane == 0] / 3600.0) % 24).astype(int), minlength=24)
    chi2 = np.sum((counts - days * hourly) ** 2 / (days * hourly))
    assert stats.chi2.sf(chi2, 24) > 1e-3
    # a flat profile of the same total is the homogeneous process's law (not its stream)
    flat = _hourly_traffic("{profile: flat, daily: 2400}").lanes[0]
    np.testing.assert_allclose(flat.hourly, 100.0, rtol=1e-15)


def test_bad_hourly_flows_name_the_key():
    with pytest.raises(InputError, match=r"lanes\[0\]\.flow: expected at least 24 items, got 2"):
        _hourly_traffic("[1, 2]")
    with pytest.raises(InputError, match=r"lanes\[0\]\.flow\[3\]: must be >= 0 trucks/h"):
        _hourly_traffic(str([1, 1, 1, -1] + [1] * 20))
    with pytest.raises(InputError, match=r"lanes\[0\]\.flow\.daily: required key is missing"):
        _hourly_traffic("{profile: weekday-trucks}")
    with pytest.raises(InputError, match=r"lanes\[0\]: the 24 hourly flows are all 0"):
        _hourly_traffic(str([0] * 24))
