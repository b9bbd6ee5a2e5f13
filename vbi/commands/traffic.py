"""``vbi traffic TRAFFIC --bridge BRIDGE --days N -o OUT.h5``: days of random traffic over a
bridge, event by event, and the lifetime statistics (assessment DAF)."""

from __future__ import annotations

import argparse
from collections import Counter

from vbi.commands._common import format_table, print_json
from vbi.commands.batch import (
    add_engine_arguments,
    report_exit,
    report_summary,
    report_tail,
    run_engine,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "traffic",
        help="simulate days of random truck traffic over a bridge; lifetime DAF",
        description="Cut a seeded truck stream (or a replayed weigh-in-motion record) into "
        "bridge events, simulate every event with its static twin on every core or a Dask "
        "cluster into a study results file (resumable), and fit the daily maxima of the "
        "static and dynamic load effects: characteristic values and the assessment DAF. "
        "Exit 1 if any event failed or is missing.",
    )
    p.add_argument("traffic", metavar="TRAFFIC", help="traffic file (YAML)")
    p.add_argument("--bridge", help="bridge: a library name or a file (required to run)")
    p.add_argument("--days", type=float, help="days of traffic (may be fractional)")
    p.add_argument("-o", "--output", metavar="OUT.h5", help="results file (required to run)")
    p.add_argument("--seed", type=int, help="stream seed (overrides the traffic file's)")
    p.add_argument(
        "--wim",
        metavar="CSV",
        help="replay this weigh-in-motion table instead of sampling trucks (the traffic "
        "file gives the lanes and the classes' vehicles)",
    )
    p.add_argument(
        "--fit-wim",
        metavar="OUT.yaml",
        help="write the traffic file fitted to the WIM table (--wim or the file's) and exit",
    )
    p.add_argument(
        "--plot",
        metavar="PREFIX",
        help="figures PREFIX-daf-<sensor>-<effect>.png (event DAF against the static effect) "
        "and PREFIX-maxima-...png (block maxima on Gumbel paper); needs the plot extra",
    )
    add_engine_arguments(p, "events")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def _seed_of_file(path: str) -> int | None:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            value = f.attrs["seed"]
    except (OSError, KeyError):
        return None
    return int(value.decode() if isinstance(value, bytes) else value)


def _study(args: argparse.Namespace):
    """The traffic study, with the digests of every file it reads (a resume refuses a study
    whose inputs changed)."""
    import dataclasses

    from vbi.batch.study import input_digests
    from vbi.limits import recording_inputs

    with recording_inputs() as read:
        study = _read_study(args)
    return dataclasses.replace(study, inputs=input_digests(study.document, read))


def _read_study(args: argparse.Namespace):
    from pathlib import Path

    from vbi.errors import InputError, Problem
    from vbi.traffic.study import load_traffic, traffic_study
    from vbi.traffic.wim import replay_stream

    traffic = load_traffic(args.traffic)
    seed = args.seed
    if seed is None and traffic.spec.seed is None and args.resume and Path(args.output).is_file():
        seed = _seed_of_file(args.output)  # the fresh seed the file was made with
    stream = digest = None
    days = args.days
    if args.wim is not None or traffic.spec.wim is not None:
        stream, digest, span = replay_stream(traffic, days, args.wim)
        days = days if days is not None else span
    if days is None:
        raise InputError(Problem("--days", (), "required (days of traffic, e.g. --days 1)"))
    return traffic_study(traffic, args.bridge, days, seed, stream, digest)


def _fit_wim(args: argparse.Namespace) -> int:
    from vbi.config import dump_yaml
    from vbi.errors import InputError, Problem
    from vbi.io.atomic import atomic_path
    from vbi.traffic.study import load_traffic
    from vbi.traffic.wim import fit_fleet, wim_table

    traffic = load_traffic(args.traffic)
    if args.wim is None and traffic.spec.wim is None:
        raise InputError(Problem("--fit-wim", (), "needs a WIM table: --wim CSV"))
    spec = traffic.spec
    table = wim_table(traffic, args.wim)
    classes = [
        (c.name, c.model, m.n_axles) for c, m in zip(spec.fleet, traffic.classes, strict=True)
    ]
    fitted = fit_fleet(table, [lane.name for lane in spec.lanes], classes)
    for lane, given in zip(fitted["lanes"], spec.lanes, strict=True):
        lane["direction"] = given.direction
    data = {k: v for k, v in traffic.document.data.items() if k not in ("wim", "lanes", "fleet")}
    data["name"] = f"{spec.name}-fitted"
    data["description"] = f"fitted to {args.wim or spec.wim} ({len(table.time)} trucks)"
    data["lanes"], data["fleet"] = fitted["lanes"], fitted["fleet"]
    with atomic_path(args.fit_wim) as tmp:
        tmp.write_text(dump_yaml(data))
    print(f"{len(table.time)} trucks fitted: {args.fit_wim}")
    return 0


