"""vbi traffic (#19): events run through the batch engine; a lone truck equals vbi run, a
stream of identical trucks has the single truck's static extreme as characteristic value,
a killed run resumes losing and duplicating nothing, a WIM record is replayed exactly."""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import vbi
from vbi.batch import read_table, run_seed, run_study
from vbi.config import dump_yaml, parse_yaml
from vbi.traffic.lifetime import event_effects, lifetime_statistics
from vbi.traffic.stream import DAY
from vbi.traffic.study import load_traffic, traffic_from, traffic_study

ROOT = Path(__file__).resolve().parent.parent

BRIDGE = {
    "name": "coarse-20m",
    "spans": [20.0],
    "supports": ["pinned", "pinned"],
    "elements_per_span": 10,
    "section": {"E": 3.5e10, "I": 1.39, "mass_per_length": 18000.0},
    "damping": {"ratio": 0.03},
}

TRAFFIC = """
name: identical-trucks
seed: 11
lanes:
  - {name: east, direction: 1, headway: {distribution: fixed, value: 21600.0}}
fleet:
  - name: two
    model: 2-axle-rigid
    share: 1
    gross_weight: {distribution: fixed, value: 1.6e5}
    axle_shares: {mean: [0.4, 0.6]}
    spacings: [{distribution: fixed, value: 5.0}]
    speed: {distribution: fixed, value: 22.0}
road: {profile: iso8608, class: A}
approach: 5.0
solver: {dt: 0.01}
output: {sensors: [{name: midspan, x: 10.0}]}
statistics: {bootstrap: 20}
"""


@pytest.fixture(scope="module")
def identical(tmp_path_factory):
    d = tmp_path_factory.mktemp("traffic")
    traffic = traffic_from(parse_yaml(TRAFFIC, str(d / "traffic.yaml"), d / "traffic.yaml"))
    study = traffic_study(traffic, BRIDGE, 3.0)
    report = run_study(study, d / "out.h5", jobs=1)
    assert report.ok
    return study, read_table(d / "out.h5"), d


def _single(study, index: int):
    """Event ``index`` run alone, as ``vbi run`` runs a case file, with the event's seed."""
    from vbi.checks import case_from_document

    doc = parse_yaml(dump_yaml(study.event_case(index)), "event.yaml")
    return vbi.simulate(case_from_document(doc), seed=run_seed(study.seed, index))


def test_events_of_a_lone_truck_equal_vbi_run(identical):
    study, table, _ = identical
    assert study.n_runs == 9 and set(study.events.sizes()) == {1}
    row = int(np.flatnonzero(table.index == 5)[0])
    single = _single(study, 5).summary()["sensors"]["midspan"]
    for effect, cols in (("moment", "moment"), ("deflection", "deflection")):
        unit = "nm" if effect == "moment" else "m"
        for kind in ("static", "dynamic"):
            got = table.sensors["midspan"][f"{cols}_{kind}"][row]
            want = single[effect][f"{kind}_extreme_{unit}"]
            assert got == pytest.approx(want, rel=1e-12, abs=0.0)


def test_characteristic_static_of_identical_trucks_is_the_single_truck_static_extreme(identical):
    study, table, _ = identical
    single = _single(study, 0).summary()["sensors"]["midspan"]["moment"]["static_extreme_nm"]
    static, dynamic = event_effects(table, "midspan", "moment")
    np.testing.assert_allclose(static, single, rtol=1e-12)
    stats = lifetime_statistics(table, study.days, bootstrap=20, entropy=study.seed)
    moment = next(s for s in stats if s["effect"] == "moment")
    assert moment["fitted_blocks"] == 3
    assert moment["static_fit"]["distribution"] == "point"
    assert moment["characteristic_static"] == pytest.approx(single, rel=1e-12)
    # each event has its own road realisation: the dynamic maxima differ, and are fitted
    assert np.ptp(dynamic) > 0
    assert moment["dynamic_fit"]["distribution"] == "gumbel"
    assert moment["assessment_daf"] == pytest.approx(
        moment["characteristic_dynamic"] / single, rel=1e-12
    )


