"""A seeded generator of broken vbi inputs and a capped runner that classifies what vbi does.

Inputs are mutations of every example file (cases, bridges, library vehicles, roads, studies,
the measured-road CSV), ``--set`` values, command-line options and corrupted results files.
Each input is a few files written into a scratch copy of ``cases/`` and ``bridges/`` plus the
``vbi`` commands to run on them: ``vbi validate`` first, then the command that uses the file
(``run``, ``profile``, ``batch``, ``plot``, ``export``).

Commands run in worker subprocesses (address space capped with ``resource.setrlimit``), each
command in-process through :func:`vbi.cli.main` with captured stdout and stderr, so that one
worker serves hundreds of inputs; a command past its timeout kills its worker (a hang), a
worker that dies or raises ``MemoryError`` is a blown memory limit.

Outcomes (:func:`classify`): ``clean`` (exit 1 or 2, every stderr line one ``error:`` line),
``accepted`` (exit 0 and nothing wrong known), ``traceback``, ``hang``, ``memory``, ``noisy``
(exit 1 but other stderr lines, a line over :data:`MAX_LINE` characters or a parser's
``<unicode string>``), ``wrongly-accepted`` (exit 0 for an input that is invalid by
construction) and ``validate-ok-run-failed`` (``vbi validate`` passed, the run then failed
on its input; a march that diverged is counted apart, as ``run-diverged``).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import random
import resource
import select
import shutil
import signal
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent

#: Longest stderr line accepted (characters).
MAX_LINE = 400

#: Address-space cap of a worker (bytes).
MEMORY_CAP = 3 * 2**30

# ------------------------------------------------------------------------ the seed files


def seed_files() -> list[tuple[str, str]]:
    """(kind, path relative to the workspace) of every seed file."""
    out = [("case", f"cases/{p.name}") for p in sorted((REPO / "cases").glob("*.yaml"))]
    out += [("bridge", f"bridges/{p.name}") for p in sorted((REPO / "bridges").glob("*.yaml"))]
    lib = REPO / "vbi" / "vehicle" / "library"
    out += [("vehicle", f"vehicles/{p.name}") for p in sorted(lib.glob("*.yaml"))]
    out += [
        ("road", f"cases/roads/{p.name}") for p in sorted((REPO / "cases/roads").glob("*.yaml"))
    ]
    out += [("study", "cases/studies/small-study.yaml")]
    out += [
        ("study", f"cases/studies/{p.name}")
        for p in sorted((REPO / "cases/studies").glob("*.yaml"))
    ]
    out += [("csv", "cases/roads/measured-two-track.csv")]
    return out


def make_workspace(root: Path) -> Path:
    """A scratch copy of cases/, bridges/ and the vehicle library under ``root``; a results
    file of one crossing and of a small study are made in it by :func:`results_files`."""
    ws = Path(root)
    shutil.copytree(REPO / "cases", ws / "cases", dirs_exist_ok=True)
    shutil.copytree(REPO / "bridges", ws / "bridges", dirs_exist_ok=True)
    shutil.copytree(REPO / "vbi" / "vehicle" / "library", ws / "vehicles", dirs_exist_ok=True)
    shutil.copy(HERE / "seeds" / "small-study.yaml", ws / "cases" / "studies")
    return ws


# ------------------------------------------------------------------------ nasty values

HUGE = [1e308, -1e308, 1e300, 1.7976931348623157e308]
TINY = [5e-324, 1e-310, 1e-300, -1e-300]
NASTY: list[Any] = [
    0,
    -1,
    0.0,
    -0.0,
    1,
    2**70,
    -(2**70),
    float("nan"),
    float("inf"),
    -float("inf"),
    *HUGE,
    *TINY,
    1e-6,
    "",
    " ",
    "x",
    "a" * 300,
    "../" * 8 + "etc/passwd",
    "/etc/passwd",
    "/dev/zero",
    "/",
    "a\x00b",
    "nan",
    "1e3",
    "rigid",
    "pinned",
    "ss-25m",
    "2-axle-rigid",
    "lagrange",
    True,
    False,
    None,
    [],
    [[]],
    [1],
    [[1, 2], 3],
    [["pinned"], "pinned"],
    ["a"] * 3,
    [1e308, 1e308],
    {},
    {"a": 1},
    {"kind": ["rigid"]},
    "2026-01-01",
]

NASTY_TEXT = [
    "-1",
    "0",
    "1e308",
    "-1e308",
    "5e-324",
    "1e300",
    ".nan",
    ".inf",
    "''",
    "[]",
    "[[1], 2]",
    "{}",
    "{a: 1}",
    "2026-01-01",
    "!foo 3",
    "!!binary aGk=",
    "!!set {a, b}",
    "!!int x",
    "!!float y",
    '"a\\0b"',
    "a" * 300,
    "&a [*a]",
    "[1, 2",
    "{",
    "- - -",
    "null",
    "yes",
    "ss-25m",
]

DEFINITELY_UNKNOWN_KEY = "zz_not_a_key"


@dataclass
class Input:
    """One fuzz input: files to write (workspace-relative) and commands to run.

    ``commands`` is a list of (argv, role): role ``"validate"``, ``"use"`` (a command that
    checks and then may march), ``"cli"`` (an option test). ``must_fail`` marks inputs that
    are invalid by construction.
    """

    ident: str
    kind: str
    mutation: str
    files: dict[str, bytes] = field(default_factory=dict)
    commands: list[tuple[list[str], str]] = field(default_factory=list)
    must_fail: bool = False


def _paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, (*prefix, i))
    return out


def _get(data: Any, path: tuple) -> Any:
    for p in path:
        data = data[p]
    return data


def _set(data: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    _get(data, path[:-1])[path[-1]] = value
    return data


def _key_text(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _dump(data: Any) -> str:
    sys.path.insert(0, str(REPO))
    from vbi.config import dump_yaml

    return dump_yaml(data)


def _load(text: str) -> Any:
    sys.path.insert(0, str(REPO))
    from vbi.config import parse_yaml

    return parse_yaml(text).data


def _mutate_data(rng: random.Random, data: Any) -> tuple[Any, str, bool]:
    """A structural mutation: (new data, description, invalid by construction)."""
    paths = _paths(data)
    path = rng.choice(paths[1:] if len(paths) > 1 else paths)
    op = rng.random()
    node = _get(data, path)
    if op < 0.45:
        value = rng.choice(NASTY)
        must = isinstance(value, str) and "\x00" in value
        return _set(data, path, value), f"{_key_text(path)} = {value!r:.60}", must
    if op < 0.6 and path and isinstance(path[-1], str):
        del _get(data, path[:-1])[path[-1]]
        return data, f"del {_key_text(path)}", False
    if op < 0.72:
        maps = [p for p in paths if isinstance(_get(data, p), dict)]
        where = rng.choice(maps)
        _get(data, where)[DEFINITELY_UNKNOWN_KEY] = 1
        return data, f"{_key_text(where) or '<top>'} + unknown key", True
    if op < 0.82 and isinstance(node, int | float) and not isinstance(node, bool):
        factor = rng.choice([-1, 0, 1e300, 1e-300, 1e10, 1e-10])
        return _set(data, path, node * factor), f"{_key_text(path)} *= {factor:g}", False
    if op < 0.9 and isinstance(node, list):
        if node and rng.random() < 0.5:
            node.append(node[0])
            return data, f"{_key_text(path)} + duplicate item", False
        return _set(data, path, []), f"{_key_text(path)} = []", False
    value = rng.choice(HUGE + TINY)
    return _set(data, path, value), f"{_key_text(path)} = {value!r}", False


def _mutate_text(rng: random.Random, text: str) -> tuple[str, str, bool]:
    """A textual mutation: (new text, description, invalid by construction)."""
    lines = text.splitlines(keepends=True)
    op = rng.random()
    if op < 0.25:
        cut = rng.randrange(max(1, len(text)))
        return text[:cut], f"truncated at {cut}", False
    value_lines = [i for i, ln in enumerate(lines) if ":" in ln and not ln.lstrip().startswith("#")]
    if op < 0.45 and value_lines:
        i = rng.choice(value_lines)
        head, _, _ = lines[i].partition(":")
        tag = rng.choice(["!foo", "!vbi", "!!python/object:os.system", "!!omap"])
        rest = lines[i][len(head) + 1 :].strip() or "1"
        lines[i] = f"{head}: {tag} {rest}\n"
        text = "".join(lines)
        return text, f"line {i + 1}: tag {tag}", tag != "!!omap" and _has_tag(text)
    if op < 0.65 and lines:
        i = rng.randrange(len(lines))
        shift = rng.choice([-2, -1, 1, 2, 3])
        line = lines[i]
        if shift < 0:
            line = line[min(-shift, len(line) - len(line.lstrip(" "))) :]
        else:
            line = " " * shift + line
        lines[i] = line
        return "".join(lines), f"line {i + 1}: indentation {shift:+d}", False
    if op < 0.85 and value_lines:
        i = rng.choice(value_lines)
        head, _, _ = lines[i].partition(":")
        value = rng.choice(NASTY_TEXT)
        lines[i] = f"{head}: {value}\n"
        return "".join(lines), f"line {i + 1}: value {value[:40]}", False
    junk = rng.choice(["\t", "\x00", "\x07", "\ufeff", "- ", ": :", "%YAML 9.9\n", "\udcff", "é"])
    pos = rng.randrange(max(1, len(text)))
    return text[:pos] + junk + text[pos:], f"junk {junk!r} at {pos}", junk in ("\x00", "\x07")


def _has_tag(text: str) -> bool:
    """Whether ``text`` really holds a tag beyond YAML's own (a tag written inside a block
    scalar is text); text that does not parse counts as tagged (it must fail either way)."""
    from ruamel.yaml import YAML

    try:
        node = YAML(typ="rt").compose(text)
    except Exception:
        return True
    stack = [node] if node is not None else []
    while stack:
        n = stack.pop()
        tag = getattr(n.tag, "value", n.tag) if getattr(n, "tag", None) is not None else ""
        if tag and not str(tag).startswith("tag:yaml.org,2002:"):
            return True
        value = getattr(n, "value", None)
        if isinstance(value, list):
            for item in value:
                stack.extend(item if isinstance(item, tuple) else [item])
    return False


def _encode(text: str) -> bytes:
    return text.encode("utf-8", "surrogateescape")


CASE_FOR_USE = "cases/2-axle-truck-ss-25m.yaml"


def _use_commands(kind: str, rel: str) -> list[tuple[list[str], str]]:
    """The commands that use a file of ``kind`` at ``rel``."""
    name = Path(rel).name
    if kind == "case":
        return [(["run", rel, "--no-output"], "use")]
    if kind == "bridge":
        return [(["run", CASE_FOR_USE, "--no-output", "--set", f"bridge=../bridges/{name}"], "use")]
    if kind == "vehicle":
        ref = f"vehicles[0].model=../vehicles/{name}"
        return [(["run", CASE_FOR_USE, "--no-output", "--set", ref], "use")]
    if kind in ("road", "csv"):
        return [(["profile", rel], "use")]
    if kind == "study":
        return [(["batch", rel, "-o", f"out/{Path(rel).stem}.h5", "-j", "1"], "use")]
    raise ValueError(kind)


def _file_input(rng: random.Random, ident: str, kind: str, rel: str, ws_src: Path) -> Input:
    original = (ws_src / rel).read_text()
    stem = f"fuzz-{ident}"
    if kind == "csv":
        text, what, must = _mutate_csv(rng, original)
        csv_rel = f"cases/roads/{stem}.csv"
        road_rel = f"cases/roads/{stem}.yaml"
        road = f"profile: file\npath: {stem}.csv\n"
        inp = Input(ident, kind, f"{rel}: {what}", must_fail=must)
        inp.files = {csv_rel: _encode(text), road_rel: road.encode()}
        inp.commands = [(["validate", road_rel], "validate"), *_use_commands("road", road_rel)]
        return inp
    if rng.random() < 0.5:
        data = _load(original)
        data, what, must = _mutate_data(rng, data)
        text = _dump(data)
    else:
        text, what, must = _mutate_text(rng, original)
    new_rel = str(Path(rel).parent / f"{stem}.yaml")
    if kind == "study" and Path(rel).name == "daf-speed-5-axle.yaml":
        text += "\n"  # a big study: validated, not run
    inp = Input(ident, kind, f"{rel}: {what}", must_fail=must)
    inp.files = {new_rel: _encode(text)}
    inp.commands = [(["validate", new_rel], "validate")]
    if not (kind == "study" and "daf-speed" in rel):
        inp.commands += _use_commands(kind, new_rel)
    return inp


def _mutate_csv(rng: random.Random, text: str) -> tuple[str, str, bool]:
    lines = text.splitlines(keepends=True)
    data_lines = [i for i, ln in enumerate(lines) if ln[:1].isdigit() or ln[:1] == "-"]
    op = rng.random()
    if op < 0.2:
        cut = rng.randrange(max(1, len(text)))
        return text[:cut], f"truncated at {cut}", False
    if op < 0.55 and data_lines:
        i = rng.choice(data_lines)
        cells = lines[i].rstrip("\n").split(",")
        j = rng.randrange(len(cells))
        value = rng.choice(["1e300", "-1e300", "nan", "inf", "", "x", "1e308", "5e-324", "0"])
        cells[j] = value
        lines[i] = ",".join(cells) + "\n"
        return "".join(lines), f"line {i + 1} column {j + 1} = {value!r}", value in ("x", "")
    if op < 0.7 and data_lines:
        for i in data_lines[rng.randrange(len(data_lines)) :]:
            cells = lines[i].split(",")
            cells[0] = f"{float(cells[0]) * 1e300:g}"
            lines[i] = ",".join(cells)
        return "".join(lines), "x scaled by 1e300 from a row on", False
    if op < 0.8:
        return "", "empty", True
    if op < 0.9 and data_lines:
        i, j = rng.sample(data_lines, 2) if len(data_lines) > 1 else (data_lines[0],) * 2
        lines[i], lines[j] = lines[j], lines[i]
        return "".join(lines), f"rows {i + 1} and {j + 1} swapped", i != j
    pos = rng.randrange(max(1, len(text)))
    junk = rng.choice(["\x00", ";", '"', "\n\n", ",,", "\t"])
    return text[:pos] + junk + text[pos:], f"junk {junk!r} at {pos}", False


def _set_input(rng: random.Random, ident: str, ws_src: Path) -> Input:
    """A ``--set KEY=VALUE`` on a case: an existing or invented key, a nasty value."""
    rel = rng.choice([r for k, r in seed_files() if k == "case"])
    data = _load((ws_src / rel).read_text())
    paths = [p for p in _paths(data) if p]
    path = rng.choice(paths)
    if rng.random() < 0.2:
        path = (*path[:-1], DEFINITELY_UNKNOWN_KEY)
    value = rng.choice([*NASTY_TEXT, "", "1", "-20", "ss-40m", "[pinned, pinned]"])
    key = _key_text(path)
    if rng.random() < 0.1:
        key = rng.choice(["", "=", "a..b", "[0]", "x" * 300, "vehicles[99999999999999999999]"])
    inp = Input(ident, "set", f"{rel}: --set {key}={value[:40]}")
    inp.must_fail = key.endswith(DEFINITELY_UNKNOWN_KEY)
    inp.commands = [(["run", rel, "--no-output", "--set", f"{key}={value}"], "use")]
    return inp


LONG = "n" * 300


def _cli_input(rng: random.Random, ident: str) -> Input:
    """Command-line options with bad values; each must be a usage error or a clean error."""
    case = CASE_FOR_USE
    study = "cases/studies/small-study.yaml"
    options = [
        (["run", case, "--coupling", ""], True),
        (["run", case, "--coupling", "nope"], True),
        (["run", case, "-o", "no/such/dir/out.h5"], False),
        (["run", case, "-o", "a\x00b.h5"], True),
        (["run", case, "-o", f"{LONG}.h5"], True),
        (["run", case, "-o", "/"], True),
        (["run", case, "-o", "cases"], True),
        (["run", "a\x00b.yaml"], True),
        (["run", f"{LONG}.yaml"], True),
        (["run", "/dev/null"], True),
        (["run", "cases"], True),
        (["validate", "a\x00b.yaml"], True),
        (["validate", f"{LONG}.yaml"], True),
        (["batch", study, "-o", "no/such/dir/out.h5"], True),
        (["batch", study, "-o", "a\x00b.h5"], True),
        (["batch", study, "-o", f"{LONG}.h5"], True),
        (["batch", study, "-o", "x.h5", "-j", "99999999999999999999"], True),
        (["batch", study, "-o", "x.h5", "-j", "0"], True),
        (["batch", study, "-o", "x.h5", "-j", "-3"], True),
        (["batch", study, "-o", "x.h5", "--batch-size", "0"], True),
        (["batch", study, "-o", "x.h5", "--batch-size", "-5"], True),
        (["batch", study, "-o", "x.h5", "--batch-size", "99999999999999999999"], False),
        (["batch", study, "-o", "x.h5", "--scheduler", "dask://a:b:c:1"], True),
        (["batch", study, "-o", "x.h5", "--scheduler", ""], True),
        (["batch", study, "-o", "x.h5", "--scheduler", "nope"], True),
        (["batch", study, "-o", "x.h5", "--scheduler", "dask://"], True),
        (["batch", study, "-o", "x.h5", "--scheduler", "dask://host:99999999"], True),
        (["profile", "cases/roads/iso-class-b.yaml", "--dx", "1e-300"], True),
        (["profile", "cases/roads/iso-class-b.yaml", "--dx", "nan"], True),
        (["profile", "cases/roads/iso-class-b.yaml", "--length", "1e308"], True),
        (["profile", "cases/roads/iso-class-b.yaml", "--seed", "-1"], True),
        (["profile", "cases/roads/iso-class-b.yaml", "--seed", "99999999999999999999999"], False),
        (["profile", "cases/roads/iso-class-b.yaml", "--csv", "no/such/dir/x.csv"], True),
        (["profile", "cases/roads/iso-class-b.yaml", "--csv", "a\x00b.csv"], True),
        (["modes", "a\x00b"], True),
        (["modes", LONG], True),
        (["modes", "ss-25m", "-n", "0"], True),
        (["modes", "ss-25m", "-n", "99999999999"], True),
        (["vehicle", LONG], True),
        (["vehicle", "ss-25m"], True),
        (["plot", "a\x00b.h5", "-o", "x.png"], True),
        (["export", "a\x00b.h5", "--csv", "x.csv"], True),
        (["plot", "cases", "-o", "x.png"], True),
        (["export", f"{LONG}.h5", "--csv", "x.csv"], True),
    ]
    argv, must = rng.choice(options)
    inp = Input(ident, "cli", " ".join(a[:40] for a in argv), must_fail=must)
    inp.commands = [(argv, "use")]
    return inp


def _results_input(rng: random.Random, ident: str, ws: Path) -> Input:
    """A corrupted results file (of a crossing or a study) given to plot, export, --resume."""
    study = rng.random() < 0.5
    src = ws / ("out/seed-study.h5" if study else "out/seed-run.h5")
    data = bytearray(src.read_bytes())
    op = rng.random()
    if op < 0.4:
        cut = rng.randrange(len(data))
        data = data[:cut]
        what = f"truncated at {cut} of {len(src.read_bytes())}"
    elif op < 0.8:
        for _ in range(rng.choice([1, 8, 64])):
            i = rng.randrange(len(data))
            data[i] = rng.randrange(256)
        what = "bytes flipped"
    else:
        data = bytearray(b"not hdf5 at all\n")
        what = "not HDF5"
    rel = f"out/fuzz-{ident}.h5"
    inp = Input(ident, "results", f"{'study' if study else 'run'} results: {what}")
    inp.files = {rel: bytes(data)}
    if study:
        cmd = rng.choice(
            [
                ["plot", rel, "-o", f"out/{ident}.png"],
                ["batch", "cases/studies/small-study.yaml", "-o", rel, "--resume", "-j", "1"],
            ]
        )
    else:
        cmd = rng.choice(
            [
                ["plot", rel, "-o", f"out/{ident}.png"],
                ["export", rel, "--csv", f"out/{ident}.csv"],
                ["export", rel, "--xdmf", f"out/{ident}.xdmf"],
            ]
        )
    inp.commands = [(cmd, "use")]
    return inp


#: Shares of the input kinds (files by seed, the rest by kind).
SHARES = {"file": 0.72, "set": 0.12, "cli": 0.08, "results": 0.08}


def generate(n: int, seed: int, ws: Path) -> list[Input]:
    """``n`` fuzz inputs from ``seed`` (the same seed, the same inputs)."""
    rng = random.Random(seed)
    seeds = seed_files()
    out = []
    for i in range(n):
        ident = f"{seed}-{i}"
        r = rng.random()
        if r < SHARES["file"]:
            kind, rel = seeds[i % len(seeds)] if i < len(seeds) else rng.choice(seeds)
            out.append(_file_input(rng, ident, kind, rel, ws))
        elif r < SHARES["file"] + SHARES["set"]:
            out.append(_set_input(rng, ident, ws))
        elif r < 1 - SHARES["results"]:
            out.append(_cli_input(rng, ident))
        else:
            out.append(_results_input(rng, ident, ws))
    return out


# ------------------------------------------------------------------------ the worker


def _worker_main() -> None:  # pragma: no cover - runs in a subprocess
    sys.path.insert(0, str(REPO))
    import warnings

    from vbi.cli import main

    warnings.simplefilter("default")

    class Timeout(BaseException):
        pass

    def alarm(signum, frame):
        raise Timeout

    signal.signal(signal.SIGALRM, alarm)
    for line in sys.stdin:
        req = json.loads(line)
        os.chdir(req["cwd"])
        out, err = io.StringIO(), io.StringIO()
        rc: Any = None
        exc = None
        start = time.perf_counter()
        signal.alarm(int(req["timeout"]))
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    rc = main(req["argv"])
                except SystemExit as e:
                    rc = e.code if isinstance(e.code, int) else 2
        except Timeout:
            exc = "Timeout"
        except MemoryError:
            exc = "MemoryError"
        except BaseException:
            exc = traceback.format_exc(limit=-6)
        finally:
            signal.alarm(0)
        reply = {
            "rc": rc,
            "stdout": out.getvalue()[-4000:],
            "stderr": err.getvalue()[-8000:],
            "exc": exc,
            "seconds": time.perf_counter() - start,
        }
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()
        if exc == "Timeout":  # interrupted anywhere (an import, say): start afresh
            return


def _limit_memory() -> None:  # pragma: no cover - in the child
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


class Worker:
    """A subprocess that runs ``vbi`` commands in-process; restarted when it dies or hangs."""

    def __init__(self):
        self.proc: subprocess.Popen | None = None

    def _start(self) -> None:
        env = dict(os.environ, PYTHONPATH=str(REPO), OPENBLAS_NUM_THREADS="1")
        env.update(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", VBI_FUZZ_WORKER="1")
        self.proc = subprocess.Popen(
            [sys.executable, "-c", "import fuzzlib; fuzzlib._worker_main()"],
            cwd=str(HERE),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env={**env, "PYTHONPATH": f"{HERE}{os.pathsep}{REPO}"},
            preexec_fn=_limit_memory,
        )

    def call(self, argv: list[str], cwd: Path, timeout: float) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        assert self.proc is not None and self.proc.stdin and self.proc.stdout
        req = {"argv": argv, "cwd": str(cwd), "timeout": max(1, int(timeout))}
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout + 15)
        if not ready:
            self.kill()
            return {"rc": None, "stdout": "", "stderr": "", "exc": "Timeout", "seconds": timeout}
        line = self.proc.stdout.readline()
        if not line:
            code = self.proc.wait()
            self.proc = None
            return {"rc": code, "stdout": "", "stderr": "", "exc": "died", "seconds": 0.0}
        return json.loads(line)

    def kill(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.proc = None


# ------------------------------------------------------------------------ classification

#: stderr lines that are not errors but are expected (batch progress).
INFO_PREFIXES = ("warning: ",)
INFO_SUBSTRINGS = (" runs to compute (",)


def noise(stderr: str) -> list[str]:
    """Lines of an error output that are not one clean error line each."""
    bad = []
    for line in stderr.splitlines():
        if not line.strip():
            continue
        if len(line) > MAX_LINE:
            bad.append(f"line of {len(line)} characters")
        elif "<unicode string>" in line or "RuntimeWarning" in line or "Warning:" in line:
            bad.append(line[:200])
        elif not line.startswith("error: ") and not line.startswith(INFO_PREFIXES):
            if not any(s in line for s in INFO_SUBSTRINGS):
                bad.append(line[:200])
    return bad


def _one(reply: dict, usage_ok: bool = True) -> str:
    """The outcome of one command."""
    exc = reply["exc"]
    if exc == "Timeout":
        return "hang"
    if exc == "MemoryError" or exc == "died":
        return "memory"
    if exc is not None or "Traceback (most recent call last)" in reply["stderr"]:
        return "traceback"
    rc = reply["rc"]
    if rc == 0:
        return "accepted"
    if rc == 2 and usage_ok:
        return "clean"
    if rc == 1:
        errors = [ln for ln in reply["stderr"].splitlines() if ln.startswith("error: ")]
        if not errors and "failed runs:" in reply["stdout"]:
            return "run-failed"
        if noise(reply["stderr"]) or not errors:
            return "noisy"
        return "clean"
    return f"exit-{rc}"


MARCH_FAILURES = ("the march diverged", "did not converge")

#: Failures of ``vbi profile`` that depend on its range, which a profile file alone does not
#: fix (a measured file shorter than the 100 m shown by default is valid for a short bridge).
RANGE_DEPENDENT = ("but the road needs",)


@dataclass
class Outcome:
    """What vbi did with one input: the overall class and each command's reply."""

    inp: Input
    outcome: str
    replies: list[tuple[list[str], dict]]

    def describe(self) -> str:
        lines = [f"[{self.outcome}] {self.inp.kind} {self.inp.ident}: {self.inp.mutation}"]
        for argv, r in self.replies:
            tail = (r["exc"] or r["stderr"]).strip().splitlines()[-3:]
            lines.append(
                f"  vbi {' '.join(a[:60] for a in argv)} -> {r['rc']}: " + " | ".join(tail)[:600]
            )
        return "\n".join(lines)


