"""Fuzz test: seeded broken inputs of every kind, through ``vbi validate`` and the command that
uses each (``run``, ``profile``, ``batch``, ``plot``, ``export``), in capped worker processes.

Every input must end in a clean error (exit 1 with one-line ``error:`` lines, or 2 for a
usage error) or be accepted; no traceback, no hang (a timeout per command), no blown memory
(the workers' address space is capped), no noise around the error, nothing invalid by
construction accepted, and ``vbi validate`` must agree with the run: what validates must not
fail the run on its input. Inputs that ``vbi validate`` accepts march a whole crossing or
study; only a few of them are marched here.

``VBI_FUZZ_N`` sets the number of inputs (default 160), ``VBI_FUZZ_SEED`` the seed (default
2026), ``VBI_FUZZ_MARCH`` how many accepted inputs are marched (default 4); e.g.
``VBI_FUZZ_N=3000 VBI_FUZZ_MARCH=300 pytest tests/fuzz``. ``tests/fuzz/measure.py`` tabulates
the outcomes instead of asserting them.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzzlib

N = int(os.environ.get("VBI_FUZZ_N", "160"))
SEED = int(os.environ.get("VBI_FUZZ_SEED", "2026"))
MARCH = int(os.environ.get("VBI_FUZZ_MARCH", "4"))


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    worker = fuzzlib.Worker()
    try:
        yield fuzzlib.setup_workspace(tmp_path_factory.mktemp("fuzz"), worker)
    finally:
        worker.kill()


def test_generator_is_seeded(workspace):
    """The same seed gives the same inputs (a failure can be reproduced from its ident)."""
    a = fuzzlib.generate(40, SEED, workspace)
    b = fuzzlib.generate(40, SEED, workspace)
    assert [(i.mutation, i.files, i.commands) for i in a] == [
        (i.mutation, i.files, i.commands) for i in b
    ]
    kinds = {i.kind for i in fuzzlib.generate(200, SEED, workspace)}
    assert kinds == {"case", "bridge", "vehicle", "road", "study", "csv", "set", "cli", "results"}


def test_classification():
    """The classifier tells the outcomes apart (on made-up replies)."""
    inp = fuzzlib.Input("x", "case", "m", must_fail=True)

    def reply(rc, err="", exc=None, out=""):
        return {"rc": rc, "stderr": err, "stdout": out, "exc": exc, "seconds": 0}

    def cls(*replies):
        return fuzzlib.classify(inp, [(["v"], r, role) for r, role in replies])

    clean = reply(1, "error: f.yaml: speed: must be > 0 m/s, got -1\n")
    assert cls((clean, "validate"), (clean, "use")) == "clean"
    assert cls((reply(0), "validate"), (reply(0), "use")) == "wrongly-accepted"
    assert cls((reply(None, exc="Traceback ..."), "validate")) == "traceback"
    assert cls((reply(None, exc="Timeout"), "validate")) == "hang"
    assert cls((reply(None, exc="MemoryError"), "validate")) == "memory"
    noisy = reply(1, "x.py:3: RuntimeWarning: overflow\nerror: f.yaml: bad\n")
    assert cls((noisy, "validate")) == "noisy"
    assert cls((reply(1, "error: " + "x" * 500), "validate")) == "noisy"
    assert cls((reply(0), "validate"), (clean, "use")) == "validate-ok-run-failed"
    diverged = reply(1, "error: f.yaml: the march diverged at t = 1 s\n")
    assert cls((reply(0), "validate"), (diverged, "use")) == "run-diverged"


def test_fuzz(workspace):
    """Every input ends in a clean error or is accepted (see the module docstring)."""
    inputs = fuzzlib.generate(N, SEED, workspace)
    outcomes = fuzzlib.run_parallel(inputs, workspace, workers=2, timeout=60, march=MARCH)
    bad = [o for o in outcomes if o.outcome in fuzzlib.BAD_OUTCOMES]
    assert len(outcomes) == N
    assert not bad, f"{len(bad)} of {N} inputs:\n" + "\n".join(o.describe() for o in bad[:20])