def test_event_parameters_name_the_trucks(identical):
    _, table, _ = identical
    days = np.asarray(table.values["day"])
    assert sorted(days.tolist()) == [0] * 3 + [1] * 3 + [2] * 3
    trucks = table.values["trucks"][0]
    assert trucks[0]["class"] == "two" and trucks[0]["gross_weight_n"] == pytest.approx(1.6e5)
    assert table.values["n_trucks"][0] == 1


def test_the_traffic_command_prints_the_assessment_daf(tmp_path, capsys):
    from vbi.cli import main

    (tmp_path / "traffic.yaml").write_text(TRAFFIC)
    (tmp_path / "bridge.yaml").write_text(json.dumps(BRIDGE))
    args = [
        "traffic",
        str(tmp_path / "traffic.yaml"),
        "--bridge",
        str(tmp_path / "bridge.yaml"),
        "--days",
        "3",
        "-o",
        str(tmp_path / "out.h5"),
        "-j",
        "1",
        "--json",
    ]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["events"] == 9 and out["computed"] == 9 and out["failed"] == 0
    moment = next(s for s in out["statistics"] if s["effect"] == "moment")
    assert moment["assessment_daf"] > 1.0
    plot = [] if importlib.util.find_spec("matplotlib") is None else ["--plot", str(tmp_path / "f")]
    assert main([*args[:-1], "--resume", "--json", *plot]) == 0  # complete: nothing to compute
    again = json.loads(capsys.readouterr().out)
    assert again["computed"] == 0 and again["already_done"] == 9
    if plot:
        assert (tmp_path / "f-daf-midspan-moment.png").stat().st_size > 0
        assert (tmp_path / "f-maxima-midspan-moment.png").stat().st_size > 0
    assert main([*args[:4], "-o", str(tmp_path / "x.h5")]) == 1  # no --days
    assert "--days: required" in capsys.readouterr().err