def classify(inp: Input, replies: list[tuple[list[str], dict, str]]) -> str:
    """The outcome of an input from its commands' replies (worst first)."""
    per = [(_one(r), role, r) for _, r, role in replies]
    for bad in ("traceback", "hang", "memory", "noisy"):
        if any(o == bad for o, _, _ in per):
            return bad
    if any(o.startswith("exit-") for o, _, _ in per):
        return "traceback"
    validated = [o for o, role, _ in per if role == "validate"]
    used = [(o, r) for o, role, r in per if role == "use"]
    if validated and validated[0] == "accepted":
        for o, r in used:
            if o in ("clean", "run-failed"):
                text = r["stderr"] + r["stdout"]
                if inp.kind in ("road", "csv") and any(m in text for m in RANGE_DEPENDENT):
                    continue
                if any(m in text for m in MARCH_FAILURES):
                    return "run-diverged"
                return "validate-ok-run-failed"
    if inp.must_fail and all(o == "accepted" for o, _, _ in per):
        return "wrongly-accepted"
    if validated and validated[0] == "clean" and any(o == "accepted" for o, _ in used):
        return "validate-failed-run-ok"
    if all(o == "accepted" for o, _, _ in per):
        return "accepted"
    return "clean"


BAD_OUTCOMES = (
    "traceback",
    "hang",
    "memory",
    "noisy",
    "wrongly-accepted",
    "validate-ok-run-failed",
    "validate-failed-run-ok",
)


