"""Road specs: the three forms, errors with key paths, and the ``vbi profile`` / ``vbi validate``
command lines."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pydantic import ValidationError

from vbi.cli import main
from vbi.config import parse_yaml
from vbi.errors import InputError
from vbi.input import ComponentsRoad, Iso8608Spec, RoadSpec, TwoTrackRoad, road_spec_from
from vbi.road import RoadExtent, build_road
from vbi.spec import Spec


def errors(text: str) -> list[str]:
    with pytest.raises(InputError) as info:
        road_spec_from(parse_yaml(text, "road.yaml"))
    return [str(p) for p in info.value.problems]


BAD_SPECS = {
    "unknown type": ("profile: isooo\n", "road.yaml: profile: unknown profile type 'isooo'; "
                     "expected one of: smooth, iso8608, harmonic, step, ramp, bump, pothole, "
                     "plank, file (line 1)"),
    "typo type": ("profile: harmonik\n", "road.yaml: profile: unknown profile type 'harmonik' "
                  "(did you mean 'harmonic'?); expected one of: smooth, iso8608, "),
    "class Z": ("profile: iso8608\nclass: Z\n",
                "road.yaml: class: must be 'A', 'B', 'C', 'D', 'E', 'F', 'G' or 'H', got 'Z' "
                "(line 2)"),
    "negative wavelength": ("profile: harmonic\namplitude: 0.01\nwavelength: -3\n",
                            "road.yaml: wavelength: must be > 0 m, got -3.0 (line 3)"),
    "missing key": ("profile: bump\nat: 2\nheight: 0.1\n",
                    "road.yaml: length: required key is missing"),
    "unknown key": ("profile: iso8608\nclass: B\nsed: 3\n",
                    "road.yaml: sed: unknown key 'sed'; did you mean 'seed'? (line 3)"),
    "class and gd0": ("profile: iso8608\nclass: B\ngd0: 1e-6\n", "give either 'class'"),
    "dx too coarse": ("profile: iso8608\nclass: B\ndx: 0.2\n",
                      "road.yaml: dx: must be < 1/(2 × band upper limit) = 0.125 m to resolve "
                      "4 cycle/m, got 0.2 m (line 3)"),
    "band reversed": ("profile: iso8608\nclass: B\nband: [4, 0.01]\n",
                      "road.yaml: band: must be [low, high] with low < high"),
    "negative seed": ("profile: iso8608\nclass: B\nseed: -1\n",
                      "road.yaml: seed: must be an integer >= 0, got -1 (line 3)"),
    "window zero": ("profile: smooth\nenvelope: {window: 0}\n",
                    "road.yaml: envelope.window: must be > 0 m, got 0.0 (line 2)"),
    "to before from": ("profile: harmonic\namplitude: 1\nwavelength: 2\nfrom: 5\nto: 1\n",
                       "road.yaml: to: must be greater than 'from' (5 m), got 1 m (line 5)"),
    "bad component": ("components:\n  - {profile: smooth}\n  - {profile: wat}\n",
                      "road.yaml: components[1].profile: must be 'smooth', 'iso8608',"),
    "component key": ("components:\n  - {profile: step, at: 1, heigth: 0.1}\n",
                      "road.yaml: components[0].heigth: unknown key 'heigth'; did you mean "
                      "'height'? (line 2)"),
    "empty components": ("components: []\n", "road.yaml: components: must list at least one"),
    "right missing": ("left: {profile: smooth}\n", "road.yaml: right: required key is missing"),
    "track type": ("left: {profile: smooth}\nright: {profile: nope}\n",
                   "road.yaml: right.profile: must be 'smooth'"),
    "track key": ("left: {profile: step, at: 1, heigth: 2}\nright: {profile: smooth}\n",
                  "road.yaml: left.heigth: unknown key 'heigth'; did you mean 'height'? (line 1)"),
    "track missing key": ("left: {profile: step, at: 1}\nright: {profile: smooth}\n",
                          "road.yaml: left.height: required key is missing (line 1)"),
    "two envelopes": ("left: {profile: smooth, envelope: {window: 0.2}}\n"
                      "right: {profile: smooth}\nenvelope: {window: 0.2}\n",
                      "give 'envelope' for the road or for each track, not both"),
    "coherence on deterministic": ("profile: bump\nat: 1\nlength: 1\nheight: 0.1\n"
                                   "coherence: {separation: 2}\n",
                                   "'coherence' applies to random profiles"),
    "no form": ("seed: 3\n", "road.yaml: expected 'profile: TYPE' (smooth, iso8608,"),
    "not a mapping": ("[1, 2]\n", "road.yaml: expected a road profile mapping"),
    "bad unit key": ("profile: file\npath: a.csv\nx_unit: inch\n", "road.yaml: x_unit: must be"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_SPECS))
def test_bad_specs_give_input_errors_with_key_paths(case):
    text, expected = BAD_SPECS[case]
    found = errors(text)
    assert any(expected in line for line in found), found


def test_every_problem_is_reported():
    found = errors("components:\n  - {profile: harmonic, amplitude: -1, wavelength: 0}\n"
                   "seed: -2\n")  # fmt: skip
    assert len(found) == 3


def test_the_three_forms():
    single = road_spec_from(parse_yaml("profile: iso8608\nclass: b\nseed: 7\n"))
    assert isinstance(single, RoadSpec) and isinstance(single, Iso8608Spec)
    assert single.road_class == "B" and single.seed == 7 and single.is_random
    many = road_spec_from(parse_yaml("components: [{profile: smooth}, {profile: step, at: 1, "
                                     "height: 0.01}]\n"))  # fmt: skip
    assert isinstance(many, ComponentsRoad) and not many.is_random
    pair = road_spec_from(parse_yaml("left: {profile: smooth}\nright: {profile: smooth}\n"))
    assert isinstance(pair, TwoTrackRoad) and len(pair.track_plans()) == 2
    paths = [p for p, _ in many.components_with_paths()]
    assert paths == [("components", 0), ("components", 1)]


def test_road_spec_as_a_field_of_another_model():
    """Other input models may declare ``road: RoadSpec``: any form validates, errors keep their
    paths inside the road mapping."""

    class Holder(Spec):
        road: RoadSpec

    held = Holder.model_validate({"road": {"profile": "harmonic", "amplitude": 0.01,
                                           "wavelength": 3}})  # fmt: skip
    road = build_road(held.road, RoadExtent(0, 10, 0, 10))
    assert road.elevation(0.75) == pytest.approx(0.01)
    with pytest.raises(ValidationError) as info:
        Holder.model_validate({"road": {"components": [{"profile": "iso8608", "class": "Q"}]}})
    assert info.value.errors()[0]["loc"] == ("road", "components", 0, "class")
    assert Holder(road=held.road).road is held.road


# --------------------------------------------------------------------------- command line


@pytest.fixture
def definition(tmp_path):
    path = tmp_path / "iso.yaml"
    path.write_text("profile: iso8608\nclass: A\nseed: 5\nenvelope: {window: 0.24}\n")
    return path


def test_vbi_profile_json(definition, capsys):
    assert main(["profile", str(definition), "--json", "--length", "500"]) == 0
    out = json.loads(capsys.readouterr().out)
    (track,) = out["tracks"]
    assert set(track) == {"rms_m", "iri_m_per_km"}
    assert 0.001 < track["rms_m"] < 0.01 and 1.0 < track["iri_m_per_km"] < 3.5
    assert out["seed_entropy"] == 5 and out["x_end"] == 500.0


def test_vbi_profile_table_csv_and_plot(definition, tmp_path, capsys):
    csv, png = tmp_path / "o.csv", tmp_path / "o.png"
    assert main(["profile", str(definition), "--csv", str(csv), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "RMS [mm]" in out and "IRI [m/km]" in out and f"wrote {csv}" in out
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (2001, 2) and data[-1, 0] == 100.0  # default [0, 100] m, dx 0.05 m
    rms = float(out.splitlines()[-1].split()[1])  # the row "road RMS IRI"
    assert rms == pytest.approx(1000 * np.sqrt(np.mean(data[:, 1] ** 2)), rel=1e-5)


def test_vbi_profile_of_a_case_uses_the_bridge_length(tmp_path, capsys):
    case = tmp_path / "case.yaml"
    case.write_text(
        "name: c\nbridge: {spans: [30.0], supports: [pinned, pinned], "
        "section: {E: 3.0e10, I: 2.0, mass_per_length: 10000}}\n"
        "vehicles: [{model: quarter-car, speed: 20, start: -15}]\n"
        "road:\n  left: {profile: plank, height: 0.02, length: 0.3}\n"
        "  right: {profile: smooth}\n"
    )
    assert main(["profile", str(case), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["x_start"], out["x_end"]) == (-35.0, 50.0)  # 20 m before the start / after
    assert len(out["tracks"]) == 2 and out["tracks"][1]["rms_m"] == 0.0
    assert out["tracks"][0]["rms_m"] > 0 and out["seed_entropy"] is None
    assert main(["profile", str(case), "--json", "--length", "12"]) == 0
    assert json.loads(capsys.readouterr().out)["x_end"] == 12.0


def test_vbi_profile_and_validate_report_each_error_on_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("profile: iso8608\nclass: Z\nwaviness: -1\n")
    for command in (["profile", str(bad)], ["validate", str(bad)]):
        assert main(command) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [
            f"error: {bad}: class: must be 'A', 'B', 'C', 'D', 'E', 'F', 'G' or 'H', "
            "got 'Z' (line 2)",
            f"error: {bad}: waviness: must be > 0, got -1.0 (line 3)",
        ]


def test_vbi_validate_checks_measured_files(tmp_path, capsys):
    (tmp_path / "m.csv").write_text("x [m], z [mm]\n0, 1\n1, 2\n1, 3\n2, 4\n")
    spec = tmp_path / "m.yaml"
    spec.write_text("profile: file\npath: m.csv\n")
    assert main(["validate", str(spec)]) == 1
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"error: {tmp_path / 'm.csv'}: x = 1 m repeats line 3; x must increase " \
                   "strictly (line 4)"  # fmt: skip


def test_example_road_files_validate_and_run(capsys):
    from pathlib import Path

    files = sorted(
        str(p) for p in (Path(__file__).parent.parent / "cases" / "roads").glob("*.yaml")
    )
    assert len(files) >= 4
    assert main(["validate", *files]) == 0
    assert capsys.readouterr().out.count("ok (profile)") == len(files)
    for f in files:
        assert main(["profile", f, "--json"]) == 0
        assert all(t["iri_m_per_km"] > 0 for t in json.loads(capsys.readouterr().out)["tracks"])
