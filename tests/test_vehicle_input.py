"""Vehicle files: bad input gives one clear line per problem (file, key path, units), exit 1;
the library loads; ``vbi vehicle`` prints what it promises."""

from __future__ import annotations

import json

import pytest

from vbi.cli import main
from vbi.config import library_names

GOOD = """\
name: t
kind: articulated
dimensions: {dims}
tractor:
  mass: {mass}
  pitch_inertia: 4600
{roll_t}  axles:
    - {{x: 1.5, unsprung_mass: 700, suspension: {{k: {k}, c: 1.0e4}}, tyre: {{k: 1.75e6}}{track}}}
    - {{x: {x2}, unsprung_mass: 1100, suspension: {{k: 1.0e6}}, tyre: {{k: 3.5e6}}{track}}}
trailer:
  mass: 31450
  pitch_inertia: 163000
{roll_s}{articulation}  axles:
    - {{x: -3.0, unsprung_mass: 750, suspension: {{k: 1.0e6}}, tyre: {{k: 3.5e6}}{track}}}
"""


def vehicle_file(tmp_path, **changes):
    values = {
        "dims": 2,
        "mass": 4500,
        "k": 4.0e5,
        "x2": -2.0,
        "track": "",
        "roll_t": "",
        "roll_s": "",
        "articulation": "  articulation: {x_tractor: -1.5, x_trailer: 6.15, z_tractor: 0.2, "
        "z_trailer: -0.6}\n",
    }
    values.update(changes)
    path = tmp_path / "truck.yaml"
    path.write_text(GOOD.format(**values))
    return path


def ax(x):
    """An axle in flow style at x [m]."""
    return f"{{x: {x}, unsprung_mass: 1, suspension: {{k: 1e5}}, tyre: {{k: 1e6}}}}"


