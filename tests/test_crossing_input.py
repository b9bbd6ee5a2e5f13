"""Bad crossing input: clear one-line errors with the key path, exit status 1 (#5)."""

from __future__ import annotations

import pytest

from vbi.cli import main

GOOD = """\
name: t
bridge: ss-25m
vehicles:
  - model: 2-axle-rigid
    speed: 20
    start: -6
road: {profile: smooth}
solver: {dt: 0.004}
output:
  sensors: [{name: midspan, x: 12.5}]
"""


def run_cli(tmp_path, text, *extra):
    f = tmp_path / "case.yaml"
    f.write_text(text)
    return main(["run", str(f), "--no-output", *extra])


def test_good_case_runs(tmp_path, capsys):
    assert run_cli(tmp_path, GOOD, "--json") == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["case"] == "t" and out["steps"] > 0
    assert set(out["sensors"]["midspan"]) == {
        "x_m",
        "deflection",
        "moment",
        "shear",
        "acceleration",
    }
    assert out["sensors"]["midspan"]["deflection"]["daf"] > 1.0


@pytest.mark.parametrize(
    ("change", "path", "words"),
    [
        (("x: 12.5", "x: 30.0"), "output.sensors[0].x", "must be on the bridge"),
        (("start: -6", "start: 3"), "vehicles[0].start", "on the bridge at t = 0"),
        (("dt: 0.004", "dt: -0.001"), "solver.dt", "must be > 0 s"),
        (
            ("solver: {dt: 0.004}", "solver: {dt: 0.004, coupling: magic}"),
            "solver.coupling",
            "unknown coupling 'magic'",
        ),
        (("speed: 20", "speed: 20\n    acceleration: -8"), "vehicles[0].acceleration", "stops"),
        (
            ("model: 2-axle-rigid", "model: 2-axle-rigd"),
            "vehicles[0].model",
            "did you mean '2-axle-rigid'",
        ),
        (("speed: 20", "sped: 20"), "vehicles[0].sped", "unknown key 'sped'"),
        (("start: -6", "start: -6\n    direction: 2"), "vehicles[0].direction", "must be"),
    ],
)
def test_bad_case_gives_key_path_and_exit_1(tmp_path, capsys, change, path, words):
    text = GOOD.replace(*change)
    assert text != GOOD
    assert run_cli(tmp_path, text) == 1
    err = capsys.readouterr().err
    assert f"case.yaml: {path}" in err, err
    assert words in err, err
    assert "Traceback" not in err


def test_road_not_covering_the_wheel_path(tmp_path, capsys):
    csv = tmp_path / "short.csv"
    csv.write_text("x [m],elevation [m]\n" + "".join(f"{x},0.0\n" for x in range(0, 10)))
    text = GOOD.replace("road: {profile: smooth}", f"road: {{profile: file, path: {csv}}}")
    assert run_cli(tmp_path, text) == 1
    err = capsys.readouterr().err
    assert "case.yaml: road" in err and "Traceback" not in err, err


def test_set_override_and_its_errors(tmp_path, capsys):
    assert run_cli(tmp_path, GOOD, "--set", "vehicles[0].speed=25", "--json") == 0
    assert run_cli(tmp_path, GOOD, "--set", "vehicles[0].speed=-3") == 1
    err = capsys.readouterr().err
    assert "vehicles[0].speed: must be > 0 m/s" in err
    assert run_cli(tmp_path, GOOD, "--set", "novalue") == 2  # a usage error
    assert "KEY=VALUE" in capsys.readouterr().err


def test_set_inside_a_library_vehicle(tmp_path, capsys):
    """A key inside a referenced vehicle file is set by inlining the file."""
    assert run_cli(tmp_path, GOOD, "--set", "vehicles[0].model.tractor.mass=-1") == 1
    assert "vehicles[0].model.tractor.mass: must be > 0 kg" in capsys.readouterr().err


def test_validate_catches_what_run_would_reject(tmp_path, capsys):
    f = tmp_path / "case.yaml"
    f.write_text(GOOD.replace("x: 12.5", "x: 40.0"))
    assert main(["validate", str(f)]) == 1
    assert "output.sensors[0].x: must be on the bridge" in capsys.readouterr().err
    f.write_text(GOOD)
    assert main(["validate", str(f)]) == 0


def test_parts_are_checked_even_when_the_top_level_is_invalid(tmp_path, capsys):
    # a missing start used to hide every problem of the bridge, the vehicle models and the road
    text = (
        GOOD.replace("    start: -6\n", "")
        .replace("bridge: ss-25m", "bridge: ss-26m")
        .replace("model: 2-axle-rigid", "model: 2-axle-rigd")
        .replace("{profile: smooth}", "{profile: iso8608, class: Q}")
    )
    assert run_cli(tmp_path, text) == 1
    err = capsys.readouterr().err.splitlines()
    paths = [line.split(": ")[2] for line in err]
    assert paths == ["vehicles[0].start", "bridge", "vehicles[0].model", "road.class"], err


MINIMAL = (
    "name: t\nbridge: ss-25m\nvehicles:\n  - model: 2-axle-rigid\n    speed: 20\n    start: -6\n"
)


@pytest.mark.parametrize(
    ("old", "new", "path"),
    [
        ("name: t\n", "", "name"),
        ("bridge: ss-25m\n", "", "bridge"),
        ("vehicles:\n  - model: 2-axle-rigid\n    speed: 20\n    start: -6\n", "", "vehicles"),
        ("  - model: 2-axle-rigid\n    speed", "  - speed", "vehicles[0].model"),
        ("    speed: 20\n", "", "vehicles[0].speed"),
        ("    start: -6\n", "", "vehicles[0].start"),
    ],
)
def test_the_required_keys_are_those_the_readme_names(tmp_path, capsys, old, new, path):
    assert run_cli(tmp_path, MINIMAL) == 0
    capsys.readouterr()
    assert run_cli(tmp_path, MINIMAL.replace(old, new, 1)) == 1
    assert f": {path}: required key is missing" in capsys.readouterr().err


def test_set_value_errors_name_the_command_line_not_a_file_line(tmp_path, capsys):
    assert run_cli(tmp_path, GOOD, "--set", "vehicles[0].speed=abc") == 1
    err = capsys.readouterr().err
    assert "vehicles[0].speed: expected a number, got 'abc' (value from --set)" in err
    assert "(line" not in err


def test_missing_vehicle_path_is_file_not_found(tmp_path, capsys):
    assert run_cli(tmp_path, GOOD.replace("model: 2-axle-rigid", "model: ./nothere.yaml")) == 1
    err = capsys.readouterr().err
    assert "vehicles[0].model: vehicle file not found:" in err and "nothere.yaml" in err
    assert "library" not in err
