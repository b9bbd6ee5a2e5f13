"""Hardened input (issue 18, input half): what used to be a traceback, noise or a wrong
acceptance is one error line at the key path, and ``vbi validate`` finds what ``vbi run`` and
``vbi batch`` would fail on. Each test is a bug the issue lists or the fuzzer
(``tests/fuzz``) found; all run in-process through :func:`vbi.cli.main` without marching.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from vbi.cli import main
from vbi.config import parse_yaml
from vbi.errors import MAX_LINE, InputError, Problem, excerpt
from vbi.limits import path_problem

ROOT = Path(__file__).resolve().parent.parent
CASE = "2-axle-truck-ss-25m.yaml"


@pytest.fixture
def cases(tmp_path, monkeypatch):
    """A scratch copy of cases/ as the working directory."""
    shutil.copytree(ROOT / "cases", tmp_path / "cases")
    monkeypatch.chdir(tmp_path / "cases")
    return tmp_path / "cases"


def cli(capsys, *argv: str) -> tuple[int, list[str]]:
    """Exit status and stderr lines of ``vbi ARGV`` run in-process."""
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err.splitlines()


def one_error(capsys, *argv: str) -> str:
    """The one error line of a refused command (exit 1, nothing else on stderr)."""
    code, err = cli(capsys, *argv)
    assert code == 1, err
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert len(err[0]) <= MAX_LINE
    return err[0]


def run_set(capsys, *sets: str) -> str:
    argv = ["run", CASE, "--no-output"]
    for s in sets:
        argv += ["--set", s]
    return one_error(capsys, *argv)


# ----------------------------------------------------------------- tracebacks that were


def test_unhashable_support_and_kind(cases, capsys):
    err = run_set(capsys, "bridge.supports=[[pinned], pinned]")
    assert "bridge.supports[0]: must be pinned, fixed, free or a mapping" in err
    err = run_set(capsys, "vehicles[0].model={kind: [rigid]}")
    assert "vehicles[0].model.kind: unknown vehicle kind ['rigid']" in err


@pytest.mark.parametrize(
    "setting",
    [
        "bridge={name}",
        "vehicles[0].model={name}",
        "road={{profile: file, path: {name}}}",
        "road={{components: [{{profile: file, path: {name}}}]}}",
    ],
)
def test_reference_name_over_the_file_system_limit(cases, capsys, setting):
    err = run_set(capsys, setting.format(name="a" * 300))
    assert "over the file system's limit of 255" in err
    assert "a" * 100 not in err  # quoted as a short excerpt


def test_study_base_name_too_long(cases, capsys):
    (cases / "s.yaml").write_text(f"name: s\nbase: {'b' * 300}.yaml\nsweep: {{x: [1]}}\n")
    err = one_error(capsys, "validate", "s.yaml")
    assert err.startswith("error: s.yaml: base: not a case file name: a file name of 305 bytes")


def test_nul_in_names_and_paths(cases, capsys):
    assert path_problem("a\x00b") == "a path with a NUL character"
    err = run_set(capsys, 'bridge="ss\\0x"')
    assert err == "error: <command line>: a string with a NUL character"
    err = one_error(capsys, "run", CASE, "-o", "out\x00.h5")
    assert "cannot write the results file: a path with a NUL character" in err
    err = one_error(capsys, "validate", "a\x00b.yaml")
    assert "cannot read file: a path with a NUL character" in err


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("bridge.section.E", "1e300", "bridge.section: E I = 1.39e+300 N m^2"),
        ("bridge.section.E", "5e-324", "give a first frequency of 0 Hz"),
        ("bridge.section.I", "1e300", "E I = inf N m^2"),
        ("bridge.section.mass_per_length", "1e-300", "give a first frequency of inf Hz"),
        ("gravity", "1e308", "gravity: must be in (0, 1e+10] m/s^2, got 1e+308"),
        ("bridge.supports", "[{vertical: 1e-6}, {vertical: 1e-6}]", "the supports do not hold"),
    ],
)
def test_numbers_beyond_the_models(cases, capsys, key, value, expected):
    """Overflowing, denormal or near-singular values: refused before the march, one line,
    no numpy RuntimeWarning around it; ``vbi validate`` refuses them too."""
    assert expected in run_set(capsys, f"{key}={value}")


QUARTER_CAR = (
    "vehicles[0].model={{name: x, kind: quarter-car, dimensions: 2, tractor: {{mass: {m}, "
    "axles: [{{x: 0, unsprung_mass: 700, suspension: {{k: {k}, c: 1e4}}, "
    "tyre: {{k: 1.75e6, c: 3e3}}}}]}}}}"
)


@pytest.mark.parametrize(
    ("m", "k", "expected"),
    [
        (4500, 1.7976931348623157e308, "its masses, stiffnesses or dampings give"),
        (1e-300, 4e5, "its masses, stiffnesses or dampings give"),
    ],
)
def test_vehicle_values_beyond_double_precision(cases, capsys, m, k, expected):
    """(Found by the fuzzer: ``LinAlgError`` at validate, or at run after validate passed.)"""
    err = run_set(capsys, QUARTER_CAR.format(m=m, k=k))
    assert f"vehicles[0].model: vehicle 'x': {expected}" in err


def test_trailer_mass_of_1e21(cases, capsys):
    """(Found by the fuzzer: validate passed, the run's time step rule raised ``LinAlgError``.)"""
    from vbi.config import dump_yaml

    data = parse_yaml((ROOT / "vbi/vehicle/library/4-axle-articulated.yaml").read_text()).data
    data["trailer"]["mass"] = 2**70
    (cases / "heavy.yaml").write_text(dump_yaml(data))
    err = one_error(capsys, "validate", "heavy.yaml")
    assert "its mass matrix is not positive definite in double precision" in err
    assert run_set(capsys, "vehicles[0].model=heavy.yaml").endswith(err[len("error: heavy.yaml") :])


def test_span_of_1e308(cases, capsys):
    """(Found by the fuzzer: ``OverflowError`` in the section check.)"""
    assert "over a 1e+308 m span" in run_set(
        capsys,
        "bridge={spans: [1e308], supports: "
        "[pinned, pinned], section: {E: 3.5e10, I: 1.39, "
        "mass_per_length: 18358}}",
    )


def test_bridge_section_checked_by_validate(cases, capsys):
    bridge = (ROOT / "bridges" / "ss-25m.yaml").read_text().replace("E: 3.5e10", "E: 1e-300")
    (cases / "b.yaml").write_text(bridge)
    assert "section: E I = 1.39e-300 N m^2" in one_error(capsys, "validate", "b.yaml")


def test_free_vibration_and_start_of_1e308(cases, capsys):
    assert "solver.dt: inf steps" in run_set(capsys, "solver.free_vibration=1e308")
    assert "vehicles[0].start:" in run_set(capsys, "vehicles[0].start=1e308")


def test_csv_x_up_to_1e300(cases, capsys):
    lines = (cases / "roads" / "measured-two-track.csv").read_text().splitlines(keepends=True)
    rows = [i for i, ln in enumerate(lines) if ln[:1].isdigit()]
    cells = lines[rows[-1]].split(",")
    lines[rows[-1]] = ",".join(["1e300", *cells[1:]])
    (cases / "roads" / "far.csv").write_text("".join(lines))
    (cases / "roads" / "far.yaml").write_text("profile: file\npath: far.csv\n")
    err = one_error(capsys, "validate", "roads/far.yaml")
    assert f"far.csv: 1e+300 m in column 'x': x beyond ±1e+07 m (line {rows[-1] + 1})" in err
    assert one_error(capsys, "profile", "roads/far.yaml") == err


def test_iso_band_refused_by_validate(cases, capsys):
    """A band whose lowest frequency needs 5e8 samples, whatever the range: ``vbi validate``
    refuses the profile file as ``vbi profile`` and a run do."""
    (cases / "band.yaml").write_text("profile: iso8608\nclass: C\nband: [1.0e-6, 10]\n")
    err = one_error(capsys, "validate", "band.yaml")
    assert err.startswith("error: band.yaml: dx: ") and "5e+08 samples, over the limit" in err
    short = "".join((cases / "roads" / "measured-two-track.csv").read_text().splitlines(True)[:40])
    (cases / "roads" / "short.csv").write_text(short)
    (cases / "roads" / "short.yaml").write_text("profile: file\npath: short.csv\n")
    code, _ = cli(capsys, "validate", "roads/short.yaml")
    assert code == 0  # shorter than the nominal 100 m, but valid for a short bridge


# ----------------------------------------------------------------- YAML values


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a: !foo 3", "a: unknown YAML tag '!foo'; vbi files use no tags (line 1)"),
        ("a: !foo {b: 1}", "a: unknown YAML tag '!foo'"),
        ("a: [!vbi x]", "a[0]: unknown YAML tag '!vbi'"),
        ("a: !!set {x, y}", "a: a set is not a value vbi reads"),
        ("a: !!binary aGk=", "a: binary data is not a value vbi reads"),
        ("a: !!int x", "YAML value cannot be read: invalid literal for int()"),
        ("a: !!omap 3", "YAML value cannot be read"),
        ('a: "x\\0y"', "a: a string with a NUL character"),
        ("a: \x00", "YAML syntax error: unacceptable character '\\x00'"),
        ("&a [*a]", "[0]: a YAML alias that contains itself"),
        ("{[1]: 2}", "a mapping or a list as a key"),
    ],
)
def test_yaml_values_vbi_does_not_read(text, expected):
    with pytest.raises(InputError) as exc:
        parse_yaml(text, "f.yaml")
    assert expected in str(exc.value)
    assert "<unicode string>" not in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("text", "character", "line"),
    [("a: é\x07", "'\\x07'", 1), ("a: González\nb: \x85ok\nc: \ufffe", "'\\ufffe'", 3)],
)
def test_characters_yaml_does_not_allow_beside_non_ascii_text(text, character, line):
    """A file beyond ASCII is checked by vbi's reader (vbi.config.documents._Reader)."""
    with pytest.raises(InputError) as exc:
        parse_yaml(text, "f.yaml")
    assert f"unacceptable character {character} (special characters are not allowed)" in str(
        exc.value
    )
    assert f"(line {line})" in str(exc.value)


