"""Start-up (issue 15): what a ``vbi`` process imports, not how long it takes.

``benchmarks/startup.py`` measures the time; these tests hold the gains that do not depend on
the machine. Each runs the command line in a fresh interpreter and reads ``sys.modules``:
``vbi run`` registers only its own subcommand, imports none of the figure, study, export and
analysis stacks (and no HDF5 library without an output file), leaves NumPy's f2py and testing
tools unexecuted (SciPy's array-API layer lists every name of ``numpy``), and runs with one
BLAS thread unless the environment asks for more.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

CASE = """\
name: startup-test
bridge: ss-15m
vehicles:
  - model: 2-axle-rigid
    speed: 20.0
    start: -5.0
road: {profile: smooth}
solver: {dt: 0.005}
"""

#: Never imported by ``vbi run`` (with or without an output file).
NEVER = (
    "matplotlib",
    "dask",
    "distributed",
    "meshio",
    "tqdm",
    "numpy.f2py.crackfortran",
    "numpy.f2py.f2py2e",
    "numpy.testing._private.utils",
    "numpy.ctypeslib",
    "numpy.strings",
    "numpy.char",
    "numpy.rec",
    "unittest",
    "scipy.signal",
    "scipy.stats",
    "scipy.optimize",
    "scipy.interpolate",
    "scipy.integrate",
    "scipy.fft",
    "scipy.special",
    "scipy.sparse.linalg",
    "vbi.batch",
    "vbi.traffic",
    "vbi.plots",
    "vbi.io.export",
    "vbi.bridge.modal",
    "vbi.bridge.grillage",
    "vbi.bridge.plate",
    "vbi.input.modal",
    "vbi.input.grillage",
    "vbi.input.plate",
    "vbi.commands.modes",
    "vbi.commands.compare",
    "vbi.commands.batch",
    "vbi.commands.traffic",
    "vbi.commands.plot",
    "vbi.commands.profile",
)

#: Imported by ``vbi run`` only when it writes a results file.
WITH_OUTPUT = ("h5py", "vbi.io.hdf5", "vbi.io.atomic", "vbi.io.lock")


def _run_cli(args: list[str], cwd: Path, env: dict | None = None, after: str = "") -> dict:
    """Run ``vbi.cli.main(args)`` in a fresh interpreter; its exit status, the modules it
    loaded (lazily deferred ones that were never executed excluded) and what ``after`` (code
    run next, in the same process) printed."""
    code = textwrap.dedent(
        f"""
        import contextlib, importlib.util, io, json, sys
        from vbi.cli import main
        with contextlib.redirect_stdout(io.StringIO()) as out:
            status = main({args!r})
        loaded = sorted(
            name for name, m in sys.modules.items()
            if not isinstance(m, importlib.util._LazyModule)
        )
        after = io.StringIO()
        with contextlib.redirect_stdout(after):
            exec({after!r})
        print(json.dumps({{"status": status, "modules": loaded, "stdout": out.getvalue(),
                          "after": after.getvalue()}}))
        """
    )
    base = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    env = {**base, **(env or {}), "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def case_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("startup")
    (folder / "case.yaml").write_text(CASE)
    return folder


@pytest.fixture(scope="module")
def quiet_run(case_dir) -> dict:
    """``vbi run case.yaml --no-output --json`` with numpy's tools used afterwards."""
    after = (
        "import numpy, numpy.testing\n"
        "numpy.testing.assert_allclose(numpy.ones(2), [1.0, 1.0])\n"
        "print(type(numpy.testing).__name__, numpy.testing.assert_allclose.__module__)\n"
        "from threadpoolctl import threadpool_info\n"
        "print(*sorted({i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas'}))\n"
        "print(numpy.char.upper(['a'])[0], numpy.strings.lower(['B'])[0],\n"
        "      numpy.rec.fromarrays([[1, 2]]).shape[0], numpy.ctypeslib.as_array.__module__)\n"
        "from vbi.input import road\n"
        "print(*sorted(road._MADE), *sorted(road._MADE['roads']))"
    )
    return _run_cli(["run", "case.yaml", "--no-output", "--json"], case_dir, after=after)


def test_run_imports_no_heavy_module(quiet_run):
    assert quiet_run["status"] == 0
    summary = json.loads(quiet_run["stdout"])
    assert summary["case"] == "startup-test" and summary["output_file"] is None
    loaded = set(quiet_run["modules"])
    heavy = [m for m in (*NEVER, *WITH_OUTPUT) if m in loaded]
    assert not heavy, f"vbi run --no-output imported {heavy}"


def test_run_registers_only_its_own_subcommand(quiet_run):
    commands = {m for m in quiet_run["modules"] if m.startswith("vbi.commands.")}
    assert commands == {"vbi.commands.run", "vbi.commands._common"}


def test_deferred_numpy_tools_work_when_used(quiet_run):
    """numpy.testing (and char, strings, rec, ctypeslib), deferred at start-up, is the real
    module once code uses it."""
    assert quiet_run["after"].splitlines()[0].split() == ["module", "numpy.testing._private.utils"]
    tools = quiet_run["after"].splitlines()[2].split()
    assert tools == ["A", "b", "2", "numpy.ctypeslib"]


