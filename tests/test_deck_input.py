"""Bad deck input: one line each, at the key path, with what was expected and its units."""

from __future__ import annotations

import pytest

from vbi.checks import check_bridge_document
from vbi.config import parse_yaml
from vbi.errors import InputError
from vbi.input import bridge_spec_from

PLATE = """\
kind: plate
spans: [15.0]
width: 9.0
supports: [simple, simple]
section: {E: 3.5e10, thickness: 0.8, density: 2500}
"""

GRILLAGE = """\
kind: grillage
spans: [20.0]
supports: [pinned, pinned]
girders:
  - {y: -1.5, E: 2.1e11, I: 0.02, mass_per_length: 2000}
  - {y: 1.5, E: 2.1e11, I: 0.02, mass_per_length: 2000}
slab: {E: 3.5e10, I: 8.9e-4}
"""


def problems(text: str) -> list[str]:
    with pytest.raises(InputError) as info:
        bridge_spec_from(parse_yaml(text, "bridges/deck.yaml"))
    return [str(p) for p in info.value.problems]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (PLATE.replace("width: 9.0", "width: -9.0"), "width: must be > 0 m, got -9.0"),
        (PLATE.replace("[simple, simple]", "[simple]"), "expected one support line per span end"),
        (PLATE.replace("[simple, simple]", "[simple, free]"), "rigid body"),
        (PLATE.replace("[simple, simple]", "[simple, hinged]"), "supports[1]: must be 'simple'"),
        (PLATE + "lanes: [{centre: 4.0, width: 3.5}]\n", "lane 1 spans y in [2.25, 5.75] m"),
        (
            PLATE.replace("{E: 3.5e10, thickness: 0.8, density: 2500}", "{D_x: 1e9}"),
            "section.D_y: ",
        ),
        (GRILLAGE.replace("y: 1.5", "y: -2.0"), "expected strictly ascending y (m)"),
        (GRILLAGE.replace("slab: {E: 3.5e10, I: 8.9e-4}\n", ""), "give slab and/or diaphragms"),
        (GRILLAGE.replace("I: 0.02, mass", "I: -0.02, mass"), "girders[0].I: must be > 0 m^4"),
        (
            GRILLAGE + "diaphragms: {stations: [25.0], E: 2.1e11, I: 0.005}\n",
            "station 25 m lies off the deck [0, 20] m",
        ),
        (
            GRILLAGE.replace("[pinned, pinned]", "[[pinned], pinned]"),
            "supports[0]: expected one support per girder (2), got 1",
        ),
    ],
)
def test_a_bad_deck_is_one_line_at_its_key(text, expected):
    messages = problems(text)
    assert any(expected in m for m in messages), messages
    for m in messages:
        assert m.startswith("bridges/deck.yaml: ") and "\n" not in m


def test_a_grillage_mechanism_is_refused_at_supports():
    text = GRILLAGE.replace("[pinned, pinned]", "[pinned, free]")
    with pytest.raises(InputError, match="supports: the grillage can move"):
        check_bridge_document(parse_yaml(text, "bridges/deck.yaml"))