def test_vbi_reader_refuses_exactly_what_ruamel_refuses():
    """The refused set, written directly, matches the complement of what ruamel allows at
    every code point."""
    import sys

    from ruamel.yaml.reader import Reader

    from vbi.config.documents import _Reader

    every = "".join(chr(c) for c in range(sys.maxunicode + 1))
    theirs = [m.start() for m in Reader.NON_PRINTABLE.finditer(every)]
    assert [m.start() for m in _Reader.NON_PRINTABLE.finditer(every)] == theirs
    assert len(theirs) == 32 - 3 + 33 - 1 + 2048 + 2


def test_yaml_values_kept():
    doc = parse_yaml("a: 2026-01-01\nb: !!str 3\nc: !!omap [{x: 1}]\n", "f.yaml")
    assert doc.data == {"a": "2026-01-01", "b": "3", "c": {"x": 1}}


def test_unknown_tag_in_a_case(cases, capsys):
    text = (cases / CASE).read_text().replace("speed: 22.2", "speed: !kmh 80")
    (cases / "tagged.yaml").write_text(text)
    assert "vehicles[0].speed: unknown YAML tag '!kmh'" in one_error(
        capsys, "validate", "tagged.yaml"
    )


# ----------------------------------------------------------------- wrongly accepted


def test_bridge_file_where_a_vehicle_is_expected(cases, capsys):
    err = run_set(capsys, f"vehicles[0].model={ROOT / 'bridges' / 'ss-25m.yaml'}")
    assert "ss-25m.yaml is a bridge file, expected a vehicle" in err


