"""``vbi batch STUDY -o OUT.h5``: run a study on every core or on a Dask cluster."""

from __future__ import annotations

import argparse
import sys
from collections import Counter

from vbi.commands._common import format_table, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "batch",
        help="run a study (grid and random draws over a base case) on many cores",
        description="Run every crossing of a study file into a study results file (HDF5), "
        "appending runs as they complete; --resume completes an interrupted file. Prints DAF "
        "statistics per grid point. Exit 1 if any run failed or is missing.",
    )
    p.add_argument("study", metavar="STUDY", help="study file (YAML)")
    p.add_argument("-o", "--output", metavar="OUT.h5", required=True, help="study results file")
    add_engine_arguments(p, "runs")
    p.add_argument(
        "--keep",
        choices=("summary", "sensors", "histories"),
        help="per run: the table row only (default), plus sensor histories, plus full "
        "crossing files in OUT.runs/",
    )
    p.add_argument(
        "--no-lockstep", action="store_true", help="march every run alone (for comparison)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def add_engine_arguments(p: argparse.ArgumentParser, runs: str) -> None:
    """The options of the batch engine that every command running a study shares
    (``vbi batch``, ``vbi traffic``): workers, scheduler and TLS, resume and overwrite,
    batch size, progress bar. ``runs`` names what is run (runs, events)."""
    p.add_argument("-j", "--jobs", type=_jobs, metavar="N", help="workers (default: all cores)")
    p.add_argument(
        "--scheduler",
        default="local",
        metavar="WHERE",
        help="local (default: a process pool), dask://HOST:PORT (a Dask scheduler, plain "
        "TCP), dask+tls://HOST:PORT (over TLS) or dask-local (a Dask LocalCluster of N "
        "workers). A Dask scheduler must be trusted: Dask unpickles what it sends",
    )
    p.add_argument("--tls-ca-file", metavar="CA.pem", help="CA of a dask+tls:// scheduler")
    p.add_argument("--tls-cert", metavar="CERT.pem", help="client certificate (dask+tls://)")
    p.add_argument("--tls-key", metavar="KEY.pem", help="client key (dask+tls://)")
    p.add_argument("--resume", action="store_true", help=f"compute only the {runs} OUT.h5 lacks")
    p.add_argument("--overwrite", action="store_true", help="replace an existing OUT.h5")
    p.add_argument(
        "--batch-size", type=_batch_size, metavar="B", help=f"{runs} per batch (default: auto)"
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )


def run_engine(study, args: argparse.Namespace, **options):
    """Run ``study`` into ``args.output`` with the engine options of
    :func:`add_engine_arguments` (and ``options`` of :func:`vbi.batch.run_study`), under a
    progress bar; the :class:`~vbi.batch.run.StudyReport`."""
    from vbi.batch import run_study
    from vbi.batch.executors import TLSFiles

    bar = _Bar(args.progress)
    try:
        return run_study(
            study,
            args.output,
            jobs=args.jobs,
            scheduler=args.scheduler,
            resume=args.resume,
            batch_size=args.batch_size,
            overwrite=args.overwrite,
            progress=bar.update,
            on_start=bar.start,
            tls=TLSFiles(args.tls_ca_file, args.tls_cert, args.tls_key),
            **options,
        )
    finally:
        bar.close()


def report_summary(report, failures: list[tuple[int, str]]) -> dict:
    """The fields of a study's JSON summary that come from the engine's report."""
    return {
        "output_file": str(report.path),
        "already_done": report.before,
        "computed": report.computed,
        "failed": len(failures),
        "not_computed": report.not_computed,
        "interrupted": report.interrupted,
        "wall_s": report.wall_s,
        "workers": report.workers,
    }


def report_tail(report, failures: list[tuple[int, str]]) -> dict:
    """The failures, lost runs and early stop of a study's JSON summary."""
    return {
        "failures": [{"index": i, "error": e} for i, e in failures],
        "lost": list(report.lost),
        "error": report.error or None,
    }


#: Most worker processes ``-j`` may ask for (each is a Python process with its own memory).
MAX_JOBS = 1024


def _jobs(text: str) -> int:
    """``-j``: a whole number of workers in [1, MAX_JOBS] (argparse reports the error)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text[:40]!r}") from None
    if not 1 <= n <= MAX_JOBS:
        raise argparse.ArgumentTypeError(f"must be from 1 to {MAX_JOBS} workers, got {text[:40]}")
    return n


def _batch_size(text: str) -> int:
    """``--batch-size``: a whole number of runs >= 1 (omit it for the automatic size)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text[:40]!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(
            f"must be at least 1 run per batch (omit it for the automatic size), got {n}"
        )
    return n


class _Bar:
    def __init__(self, enabled: bool | None):
        self.bar = None
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.failed = 0

    def start(self, pending: int, before: int, workers: str) -> None:
        print(
            f"{pending} runs to compute ({before} already in the file) on {workers}",
            file=sys.stderr,
        )
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=pending, unit="run", file=sys.stderr, dynamic_ncols=True)
            self.bar.set_postfix(failed=0)

    def update(self, done: int, failed: int) -> None:
        self.failed += failed
        if self.bar is not None:
            self.bar.update(done)
            self.bar.set_postfix(failed=self.failed)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _stats_rows(stats: list[dict], keys: list[str]) -> list[list]:
    return [
        [
            *(s["point"][k] for k in keys),
            s["sensor"],
            s["quantity"],
            s["n"],
            s["failed"],
            s["mean"],
            s["std"],
            s["p5"],
            s["p50"],
            s["p95"],
            s["max"],
        ]
        for s in stats
    ]