def setup_workspace(root: Path, worker: Worker) -> Path:
    """The workspace with the two seed results files made (one crossing, one small study)."""
    ws = make_workspace(root)
    (ws / "out").mkdir(exist_ok=True)
    r = worker.call(["run", CASE_FOR_USE, "-o", "out/seed-run.h5"], ws, 120)
    assert r["rc"] == 0, r
    r = worker.call(
        ["batch", "cases/studies/small-study.yaml", "-o", "out/seed-study.h5", "-j", "1"], ws, 240
    )
    assert r["rc"] == 0, r
    return ws


def run_inputs(
    inputs: list[Input],
    ws: Path,
    worker: Worker,
    timeout: float = 30.0,
    march: int | None = None,
) -> list[Outcome]:
    """Run every input's commands on ``worker``. ``march`` caps how many "use" commands of
    inputs that ``vbi validate`` accepted are run (they march a whole crossing or study);
    None runs them all."""
    outcomes = []
    marched = 0
    for inp in inputs:
        for rel, data in inp.files.items():
            p = ws / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
        replies: list[tuple[list[str], dict, str]] = []
        accepted = None
        for argv, role in inp.commands:
            if role == "use" and accepted is True and inp.kind not in ("set", "cli", "results"):
                if march is not None and marched >= march:
                    continue
                marched += 1
            r = worker.call(argv, ws, timeout)
            replies.append((argv, r, role))
            if role == "validate":
                accepted = r["rc"] == 0 and r["exc"] is None
        outcome = classify(inp, replies)
        outcomes.append(Outcome(inp, outcome, [(a, r) for a, r, _ in replies]))
        for rel in inp.files:
            with contextlib.suppress(OSError):
                (ws / rel).unlink()
    return outcomes


def run_parallel(
    inputs: list[Input], ws: Path, workers: int = 2, timeout: float = 30.0, march: int | None = None
) -> list[Outcome]:
    """:func:`run_inputs` split over ``workers`` threads, each with its own worker process."""
    from concurrent.futures import ThreadPoolExecutor

    chunks = [inputs[i::workers] for i in range(workers)]
    caps = [
        None if march is None else march // workers + (i < march % workers) for i in range(workers)
    ]
    pool = [Worker() for _ in range(workers)]
    try:
        with ThreadPoolExecutor(workers) as ex:
            parts = list(
                ex.map(
                    lambda k: run_inputs(chunks[k], ws, pool[k], timeout, caps[k]), range(workers)
                )
            )
    finally:
        for w in pool:
            w.kill()
    return [o for part in parts for o in part]