def errors(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


BAD = [
    ({"mass": -4500}, "tractor.mass: must be > 0 kg, got -4500"),
    ({"mass": 0}, "tractor.mass: must be > 0 kg, got 0"),
    ({"k": 0.0}, "tractor.axles[0].suspension.k: must be > 0 N/m, got 0.0"),
    ({"k": -1.0}, "tractor.axles[0].suspension.k: must be > 0 N/m, got -1.0"),
    ({"articulation": ""}, "trailer.articulation: required key is missing: a trailer rests"),
    ({"x2": 2.0}, "tractor.axles: axles must be listed front to rear"),
    (
        {"dims": 3, "roll_t": "  roll_inertia: 2500\n", "roll_s": "  roll_inertia: 3e4\n"},
        "tractor.axles[0].track: required for dimensions: 3",
    ),
    (
        {"dims": 2, "roll_t": "  roll_inertia: 2500\n"},
        "tractor.roll_inertia: applies only to dimensions: 3",
    ),
    ({"dims": 3, "track": ", track: 2.0"}, "tractor.roll_inertia: required for dimensions: 3"),
    ({"track": ", track: 2.0"}, "tractor.axles[0].track: applies only to dimensions: 3"),
    ({"dims": 4}, "dimensions: must be 2 or 3, got 4"),
]


@pytest.mark.parametrize(("changes", "message"), BAD)
@pytest.mark.parametrize("command", ["vehicle", "validate"])
def test_bad_input_is_one_clear_line_exit_1(tmp_path, capsys, changes, message, command):
    path = vehicle_file(tmp_path, **changes)
    code, err = errors(capsys, [command, str(path)])
    assert code == 1
    assert any(line.startswith(f"error: {path}: {message}") for line in err), err
    assert all("Traceback" not in line for line in err)


def test_good_file_validates(tmp_path, capsys):
    path = vehicle_file(tmp_path)
    assert main(["validate", str(path)]) == 0
    assert "ok (vehicle)" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "kind: rigit\ntractor: {mass: 1}\n",
            "kind: unknown vehicle kind 'rigit'; did you mean 'rigid'?",
        ),
        ("tractor: {mass: 1}\n", "kind: required key is missing; one of: articulated"),
        ("kind: rigid\ntractor: {mass: 1, axles: []}\n", "tractor.axles: "),
        (
            "kind: rigid\ntractor: {mass: 1, axles: [{x: 0, unsprung_mass: 1, suspension: {k: 1},"
            " tyre: {k: 1}}], trailer: {}}\n",
            "tractor.trailer: unknown key",
        ),
        (
            "kind: rigid\ntrailer: {mass: 1}\ntractor: {mass: 1}\n",
            "a rigid vehicle has no 'trailer'",
        ),
        (
            f"kind: quarter-car\ntractor: {{mass: 1, axles: [{ax(0)}, {ax(-1)}]}}\n",
            "tractor.axles: ",
        ),
        ("kind: sprung-mass\nmass: 5750\nspring: {k: -1}\n", "spring.k: must be > 0 N/m"),
        ("kind: moving-mass\nmass: -1\n", "mass: must be > 0 kg"),
        (
            "kind: moving-force\naxles: [{x: 0, load: 1e5}, {x: 1, load: 1e5}]\n",
            "axles: axles must be listed front to rear",
        ),
        ("kind: moving-force\naxles: [{x: 0, load: 0}]\n", "axles[0].load: must be > 0 N"),
        (
            f"kind: rigid\ntractor: {{mass: 1e4, axles: [{ax(1)}, {ax(-1)}]}}\n",
            "tractor.pitch_inertia: required key is missing",
        ),
        (
            "kind: rigid\ndimensions: 2\ntractor: {mass: 1e4, axles: [{x: 1, unsprung_mass: 1, "
            "left: {tyre: {k: 1}}, suspension: {k: 1e5}, tyre: {k: 1e6}}]}\n",
            "tractor.axles[0].left: per-side values need dimensions: 3",
        ),
        (
            f"kind: rigid\ntractor: {{mass: 1e4, axles: [{ax(1)}]}}\n"
            "towed: {offset: 10, vehicle: no-such-vehicle}\n",
            "towed.vehicle: no vehicle named 'no-such-vehicle'",
        ),
        (
            f"kind: rigid\ntractor: {{mass: 1e4, pitch_inertia: 1e4, axles: [{ax(3)}, {ax(-3)}]}}\n"
            "towed: {offset: 5, vehicle: quarter-car}\n",
            "towed: offset must put the towed vehicle's front axle behind the lead's last axle "
            "(offset > 6 m), got 5",
        ),
    ],
)
def test_bad_input_messages(tmp_path, capsys, text, message):
    path = tmp_path / "v.yaml"
    path.write_text(text)
    code, err = errors(capsys, ["vehicle", str(path)])
    assert code == 1
    assert any(line.startswith(f"error: {path}: {message}") for line in err), err


def test_misspelt_axle_key_is_one_line(tmp_path, capsys):
    text = (
        "kind: rigid\ntractor: {mass: 1e4, pitch_inertia: 1e4, axles: [{x: 1, unsprung_mas: 1,"
        " suspension: {k: 1e5}, tyre: {k: 1e6}}, {x: -1, unsprung_mass: 1, suspension: {k: 1e5},"
        " tyre: {k: 1e6}}]}\n"
    )
    path = tmp_path / "v.yaml"
    path.write_text(text)
    code, err = errors(capsys, ["validate", str(path)])
    # not also "tractor.axles[0].unsprung_mass: required key is missing (an axle total ...)"
    assert code == 1
    assert err == [
        f"error: {path}: tractor.axles[0].unsprung_mas: unknown key 'unsprung_mas'; "
        "did you mean 'unsprung_mass'? (line 2)"
    ]


def test_articulated_1_plus_1_is_rejected(tmp_path, capsys):
    text = GOOD.format(
        dims=2,
        mass=4500,
        k=4e5,
        x2=-2.0,
        track="",
        roll_t="",
        roll_s="",
        articulation="  articulation: {x_tractor: -1.5, x_trailer: 6.15}\n",
    ).replace(
        "    - {x: -2.0, unsprung_mass: 1100, suspension: {k: 1.0e6}, tyre: {k: 3.5e6}}\n", ""
    )
    path = tmp_path / "v.yaml"
    path.write_text(text)
    code, err = errors(capsys, ["validate", str(path)])
    assert code == 1 and "needs at least 3 axles" in err[0]


