"""The command line's rules: exit 2 for usage errors, 1 for bad files; ``vbi list``; the VTU
folder's permissions; every independent problem of a file in one ``vbi validate`` pass."""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import pytest

from vbi.cli import main

ROOT = Path(__file__).resolve().parent.parent
CASE = str(ROOT / "cases" / "2-axle-truck-ss-25m.yaml")


def _err(capsys) -> list[str]:
    return capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["run", CASE, "--coupling", "lagrang", "--no-output"], "--coupling"),
        (["compare", CASE, "--methods", "lagrange,nope"], "--methods"),
        (["compare", CASE, "--methods", ","], "--methods"),
        (["compare", CASE, "--reference", "nope"], "--reference"),
        (["batch", "no-such-study.yaml", "-o", "x.h5", "--scheduler", "dask:/host"], "--scheduler"),
        (["run", CASE, "--set", "vehicles[0.speed=3", "--no-output"], "--set"),
        (["run", CASE, "--set", "vehicles[0].speed", "--no-output"], "--set"),
        (["run", CASE, "--set", "solver.dt=[1,", "--no-output"], "<command line>"),
    ],
)
def test_usage_errors_exit_2_with_one_line(argv, option, capsys):
    assert main(argv) == 2
    err = _err(capsys)
    assert len(err) == 1 and err[0].startswith(f"error: {option}"), err


@pytest.fixture(scope="module")
def small_results():
    from crossing import make_case

    from vbi.simulate import simulate

    bridge = {
        "spans": [8.0],
        "supports": ["pinned", "pinned"],
        "elements_per_span": 4,
        "section": {"E": 3.5e10, "I": 0.3, "mass_per_length": 12000.0},
    }
    case = make_case(
        bridge=bridge,
        vehicles=[{"model": "quarter-car", "speed": 20.0, "start": -1.0}],
        solver={"dt": 0.005},
        output={"sensors": [{"name": "midspan", "x": 4.0}]},
    )
    return simulate(case)


