"""``vbi modes BRIDGE [-n N] [--json] [--export FILE] [--plot FIG.png] [--csv OUT.csv]``:
natural frequencies of a bridge, its mode shapes drawn or tabulated along the deck, and its
modes written as a mode file (docs/modal.md)."""

from __future__ import annotations

import argparse

import numpy as np

from vbi.bridge.modal import export_modes, modal_damping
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
    p.add_argument(
        "--plot",
        metavar="FIG.png",
        help="draw the n mode shapes along the bridge (one panel per mode; plot extra)",
    )
    p.add_argument(
        "--csv",
        metavar="OUT.csv",
        help="the n mode shapes along the bridge: x, y and one column per mode, each scaled "
        "to a largest deflection of 1",
    )
    p.set_defaults(func=run)


#: Points along the bridge at which mode shapes are drawn and tabulated.
SHAPE_POINTS = 401
#: Panels drawn at most (the first modes).
MAX_PANELS = 12


def mode_shapes(bridge, modes) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, 2) along the deck's centre line and the deflection of every mode there,
    (n, modes), each mode scaled to a largest |deflection| of 1 and its largest value
    positive."""
    ext = bridge.extent
    x = np.linspace(ext.x_min, ext.x_max, SHAPE_POINTS)
    points = np.column_stack([x, np.full_like(x, 0.5 * (ext.y_min + ext.y_max))])
    w = bridge.operator(points, "deflection") @ modes.shapes
    w = np.asarray(w, float).reshape(len(x), -1)
    peak = w[np.argmax(np.abs(w), axis=0), np.arange(w.shape[1])]
    return points, w / np.where(peak == 0, 1.0, peak)


def _write_csv(path: str, points: np.ndarray, w: np.ndarray, freqs) -> None:
    from pathlib import Path

    from vbi.io.atomic import atomic_path

    header = ["x [m]", "y [m]"] + [f"mode {k + 1} ({f:.4g} Hz) [1]" for k, f in enumerate(freqs)]
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp, tmp.open("w", encoding="utf-8") as f:
        f.write(", ".join(header) + "\n")
        np.savetxt(f, np.column_stack([points, w]), fmt="%.10g", delimiter=", ")


def _plot(path: str, name: str, points: np.ndarray, w: np.ndarray, freqs) -> None:
    from pathlib import Path

    from vbi.io.atomic import atomic_path
    from vbi.plots import new_figure

    n = min(w.shape[1], MAX_PANELS)
    rows, cols = (n, 1) if n <= 3 else (-(-n // 2), 2)
    fig, axes = new_figure(rows, True, cols=cols)
    x = points[:, 0]
    for k, ax in enumerate(axes[:n]):
        ax.plot(x, w[:, k], color="C0", lw=1.4)
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_title(f"mode {k + 1}: {freqs[k]:.4g} Hz", fontsize="medium")
        ax.set_ylim(-1.15, 1.15)
    for ax in axes[n:]:
        ax.remove()
    for ax in axes[:n][-cols:]:
        ax.set_xlabel("position along the bridge (m)")
        ax.xaxis.set_tick_params(labelbottom=True)
    for ax in axes[:n][::cols]:
        ax.set_ylabel("shape (scaled)")
    more = f" (the first {n} of {w.shape[1]})" if w.shape[1] > n else ""
    fig.suptitle(f"{name}: mode shapes{more}")
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=target.suffix.lstrip(".").lower() or "png")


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
    if args.export:
        try:
            files = export_modes(bridge, args.n, args.export)
        except (OSError, ValueError) as exc:
            raise InputError(
                Problem("--export", (), f"cannot write {args.export}: {exc}")
            ) from None
        out["exported"] = list(files)
    if args.plot or args.csv:
        points, w = mode_shapes(bridge, modes)
        try:
            if args.csv:
                _write_csv(args.csv, points, w, modes.frequencies_hz)
                out.setdefault("exported", []).append(args.csv)
            if args.plot:
                _plot(args.plot, bridge.name, points, w, modes.frequencies_hz)
                out.setdefault("exported", []).append(args.plot)
        except OSError as exc:
            problem = Problem(exc.filename or "vbi modes", (), exc.strerror or str(exc))
            raise InputError(problem) from None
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
        print(f"{summary['dofs']} DOFs (modal coordinates)")
    freqs = np.asarray(summary["frequencies_hz"])
    rows = [
        (k + 1, f, 2 * np.pi * f, 1 / f if f > 0 else float("inf"), 100 * z)
        for k, (f, z) in enumerate(zip(freqs, summary["damping_ratios"], strict=True))
    ]
    print(format_table(["mode", "f [Hz]", "omega [rad/s]", "T [s]", "damping [%]"], rows))
    for path in summary.get("exported", ()):
        print(f"wrote {path}")
    return 0
