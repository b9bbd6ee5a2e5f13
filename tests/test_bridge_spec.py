"""Bridge input: validation messages (file, key path, units), the library, and the mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vbi.bridge import build_bridge
from vbi.bridge.mesh import build_mesh
from vbi.checks import checked_bridge_spec
from vbi.config import library_names, parse_yaml
from vbi.errors import InputError
from vbi.input import BeamSpec, bridge_spec_from, load_bridge

BRIDGES = Path(__file__).resolve().parent.parent / "bridges"
GOOD = """\
spans: [20.0, 30.0]
supports: [pinned, {vertical: 5.0e9}, fixed]
elements_per_span: 10
section: {E: 3.5e10, I: 1.2, mass_per_length: 15000}
"""


def problems(text: str) -> list[str]:
    with pytest.raises(InputError) as info:
        checked_bridge_spec(parse_yaml(text, "bridges/x.yaml"))
    return [str(p) for p in info.value.problems]


def replace(key: str, value: str) -> str:
    lines = [
        f"{key}: {value}" if line.startswith(f"{key}:") else line for line in GOOD.splitlines()
    ]
    if not any(line.startswith(f"{key}:") for line in GOOD.splitlines()):
        lines.append(f"{key}: {value}")
    return "\n".join(lines) + "\n"


def test_good_document():
    spec = bridge_spec_from(parse_yaml(GOOD, "bridges/x.yaml"))
    assert spec.length == 50.0 and spec.supports[1].vertical == 5.0e9
    assert spec.supports[1].rotational == 0.0 and spec.name is None


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("spans", "[20, -30]", "bridges/x.yaml: spans[1]: must be > 0 m, got -30.0 (line 1)"),
        ("spans", "[]", "spans: expected at least one span length (m)"),
        ("supports", "[pinned, pinned]", "supports: expected one support per span end: 3 for 2"),
        (
            "supports",
            "[pinned, hinged, fixed]",
            "supports[1]: must be pinned, fixed, free or a map",
        ),
        ("supports", "[free, free, free]", "supports: the bridge can move as a rigid body"),
        ("supports", "[pinned, {vertical: -1}, free]", "supports[1].vertical: must be a stiffness"),
        ("supports", "[pinned, {vertcal: 1}, free]", "did you mean 'vertical'?"),
        ("supports", "[pinned, {}, fixed]", "supports[1]: an elastic support needs 'vertical'"),
        ("section", "{E: 0, I: 1.2, mass_per_length: 1}", "section.E: must be > 0 Pa, got 0.0"),
        ("section", "{E: 1e10, I: -1, mass_per_length: 1}", "section.I: must be > 0 m^4"),
        (
            "section",
            "{E: 1e10, I: 1, mass_per_length: 0}",
            "section.mass_per_length: must be > 0 kg/m",
        ),
        (
            "section",
            "{E: abc, I: 1, mass_per_length: 1}",
            "section.E: expected a number, got 'abc'",
        ),
        ("section", "{E: 1e10, I: 1}", "section.mass_per_length: required key is missing"),
        ("elements_per_span", "0", "elements_per_span: must be a positive integer, got 0"),
        ("elements_per_span", "2.5", "elements_per_span: expected an integer, got 2.5"),
        ("elements_per_span", "5000", "elements_per_span: must be <= 1000: finer meshes lose"),
        (
            "element_length",
            "1.0",
            "element_length: give either elements_per_span or element_length",
        ),
        ("damping", "{ratio: 1.2}", "damping.ratio: must be in [0, 1), got 1.2"),
        ("damping", "{ratio: 0.02, modes: [2, 2]}", "damping.modes: expected two different mode"),
        ("damping", "{ratio: 0.02, modes: [1, 99]}", "damping.modes: mode 99 does not exist"),
        ("damping", "{alpha: -0.1}", "damping.alpha: must be >= 0 1/s, got -0.1"),
        ("damping", "{alpha: 0.1, ratio: 0.02}", "damping.ratio: unknown key 'ratio'"),
        (
            "damage",
            "[{from: 10, to: 60, stiffness_loss: 0.1}]",
            "lies outside the bridge [0, 50.0] m",
        ),
        (
            "damage",
            "[{from: 10, to: 12, stiffness_loss: 1.0}]",
            "damage[0].stiffness_loss: must be in [0, 1)",
        ),
        (
            "damage",
            "[{from: 12, to: 10, stiffness_loss: 0.1}]",
            "damage[0]: 'to' (10.0 m) must be greater",
        ),
        (
            "damage",
            "[{from: 1, to: 5, stiffness_loss: 0.1}, {from: 4, to: 8, stiffness_loss: 0.1}]",
            "damage: damage[0] and damage[1] overlap",
        ),
        ("colour", "red", "colour: unknown key 'colour'"),
    ],
)
def test_bad_input_names_key_path_and_units(key, value, expected):
    messages = problems(replace(key, value))
    assert any(expected in m for m in messages), messages
    assert all(m.startswith("bridges/x.yaml: ") for m in messages)


def test_element_length_has_a_round_off_floor():
    text = GOOD.replace("elements_per_span: 10", "element_length: 0.01")
    (message,) = problems(text)
    assert "element_length: must be >= 0.03 m (span / 1000)" in message
    assert bridge_spec_from(parse_yaml(text.replace("0.01", "0.03"), "x.yaml")).element_length


SEG = "{{from: {a}, to: {b}, E: 3.5e10, I: 1.2, mass_per_length: 15000}}"


@pytest.mark.parametrize(
    ("segments", "expected"),
    [
        ([(0, 20), (22, 50)], "segment 1 starts at 22.0 m, a gap after 20.0 m"),
        ([(0, 30), (25, 50)], "segment 1 starts at 25.0 m, an overlap after 30.0 m"),
        ([(0, 20), (20, 45)], "the last ends at 45.0 m"),
        ([(5, 50)], "segment 0 starts at 5.0 m"),
    ],
)
def test_segments_must_cover_the_bridge(segments, expected):
    text = "[" + ", ".join(SEG.format(a=a, b=b) for a, b in segments) + "]"
    (message,) = problems(replace("section", text))
    assert (
        message.startswith("bridges/x.yaml: section: segments must cover") and expected in message
    )


def test_every_library_bridge_is_valid_and_sourced():
    names = library_names("bridge")
    for required in ("ss-25m", "yang-yau-25m", "ss-15m", "ss-40m", "continuous-2x25m"):
        assert required in names
    assert {"continuous-30-40-30m", "integral-20m"} <= set(names)
    for name in names:
        spec = load_bridge(name)
        assert spec.name == name
        assert len(spec.description) > 80  # says what it is and where the numbers come from
        if spec.kind != "beam":  # a modal bridge (bridges/two-girder-deck.yaml)
            from vbi.bridge.registry import build_bridge as build_any

            assert build_any(spec).ndof >= 1
            continue
        assert len(spec.supports) == len(spec.spans) + 1
        build_bridge(spec)


def test_library_bridges_have_their_closed_form_frequencies():
    # simple spans: f1 = π/(2L²) sqrt(EI/m); 40 elements are within 1e-7 of it
    for name, f1 in (("ss-25m", 4.0915), ("yang-yau-25m", 4.778), ("ss-15m", 5.732)):
        bridge = build_bridge(load_bridge(name))
        section = bridge.spec.section
        exact = (
            np.pi
            / (2 * bridge.length**2)
            * np.sqrt(section.E * section.I / section.mass_per_length)
        )
        assert bridge.modes(1).frequencies_hz[0] == pytest.approx(exact, rel=1e-6)
        assert exact == pytest.approx(f1, abs=1e-3)  # the value quoted in the description
    ss = build_bridge(load_bridge("ss-25m"))
    assert ss.n_elements == 40 and ss.total_mass == pytest.approx(25 * 18358.0)
    assert ss.rayleigh[0] > 0 and ss.rayleigh[1] > 0
    assert build_bridge(load_bridge("yang-yau-25m")).rayleigh == (0.0, 0.0)
    assert load_bridge("integral-20m").supports == ("fixed", "fixed")
    assert build_bridge(load_bridge("continuous-2x25m")).support_x.tolist() == [0.0, 25.0, 50.0]


def test_spec_round_trips_through_python_and_json():
    spec = spec_of(
        supports=("pinned", {"vertical": "rigid", "rotational": 3e9}, "free"),
        section=[
            {"from": 0, "to": 10, "E": 1e10, "I": 1.0, "mass_per_length": 1e3},
            {"from": 10, "to": 50, "E": 2e10, "I": 1.0, "mass_per_length": 1e3},
        ],
        damping={"alpha": 0.1},
        damage=[{"from": 1, "to": 2, "stiffness_loss": 0.1}],
    )
    assert BeamSpec.model_validate(spec.model_dump()) == spec
    assert BeamSpec.model_validate(spec.model_dump(by_alias=True)) == spec
    assert BeamSpec.model_validate_json(spec.model_dump_json()) == spec
    assert '"vertical":"rigid"' in spec.model_dump_json()


def test_load_by_path_and_unknown_names(tmp_path):
    (tmp_path / "mine.yaml").write_text(GOOD)
    spec = load_bridge(str(tmp_path / "mine.yaml"))
    assert spec.name == "mine"
    with pytest.raises(InputError, match=r"no bridge named 'ss-25'.*did you mean 'ss-25m'"):
        load_bridge("ss-25")
    with pytest.raises(InputError, match=r"bridge file not found: .*absent\.yaml"):
        load_bridge(str(tmp_path / "absent.yaml"))


def test_inline_document_keeps_its_key_path():
    doc = parse_yaml(
        "bridge:\n  spans: [25]\n  supports: [pinned, pinned]\n"
        "  section: {E: -1, I: 1, mass_per_length: 1}\n",
        "cases/c.yaml",
    )
    with pytest.raises(InputError) as info:
        bridge_spec_from(doc.sub("bridge"))
    assert (
        str(info.value.problems[0])
        == "cases/c.yaml: bridge.section.E: must be > 0 Pa, got -1.0 (line 4)"
    )


def spec_of(**kw):
    base = dict(
        spans=(20.0, 30.0),
        supports=("pinned",) * 3,
        section={"E": 1e10, "I": 1.0, "mass_per_length": 1e4},
    )
    base.update(kw)
    return BeamSpec(**base)


def test_mesh_has_nodes_at_supports_boundaries_and_sensors():
    segments = [
        {"from": 0.0, "to": 13.3, "E": 1e10, "I": 1.0, "mass_per_length": 1e4},
        {"from": 13.3, "to": 50.0, "E": 2e10, "I": 1.0, "mass_per_length": 2e4},
    ]
    spec = spec_of(
        section=segments,
        elements_per_span=4,
        damage=[{"from": 31.0, "to": 33.7, "stiffness_loss": 0.25}],
    )
    mesh = build_mesh(spec, extra_nodes=[7.77, 20.0 + 1e-12, 44.4])
    for x in (0.0, 20.0, 50.0, 13.3, 31.0, 33.7, 7.77, 44.4):
        assert np.min(np.abs(mesh.node_x - x)) < 1e-12
    # no element longer than span / elements_per_span; the near-duplicate of 20 m merged
    assert np.all(mesh.element_length <= np.repeat([5.0, 7.5], [1, 1]).max() + 1e-12)
    assert np.min(mesh.element_length) > 0.1
    np.testing.assert_array_equal(mesh.node_x[mesh.support_nodes], [0.0, 20.0, 50.0])
    xm = mesh.midpoints
    np.testing.assert_allclose(mesh.EI[xm < 13.3], 1e10)
    np.testing.assert_allclose(mesh.EI[(xm > 31.0) & (xm < 33.7)], 0.75 * 2e10)
    np.testing.assert_allclose(mesh.mass_per_length[xm > 13.3], 2e4)
    with pytest.raises(ValueError, match="on the bridge"):
        build_mesh(spec, extra_nodes=[51.0])


def test_mesh_sizes():
    assert build_mesh(spec_of(elements_per_span=8)).n_elements == 16
    mesh = build_mesh(spec_of(element_length=0.7))
    assert mesh.element_length.max() <= 0.7 and mesh.n_elements == 29 + 43
    assert build_mesh(spec_of()).n_elements == 40  # the default: 20 per span
    assert build_bridge(spec_of(), extra_nodes=[12.5]).node_x.size == 42
