"""Plots: one valid, non-blank PNG of the documented size per requested figure; what they show."""

from __future__ import annotations

import struct
import sys
import types

import h5py
import numpy as np
import pytest
from crossing import make_case

from vbi.cli import main
from vbi.errors import InputError
from vbi.io.hdf5 import write_results
from vbi.plots import DPI, FIGSIZE, PLOTTERS, plot_file
from vbi.plots.crossing import FIGURES, draw
from vbi.simulate import simulate

SHORT = {
    "spans": [10.0],
    "supports": ["pinned", "pinned"],
    "elements_per_span": 8,
    "section": {"E": 3.5e10, "I": 0.3, "mass_per_length": 12000.0},
}
WIDTH, HEIGHT = round(FIGSIZE[0] * DPI), round(FIGSIZE[1] * DPI)


def _crossing(vehicle, road=None):
    case = make_case(
        bridge=SHORT,
        vehicles=[{"model": vehicle, "speed": 20.0, "start": -1.0}],
        road=road or {"profile": "smooth"},
        solver={"dt": 0.002},
        output={"every": 5},
        name="plot-test",
    )
    return simulate(case)


@pytest.fixture(scope="module")
def results():
    return _crossing("2-axle-rigid", {"profile": "iso8608", "class": "B", "seed": 5})


@pytest.fixture
def results_file(results, tmp_path):
    return write_results(results, tmp_path / "run.h5")


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def assert_drawn(path) -> None:
    """A PNG of the documented size with real content (not a blank or single-colour canvas)."""
    import matplotlib.image

    assert png_size(path) == (WIDTH, HEIGHT)
    rgb = matplotlib.image.imread(path)[..., :3]
    pixels = (rgb * 255).astype(np.uint8).reshape(-1, 3)
    _, counts = np.unique(pixels, axis=0, return_counts=True)
    curves = (rgb.max(axis=-1) - rgb.min(axis=-1) > 0.25).mean()  # saturated: coloured lines
    # A blank or single-colour canvas has one colour and no coloured pixels; a plot has
    # white paper, grey shading and gridlines, black text, and antialiased coloured curves
    # (hundreds of colours, a fraction of a percent of the pixels or more).
    assert counts.max() / counts.sum() < 0.95, path
    assert len(counts) > 50, (path, len(counts))
    assert curves > 0.002, (path, curves)


def test_every_figure_next_to_the_results_file(results_file):
    written = plot_file(results_file)
    assert [p.name for p in written] == [f"run-{name}.png" for name in FIGURES]
    for path in written:
        assert path.parent == results_file.parent
        assert_drawn(path)


def test_one_file_per_requested_figure(results_file, tmp_path):
    written = plot_file(results_file, what=["moment", "contact"])
    assert [p.name for p in written] == ["run-moment.png", "run-contact.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "run-contact.png",
        "run-moment.png",
        "run.h5",
    ]
    assert plot_file(results_file, tmp_path / "fig.png", ["road"]) == [tmp_path / "fig.png"]
    assert_drawn(tmp_path / "fig.png")
    two = plot_file(results_file, tmp_path / "fig.png", ["road", "envelope"])
    assert [p.name for p in two] == ["fig-road.png", "fig-envelope.png"]
    (svg,) = plot_file(results_file, tmp_path / "new" / "fig.svg", ["road"])
    assert svg.read_text().lstrip().startswith("<?xml")  # the format follows the suffix


