"""Measure how vbi meets broken input: ``python tests/fuzz/measure.py [N] [--seed S]``.

Generates N (default 2600) mutated inputs (:mod:`fuzzlib`), runs each through ``vbi validate``
and the command that uses it, on two capped worker processes, and prints the table of
outcomes (clean one-line error, traceback, hang, memory, noisy error, wrongly accepted,
validate ok then run failed, ...) with an example of every bad outcome. Run it with low
priority (``nice -n 19``): it is CPU heavy. ``--march M`` caps how many accepted inputs are
marched (default 300: each march is a whole crossing or study).
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzzlib


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", type=int, nargs="?", default=2600)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--march", type=int, default=300)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", metavar="OUT.json", help="write every outcome")
    args = ap.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vbi-fuzz-") as tmp:
        worker = fuzzlib.Worker()
        ws = fuzzlib.setup_workspace(Path(tmp), worker)
        worker.kill()
        inputs = fuzzlib.generate(args.n, args.seed, ws)
        outcomes = fuzzlib.run_parallel(
            inputs, ws, workers=args.workers, timeout=args.timeout, march=args.march
        )
    counts = collections.Counter(o.outcome for o in outcomes)
    by_kind = collections.defaultdict(collections.Counter)
    for o in outcomes:
        by_kind[o.inp.kind][o.outcome] += 1
    names = sorted(counts, key=lambda k: -counts[k])
    kinds = sorted(by_kind)
    print(f"{len(outcomes)} inputs, seed {args.seed}, {time.perf_counter() - start:.0f} s\n")
    print("| outcome | " + " | ".join(kinds) + " | total |")
    print("|---|" + "---|" * (len(kinds) + 1))
    for name in names:
        row = [str(by_kind[k][name]) for k in kinds]
        print(f"| {name} | " + " | ".join(row) + f" | {counts[name]} |")
    print()
    for name in fuzzlib.BAD_OUTCOMES:
        examples = [o for o in outcomes if o.outcome == name][:8]
        for o in examples:
            print(o.describe())
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                [
                    {
                        "ident": o.inp.ident,
                        "kind": o.inp.kind,
                        "mutation": o.inp.mutation,
                        "outcome": o.outcome,
                        "replies": o.replies,
                    }
                    for o in outcomes
                ]
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