def _print_failures(failures: list[tuple[int, str]]) -> None:
    counts = Counter(message for _, message in failures)
    print(f"\n{len(failures)} failed runs:")
    for message, count in counts.most_common(10):
        first = [i for i, m in failures if m == message][:5]
        runs = ", ".join(map(str, first)) + (", ..." if count > len(first) else "")
        print(f"  {count} x (runs {runs}): {message}")


def run(args: argparse.Namespace) -> int:
    from vbi.batch import daf_statistics, load_study, read_table
    from vbi.batch.executors import parse_scheduler
    from vbi.limits import check_output_path

    parse_scheduler(args.scheduler)  # a usage error (exit 2) before the study is read
    study = load_study(args.study)
    check_output_path(args.output, "study results file")
    report = run_engine(study, args, keep=args.keep, lockstep=not args.no_lockstep)
    table = read_table(report.path)
    stats = daf_statistics(table)
    failures = table.failures()
    summary = {
        "study": study.name,
        "runs": report.n_runs,
        **report_summary(report, failures),
        "statistics": stats,
        **report_tail(report, failures),
    }
    if args.json:
        print_json(summary)
    else:
        keys = table.grid_keys
        print(
            f"study {study.name}: {report.n_runs} runs, {report.computed} computed in "
            f"{report.wall_s:.3g} s on {report.workers}, {len(failures)} failed"
        )
        if stats:
            print("\nDAF per grid point (successful runs):")
            header = [
                *keys,
                "sensor",
                "quantity",
                "runs",
                "failed",
                "mean",
                "std",
                "p5",
                "p50",
                "p95",
                "max",
            ]
            print(format_table(header, _stats_rows(stats, keys)))
        if failures:
            _print_failures(failures)
        print(f"\nresults: {report.path}")
    return report_exit(report, failures, "runs", f"vbi batch {args.study} -o {args.output}")


def report_exit(report, failures: list, runs: str, command: str) -> int:
    """Print a study's warnings and what stopped it on stderr; the exit status (130 when
    interrupted, 1 when a run failed or is missing, else 0). ``command`` is the one that
    completes the study with ``--resume``."""
    for note in report.notes:
        print(f"warning: {note}", file=sys.stderr)
    for reason in report.lost:
        print(f"error: {runs} lost with a worker: {reason}", file=sys.stderr)
    if report.error:
        print(f"error: {report.error}", file=sys.stderr)
    if report.interrupted or report.not_computed:
        print(
            f"error: {report.not_computed} {runs} not computed"
            + (" (interrupted)" if report.interrupted else "")
            + f"; complete them with: {command} --resume",
            file=sys.stderr,
        )
    if report.interrupted:
        return 130
    return 0 if not failures and not report.not_computed and not report.error else 1