def test_run_makes_only_the_road_form_it_reads(quiet_run):
    """Of the ~20 road-form models, a smooth road's run makes its own (vbi.input.road)."""
    assert quiet_run["after"].splitlines()[3].split() == ["roads", "smooth"]


def test_run_uses_one_blas_thread(quiet_run):
    """Every BLAS library of a ``vbi`` process runs one thread when the environment does
    not set a count (vbi.cli.single_threaded_blas)."""
    assert quiet_run["after"].splitlines()[1] == "1"


def test_blas_threads_set_by_the_user_are_kept(case_dir):
    after = (
        "import os\nprint(os.environ['OPENBLAS_NUM_THREADS'], os.environ['MKL_NUM_THREADS'],"
        " os.environ.get('VBI_BLAS_PINNED', '-'))"
    )
    result = _run_cli(["list", "bridges"], case_dir, env={"OPENBLAS_NUM_THREADS": "2"}, after=after)
    assert result["status"] == 0
    assert result["after"].split() == ["2", "1", "-"]  # not pinned: the march limits BLAS
    single = _run_cli(["list", "bridges"], case_dir, after=after)
    assert single["after"].split() == ["1", "1", "1"]  # pinned: the march skips its limit


def test_a_pinned_process_marches_without_looking_for_its_blas_pools(monkeypatch):
    import numpy as np
    from crossing import make_case

    import vbi.coupling as coupling
    from vbi.prepare import prepare

    system = prepare(make_case(vehicles=[{"model": "2-axle-rigid", "speed": 20.0, "start": -5.0}]))
    limited = coupling.march(system.system, "lagrange")

    def forbidden():
        raise AssertionError("blas_pools called in a pinned process")

    monkeypatch.setenv("VBI_BLAS_PINNED", "1")
    monkeypatch.setattr(coupling, "blas_pools", forbidden)
    pinned = coupling.march(system.system, "lagrange")
    scale = np.abs(limited.contact_force).max()
    np.testing.assert_allclose(pinned.contact_force, limited.contact_force, atol=1e-10 * scale)


def test_run_with_output_imports_only_the_hdf5_writer_more(case_dir):
    result = _run_cli(["run", "case.yaml", "--json", "-o", "out.h5"], case_dir)
    assert result["status"] == 0 and (case_dir / "out.h5").is_file()
    loaded = set(result["modules"])
    assert set(WITH_OUTPUT) <= loaded
    heavy = [m for m in NEVER if m in loaded]
    assert not heavy, f"vbi run -o imported {heavy}"


def _run_process(args: list[str], cwd: Path, env: dict | None = None) -> dict:
    """Run ``python -m vbi ARGS`` (``vbi.cli.main()`` as the process's entry) in a fresh
    interpreter; its exit status and the state it left the collector and environment in."""
    code = textwrap.dedent(
        f"""
        import contextlib, gc, io, json, os, runpy, sys
        sys.argv = {["vbi", *args]!r}
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            try:
                runpy.run_module("vbi", run_name="__main__")
            except SystemExit as exc:
                status = exc.code
        print(json.dumps({{"status": status, "enabled": gc.isenabled(),
                          "frozen": gc.get_freeze_count(),
                          "plugins": os.environ.get("PYDANTIC_DISABLE_PLUGINS")}}))
        """
    )
    base = {k: v for k, v in os.environ.items() if k != "PYDANTIC_DISABLE_PLUGINS"}
    env = {**base, **(env or {}), "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.splitlines()[-1])


def test_the_vbi_process_pauses_the_collector_for_its_start_up(case_dir):
    """``vbi run`` (main as the process's entry) collects no garbage while it imports and
    reads the case, then resumes the collector with what start-up made frozen; and pydantic
    looks for no plugins unless the user asks."""
    result = _run_process(["run", "case.yaml", "--no-output", "--json"], case_dir)
    assert result["status"] == 0 and result["enabled"] and result["plugins"] == "__all__"
    assert result["frozen"] > 10_000
    failed = _run_process(["run", "missing.yaml", "--no-output"], case_dir)
    assert failed["status"] == 1 and failed["enabled"]
    other = _run_process(["list", "bridges"], case_dir, env={"PYDANTIC_DISABLE_PLUGINS": ""})
    assert other["status"] == 0 and other["enabled"] and other["plugins"] == ""


def test_main_called_with_arguments_leaves_the_collector_alone(case_dir):
    after = "import gc\nprint(gc.isenabled(), gc.get_freeze_count())"
    result = _run_cli(["run", "case.yaml", "--no-output", "--json"], case_dir, after=after)
    assert result["status"] == 0 and result["after"].split() == ["True", "0"]


def test_version_registers_no_command(case_dir):
    code = (
        "import contextlib, io, sys\n"
        "from vbi.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "    try:\n"
        "        main(['--version'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "print(out.getvalue().strip(), [m for m in sys.modules if m.startswith('vbi.commands')])"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=case_dir, env=env, capture_output=True, text=True
    )
    version, commands = out.stdout.strip().rsplit(" ", 1)
    assert version.startswith("vbi ") and commands == "[]"


def test_help_still_lists_every_command(case_dir):
    from vbi.cli import COMMANDS, build_parser

    text = build_parser().format_help()
    assert all(name in text for name in COMMANDS)
    only = build_parser(["run"])
    assert "run" in only.format_help() and "compare" not in only.format_help()
