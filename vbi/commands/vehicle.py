"""``vbi vehicle VEHICLE [--json]``: DOFs, natural frequencies, static loads, axle positions.

VEHICLE is a library name (see ``vbi vehicle --list``) or a YAML path. Loads use
g = 9.81 m/s², wheel loads positive in compression. ``--json`` prints one object::

    {"name", "kind", "dimensions", "offset_m", "dofs", "frequencies_hz",
     "static_wheel_loads_n", "static_axle_loads_n", "gross_weight_n", "axle_offsets_m",
     "wheel_offsets_m", "wheel_lateral_m", "wheel_sides",
     "vehicles": [ {the same keys, one object per vehicle} ],
     "total_gross_weight_n"}

The top-level keys describe the lead vehicle; ``vehicles`` lists every vehicle of the file (the
lead, then a towed trailer if the file declares one, whose ``offset_m`` is the distance of its
front axle behind the lead's front axle).
"""

from __future__ import annotations

import argparse

from vbi.checks import load_vehicle
from vbi.commands._common import format_table, print_json
from vbi.config import library_names
from vbi.vehicle import STANDARD_GRAVITY, VehicleModel, build_vehicles


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "vehicle",
        help="a vehicle's DOFs, natural frequencies and static wheel loads",
        description="Show a vehicle's DOFs, undamped natural frequencies on a rigid road, "
        f"static wheel loads (g = {STANDARD_GRAVITY} m/s², compression positive), gross "
        "weight and axle positions. VEHICLE is a library name or a YAML file; library: "
        + ", ".join(library_names("vehicle")),
    )
    p.add_argument("vehicle", metavar="VEHICLE")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def summary(vehicle: VehicleModel, g: float = STANDARD_GRAVITY) -> dict:
    """The figures of one vehicle, as plain data (SI units in the key names)."""
    return {
        "name": vehicle.name,
        "kind": vehicle.kind,
        "dimensions": vehicle.dimensions,
        "offset_m": vehicle.offset,
        "dofs": list(vehicle.dof_names),
        "frequencies_hz": vehicle.frequencies_hz(),
        "static_wheel_loads_n": vehicle.static_wheel_loads(g),
        "static_axle_loads_n": vehicle.static_axle_loads(g),
        "gross_weight_n": vehicle.gross_weight(g),
        "axle_offsets_m": vehicle.axle_offsets,
        "wheel_offsets_m": vehicle.wheel_offset,
        "wheel_lateral_m": vehicle.wheel_lateral,
        "wheel_sides": list(vehicle.wheel_side),
    }


def _text(info: dict) -> str:
    lines = [
        f"{info['name']} ({info['kind']}, {info['dimensions']}D)"
        + (f", {info['offset_m']:g} m behind the lead's front axle" if info["offset_m"] else ""),
        f"DOFs ({len(info['dofs'])}): {' '.join(info['dofs']) or '(none)'}",
        "natural frequencies on a rigid road [Hz]: "
        + (" ".join(f"{f:.4g}" for f in info["frequencies_hz"]) or "(none)"),
    ]
    rows = []
    for i, offset in enumerate(info["axle_offsets_m"]):
        rows.append([i + 1, float(offset), info["static_axle_loads_n"][i] / 1e3])
    lines.append(format_table(["axle", "behind front [m]", "static load [kN]"], rows))
    if info["dimensions"] == 3:
        wheel_rows = [
            [side, float(off), float(lat), load / 1e3]
            for side, off, lat, load in zip(
                info["wheel_sides"],
                info["wheel_offsets_m"],
                info["wheel_lateral_m"],
                info["static_wheel_loads_n"],
                strict=True,
            )
        ]
        lines.append(
            format_table(
                ["side", "behind front [m]", "lateral [m]", "static load [kN]"], wheel_rows
            )
        )
    lines.append(f"gross weight: {info['gross_weight_n'] / 1e3:.6g} kN")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    vehicles = build_vehicles(load_vehicle(args.vehicle))
    infos = [summary(v) for v in vehicles]
    if args.json:
        out = dict(infos[0])
        out["vehicles"] = infos
        out["total_gross_weight_n"] = sum(i["gross_weight_n"] for i in infos)
        print_json(out)
        return 0
    print("\n\n".join(_text(i) for i in infos))
    if len(infos) > 1:
        total = sum(i["gross_weight_n"] for i in infos)
        print(f"\ntotal gross weight: {total / 1e3:.6g} kN")
    return 0
