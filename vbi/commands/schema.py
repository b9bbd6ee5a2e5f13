"""``vbi schema KIND``: the JSON Schema of a kind of input file, from the input models.

The schemas are generated from the pydantic models that validate the files (so they cannot
drift from the code): :class:`vbi.case.CaseFileSpec` with its bridge, vehicle and road
references spelled out, the registered bridge kinds (:data:`vbi.input.BRIDGE_KINDS`), the
vehicle kinds (:data:`vbi.input.VehicleSpec`), every road form (:data:`vbi.input.road.ROAD_FORMS`)
the study files' :class:`vbi.batch.study.StudyFileSpec` and the traffic files'
:class:`vbi.traffic.spec.TrafficSpec` (its ``road``, ``solver`` and ``output`` blocks those of
a case, its classes' ``model`` a vehicle). Number fields carry their unit as ``x-unit``.

A YAML language server (VS Code's YAML extension, for one) completes and checks a file that
names its schema on its first line::

    # yaml-language-server: $schema=case.schema.json

The schema checks the shape of a file (keys, types, bounds, allowed values); ``vbi validate``
does that and every check that needs a model (sensors on the deck, axles front to rear, a
vehicle that stands, ...).
"""

from __future__ import annotations

import argparse
import json
from typing import Any, Union

#: The kinds of input file with a schema, in the order the docs list them.
SCHEMA_KINDS: tuple[str, ...] = ("case", "bridge", "vehicle", "road", "study", "traffic")
#: Where the published schemas live, relative to the documentation site's root.
PUBLISHED = "schema/{kind}.schema.json"
_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "schema",
        help="print the JSON Schema of a kind of input file (for editors)",
        description="Print the JSON Schema (draft 2020-12) of an input file kind, generated "
        "from the models that validate it; with a YAML language server, a file whose first "
        "line is '# yaml-language-server: $schema=PATH' is completed and checked as you type.",
    )
    p.add_argument("kind", choices=SCHEMA_KINDS, metavar="|".join(SCHEMA_KINDS))
    p.add_argument("-o", "--output", metavar="FILE.json", help="write to FILE.json, not stdout")
    p.set_defaults(func=run)


def _adapter_schema(annotation: Any) -> dict[str, Any]:
    from pydantic import TypeAdapter

    return TypeAdapter(annotation).json_schema(ref_template="#/$defs/{model}")


def _union(models) -> Any:
    models = tuple(models)
    return models[0] if len(models) == 1 else Union[models]  # noqa: UP007


def _parts() -> dict[str, dict[str, Any]]:
    """The schema of each kind on its own (its ``$defs`` inside)."""
    from vbi.batch.study import StudyFileSpec
    from vbi.case import CaseFileSpec
    from vbi.input import BRIDGE_KINDS, VehicleSpec
    from vbi.input.road import ROAD_FORMS
    from vbi.traffic.spec import TrafficSpec

    return {
        "case": _adapter_schema(CaseFileSpec),
        "bridge": _adapter_schema(_union(BRIDGE_KINDS.values())),
        "vehicle": _adapter_schema(VehicleSpec),
        "road": _adapter_schema(_union(ROAD_FORMS)),
        "study": _adapter_schema(StudyFileSpec),
        "traffic": _adapter_schema(TrafficSpec),
    }


def _lift(part: dict[str, Any], defs: dict[str, Any], name: str) -> dict[str, Any]:
    """Move ``part``'s ``$defs`` into ``defs`` and return a reference to it, as ``name``."""
    part = dict(part)
    for key, value in part.pop("$defs", {}).items():
        if key in defs and defs[key] != value:
            raise RuntimeError(f"two input models named {key} with different schemas")
        defs[key] = value
    defs[name] = part
    return {"$ref": f"#/$defs/{name}"}


_REFERENCE = {
    "bridge": "a bridge from the library (vbi list bridges) or a path to a bridge file",
    "vehicle": "a vehicle from the library (vbi list vehicles) or a path to a vehicle file",
    "case": "a path to a case file, relative to the study file",
}


def _name_or(kind: str, ref: dict[str, Any]) -> dict[str, Any]:
    return {"anyOf": [{"type": "string", "description": _REFERENCE[kind]}, ref]}


def schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of input files of ``kind`` (one of :data:`SCHEMA_KINDS`)."""
    if kind not in SCHEMA_KINDS:
        raise ValueError(f"unknown kind {kind!r}; expected one of {', '.join(SCHEMA_KINDS)}")
    parts = _parts()
    defs: dict[str, Any] = {}
    refs = {k: _lift(parts[k], defs, f"{k.capitalize()}File") for k in SCHEMA_KINDS}
    # the references a case makes: names or inline documents of the other kinds
    case = defs["CaseFile"]
    case["properties"]["bridge"] = _name_or("bridge", refs["bridge"]) | {"title": "Bridge"}
    case["properties"]["road"] = {"anyOf": [refs["road"], {"type": "null"}], "title": "Road"}
    entry = defs["VehicleEntrySpec"]
    entry["properties"]["model"] = _name_or("vehicle", refs["vehicle"]) | {"title": "Model"}
    study = defs["StudyFile"]
    study["properties"]["base"] = _name_or("case", refs["case"]) | {"title": "Base"}
    # a traffic file's events are cases: their road, solver and output blocks are a case's
    traffic = defs["TrafficFile"]
    for key in ("road", "solver", "output"):
        traffic["properties"][key] = {
            k: v for k, v in case["properties"][key].items() if k != "default"
        }
    klass = defs["ClassSpec"]
    klass["properties"]["model"] = _name_or("vehicle", refs["vehicle"]) | {"title": "Model"}
    top = defs.pop(f"{kind.capitalize()}File")
    used = _reachable(top, defs)
    out = {
        "$schema": _DIALECT,
        "$id": PUBLISHED.format(kind=kind),
        **top,
        "$defs": {k: defs[k] for k in sorted(used)},
    }
    out["title"] = f"vbi {kind} file"
    return out


def _reachable(node: Any, defs: dict[str, Any]) -> set[str]:
    seen: set[str] = set()
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            ref = item.get("$ref")
            if isinstance(ref, str) and ref.startswith("#/$defs/"):
                name = ref.removeprefix("#/$defs/")
                if name not in seen and name in defs:
                    seen.add(name)
                    stack.append(defs[name])
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return seen


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    text = json.dumps(schema(args.kind), indent=2) + "\n"
    if args.output:
        from vbi.io.atomic import atomic_path

        with atomic_path(Path(args.output)) as tmp:
            tmp.write_text(text)
        print(args.output)
    else:
        print(text, end="")
    return 0