def _rows(path: Path) -> int:
    try:
        with h5py.File(path, "r", locking=False) as f:
            return int(f["runs"].attrs["rows"])
    except (OSError, KeyError):
        return 0


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_kill_then_resume_loses_and_duplicates_no_event(tmp_path):
    from vbi.batch.journal import journal_path, scan

    # 28 events a day (56 in all), each long enough for the kill to land mid-way
    text = TRAFFIC.replace("value: 21600.0", "value: 3000.0").replace("dt: 0.01", "dt: 0.002")
    (tmp_path / "traffic.yaml").write_text(text)
    (tmp_path / "bridge.yaml").write_text(json.dumps(BRIDGE))
    out = tmp_path / "killed.h5"
    cmd = [
        sys.executable,
        "-m",
        "vbi",
        "traffic",
        str(tmp_path / "traffic.yaml"),
        "--bridge",
        str(tmp_path / "bridge.yaml"),
        "--days",
        "2",
        "-o",
        str(out),
        "-j",
        "2",
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [*cmd, "--batch-size", "1", "--no-progress"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while _rows(out) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, "the run ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        time.sleep(0.5)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    journal = scan(journal_path(out))
    assert journal is not None, "the run completed before it was killed"
    done = len(journal.indices)
    assert 3 <= done < 56
    result = subprocess.run(
        [*cmd, "--resume", "--json"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=240
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["already_done"] == done and summary["computed"] == 56 - done
    final = read_table(out)
    assert final.index.tolist() == list(range(56))
    with h5py.File(out, "r") as f:
        assert sorted(f["runs/index"][()].tolist()) == list(range(56))
    # the same numbers as an uninterrupted run
    traffic = load_traffic(tmp_path / "traffic.yaml")
    study = traffic_study(traffic, BRIDGE, 2.0)
    for i in (0, 55):
        row = int(np.flatnonzero(final.index == i)[0])
        single = _single(study, i).summary()["sensors"]["midspan"]["moment"]
        assert final.sensors["midspan"]["moment_dynamic"][row] == pytest.approx(
            single["dynamic_extreme_nm"], rel=1e-12
        )


WIM = """time_s,lane,speed_kmh,n_axles,w1_kg,w2_kg,w3_kg,s1_m,s2_m
10.0,east,79.2,2,6000,10000,,5.2,
50.5,1,81.0,3,6500,8000,8200,4.4,1.35
20000.0,east,75.6,2,5000,7000,,4.9,
"""


def test_a_wim_record_is_replayed_exactly(tmp_path):
    from vbi.traffic.wim import fit_fleet, read_wim, replay_stream

    (tmp_path / "wim.csv").write_text(WIM)
    text = TRAFFIC.replace("road:", "wim: wim.csv\nroad:").replace(
        "fleet:",
        "fleet:\n  - {name: three, model: 3-axle-rigid, share: 1, speed: "
        "{distribution: fixed, value: 20.0}}",
    )
    (tmp_path / "traffic.yaml").write_text(text)
    traffic = load_traffic(tmp_path / "traffic.yaml")
    stream, digest, span = replay_stream(traffic, None)
    assert span == 1.0 and len(stream) == 3
    np.testing.assert_array_equal(stream.time, [10.0, 50.5, 20000.0])
    np.testing.assert_allclose(stream.speed, np.array([79.2, 81.0, 75.6]) / 3.6, rtol=1e-15)
    np.testing.assert_allclose(
        stream.gross_weight, np.array([16000, 22700, 12000]) * 9.81, rtol=1e-15
    )
    assert stream.cls.tolist() == [1, 0, 1]  # by axle count: 'two' has 2, 'three' 3
    np.testing.assert_array_equal(stream.spacings[1], [4.4, 1.35])
    np.testing.assert_allclose(stream.shares[0, :2], [6000 / 16000, 10000 / 16000], rtol=1e-15)
    study = traffic_study(traffic, BRIDGE, span, stream=stream, wim_digest=digest)
    vehicle = study.vehicle(0)
    from vbi.traffic.fleet import vehicle_model

    loads = vehicle_model(vehicle).static_axle_loads(9.81)
    np.testing.assert_allclose(loads, [6000 * 9.81, 10000 * 9.81], rtol=1e-10)
    table = read_wim(str(tmp_path / "wim.csv"), ["east"], [("three", 3), ("two", 2)])
    fitted = fit_fleet(table, ["east"], [("three", "3-axle-rigid", 3), ("two", "2-axle-rigid", 2)])
    assert fitted["lanes"][0]["flow"] == pytest.approx(3 / 6.0)  # over 6 whole hours
    two = next(c for c in fitted["fleet"] if c["name"] == "two")
    assert two["share"] == pytest.approx(2 / 3)
    assert two["gross_weight"]["mean"] == pytest.approx(14000 * 9.81)
    assert DAY == 86400.0


def test_a_bad_wim_row_is_one_line_with_its_row(tmp_path):
    from vbi.errors import InputError
    from vbi.traffic.wim import read_wim

    (tmp_path / "wim.csv").write_text(WIM.replace("79.2", "fast"))
    with pytest.raises(InputError, match=r"truck 1, speed_kmh: expected a number, got 'fast'"):
        read_wim(str(tmp_path / "wim.csv"), ["east"], [("two", 2), ("three", 3)])


def test_fit_wim_writes_a_valid_traffic_file_of_the_table(tmp_path, capsys):
    from vbi.cli import main
    from vbi.traffic.wim import wim_table

    example = ROOT / "cases" / "traffic"
    out = tmp_path / "fitted.yaml"
    args = ["traffic", str(example / "two-lane-highway.yaml")]
    assert main([*args, "--wim", str(example / "wim-example.csv"), "--fit-wim", str(out)]) == 0
    assert "trucks fitted" in capsys.readouterr().out
    fitted = load_traffic(out)  # a valid traffic file
    original = load_traffic(example / "two-lane-highway.yaml")
    table = wim_table(original, str(example / "wim-example.csv"))
    five = next(c for c in fitted.spec.fleet if c.name == "5-axle")
    rows = table.cls == [c.name for c in original.spec.fleet].index("5-axle")
    assert five.speed.mean == pytest.approx(np.mean(table.speed[rows]), rel=1e-12)
    assert five.share == pytest.approx(np.mean(rows), rel=1e-12)
    # the example stream's speeds: normal(22, 1.5) truncated; the fit is within its error
    assert abs(five.speed.mean - 22.0) < 4 * 1.5 / np.sqrt(rows.sum())
    east = fitted.spec.lanes[0]
    assert east.flow == pytest.approx(np.sum(table.lane == 0) / 2.0)  # trucks in 2 hours


def test_a_bad_solver_or_sensor_is_an_error_at_its_key_before_any_run(tmp_path):
    from vbi.errors import InputError

    bad = TRAFFIC.replace("solver: {dt: 0.01}", "solver: {dtt: 0.01}")
    traffic = traffic_from(parse_yaml(bad, "traffic.yaml"))
    with pytest.raises(InputError, match=r"traffic.yaml: solver.dtt: unknown key 'dtt'"):
        traffic_study(traffic, BRIDGE, 1.0)
    bad = TRAFFIC.replace("x: 10.0", "x: 30.0")
    traffic = traffic_from(parse_yaml(bad, "traffic.yaml"))
    with pytest.raises(InputError, match=r"output.sensors\[0\].x: must be on the bridge"):
        traffic_study(traffic, BRIDGE, 1.0)


def test_a_modal_library_bridge_keeps_its_mode_file(tmp_path):
    """Other bridge kinds: the events of a modal bridge find the mode file of its bridge file."""
    traffic = traffic_from(parse_yaml(TRAFFIC.replace("x: 10.0", "x: 12.5"), "traffic.yaml"))
    study = traffic_study(traffic, "two-girder-deck", 1.0)  # the first event is checked
    assert Path(study.event_case(0)["bridge"]["file"]).is_file()


def test_a_wim_record_of_whole_days_is_fitted_with_hourly_flows():
    from vbi.traffic.flows import hourly_arrivals
    from vbi.traffic.wim import WimTable, fit_fleet

    rng = np.random.default_rng(1)
    profile = np.r_[np.zeros(4), np.full(16, 30.0), np.full(4, 5.0)]  # trucks/h
    time = np.concatenate([d * DAY + hourly_arrivals(rng, profile) for d in range(3)])
    time = np.append(time, 3.2 * DAY)  # a part of a fourth day: not a whole day, left out
    n = len(time)
    loads = np.tile([6000.0 * 9.81, 10000.0 * 9.81], (n, 1))
    table = WimTable(time, np.zeros(n, int), np.full(n, 22.0), np.zeros(n, int), loads,
                     np.full((n, 1), 5.0), "x")  # fmt: skip
    fitted = fit_fleet(table, ["east"], [("two", "2-axle-rigid", 2)])
    hour = (np.floor(time[:-1] / 3600.0) % 24).astype(int)
    want = np.bincount(hour, minlength=24) / 3.0
    np.testing.assert_array_equal(fitted["lanes"][0]["flow"], want)
    assert fitted["lanes"][0]["flow"][:4] == [0.0] * 4
    text = TRAFFIC.replace(
        "- {name: east, direction: 1, headway: {distribution: fixed, value: 21600.0}}",
        f"- {{name: east, direction: 1, flow: {fitted['lanes'][0]['flow']}}}",
    )
    traffic = traffic_from(parse_yaml(text, "fitted.yaml"))  # a valid traffic file
    np.testing.assert_allclose(traffic.lanes[0].hourly, want, rtol=1e-15)
