"""``vbi profile FILE``: build a road profile, print its RMS elevation and IRI per track.

FILE is a profile definition (a mapping with ``profile:``, ``components:`` or
``left:``/``right:``) or a case (its ``road:`` mapping; smooth if it has none).

Range: ``--length M`` gives [0, M] with the bridge ends at 0 and M. Without it, a profile
definition is shown over [0, 100] m, and a case from 20 m before the first vehicle's start (or
the bridge's left end) to 20 m beyond the bridge's right end (or the last start); the bridge
length comes from :mod:`vbi.bridge`. RMS elevations are taken over the output samples (every
``--dx``), the IRI (:mod:`vbi.road.iri`) over samples every 0.025 m.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from vbi.commands._common import format_table, print_json
from vbi.config import Document, detect_kind, read_yaml
from vbi.errors import InputError, Problem
from vbi.limits import over_limit

#: Range of a profile definition without --length (m).
DEFAULT_LENGTH = 100.0

#: Road shown before the first vehicle and beyond the bridge, for a case (m).
CASE_MARGIN = 20.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "profile",
        help="build a road profile: RMS elevation and IRI per track, CSV, plot",
        description="Build the road profile of a profile definition or of a case's 'road:' "
        "and print its RMS elevation and International Roughness Index per wheel track.",
    )
    p.add_argument("file", metavar="FILE", help="a profile definition or a case (YAML)")
    p.add_argument("--length", type=_positive, metavar="M", help="profile over [0, M] (m)")
    p.add_argument(
        "--dx",
        type=_positive,
        default=0.05,
        metavar="M",
        help="sample step of the output, RMS and plot (m, default 0.05)",
    )
    p.add_argument(
        "--seed", type=_seed, metavar="N", help="seed of random profiles (overrides the file's)"
    )
    p.add_argument("--csv", metavar="OUT.csv", help="write x and elevation per track (m)")
    p.add_argument("--plot", metavar="OUT.png", help="draw the profile (needs matplotlib)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of metres, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be > 0 m, got {text}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text}")
    return value


def run(args: argparse.Namespace) -> int:
    from vbi.input.road import check_files, road_spec_from
    from vbi.road import RoadExtent, build_road, iri, track_count

    doc = read_yaml(args.file)
    road_doc, extent_of = _road_document(doc, args.length)
    spec = road_spec_from(road_doc)
    check_files(spec, road_doc)
    x_start, x_end, bridge_start, bridge_end = extent_of()
    n_tracks = track_count(spec, road_doc.base_dir)
    # the output grid (every --dx) and the IRI's (every 0.025 m), counted before either is made
    samples = n_tracks * (x_end - x_start) / min(args.dx, 0.025)
    too_many = over_limit("road_samples", samples)
    if too_many:
        raise InputError(
            Problem(
                "--dx" if args.dx < 0.025 else "--length",
                (),
                f"a profile over [{x_start:g}, {x_end:g}] m every {min(args.dx, 0.025):g} m: "
                f"{too_many}; use a shorter --length or a larger --dx",
            )
        )
    extent = RoadExtent(x_start, x_end, bridge_start, bridge_end, n_tracks)
    road = build_road(spec, extent, seed=args.seed, base_dir=road_doc.base_dir)
    x = _grid(x_start, x_end, args.dx)
    z = [road.elevation(x, k) for k in range(n_tracks)]
    tracks = [
        {"rms_m": float(np.sqrt(np.mean(zk**2))), "iri_m_per_km": _iri(iri, road, k)}
        for k, zk in enumerate(z)
    ]
    # with --json, stdout carries the JSON object only: paths go to stderr
    paths = sys.stderr if args.json else sys.stdout
    if args.csv:
        _write_csv(Path(args.csv), x, z)
        print(f"wrote {args.csv}", file=paths)
    if args.plot:
        _plot(Path(args.plot), x, z, _title(doc, args.file, spec), tracks)
        print(f"wrote {args.plot}", file=paths)
    if args.json:
        print_json(
            {
                "tracks": tracks,
                "x_start": x_start,
                "x_end": x_end,
                "seed_entropy": road.seed_entropy,
            }
        )
        return 0
    _report(args, road, tracks)
    return 0


def _road_document(doc: Document, length: float | None):
    """The road mapping of ``doc`` and a function giving (x_start, x_end, bridge ends)."""
    kind = detect_kind(doc.data)
    if kind not in ("profile", "case"):
        raise doc.error(
            (),
            "expected a road profile definition ('profile:', 'components:' or 'left:'/'right:') "
            "or a case ('bridge:' and 'vehicles:')",
        )
    if length is not None:
        return _road_of(doc, kind), lambda: (0.0, length, 0.0, length)
    if kind == "profile":
        return doc, lambda: (0.0, DEFAULT_LENGTH, 0.0, DEFAULT_LENGTH)
    return _road_of(doc, kind), lambda: _case_extent(doc)


def _road_of(doc: Document, kind: str) -> Document:
    if kind == "profile":
        return doc
    if doc.data.get("road") is None:
        return Document({"profile": "smooth"}, doc.source, doc.path)
    return doc.sub("road")


def _case_extent(doc: Document) -> tuple[float, float, float, float]:
    length = _bridge_length(doc)
    starts = [
        v["start"]
        for v in doc.data.get("vehicles") or []
        if isinstance(v, Mapping) and isinstance(v.get("start"), int | float)
    ]
    x_start = min([0.0, *starts]) - CASE_MARGIN
    x_end = max([length, *starts]) + CASE_MARGIN
    return float(x_start), float(x_end), 0.0, length


def _bridge_length(doc: Document) -> float:
    try:
        from vbi.bridge import build_bridge
        from vbi.checks import checked_bridge_spec as bridge_spec_from
        from vbi.checks import load_bridge
    except ImportError:
        raise doc.error(
            ("bridge",), "cannot tell the bridge length (vbi.bridge unavailable); give --length"
        ) from None
    ref = doc.data.get("bridge")
    if isinstance(ref, str):
        spec = load_bridge(ref, referrer=doc, at=("bridge",))
    elif isinstance(ref, Mapping):
        spec = bridge_spec_from(doc.sub("bridge"))
    else:
        raise doc.error(("bridge",), "expected a bridge name, path or mapping; or give --length")
    return float(build_bridge(spec).length)


def _grid(x_start: float, x_end: float, dx: float) -> np.ndarray:
    n = max(2, math.floor((x_end - x_start) / dx + 1e-9) + 1)
    x = x_start + dx * np.arange(n)
    return np.minimum(x, x_end)


def _iri(iri, road, track: int) -> float | None:
    try:
        return iri(road, track)
    except ValueError:
        return None  # too short for an IRI


def _write_csv(path: Path, x: np.ndarray, z: list[np.ndarray]) -> None:
    names = ["elevation [m]"] if len(z) == 1 else ["left [m]", "right [m]"]
    rows = np.column_stack([x, *z])
    try:
        with path.open("w", encoding="utf-8") as f:
            f.write("x [m], " + ", ".join(names) + "\n")
            np.savetxt(f, rows, fmt="%.12g", delimiter=", ")
    except OSError as exc:
        raise InputError.at(str(path), (), f"cannot write: {exc.strerror}") from None


def _title(doc: Document, file: str, spec) -> str:
    """The figure's title: the file's ``name`` (else its stem) and the ISO 8608 classes."""
    name = doc.data.get("name") if isinstance(doc.data, dict) else None
    classes = sorted(
        {
            str(c.road_class)
            for _, c in spec.components_with_paths()
            if getattr(c, "road_class", None)
        }
    )
    note = f", ISO 8608 class {' and '.join(classes)}" if classes else ""
    return f"{name or Path(file).stem}: road profile{note}"


def _plot(path: Path, x: np.ndarray, z: list[np.ndarray], title: str, tracks) -> None:
    from vbi.plots import new_figure, require_matplotlib

    try:
        require_matplotlib()
    except InputError:
        raise InputError.at(
            str(path), (), "plotting needs matplotlib: pip install 'vbi-sim[plot]'"
        ) from None
    fig, (ax,) = new_figure()
    labels = ["road"] if len(z) == 1 else ["left track", "right track"]
    for zk, label, t in zip(z, labels, tracks, strict=True):
        iri = "IRI n/a" if t["iri_m_per_km"] is None else f"IRI {t['iri_m_per_km']:.3g} m/km"
        ax.plot(x, 1000 * zk, lw=0.8, label=f"{label}: RMS {1000 * t['rms_m']:.3g} mm, {iri}")
    ax.set_xlabel("position x (m)")
    ax.set_ylabel("elevation (mm)")
    fig.suptitle(title)
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.12), fontsize="small", ncols=2)
    try:
        fig.savefig(path)
    except OSError as exc:
        raise InputError.at(str(path), (), f"cannot write: {exc.strerror}") from None


def _report(args, road, tracks) -> None:
    names = ["road"] if len(tracks) == 1 else ["left", "right"]
    rows = [
        [name, 1000 * t["rms_m"], "n/a" if t["iri_m_per_km"] is None else t["iri_m_per_km"]]
        for name, t in zip(names, tracks, strict=True)
    ]
    print(
        f"{args.file}: road x = [{road.x_start:g}, {road.x_end:g}] m, "
        f"{road.n_tracks} track(s)"
        + (f", seed entropy {road.seed_entropy}" if road.seed_entropy is not None else "")
    )
    print(format_table(["track", "RMS [mm]", "IRI [m/km]"], rows))
    sys.stdout.flush()
