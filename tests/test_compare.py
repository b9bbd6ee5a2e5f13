"""``vbi compare``: every method requested is reported, against the reference, in every format."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from crossing import SS25, make_case

from vbi.cli import main
from vbi.compare import compare, markdown_report, max_rel_diff
from vbi.coupling import METHODS
from vbi.errors import InputError
from vbi.simulate import simulate

SMALL = {
    "name": "small",
    "bridge": dict(SS25, elements_per_span=12),
    "vehicles": [{"model": "2-axle-rigid", "speed": 20.0, "start": -5.0}],
    "road": {"profile": "iso8608", "class": "C", "seed": 5},
    "solver": {"dt": 4e-3},
}


@pytest.fixture()
def case_file(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(json.dumps(SMALL))  # YAML 1.2 reads JSON
    return path


@pytest.fixture(scope="module")
def comparison():
    return compare(make_case(**{k: v for k, v in SMALL.items() if k != "name"}, name="small"))


def run_cli(capsys, *argv):
    code = main(["compare", *map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_has_every_method_measured_against_the_reference(capsys, case_file):
    code, out, _ = run_cli(capsys, case_file, "--json")
    assert code == 0
    data = json.loads(out)  # one JSON object and nothing else on stdout
    assert data["reference"] == "lagrange"
    assert list(data["methods"]) == list(METHODS)
    for name, entry in data["methods"].items():
        assert set(entry) == {"summary", "max_rel_diff", "wall_s", "factorizations", "iterations"}
        assert entry["summary"]["coupling"] == name
        assert entry["wall_s"] > 0
        assert set(entry["max_rel_diff"]) == {"deflection", "contact_force"}
    m = data["methods"]
    assert m["lagrange"]["max_rel_diff"] == {"deflection": 0.0, "contact_force": 0.0}
    # coupled is the Lagrange model re-factored every step: solver precision, one LU a step
    assert m["coupled"]["max_rel_diff"]["contact_force"] < 1e-9
    assert m["coupled"]["factorizations"] == data["steps"]
    assert m["lagrange"]["factorizations"] == 2
    # iterative methods within 10 x their tolerance (1e-8, the case default)
    for name in ("iterative", "iterative-history"):
        assert max(m[name]["max_rel_diff"].values()) < 1e-7
    assert set(m["iterative"]["iterations"]) == {"mean", "max"}
    assert m["iterative-history"]["iterations"]["sweeps"] >= 2
    assert m["lagrange"]["iterations"] is None
    # the interaction the moving-force method leaves out is visible
    assert m["moving-force"]["max_rel_diff"]["contact_force"] > 1e-3


def test_the_summary_is_that_of_vbi_run(comparison):
    alone = simulate(make_case(**{k: v for k, v in SMALL.items() if k != "name"}, name="small"))
    ours = comparison.runs["lagrange"].results.summary()
    theirs = alone.summary()
    for key in ("case", "coupling", "steps", "sensors", "wheels", "factorizations"):
        assert ours[key] == theirs[key], key


def test_differences_are_relative_to_the_reference_peak(comparison):
    ref = comparison.runs["lagrange"].results
    mf = comparison.runs["moving-force"].results
    w, w_ref = mf.sensor("midspan").deflection, ref.sensor("midspan").deflection
    expected = np.abs(w - w_ref).max() / np.abs(w_ref).max()
    assert max_rel_diff(mf, ref)["deflection"] == pytest.approx(expected, rel=1e-14)
    assert comparison.runs["moving-force"].max_rel_diff == max_rel_diff(mf, ref)


def test_requested_methods_only_and_the_reference_first(capsys, case_file):
    code, out, _ = run_cli(
        capsys, case_file, "--methods", "moving-force,iterative-history", "--json",
        "--reference", "iterative",
    )  # fmt: skip
    assert code == 0
    data = json.loads(out)
    assert data["reference"] == "iterative"
    assert list(data["methods"]) == ["iterative", "moving-force", "iterative-history"]
    assert data["methods"]["iterative"]["max_rel_diff"]["deflection"] == 0.0


def test_table_markdown_and_figure(capsys, case_file, tmp_path):
    report, fig = tmp_path / "report.md", tmp_path / "overlay.png"
    code, out, _ = run_cli(
        capsys, case_file, "--methods", "lagrange,iterative-history,moving-force",
        "-o", report, "--plot", fig,
    )  # fmt: skip
    assert code == 0
    for name in ("lagrange", "iterative-history", "moving-force"):
        assert any(line.strip().startswith(name) for line in out.splitlines()), name
    assert "sweeps" in out and "DAF midspan" in out
    text = report.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    assert [r.split("|")[1].strip() for r in rows[1:]] == [
        "lagrange",
        "iterative-history",
        "moving-force",
    ]
    assert "](overlay.png)" in text
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # without --plot the report draws its own figure beside itself
    code, _, _ = run_cli(capsys, case_file, "--methods", "moving-force", "-o", report)
    assert code == 0
    assert "](report-overlay.png)" in report.read_text()
    assert (tmp_path / "report-overlay.png").stat().st_size > 1000


def test_unknown_method_is_a_clear_error(capsys, case_file):
    code, out, err = run_cli(capsys, case_file, "--methods", "lagrange,newmark-magic")
    assert code == 2 and out == ""  # a usage error
    assert "unknown coupling method 'newmark-magic'" in err
    assert all(name in err for name in METHODS)
    assert len(err.strip().splitlines()) == 1
    code, out, err = run_cli(capsys, case_file, "--reference", "exact")
    assert code == 2 and "--reference" in err and "lagrange" in err


def test_methods_that_cannot_run_the_case_are_skipped_or_refused(capsys, tmp_path):
    path = tmp_path / "mass.yaml"
    # a smooth road: a rigid contact on a rough one meets forces of a thousand times its weight
    # (the road's second derivative), which vbi refuses as a result (tests/test_stability.py)
    mass = dict(SMALL, road={"profile": "smooth"},
                vehicles=[{"model": {"kind": "moving-mass", "mass": 5000.0},
                           "speed": 20.0, "start": 0.0}])  # fmt: skip
    path.write_text(json.dumps(mass))
    code, out, err = run_cli(capsys, path, "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data["skipped"]) == {"coupled", "iterative-history"}
    assert set(data["methods"]) == set(METHODS) - set(data["skipped"])
    assert "coupled not run" in err and "needs a tyre" in err
    code, out, err = run_cli(capsys, path, "--methods", "coupled")
    assert code == 1 and "coupled:" in err and "needs a tyre at every wheel" in err


def test_figures_without_matplotlib_are_a_clear_error(capsys, case_file, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    code, out, err = run_cli(capsys, case_file, "--plot", tmp_path / "f.png")
    assert code == 1 and out == ""
    assert "pip install 'vbi-sim[plot]'" in err
    report = tmp_path / "r.md"
    code, out, err = run_cli(capsys, case_file, "--methods", "lagrange", "-o", report)
    assert code == 0 and "report without figure" in out
    assert "| lagrange |" in report.read_text() and "![" not in report.read_text()


def test_markdown_names_every_method(comparison):
    text = markdown_report(comparison)
    for name in comparison.runs:
        assert f"| {name} |" in text


def test_an_unknown_reference_in_the_api_is_an_input_error():
    with pytest.raises(InputError, match=r"--reference.*known: lagrange"):
        compare(make_case(**{k: v for k, v in SMALL.items() if k != "name"}), ["lagrange"], "x")


def test_nonconvergence_fails_when_asked_for_and_is_skipped_by_default(capsys, case_file):
    strict = ["--set", "solver.tolerance=1e-14", "--set", "solver.max_iterations=2"]
    code, out, err = run_cli(capsys, case_file, "--methods", "iterative-history", *strict)
    assert code == 1 and out == ""
    assert "small.yaml: iterative-history coupling did not converge" in err
    code, out, err = run_cli(capsys, case_file, "--json", *strict)
    assert code == 0
    data = json.loads(out)
    assert set(data["skipped"]) == {"iterative", "iterative-history"}
    assert "lagrange" in data["methods"] and "moving-force" in data["methods"]
