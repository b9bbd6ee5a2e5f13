"""Input limits (vbi.limits): inputs that would hang or explode are refused, fast, in one line.

Each exploding input runs ``vbi validate`` (or ``vbi run``) in a subprocess under a 2 GiB
address-space limit and a timeout: a regression fails (MemoryError, traceback or timeout)
instead of hanging or swapping the test machine. The boundaries of the count-based limits are
checked in-process by lowering a limit through its environment variable around a size that is
counted independently (the example study's 6 x 3 x 2 x 20 runs).
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from vbi.errors import InputError
from vbi.limits import LIMITS, limit, read_input_bytes

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"
ADDRESS_SPACE = 2 * 2**30
TIMEOUT = 60

CASE = """name: x
bridge: ss-25m
vehicles:
  - model: 2-axle-rigid
    speed: 20.0
    start: {start}
{more}road: {road}
solver: {{coupling: lagrange{dt}}}
"""


def _cap_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def vbi(*args: str, cwd: Path, env: dict | None = None) -> tuple[int, list[str]]:
    """Exit status and stderr lines of ``python -m vbi ARGS`` (capped memory, timeout)."""
    full_env = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    proc = subprocess.run(
        [sys.executable, "-m", "vbi", *args],
        cwd=cwd,
        env=full_env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        preexec_fn=_cap_memory,
    )
    return proc.returncode, proc.stderr.splitlines()


def refused(*args: str, cwd: Path, env: dict | None = None) -> str:
    """The one error line of a refused input."""
    code, err = vbi(*args, cwd=cwd, env=env)
    assert code == 1, err[-5:]
    assert len(err) == 1, err[-5:]
    assert "Traceback" not in err[0]
    return err[0]


def billion_laughs() -> str:
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi", strict=True):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def case(tmp_path: Path, name: str, *, start=-10, more="", road="{profile: smooth}", dt="") -> str:
    (tmp_path / name).write_text(CASE.format(start=start, more=more, road=road, dt=dt))
    return name


def study(tmp_path: Path, old: str, new: str) -> str:
    text = (CASES / "studies" / "daf-speed-5-axle.yaml").read_text()
    assert old in text
    (tmp_path / "s.yaml").write_text(text.replace(old, new))
    return "s.yaml"


# --------------------------------------------------------------------------- files and YAML


def test_a_billion_laughs_is_refused_before_expansion(tmp_path):
    (tmp_path / "bomb.yaml").write_text(billion_laughs())
    line = refused("validate", "bomb.yaml", cwd=tmp_path)
    assert line.startswith("error: bomb.yaml: YAML with aliases expanded has more than 200000")
    assert "VBI_MAX_YAML_NODES" in line


def test_a_billion_laughs_through_set_is_refused(tmp_path):
    value = "{" + billion_laughs().strip().replace("\n", ", ") + "}"
    line = refused(
        "run",
        str(CASES / "2-axle-truck-ss-25m.yaml"),
        "--set",
        f"road.envelope={value}",
        cwd=tmp_path,
    )
    assert "<command line>" in line and "VBI_MAX_YAML_NODES" in line


def test_many_aliases_are_refused_at_their_line(tmp_path):
    text = "a: &a 1\nb: [" + ", ".join(["*a"] * 1001) + "]\n"
    (tmp_path / "a.yaml").write_text(text)
    line = refused("validate", "a.yaml", cwd=tmp_path)
    assert "YAML aliases: 1001 aliases, over the limit of 1000 aliases" in line
    assert "VBI_MAX_YAML_ALIASES" in line and line.endswith("(line 2)")


def test_deep_nesting_is_refused_and_the_limit_can_be_raised(tmp_path):
    (tmp_path / "deep.yaml").write_text("x: " + "[" * 250 + "]" * 250 + "\n")
    line = refused("validate", "deep.yaml", cwd=tmp_path)
    assert "YAML nesting of 65 levels, over the limit of 64 levels" in line
    assert "VBI_MAX_YAML_DEPTH" in line
    # raised past what the parser's recursion takes: still one line, no RecursionError
    line = refused("validate", "deep.yaml", cwd=tmp_path, env={"VBI_MAX_YAML_DEPTH": "300"})
    assert "nested too deeply for the parser" in line and "RecursionError" not in line
    # raised, a 70-deep file passes the limit and is refused for what it is, not its depth
    (tmp_path / "d70.yaml").write_text("x: " + "[" * 70 + "]" * 70 + "\n")
    line = refused("validate", "d70.yaml", cwd=tmp_path, env={"VBI_MAX_YAML_DEPTH": "100"})
    assert "nest" not in line and "Recursion" not in line


@pytest.mark.parametrize("where", ["case", "road file"])
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path, where):
    os.mkfifo(tmp_path / "pipe")
    if where == "case":
        line = refused("validate", "pipe", cwd=tmp_path)
        assert line == "error: pipe: not a regular file (a FIFO, device or socket); expected a file"
    else:
        name = case(tmp_path, "c.yaml", road="{profile: file, path: pipe}")
        line = refused("validate", name, cwd=tmp_path)
        assert "c.yaml: road: " in line and "pipe: not a regular file" in line


def test_a_device_is_refused_without_reading_it(tmp_path):
    line = refused("validate", "/dev/zero", cwd=tmp_path)
    assert (
        line == "error: /dev/zero: not a regular file (a FIFO, device or socket); expected a file"
    )


def test_a_mode_file_that_is_a_device_is_refused_at_its_key(tmp_path):
    (tmp_path / "b.yaml").write_text(
        "kind: modal\nfile: /dev/zero\nfrequencies_hz: [4.6]\ndamping: {ratio: 0.02}\n"
    )
    line = refused("validate", "--as", "bridge", "b.yaml", cwd=tmp_path)
    assert "file: not a regular file" in line


def test_an_oversized_file_is_refused_before_it_is_read(tmp_path, monkeypatch):
    path = tmp_path / "big.yaml"
    path.write_text("a: 1\n" * 100)
    monkeypatch.setenv("VBI_MAX_INPUT_BYTES", "499")
    with pytest.raises(InputError, match=r"file of 500 bytes, over the limit of 499 bytes"):
        read_input_bytes(path)
    monkeypatch.setenv("VBI_MAX_INPUT_BYTES", "500")
    assert read_input_bytes(path) == path.read_bytes()


def test_limits_read_sizes_with_suffixes_and_refuse_nonsense(monkeypatch):
    monkeypatch.setenv("VBI_MAX_HISTORY_BYTES", "16GiB")
    assert limit("history_bytes") == 16 * 2**30
    monkeypatch.setenv("VBI_MAX_HISTORY_BYTES", "2e9")
    assert limit("history_bytes") == 2 * 10**9
    monkeypatch.delenv("VBI_MAX_HISTORY_BYTES")
    assert limit("history_bytes") == LIMITS["history_bytes"].default
    monkeypatch.setenv("VBI_MAX_STUDY_RUNS", "lots")
    with pytest.raises(InputError, match=r"^VBI_MAX_STUDY_RUNS: expected a positive whole"):
        limit("study_runs")


# --------------------------------------------------------------------------- sizes


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        (
            "{from: 10.0, to: 35.0, step: 5.0}",
            "{from: 10.0, to: 35.0, num: 1000000000}",
            "sweep.vehicles[0].speed",
        ),
        ("{from: 10.0, to: 35.0, step: 5.0}", "{from: 0, to: 1.0e300, step: 1.0e-300}", "sweep"),
        ("repeats: 20", "repeats: 1000000000000", "repeats"),
        (
            "repeats: 20",
            "random:\n  draws: 1000000000000\n  keys:\n"
            "    vehicles[0].start: {distribution: uniform, low: -20, high: -10}",
            "random.draws",
        ),
    ],
)
def test_a_study_of_too_many_runs_is_refused_from_its_counts(tmp_path, old, new, key):
    line = refused("validate", study(tmp_path, old, new), cwd=tmp_path)
    assert f"s.yaml: {key}" in line
    assert "over the limit of 1e+06 runs (set VBI_MAX_STUDY_RUNS to raise it)" in line


def test_the_study_run_limit_sits_at_the_counted_runs(tmp_path, monkeypatch):
    from vbi.batch.study import load_study

    name = study(tmp_path, "seed: 2026", "seed: 2026")  # 6 speeds x 3 bridges x 2 classes x 20
    monkeypatch.setenv("VBI_MAX_STUDY_RUNS", "720")
    assert load_study(str(tmp_path / name)).n_runs == 720
    monkeypatch.setenv("VBI_MAX_STUDY_RUNS", "719")
    with pytest.raises(InputError, match=r"repeats: the study asks for 720 runs, over the limit"):
        load_study(str(tmp_path / name))


def test_a_tiny_time_step_is_refused_before_the_road_is_built(tmp_path):
    line = refused("validate", case(tmp_path, "c.yaml", dt=", dt: 1.0e-9"), cwd=tmp_path)
    assert "c.yaml: solver.dt: 2.025e+09 steps of 1e-09 s" in line
    assert "over the limit of 4 GiB (set VBI_MAX_HISTORY_BYTES to raise it)" in line


def test_a_crawling_second_vehicle_is_refused(tmp_path):
    more = "  - model: 2-axle-rigid\n    speed: 2.0e-5\n    start: -30\n"
    line = refused("validate", case(tmp_path, "c.yaml", more=more), cwd=tmp_path)
    assert "solver.dt" in line and "VBI_MAX_HISTORY_BYTES" in line and "faster vehicle" in line


@pytest.mark.parametrize(
    ("start", "dx"), [(-1.0e6, ""), (-10, ", dx: 1.0e-6")], ids=["far start", "tiny dx"]
)
def test_an_iso_road_of_too_many_samples_is_refused_before_it_is_generated(tmp_path, start, dx):
    road = "{profile: iso8608, class: A" + dx + "}"
    line = refused("validate", case(tmp_path, "c.yaml", start=start, road=road), cwd=tmp_path)
    assert "c.yaml: road: cannot build the road: iso8608 profile: dx:" in line
    assert "over the limit of 2e+07 samples (set VBI_MAX_ROAD_SAMPLES to raise it)" in line


def test_the_history_limit_sits_at_the_counted_size(monkeypatch):
    """What a streaming run holds (issue 17): per step the vehicles' DOFs (3 each), the kept
    sensor outputs and 3 per wheel, per output step 2 per bridge DOF, and the march's window
    of (CHUNK + 1) steps of 3 per DOF, x 8 bytes; the refusal comes within one step of it."""
    from vbi.case import load_case
    from vbi.coupling.stream import CHUNK
    from vbi.prepare import history_bytes, plan
    from vbi.quantities import QUANTITIES

    p = plan(load_case(str(CASES / "2-axle-truck-ss-25m.yaml")))
    nb = p.bridge.ndof
    n_dof = nb + sum(m.M.shape[0] for m in p.vehicles)
    n_wheels = sum(len(m.wheel_offset) for m in p.vehicles)
    every = p.case.output.every
    kw = {"n_bridge_dof": nb, "every": every, "window": CHUNK}
    size = history_bytes(len(p.t) - 1, n_dof, len(p.sensors), n_wheels, **kw)
    kept = sum(1 + (q.static is not None) for q in QUANTITIES)  # each output and its static
    per_step = 8 * (3 * (n_dof - nb) + kept * len(p.sensors) + 3 * n_wheels)
    out = -(-len(p.t) // every)
    assert size == per_step * len(p.t) + 8 * (2 * nb * out + (CHUNK + 1) * 3 * n_dof)
    whole = history_bytes(len(p.t) - 1, n_dof, len(p.sensors), n_wheels)  # a method that
    assert whole == 8 * len(p.t) * (3 * n_dof + kept * len(p.sensors) + 3 * n_wheels)  # holds all
    monkeypatch.setenv("VBI_MAX_HISTORY_BYTES", str(int(size + per_step)))
    plan(load_case(str(CASES / "2-axle-truck-ss-25m.yaml")))
    monkeypatch.setenv("VBI_MAX_HISTORY_BYTES", str(int(size - 2 * per_step)))
    with pytest.raises(InputError, match=r"solver\.dt: .* over the limit of"):
        plan(load_case(str(CASES / "2-axle-truck-ss-25m.yaml")))


@pytest.mark.parametrize(
    ("args", "key"), [(["--dx", "1e-6"], "--dx"), (["--length", "1e9"], "--length")]
)
def test_a_profile_command_of_too_many_samples_is_refused(tmp_path, args, key):
    line = refused("profile", str(CASES / "roads" / "iso-class-b.yaml"), *args, cwd=tmp_path)
    assert line.startswith(f"error: {key}: a profile over [0, ")
    assert "VBI_MAX_ROAD_SAMPLES" in line
