"""JSON Schemas of the input files (``vbi schema KIND``): valid schemas that accept every
file vbi ships and refuse what ``vbi validate`` refuses for its shape."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from vbi.cli import main
from vbi.commands.schema import SCHEMA_KINDS, schema
from vbi.config import detect_kind, read_yaml

jsonschema = pytest.importorskip("jsonschema")

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(
    path
    for pattern in (
        "cases/*.yaml",
        "cases/roads/*.yaml",
        "cases/studies/*.yaml",
        "cases/traffic/*.yaml",
        "bridges/*.yaml",
        "vbi/vehicle/library/*.yaml",
    )
    for path in ROOT.glob(pattern)
)


@pytest.fixture(scope="module")
def validators():
    out = {}
    for kind in SCHEMA_KINDS:
        s = schema(kind)
        jsonschema.Draft202012Validator.check_schema(s)
        out[kind] = jsonschema.Draft202012Validator(s)
    return out


def _kind(data) -> str:
    kind = detect_kind(data)
    return "road" if kind == "profile" else kind


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_file_matches_its_schema(path, validators):
    data = read_yaml(path).data
    errors = list(validators[_kind(data)].iter_errors(data))
    assert not errors, [e.message for e in errors[:3]]


def _errors(validators, kind, data):
    return list(validators[kind].iter_errors(data))


def test_schema_refuses_what_validate_refuses(validators):
    case = read_yaml(ROOT / "cases" / "2-axle-truck-ss-25m.yaml").data
    vehicle = read_yaml(ROOT / "vbi" / "vehicle" / "library" / "2-axle-rigid.yaml").data
    bad = copy.deepcopy(case)
    bad["solver"] = {"contact": "sticky"}
    assert _errors(validators, "case", bad)
    bad = copy.deepcopy(case)
    bad["gravity"] = 0.0  # must be > 0 m/s^2
    assert _errors(validators, "case", bad)
    bad = copy.deepcopy(case)
    bad["vehicles"][0]["sped"] = 3.0  # unknown key
    assert _errors(validators, "case", bad)
    inline = copy.deepcopy(case)
    inline["vehicles"][0]["model"] = copy.deepcopy(vehicle)
    assert not _errors(validators, "case", inline)
    inline["vehicles"][0]["model"]["tractor"]["axles"][1]["tyre"]["k"] = -1.0
    assert _errors(validators, "case", inline)
    assert _errors(validators, "road", {"profile": "iso8608", "class": "Q"})
    assert _errors(validators, "road", {"profile": "bumpy"})
    assert not _errors(
        validators, "road", {"profile": "bump", "height": 0.015, "length": 0.5, "at": 3.0}
    )


def test_numbers_carry_their_units():
    text = json.dumps(schema("vehicle"))
    assert '"x-unit": "N/m"' in text and '"x-unit": "kg m^2"' in text
    tyre = schema("vehicle")["$defs"]["TyreSpec"]["properties"]["k"]
    assert tyre["x-unit"] == "N/m" and tyre["exclusiveMinimum"] == 0


def test_vbi_schema_prints_one_json_document(capsys, tmp_path):
    assert main(["schema", "road"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["title"] == "vbi road file" and printed["$schema"].endswith("2020-12/schema")
    out = tmp_path / "case.schema.json"
    assert main(["schema", "case", "-o", str(out)]) == 0
    assert json.loads(out.read_text())["title"] == "vbi case file"


def test_the_traffic_schema_refuses_what_the_traffic_loader_refuses(validators, capsys):
    traffic = read_yaml(ROOT / "cases" / "traffic" / "two-lane-highway.yaml").data
    assert not _errors(validators, "traffic", traffic)
    for path, value in (
        (("lanes", 0, "flow"), -1.0),  # must be > 0 trucks/h
        (("lanes", 0, "flow"), [1.0, 2.0]),  # 24 hourly values
        (("lanes", 0, "flow"), {"profile": "nope", "daily": 10.0}),
        (("fleet", 0, "speed"), {"distribution": "gamma", "k": 2}),
        (("road",), {"profile": "iso8608", "class": "Q"}),  # a case's road block
        (("solver",), {"dtt": 0.01}),  # a case's solver block
        (("output",), {"sensors": [{"name": "m"}]}),  # a sensor needs x
        (("fleet", 0, "model"), {"kind": "quarter-car"}),  # an inline vehicle, incomplete
        (("statistics", "distribution"), "weibull"),
        (("flows",), 1.0),  # unknown key
    ):
        bad = copy.deepcopy(traffic)
        node = bad
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        assert _errors(validators, "traffic", bad), path
    for flow in (list(range(24)), {"profile": "weekday-trucks", "daily": 1000.0}):
        good = copy.deepcopy(traffic)
        good["lanes"][0]["flow"] = flow  # flows by hour of the day
        assert not _errors(validators, "traffic", good)
    assert main(["schema", "traffic"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["title"] == "vbi traffic file" and "fleet" in printed["required"]