def test_unknown_figure_is_a_usage_error(small_results, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from vbi.io.hdf5 import write_results

    h5 = write_results(small_results, tmp_path / "r.h5")
    assert main(["plot", str(h5), "--what", "contact", "nonsense"]) == 2
    assert _err(capsys)[0].startswith("error: --what: unknown figure 'nonsense'")
    assert main(["export", str(h5)]) == 2  # nothing asked


def test_argparse_usage_errors_exit_2():
    for argv in (["run"], ["run", CASE, "--no-such-option"], ["list", "trucks"], []):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = exc.code
        assert status == 2, argv


def test_bad_files_and_failed_runs_exit_1(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.yaml"), "--no-output"]) == 1
    assert main(["run", CASE, "--set", "vehicles[0].speed=-3", "--no-output"]) == 1
    assert "vehicles[0].speed" in _err(capsys)[-1]


@pytest.mark.parametrize("what", ["bridges", "vehicles", "cases"])
def test_vbi_list_names_every_library_entry_with_one_line(what, capsys):
    from vbi.config import library_names

    assert main(["list", what]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    kind = {"bridges": "bridge", "vehicles": "vehicle", "cases": "case"}[what]
    names = library_names(kind)
    assert len(lines) == len(names) >= 5
    for line, name in zip(lines, names, strict=True):
        first, _, description = line.partition(" ")
        assert first == name
        assert 10 < len(description.strip()) <= 96, line  # a description, on one short line
    assert main(["list", what, "--json"]) == 0


def test_one_line_cuts_at_a_clause():
    from vbi.commands.list import one_line

    text = "Simply supported 25 m beam bridge, the whole deck as one beam. E = 35 GPa, more."
    assert one_line(text) == "Simply supported 25 m beam bridge, the whole deck as one beam"
    assert one_line(text, 40) == "Simply supported 25 m beam bridge"


def test_vtu_folder_has_the_users_normal_permissions(small_results, tmp_path, capsys):
    from vbi.io.hdf5 import write_results

    h5 = write_results(small_results, tmp_path / "r.h5")
    old = os.umask(0o022)
    try:
        assert main(["export", str(h5), "--vtu", str(tmp_path / "out" / "b.pvd")]) == 0
    finally:
        os.umask(old)
    folder = tmp_path / "out" / "b_vtu"
    assert stat.S_IMODE(folder.stat().st_mode) == 0o755  # as mkdir makes it, not mkdtemp's 0700
    assert stat.S_IMODE((tmp_path / "out").stat().st_mode) == 0o755


def test_validate_reports_a_bad_tyre_and_the_axle_order_together(tmp_path, capsys):
    case = tmp_path / "case.yaml"
    case.write_text(
        """name: two-faults
bridge: ss-25m
vehicles:
  - speed: 20.0
    start: -10.0
    model:
      kind: rigid
      tractor:
        mass: 16200
        pitch_inertia: 60000
        axles:
          - {x: -2.0, unsprung_mass: 700, suspension: {k: 5.0e5}, tyre: {k: 1.75e6}}
          - {x: 3.5, unsprung_mass: 1100, suspension: {k: 1.0e6}, tyre: {k: -1}}
"""
    )
    assert main(["validate", str(case)]) == 1
    err = _err(capsys)
    assert len(err) == 2, err
    assert err[0].endswith(
        "vehicles[0].model.tractor.axles[1].tyre.k: must be > 0 N/m, got -1.0 (line 13)"
    )
    assert "vehicles[0].model.tractor.axles: axles must be listed front to rear" in err[1]


def test_validate_reports_repeats_and_a_missing_base_together(tmp_path, capsys):
    study = tmp_path / "study.yaml"
    study.write_text(
        "name: s\nbase: nothere.yaml\nsweep:\n  vehicles[0].speed: [10, 20]\nrepeats: 0\n"
    )
    assert main(["validate", str(study)]) == 1
    err = _err(capsys)
    assert len(err) == 2, err
    assert "repeats: must be a positive integer, got 0 (line 5)" in err[0]
    assert "base: no case file 'nothere.yaml'" in err[1]


def test_one_distribution_name_in_every_install_hint():
    """``vbi`` on PyPI is another project: every hint installs vbi-sim, the name in
    pyproject.toml (the import package and the command stay vbi)."""
    import tomllib

    from vbi.errors import DISTRIBUTION, install_hint

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["name"] == DISTRIBUTION and project["scripts"] == {"vbi": "vbi.cli:main"}
    assert install_hint("plot") == "pip install 'vbi-sim[plot]'"
    texts = [p.read_text() for p in (ROOT / "vbi").rglob("*.py")]
    texts += [(ROOT / "README.md").read_text(), *(p.read_text() for p in ROOT.glob("docs/*.md"))]
    assert not any("install 'vbi[" in t or "install vbi[" in t for t in texts)


def test_readme_case_example_is_valid_and_shows_every_default(tmp_path):
    """The README's case block is a valid case listing every key of the case, its solver and
    output sections and its vehicle entries, each at its default."""
    from vbi.case import CaseFileSpec, OutputSpec, SolverSpec, VehicleEntrySpec
    from vbi.config import read_yaml

    text = (ROOT / "README.md").read_text()
    start = text.index("```yaml\nname: my-crossing") + len("```yaml\n")
    path = tmp_path / "readme.yaml"
    path.write_text(text[start : text.index("```", start)])
    assert main(["validate", str(path)]) == 0
    data = read_yaml(path).data
    for model, written in (
        (CaseFileSpec, data),
        (SolverSpec, data["solver"]),
        (OutputSpec, data["output"]),
        (VehicleEntrySpec, data["vehicles"][0]),
    ):
        for name, field in model.model_fields.items():
            assert name in written, f"{model.__name__}.{name} missing from the README"
            if not field.is_required() and name not in ("solver", "output", "road"):
                default = field.get_default(call_default_factory=True)
                assert written[name] == default, (model.__name__, name)


def test_readme_command_table_lists_every_option_of_every_command():
    import argparse

    from vbi.cli import build_parser

    rows = {}
    for line in (ROOT / "README.md").read_text().splitlines():
        m = re.match(r"\| `vbi (\w+)", line)
        if m:
            rows[m.group(1)] = line.split(" | ")[0]
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert sorted(rows) == sorted(sub.choices)
    for name, parser in sub.choices.items():
        for action in parser._actions:
            flags = [f for f in action.option_strings if f not in ("-h", "--help")]
            if flags:
                assert any(re.search(rf"{re.escape(f)}\b", rows[name]) for f in flags), (
                    name,
                    flags,
                )