def run(args: argparse.Namespace) -> int:
    from vbi.batch import read_table
    from vbi.batch.executors import parse_scheduler
    from vbi.limits import check_output_path
    from vbi.traffic.lifetime import lifetime_statistics

    if args.fit_wim is not None:
        return _fit_wim(args)
    for flag, value in (("--bridge", args.bridge), ("-o", args.output)):
        if value is None:
            from vbi.errors import InputError, Problem

            raise InputError(Problem(flag, (), "required to run the traffic"))
    parse_scheduler(args.scheduler)  # a usage error (exit 2) before the traffic is read
    study = _study(args)
    check_output_path(args.output, "traffic results file")
    report = run_engine(study, args)
    table = read_table(report.path)
    # the statistics block's keys are lifetime_statistics' options
    options = study.traffic.spec.statistics.model_dump()
    statistics = lifetime_statistics(table, study.days, **options, entropy=study.seed)
    failures = table.failures()
    sizes = Counter(int(n) for n in study.events.sizes())
    summary = {
        "traffic": study.name,
        "bridge": study.bridge.get("name", args.bridge),
        "days": study.days,
        "seed": str(study.seed),
        "trucks": len(study.stream),
        "events": study.n_runs,
        "events_by_trucks": {str(k): v for k, v in sorted(sizes.items())},
        **report_summary(report, failures),
        "statistics": statistics,
        **report_tail(report, failures),
    }
    if args.plot is not None:
        from vbi.plots.traffic import traffic_figures

        paths = []
        for name, fig in traffic_figures(table, statistics).items():
            paths.append(f"{args.plot}-{name}.png")
            fig.savefig(paths[-1])
        summary["figures"] = paths
    if args.json:
        print_json(summary)
    else:
        _print(summary, report)
    command = f"vbi traffic {args.traffic} --bridge {args.bridge} --days {study.days:g} "
    return report_exit(report, failures, "events", command + f"-o {args.output}")


def _print(summary: dict, report) -> None:
    by = ", ".join(f"{v} with {k}" for k, v in summary["events_by_trucks"].items())
    print(
        f"traffic {summary['traffic']} over {summary['bridge']}: {summary['days']:g} days, "
        f"{summary['trucks']} trucks in {summary['events']} events ({by}); "
        f"{summary['computed']} computed in {summary['wall_s']:.3g} s on {summary['workers']}, "
        f"{summary['failed']} failed"
    )
    rows = []
    for e in summary["statistics"]:
        ci = e.get("ci") or [None, None]
        rows.append(
            [
                e["sensor"],
                e["effect"],
                e["events"],
                e["max_static"],
                e["max_dynamic"],
                e.get("characteristic_static"),
                e.get("characteristic_dynamic"),
                e.get("assessment_daf"),
                ci[0],
                ci[1],
            ]
        )
    if rows:
        s = summary["statistics"][0]
        print(
            f"\ncharacteristic values: {s['return_period_years']:g}-year return period, "
            f"{s['days_per_year']:g} days a year, maxima of {s['block_hours']:g} h blocks"
        )
        header = [
            "sensor",
            "effect",
            "events",
            "max static",
            "max dynamic",
            "char. static",
            "char. dynamic",
            "assessment DAF",
            "CI low",
            "CI high",
        ]
        print(format_table(header, rows))
        why = {e["why_not"] for e in summary["statistics"] if e.get("why_not")}
        for w in why:
            print(f"no assessment DAF: {w}")
    if summary["failures"]:
        counts = Counter(f["error"] for f in summary["failures"])
        print(f"\n{len(summary['failures'])} failed events:")
        for message, count in counts.most_common(10):
            print(f"  {count} x {message}")
    for path in summary.get("figures", []):
        print(f"figure: {path}")
    print(f"\nresults: {report.path}")