def test_empty_coupling_and_sensors(cases, capsys):
    code, err = cli(capsys, "run", CASE, "--no-output", "--coupling", "")
    assert code == 2 and len(err) == 1 and "unknown coupling ''" in err[0]  # a usage error
    assert "output.sensors: expected at least 1 item, got 0" in run_set(capsys, "output.sensors=[]")


def test_batch_options(cases, capsys):
    shutil.copy(ROOT / "tests" / "fuzz" / "seeds" / "small-study.yaml", cases / "studies")
    study = "studies/small-study.yaml"
    for option in (["-j", "0"], ["-j", "99999999999999999999"], ["--batch-size", "0"]):
        code, err = cli(capsys, "batch", study, "-o", "x.h5", *option)
        assert code == 2 and err[-1].startswith("vbi batch: error: argument"), err
    code, err = cli(capsys, "batch", study, "-o", "x.h5", "--batch-size", "-5")
    assert code == 2
    traffic = str(ROOT / "cases" / "traffic" / "two-lane-highway.yaml")
    for option in (["-j", "0"], ["--batch-size", "0"]):  # vbi traffic shares the engine's options
        code, err = cli(capsys, "traffic", traffic, "--bridge", "ss-25m", "-o", "t.h5", *option)
        assert code == 2 and err[-1].startswith("vbi traffic: error: argument"), err
    err = one_error(capsys, "batch", study, "-o", "no/such/dir/out.h5")
    assert "folder 'no/such/dir' does not exist" in err
    code, err = cli(capsys, "batch", study, "-o", "x.h5", "--scheduler", "dask://a:b:c:1")
    assert code == 2 and len(err) == 1, err  # a usage error
    assert err[0].startswith("error: --scheduler: 'a:b:c' is not a host name or IP address")
    assert not (cases / "x.h5").exists()


