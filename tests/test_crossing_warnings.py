"""Time-step rule, warnings for suspicious input, lift-off, non-convergence (#5)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from crossing import SS25, make_case

from vbi.cli import main
from vbi.errors import RunError
from vbi.simulate import simulate
from vbi.timestep import choose_dt, coarse_dt_warnings, round_down_nice

QC = [{"model": "quarter-car", "speed": 20.0, "start": -5.0}]


def test_round_down_nice():
    assert round_down_nice(1.7e-3) == 1e-3
    assert round_down_nice(4.99e-4) == 2e-4
    assert round_down_nice(5e-4) == 5e-4
    assert round_down_nice(0.03) == 0.02


def test_choose_dt_takes_the_tightest_limit():
    # vehicle 10 Hz -> 5 ms; bridge third mode 30 Hz -> 1.67 ms; road at 25 m/s -> 1 ms
    assert choose_dt([1.5, 10.0], [4.0, 16.0, 30.0], 25.0, rough_road=True) == 1e-3
    assert choose_dt([1.5, 10.0], [4.0, 16.0, 30.0], 25.0, rough_road=False) == 1e-3
    assert choose_dt([1.5, 10.0], [4.0], 25.0, rough_road=False) == 5e-3
    assert choose_dt([], [4.0], 25.0, rough_road=False) == 1e-2


def test_dt_chosen_when_absent_resolves_vehicle_and_bridge():
    res = simulate(make_case(vehicles=QC))
    f_v = 9.0  # the quarter-car's wheel hop is near 9 Hz
    assert res.dt <= 1 / (20 * f_v)
    assert not any("coarse" in w for w in res.warnings)


def test_coarse_dt_is_warned_about():
    assert coarse_dt_warnings(0.02, [1.2, 9.0])
    assert not coarse_dt_warnings(0.005, [1.2, 9.0])
    res = simulate(make_case(vehicles=QC, solver={"dt": 0.02}))
    assert any("coarse" in w and "wheel hop" in w for w in res.warnings)


def test_speed_no_road_vehicle_drives_is_warned_about():
    res = simulate(
        make_case(
            vehicles=[{"model": "quarter-car", "speed": 70.0, "start": -5.0}], solver={"dt": 2e-3}
        )
    )
    assert any("faster than road vehicles drive" in w for w in res.warnings)


def test_coarse_step_at_high_speed_warns_instead_of_failing_on_the_road():
    # 80 m/s with dt = 0.05 s: 4 m a step, so the last step passes the end of the crossing by
    # more than the road's 1 m margin; the road must still cover it, and both are warned about
    res = simulate(
        make_case(
            vehicles=[{"model": "2-axle-rigid", "speed": 80.0, "start": -10.0}],
            road={"profile": "iso8608", "class": "A", "seed": 1},
            solver={"dt": 0.05},
        )
    )
    assert any("faster than road vehicles drive" in w for w in res.warnings)
    assert any("coarse" in w for w in res.warnings)


def test_lift_off_is_detected_reported_and_warned():
    # a 40 mm deep, 0.6 m long pothole at 25 m/s: the wheel cannot follow its floor
    bump = {"profile": "pothole", "at": 5.0, "length": 0.6, "depth": 0.04}
    res = simulate(
        make_case(
            vehicles=[{"model": "quarter-car", "speed": 25.0, "start": -5.0}],
            road=bump,
            solver={"dt": 5e-4, "contact": "bilateral"},
        )
    )
    assert res.lift_off
    event = res.lift_off[0]
    assert event.wheel == 0 and event.on_bridge
    assert 9.7 / 25.0 < event.t_start < event.t_end < 11.0 / 25.0  # in and just after it
    assert (res.contact_force[:, 0] <= 0).any()
    assert any("lift-off" in w for w in res.warnings)
    assert res.summary()["lift_off"] is True
    (first, *_) = res.summary()["lift_off_events"]
    assert first["wheel"] == "v1-a1" and first["on_bridge"] is True
    assert first["t_start_s"] == pytest.approx(event.t_start)
    smooth = simulate(make_case(vehicles=QC, solver={"dt": 2e-3}))
    assert not smooth.lift_off and smooth.summary()["lift_off"] is False
    # unilateral contact (the default): the wheel flies over the pothole, zero force
    flies = simulate(
        make_case(
            vehicles=[{"model": "quarter-car", "speed": 25.0, "start": -5.0}],
            road=bump,
            solver={"dt": 5e-4},
        )
    )
    assert flies.contact_force.min() == 0.0
    spell = flies.lift_off[0]
    assert spell.airborne and spell.t_start < spell.landing
    assert spell.distance == pytest.approx(25.0 * (spell.landing - spell.t_start))
    assert any(w.startswith("airborne:") for w in flies.warnings)
    assert not any("lift-off" in w for w in flies.warnings)
    (first, *_) = flies.summary()["lift_off_events"]
    assert first["airborne"] and first["landing_s"] == pytest.approx(spell.landing)
    assert first["distance_m"] == pytest.approx(spell.distance)


def test_iterative_non_convergence_fails_clearly_or_warns():
    case = make_case(
        vehicles=QC,
        solver={"dt": 2e-3, "coupling": "iterative", "tolerance": 1e-15, "max_iterations": 1},
    )
    with pytest.raises(RunError, match="did not converge"):
        simulate(case)
    case = make_case(
        vehicles=QC,
        solver={
            "dt": 2e-3,
            "coupling": "iterative",
            "tolerance": 1e-15,
            "max_iterations": 1,
            "on_nonconvergence": "warn",
        },
    )
    res = simulate(case)
    assert any("did not converge" in w for w in res.warnings)


def test_non_convergence_exits_1_without_traceback(tmp_path, capsys):
    f = tmp_path / "c.yaml"
    f.write_text(
        "name: c\nbridge: ss-25m\nvehicles: [{model: quarter-car, speed: 20, "
        "start: -5}]\nsolver: {dt: 0.002, coupling: iterative, tolerance: 1.0e-15, "
        "max_iterations: 1}\n"
    )
    assert main(["run", str(f), "--no-output"]) == 1
    err = capsys.readouterr().err
    assert "did not converge" in err and "Traceback" not in err


def test_run_json_has_every_documented_key(tmp_path, capsys):
    f = tmp_path / "c.yaml"
    f.write_text(
        "name: c\nbridge: ss-25m\nvehicles: [{model: 5-axle-articulated-3d, speed: 20, "
        "start: -15}]\nroad: {profile: iso8608, class: A, seed: 3}\n"
        "solver: {dt: 0.002, coupling: iterative}\n"
    )
    assert main(["run", str(f), "--json", "-o", str(tmp_path / "c.h5")]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "case",
        "coupling",
        "dt_s",
        "steps",
        "wall_s",
        "sensors",
        "wheels",
        "lift_off",
        "warnings",
        "iterations",
    ):
        assert key in out
    assert out["coupling"] == "iterative" and out["iterations"]["max"] >= 1
    mid = out["sensors"]["midspan"]
    assert set(mid["deflection"]) == {"dynamic_extreme_m", "static_extreme_m", "daf"}
    assert set(mid["moment"]) == {"dynamic_extreme_nm", "static_extreme_nm", "daf"}
    assert mid["moment"]["daf"] > 0.9 and mid["x_m"] == 12.5
    assert len(out["wheels"]) == 10  # 5 axles, two wheels each
    sides = {w["side"] for w in out["wheels"]}
    assert sides == {"left", "right"}
    loads = np.array([w["static_n"] for w in out["wheels"]])
    assert all(w["min_n"] <= w["static_n"] * 1.5 for w in out["wheels"])
    assert loads.min() > 0
    assert (tmp_path / "c.h5").is_file()


def test_default_sensors_cover_every_span_and_support():
    case = make_case(
        bridge={
            "spans": [20.0, 30.0],
            "supports": ["pinned"] * 3,
            "elements_per_span": 10,
            "section": SS25["section"],
        },
        vehicles=QC,
        solver={"dt": 4e-3},
        output={},
    )
    res = simulate(case)
    assert [(s.name, s.x) for s in res.sensors] == [
        ("span1-mid", 10.0),
        ("span2-mid", 35.0),
        ("support2", 20.0),
    ]
    # hogging over the interior support: the static moment there is negative
    assert res.sensor("support2").moment_static.min() < 0
    d = res.sensor("support2").summary()["moment"]
    assert d["static_extreme_nm"] < 0 and d["daf"] > 0.9
