"""``vbi influence BRIDGE --quantity Q --at X [--csv OUT] [--plot OUT.png] [--json]``."""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from vbi.commands._common import format_table, print_json
from vbi.errors import InputError, Problem

#: quantity -> (unit of the line per N of downward force, what it is)
LINES = {
    "deflection": ("m/N", "deflection (m, up)"),
    "moment": ("N m/N", "bending moment (N m, sagging)"),
    "shear": ("N/N", "shear V = dM/dx (N), just right of the point"),
    "reaction": ("N/N", "support reaction (N, up)"),
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "influence",
        help="exact influence line of a response at a point",
        description="The static influence line of the deflection, bending moment, shear or "
        "support reaction at x = X for a unit downward force moving along the bridge: exact "
        "(nodal-exact statics and end-force recovery; the mesh gets a node at X). Values per "
        "newton: m/N, N m/N, N/N.",
    )
    p.add_argument("bridge", metavar="BRIDGE", help="a library name (ss-25m) or a YAML file")
    p.add_argument("--quantity", "-q", choices=sorted(LINES), default="moment")
    p.add_argument("--at", type=float, required=True, metavar="X", help="position (m)")
    p.add_argument(
        "--points", type=int, default=201, metavar="N", help="load positions (default 201)"
    )
    p.add_argument("--csv", metavar="OUT", help="write x and the line to a CSV file")
    p.add_argument("--plot", metavar="OUT.png", help="draw the line (needs the plot extra)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def compute(bridge_ref: str, quantity: str, at: float, n: int) -> dict:
    """The influence line as a dict (``x_m``, ``values``, ``units``, extremes)."""
    from vbi.bridge.influence import influence_line
    from vbi.bridge.registry import build_bridge
    from vbi.checks import load_bridge

    spec = load_bridge(bridge_ref)
    length = float(spec.length)
    if not 0.0 <= at <= length:
        raise InputError(Problem("--at", (), f"X must lie on the bridge [0, {length:g}] m"))
    if n < 2:
        raise InputError(Problem("--points", (), "N must be at least 2"))
    bridge = build_bridge(spec, sensors=np.array([[at, 0.0]]))
    node_x = np.asarray(bridge.export_mesh().points)[:, 0]
    x = np.unique(np.concatenate([np.linspace(0.0, length, n), node_x, [at]]))
    try:
        values = influence_line(bridge, at, quantity, x)
    except ValueError as exc:
        raise InputError(Problem("--at", (), str(exc))) from None
    unit, what = LINES[quantity]
    i_max, i_min = int(np.argmax(values)), int(np.argmin(values))
    return {
        "bridge": bridge.name,
        "quantity": quantity,
        "description": what,
        "at_m": at,
        "units": unit,
        "load": "unit downward force (1 N)",
        "max": {"value": float(values[i_max]), "x_m": float(x[i_max])},
        "min": {"value": float(values[i_min]), "x_m": float(x[i_min])},
        "x_m": x,
        "values": values,
    }


def _write_csv(path: str, line: dict) -> None:
    from vbi.io.atomic import atomic_path

    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x_m", f"{line['quantity']}_{line['units'].replace(' ', '_')}"])
        for x, v in zip(line["x_m"], line["values"], strict=True):
            w.writerow([repr(float(x)), repr(float(v))])


def run(args: argparse.Namespace) -> int:
    line = compute(args.bridge, args.quantity, args.at, args.points)
    if args.csv:
        try:
            _write_csv(args.csv, line)
        except OSError as exc:
            raise InputError(Problem(args.csv, (), exc.strerror or str(exc))) from None
    if args.plot:
        from vbi.plots.influence import plot_influence

        try:
            plot_influence(line, args.plot)
        except OSError as exc:
            raise InputError(Problem(args.plot, (), exc.strerror or str(exc))) from None
    if args.json:
        print_json(line)
        return 0
    print(
        f"bridge {line['bridge']}: influence line of the {line['description']} at "
        f"x = {line['at_m']:g} m, per {line['load']} ({line['units']})"
    )
    rows = [
        ["max", line["max"]["value"], line["max"]["x_m"]],
        ["min", line["min"]["value"], line["min"]["x_m"]],
    ]
    print(format_table(["", f"value [{line['units']}]", "load at x [m]"], rows))
    for path in (args.csv, args.plot):
        if path:
            print(path, file=sys.stdout)
    return 0
