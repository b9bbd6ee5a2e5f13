"""``vbi run CASE``: run a bridge crossing, write the results, print a summary."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vbi.commands._common import format_table, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run",
        help="run a bridge-crossing case",
        description="Run a bridge-crossing case: DAF, contact forces, full response. Results "
        "go to an HDF5 file (-o, or output.file in the case, or CASE-NAME.h5 here).",
    )
    p.add_argument("case", metavar="CASE", help="case file (YAML)")
    p.add_argument("-o", "--output", metavar="OUT.h5", help="results file")
    p.add_argument("--no-output", action="store_true", help="do not write a results file")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing output that is not a vbi results file",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a case key, e.g. --set vehicles[0].speed=25 (repeatable)",
    )
    p.add_argument("--coupling", metavar="METHOD", help="override solver.coupling")
    p.set_defaults(func=run, starts_up=True)  # ends the start-up after reading the case


def output_path(args: argparse.Namespace, case) -> Path | None:
    """Where the results go: -o, else output.file (relative to the case and inside its
    directory), else NAME.h5."""
    if args.no_output:
        return None
    if args.output:
        return Path(args.output)
    if case.output.file:
        from vbi.io.outputs import case_output

        return case_output(case, case.output.file)
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in case.name)
    return Path(f"{safe}.h5")


def progress_bar(enabled: bool | None):
    """A ``progress(done, total)`` callback drawing a tqdm bar on stderr, or None."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=None, unit="step", file=sys.stderr, leave=False, dynamic_ncols=True)

    def update(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


def _scaled(value, factor):
    return None if value is None else value * factor


def print_summary(summary: dict, out: Path | None) -> None:
    """The readable summary on stdout."""
    print(
        f"case {summary['case']}: {summary['steps']} steps of {summary['dt_s']:g} s, "
        f"coupling {summary['coupling']}, {summary['wall_s']:.3g} s"
    )
    rows = []
    for name, s in summary["sensors"].items():
        d = s["deflection"]
        none = {"dynamic_extreme_nm": float("nan"), "static_extreme_nm": float("nan")}
        m = s.get("moment", {**none, "daf": float("nan")})  # a model without moments
        rows.append(
            [
                name,
                s["x_m"],
                d["dynamic_extreme_m"] * 1e3,
                d["static_extreme_m"] * 1e3,
                d["daf"],
                m["dynamic_extreme_nm"] / 1e3,
                m["static_extreme_nm"] / 1e3,
                m["daf"],
                s.get("shear", {}).get("daf"),
                s["acceleration"]["max_abs_m_s2"],
            ]
        )
    print(
        format_table(
            [
                "sensor",
                "x [m]",
                "defl dyn [mm]",
                "defl static [mm]",
                "DAF defl",
                "M dyn [kN m]",
                "M static [kN m]",
                "DAF M",
                "DAF V",
                "|acc| [m/s2]",
            ],
            rows,
        )
    )
    for name, s in summary["sensors"].items():
        for key, q in s.items():
            if isinstance(q, dict) and q.get("daf_undefined"):
                print(f"{name}: {key} DAF undefined (-): {q['daf_undefined']}")
    print()
    rows = []
    for w in summary["wheels"]:
        side = w["side"] or ""
        lo = "-" if w["min_n"] is None else w["min_n"] / 1e3
        hi = "-" if w["max_n"] is None else w["max_n"] / 1e3
        rows.append([w["vehicle"] + 1, w["axle"] + 1, side, w["static_n"] / 1e3, lo, hi])
    print(
        format_table(
            ["vehicle", "axle", "side", "static [kN]", "min on bridge [kN]", "max on bridge [kN]"],
            rows,
        )
    )
    if summary.get("iterations"):
        it = summary["iterations"]
        print(f"\ncoupling iterations per step: mean {it['mean']:.3g}, max {it['max']}")
    spells = [e for e in summary.get("lift_off_events", ()) if e.get("airborne")]
    if spells:
        rows = [
            [
                e["wheel"],
                e["take_off_s"],
                "-" if e["landing_s"] is None else e["landing_s"],
                "-" if e["distance_m"] is None else e["distance_m"],
                "yes" if e["on_bridge"] else "no",
            ]
            for e in spells
        ]
        print("\nairborne spells (unilateral contact)")
        print(
            format_table(
                ["wheel", "take-off [s]", "landing [s]", "airborne [m]", "on bridge"], rows
            )
        )
    for w in summary["warnings"]:
        print(f"warning: {w}")
    if out is not None:
        print(f"\nresults: {out}")


def run(args: argparse.Namespace) -> int:
    from vbi.checks import load_case
    from vbi.cli import end_of_startup
    from vbi.limits import recording_inputs

    with recording_inputs() as inputs:
        case = load_case(args.case, args.overrides)
        end_of_startup()  # the modules, models and specs of a run are made
        out = output_path(args, case)
        if out is None:
            return _run(args, case, out)
        # the results file's modules only when there is one (tests/test_startup.py)
        from vbi.io.atomic import stale_temporaries
        from vbi.io.lock import output_lock
        from vbi.io.outputs import check_not_input, check_replaceable
        from vbi.limits import check_output_path

        # before the march: a bad name or folder costs nothing
        check_output_path(out, "results file")
        flag = "-o" if args.output else "output.file"
        check_not_input(out, [Path(args.case).resolve(), *inputs], flag)
        check_replaceable(out, ("vbi.results",), args.overwrite, flag)
        with output_lock(out):
            for note in stale_temporaries(out):
                print(f"warning: {note}", file=sys.stderr)
            return _run(args, case, out)


def _run(args: argparse.Namespace, case, out: Path | None) -> int:
    from vbi.errors import RunError
    from vbi.simulate import simulate

    if args.coupling is not None:
        from vbi.coupling import METHODS
        from vbi.errors import Problem, UsageError, excerpt

        if args.coupling not in METHODS:
            raise UsageError(
                Problem(
                    "--coupling",
                    (),
                    f"unknown coupling {excerpt(args.coupling)}; expected one of: "
                    + ", ".join(METHODS),
                )
            )
    update, close = progress_bar(args.progress)
    try:
        results = simulate(case, coupling=args.coupling, progress=update)
    finally:
        close()
    failure = None
    if out is not None:
        from vbi.io.hdf5 import write_results

        try:
            write_results(results, out, float32=case.output.float32, case=case)
        except OSError as exc:  # a full disk: the summary is still printed, then the error
            failure = f"{out}: cannot write the results file: {exc.strerror or exc}"
            if exc.filename is not None and str(exc.filename) != str(out):
                failure += f" ({exc.filename})"
            failure += "; an existing file there is kept"
            out = None
    summary = results.summary()
    if args.json:
        for w in results.warnings:
            print(f"warning: {w}", file=sys.stderr)
        summary["output_file"] = str(out) if out is not None else None
        print_json(summary)
    else:
        print_summary(summary, out)
    if failure is not None:
        sys.stdout.flush()
        raise RunError(failure)
    return 0
