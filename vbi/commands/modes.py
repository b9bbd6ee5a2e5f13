"""``vbi modes BRIDGE [-n N] [--json] [--export FILE]``: natural frequencies of a bridge, and
its modes written as a mode file (docs/modal.md)."""

from __future__ import annotations

import argparse

import numpy as np

from vbi.bridge.modal import export_modes, modal_damping
from vbi.bridge.mode_types import mode_types
from vbi.bridge.registry import build_bridge
from vbi.checks import load_bridge
from vbi.commands._common import format_table, print_json
from vbi.errors import InputError, Problem


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "modes",
        help="natural frequencies of a bridge",
        description="Build the finite-element model of a bridge and print its lowest natural "
        "frequencies, total mass, number of DOFs and length.",
    )
    p.add_argument("bridge", metavar="BRIDGE", help="a library name (ss-25m) or a YAML file")
    p.add_argument("-n", type=_positive_int, default=6, help="number of modes (default 6)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--export",
        metavar="FILE",
        help="write the n modes as a mode file (.xdmf or .vtu) and a kind: modal bridge YAML "
        "beside it (docs/modal.md)",
    )
    p.set_defaults(func=run)


def _summary(args: argparse.Namespace) -> dict:
    bridge = build_bridge(load_bridge(args.bridge))
    if args.n > bridge.ndof:
        raise InputError(
            Problem(args.bridge, (), f"-n {args.n} exceeds the number of DOFs ({bridge.ndof})")
        )
    modes = bridge.modes(args.n)
    ratios = modal_damping(bridge, modes.shapes, modes.angular_frequencies)
    out = {"bridge": bridge.name, "length_m": bridge.length}
    spec = getattr(bridge, "spec", None)
    if getattr(spec, "spans", None) is not None:  # the beam's own figures
        alpha, beta = bridge.rayleigh
        out.update(
            spans_m=list(spec.spans),
            elements=bridge.n_elements,
            total_mass_kg=bridge.total_mass,
            rayleigh={"alpha_per_s": alpha, "beta_s": beta},
        )
    out.update(dofs=bridge.ndof, frequencies_hz=modes.frequencies_hz, damping_ratios=ratios)
    types = mode_types(bridge, modes.shapes)
    if types is not None:  # a deck: bending or torsion, with the half-waves along it
        out.update(kind=type(bridge).__name__, mode_types=types)
    if args.export:
        try:
            files = export_modes(bridge, args.n, args.export)
        except (OSError, ValueError) as exc:
            raise InputError(
                Problem("--export", (), f"cannot write {args.export}: {exc}")
            ) from None
        out["exported"] = list(files)
    return out


def run(args: argparse.Namespace) -> int:
    summary = _summary(args)
    if args.json:
        print_json(summary)
        return 0
    if "spans_m" in summary:
        spans = " + ".join(f"{s:g}" for s in summary["spans_m"])
        print(f"bridge {summary['bridge']}: length {summary['length_m']:g} m (spans {spans} m)")
        print(
            f"{summary['elements']} elements, {summary['dofs']} DOFs, "
            f"total mass {summary['total_mass_kg']:.6g} kg"
        )
    else:
        print(f"bridge {summary['bridge']}: length {summary['length_m']:g} m")
        what = "modal coordinates" if "mode_types" not in summary else summary["kind"]
        print(f"{summary['dofs']} DOFs ({what})")
    freqs = np.asarray(summary["frequencies_hz"])
    rows = [
        (k + 1, f, 2 * np.pi * f, 1 / f if f > 0 else float("inf"), 100 * z)
        for k, (f, z) in enumerate(zip(freqs, summary["damping_ratios"], strict=True))
    ]
    header = ["mode", "f [Hz]", "omega [rad/s]", "T [s]", "damping [%]"]
    if "mode_types" in summary:
        header.append("type")
        rows = [(*row, t) for row, t in zip(rows, summary["mode_types"], strict=True)]
    print(format_table(header, rows))
    for path in summary.get("exported", ()):
        print(f"wrote {path}")
    return 0