def test_figures_show_the_results(results):
    fig = draw(results, "deflection")
    assert fig._suptitle.get_text().startswith("plot-test")
    top, bottom = fig.axes
    s = results.sensors[0]
    np.testing.assert_allclose(top.lines[0].get_ydata(), 1e3 * s.deflection)  # mm
    np.testing.assert_allclose(top.lines[1].get_ydata(), 1e3 * s.deflection_static)
    np.testing.assert_allclose(bottom.lines[0].get_xdata(), results.wheel_x[:, 0])
    assert top.get_ylabel() == "deflection (mm)" and top.get_xlabel() == "time (s)"
    assert top.get_legend() is not None
    contact = draw(results, "contact").axes[0]
    np.testing.assert_allclose(contact.lines[0].get_ydata(), 1e-3 * results.contact_force[:, 0])
    assert contact.get_ylabel() == "force (kN)" and contact.get_title() == "vehicle 1, axle 1"
    env = draw(results, "envelope").axes
    np.testing.assert_allclose(
        env[0].lines[1].get_ydata(), 1e3 * results.envelope["deflection"].static_min
    )
    # the dynamic band covers the nodal deflections at the output times (every step: wider)
    assert np.all(results.envelope["deflection"].dynamic_min <= results.node_deflection.min(0))
    np.testing.assert_allclose(
        env[1].lines[0].get_ydata(), 1e-3 * results.envelope["moment"].static_max
    )
    assert env[1].get_ylabel() == "moment (kN m)" and env[2].get_ylabel() == "shear (kN)"
    road = draw(results, "road").axes[0]
    x, z = road.lines[0].get_data()
    assert np.all(np.diff(x) > 0)  # one profile, sorted, repeats dropped
    i = np.searchsorted(x, results.wheel_x[-1, 0])
    assert z[i] == pytest.approx(1e3 * results.road_elevation[-1, 0], abs=0)


def test_no_vehicle_figure_for_moving_forces_nor_road_figure_for_a_smooth_road(tmp_path):
    force = {"kind": "moving-force", "axles": [{"x": 0.0, "load": 1.0e5}]}
    path = write_results(_crossing(force), tmp_path / "force.h5")
    written = [p.name for p in plot_file(path)]
    assert written == ["force-deflection.png", "force-moment.png", "force-contact.png",
                       "force-envelope.png"]  # fmt: skip
    with pytest.raises(InputError, match="no vehicle figure: the vehicles have no degrees"):
        plot_file(path, what=["vehicle"])
    with pytest.raises(InputError, match="no road figure: the road is smooth"):
        plot_file(path, what=["road"])


def test_vbi_plot_command(results_file, capsys):
    assert main(["plot", str(results_file), "--what", "envelope"]) == 0
    (printed,) = capsys.readouterr().out.split()
    assert_drawn(results_file.with_name("run-envelope.png"))
    assert printed.endswith("run-envelope.png")


def test_bad_requests_are_input_errors(results_file, tmp_path, capsys):
    with pytest.raises(InputError, match="unknown figure 'bogus'; expected one of: deflection"):
        plot_file(results_file, what=["bogus"])
    with pytest.raises(InputError, match=r"cannot write figures as \.xyz"):
        plot_file(results_file, tmp_path / "f.xyz", ["road"])
    assert main(["plot", str(tmp_path / "missing.h5")]) == 1
    assert capsys.readouterr().err.strip() == f"error: {tmp_path / 'missing.h5'}: file not found"


def test_missing_matplotlib_names_the_extra(results_file, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    assert main(["plot", str(results_file)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "error: matplotlib: not installed; plots need the plot extra: pip install 'vbi-sim[plot]'"
    ]


def test_files_are_dispatched_on_their_kind(tmp_path, monkeypatch):
    study = tmp_path / "study.h5"
    with h5py.File(study, "w") as f:
        f.attrs["kind"] = "survey"
    with pytest.raises(InputError, match="no plots for files of kind 'survey'"):
        plot_file(study)

    def figures(path, what):
        from vbi.plots import new_figure

        fig, (ax,) = new_figure()
        ax.plot([0, 1], [0, 1], label="study")
        ax.legend()
        return {name: fig for name in (what or ["daf"])}  # None: every figure

    fake = types.ModuleType("fake_survey_plots")
    fake.FIGURES, fake.figures = {"daf": "DAF against speed"}, figures
    monkeypatch.setitem(sys.modules, "fake_survey_plots", fake)
    monkeypatch.setitem(PLOTTERS, "survey", "fake_survey_plots")
    assert [p.name for p in plot_file(study)] == ["study-daf.png"]
