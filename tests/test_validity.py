"""Results that are physically absurd say so (#17): the linear models' own validity, checked
after every run, with the figure that breaks it."""

from __future__ import annotations

from pathlib import Path

import pytest

import vbi
from vbi.reduce import MAX_DEFLECTION_FRACTION, MAX_FORCE_RATIO

ROOT = Path(__file__).resolve().parent.parent
CASE = str(ROOT / "cases" / "2-axle-truck-ss-25m.yaml")


def warnings_of(overrides):
    return vbi.simulate(vbi.load_case(CASE, overrides)).warnings


def test_a_bridge_that_deflects_beyond_its_linear_range_is_flagged():
    # E 35,000 times too small: the truck bends the 25 m span by about half a metre
    (w,) = [w for w in warnings_of(["bridge.section.E=1e6"]) if "deflects" in w]
    deflection = float(w.split("deflects ")[1].split(" m")[0])
    assert deflection > MAX_DEFLECTION_FRACTION * 25.0
    assert "L/53" in w and "small-deflection linear model" in w


def test_a_vehicle_thrown_about_by_a_class_h_road_is_flagged():
    ws = warnings_of(["road.profile=iso8608", "road.class=H", "road.seed=3",
                      "vehicles[0].speed=30"])  # fmt: skip
    assert any("DOF y_T reaches" in w and "small-rotation linear vehicle model" in w for w in ws)
    (force,) = [w for w in ws if "times its static load" in w]
    assert float(force.split("force of ")[1].split(" times")[0]) > MAX_FORCE_RATIO


@pytest.mark.parametrize("case", sorted(p.name for p in (ROOT / "cases").glob("*.yaml")))
def test_the_example_cases_are_within_their_models(case):
    results = vbi.simulate(vbi.load_case(str(ROOT / "cases" / case)))
    flagged = [
        w
        for w in results.warnings
        if "linear model" in w or "linear vehicle model" in w or "static load (" in w
    ]
    assert not flagged, flagged  # fmt: skip