def test_mechanism_is_rejected(tmp_path, capsys):
    """1 tractor axle + 2 trailer axles with the hinge right above the tractor axle: the
    tractor pitches freely about it."""
    text = """kind: articulated
tractor: {mass: 5e3, pitch_inertia: 5e3, axles: [{x: -1, unsprung_mass: 500,
  suspension: {k: 1e6}, tyre: {k: 2e6}}]}
trailer: {mass: 2e4, pitch_inertia: 2e5, articulation: {x_tractor: -1, x_trailer: 5},
  axles: [{x: -3, unsprung_mass: 500, suspension: {k: 1e6}, tyre: {k: 2e6}},
          {x: -4, unsprung_mass: 500, suspension: {k: 1e6}, tyre: {k: 2e6}}]}
"""
    path = tmp_path / "v.yaml"
    path.write_text(text)
    code, err = errors(capsys, ["vehicle", str(path)])
    assert code == 1 and "is a mechanism on a rigid road" in err[0]


def test_library_has_the_promised_vehicles():
    names = set(library_names("vehicle"))
    assert {
        "quarter-car",
        "2-axle-rigid",
        "3-axle-rigid",
        "4-axle-articulated",
        "5-axle-articulated",
        "5-axle-articulated-3d",
        "yang-yau-sprung-mass",
        "truck-and-drawbar-trailer",
    } <= names


@pytest.mark.parametrize("name", library_names("vehicle"))
def test_library_files_validate_and_cite_a_source(name, capsys):
    from vbi.input import load_vehicle

    assert load_vehicle(name).source
    assert main(["vehicle", name]) == 0
    out = capsys.readouterr().out
    assert "natural frequencies on a rigid road [Hz]" in out and "gross weight" in out


def test_vehicle_json(capsys):
    assert main(["vehicle", "5-axle-articulated", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dofs"][:3] == ["y_T", "theta_T", "theta_S"]
    assert len(info["frequencies_hz"]) == len(info["dofs"]) == 8
    assert sum(info["static_wheel_loads_n"]) == pytest.approx(info["gross_weight_n"], 1e-12)
    assert info["gross_weight_n"] == pytest.approx(40000 * 9.81)
    assert info["axle_offsets_m"][0] == 0.0 and len(info["axle_offsets_m"]) == 5
    assert len(info["vehicles"]) == 1


def test_vehicle_json_towed(capsys):
    assert main(["vehicle", "truck-and-drawbar-trailer", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    lead, towed = info["vehicles"]
    assert info["dofs"] == lead["dofs"] and lead["offset_m"] == 0.0
    assert towed["offset_m"] == 9.5 and towed["name"] == "drawbar-trailer"
    assert info["total_gross_weight_n"] == pytest.approx(
        lead["gross_weight_n"] + towed["gross_weight_n"]
    )


def test_moving_force_json(tmp_path, capsys):
    path = tmp_path / "f.yaml"
    path.write_text("kind: moving-force\naxles: [{x: 0, load: 1e5}, {x: -4, load: 5e4}]\n")
    assert main(["vehicle", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dofs"] == [] and info["frequencies_hz"] == []
    assert info["static_wheel_loads_n"] == [1e5, 5e4] and info["name"] == "f"


def test_specs_built_without_context_are_still_checked():
    """Code that validates a spec directly (no file, no context) gets the same 3D checks."""
    from pydantic import ValidationError

    from vbi.input import RigidSpec

    axle = {"x": 0.0, "unsprung_mass": 700.0, "suspension": {"k": 4e5}, "tyre": {"k": 1.75e6}}
    data = {
        "kind": "rigid",
        "dimensions": 3,
        "tractor": {"mass": 4500.0, "roll_inertia": 1e3, "axles": [axle]},
    }
    with pytest.raises(ValidationError, match=r"tractor.axles\[0\].track: required"):
        RigidSpec.model_validate(data)
    data["tractor"]["axles"][0]["track"] = 2.0
    assert RigidSpec.model_validate(data).tractor.axles[0].track == 2.0