def test_run_output_folder_checked_before_the_march(cases, capsys):
    err = one_error(capsys, "run", CASE, "-o", "no/such/dir/out.h5")
    assert "cannot write the results file: folder 'no/such/dir' does not exist" in err


# ----------------------------------------------------------------- studies: validate = batch


STUDY = """name: s
base: ../{case}
random:
  draws: 2
  keys:
    {key}: {dist}
seed: 1
"""


@pytest.mark.parametrize(
    ("key", "dist", "expected"),
    [
        (
            "vehicles[0].start",
            "{distribution: normal, mean: -20, std: 1, low: -100, high: -90}",
            "only 0 of the distribution's probability lies in [low, high] = [-100, -90]",
        ),
        (
            "bridge.section.E",
            "{distribution: lognormal, mean: 3.5e10, std: 1.0e300}",
            "draws would overflow double precision",
        ),
        (
            "vehicles[0].start",
            "{distribution: normal, mean: -20, std: 1.0e308}",
            "mean ± 8 std is beyond double precision",
        ),
        (
            "vehicles[0].start",
            "{distribution: uniform, low: -1.0e308, high: 1.0e308}",
            "'high' - 'low' is beyond double precision",
        ),
    ],
)
def test_distributions_checked_at_validate(cases, capsys, key, dist, expected):
    (cases / "studies" / "s.yaml").write_text(STUDY.format(case=CASE, key=key, dist=dist))
    err = one_error(capsys, "validate", "studies/s.yaml")
    assert f"random.keys.{key}: " in err and expected in err


def test_choice_weights_near_the_float_limit():
    import numpy as np

    from vbi.input.distributions import Choice

    dist = Choice(distribution="choice", values=["A", "B"], weights=[1e308, 1e308])
    draws = {dist.draw(np.random.default_rng(k)) for k in range(40)}
    assert draws == {"A", "B"}
    ordinary = Choice(distribution="choice", values=["A", "B"], weights=[3, 1])
    a = [ordinary.draw(np.random.default_rng(k)) for k in range(40)]
    b = [np.random.default_rng(k).choice(2, p=[0.75, 0.25]) for k in range(40)]
    assert a == [["A", "B"][i] for i in b]  # the draws of ordinary weights are unchanged


# ----------------------------------------------------------------- messages


def test_a_whole_file_is_never_echoed(cases, capsys):
    """(A ``bridge: ../../../../etc/passwd`` printed the whole file.)"""
    (cases / "text.yaml").write_text(" ".join(f"word{i}" for i in range(2000)) + "\n")
    err = run_set(capsys, "bridge=text.yaml")
    assert "expected a mapping of keys, got 'word0" in err and err.endswith("word…")
    assert len(err) < 250


def test_long_values_and_keys_are_excerpts(cases, capsys):
    err = run_set(capsys, f"{'k' * 300}=1")
    assert "unknown key 'kkkk" in err and "k" * 100 not in err
    assert len(err) <= MAX_LINE


def test_problem_is_one_capped_line():
    p = Problem("f.yaml", ("a",), "first\nsecond " + "x" * 1000, line=3)
    text = str(p)
    assert "\n" not in text and text.endswith("… (line 3)")
    assert len("error: " + text) <= MAX_LINE
    assert excerpt("y" * 200) == "'" + "y" * 78 + "…"


# ----------------------------------------------------------------- damaged results files


@pytest.fixture(scope="module")
def results_file(tmp_path_factory):
    import vbi

    out = tmp_path_factory.mktemp("res") / "r.h5"
    case = vbi.load_case(str(ROOT / "cases" / "yang-yau-sprung-mass.yaml"))
    from vbi.io.hdf5 import write_results

    write_results(vbi.simulate(case), out, case=case)
    return out


@pytest.mark.parametrize("damage", ["truncate", "flip"])
def test_damaged_results_file(results_file, tmp_path, capsys, damage):
    data = bytearray(results_file.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 2]
    else:
        for i in range(len(data) // 3, len(data), 97):
            data[i] ^= 0xFF
    bad = tmp_path / "bad.h5"
    bad.write_bytes(bytes(data))
    for argv in (
        ["export", str(bad), "--csv", str(tmp_path / "csv")],
        ["plot", str(bad), "-o", str(tmp_path / "x.png")],
    ):
        code, err = cli(capsys, *argv)
        assert code == 1 and len(err) == 1 and err[0].startswith("error: "), err
